// experiment: pinch_click -- seed 003's pinch interface (core/hand/pinch_click)
// with a hand tracker in the loop: the real MediaPipe Hands on the RGB
// camera's renders (an external hand-landmark detector), or the landmark
// model fitted to it (eval/landmark_model.h) for runs too long for it.
//
// Set-up, as the paper's: the projector shows the four ArUco markers, the RGB
// camera films them and the core ArUco calibrator fits the camera -> projector
// homography (its error over the table: homography_error_px_rms). Then each
// trial is one hand over the table, its back to the camera, fingers away from
// the user:
//   pinch trials: the open hand (the flat pose) drifts, closes into the pinch
//     pose (depth: the pinch pose's weight reached), holds, opens;
//   hover trials: the hand repositions (a minimum-jerk move) and relaxes part
//     way towards the pinch on the way ("natural hand repositioning", the
//     paper's source of false positives);
//   still trials: the hand held still (cursor_jitter), then moved 60 mm.
// Every camera frame the app takes (eval/latency_chain) goes through the
// tracker and the pinch clicker; the app's image (cursor feedback) is
// submitted to the projector, which lights the table and the hand in the
// next frames the camera and the observer film.
//
// Metrics: pinch_tpr (pinch trials with exactly one press, between the start
// of the closing motion and the fingers' parting plus latency_bound_ms),
// hover_tnr (hover trials with no press), each with Wilson 95% bounds
// (_ci_low, _ci_high); extra_press_rate (pinch trials with more than one
// press); detection_rate (frames the app took in which the tracker found a
// hand); homography_error_px_rms; over the pinches clicked,
// latency_to_photon_ms_mean / _p95 / _max (the true pinch instant -- the
// finger pads within contact_mm of the pinch pose's -- to the first instant the red disk is on the
// surface) with latency_stage_<stage>_ms_mean and latency_to_event_ms_mean;
// with an observer camera (seed 003's 120 fps method): latency_ms_mean / _std
// / _max (observer frames from the first at or after the pinch instant to the
// first showing the disk), observed_seen_rate, observed_minus_exact_ms_mean /
// _max_abs; with still trials: jitter_std_px_x_raw / _y_raw / _x_ema / _y_ema
// (projector pixels, over the hold after its first second) and
// ema_added_delay_ms (the smoothed cursor's half-way crossing of the final
// move minus the raw one's). Files: pinch_threshold_roc.csv (with pinch or hover trials: every trial's
// tracked hands replayed through the clicker at other thresholds) and, with
// an external tracker, landmarks_by_frame.csv (truth and tracker, per frame:
// what scripts/fit_landmark_model fits the model to).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/hand/pinch_click.h"
#include "eval/landmark_model.h"
#include "eval/latency_chain.h"
#include "eval/registry.h"
#include "eval/scenario.h"

namespace procamsim {

struct PinchClickTrials {
  int pinch_trials = 50, hover_trials = 50, still_trials = 0;
  double still_s = 30;
  // The tracker: the fitted model (model_file) or an external program (command).
  std::string model_file;
  LandmarkModelParams model;
  std::vector<std::string> command;
  std::string where;  // file:line of the detector
  std::string label = "mediapipe";
  double timeout_s = 30, ready_timeout_s = 120;
  PinchClickOptions pinch;
  LatencyChainOptions latency;
  int surface_id = 1;
  std::string ambient = "office";
  Eigen::Vector3d skin_albedo{0.62, 0.44, 0.36};
  // Where the wrist goes (world x, y ranges) and how the hand is held.
  Distribution wrist_x_m{Distribution::kUniform, -0.25, 0.25};
  Distribution wrist_y_m{Distribution::kUniform, -0.30, 0.0};
  Distribution height_m{Distribution::kUniform, 0.12, 0.25};  // wrist above the table
  Distribution yaw_deg{Distribution::kNormal, 0, 15};         // fingers from world +y
  Distribution pitch_deg{Distribution::kUniform, 0, 15};      // fingers below horizontal
  Distribution roll_deg{Distribution::kNormal, 0, 10};        // about the middle finger
  Distribution hand_scale = Distribution::Fixed(1.0);
  Distribution lead_s{Distribution::kUniform, 0.4, 0.8};
  Distribution close_s{Distribution::kUniform, 0.12, 0.25};
  Distribution hold_s{Distribution::kUniform, 0.2, 0.5};
  double tail_s = 0.4;
  Distribution pinch_depth = Distribution::Fixed(1.0);
  Distribution drift_m_s{Distribution::kUniform, 0, 0.05};
  Distribution hover_move_m{Distribution::kUniform, 0.05, 0.2};
  Distribution hover_move_s{Distribution::kUniform, 0.4, 0.8};
  Distribution hover_relax{Distribution::kUniform, 0, 0.8};
  double contact_mm = 2;
  double latency_bound_ms = 300;
  // The latency observer (seed 003's 120 fps camera beside the app's).
  bool observer = false;
  double observer_fps = 120, observer_exposure_s = 1.0 / 240;
  int calibration_frames = 30;
  bool external() const { return !command.empty(); }
  int total() const { return pinch_trials + hover_trials + still_trials; }
};


ExperimentKind PinchClickExperiment();

}  // namespace procamsim
