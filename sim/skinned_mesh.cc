#include "sim/skinned_mesh.h"

#include <cmath>

namespace procamsim {

std::vector<Eigen::Isometry3d> SkinnedMesh::BindPoses() const {
  std::vector<Eigen::Isometry3d> g(bind_local.size());
  // Parents come first in a valid skeleton (Validate), so one pass composes.
  for (size_t j = 0; j < g.size(); ++j)
    g[j] = parent[j] < 0 ? bind_local[j] : g[parent[j]] * bind_local[j];
  return g;
}

TriangleMesh SkinnedMesh::Pose(const std::vector<Eigen::Isometry3d>& joint_poses) const {
  std::vector<Eigen::Matrix<float, 3, 4>> skin(joint_poses.size());
  for (size_t j = 0; j < skin.size(); ++j)
    skin[j] = (joint_poses[j] * inverse_bind[j]).matrix().topRows<3>().cast<float>();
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

void NormalizeInfluences(std::array<uint16_t, 4>& joints, std::array<float, 4>& weights) {
  for (float w : weights)
    if (!(w >= 0) || !std::isfinite(w)) return;
  // Merge duplicates into their first slot and compact the non-zero influences to the front.
  std::array<uint16_t, 4> j{};
  std::array<float, 4> w{};
  int n = 0;
  for (int k = 0; k < 4; ++k) {
    if (weights[k] == 0) continue;
    int m = 0;
    while (m < n && j[m] != joints[k]) ++m;
    if (m == n) j[n] = joints[k], w[n] = 0, ++n;
    w[m] += weights[k];
  }
  if (n == 0) return;
  double sum = 0;
  for (int k = 0; k < n; ++k) sum += w[k];
  int largest = 0;
  for (int k = 0; k < n; ++k) {
    w[k] = float(w[k] / sum);
    if (w[k] > w[largest]) largest = k;
  }
  // The largest takes the remainder; then the float nearest that whose float32
  // sum in slot order is 1 (within 8 float steps). With one or two influences
  // the remainder itself gives exactly 1; with three or four a sum of exactly 1
  // may not exist: then the nearest sum is kept (one float step from 1 at most
  // in SkinnedMeshTest's random trials, well within the validator's tolerance).
  auto sum_error = [&](float wl) {
    w[largest] = wl;
    float s = 0;
    for (int k = 0; k < n; ++k) s += w[k];
    return std::abs(s - 1.f);
  };
  double rest = 0;
  for (int k = 0; k < n; ++k)
    if (k != largest) rest += w[k];
  const float base = float(1.0 - rest);
  float best = base, best_err = sum_error(base);
  float up = base, down = base;
  for (int step = 1; step <= 8 && best_err > 0; ++step) {
    up = std::nextafter(up, 2.f), down = std::nextafter(down, 0.f);
    for (float c : {up, down}) {
      const float err = sum_error(c);
      if (err < best_err) best_err = err, best = c;
    }
  }
  w[largest] = best;
  joints = j, weights = w;
}

void SkinnedMesh::NormalizeInfluences() {
  for (size_t i = 0; i < joints.size() && i < weights.size(); ++i)
    procamsim::NormalizeInfluences(joints[i], weights[i]);
}

int SkinnedMesh::JointIndex(const std::string& name) const {
  for (size_t j = 0; j < joint_names.size(); ++j)
    if (joint_names[j] == name) return int(j);
  return -1;
}

std::string SkinnedMesh::Validate() const {
  const size_t n = joint_names.size();
  if (n == 0) return "no joints";
  if (parent.size() != n || bind_local.size() != n || inverse_bind.size() != n)
    return "joint arrays differ in size";
  for (size_t j = 0; j < n; ++j)
    if (parent[j] >= int(j)) return "joint " + joint_names[j] + " comes before its parent";
  if (joints.size() != bind.vertices.size() || weights.size() != bind.vertices.size())
    return "every vertex needs 4 joints and 4 weights";
  for (size_t i = 0; i < joints.size(); ++i) {
    float sum = 0;
    for (int k = 0; k < 4; ++k) {
      if (weights[i][k] < 0 || !std::isfinite(weights[i][k]))
        return "negative or non-finite weight";
      if (weights[i][k] > 0 && joints[i][k] >= n)
        return "vertex weight on a joint index past the skin's joints";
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
