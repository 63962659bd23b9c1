name: aruco_homography_indoor
description: Four-marker ArUco camera->projector homography in office light; 48-point grid and off-plane error (ECE 445, 2.4.1)
experiment: aruco_homography
seed: 11
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, -0.25, 1.1], look_at_m: [0, 0, 0], fx: 600}
trials:
  ambient: office
  surface_object_id: 1
  grid: [8, 6]
  offplane_heights_mm: [10, 25, 50]
  aruco: {ransac_threshold_px: 5, stable_frames: 5, stable_tolerance_px: 1.0, max_frames: 15}
