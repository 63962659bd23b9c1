name: calib_dlt_disks
description: POI calibration - disks at projected grid intersections, 11-parameter DLT, true error over the working volume (POI paper, 3.4)
experiment: calib_dlt
seed: 21
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.7, 0.7, 0.7], ir_reflectivity: 0.7}
rig:
  depth_camera: {model: kinect_v1, noise: nguyen2012, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0]}
  projector: {position_m: [0.12, 0.05, 1.05], look_at_m: [0.02, 0, 0], fx: 1100, fy: 1100}
trials:
  surface_object_id: 1
  grid: [10, 6]
  grid_margin_px: 96
  disk_diameter_m: 0.03
  disk_thickness_m: 0.005
  placement_sigma_m: 0.001
  block_heights_m: [0, 0.05, 0.10, 0.15]
  frames_per_capture: 3
  subsets: [10, 20, 30, 60]
  volume_points: 400
  volume_max_height_m: 0.15
  check_height_m: 0.10
  repetitions: 4
