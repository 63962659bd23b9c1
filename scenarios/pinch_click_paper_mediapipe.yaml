name: pinch_click_paper_mediapipe
description: "pinch_click_paper with the real MediaPipe Hands in the loop (20 + 20 trials; slow, not in the golden suite)"
experiment: pinch_click
seed: 3001
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, -0.25, 1.1], look_at_m: [0, 0, 0], fx: 600}
trials:
  detector: {command: [detectors/mediapipe_hands/mediapipe_hands.js]}
  pinch_trials: 20
  hover_trials: 20
  # The threshold calibrated on MediaPipe's own landmarks in the fit run (scripts/fit_landmark_model:
  # the middle of the thresholds with the highest TPR + TNR there), as seed 003 calibrated its own.
  pinch: {pinch_threshold: 0.73}
  # The app: a USB camera at 30 fps, MediaPipe on the PC (the paper: "30 fps"; the processing
  # time is a guess consistent with it, not a measurement), an OpenCV render.
  latency: {sensor_ms: 33.3, transfer_ms: {uniform: [3, 8]}, processing_ms: {normal: {mean: 20, std: 5}}, render_ms: {uniform: [1, 3]}}
