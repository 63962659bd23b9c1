// What touch detectors and the app share: the menu's buttons, the camera ->
// projector mapping, touch events, and the press/release debouncer.
#pragma once

#include <functional>
#include <vector>

#include <opencv2/core.hpp>

namespace procamsim {

struct MenuLayout {
  cv::Size size{600, 400};        // the in-memory menu image
  std::vector<cv::Rect> buttons;  // in menu pixels
  static MenuLayout Grid(cv::Size size, int cols, int rows, int gap_px);
  int ButtonAt(const cv::Point2f& menu_px) const;  // -1 if none
};

// camera pixel + height above the reference plane (mm) -> projector pixel.
using CameraToProjector =
    std::function<cv::Point2d(const cv::Point2d& camera_px, double height_mm)>;

struct TouchEvent {
  enum Kind { kDown, kUp } kind = kDown;
  int button = -1;
  double timestamp_s = 0;
  cv::Point2f menu_px;  // fingertip centroid in menu pixels (for kDown)
  bool operator==(const TouchEvent&) const = default;
};

// A simple press/release debouncer over per-frame candidate buttons, shared by
// the detectors that decide a button per frame: a button must win
// `press_frames` frames in a row to go down and be absent `release_frames`
// frames in a row to go up.
class ButtonDebouncer {
 public:
  ButtonDebouncer(int press_frames, int release_frames)
      : press_(press_frames), release_(release_frames) {}
  // `candidate` (-1 none) at `timestamp_s`; `menu_px` gives the touch's
  // position in menu pixels, asked only for a click-down.
  void Step(int candidate, double timestamp_s, const std::function<cv::Point2f()>& menu_px,
            std::vector<TouchEvent>* events);
  int pressed() const { return pressed_; }

 private:
  int press_, release_;
  int pressed_ = -1, streak_button_ = -1, streak_ = 0, absent_ = 0;
};

}  // namespace procamsim
