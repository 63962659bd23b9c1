name: calib_procam_graycode_imperfect_board
description: "calib_procam_graycode with the board as made rather than as specified: bowed 1.0 mm along its width and 0.5 mm along its height at the centre (mrcal's two-parabola board model) and printed at 1.002 x 0.999 of its nominal size (both magnitudes guesses for a print on foam board, not measurements); the calibration is told the nominal flat board (issue 14)"
experiment: calib_procam_graycode
seed: 41
world:
  objects: []
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, 0.02, 1.2], look_at_m: [0.05, 0, 0], fx: 620, distortion: [-0.12, 0.08, 0.0005, -0.0004, 0]}
trials:
  views: 10
  ambient: office
  min_distance_m: 0.75
  max_distance_m: 1.05
  tilt_deg: 30
  spread: 0.5
  volume_points: 400
  board_bow_mm: [1.0, 0.5]
  board_print_scale: [1.002, 0.999]
