name: poi_t1_tf
description: "poi_thresholds' first part alone, the 20-point sweep bench/sweep_reuse times: the POI detector's band floor T1 and pixel count Tf over poi_click_paper's rig, hands and trials, with users who hold each touch once (frames that do not depend on the detector, so the 20 points share one rendered run per seed); which thresholds click most touches at a TNR of at least 0.99"
base: ../poi_click_paper.yaml
set:
  trials.user: {reacts: false}
  trials.detectors: [{poi: {}}]
grid:
  trials.detectors[0].poi.band_low_mm: [3, 5, 7, 9]
  trials.detectors[0].poi.min_pixels: [50, 100, 150, 200, 250]
objective: {maximize: click_tpr, subject_to: {click_tnr: {min: 0.99}}}
curve: {x: click_tnr, y: click_tpr}
