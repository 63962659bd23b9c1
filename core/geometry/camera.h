// Pinhole camera with Brown-Conrady distortion (OpenCV's k1 k2 p1 p2 k3 model).
// Camera frame is OpenCV's: x right, y down, z forward. Pixel centres are at
// integer coordinates (pixel (0,0) covers [-0.5, 0.5]^2).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

namespace procamsim {

struct BrownConrady {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool IsZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
  std::array<double, 5> AsArray() const { return {k1, k2, p1, p2, k3}; }
  // Normalized undistorted (x, y) -> normalized distorted.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;
  // Inverse of Distort by fixed-point iteration followed by Gauss-Newton polish;
  // exact to ~1e-12 for the distortion magnitudes of real lenses.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& xy_distorted) const;
};

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 580, fy = 580;
  double cx = 319.5, cy = 239.5;
  BrownConrady distortion;

  // Empty string if valid, otherwise what is wrong (for the options layer).
  std::string Validate() const;
  bool Check() const { return Validate().empty(); }

  // Point in camera frame (z > 0) -> distorted pixel coordinates.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;
  // Pixel -> ray direction in camera frame with z = 1 (undistorted).
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;
};

}  // namespace procamsim
