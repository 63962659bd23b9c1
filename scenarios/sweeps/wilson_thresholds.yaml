name: wilson_thresholds
description: "Wilson's ITS 2010 baseline beside poi_thresholds: its near threshold (above the surface) and smallest blob over the same rig, hands and trials, with users who hold each touch once (20 points, one rendered run per seed); which thresholds click most touches at a TNR of at least 0.99"
base: ../poi_click_paper.yaml
set:
  trials.user: {reacts: false}
  trials.detectors: [{wilson2010: {}}]
grid:
  trials.detectors[0].wilson2010.near_mm: [14, 17, 20, 23, 26]
  trials.detectors[0].wilson2010.min_blob_px: [10, 15, 25, 40]
objective: {maximize: click_tpr, subject_to: {click_tnr: {min: 0.99}}}
curve: {x: click_tnr, y: click_tpr}
