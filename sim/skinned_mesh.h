// Skinned triangle meshes (glTF 2.0 skins) posed by linear blend skinning:
// each vertex v moves to sum_k w_k * G_{j_k} * B_{j_k} * v, where G_j is joint
// j's pose (in the skeleton's root frame) and B_j its inverse bind matrix.
// Posing is the four-weight sum itself (tinygltf reads files, it does not skin).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/scene.h"

namespace procamsim {

struct SkinnedMesh {
  TriangleMesh bind;                            // vertices in the bind pose
  std::vector<std::array<uint16_t, 4>> joints;  // per vertex: skin joint indices
  std::vector<std::array<float, 4>> weights;    // per vertex: weights (sum 1)
  // The skeleton, one entry per skin joint: name, parent (skin joint index, -1
  // for a root), pose relative to the parent in the bind pose (a root's is
  // relative to the skeleton's root frame), inverse bind matrix.
  std::vector<std::string> joint_names;
  std::vector<int> parent;
  std::vector<Eigen::Isometry3d> bind_local;
  std::vector<Eigen::Isometry3d> inverse_bind;

  // Joint poses in the root frame for the bind pose (parents composed).
  std::vector<Eigen::Isometry3d> BindPoses() const;
  // The mesh with joint j at `joint_poses[j]` (root frame).
  TriangleMesh Pose(const std::vector<Eigen::Isometry3d>& joint_poses) const;
  int JointIndex(const std::string& name) const;  // -1 if absent
  std::string Validate() const;                   // empty if consistent
  // Every vertex's influences in canonical glTF form (NormalizeInfluences).
  void NormalizeInfluences();
};

// One vertex's four skin influences in the form the glTF 2.0 spec asks for and
// the Khronos validator checks: duplicate joint indices merged (their weights
// added), the non-zero influences first (in their order of appearance), unused
// slots joint 0 with weight 0, and the weights rescaled in float so that their
// float32 sum, added in slot order as the validator adds them, is 1 (the
// rounding remainder goes on the largest weight; exactly 1 for one or two
// influences, within a float step of it for more). Linear blend skinning gives
// the same result up to float rounding. Weights that are all zero, negative or
// non-finite are left as they are (SkinnedMesh::Validate rejects them).
void NormalizeInfluences(std::array<uint16_t, 4>& joints, std::array<float, 4>& weights);

// glTF reading and writing: sim/gltf_mesh.h.

}  // namespace procamsim
