// The POI system's camera -> projector calibration (seed 000, section 3.4): an
// 11-parameter linear transform from a 3D camera point (x_C, y_C, z_C) to the
// projector pixel (x_P, y_P), i.e. a 3x4 projective map with its last entry
// fixed to 1, solved from >= 6 correspondences by least squares (QR), with
// Hartley normalization; optionally refined by Ceres on the geometric
// reprojection error with a robust (Huber) loss. If the camera points are
// (nearly) coplanar the system is degenerate off that plane: the fit reports it,
// and the rank-revealing QR leaves the undetermined direction at zero.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace procamsim {

struct DltOptions {
  bool hartley_normalize = true;
  bool refine = false;    // Ceres refinement of the geometric error
  double huber_px = 2.0;  // robust loss scale for the refinement
  double coplanar_ratio =
      1e-4;  // smallest / largest spread of the points below which they count as coplanar
  // Rank threshold of the (complete orthogonal) QR, relative to its largest pivot:
  // directions the points do not span (the height, for coplanar points) get
  // zero coefficients instead of ones fitted to noise.
  double rank_threshold = 1e-2;
  std::string Validate() const;
};

struct Dlt11 {
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Vector2d Apply(const Eigen::Vector3d& camera_point) const;
  // Empty if usable: finite, and of rank 3 (a projective map, not a collapse to a point or line).
  std::string Validate() const;
};

struct DltFit {
  Dlt11 dlt;
  double reproj_rms_px = 0;  // on the points it was fitted to
  double reproj_rms_px_dof =
      0;                     // the same corrected for the 11 fitted parameters (DofCorrectedRms)
  bool coplanar = false;     // the warning the paper gives
  double planarity = 0;      // smallest / largest eigenvalue of the points' scatter
};

// nullopt with fewer than 6 points or a singular system.
std::optional<DltFit> FitDlt11(const std::vector<Eigen::Vector3d>& camera_points,
                               const std::vector<Eigen::Vector2d>& projector_points,
                               const DltOptions& options);

// OpenCV FileStorage YAML with key "camera_to_projector_dlt" (3x4).
void SaveDlt(const std::string& path, const Dlt11& dlt);
Dlt11 LoadDlt(const std::string& path);  // throws std::runtime_error

}  // namespace procamsim
