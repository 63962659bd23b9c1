#include "core/geometry/camera.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace procamsim {
namespace {

CameraIntrinsics Distorted() {
  CameraIntrinsics k;
  k.distortion = {0.12, -0.25, 0.001, -0.0015, 0.08};
  return k;
}

TEST(CameraTest, ProjectMatchesOpenCv) {
  const CameraIntrinsics k = Distorted();
  cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  std::vector<double> d = {k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2,
                           k.distortion.k3};
  std::vector<cv::Point3d> pts = {
      {0.1, -0.2, 1.0}, {-0.4, 0.3, 1.5}, {0.0, 0.0, 2.0}, {0.5, 0.35, 1.1}};
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, d, ref);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d p = k.Project({pts[i].x, pts[i].y, pts[i].z});
    EXPECT_NEAR(p.x(), ref[i].x, 1e-9);
    EXPECT_NEAR(p.y(), ref[i].y, 1e-9);
  }
}

TEST(CameraTest, UnprojectInvertsProjectAcrossTheImage) {
  const CameraIntrinsics k = Distorted();
  double worst = 0;
  for (int v = 0; v < k.height; v += 16)
    for (int u = 0; u < k.width; u += 16) {
      const Eigen::Vector3d ray = k.Unproject({double(u), double(v)});
      const Eigen::Vector2d back = k.Project(ray * 1.7);
      worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
    }
  EXPECT_LT(worst, 1e-8);
}

TEST(CameraTest, ValidationRejectsBadValues) {
  CameraIntrinsics k;
  EXPECT_TRUE(k.Check());
  k.fx = -1;
  EXPECT_FALSE(k.Check());
  k.fx = 580;
  k.width = 0;
  EXPECT_FALSE(k.Check());
  k.width = 640;
  k.distortion.k1 = std::nan("");
  EXPECT_FALSE(k.Check());
}

}  // namespace
}  // namespace procamsim
