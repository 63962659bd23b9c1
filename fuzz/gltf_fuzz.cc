// glTF meshes (sim/gltf_mesh.h): LoadGltfMesh and LoadSkinnedGltf. Bad files
// throw AssetError, nothing else. An input that starts with the binary glTF
// magic is read as .glb, anything else as .gltf (JSON).
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz/fuzz_input.h"
#include "sim/gltf_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const std::string path = procamsim::fuzz::WriteInput(data, size, glb ? "mesh.glb" : "mesh.gltf");
  try {
    (void)procamsim::LoadGltfMesh(path);
  } catch (const procamsim::AssetError&) {
  }
  try {
    (void)procamsim::LoadSkinnedGltf(path);
  } catch (const procamsim::AssetError&) {
  }
  return 0;
}
