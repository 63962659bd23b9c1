// A parametric hand and forearm with the 21-landmark topology hand trackers
// use (0 wrist; 1-4 thumb CMC, MCP, IP, TIP; 5-8 index MCP, PIP, DIP, TIP;
// 9-12 middle; 13-16 ring; 17-20 pinky). Segments are rounded capsules with
// anatomical lengths and radii (adult male-ish proportions), scaled by a global
// `scale` (adult 1.0, child ~0.7). Joint angles come from named poses (point,
// flat, pinch, fist) blended by weights.
//
// Hand frame: origin at the wrist, +y along the middle finger (distal), +x
// towards the thumb side for a right hand (mirrored for a left one), +z out of
// the back of the hand (the palm faces -z).
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/pose.h"
#include "sim/scene.h"
#include "sim/skinned_mesh.h"

namespace procamsim {

enum class HandPose { kPoint, kFlat, kPinch, kFist };

struct HandOptions {
  bool right = true;
  double scale = 1.0;
  double finger_width_scale = 1.0;  // per-finger radii multiplier
  int capsule_segments = 24;        // tessellation around each capsule
  std::string Validate() const;
};

// Flexion per joint, radians: [finger][joint] for thumb (CMC, MCP, IP) and the
// four fingers (MCP, PIP, DIP), plus finger spread at the MCPs.
struct HandJoints {
  std::array<std::array<double, 3>, 5> flex{};
  std::array<double, 5> spread{};
  static HandJoints Of(HandPose pose);
  static HandJoints Blend(const std::map<HandPose, double>& weights);  // weights need not sum to 1
  // The same from weights indexed by HandPose (point, flat, pinch, fist), e.g. Timeline::WeightsAt.
  static HandJoints FromWeights(const std::vector<double>& weights);
};

struct HandModel {
  std::array<Eigen::Vector3d, 21> landmarks_in_hand;  // joint centres
  Eigen::Vector3d index_pad_in_hand;  // the skin point of the index tip that touches
  std::array<double, 21> radius_m{};  // capsule radius at each landmark
  // Orientation of each joint's frame (the bone leaving it points along its +y;
  // tips take their last bone's; the wrist is the hand frame): with the
  // landmark it is the joint's pose, which the skinned hand's skeleton follows.
  std::array<Eigen::Matrix3d, 21> joint_rotation_in_hand;
  // Capsules (pairs of landmark indices) the mesh is made of, forearm included.
  std::vector<std::pair<int, int>> bones;
  Eigen::Vector3d elbow_in_hand;  // forearm's far end
};

HandModel PoseHand(const HandOptions& options, const HandJoints& joints);

// The hand as a triangle mesh in world coordinates (object type kMesh).
SceneObject HandObject(int id, const HandOptions& options, const HandModel& model,
                       const Rigid3& world_from_hand, const Material& material);

// The joints' names in landmark order ("wrist", "thumb_cmc", ..., "pinky_tip").
const std::array<std::string, 21>& HandJointNames();
// Joint i's pose in the hand frame.
Rigid3 HandJointPose(const HandModel& model, int i);

// The same hand as a skinned mesh: the capsules of the flat pose bound to a
// 21-joint skeleton (named by HandJointNames, in the hand frame). Each finger
// bone follows its proximal joint, blending towards the parent joint over the
// first quarter of the bone (smooth knuckles); bones between landmarks that
// different joints move (the thumb-index web) blend linearly along their
// length. Posed by HandSkeletonPoses it matches PoseHand's capsules wherever
// a capsule is rigid (every fingertip). `procamsim make-hand` writes it as glTF.
SkinnedMesh MakeSkinnedHand(const HandOptions& options);
// Joint poses (hand frame) for a skinned mesh whose joints carry
// HandJointNames: `model`'s joint frames. Throws std::invalid_argument if a
// joint of the mesh is not one of those names.
std::vector<Eigen::Isometry3d> HandSkeletonPoses(const SkinnedMesh& mesh, const HandModel& model);

// A capsule between two points (tessellated): used for fingers and forearm.
TriangleMesh CapsuleMesh(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra, double rb,
                         int segments);

}  // namespace procamsim
