name: platform_pose_update
description: Projector yawed and pitched 2-15 deg on its platform; the paper's translational homography update vs recalibration vs truth (ECE 445, 2.4.2)
experiment: platform_pose_update
seed: 13
world:
  objects:
    - {type: box, id: 1, size_m: [2.4, 2.0, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.3, -0.3, 1.5], look_at_m: [0.15, -0.15, 0], fx: 420}
trials:
  ambient: office
  surface_object_id: 1
  angles_deg: [2, 5, 10, 15]
  move_camera: false
  aruco: {stable_frames: 5, max_frames: 15}
