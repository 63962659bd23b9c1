name: depth_accuracy_kinect_v1
description: Kinect v1 over a table at 0.70-1.20 m and a frontal wall at 1/2/3 m (tabletop-AR paper, section IV)
experiment: depth_accuracy
seed: 7
world:
  objects:
    # The table fills the view at every height; its top is the plane z = 0.
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.75, 0.7, 0.6], ir_reflectivity: 0.7}
    # Clutter: a book, a mug and a ball cast emitter shadows on the table.
    - {type: box, id: 2, size_m: [0.21, 0.15, 0.03], position_m: [-0.18, 0.10, 0.015], rotation_deg: [0, 0, 20], albedo: [0.2, 0.3, 0.6]}
    - {type: cylinder, id: 3, radius_m: 0.04, height_m: 0.10, position_m: [0.16, -0.08, 0.05], albedo: [0.9, 0.9, 0.9]}
    - {type: sphere, id: 4, radius_m: 0.035, position_m: [0.05, 0.14, 0.035], albedo: [0.8, 0.2, 0.1]}
rig:
  depth_camera: {model: kinect_v1, noise: nguyen2012, position_m: [0, 0, 1.0], look_at_m: [0, 0, 0]}
trials:
  ground_object_id: 1
  heights_m: [0.70, 0.80, 0.90, 1.00, 1.10, 1.20]
  frames_per_height: 10
  frontal_plane_distances_m: [1, 2, 3]
  frames_per_distance: 5
