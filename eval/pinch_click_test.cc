#include "eval/pinch_click.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "eval/experiment.h"
#include "eval/input_error.h"
#include "eval/scenario.h"

namespace procamsim {
namespace {

namespace fs = std::filesystem;

const fs::path kDir = fs::temp_directory_path() / ("procamsim_pinch_" + std::to_string(::getpid()));

// kDir is removed when the tests end (it was left in /tmp, one per run).
class RemoveDir : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(kDir); }
};
[[maybe_unused]] ::testing::Environment* const kRemoveDir =
    ::testing::AddGlobalTestEnvironment(new RemoveDir);

// A model JSON: every landmark's own pose error `own` (palm widths, rho 0: fresh every frame
// the hand moves), a still hand's white whole-hand jitter `still`, misses p_hit_to_miss /
// p_miss_to_hit.
std::string ModelJson(double own, double still, double p_hm = 0, double p_mh = 1) {
  std::string zeros = "[", jit = "[";
  for (int i = 0; i < 21; ++i) {
    zeros += std::string(i ? "," : "") + "[0, 0]";
    jit += std::string(i ? "," : "") + "[" + std::to_string(own) + ", " + std::to_string(own) + "]";
  }
  zeros += "]", jit += "]";
  return "{\"fps\": 30, \"p_hit_to_miss\": " + std::to_string(p_hm) + ", \"p_miss_to_hit\": " +
         std::to_string(p_mh) + ", \"bias_open\": " + zeros + ", \"bias_pinch\": " + zeros +
         ", \"landmark_std\": " + jit + ", \"common_std\": [0, 0], \"common_rho\": 0, \"landmark_rho\": 0, \"motion_per_frame\": 0.05, "
         "\"still_std\": [" + std::to_string(still) + ", " + std::to_string(still) + "], \"still_rho\": 0}";
}

std::string ScenarioText(const std::string& trials) {
  return R"(name: pc
experiment: pinch_click
seed: 5
world:
  objects:
    - {type: box, id: 1, size_m: [1.6, 1.2, 0.03], position_m: [0, 0, -0.015], albedo: [0.8, 0.8, 0.78]}
rig:
  projector: {position_m: [0, 0, 1.2], look_at_m: [0, 0, 0], brightness_lm: 1000}
  rgb_camera: {position_m: [0.15, -0.25, 1.1], look_at_m: [0, 0, 0], fx: 600}
trials:
  detector: {model: model.json}
)" + trials;
}

Metrics RunPinch(const std::string& model, const std::string& trials, int threads = 2) {
  fs::create_directories(kDir);
  std::ofstream(kDir / "model.json") << model;
  std::ofstream(kDir / "pc.yaml") << ScenarioText(trials);
  const procamsim::Scenario sc = LoadScenario((kDir / "pc.yaml").string());
  ThreadPool pool(threads);
  RunStats stats;
  return RunExperiment(sc, pool, false, &stats);
}

std::string ErrorFor(const std::string& model, const std::string& trials) {
  try {
    RunPinch(model, trials);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// An ideal tracker: every full pinch clicks exactly once, a hover that never closes the hand
// never clicks, and the latency stages add up to the latency to the photon, each of the
// chain's stages within its distribution's support.
TEST(PinchClickTest, IdealTrackerClicksEveryPinchOnce) {
  const Metrics m = RunPinch(ModelJson(0, 0), "  pinch_trials: 8\n  hover_trials: 8\n  user: {hover_relax: 0}\n");
  EXPECT_EQ(m.at("pinch_tpr"), 1.0);
  EXPECT_EQ(m.at("hover_tnr"), 1.0);
  EXPECT_EQ(m.at("extra_press_rate"), 0.0);
  EXPECT_EQ(m.at("detection_rate"), 1.0);
  EXPECT_LT(m.at("homography_error_px_rms"), 1.0);
  EXPECT_NEAR(m.at("pinch_tpr_ci_low"), 0.6756, 1e-3);  // 8 of 8: Wilson's lower bound
  double sum = 0;
  for (const char* s : {"detection", "sensor", "transfer", "queue", "processing", "render", "vsync_wait",
                        "projector_lag", "scanout"})
    sum += m.at(std::string("latency_stage_") + s + "_ms_mean");
  EXPECT_NEAR(sum, m.at("latency_to_photon_ms_mean"), 1e-6);
  EXPECT_NEAR(m.at("latency_stage_sensor_ms_mean"), 33.3, 1e-6);
  EXPECT_GE(m.at("latency_stage_transfer_ms_mean"), 3);
  EXPECT_LE(m.at("latency_stage_transfer_ms_mean"), 8);
  EXPECT_NEAR(m.at("latency_stage_projector_lag_ms_mean"), 21, 1e-9);
  EXPECT_GE(m.at("latency_stage_vsync_wait_ms_mean"), 0);
  EXPECT_LE(m.at("latency_stage_vsync_wait_ms_mean"), 1000 / 60.0);
  // The press comes from a frame exposed within one frame of the moment the ratio fell through
  // the threshold, which is before the pads touch: detection is at most a frame.
  EXPECT_LT(m.at("latency_stage_detection_ms_mean"), 1000 / 30.0);
}

// Hovers that relax most of the way towards a pinch fool even an ideal tracker sometimes: the
// negatives are not 1.0 by construction.
TEST(PinchClickTest, DeepRelaxationOnHoversCanClick) {
  const Metrics m = RunPinch(ModelJson(0, 0), "  pinch_trials: 0\n  hover_trials: 12\n  user: {hover_relax: {uniform: [0.7, 1.0]}}\n");
  EXPECT_LT(m.at("hover_tnr"), 1.0);
}

// A tracker that loses the hand for runs of frames releases the click and presses again: extra
// presses, pinches not clicked once.
TEST(PinchClickTest, LostFramesDuringAPinchMakeExtraPresses) {
  const Metrics m = RunPinch(ModelJson(0, 0, 0.25, 0.5), "  pinch_trials: 12\n  hover_trials: 0\n");
  EXPECT_GT(m.at("extra_press_rate"), 0.0);
  EXPECT_LT(m.at("pinch_tpr"), 1.0);
  EXPECT_LT(m.at("detection_rate"), 0.8);
}

// White whole-hand jitter: the EMA cuts its std by sqrt(alpha / (2 - alpha)) (1/3 at 0.2), and
// the final move shows the EMA's lag (a step: 50% after ln 2 / -ln 0.8 = 3.1 frames).
TEST(PinchClickTest, StillHandJitterAndTheEmasDelay) {
  const Metrics m = RunPinch(ModelJson(0, 0.02), "  pinch_trials: 0\n  hover_trials: 0\n  still_trials: 1\n  still_s: 20\n");
  const double ratio_x = m.at("jitter_std_px_x_ema") / m.at("jitter_std_px_x_raw");
  const double ratio_y = m.at("jitter_std_px_y_ema") / m.at("jitter_std_px_y_raw");
  EXPECT_NEAR(ratio_x, 1 / 3.0, 0.05);
  EXPECT_NEAR(ratio_y, 1 / 3.0, 0.05);
  EXPECT_GT(m.at("jitter_std_px_x_raw"), 0.5);
  EXPECT_GT(m.at("ema_added_delay_ms"), 2 * 33.3);
  EXPECT_LT(m.at("ema_added_delay_ms"), 5 * 33.3);
}

// Seed 003's observer: the 120 fps camera's count agrees with the exact latency to the photon
// within one observer frame (plus its exposure).
TEST(PinchClickTest, ObserverAgreesWithTheExactLatency) {
  const Metrics m = RunPinch(ModelJson(0, 0), "  pinch_trials: 4\n  hover_trials: 0\n  observer: {fps: 120, exposure_s: 0.004}\n");
  EXPECT_EQ(m.at("observed_seen_rate"), 1.0);
  EXPECT_LE(m.at("observed_minus_exact_ms_max_abs"), 1000 / 120.0 + 4);
  EXPECT_GT(m.at("latency_ms_mean"), 50);
}

// Sanitized builds run it once (the agreement is checked by the normal build; see
// PROCAMSIM_SANITIZED in CMakeLists.txt).
TEST(PinchClickTest, SameMetricsWhateverTheThreadCount) {
  const std::string trials = "  pinch_trials: 3\n  hover_trials: 3\n";
  const Metrics two = RunPinch(ModelJson(0.01, 0.02, 0.02, 0.5), trials, 2);
#ifndef PROCAMSIM_SANITIZED
  EXPECT_EQ(RunPinch(ModelJson(0.01, 0.02, 0.02, 0.5), trials, 1), two);
#endif
  EXPECT_GT(two.at("detection_rate"), 0.8);
}

// A projector too small for the four ArUco markers is the scenario's error, not an internal one.
TEST(PinchClickTest, ProjectorTooSmallForTheMarkersIsAnInputError) {
  fs::create_directories(kDir);
  std::ofstream(kDir / "model.json") << ModelJson(0, 0);
  std::string text = ScenarioText("  pinch_trials: 1\n");
  text.replace(text.find("brightness_lm: 1000}"), 20, "brightness_lm: 1000, width: 16, height: 16}");
  std::ofstream(kDir / "small.yaml") << text;
  try {
    LoadScenario((kDir / "small.yaml").string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ArUco"), std::string::npos) << e.what();
  }
}

TEST(PinchClickTest, BadInputNamesTheKey) {
  EXPECT_NE(ErrorFor(ModelJson(0, 0), "  pinch_trials: -1\n").find("pinch_trials"), std::string::npos);
  EXPECT_NE(ErrorFor(ModelJson(0, 0), "  pinch: {pinch_treshold: 0.3}\n").find("pinch_treshold"), std::string::npos);
  EXPECT_NE(ErrorFor("{nope", "").find("not JSON"), std::string::npos);
  EXPECT_NE(ErrorFor(ModelJson(0, 0), "  pinch_trials: 0\n  hover_trials: 0\n").find("at least one trial"),
            std::string::npos);
  EXPECT_NE(ErrorFor(ModelJson(0, 0), "  user: {hover_relax: 2}\n").find("hover_relax"), std::string::npos);
  EXPECT_NE(ErrorFor(ModelJson(0, 0), "  observer: {exposure_s: 1e-50}\n").find("exposure_s"), std::string::npos);
  EXPECT_NE(ErrorFor(ModelJson(0, 0), "  pinch_trials: 100000\n  hover_trials: 100000\n").find("at most 10000000"),
            std::string::npos);
}

}  // namespace
}  // namespace procamsim
