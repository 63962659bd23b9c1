name: fingertip_pinch
description: "Seed 001's ARBlocks fingertip detector tuned on tabletop_fingertips' hands: the distance below which the two caps' centres make a pinch, by the openings that clean each cap's mask; which threshold clicks most pinches while at least 90% of open hands stay open. Only the detector varies, so the 12 points render the frames once per seed and share them in memory (or through --frame-cache)"
base: ../tabletop_fingertips.yaml
grid:
  trials.detector.pinch_threshold_mm: [24, 28, 32, 36, 40, 44]
  trials.detector.open_iterations: [0, 1]
objective: {maximize: pinch_tpr, subject_to: {pinch_tnr: {min: 0.9}}}
curve: {x: pinch_tnr, y: pinch_tpr}
