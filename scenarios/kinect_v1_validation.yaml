name: kinect_v1_validation
description: The fast Kinect v1 model measured exactly like kinect_v1_speckle_validation, to compare the two
experiment: depth_validation
seed: 11
world:
  objects: []
rig:
  depth_camera: {model: kinect_v1, position_m: [0, 0, 1], look_at_m: [0, 0, 0]}
trials:
  wall_distances_m: [1, 2, 3]
  frames_per_distance: 5
  bar_widths_mm: [2, 4, 6, 8, 10, 12, 14, 16, 20, 25, 30]
  bar_distance_m: 1.0
  background_gap_m: 0.5
  finger_width_mm: 14
