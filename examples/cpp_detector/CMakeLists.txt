# A user's own touch detector against an installed procamsim, with no change
# to procamsim: find_package, implement TouchDetector, register, RunCli.
#   cmake --install build --prefix P
#   cmake -S examples/cpp_detector -B B -DCMAKE_PREFIX_PATH=P && cmake --build B
#   B/my_procamsim run examples/cpp_detector/poi_click_band.yaml --out OUT
cmake_minimum_required(VERSION 3.25)
project(my_detector LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(procamsim 0.1 REQUIRED)

add_executable(my_procamsim main.cc band_detector.cc)
target_link_libraries(my_procamsim PRIVATE procamsim::procamsim_eval)
