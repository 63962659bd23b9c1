name: calib_procam_graycode_hand_held
description: "calib_procam_graycode with the board held by hand instead of on a stand: it sways 1 mm and 0.2 deg RMS (0.4 and 0.9 Hz sway, 9 Hz tremor; magnitudes guessed for a board held at arm's length, not measured) over each view's 42 frames (1.4 s); outside the golden suite (issue 14)"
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
  hand_held_mm: 1.0
  hand_held_deg: 0.2
