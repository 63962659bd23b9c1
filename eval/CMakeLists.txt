add_library(procamsim_eval
  yaml_reader.cc
  quiet.cc
  scenario.cc
  progress.cc
  metrics.cc
  depth_accuracy.cc
  depth_validation.cc
  aruco_experiments.cc
  calib_dlt.cc
  calib_procam.cc
  calib_procam_graycode.cc
  external_detector.cc
  protocol_child.cc
  external_landmarks.cc
  hand_realism.cc
  landmark_model.cc
  pinch_click.cc
  touch_detectors.cc
  latency_chain.cc
  poi_click.cc
  tabletop_common.cc
  tabletop_fingertips.cc
  tabletop_heightmap.cc
  tabletop_highlight.cc
  output.cc
  golden.cc
  experiment.cc
  registry.cc
  frame_cache.cc
  sweep.cc
  report.cc
  cli.cc)
procamsim_use_pch(procamsim_eval lib)
find_library(STB_LIBRARY stb REQUIRED)
find_package(ZLIB REQUIRED)
target_include_directories(procamsim_eval PRIVATE /usr/include/stb)
target_link_libraries(procamsim_eval PRIVATE ${STB_LIBRARY} ZLIB::ZLIB)
target_link_libraries(procamsim_eval PUBLIC procamsim_sim procamsim_core yaml-cpp nlohmann_json::nlohmann_json CLI11::CLI11)

add_executable(procamsim main.cc)
procamsim_use_pch(procamsim lib)
target_link_libraries(procamsim PRIVATE procamsim_eval)

procamsim_test(eval/yaml_reader_test yaml_reader_test.cc procamsim_eval)
procamsim_test(eval/scenario_test scenario_test.cc procamsim_eval)
procamsim_test(eval/progress_test progress_test.cc procamsim_eval)
procamsim_test(eval/experiment_test experiment_test.cc procamsim_eval)
procamsim_test(eval/metrics_test metrics_test.cc procamsim_eval)
procamsim_test(eval/aruco_experiments_test aruco_experiments_test.cc procamsim_eval)
# Under the sanitizers, the tests that reach a code path no other one here
# does: ideal depth, a pose changing every frame, drags, render, kinect_v1
# with the Wilson baseline and the event log's scoring, the skinned glTF
# hand, near misses' curves. Left to the normal build: tilted approaches,
# the thread and ROI agreements, the DLT, Wilson on ideal depth (the same
# paths, other numbers; the DLT runs sanitized in determinism_test's
# poi_click_calibrated). All of it took 841.55 s and 1152.01 s in two
# halves here, the longest jobs of CI, which then ran past its 5400 s. In
# the normal build 71.5 s here since Small() stopped running
# poi_click_paper's 50 drags (395 s in two halves before).
procamsim_test_sanitized_filter(eval/poi_click_test poi_click_test.cc
  "PoiClickTest.IdealDepthClicksEveryTouch*:PoiClickTest.IdealDepthClicksWithAPose*:PoiClickTest.IdealDepthTracksDrags:PoiClickTest.RenderShows*:PoiClickTest.ScoringRuns*:PoiClickTest.Skinned*:PoiClickTest.NearMisses*:PoiClickTest.HalfClick*:PoiClickTest.OffsetCorrection*"
  procamsim_eval)
# Not under the sanitizers (400 s there): its code paths (the chain, the
# observer's CaptureOver, reacting users) run under them in determinism_test's
# poi_latency run and in poi_click_test; its agreements are checked here.
if(NOT PROCAMSIM_SANITIZE)
  procamsim_test(eval/poi_click_latency_test poi_click_latency_test.cc procamsim_eval)
endif()
procamsim_test(eval/latency_chain_test latency_chain_test.cc procamsim_eval)
procamsim_test(eval/calib_procam_test calib_procam_test.cc procamsim_eval)
procamsim_test(eval/calib_procam_graycode_test calib_procam_graycode_test.cc procamsim_eval)
procamsim_test(eval/calib_dlt_test calib_dlt_test.cc procamsim_eval)
procamsim_test(eval/depth_accuracy_test depth_accuracy_test.cc procamsim_eval)
procamsim_test(eval/depth_validation_test depth_validation_test.cc procamsim_eval)
procamsim_test(eval/golden_test golden_test.cc procamsim_eval)
procamsim_test(eval/output_test output_test.cc procamsim_eval)
procamsim_test(eval/cli_test cli_test.cc procamsim_eval)
procamsim_test(eval/sweep_test sweep_test.cc procamsim_eval)
procamsim_test(eval/frame_cache_test frame_cache_test.cc procamsim_eval)
procamsim_test(eval/report_test report_test.cc procamsim_eval)
# The report opened in headless chromium (puppeteer-core from build/node), and
# a sweep killed and resumed: in the normal build only (the code they drive
# runs sanitized in eval/report_test and eval/sweep_test; CI's sanitized ctest
# is packed to its time limit).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(NOT PROCAMSIM_SANITIZE)
  add_test(NAME eval/report_browser_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test $<TARGET_FILE:procamsim>
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  add_test(NAME eval/sweep_kill_test COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_kill_test.py $<TARGET_FILE:procamsim>)
endif()
procamsim_test(eval/quiet_test quiet_test.cc procamsim_eval)
# One test per shipped scenario, in two ctest entries: the POI scenarios, and the others.
if(PROCAMSIM_SANITIZE)
  # Under the sanitizers only the POI scenarios (159.23 s here): the others
  # took 1124.87 s sanitized, and each of their experiments runs sanitized in
  # its own test (aruco_experiments, calib_procam, calib_dlt, depth_accuracy,
  # depth_validation, pinch_click, hand_realism, external_landmarks).
  procamsim_test_binary(eval/determinism_test determinism_test.cc procamsim_eval)
  add_test(NAME eval/determinism_test/1 COMMAND eval_determinism_test "--gtest_filter=*/poi_*"
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
else()
  procamsim_test_in_two(eval/determinism_test determinism_test.cc "*/poi_*" procamsim_eval)
endif()
procamsim_test(eval/registry_test registry_test.cc procamsim_eval)
procamsim_test(eval/protocol_child_test protocol_child_test.cc procamsim_eval)
procamsim_test(eval/external_landmarks_test external_landmarks_test.cc procamsim_eval)
procamsim_test(eval/hand_realism_test hand_realism_test.cc procamsim_eval)
procamsim_test(eval/tabletop_common_test tabletop_common_test.cc procamsim_eval)
# Under the sanitizers without the app-calibration test (60 s there, 2 s in
# the normal build): the calibration it runs (CalibProcamRunner::Calibrate,
# the held board's renders and detection, the bundle) runs sanitized in
# eval/calib_procam_test; its chain of poses is checked in the normal build.
procamsim_test_sanitized_filter(eval/tabletop_highlight_test tabletop_highlight_test.cc
  "-TabletopHighlight.TheAppsOwnCalibration*" procamsim_eval)
procamsim_test(eval/tabletop_heightmap_test tabletop_heightmap_test.cc procamsim_eval)
procamsim_test(eval/tabletop_fingertips_test tabletop_fingertips_test.cc procamsim_eval)

# make-hand's glTF through the Khronos validator (node + npm gltf-validator,
# installed by scripts/setup into build/node; the test fails if they are missing).
add_test(NAME gltf/make_hand_validator
         COMMAND ${CMAKE_SOURCE_DIR}/scripts/gltf_make_hand_test $<TARGET_FILE:procamsim>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# The CLI as a user meets it (python3 drives the real binary): 100+ bad inputs
# (exit 2, one diagnostic line, directory untouched) and SIGKILL at random
# moments of run / render, inside the commit step too.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME eval/bad_input_catalogue
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_catalogue_test.py $<TARGET_FILE:procamsim>)
# (4 kills instead of 20 under the sanitizers, where each run is ~8x slower
# and 10 took 254 s: a killed process reports nothing, and rounds 0-3 still
# kill `run` inside the commit and while working, `render` while the replaced
# result is removed and inside the commit, and rerun each over what was left.)
if(PROCAMSIM_SANITIZE)
  set(PROCAMSIM_KILLS 4)
else()
  set(PROCAMSIM_KILLS 20)
endif()
# A real single-node Slurm (scripts/slurm/local_cluster): a 4-task array and the
# merge job give the bytes of a one-process sweep. Only where Slurm and munge
# are installed (scripts/setup --with-slurm) and ctest runs as root (slurmd).
find_program(PROCAMSIM_SLURMCTLD slurmctld PATHS /usr/sbin)
find_program(PROCAMSIM_MUNGED munged PATHS /usr/sbin)
execute_process(COMMAND id -u OUTPUT_VARIABLE PROCAMSIM_UID OUTPUT_STRIP_TRAILING_WHITESPACE)
if(PROCAMSIM_SLURMCTLD AND PROCAMSIM_MUNGED AND PROCAMSIM_UID STREQUAL "0" AND NOT PROCAMSIM_SANITIZE)
  add_test(NAME slurm/sweep_array COMMAND ${CMAKE_SOURCE_DIR}/scripts/slurm/slurm_test $<TARGET_FILE:procamsim>
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(slurm/sweep_array PROPERTIES RUN_SERIAL TRUE)
else()
  message(STATUS "procamsim: no Slurm test (needs slurmctld, munged and root; scripts/setup --with-slurm)")
endif()
add_test(NAME eval/kill_test COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/kill_test.py $<TARGET_FILE:procamsim> ${PROCAMSIM_KILLS})
# (Its comparison over 9 trials instead of 22 under the sanitizers: 451 s there.)
if(PROCAMSIM_SANITIZE)
  set(PROCAMSIM_EXTERNAL_SIZE --small)
endif()
add_test(NAME eval/external_detector COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/external_detector_test.py $<TARGET_FILE:procamsim> ${PROCAMSIM_EXTERNAL_SIZE})
# mrcal (Debian's python3-mrcal, under Debian's python) re-solves calib_procam_graycode's camera
# calibration; not under the sanitizers (a ~40 s run, ~8x slower there, of code other tests cover).
if(NOT PROCAMSIM_SANITIZE)
  add_test(NAME eval/mrcal_referee COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mrcal_referee_test.py $<TARGET_FILE:procamsim>)
endif()
if(NOT PROCAMSIM_SANITIZE)  # the example links the installed (here: sanitized) libraries without the sanitizer
  add_test(NAME examples/cpp_detector COMMAND ${CMAKE_SOURCE_DIR}/scripts/cpp_detector_test ${CMAKE_BINARY_DIR}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()
procamsim_test(eval/landmark_model_test landmark_model_test.cc procamsim_eval)
procamsim_test(eval/pinch_click_test pinch_click_test.cc procamsim_eval)
