# libFuzzer targets (configure with -DPROCAMSIM_FUZZ=ON and clang; scripts/fuzz
# builds and runs them). Each links the loader's library; the glTF target also
# compiles tinygltf's implementation itself (Debian ships it as an
# uninstrumented shared library), so that coverage and ASan reach the parser.
function(procamsim_fuzzer name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_definitions(${name} PRIVATE PROCAMSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

procamsim_fuzzer(scenario_fuzz scenario_fuzz.cc procamsim_eval)
procamsim_fuzzer(golden_fuzz golden_fuzz.cc procamsim_eval)
procamsim_fuzzer(calibration_fuzz calibration_fuzz.cc procamsim_core)
procamsim_fuzzer(gltf_fuzz gltf_fuzz.cc procamsim_sim)
find_library(FUZZ_STB_LIBRARY stb REQUIRED)
target_sources(gltf_fuzz PRIVATE tinygltf_impl.cc)
target_include_directories(gltf_fuzz PRIVATE /usr/include/stb)
target_link_libraries(gltf_fuzz PRIVATE ${FUZZ_STB_LIBRARY})
