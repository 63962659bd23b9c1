// The Plane-of-Interaction touch pipeline (seed 000, sections 3.3 and 3.5), as
// a live rig would run it on depth frames:
//   - reference plane: RANSAC on an empty-surface frame (core/calib/reference_plane);
//   - the plate (POI): pixels standing plate_min..max_height above the plane,
//     their minimum-area rectangle gives its outline and rotation, the median
//     height its height h; the menu image maps onto it by an affine M from three
//     corner pairs (in-memory menu -> projector image) through the
//     camera -> projector calibration;
//   - per frame: pixels in the band <h + T1, h + T2> form a binary fingertip
//     image, warped into menu coordinates (the inverse of M after the
//     calibration), opened 3x3 twice; the button with most pixels wins if it
//     has at least Tf of them;
//   - a debouncing state machine turns per-frame winners into click-down /
//     click-up events with timestamps;
//   - the app's projector image: the menu drawn through M, the pressed button highlighted.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/calib/reference_plane.h"
#include "core/touch/touch_events.h"

namespace procamsim {

struct PoiTouchOptions {
  double band_low_mm = 5;    // T1
  double band_high_mm = 20;  // T2
  int min_pixels = 150;      // Tf (children: 70-100)
  int open_iterations = 2;
  double plate_min_height_mm = 8, plate_max_height_mm = 80;
  int plate_min_area_px = 1500;
  int press_frames = 2;    // consecutive frames a button must win before click-down
  int release_frames = 2;  // consecutive frames without it before click-up
  std::string Validate() const;
  bool Check() const { return Validate().empty(); }
};

struct PlateGeometry {
  cv::RotatedRect outline_camera;                // minimum-area rectangle, camera pixels
  double height_mm = 0;                          // above the reference plane
  std::array<cv::Point2f, 4> corners_projector;  // menu TL, TR, BR, BL landing points
  cv::Matx23d menu_to_projector;                 // M
  cv::Matx33d camera_to_menu;  // the band image's warp (plate plane at the band's middle)
  cv::Matx33d menu_to_camera;  // its inverse
  cv::Rect camera_roi;  // camera pixels the menu covers (bounding box + 2 px): all Process reads
};

class PoiTouchPipeline {
 public:
  PoiTouchPipeline(const PoiTouchOptions& options, const MenuLayout& menu,
                   CameraToProjector calibration);

  // 3.3: fit the reference plane on an empty-surface frame.
  bool SetReference(const DepthFrame& empty, const ReferencePlaneOptions& options = {});
  // Find the plate in a frame with it (and no hand).
  bool DetectPlate(const DepthFrame& frame);
  const std::optional<PlateGeometry>& plate() const { return plate_; }
  const std::optional<Plane>& reference() const { return reference_; }

  // One frame: returns the events it completes.
  std::vector<TouchEvent> Process(const DepthFrame& frame);
  // Whether `other` measures every frame exactly as this one does: the same
  // band, opening, menu, reference plane and plate (so the same opened band
  // image and button counts); Tf and the debouncing may differ.
  bool MeasuresLike(const PoiTouchPipeline& other) const;
  // Process for a frame `measured` (MeasuresLike this one) has just
  // processed: its measurement, this pipeline's Tf and debouncing; the same
  // events Process would return. (For evaluation: detectors that differ only
  // in Tf or debouncing measure a frame once. last_menu_mask() stays as it was.)
  std::vector<TouchEvent> ProcessMeasured(const PoiTouchPipeline& measured, double timestamp_s);
  // The winning button of the last frame (-1 none), its pixel count, and the opened band image.
  int last_candidate() const { return last_candidate_; }
  int last_count() const { return last_count_; }
  const cv::Mat1b& last_menu_mask() const { return menu_mask_; }
  int pressed() const { return debounce_.pressed(); }

  // The app's projector image: the menu through M, the pressed button highlighted.
  cv::Mat3b ProjectorImage(cv::Size projector_size) const;

 private:
  PoiTouchOptions options_;
  MenuLayout menu_;
  CameraToProjector calibration_;
  std::optional<Plane> reference_;
  cv::Mat1f n_dot_ray_;  // NormalDotRays of the reference plane, made once
  std::optional<PlateGeometry> plate_;
  // The band image, warped and opened, and the button with most of its
  // pixels (-1 none) with their count, before Tf.
  void Measure(const DepthFrame& frame);
  std::vector<TouchEvent> Decide(const cv::Mat1b& mask, int best, int count, double timestamp_s);
  cv::Mat1b menu_mask_;
  int best_ = -1, best_count_ = 0;
  int last_candidate_ = -1, last_count_ = 0;
  ButtonDebouncer debounce_;
};

}  // namespace procamsim
