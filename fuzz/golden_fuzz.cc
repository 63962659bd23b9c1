// LoadGolden (eval/golden.h): bad files throw InputError, nothing else.
#include <cstddef>
#include <cstdint>

#include "eval/golden.h"
#include "eval/input_error.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = procamsim::fuzz::WriteInput(data, size, "golden.json");
  try {
    const procamsim::Golden g = procamsim::LoadGolden(path);
    (void)procamsim::Compare(g, {});
  } catch (const procamsim::InputError&) {
  }
  return 0;
}
