// Rigid transforms named by frames: `world_from_camera * point_in_camera = point_in_world`.
#pragma once

#include <Eigen/Geometry>

namespace procamsim {

using Rigid3 = Eigen::Isometry3d;

// Pose of an OpenCV-convention camera (x right, y down, z forward) at `eye`
// looking at `target`; image "up" is as close to `up_hint` as possible. If the
// hint is parallel to the view direction, a perpendicular one is chosen
// deterministically.
Rigid3 WorldFromCameraLookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                             const Eigen::Vector3d& up_hint = Eigen::Vector3d::UnitY());

// Rotation from XYZ Euler angles in degrees, applied X first: R = Rz * Ry * Rx.
Eigen::Matrix3d RotationFromEulerXyzDeg(const Eigen::Vector3d& angles_deg);

}  // namespace procamsim
