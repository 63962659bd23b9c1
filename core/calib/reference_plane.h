// The reference plane of the POI system (seed 000, section 3.3): a depth frame
// of the empty surface is fitted with a plane by RANSAC; the plane, not the
// noisy frame, is then the background heights are measured from.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/geometry/frames.h"

namespace procamsim {

struct ReferencePlaneOptions {
  int iterations = 300;
  double inlier_threshold_mm = 4.0;
  int pixel_stride = 4;  // use every n-th pixel in each direction
  uint64_t seed = 1;     // RANSAC sampling is seeded: same frame, same plane
  std::string Validate() const;
};

// n . X = d in the camera frame (metres), n unit, d > 0: n points away from the
// camera, into the surface, so HeightM() is positive above it.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0;
  double HeightM(const Eigen::Vector3d& point_in_camera) const {
    return d - normal.dot(point_in_camera);
  }
};

// A point in the camera frame from a pixel and its planar depth (metres).
Eigen::Vector3d BackProject(const CameraIntrinsics& k, double u, double v, double depth_m);

// RANSAC plane + least-squares refit on the inliers; nullopt if too few valid pixels.
std::optional<Plane> FitReferencePlane(const DepthFrame& frame,
                                       const ReferencePlaneOptions& options,
                                       int* inliers = nullptr);

// Height above the plane (mm) per pixel; 0 where depth is invalid.
cv::Mat1f HeightMapMm(const DepthFrame& frame, const Plane& plane);
// The same from a float depth map in mm (0 = invalid), e.g. an average of frames.
cv::Mat1f HeightMapMm(const cv::Mat1f& depth_mm, const CameraIntrinsics& k, const Plane& plane);
// n . ray(u, v) per pixel (ray with z = 1): with it a pixel's height is
// d - depth * n.ray, one multiply-add; per-frame callers keep the table.
cv::Mat1f NormalDotRays(const CameraIntrinsics& k, const Plane& plane);
cv::Mat1f HeightMapMm(const DepthFrame& frame, const cv::Mat1f& normal_dot_rays,
                      const Plane& plane);
// The same for part of a frame: `depth_mm` and `normal_dot_rays` are views of the same pixels.
cv::Mat1f HeightMapMm(const cv::Mat1w& depth_mm, const cv::Mat1f& normal_dot_rays,
                      const Plane& plane);

// Per-pixel mean of the valid (non-zero) depths of several frames, in mm; 0 where none is valid.
cv::Mat1f AverageDepthMm(const std::vector<DepthFrame>& frames);

// The regenerated background: the planar depth (mm) the plane would give.
cv::Mat1f PlaneDepthMm(const CameraIntrinsics& k, const Plane& plane);

}  // namespace procamsim
