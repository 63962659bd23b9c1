#include "core/geometry/camera.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>

namespace procamsim {

Eigen::Vector2d BrownConrady::Distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + r2 * (s1 + r2 * s2),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + r2 * (s3 + r2 * s4)};
}

std::vector<double> BrownConrady::OpenCvCoefficients() const {
  if (!HasThinPrism()) return {k1, k2, p1, p2, k3};
  return {k1, k2, p1, p2, k3, 0, 0, 0, s1, s2, s3, s4};
}

Eigen::Vector2d BrownConrady::Undistort(const Eigen::Vector2d& xy_d) const {
  if (IsZero()) return xy_d;
  Eigen::Vector2d xy = xy_d;
  // Fixed-point start (what cv::undistortPoints does), then Newton steps with a
  // numeric Jacobian to reach machine precision.
  for (int i = 0; i < 20; ++i) {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + r2 * (s1 + r2 * s2);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + r2 * (s3 + r2 * s4);
    xy = {(xy_d.x() - dx) / radial, (xy_d.y() - dy) / radial};
  }
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector2d r = Distort(xy) - xy_d;
    if (r.norm() < 1e-15) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) =
        (Distort(xy + Eigen::Vector2d(h, 0)) - Distort(xy - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) =
        (Distort(xy + Eigen::Vector2d(0, h)) - Distort(xy - Eigen::Vector2d(0, h))) / (2 * h);
    xy -= J.partialPivLu().solve(r);
  }
  return xy;
}

std::string CameraIntrinsics::Validate() const {
  std::ostringstream e;
  auto finite = [](double v) { return std::isfinite(v); };
  if (width <= 0 || height <= 0)
    e << "resolution must be positive (got " << width << "x" << height << ")";
  else if (!finite(fx) || !finite(fy) || fx <= 0 || fy <= 0)
    e << "focal length must be a positive finite number of pixels";
  else if (!finite(cx) || !finite(cy))
    e << "principal point must be finite";
  else {
    for (double k : distortion.OpenCvCoefficients())
      if (!finite(k)) {
        e << "distortion coefficients must be finite";
        break;
      }
  }
  return e.str();
}

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d xy = distortion.Distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return {fx * xy.x() + cx, fy * xy.y() + cy};
}

Eigen::Vector3d CameraIntrinsics::Unproject(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d xy =
      distortion.Undistort(Eigen::Vector2d((px.x() - cx) / fx, (px.y() - cy) / fy));
  return {xy.x(), xy.y(), 1.0};
}

bool CameraIntrinsics::InvertibleOverImage(Eigen::Vector2d* bad_pixel) const {
  if (distortion.IsZero()) return true;
  const int step = std::max(4, std::max(width, height) / 256);
  auto back = [&](int u, int v) {
    const Eigen::Vector2d px(u, v);
    const Eigen::Vector3d ray = Unproject(px);
    if (!ray.allFinite()) return false;
    const Eigen::Vector2d q = Project(ray);
    return q.allFinite() && (q - px).norm() < 1e-6;
  };
  for (int v = 0;; v = std::min(v + step, height - 1)) {
    for (int u = 0;; u = std::min(u + step, width - 1)) {
      if (!back(u, v)) {
        if (bad_pixel) *bad_pixel = Eigen::Vector2d(u, v);
        return false;
      }
      if (u == width - 1) break;
    }
    if (v == height - 1) break;
  }
  return true;
}

}  // namespace procamsim
