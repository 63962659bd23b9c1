#include "core/touch/touch_detector.h"

namespace procamsim {

void ButtonDebouncer::Step(int c, double timestamp_s, const std::function<cv::Point2f()>& menu_px,
                           std::vector<TouchEvent>* events) {
  if (c >= 0 && c == streak_button_)
    ++streak_;
  else
    streak_button_ = c, streak_ = c >= 0 ? 1 : 0;
  if (pressed_ >= 0) {
    absent_ = c == pressed_ ? 0 : absent_ + 1;
    if (absent_ >= release_) {
      events->push_back({TouchEvent::kUp, pressed_, timestamp_s, {}});
      pressed_ = -1, absent_ = 0;
    }
  }
  if (pressed_ < 0 && c >= 0 && streak_ >= press_) {
    events->push_back({TouchEvent::kDown, c, timestamp_s, menu_px()});
    pressed_ = c, absent_ = 0;
  }
}

bool PoiTouchDetector::SetUp(const TouchSetup& setup, const TouchSetupFrames& frames,
                             std::string* why) {
  pipeline_.emplace(options_, setup.menu, setup.calibration);
  if (!pipeline_->SetReference(frames.empty))
    return *why = "no reference plane in the empty frame", false;
  if (frames.surface.empty() || !pipeline_->DetectPlate(frames.surface[0]))
    return *why = "the POI plate was not found in the set-up frame", false;
  return true;
}

cv::Rect PoiTouchDetector::InputRoi() const {
  return pipeline_ && pipeline_->plate() ? pipeline_->plate()->camera_roi : cv::Rect();
}

}  // namespace procamsim
