// Finding a calibration disk in depth (seed 000, section 3.4): a depth image
// of the disk is compared with one taken before it was placed (background
// subtraction); pixels that rose by more than a threshold form the disk; its
// outer contour is fitted with an ellipse (cv::fitEllipse), whose centre is
// the disk's centre in camera pixels; its height above the reference plane and
// its depth are the medians over the disk's pixels. Of several candidates the
// largest round one wins.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "core/calib/reference_plane.h"

namespace procamsim {

struct DiskDetectorOptions {
  double min_rise_mm = 2.5;  // above the background
  int open_iterations = 1;   // 3x3 morphological opening passes
  double min_area_px = 15;
  double max_area_px = 20000;
  // Minor / major axis of a candidate's fitted ellipse (1 for a disk seen
  // head-on). Slivers along depth edges that flicker between the two frames
  // fall far below it. (Perimeter-based circularity is fooled by ragged edges.)
  double min_axis_ratio = 0.5;
  std::string Validate() const;
};

struct DiskDetection {
  cv::Point2d centre_px;  // ellipse centre
  cv::Size2d axes_px;     // full axes of the fitted ellipse
  double height_mm = 0;   // median height of the disk's pixels above the reference plane
  double depth_mm = 0;    // median planar depth of the disk's pixels
  int pixels = 0;
  Eigen::Vector3d PointInCamera(const CameraIntrinsics& k) const {
    return BackProject(k, centre_px.x, centre_px.y, depth_mm * 1e-3);
  }
};

// `before_mm` / `after_mm`: planar depth in mm (0 = invalid), e.g. AverageDepthMm.
std::optional<DiskDetection> DetectDisk(const cv::Mat1f& before_mm, const cv::Mat1f& after_mm,
                                        const CameraIntrinsics& k, const Plane& reference,
                                        const DiskDetectorOptions& options);

}  // namespace procamsim
