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
  const Timeline t(
      {{0.0, {0, 0, 0.1}}, {0.4, {0, 0, 0.0}}, {0.6, {0, 0, 0.0}}, {1.0, {0, 0, 0.1}}});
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

TEST(MotionTest, OrientationAndWeightsFollowTheSameProfile) {
  Keyframe a, b;
  a.t_s = 0, b.t_s = 2;
  a.orientation = Eigen::Quaterniond::Identity();
  b.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  a.weights = {1, 0}, b.weights = {0, 1};
  const Timeline t({b, a});  // any order
  // At a quarter of the time the rotation has covered MinJerk(0.25) of its 90 deg, about z.
  const Eigen::AngleAxisd q(t.OrientationAt(0.5));
  EXPECT_NEAR(q.angle(), M_PI / 2 * MinJerk(0.25), 1e-9);
  EXPECT_NEAR(std::abs(q.axis().z()), 1, 1e-9);
  EXPECT_NEAR(t.WeightsAt(0.5)[1], MinJerk(0.25), 1e-12);
  EXPECT_NEAR(t.WeightsAt(0.5)[0] + t.WeightsAt(0.5)[1], 1, 1e-12);
  EXPECT_EQ(t.WeightsAt(5), b.weights);
  EXPECT_NEAR(
      (t.PoseAt(1).linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d(1, 1, 0).normalized())
          .norm(),
      0, 1e-9);
  // Keys must agree on the number of weights.
  Keyframe c;
  c.t_s = 3;
  EXPECT_THROW(Timeline({a, c}), std::invalid_argument);
  EXPECT_THROW(Timeline({}), std::invalid_argument);
}

}  // namespace
}  // namespace procamsim
