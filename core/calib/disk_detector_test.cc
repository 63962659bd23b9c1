#include "core/calib/disk_detector.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include "core/util/testing.h"
#include <opencv2/imgproc.hpp>

namespace procamsim {
namespace {

// A flat floor at 1 m and, after, a disk of radius r px raised by `rise_mm` centred at (cx, cy).
TEST(DiskDetectorTest, FindsTheCentreAndHeightOfARaisedDisk) {
  CameraIntrinsics k;
  Plane floor;
  floor.normal = Eigen::Vector3d(0, 0, 1);
  floor.d = 1.0;
  const cv::Mat1f before = PlaneDepthMm(k, floor);
  cv::Mat1f after = before.clone();
  const double cx = 301.3, cy = 222.7, r = 9.0, rise = 20;
  for (int v = 0; v < after.rows; ++v)
    for (int u = 0; u < after.cols; ++u)
      if ((u - cx) * (u - cx) + (v - cy) * (v - cy) <= r * r) after(v, u) -= float(rise);
  const auto d = DetectDisk(before, after, k, floor, {});
  ASSERT_TRUE(d);
  EXPECT_NEAR(d->centre_px.x, cx, 0.2);
  EXPECT_NEAR(d->centre_px.y, cy, 0.2);
  EXPECT_NEAR(d->height_mm, rise, 0.5);
  EXPECT_NEAR(d->axes_px.width, 2 * r, 1.5);
  EXPECT_NEAR(d->depth_mm, 1000 - rise, 0.5);
  const Eigen::Vector3d p = d->PointInCamera(k);
  EXPECT_NEAR(p.z(), 0.98, 1e-3);
  // A long sliver that rose more (a flickering depth edge) does not win over the disk.
  cv::Mat1f sliver = after.clone();
  cv::rectangle(sliver, cv::Rect(100, 100, 200, 3), cv::Scalar(1000 - 50), cv::FILLED);
  const auto d2 = DetectDisk(before, sliver, k, floor, {});
  ASSERT_TRUE(d2);
  EXPECT_NEAR(d2->centre_px.x, cx, 0.2);
  // Nothing rose: nothing found.
  EXPECT_FALSE(DetectDisk(before, before, k, floor, {}));
  DiskDetectorOptions bad;
  bad.min_area_px = 0;
  EXPECT_FALSE(bad.Validate().empty());
}

}  // namespace
}  // namespace procamsim

namespace procamsim {
namespace {

TEST(DiskDetectorTestOptions, BadOptionsThrowNamingTheField) {
  DiskDetectorOptions o;
  o.min_rise_mm = 0;
  ExpectThrowsNaming(
      [&] {
        DetectDisk(cv::Mat1f(4, 4, 1.f), cv::Mat1f(4, 4, 1.f), CameraIntrinsics(), Plane(), o);
      },
      "min_rise_mm");
}

}  // namespace
}  // namespace procamsim
