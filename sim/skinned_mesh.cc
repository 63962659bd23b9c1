#include "sim/skinned_mesh.h"

#include <cmath>

namespace procamsim {

std::vector<Eigen::Isometry3d> SkinnedMesh::BindPoses() const {
  std::vector<Eigen::Isometry3d> g(bind_local.size());
  // Parents come first in a valid skeleton (Validate), so one pass composes.
  for (size_t j = 0; j < g.size(); ++j) g[j] = parent[j] < 0 ? bind_local[j] : g[parent[j]] * bind_local[j];
  return g;
}

TriangleMesh SkinnedMesh::Pose(const std::vector<Eigen::Isometry3d>& joint_poses) const {
  std::vector<Eigen::Matrix<float, 3, 4>> skin(joint_poses.size());
  for (size_t j = 0; j < skin.size(); ++j) skin[j] = (joint_poses[j] * inverse_bind[j]).matrix().topRows<3>().cast<float>();
  TriangleMesh out;
  out.triangles = bind.triangles;
  out.vertices.resize(bind.vertices.size());
  for (size_t i = 0; i < bind.vertices.size(); ++i) {
    const Eigen::Vector4f v(bind.vertices[i].x(), bind.vertices[i].y(), bind.vertices[i].z(), 1.f);
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    for (int k = 0; k < 4; ++k)
      if (weights[i][k] != 0.f) p += weights[i][k] * (skin[joints[i][k]] * v);
    out.vertices[i] = p;
  }
  return out;
}

int SkinnedMesh::JointIndex(const std::string& name) const {
  for (size_t j = 0; j < joint_names.size(); ++j)
    if (joint_names[j] == name) return int(j);
  return -1;
}

std::string SkinnedMesh::Validate() const {
  const size_t n = joint_names.size();
  if (n == 0) return "no joints";
  if (parent.size() != n || bind_local.size() != n || inverse_bind.size() != n) return "joint arrays differ in size";
  for (size_t j = 0; j < n; ++j)
    if (parent[j] >= int(j)) return "joint " + joint_names[j] + " comes before its parent";
  if (joints.size() != bind.vertices.size() || weights.size() != bind.vertices.size())
    return "every vertex needs 4 joints and 4 weights";
  for (size_t i = 0; i < joints.size(); ++i) {
    float sum = 0;
    for (int k = 0; k < 4; ++k) {
      if (weights[i][k] < 0 || !std::isfinite(weights[i][k])) return "negative or non-finite weight";
      if (weights[i][k] > 0 && joints[i][k] >= n) return "vertex weight on a joint index past the skin's joints";
      sum += weights[i][k];
    }
    if (std::abs(sum - 1.f) > 1e-3f) return "vertex weights do not sum to 1";
  }
  for (const auto& t : bind.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || size_t(t[k]) >= bind.vertices.size()) return "triangle index out of range";
  return "";
}

}  // namespace procamsim
