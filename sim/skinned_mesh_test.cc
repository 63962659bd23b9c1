#include "sim/skinned_mesh.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "sim/gltf_mesh.h"
#include "sim/hand.h"

namespace procamsim {
namespace {

// Two joints along +y: a root at the origin and a child 1 m up; a strip of
// vertices bound to the root, to the child, and half to each.
SkinnedMesh TwoBones() {
  SkinnedMesh m;
  m.joint_names = {"root", "child"};
  m.parent = {-1, 0};
  m.bind_local = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d(Eigen::Translation3d(0, 1, 0))};
  for (const auto& g : m.BindPoses()) m.inverse_bind.push_back(g.inverse());
  m.bind.vertices = {{0, 0, 0}, {0, 0.5f, 0}, {0, 1, 0}, {0, 2, 0}};
  m.bind.triangles = {{0, 1, 2}, {1, 2, 3}};
  m.joints = {{0, 0, 0, 0}, {0, 1, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}};
  m.weights = {{1, 0, 0, 0}, {0.5f, 0.5f, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}};
  return m;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("procamsim_skin_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// The float32 sum of a vertex's weights added in slot order, as the Khronos
// validator adds them.
float Float32Sum(const std::array<float, 4>& w) {
  float s = 0;
  for (float x : w) s += x;
  return s;
}

// What glTF (and the Khronos validator) asks of one vertex's influences: no
// joint twice with non-zero weight, joint 0 where the weight is 0, no
// negative weight, and the float32 sum 1 (within 1e-6 here).
void ExpectGltfInfluences(const std::array<uint16_t, 4>& j, const std::array<float, 4>& w,
                          const std::string& what) {
  std::set<uint16_t> used;
  for (int k = 0; k < 4; ++k) {
    EXPECT_GE(w[k], 0.f) << what;
    if (w[k] != 0) {
      EXPECT_TRUE(used.insert(j[k]).second) << what << ": joint " << j[k] << " twice";
    } else {
      EXPECT_EQ(j[k], 0) << what << ": zero weight on joint " << j[k];
    }
  }
  EXPECT_NEAR(Float32Sum(w), 1.0, 1e-6) << what;
}

// JOINTS_0 (unsigned short) and WEIGHTS_0 (float) exactly as stored in the
// file SaveSkinnedGltf wrote, read with tinygltf (not through the loader,
// which renormalizes).
void ExpectFileInfluencesAreGltf(const std::string& path) {
  tinygltf::Model model;
  tinygltf::TinyGLTF io;
  std::string err, warn;
  const bool binary = path.size() > 4 && path.substr(path.size() - 4) == ".glb";
  ASSERT_TRUE(binary ? io.LoadBinaryFromFile(&model, &err, &warn, path)
                     : io.LoadASCIIFromFile(&model, &err, &warn, path))
      << err;
  ASSERT_EQ(model.meshes.size(), 1u);
  const auto& prim = model.meshes[0].primitives.at(0);
  const auto& ja = model.accessors.at(prim.attributes.at("JOINTS_0"));
  const auto& wa = model.accessors.at(prim.attributes.at("WEIGHTS_0"));
  ASSERT_EQ(ja.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  ASSERT_EQ(wa.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  ASSERT_EQ(ja.count, wa.count);
  const auto& jv = model.bufferViews.at(ja.bufferView);
  const auto& wv = model.bufferViews.at(wa.bufferView);
  ASSERT_TRUE(jv.byteStride == 0 && wv.byteStride == 0);
  const unsigned char* jd = model.buffers.at(jv.buffer).data.data() + jv.byteOffset + ja.byteOffset;
  const unsigned char* wd = model.buffers.at(wv.buffer).data.data() + wv.byteOffset + wa.byteOffset;
  for (size_t i = 0; i < ja.count; ++i) {
    std::array<uint16_t, 4> j;
    std::array<float, 4> w;
    std::memcpy(j.data(), jd + 8 * i, 8);
    std::memcpy(w.data(), wd + 16 * i, 16);
    ExpectGltfInfluences(j, w, path + " vertex " + std::to_string(i));
    if (::testing::Test::HasFailure()) return;  // one vertex's report is enough
  }
  for (const auto& n : model.nodes) {
    ASSERT_TRUE(n.rotation.empty() || n.rotation.size() == 4u);
    double norm2 = 0;
    for (double c : n.rotation) {
      EXPECT_TRUE(c >= -1 && c <= 1) << n.name << " rotation component " << c;
      EXPECT_EQ(c, double(float(c))) << n.name << ": not float-rounded";
      norm2 += c * c;
    }
    if (!n.rotation.empty()) {
      EXPECT_NEAR(std::sqrt(norm2), 1, 1e-6) << n.name;
    }
  }
}

// Loaded influences: weights sum to 1 within 1e-6, no duplicate joint with
// non-zero weight.
void ExpectLoadedInfluences(const SkinnedMesh& m, const std::string& what) {
  for (size_t i = 0; i < m.weights.size(); ++i) {
    double sum = 0;
    std::set<uint16_t> used;
    for (int k = 0; k < 4; ++k) {
      sum += m.weights[i][k];
      if (m.weights[i][k] != 0) {
        EXPECT_TRUE(used.insert(m.joints[i][k]).second) << what << " vertex " << i;
      }
    }
    EXPECT_NEAR(sum, 1, 1e-6) << what << " vertex " << i;
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(SkinnedMeshTest, NormalizeInfluencesMergesDuplicatesAndSumsToOneInFloat) {
  std::array<uint16_t, 4> j = {3, 3, 5, 7};
  std::array<float, 4> w = {0.25f, 0.25f, 0.5f, 0};
  NormalizeInfluences(j, w);
  EXPECT_EQ(j, (std::array<uint16_t, 4>{3, 5, 0, 0}));
  EXPECT_EQ(w, (std::array<float, 4>{0.5f, 0.5f, 0, 0}));
  j = {0, 2, 0, 0},
  w = {0, 1, 0, 0};  // the zero weight's slot goes, the influence moves to the front
  NormalizeInfluences(j, w);
  EXPECT_EQ(j, (std::array<uint16_t, 4>{2, 0, 0, 0}));
  EXPECT_EQ(w, (std::array<float, 4>{1, 0, 0, 0}));
  j = {0, 0, 0, 0}, w = {0, 0, 0, 0};  // nothing to normalize: left for Validate to refuse
  NormalizeInfluences(j, w);
  EXPECT_EQ(w, (std::array<float, 4>{0, 0, 0, 0}));
  // Random weights on random (possibly repeated) joints: the float32 sum in
  // slot order is exactly 1 for one or two influences, within a float step of
  // 1 for more (the validator allows 2e-7 per influence), and each weight is
  // within a few float steps of its share.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> joint(0, 5), zero(0, 3);
  for (int trial = 0; trial < 100000; ++trial) {
    std::array<uint16_t, 4> jj;
    std::array<float, 4> ww;
    double total = 0;
    for (int k = 0; k < 4; ++k) {
      jj[k] = uint16_t(joint(rng));
      ww[k] = zero(rng) == 0 ? 0.f : float(u(rng) * (trial % 2 ? 1 : 1e-3));
      total += ww[k];
    }
    if (total == 0) continue;
    std::map<int, double> share;
    for (int k = 0; k < 4; ++k) share[jj[k]] += ww[k] / total;
    NormalizeInfluences(jj, ww);
    ExpectGltfInfluences(jj, ww, "trial " + std::to_string(trial));
    const int used = int(std::count_if(ww.begin(), ww.end(), [](float x) { return x != 0; }));
    if (used <= 2) {
      ASSERT_EQ(Float32Sum(ww), 1.f) << "trial " << trial;
    } else {
      ASSERT_LE(std::abs(Float32Sum(ww) - 1.f), 1.2e-7f) << "trial " << trial;
    }
    for (int k = 0; k < 4; ++k) {
      if (ww[k] != 0) {
        ASSERT_NEAR(ww[k], share[jj[k]], 3e-7) << "trial " << trial;
      }
    }
  }
}

TEST(SkinnedMeshTest, LinearBlendSkinningByHand) {
  const SkinnedMesh m = TwoBones();
  ASSERT_EQ(m.Validate(), "");
  // Bend the child 90 deg about z at its joint.
  std::vector<Eigen::Isometry3d> pose = m.BindPoses();
  pose[1] = Eigen::Translation3d(0, 1, 0) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  const TriangleMesh out = m.Pose(pose);
  EXPECT_LT((out.vertices[0] - Eigen::Vector3f(0, 0, 0)).norm(), 1e-6);
  EXPECT_LT((out.vertices[2] - Eigen::Vector3f(0, 1, 0)).norm(), 1e-6);  // the joint itself stays
  EXPECT_LT((out.vertices[3] - Eigen::Vector3f(-1, 1, 0)).norm(), 1e-6);
  // Half root (stays at (0, 0.5)), half child ((0.5, 1) after the bend).
  EXPECT_LT((out.vertices[1] - Eigen::Vector3f(0.25f, 0.75f, 0)).norm(), 1e-6);
  EXPECT_EQ(out.triangles.size(), 2u);
}

TEST(SkinnedMeshTest, ValidateNamesTheProblem) {
  SkinnedMesh m = TwoBones();
  m.weights[1] = {0.5f, 0.4f, 0, 0};
  EXPECT_EQ(m.Validate(), "vertex weights do not sum to 1");
  m = TwoBones();
  m.parent = {1, -1};
  EXPECT_NE(m.Validate().find("before its parent"), std::string::npos);
  m = TwoBones();
  m.joints[3] = {7, 0, 0, 0};
  EXPECT_NE(m.Validate().find("past the skin's joints"), std::string::npos);
}

TEST(SkinnedMeshTest, GltfRoundTripAndPosedAgreement) {
  const SkinnedMesh m = TwoBones();
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("procamsim_skin_" + std::to_string(::getpid()) + ".gltf"))
                               .string();
  SaveSkinnedGltf(m, path);
  const SkinnedMesh r = LoadSkinnedGltf(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.joint_names, m.joint_names);
  EXPECT_EQ(r.parent, m.parent);
  std::vector<Eigen::Isometry3d> pose = r.BindPoses();
  pose[1] = pose[1] * Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitX());
  const TriangleMesh a = r.Pose(pose), b = m.Pose(pose);
  for (size_t i = 0; i < a.vertices.size(); ++i)
    EXPECT_LT((a.vertices[i] - b.vertices[i]).norm(), 1e-6);
  EXPECT_THROW(LoadSkinnedGltf(path), AssetError);  // gone
}

// Influences in a non-glTF form (a joint twice, zero weight on joint 1, a sum
// a little off 1) are written in glTF form and skin the same.
TEST(SkinnedMeshTest, GltfWriterStoresInfluencesInGltfForm) {
  SkinnedMesh m = TwoBones();
  m.joints = {{0, 0, 1, 0}, {1, 0, 1, 0}, {0, 1, 0, 0}, {1, 1, 1, 1}};
  m.weights = {{0.6f, 0.4f, 0, 0},
               {0.1f, 0.3f, 0.6001f, 0},
               {0.7f, 0.3f, 0, 0},
               {0.25f, 0.25f, 0.25f, 0.25f}};
  ASSERT_EQ(m.Validate(), "");
  for (const std::string ext : {".glb", ".gltf"}) {
    const std::string path = TempPath("messy" + ext);
    SaveSkinnedGltf(m, path);
    ExpectFileInfluencesAreGltf(path);
    const SkinnedMesh r = LoadSkinnedGltf(path);
    std::filesystem::remove(path);
    ExpectLoadedInfluences(r, ext);
    EXPECT_EQ(r.joints[0], (std::array<uint16_t, 4>{0, 0, 0, 0}));
    EXPECT_EQ(r.weights[0], (std::array<float, 4>{1, 0, 0, 0}));
    EXPECT_EQ(r.joints[1], (std::array<uint16_t, 4>{1, 0, 0, 0}));
    EXPECT_NEAR(r.weights[1][0], 0.7001 / 1.0001, 1e-7);
    std::vector<Eigen::Isometry3d> pose = r.BindPoses();
    pose[1] = pose[1] * Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitX());
    const TriangleMesh a = r.Pose(pose), b = m.Pose(pose);
    // m's own weights sum to 1.0001 at vertex 1: compare with them rescaled.
    for (size_t i = 0; i < a.vertices.size(); ++i) {
      float sum = 0;
      for (float w : m.weights[i]) sum += w;
      EXPECT_LT((a.vertices[i] - b.vertices[i] / sum).norm(), 1e-6) << ext << " vertex " << i;
    }
  }
}

// make-hand's asset, right and left, child-sized, wide fingers, coarse and
// fine: JOINTS_0 / WEIGHTS_0 and the joint rotations in the file are in glTF
// form, and so are the influences read back.
TEST(SkinnedMeshTest, SkinnedHandFilesHaveGltfInfluences) {
  struct Case {
    bool right;
    double scale, width;
    int segments;
  };
  for (const Case& c : {Case{true, 1, 1, 24}, Case{false, 1, 1, 24}, Case{true, 0.7, 1, 24},
                        Case{true, 1, 1.5, 24}, Case{true, 1, 1, 6}, Case{false, 0.7, 1.5, 64}}) {
    HandOptions o;
    o.right = c.right, o.scale = c.scale, o.finger_width_scale = c.width,
    o.capsule_segments = c.segments;
    const SkinnedMesh made = MakeSkinnedHand(o);
    ASSERT_EQ(made.Validate(), "");
    for (size_t i = 0; i < made.joints.size(); ++i)
      ExpectGltfInfluences(made.joints[i], made.weights[i], "made");
    for (const std::string ext : {".glb", ".gltf"}) {
      const std::string path = TempPath("hand" + ext);
      SaveSkinnedGltf(made, path);
      SCOPED_TRACE(std::string(c.right ? "right" : "left") + " scale " + std::to_string(c.scale) +
                   " width " + std::to_string(c.width) + " segments " + std::to_string(c.segments) +
                   " " + ext);
      ExpectFileInfluencesAreGltf(path);
      const SkinnedMesh r = LoadSkinnedGltf(path);
      std::filesystem::remove(path);
      ExpectLoadedInfluences(r, ext);
      if (::testing::Test::HasFailure()) return;
    }
  }
}

}  // namespace
}  // namespace procamsim
