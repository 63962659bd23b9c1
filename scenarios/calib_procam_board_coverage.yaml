name: calib_procam_board_coverage
description: "calib_procam_board with boards aimed across the whole camera image (camera_spread: 1; each board seen whole) and the app moving its dot grid onto each board's white part, so the views cover the image and the projector's field instead of the same few pixels (issue 14)"
experiment: calib_procam
seed: 31
world:
  objects: []
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  # Auto exposure keeps the bright projected dots (well under 1% of the frame) out of saturation.
  rgb_camera: {position_m: [0.15, 0.02, 1.2], look_at_m: [0.05, 0, 0], fx: 620, distortion: [-0.12, 0.08, 0.0005, -0.0004, 0], ae_percentile: 0.9995}
trials:
  views: 16
  ambient: office
  min_distance_m: 0.75
  max_distance_m: 1.05
  tilt_deg: 35
  volume_points: 400
  repetitions: 8
  camera_spread: 1.0
