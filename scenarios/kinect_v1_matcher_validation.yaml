name: kinect_v1_matcher_validation
description: The fast Kinect v1 model with noise_field matcher (its window effects and correlated, partly frozen noise, fitted to kinect_v1_speckle by scripts/fit_fast_model) measured exactly like kinect_v1_speckle_validation
experiment: depth_validation
seed: 11
world:
  objects: []
rig:
  depth_camera: {model: kinect_v1, noise_field: matcher, position_m: [0, 0, 1], look_at_m: [0, 0, 0]}
trials:
  wall_distances_m: [1, 2, 3]
  frames_per_distance: 5
  bar_widths_mm: [2, 4, 6, 8, 10, 12, 14, 16, 20, 25, 30]
  bar_distance_m: 1.0
  background_gap_m: 0.5
  finger_width_mm: 14
