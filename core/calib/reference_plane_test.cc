#include "core/calib/reference_plane.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include "core/util/testing.h"

#include "core/util/random.h"

namespace procamsim {
namespace {

// A synthetic depth frame of the plane n.X = d with Gaussian noise and outliers.
DepthFrame PlaneFrame(const Eigen::Vector3d& n, double d, double noise_mm,
                      double outlier_fraction) {
  DepthFrame f;
  f.depth_mm.create(f.intrinsics.height, f.intrinsics.width);
  Rng rng(StreamKey(3, 0, "plane"));
  for (int v = 0; v < f.intrinsics.height; ++v)
    for (int u = 0; u < f.intrinsics.width; ++u) {
      const Eigen::Vector3d ray = f.intrinsics.Unproject({double(u), double(v)});
      double z = d / n.dot(ray) * 1e3 + rng.Normal(0, noise_mm);
      if (rng.Uniform() < outlier_fraction) z -= rng.Uniform(20, 300);  // clutter above the plane
      f.depth_mm(v, u) = uint16_t(std::lround(z));
    }
  return f;
}

TEST(ReferencePlaneTest, RecoversATiltedPlaneDespiteNoiseAndClutter) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1).normalized();
  const DepthFrame f = PlaneFrame(n, 1.1, 2.0, 0.2);
  int inliers = 0;
  const auto p = FitReferencePlane(f, {}, &inliers);
  ASSERT_TRUE(p);
  EXPECT_LT(std::acos(std::min(1.0, p->normal.dot(n))) * 180 / M_PI, 0.1);
  EXPECT_NEAR(p->d, 1.1, 1e-3);
  EXPECT_GT(inliers, 0.7 * (640 / 4) * (480 / 4));
  // Heights of the clean plane are ~0; the regenerated background is the plane.
  const cv::Mat1f bg = PlaneDepthMm(f.intrinsics, *p);
  const Eigen::Vector3d ray = f.intrinsics.Unproject({320, 240});
  EXPECT_NEAR(bg(240, 320), 1.1 / n.dot(ray) * 1e3, 1.0);
  const auto again = FitReferencePlane(f, {});  // seeded: the same answer
  EXPECT_EQ(again->normal, p->normal);
  EXPECT_EQ(again->d, p->d);
}

TEST(ReferencePlaneTest, HeightMapOfAPointAbove) {
  Plane q;  // z = 1 m in front of the camera
  q.normal = Eigen::Vector3d(0, 0, 1);
  q.d = 1.0;
  EXPECT_NEAR(q.HeightM({0, 0, 0.9}), 0.1, 1e-12);
  EXPECT_NEAR(q.HeightM({0.3, 0.1, 1.0}), 0.0, 1e-12);
  DepthFrame f;
  f.depth_mm = cv::Mat1w(480, 640, uint16_t(1000));
  f.depth_mm(240, 320) = 900;
  f.depth_mm(0, 0) = 0;
  const cv::Mat1f h = HeightMapMm(f, q);
  EXPECT_NEAR(h(240, 320), 100, 1e-3);
  EXPECT_NEAR(h(100, 100), 0, 1e-3);
  EXPECT_EQ(h(0, 0), 0);
}

}  // namespace
}  // namespace procamsim

namespace procamsim {
namespace {

TEST(ReferencePlaneTestOptions, BadOptionsThrowNamingTheField) {
  ReferencePlaneOptions o;
  o.pixel_stride = 0;
  ExpectThrowsNaming(
      [&] {
        FitReferencePlane(DepthFrame{cv::Mat1w(4, 4, uint16_t(1000)), 0, {}}, o);
      },
      "pixel_stride");
}

}  // namespace
}  // namespace procamsim
