#include "sim/motion.h"

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(MotionTest, MinJerkProfile) {
  EXPECT_EQ(MinJerk(0), 0);
  EXPECT_EQ(MinJerk(1), 1);
  EXPECT_NEAR(MinJerk(0.5), 0.5, 1e-12);
  // Zero velocity at the ends, peak 1.875 in the middle.
  const double h = 1e-6;
  EXPECT_NEAR((MinJerk(h) - MinJerk(0)) / h, 0, 1e-5);
  EXPECT_NEAR((MinJerk(0.5 + h) - MinJerk(0.5 - h)) / (2 * h), 1.875, 1e-6);
}

TEST(MotionTest, TimelinePassesThroughKeyframesAndFindsContact) {
  const Timeline t({{0.0, {0, 0, 0.1}}, {0.4, {0, 0, 0.0}}, {0.6, {0, 0, 0.0}}, {1.0, {0, 0, 0.1}}});
  EXPECT_NEAR(t.PositionAt(-1).z(), 0.1, 1e-12);
  EXPECT_NEAR(t.PositionAt(0.2).z(), 0.05, 1e-12);
  EXPECT_NEAR(t.PositionAt(0.5).z(), 0.0, 1e-12);
  EXPECT_NEAR(t.PositionAt(2).z(), 0.1, 1e-12);
  // Height within 1 mm: 0.1 * (1 - MinJerk(s)) = 0.001, s by bisection, t = 0.4 s.
  double lo = 0, hi = 1;
  for (int i = 0; i < 60; ++i) (MinJerk((lo + hi) / 2) < 0.99 ? lo : hi) = (lo + hi) / 2;
  const double down = t.FirstTime([](const Eigen::Vector3d& p) { return p.z() <= 0.001; }, 0, 1e-4);
  EXPECT_NEAR(down, 0.4 * hi, 1.1e-4);
}

}  // namespace
}  // namespace procamsim
