name: poi_thresholds
description: "The POI detector's thresholds (T1 with Tf, then T2, then the opening's iterations) and Wilson's ITS 2010 baseline beside it, over poi_click_paper's rig, hands and trials, with users who hold each touch once (frames that do not depend on the detector: the 47 points share one rendered run per seed); which settings of each click most touches at a TNR of at least 0.99"
base: ../poi_click_paper.yaml
set:
  trials.user: {reacts: false}
grids:
  - name: poi_t1_tf
    set: {trials.detectors: [{poi: {}}]}
    grid:
      trials.detectors[0].poi.band_low_mm: [3, 5, 7, 9]            # T1
      trials.detectors[0].poi.min_pixels: [50, 100, 150, 200, 250]  # Tf
  - name: poi_t2
    set: {trials.detectors: [{poi: {}}]}
    grid:
      trials.detectors[0].poi.band_high_mm: [12, 15, 25, 30]        # T2 (20 in the others)
  - name: poi_opening
    set: {trials.detectors: [{poi: {}}]}
    grid:
      trials.detectors[0].poi.open_iterations: [0, 1, 3]           # 2 in the others
  - name: wilson
    set: {trials.detectors: [{wilson2010: {}}]}
    grid:
      trials.detectors[0].wilson2010.near_mm: [14, 17, 20, 23, 26]
      trials.detectors[0].wilson2010.min_blob_px: [10, 15, 25, 40]
objective: {maximize: click_tpr, subject_to: {click_tnr: {min: 0.99}}}
curve: {x: click_tnr, y: click_tpr}
