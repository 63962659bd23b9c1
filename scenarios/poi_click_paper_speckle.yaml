name: poi_click_paper_speckle
description: poi_click_paper with the structured-light Kinect v1 model (dot pattern, IR image, block matching) instead of the fast noise model; same hands, trials and seed (outside the golden suite, ~290 s)
experiment: poi_click
seed: 41
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.7, 0.7, 0.7]}
    - {type: box, id: 2, size_m: [0.30, 0.20, 0.02], position_m: [0.02, 0.01, 0.01], albedo: [0.9, 0.9, 0.9]}
rig:
  depth_camera: {model: kinect_v1_speckle, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0]}
  projector: {position_m: [0.12, 0.05, 1.05], look_at_m: [0.02, 0, 0], fx: 1100, fy: 1100}
trials:
  plate_object_id: 2
  plate_rotation_deg: {uniform: [-45, 45]}
  menu_cols: 3
  menu_rows: 2
  touch_trials: 200
  hover_trials: 200
  near_miss_trials: 100
  drag_trials: 50
