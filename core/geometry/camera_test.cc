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

// The same lens with thin-prism terms (a few tenths of a pixel at the corners).
CameraIntrinsics Prism() {
  CameraIntrinsics k = Distorted();
  k.distortion.s1 = 0.0015, k.distortion.s2 = -0.0008;
  k.distortion.s3 = -0.001, k.distortion.s4 = 0.0005;
  return k;
}

void ExpectProjectMatchesOpenCv(const CameraIntrinsics& k) {
  cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const std::vector<double> d = k.distortion.OpenCvCoefficients();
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

TEST(CameraTest, ProjectMatchesOpenCv) {
  const CameraIntrinsics k = Distorted();
  EXPECT_EQ(k.distortion.OpenCvCoefficients().size(), 5u);
  ExpectProjectMatchesOpenCv(k);
}

TEST(CameraTest, ThinPrismMatchesOpenCvsTwelveCoefficientModel) {
  const CameraIntrinsics k = Prism();
  ASSERT_EQ(k.distortion.OpenCvCoefficients().size(), 12u);
  ExpectProjectMatchesOpenCv(k);
  // The prism moves the corner pixel's ray by what s1 r^2 + s2 r^4 predicts.
  CameraIntrinsics plain = Distorted();
  const Eigen::Vector3d p(0.5, 0.35, 1.0);
  const double r2 = 0.5 * 0.5 + 0.35 * 0.35;
  const Eigen::Vector2d moved = k.Project(p) - plain.Project(p);
  EXPECT_NEAR(moved.x(), k.fx * r2 * (0.0015 - 0.0008 * r2), 1e-9);
  EXPECT_NEAR(moved.y(), k.fy * r2 * (-0.001 + 0.0005 * r2), 1e-9);
  EXPECT_GT(moved.norm(), 0.2);
}

void ExpectUnprojectInvertsProject(const CameraIntrinsics& k) {
  double worst = 0;
  for (int v = 0; v < k.height; v += 16)
    for (int u = 0; u < k.width; u += 16) {
      const Eigen::Vector3d ray = k.Unproject({double(u), double(v)});
      const Eigen::Vector2d back = k.Project(ray * 1.7);
      worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
    }
  EXPECT_LT(worst, 1e-8);
}

TEST(CameraTest, UnprojectInvertsProjectAcrossTheImage) {
  ExpectUnprojectInvertsProject(Distorted());
  ExpectUnprojectInvertsProject(Prism());
}

// Coefficients too strong to undistort (a tangential 0.5, a prism 0.5) are
// found over the image; the real lenses above are invertible.
TEST(CameraTest, InvertibleOverImageFindsLensesThatCannotBeUndistorted) {
  EXPECT_TRUE(Distorted().InvertibleOverImage());
  EXPECT_TRUE(Prism().InvertibleOverImage());
  EXPECT_TRUE(CameraIntrinsics().InvertibleOverImage());
  CameraIntrinsics k;
  k.distortion.p1 = 0.5;
  Eigen::Vector2d bad(-1, -1);
  EXPECT_FALSE(k.InvertibleOverImage(&bad));
  EXPECT_GE(bad.x(), 0);
  k.distortion.p1 = 0, k.distortion.s1 = 0.5;
  EXPECT_FALSE(k.InvertibleOverImage());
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
