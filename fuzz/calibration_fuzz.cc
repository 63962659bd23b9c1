// Saved calibrations, OpenCV FileStorage YAML: LoadDlt (core/calib/dlt.h),
// LoadHomography (core/calib/aruco_homography.h), both through LoadMatrixYaml
// (core/util/matrix_io.h). Bad files throw std::runtime_error, nothing else.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "core/calib/aruco_homography.h"
#include "core/calib/dlt.h"
#include "core/util/matrix_io.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = procamsim::fuzz::WriteInput(data, size, "calibration.yaml");
  try {
    const procamsim::Dlt11 d = procamsim::LoadDlt(path);
    (void)d.Validate();  // what a scenario's calibration_dlt does with it
  } catch (const std::runtime_error&) {
  }
  try {
    (void)procamsim::LoadHomography(path);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
