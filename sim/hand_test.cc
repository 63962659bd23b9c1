#include "sim/hand.h"

#include <gtest/gtest.h>

#include "sim/raytracer.h"

namespace procamsim {
namespace {

TEST(HandTest, FlatHandHasAnatomicalLengthsAndScales) {
  const HandModel adult = PoseHand({}, HandJoints::Of(HandPose::kFlat));
  // Index MCP -> TIP along +y: 45 + 26 + 22 mm.
  EXPECT_NEAR((adult.landmarks_in_hand[8] - adult.landmarks_in_hand[5]).norm(), 0.093, 1e-9);
  EXPECT_GT(adult.landmarks_in_hand[8].y(), 0.18);
  // The thumb is on the +x side of a right hand, on the -x side of a left one.
  EXPECT_GT(adult.landmarks_in_hand[4].x(), 0.04);
  HandOptions left;
  left.right = false;
  EXPECT_LT(PoseHand(left, HandJoints::Of(HandPose::kFlat)).landmarks_in_hand[4].x(), -0.04);
  HandOptions child;
  child.scale = 0.7;
  const HandModel small = PoseHand(child, HandJoints::Of(HandPose::kFlat));
  for (int i = 0; i < 21; ++i) EXPECT_NEAR(small.landmarks_in_hand[i].norm(), 0.7 * adult.landmarks_in_hand[i].norm(), 1e-9);
  EXPECT_NEAR(small.radius_m[8], 0.7 * adult.radius_m[8], 1e-12);
}

TEST(HandTest, PosesCurlTheRightFingers) {
  const HandModel point = PoseHand({}, HandJoints::Of(HandPose::kPoint));
  const HandModel fist = PoseHand({}, HandJoints::Of(HandPose::kFist));
  const HandModel pinch = PoseHand({}, HandJoints::Of(HandPose::kPinch));
  // Pointing: the index reaches far, the middle finger is curled back towards the palm.
  EXPECT_GT(point.landmarks_in_hand[8].y(), 0.18);
  EXPECT_LT(point.landmarks_in_hand[12].y(), 0.13);
  EXPECT_LT(point.landmarks_in_hand[12].z(), -0.02);
  EXPECT_LT(fist.landmarks_in_hand[8].y(), 0.13);
  // Pinch brings thumb and index tips closer than in the flat hand.
  const HandModel flat = PoseHand({}, HandJoints::Of(HandPose::kFlat));
  EXPECT_LT((pinch.landmarks_in_hand[4] - pinch.landmarks_in_hand[8]).norm(),
            0.6 * (flat.landmarks_in_hand[4] - flat.landmarks_in_hand[8]).norm());
  // Blending halfway lands halfway.
  const HandJoints half = HandJoints::Blend({{HandPose::kFlat, 1}, {HandPose::kFist, 1}});
  EXPECT_NEAR(half.flex[1][1], HandJoints::Of(HandPose::kFist).flex[1][1] / 2, 1e-12);
}

TEST(HandTest, MeshSurfaceSitsOnTheCapsules) {
  // Palm down (palm faces -z) 0.3 m above the origin; a ray straight down onto
  // the index pad meets the skin at the tip centre minus its radius... from
  // above we see the nail side: centre + radius.
  const HandOptions o;
  const HandModel h = PoseHand(o, HandJoints::Of(HandPose::kFlat));
  Rigid3 world_from_hand = Rigid3::Identity();
  world_from_hand.translation() = Eigen::Vector3d(0, 0, 0.3);
  Scene s;
  s.objects.push_back(HandObject(5, o, h, world_from_hand, Material()));
  const RayTracer tracer(s);
  const Eigen::Vector3d tip = world_from_hand * h.landmarks_in_hand[8];
  RayTracer::Hit hit;
  ASSERT_TRUE(tracer.Intersect(tip + Eigen::Vector3d(0, 0, 1), -Eigen::Vector3d::UnitZ(), &hit));
  EXPECT_EQ(hit.object_id, 5);
  EXPECT_NEAR(1 - hit.distance_m, h.radius_m[8], 3e-4);  // tessellation of 24 around: < 0.1 mm chord error
  // The pad point is the lowest point of the tip, a radius below its centre.
  EXPECT_NEAR((h.landmarks_in_hand[8] - h.index_pad_in_hand).norm(), h.radius_m[8], 1e-12);
  EXPECT_LT(h.index_pad_in_hand.z(), h.landmarks_in_hand[8].z());
}

}  // namespace
}  // namespace procamsim
