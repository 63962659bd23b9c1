#include "core/geometry/pose.h"

#include <cmath>

namespace procamsim {

Rigid3 WorldFromCameraLookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                             const Eigen::Vector3d& up_hint) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d up = up_hint.normalized();
  if (std::abs(z.dot(up)) > 1 - 1e-9)
    up = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Rigid3 world_from_camera = Rigid3::Identity();
  world_from_camera.linear().col(0) = x;
  world_from_camera.linear().col(1) = y;
  world_from_camera.linear().col(2) = z;
  world_from_camera.translation() = eye;
  return world_from_camera;
}

Eigen::Matrix3d RotationFromEulerXyzDeg(const Eigen::Vector3d& a) {
  const Eigen::Vector3d r = a * (M_PI / 180.0);
  return (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace procamsim
