// glTF 2.0 (.gltf / .glb) triangle meshes via tinygltf. Node transforms of the
// default scene are honoured (matrix or TRS, composed down the hierarchy).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "sim/scene.h"
#include "sim/skinned_mesh.h"

namespace procamsim {

// A missing, unreadable or unsupported asset. The message names the file.
struct AssetError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// All triangle primitives of the default scene, in the glTF's root frame (metres),
// at most `max_triangles` of them (counted before they are built). `files`
// (if given) gets the external files the asset read (its buffers), whose
// bytes the mesh depends on as much as on the asset's.
inline constexpr size_t kMaxGltfTriangles = 20000000;
TriangleMesh LoadGltfMesh(const std::string& path, size_t max_triangles = kMaxGltfTriangles,
                          std::vector<std::string>* files = nullptr);

// Writes `mesh` as a single-node glTF (binary if the path ends in .glb), with
// `node_translation` / `node_scale` stored as the node's TRS.
void SaveGltfMesh(const TriangleMesh& mesh, const std::string& path,
                  const Eigen::Vector3d& node_translation = Eigen::Vector3d::Zero(),
                  double node_scale = 1.0);

// The first skinned mesh node of the default scene (POSITION, JOINTS_0 as
// unsigned byte/short, WEIGHTS_0 as float or normalized byte/short, indices).
// Throws AssetError (naming the file) for missing, corrupt or unskinned files.
SkinnedMesh LoadSkinnedGltf(const std::string& path, std::vector<std::string>* files = nullptr);
// Writes `mesh` as glTF (binary if the path ends in .glb): one skinned mesh
// node and the joint node hierarchy in its bind pose.
void SaveSkinnedGltf(const SkinnedMesh& mesh, const std::string& path);
// The same, binary (.glb) or text (.gltf) whatever the path's extension.
void SaveSkinnedGltf(const SkinnedMesh& mesh, const std::string& path, bool binary);
// asset.generator of every glTF procamsim writes (how it recognises its own files).
inline constexpr const char* kGltfSignature = "procamsim";

}  // namespace procamsim
