// The classic baseline touch detector: a depth camera as a touch sensor
// (A. D. Wilson, "Using a depth camera as a touch sensor", ITS 2010), written
// from the paper's description:
//   - background: per pixel, the depths of the surface over several frames
//     (the paper's per-pixel surface histogram); the far threshold is the
//     nearest depth the surface itself reported minus a margin, so the
//     surface's own noise never counts as a touch;
//   - the near threshold lies `near_mm` above the surface (finger thickness,
//     from hand anthropometry): a touching fingertip's pixels lie between the two;
//   - per frame: the binary touch image is smoothed (median filter), its
//     connected components above a minimum size are touches, the largest one's
//     centroid is the touch point;
//   - the app: the point is mapped through the calibration (at the surface's
//     height there) into the projector image and the menu; the button under it
//     is debounced into click-down / click-up like the POI pipeline.
// Single-frame: it keeps no history of the hand (no tracking, no temporal filter).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "core/calib/reference_plane.h"
#include "core/touch/touch_detector.h"

namespace procamsim {

struct WilsonTouchOptions {
  int background_frames = 30;  // surface frames in the per-pixel histogram (1 s at 30 fps)
  double far_margin_mm = 2;    // below the nearest surface depth seen: the far threshold
  double near_mm = 20;   // above the surface: the near threshold (a touching fingertip's top: its
                         // ~15 mm thickness + posture)
  int smooth_px = 3;     // median filter aperture on the touch image (1: none; odd)
  int min_blob_px = 15;  // smallest connected component that is a touch
  int press_frames = 2;  // as PoiTouchOptions
  int release_frames = 2;
  std::string Validate() const;  // empty if valid
};

class WilsonTouchDetector final : public TouchDetector {
 public:
  explicit WilsonTouchDetector(
      const WilsonTouchOptions& options);  // throws std::invalid_argument naming the field

  int SurfaceFramesWanted() const override { return options_.background_frames; }
  bool SetUp(const TouchSetup& setup, const TouchSetupFrames& frames, std::string* why) override;
  std::unique_ptr<TouchDetector> Clone() const override {
    return std::make_unique<WilsonTouchDetector>(*this);
  }
  std::vector<TouchEvent> Process(const DepthFrame& frame) override;
  // The same background, far margin, near threshold and smoothing (so the
  // same touch image and blobs); the smallest blob and debouncing may differ.
  bool MeasuresLike(const TouchDetector& other) const override;
  std::vector<TouchEvent> ProcessMeasured(const TouchDetector& measured,
                                          const DepthFrame& frame) override;
  int pressed() const override { return debounce_.pressed(); }

  // The last frame's touch image (after smoothing) and touch point (camera px; nullopt: none).
  const cv::Mat1b& last_touch_image() const { return touch_; }
  const std::optional<cv::Point2f>& last_point() const { return last_point_; }

 private:
  WilsonTouchOptions options_;
  TouchSetup setup_;
  cv::Matx23d projector_to_menu_;
  std::optional<Plane> table_;
  cv::Mat1f near_mm_, far_mm_;   // per-pixel depth window (mm); 0 where the background is unknown
  cv::Mat1f surface_height_mm_;  // the background's height above the table
  // The touch image, then its blobs: the frame's measurement.
  void Measure(const DepthFrame& frame);
  // The largest blob of at least min_blob_px, through the debouncer.
  std::vector<TouchEvent> Decide(const cv::Mat& stats, const cv::Mat& centroids, int blobs,
                                 double timestamp_s);
  cv::Mat1b touch_;
  cv::Mat stats_, centroids_;
  int blobs_ = 0;  // connected components of touch_, the background's included
  std::optional<cv::Point2f> last_point_;
  ButtonDebouncer debounce_{2, 2};
};

}  // namespace procamsim
