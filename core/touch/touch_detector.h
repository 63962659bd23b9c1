// The interface every touch detector under test implements (built in, a
// user's C++ class, or an external process through eval/external_detector).
//
// A detector is set up once per rig, then copied per trial (Clone) and fed
// that trial's depth frames in order. It reports click-down / click-up events
// on the app's buttons. The app (menu layout, where it is projected, the
// camera -> projector calibration) is given to it in TouchSetup; what it does
// with the depth is its own.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "core/touch/poi_touch.h"

namespace procamsim {

// What a detector is told before any frame.
struct TouchSetup {
  CameraIntrinsics depth_intrinsics;
  double fps = 30;
  MenuLayout menu;                // the app's buttons, in menu pixels
  cv::Matx23d menu_to_projector;  // where the app projects its menu (menu px -> projector px)
  cv::Size projector_size;
  double plate_height_mm = 0;     // the menu surface's height above the table, as the app placed it
  CameraToProjector calibration;  // camera pixel + height above the table (mm) -> projector pixel
};

// Frames of the rig before the trials: the empty table, then the table with
// the menu surface (plate) on it, `surface.size()` frames of it.
struct TouchSetupFrames {
  DepthFrame empty;
  std::vector<DepthFrame> surface;
};

class TouchDetector {
 public:
  virtual ~TouchDetector() = default;
  // How many frames of the surface the detector wants for its background (>= 1).
  virtual int SurfaceFramesWanted() const { return 1; }
  // Set up from the rig's frames; false (with `why`) if the detector cannot work on them.
  virtual bool SetUp(const TouchSetup& setup, const TouchSetupFrames& frames, std::string* why) = 0;
  // The camera pixels Process reads (an empty rect: all); set after SetUp.
  virtual cv::Rect InputRoi() const { return {}; }
  // A copy in its set-up state, for one trial.
  virtual std::unique_ptr<TouchDetector> Clone() const = 0;
  // Called before a trial's first frame (trial index, for detectors that log).
  virtual void BeginTrial(int trial) {}
  // One frame; the events it completes.
  virtual std::vector<TouchEvent> Process(const DepthFrame& frame) = 0;
  // For evaluation (sweeps, several detectors on one run): whether this
  // detector measures every frame exactly as `other` does (all it computes
  // before its decision: thresholds, filters, blobs), so that it may decide
  // on other's measurement. Default: never.
  virtual bool MeasuresLike(const TouchDetector& other) const { return false; }
  // Process for `frame`, which `measured` (MeasuresLike this one) has just
  // processed: its measurement, this detector's decision; the same events
  // Process would return. The default processes the frame itself.
  virtual std::vector<TouchEvent> ProcessMeasured(const TouchDetector& measured,
                                                  const DepthFrame& frame) {
    return Process(frame);
  }
  // The button held pressed now (-1 none).
  virtual int pressed() const = 0;
  // The app's projector image the detector would show now, if it draws one.
  virtual std::optional<cv::Mat3b> ProjectorImage(cv::Size projector_size) const {
    return std::nullopt;
  }
  // Called on the set-up detector once after the last trial: ends whatever it
  // runs besides (helper processes) and returns logs to keep beside the run's
  // metrics, as (file name, contents).
  virtual std::vector<std::pair<std::string, std::string>> Finish() { return {}; }
};

// The POI pipeline (core/touch/poi_touch) as a TouchDetector: its reference
// plane from the empty frame, its plate from the first surface frame (the
// menu placement it finds is its own; the app's placement in TouchSetup is not used).
class PoiTouchDetector final : public TouchDetector {
 public:
  explicit PoiTouchDetector(const PoiTouchOptions& options) : options_(options) {}
  bool SetUp(const TouchSetup& setup, const TouchSetupFrames& frames, std::string* why) override;
  cv::Rect InputRoi() const override;
  std::unique_ptr<TouchDetector> Clone() const override {
    return std::make_unique<PoiTouchDetector>(*this);
  }
  std::vector<TouchEvent> Process(const DepthFrame& frame) override {
    return pipeline_->Process(frame);
  }
  int pressed() const override { return pipeline_->pressed(); }
  std::optional<cv::Mat3b> ProjectorImage(cv::Size size) const override {
    return pipeline_->ProjectorImage(size);
  }
  // See PoiTouchPipeline::MeasuresLike and ProcessMeasured: Tf and the
  // debouncing may differ.
  bool MeasuresLike(const TouchDetector& other) const override {
    const auto* o = dynamic_cast<const PoiTouchDetector*>(&other);
    return o && pipeline_ && o->pipeline_ && pipeline_->MeasuresLike(*o->pipeline_);
  }
  std::vector<TouchEvent> ProcessMeasured(const TouchDetector& measured,
                                          const DepthFrame& frame) override {
    return pipeline_->ProcessMeasured(*static_cast<const PoiTouchDetector&>(measured).pipeline_,
                                      frame.timestamp_s);
  }
  const PoiTouchPipeline& pipeline() const { return *pipeline_; }
  const PoiTouchOptions& options() const { return options_; }

 private:
  PoiTouchOptions options_;
  std::optional<PoiTouchPipeline> pipeline_;
};

}  // namespace procamsim
