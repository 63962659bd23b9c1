name: platform_pose_update_camera_on_platform
description: platform_pose_update with the camera mounted on the platform beside the projector (8 cm away), turning with it, as seed 003's platform carries both (ECE 445, 2.4.2); the paper's translational update vs the stale calibration vs recalibration
experiment: platform_pose_update
seed: 13
world:
  objects:
    - {type: box, id: 1, size_m: [2.4, 2.0, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.08, 0, 1.2], look_at_m: [0.04, 0, 0], fx: 420}
trials:
  ambient: office
  surface_object_id: 1
  angles_deg: [2, 5, 10, 15]
  move_camera: true
  aruco: {stable_frames: 5, max_frames: 15}
