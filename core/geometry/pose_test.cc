#include "core/geometry/pose.h"

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(PoseTest, LookAtTopDownPutsTargetOnAxisAndUpInImageUp) {
  const Rigid3 world_from_camera = WorldFromCameraLookAt({0, 0, 1}, {0, 0, 0}, {0, 1, 0});
  const Rigid3 camera_from_world = world_from_camera.inverse();
  const Eigen::Vector3d target_in_camera = camera_from_world * Eigen::Vector3d(0, 0, 0);
  EXPECT_NEAR(target_in_camera.x(), 0, 1e-12);
  EXPECT_NEAR(target_in_camera.y(), 0, 1e-12);
  EXPECT_NEAR(target_in_camera.z(), 1, 1e-12);
  // World +y appears towards the top of the image (negative camera y).
  EXPECT_LT((camera_from_world * Eigen::Vector3d(0, 0.1, 0)).y(), 0);
  // World +x appears to the right.
  EXPECT_GT((camera_from_world * Eigen::Vector3d(0.1, 0, 0)).x(), 0);
  EXPECT_NEAR(world_from_camera.linear().determinant(), 1.0, 1e-12);
}

TEST(PoseTest, LookAtParallelHintStillGivesRotation) {
  const Rigid3 T = WorldFromCameraLookAt({0, 0, 0}, {0, 2, 0}, {0, 1, 0});
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  EXPECT_NEAR((T.linear().col(2) - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
}

TEST(PoseTest, EulerXyzOrder) {
  const Eigen::Matrix3d R = RotationFromEulerXyzDeg({90, 0, 90});
  // X first: y -> z, then Z: z stays z.
  EXPECT_NEAR((R * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  // x stays x under X, then Z by 90 maps x -> y.
  EXPECT_NEAR((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace procamsim
