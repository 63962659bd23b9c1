name: fuzz_files
description: every kind of file a scenario names (data/ is beside the fuzzed file)
experiment: poi_click
seed: 7
world:
  objects:
    - {type: plane, id: 1, size_m: [1.6, 1.2], texture: data/texture.png, albedo: [0.7, 0.7, 0.7]}
    - {type: box, id: 2, size_m: [0.30, 0.20, 0.02], position_m: [0.02, 0.01, 0.01], texture: data/texture.png}
    - {type: mesh, id: 3, file: data/mesh.gltf, scale: 0.5, position_m: [0.2, 0, 0]}
    - {type: disk, id: 4, diameter_m: 0.03, thickness_m: 0.005, segments: 16}
    - {type: sphere, id: 5, radius_m: 0.02, position_m: [-0.2, 0, 0.02], ir_reflectivity: 0.5}
    - {type: cylinder, id: 6, radius_m: 0.02, height_m: 0.04, rotation_deg: [0, 0, 30]}
rig:
  depth_camera: {model: ideal, width: 64, height: 48, fx: 60, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0], up_m: [0, 1, 0]}
  projector: {position_m: [0.12, 0.05, 1.05], look_at_m: [0.02, 0, 0], fx: 1100, fy: 1100, distortion: [0.01, 0, 0, 0, 0]}
trials:
  plate_object_id: 2
  plate_rotation_deg: {normal: {mean: 0, std: 10}}
  hand_scale: {uniform: [0.9, 1.1]}
  touch_trials: 2
  hover_trials: 1
  near_miss_trials: 1
  drag_trials: 1
  calibration_dlt: data/poi_rig_dlt_coplanar.yaml
  hand_gltf: data/hand.glb
  start_pose: fist
  targets: in_turn
  extra_min_pixels: [85]
