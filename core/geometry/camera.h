// Pinhole camera with Brown-Conrady distortion (OpenCV's k1 k2 p1 p2 k3 model),
// plus OpenCV's thin-prism terms s1..s4 (a lens whose elements are slightly
// tilted or decentred; CALIB_THIN_PRISM_MODEL), which a five-coefficient
// calibration cannot fit.
// Camera frame is OpenCV's: x right, y down, z forward. Pixel centres are at
// integer coordinates (pixel (0,0) covers [-0.5, 0.5]^2).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace procamsim {

struct BrownConrady {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;  // thin prism: x += s1 r^2 + s2 r^4, y += s3 r^2 + s4 r^4
  bool HasThinPrism() const { return s1 != 0 || s2 != 0 || s3 != 0 || s4 != 0; }
  bool IsZero() const {
    return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0 && !HasThinPrism();
  }
  // The five coefficients of the usual model (the thin-prism terms left out).
  std::array<double, 5> AsArray() const { return {k1, k2, p1, p2, k3}; }
  // OpenCV's distortion vector for this lens: the five, or all twelve
  // (k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4, k4..k6 zero) when it has a thin prism.
  std::vector<double> OpenCvCoefficients() const;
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
  // True if Unproject inverts Project over the image (a grid of pixels every
  // few pixels, edges included, each back to within 1e-6 px): distortion
  // coefficients too strong for the lens to be undistorted fail. Else
  // `bad_pixel` (optional) gets the first pixel that does not come back.
  bool InvertibleOverImage(Eigen::Vector2d* bad_pixel = nullptr) const;
};

}  // namespace procamsim
