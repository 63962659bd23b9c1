#include "sim/gltf_mesh.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "sim/test_scenes.h"

namespace procamsim {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("procamsim_gltf_test_" + name)).string();
}

TEST(GltfMeshTest, RoundTripHonoursNodeTransform) {
  const TriangleMesh box = MakeBox(1, {0.2, 0.2, 0.2}, {0, 0, 0}).WorldTriangles();
  for (const std::string ext : {".glb", ".gltf"}) {
    const std::string path = TempPath("box" + ext);
    SaveGltfMesh(box, path, Eigen::Vector3d(1, 2, 3), 0.5);
    const TriangleMesh m = LoadGltfMesh(path);
    ASSERT_EQ(m.size(), box.size());
    ASSERT_EQ(m.vertices.size(), box.vertices.size());
    for (size_t i = 0; i < m.vertices.size(); ++i) {
      const Eigen::Vector3f expect = box.vertices[i] * 0.5f + Eigen::Vector3f(1, 2, 3);
      EXPECT_NEAR((m.vertices[i] - expect).norm(), 0, 1e-6) << ext;
    }
    std::filesystem::remove(path);
  }
}

TEST(GltfMeshTest, MissingAndCorruptFilesThrowNamingTheFile) {
  const std::string missing = TempPath("does_not_exist.glb");
  try {
    LoadGltfMesh(missing);
    FAIL();
  } catch (const AssetError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos);
  }
  const std::string corrupt = TempPath("corrupt.gltf");
  std::ofstream(corrupt) << "{ \"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {";
  EXPECT_THROW(LoadGltfMesh(corrupt), AssetError);
  // Truncated binary: header claims more bytes than are there.
  const TriangleMesh box = MakeBox(1, {0.2, 0.2, 0.2}, {0, 0, 0}).WorldTriangles();
  const std::string glb = TempPath("trunc.glb");
  SaveGltfMesh(box, glb);
  std::filesystem::resize_file(glb, std::filesystem::file_size(glb) / 2);
  EXPECT_THROW(LoadGltfMesh(glb), AssetError);
  std::filesystem::remove(corrupt);
  std::filesystem::remove(glb);
}

}  // namespace
}  // namespace procamsim
