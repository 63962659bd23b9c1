name: landmark_fit_mediapipe
description: "MediaPipe Hands (video mode) on the pinch rig's renders, recording truth and tracker landmarks per frame (landmarks_by_frame.csv) for scripts/fit_landmark_model; not in the golden suite"
experiment: pinch_click
seed: 9031
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, -0.25, 1.1], look_at_m: [0, 0, 0], fx: 600}
trials:
  pinch_trials: 8
  hover_trials: 8
  still_trials: 1
  still_s: 8
  detector:
    command: [detectors/mediapipe_hands/mediapipe_hands.js]
