cmake_minimum_required(VERSION 3.25)
project(procamsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# scripts/test --sanitize: AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/).
option(PROCAMSIM_SANITIZE "build with -fsanitize=address,undefined" OFF)
if(PROCAMSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Tests whose only assertion is that two runs agree (thread count, ROI) run the
  # work once under the sanitizers: memory errors show in one run, and the
  # agreement itself is checked by the same tests in the normal build.
  add_compile_definitions(PROCAMSIM_SANITIZED=1)
  # Eigen stops trusting glibc's 16-byte-aligned malloc under __SANITIZE_ADDRESS__
  # and switches to its own offset allocations, while Debian's libceres was built
  # trusting it: an Eigen matrix resized by our copy of an Eigen template and freed
  # inside Ceres was a bad free (AddressSanitizer, Covariance::GetCovarianceBlock,
  # once procam_calibration.cc instantiated dynamic matrices). Tell our code what
  # libceres assumes (true here: ASan's malloc aligns to 16, Eigen's default).
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# LLVM's linker (Debian's lld, installed by scripts/setup) when the compiler
# takes it: linking a sanitized test took 4.20 s with GNU ld and 0.97 s with
# lld here, a normal one 0.96 s and 0.16 s (about 50 test binaries a build).
option(PROCAMSIM_LLD "link with lld (-fuse-ld=lld) when the compiler accepts it" ON)
if(PROCAMSIM_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX -fuse-ld=lld PROCAMSIM_HAVE_LLD)
  if(PROCAMSIM_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)  # gcc 12 -Wrestrict false positives in std::string
endif()

# libFuzzer targets (fuzz/, scripts/fuzz): clang only, in a build dir of their
# own (build-fuzz). Every target is instrumented for coverage with ASan and
# UBSan (UB is fatal); unit tests and benchmarks are not built there.
option(PROCAMSIM_FUZZ "Build the libFuzzer targets in fuzz/ (clang; skips tests and benchmarks)" OFF)
if(PROCAMSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PROCAMSIM_FUZZ needs clang (configure with CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d photo aruco structured_light)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(Ceres REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

enable_testing()
include(GoogleTest)

# Precompiled headers. Parsing the third-party headers (Eigen, OpenCV, nlohmann
# json, gtest, the standard library) took most of every translation unit's
# compile time here: 8-14 s of 15-20 s. Two header sets are compiled once, one
# for the libraries and the tool, one for the tests, and every target reuses
# them (same flags and definitions as the targets: the pch targets link what
# procamsim_core links). -Winvalid-pch names any unit that could not use it.
option(PROCAMSIM_PCH "compile the heavy third-party headers once (precompiled headers)" ON)
set(PROCAMSIM_PCH_HEADERS
    <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdio> <cstdlib> <cstring>
    <filesystem> <fstream> <functional> <map> <memory> <mutex> <optional> <set> <sstream>
    <stdexcept> <string> <string_view> <thread> <utility> <vector>
    <Eigen/Core> <Eigen/Dense> <Eigen/Geometry> <opencv2/core.hpp> <opencv2/imgproc.hpp>
    <nlohmann/json.hpp>)
if(PROCAMSIM_PCH AND NOT PROCAMSIM_FUZZ)
  foreach(kind lib test)
    add_library(procamsim_pch_${kind} OBJECT cmake/pch.cc)
    target_include_directories(procamsim_pch_${kind} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(procamsim_pch_${kind} PRIVATE Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres
                          nlohmann_json::nlohmann_json)
    target_compile_options(procamsim_pch_${kind} PRIVATE -Winvalid-pch)
  endforeach()
  target_precompile_headers(procamsim_pch_lib PRIVATE ${PROCAMSIM_PCH_HEADERS})
  target_link_libraries(procamsim_pch_test PRIVATE GTest::gtest)
  target_precompile_headers(procamsim_pch_test PRIVATE ${PROCAMSIM_PCH_HEADERS} <gtest/gtest.h>)
endif()
# procamsim_use_pch(<target> lib|test)
function(procamsim_use_pch target kind)
  if(TARGET procamsim_pch_${kind})
    target_precompile_headers(${target} REUSE_FROM procamsim_pch_${kind})
    target_compile_options(${target} PRIVATE -Winvalid-pch)
  endif()
endfunction()

# A test binary beside its code: tests/<name with / as _>.
function(procamsim_test_binary name src)
  string(REPLACE "/" "_" target ${name})
  add_executable(${target} ${src})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  procamsim_use_pch(${target} test)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
endfunction()

# procamsim_test(<dir/name> <source> <libs...>): registers e.g. "geometry/camera_test".
function(procamsim_test name src)
  if(PROCAMSIM_FUZZ)
    return()
  endif()
  procamsim_test_binary(${name} ${src} ${ARGN})
  string(REPLACE "/" "_" target ${name})
  add_test(NAME ${name} COMMAND ${target} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endfunction()

# procamsim_test_sanitized_filter(<dir/name> <source> <gtest filter> <libs...>):
# as procamsim_test, but under the sanitizers only the tests the filter names
# (the reason goes in a comment at the call).
function(procamsim_test_sanitized_filter name src filter)
  if(PROCAMSIM_FUZZ)
    return()
  endif()
  if(NOT PROCAMSIM_SANITIZE)
    procamsim_test(${name} ${src} ${ARGN})
    return()
  endif()
  procamsim_test_binary(${name} ${src} ${ARGN})
  string(REPLACE "/" "_" target ${name})
  add_test(NAME ${name} COMMAND ${target} --gtest_filter=${filter} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endfunction()

# A long test binary as two ctest entries, so that ctest -j2 can run its
# halves side by side: name/1 runs the tests `first` (a gtest filter) names,
# name/2 all the others (a test added later lands there, never nowhere).
function(procamsim_test_in_two name src first)
  if(PROCAMSIM_FUZZ)
    return()
  endif()
  procamsim_test_binary(${name} ${src} ${ARGN})
  string(REPLACE "/" "_" target ${name})
  add_test(NAME ${name}/1 COMMAND ${target} --gtest_filter=${first} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  add_test(NAME ${name}/2 COMMAND ${target} --gtest_filter=-${first} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endfunction()

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(eval)
if(PROCAMSIM_FUZZ)
  add_subdirectory(fuzz)
elseif(NOT PROCAMSIM_SANITIZE)  # benchmarks under sanitizers measure the sanitizer
  add_subdirectory(bench)
endif()

# `cmake --install build --prefix P`: headers, libraries, the procamsim tool
# and a procamsimConfig.cmake, so that a separate project can
# find_package(procamsim) and link procamsim::procamsim_eval
# (examples/cpp_detector registers its own touch detector that way).
if(NOT PROCAMSIM_FUZZ)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS procamsim_core procamsim_sim procamsim_eval procamsim EXPORT procamsimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  foreach(dir core sim eval)
    install(DIRECTORY ${dir}/ DESTINATION include/procamsim/${dir} FILES_MATCHING PATTERN "*.h"
            PATTERN "*_test*" EXCLUDE)
  endforeach()
  install(EXPORT procamsimTargets NAMESPACE procamsim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/procamsim)
  configure_package_config_file(cmake/procamsimConfig.cmake.in ${CMAKE_BINARY_DIR}/procamsimConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/procamsim)
  write_basic_package_version_file(${CMAKE_BINARY_DIR}/procamsimConfigVersion.cmake VERSION 0.1.0
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_BINARY_DIR}/procamsimConfig.cmake ${CMAKE_BINARY_DIR}/procamsimConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/procamsim)
endif()
