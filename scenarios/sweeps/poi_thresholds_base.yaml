name: poi_thresholds_base
description: "poi_t1_tf's base point alone (T1 = 5 mm, Tf = 150: the paper's values): the run whose wall time the 20-point sweep is measured against"
base: ../poi_click_paper.yaml
set:
  trials.user: {reacts: false}
  trials.detectors: [{poi: {}}]
points:
  - trials.detectors[0].poi.band_low_mm: 5
