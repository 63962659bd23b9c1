name: aruco_ambient_glossy
description: aruco_ambient on a semi-gloss laminate table (specular 0.04, shininess 30; a guess, not a measured surface), whose glossy coat reflects the projector and the sun toward the camera (glare); outside the golden suite
experiment: aruco_ambient
seed: 12
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78], specular: 0.04, shininess: 30}
  # The sun through a 1.2 m x 1.2 m window in the wall 0.7 m beyond the
  # table's -x edge (its centre 0.75 m above the table): 70000 lx on a surface
  # facing it, clear-sky direct sun (~90000 lx at these elevations) through
  # glass passing ~0.8. A room chosen before any run, not fitted.
  sun:
    illuminance_lux: 70000
    window: {centre_m: [-1.5, 0, 0.75], facing_deg: 0, width_m: 1.2, height_m: 1.2}
    azimuth_deg: 180
    elevation_deg: 35
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, -0.25, 1.1], look_at_m: [0, 0, 0], fx: 600}
trials:
  # The named levels, then three illuminances between window_daylight and
  # overcast_daylight that place detect_rate_70pct_lux (appended: each level's
  # trials draw from streams keyed by its index).
  ambient_levels: [office, bright, window_daylight, overcast_daylight, sunlight, 6000, 7000, 8000]
  trials_per_level: 40
  surface_object_id: 1
  albedo: {uniform: [0.3, 0.9]}
  position_jitter_m: {normal: {mean: 0, std: 0.02}}
  angle_jitter_deg: {uniform: [-10, 10]}
  # Direct sun: the room at window_daylight plus the sun's beam, its azimuth
  # and elevation drawn per trial (morning to afternoon through this window).
  sun: {trials: 40, ambient: window_daylight, azimuth_deg: {uniform: [140, 220]}, elevation_deg: {uniform: [15, 55]}}
