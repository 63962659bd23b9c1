// A hand-landmark tracker model for runs too long for the real one (MediaPipe
// Hands at ~70-100 ms a frame here): the true landmarks projected into the
// camera, plus what the real tracker was measured to add on procamsim's own
// renders (scripts/fit_landmark_model fits it; README: the fit and its residuals):
//   - misses: a two-state Markov chain per camera frame (found -> lost with
//     p_hit_to_miss, lost -> found with p_miss_to_hit), so misses come in runs;
//     its probabilities, like each landmark's own pose error, are the open
//     hand's blended towards the pinch's (*_pinch) by the pinch weight w
//     (MediaPipe loses a pinching hand seen from above far more often);
//   - bias: per landmark, in the hand's image frame (u from the wrist to the
//     middle finger's MCP, v across the palm towards the index MCP), in palm
//     widths (|p5 - p17|, the pinch's own normaliser), linear in the pinch
//     pose's weight w: (1 - w) bias_open + w bias_pinch;
//   - pose error: what is left when the hand moves, a whole-hand shift and a
//     per-landmark part, each a first-order autoregressive process that
//     advances with the hand's motion, not with time: between two frames
//     whose true landmarks moved d palm widths (mean over the 21) its
//     correlation is rho^(d / motion_per_frame), rho measured at the fit's
//     mean motion per frame -- so a still hand keeps a constant error, as
//     MediaPipe's does, and a fast one decorrelates;
//   - jitter: the frame-to-frame wobble of a still hand's whole-hand shift
//     (still_std per axis, still_rho per camera frame), fitted on the still
//     trial.
// Every draw is seeded by (key, frame): a trial's landmarks do not depend on
// the thread count; the pose error depends on the motion between the frames
// asked, so on which frames the app took (deterministic with modelled
// processing times).
#pragma once

#include <array>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "core/hand/hand_landmarks.h"

namespace procamsim {

// 21 zero vectors (Eigen's default constructor leaves its coefficients uninitialised).
inline std::array<Eigen::Vector2d, 21> Zeros21() {
  std::array<Eigen::Vector2d, 21> a;
  a.fill(Eigen::Vector2d::Zero());
  return a;
}

struct LandmarkModelParams {
  double fps = 30;  // camera frame rate the fit was made at (rho is per frame of it)
  double p_hit_to_miss = 0, p_miss_to_hit = 1;
  double p_hit_to_miss_pinch = 0, p_miss_to_hit_pinch = 1;
  std::array<Eigen::Vector2d, 21> bias_open = Zeros21(), bias_pinch = Zeros21();
  Eigen::Vector2d common_std = Eigen::Vector2d::Zero();
  double common_rho = 0;
  std::array<Eigen::Vector2d, 21> landmark_std = Zeros21(), landmark_std_pinch = Zeros21();
  double landmark_rho = 0;
  double motion_per_frame = 0.05;  // palm widths: the fit's mean, at which the rhos hold
  Eigen::Vector2d still_std = Eigen::Vector2d::Zero();
  double still_rho = 0;
  double score = 0.9;  // reported with every hand
  std::string Validate() const;
};

// The JSON scripts/fit_landmark_model writes (the *_pinch fields default to the open hand's);
// throws std::runtime_error naming the file and field.
LandmarkModelParams LoadLandmarkModel(const std::string& path);

class LandmarkModel {
 public:
  LandmarkModel(const LandmarkModelParams& params, double fps, uint64_t key);
  // The tracker's answer for camera frame `frame` (frames asked in increasing order) of a hand
  // whose true landmarks are `truth` (pixels) in a pose with pinch weight `w`: nullopt if missed.
  std::optional<HandLandmarks> Detect(const std::array<Eigen::Vector2d, 21>& truth, double w,
                                      int frame, bool right = true);

 private:
  void Advance(int to_frame, double motion, double w);
  LandmarkModelParams p_;
  double rho_still_, k_;
  uint64_t key_;
  int frame_ = -1;
  bool found_ = true;
  Eigen::Vector2d common_ = Eigen::Vector2d::Zero(), still_ = Eigen::Vector2d::Zero();
  std::optional<std::array<Eigen::Vector2d, 21>> last_truth_;
  std::array<Eigen::Vector2d, 21> own_ = Zeros21();
};

}  // namespace procamsim
