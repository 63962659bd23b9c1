name: calib_procam_graycode_prism
description: calib_procam_graycode with a camera lens whose true distortion has thin-prism terms (s1 = 0.0015, s3 = -0.001; ~0.4 px at the image corners, a magnitude guessed for a low-cost lens, not a measured one) that the five-coefficient calibration cannot fit; lens terms beyond the fitted model (issue 14)
experiment: calib_procam_graycode
seed: 41
world:
  objects: []
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, 0.02, 1.2], look_at_m: [0.05, 0, 0], fx: 620, distortion: [-0.12, 0.08, 0.0005, -0.0004, 0], thin_prism: [0.0015, 0, -0.001, 0]}
trials:
  views: 10
  ambient: office
  min_distance_m: 0.75
  max_distance_m: 1.05
  tilt_deg: 30
  spread: 0.5
  volume_points: 400
