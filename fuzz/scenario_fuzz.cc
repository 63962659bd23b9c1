// LoadScenario (eval/scenario.h): bad scenarios throw InputError, nothing else.
// The input is the scenario file; its directory has data/ with the files the
// seeds name (the POI rig's DLTs, a small mesh, a skinned hand, a texture), so
// mutations reach the mesh, texture, calibration_dlt and hand_gltf readers.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "eval/input_error.h"
#include "eval/scenario.h"
#include "fuzz/fuzz_input.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const fs::path src = PROCAMSIM_SOURCE_DIR;
  const fs::path data = procamsim::fuzz::ScratchDir() / "data";
  fs::create_directories(data);
  for (const auto& [name, target] :
       {std::pair{"poi_rig_dlt.yaml", src / "scenarios/data/poi_rig_dlt.yaml"},
        std::pair{"poi_rig_dlt_coplanar.yaml", src / "scenarios/data/poi_rig_dlt_coplanar.yaml"},
        std::pair{"mesh.gltf", src / "fuzz/data/mesh.gltf"},
        std::pair{"hand.glb", src / "fuzz/data/hand.glb"},
        std::pair{"texture.png", src / "fuzz/data/texture.png"}})
    fs::create_symlink(target, data / name);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = procamsim::fuzz::WriteInput(data, size, "scenario.yaml");
  try {
    (void)procamsim::LoadScenario(path);
  } catch (const procamsim::InputError&) {
  }
  return 0;
}
