// Seed 003's pinch click (sections 2.2 and 2.4.3-2.4.4): the index fingertip
// (landmark 8) of the first hand a hand tracker finds is the cursor, mapped
// from camera pixels to projector pixels through the ArUco homography and
// smoothed by an exponential moving average, p = alpha * raw + (1 - alpha) * p;
// the hand pinches when the thumb-index tip distance d(4, 8) over the palm
// width d(5, 17), both in camera pixels, is at or below a threshold. A boolean
// state lock makes one click per pinch: the press is issued when the pinch
// state first becomes active and released when the fingers part (ratio above
// the threshold) or the hand is lost. The app draws the paper's feedback into
// the projector image: a hollow green circle (r = 8) at the cursor while
// hovering, a filled red one (r = 14) with "PINCH -> projector(X, Y)" while
// pinched, nothing when no hand is found.
//
// The paper does not state its threshold (it is a command-line option there);
// the default 0.4 is ours: it lies between a closed pinch (pads touching, tip
// centres about 0.3 palm widths apart) and a relaxed open hand (above 1).
// The EMA keeps its state while the hand is lost (the next cursor is blended
// with the last one), as a plain smoothing of the mapped coordinate does.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/hand/hand_landmarks.h"

namespace procamsim {

struct PinchClickOptions {
  double ema_alpha = 0.2;
  double pinch_threshold = 0.4;  // d(4,8) / d(5,17)
  double min_score = 0;          // hands the tracker scores lower are ignored
  int hover_radius_px = 8, pinch_radius_px = 14;
  std::string Validate() const;
};

enum class PinchState { kNoHand, kHover, kPinch };

struct PinchStep {
  PinchState state = PinchState::kNoHand;
  bool press = false;    // the click: the pinch state became active this frame
  bool release = false;  // the click state was released this frame
  double ratio = 0;      // d(4,8) / d(5,17), with a hand
  cv::Point2d cursor_raw, cursor;  // projector pixels (cursor: after the EMA), with a hand
};

// d(4,8) / d(5,17) in the landmarks' pixels; infinity if the palm width is 0.
double PinchRatio(const HandLandmarks& hand);

class PinchClicker {
 public:
  PinchClicker(const PinchClickOptions& options, const cv::Matx33d& camera_to_projector);
  // One frame's hands (the tracker's ranking: the first that passes min_score is used).
  PinchStep Step(const std::vector<HandLandmarks>& hands);
  const PinchStep& last() const { return last_; }
  // The app's feedback for the last step drawn onto `projector_image` (BGR).
  void DrawFeedback(cv::Mat3b& projector_image) const;

 private:
  PinchClickOptions o_;
  cv::Matx33d H_;
  std::optional<cv::Point2d> ema_;
  bool locked_ = false;
  PinchStep last_;
};

}  // namespace procamsim
