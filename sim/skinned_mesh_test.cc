#include "sim/skinned_mesh.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "sim/gltf_mesh.h"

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
  const std::string path =
      (std::filesystem::temp_directory_path() / ("procamsim_skin_" + std::to_string(::getpid()) + ".gltf")).string();
  SaveSkinnedGltf(m, path);
  const SkinnedMesh r = LoadSkinnedGltf(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.joint_names, m.joint_names);
  EXPECT_EQ(r.parent, m.parent);
  std::vector<Eigen::Isometry3d> pose = r.BindPoses();
  pose[1] = pose[1] * Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitX());
  const TriangleMesh a = r.Pose(pose), b = m.Pose(pose);
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_LT((a.vertices[i] - b.vertices[i]).norm(), 1e-6);
  EXPECT_THROW(LoadSkinnedGltf(path), AssetError);  // gone
}

}  // namespace
}  // namespace procamsim
