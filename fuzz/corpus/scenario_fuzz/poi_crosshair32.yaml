name: poi_crosshair32
description: DIRECT's crosshair protocol on the POI pipeline - an 8x4 grid of 32 targets on the plate, each tapped in turn (3 rounds); touch position error and the button size holding 95% of touches (Xiao et al., ISS 2016)
experiment: poi_click
seed: 43
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.7, 0.7, 0.7]}
    - {type: box, id: 2, size_m: [0.30, 0.20, 0.02], position_m: [0.02, 0.01, 0.01], albedo: [0.9, 0.9, 0.9]}
rig:
  depth_camera: {model: kinect_v1, noise: nguyen2012, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0]}
  projector: {position_m: [0.12, 0.05, 1.05], look_at_m: [0.02, 0, 0], fx: 1100, fy: 1100}
trials:
  plate_object_id: 2
  plate_rotation_deg: 0
  menu_cols: 8
  menu_rows: 4
  targets: in_turn
  target_offset_mm: 0
  touch_trials: 96
  hover_trials: 0
  near_miss_trials: 0
