#include "sim/gltf_mesh.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "sim/hand.h"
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

// A two-level hierarchy: parent translates, child rotates 90 deg about z and
// scales by 2, mesh on the child; plus an unreferenced node that must be ignored.
TEST(GltfMeshTest, NodeHierarchyComposesParentAndChild) {
  const std::string one = TempPath("one.glb");
  SaveGltfMesh(MakeBox(1, {0.2, 0.2, 0.2}, {0, 0, 0}).WorldTriangles(), one);
  tinygltf::Model model;
  tinygltf::TinyGLTF io;
  std::string err, warn;
  ASSERT_TRUE(io.LoadBinaryFromFile(&model, &err, &warn, one));
  tinygltf::Node child = model.nodes[0];
  child.translation.clear();
  child.scale = {2, 2, 2};
  child.rotation = {0, 0, std::sin(M_PI / 4), std::cos(M_PI / 4)};  // xyzw
  tinygltf::Node parent;
  parent.translation = {1, 0, 0};
  parent.children = {1};
  tinygltf::Node stray = model.nodes[0];  // not in the scene
  stray.translation = {100, 0, 0};
  model.nodes = {parent, child, stray};
  model.scenes[0].nodes = {0};
  const std::string path = TempPath("tree.gltf");
  ASSERT_TRUE(io.WriteGltfSceneToFile(&model, path, true, true, true, false));
  const TriangleMesh m = LoadGltfMesh(path);
  const TriangleMesh box = MakeBox(1, {0.2, 0.2, 0.2}, {0, 0, 0}).WorldTriangles();
  ASSERT_EQ(m.vertices.size(), box.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3f b = box.vertices[i];
    const Eigen::Vector3f expect(1 - 2 * b.y(), 2 * b.x(), 2 * b.z());
    EXPECT_NEAR((m.vertices[i] - expect).norm(), 0, 1e-5);
  }
  std::filesystem::remove(one);
  std::filesystem::remove(path);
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

// Fuzz finding (gltf_fuzz): an attribute naming a missing accessor threw
// std::out_of_range (accessors.at) instead of AssetError.
TEST(GltfMeshTest, MissingAccessorIsAssetError) {
  const std::string path = TempPath("missing_accessor.gltf");
  std::ofstream(path)
      << R"({"asset":{"version":""},"nodes":[{"mesh":0,"":[]}],"meshes":[{"primitives":[{"attributes":{"POSITION":5}}]}]})";
  try {
    LoadGltfMesh(path);
    FAIL();
  } catch (const AssetError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": POSITION refers to accessor 5, which does not exist (0 accessors)");
  }
  // The same for a skinned mesh's JOINTS_0 and inverseBindMatrices (tinygltf itself refuses bad
  // indices).
  const std::string skinned = TempPath("missing_accessor_skinned.gltf");
  HandOptions hand;
  hand.capsule_segments = 6;
  SaveSkinnedGltf(MakeSkinnedHand(hand), skinned);
  for (const char* key : {"JOINTS_0", "inverseBindMatrices"}) {
    tinygltf::Model model;
    tinygltf::TinyGLTF io;
    std::string err, warn;
    ASSERT_TRUE(io.LoadASCIIFromFile(&model, &err, &warn, skinned));
    if (std::string(key) == "JOINTS_0") model.meshes[0].primitives[0].attributes["JOINTS_0"] = 99;
    if (std::string(key) == "inverseBindMatrices") model.skins[0].inverseBindMatrices = 99;
    ASSERT_TRUE(io.WriteGltfSceneToFile(&model, path, true, true, true, false));
    try {
      LoadSkinnedGltf(path);
      ADD_FAILURE() << key;
    } catch (const AssetError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(key) + " refers to accessor 99"),
                std::string::npos)
          << e.what();
    }
  }
  std::filesystem::remove(path);
  std::filesystem::remove(skinned);
}

// Found reviewing tinygltf's image path for gltf_fuzz: images were decoded
// (stb_image), allocating what their headers claim: a 3 MB .gltf with four
// 12000x12000 PNGs of zeros took 2.9 GB. They are not decoded now: this
// 66-byte PNG claiming 16000x16000 RGBA (1 GB) used to fail the load.
TEST(GltfMeshTest, ImagesAreNotDecoded) {
  const std::string path = TempPath("claimed_image.gltf");
  std::ofstream(path)
      << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":4,"material":0}]}],)"
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0.1,0.1,0]},)"
         R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
         R"("buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAzczMPQAAAAAAAAAAAAAAAM3MzD0AAAAAAAABAAIAAAA="}],)"
         R"("materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],"textures":[{"source":0}],)"
         R"("images":[{"uri":"data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAPoAAAD6ACAYAAABBft/eAAAACUlEQVR4nGMAAAABAAFe/335AAAAAElFTkSuQmCC"}]})";
  const TriangleMesh m = LoadGltfMesh(path);
  EXPECT_EQ(m.vertices.size(), 3u);
  EXPECT_EQ(m.triangles.size(), 1u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace procamsim
