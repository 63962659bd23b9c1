#include "core/hand/pinch_click.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/util/options.h"

namespace procamsim {

std::string PinchClickOptions::Validate() const {
  if (!(ema_alpha > 0 && ema_alpha <= 1)) return "ema_alpha must be in (0, 1]";
  if (!(pinch_threshold > 0 && pinch_threshold < 10)) return "pinch_threshold must be in (0, 10)";
  if (!(min_score >= 0 && min_score <= 1)) return "min_score must be in [0, 1]";
  if (hover_radius_px < 1 || hover_radius_px > 200) return "hover_radius_px must be in [1, 200]";
  if (pinch_radius_px < 1 || pinch_radius_px > 200) return "pinch_radius_px must be in [1, 200]";
  return "";
}

double PinchRatio(const HandLandmarks& h) {
  const double palm = cv::norm(h.px[5] - h.px[17]);
  if (!(palm > 0)) return std::numeric_limits<double>::infinity();
  return cv::norm(h.px[4] - h.px[8]) / palm;
}

PinchClicker::PinchClicker(const PinchClickOptions& options, const cv::Matx33d& camera_to_projector)
    : o_(options), H_(camera_to_projector) {
  RequireValid(o_, "PinchClickOptions");
}

PinchStep PinchClicker::Step(const std::vector<HandLandmarks>& hands) {
  PinchStep s;
  const HandLandmarks* hand = nullptr;
  for (const HandLandmarks& h : hands)
    if (h.score >= o_.min_score) {
      hand = &h;
      break;
    }
  if (!hand) {
    s.release = locked_;
    locked_ = false;
    return last_ = s;
  }
  const cv::Vec3d q = H_ * cv::Vec3d(hand->px[8].x, hand->px[8].y, 1);
  s.cursor_raw = {q[0] / q[2], q[1] / q[2]};
  ema_ = ema_ ? o_.ema_alpha * s.cursor_raw + (1 - o_.ema_alpha) * *ema_ : s.cursor_raw;
  s.cursor = *ema_;
  s.ratio = PinchRatio(*hand);
  const bool pinched = s.ratio <= o_.pinch_threshold;
  s.state = pinched ? PinchState::kPinch : PinchState::kHover;
  s.press = pinched && !locked_;
  s.release = !pinched && locked_;
  locked_ = pinched;
  return last_ = s;
}

void PinchClicker::DrawFeedback(cv::Mat3b& image) const {
  if (last_.state == PinchState::kNoHand) return;
  const cv::Point c(int(std::lround(last_.cursor.x)), int(std::lround(last_.cursor.y)));
  if (last_.state == PinchState::kHover) {
    cv::circle(image, c, o_.hover_radius_px, cv::Scalar(0, 255, 0), 2, cv::LINE_AA);
    return;
  }
  cv::circle(image, c, o_.pinch_radius_px, cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA);
  char text[64];
  std::snprintf(text, sizeof text, "PINCH -> projector(%d, %d)", c.x, c.y);
  cv::putText(image, text, c + cv::Point(o_.pinch_radius_px + 6, -o_.pinch_radius_px), cv::FONT_HERSHEY_SIMPLEX,
              0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace procamsim
