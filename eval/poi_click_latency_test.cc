// poi_click's timing: the latency chain, the latency observer and the users
// who react to the highlight (a binary of its own beside eval/poi_click_test,
// so that the two run in parallel).
#include "eval/poi_click.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "eval/poi_test_scenarios.h"
#include "sim/projector.h"

namespace procamsim {
namespace {

// Latency to the photon is the sum of its stages; the projector's part is its
// vsync wait (under a frame), its input lag and its scan-out to the button's row.
TEST(PoiClickLatencyTest, LatencyToThePhotonAddsUpItsStages) {
  Scenario sc = SmallClear("ideal");
  sc.projector->options.scanout = ProjectorOptions::Scanout::kProgressive;
  sc.projector->options.input_lag_ms = 30;
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = PoiClickRunner(sc).Run(pool, false, &frames);
  ASSERT_EQ(m.at("click_tpr"), 1.0);
  const auto stage = [&](const std::string& s) {
    return m.at("latency_stage_" + s + "_ms_mean");
  };
  double sum = 0;
  for (const char* s : {"detection", "sensor", "transfer", "queue", "processing", "render",
                        "vsync_wait", "projector_lag", "scanout"})
    sum += stage(s);
  EXPECT_NEAR(m.at("latency_to_photon_ms_mean"), sum, 1e-9);
  EXPECT_NEAR(stage("detection"), m.at("latency_ms_mean"), 1e-9);
  EXPECT_NEAR(stage("sensor"), 33.3, 1e-9);
  EXPECT_NEAR(stage("projector_lag"), 30, 1e-9);
  EXPECT_EQ(stage("queue"), 0);  // a 1 ms detector never keeps a frame waiting
  EXPECT_GE(stage("vsync_wait"), 0);
  EXPECT_LT(stage("vsync_wait"), 1000.0 / 60);
  EXPECT_GT(stage("scanout"), 0);  // the menu sits inside the image: its rows are scanned later
  EXPECT_LT(stage("scanout"), 1000.0 / 60);
  EXPECT_NEAR(m.at("latency_to_photon_ms_mean") - m.at("latency_to_event_ms_mean"),
              stage("render") + stage("vsync_wait") + stage("projector_lag") + stage("scanout"),
              1e-9);
  EXPECT_GE(m.at("latency_to_photon_ms_max"), m.at("latency_to_photon_ms_p95"));
  std::printf("ideal depth: latency to the photon %.2f ms (to the event %.2f)\n",
              m.at("latency_to_photon_ms_mean"), m.at("latency_to_event_ms_mean"));
  // A detector slower than the frame rate: frames wait and are dropped, and
  // the photon comes later.
  sc.Trials<PoiClickTrials>().latency.processing_ms = Distribution::Fixed(45);
  const Metrics slow = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_GT(slow.at("latency_stage_queue_ms_mean"), 0);
  EXPECT_NEAR(slow.at("latency_stage_processing_ms_mean"), 45, 1e-9);
  EXPECT_GT(slow.at("latency_to_photon_ms_mean"), m.at("latency_to_photon_ms_mean") + 45);
  std::printf("45 ms detector: latency to the photon %.2f ms, queue %.2f ms\n",
              slow.at("latency_to_photon_ms_mean"), slow.at("latency_stage_queue_ms_mean"));
}

// Seed 003's method on the POI rig: a 120 fps observer films the plate and
// counts frames from contact to the highlight. It agrees with the exact
// latency to the photon touch by touch within one of its frames.
TEST(PoiClickLatencyTest, TheObserverAgreesWithTheExactPhotonWithinOneOfItsFrames) {
  Scenario sc = LoadScenario("scenarios/poi_latency.yaml");
  sc.depth_camera->sensor.model = "ideal";
  sc.depth_camera->sensor.axial_noise = AxialNoise::kNone;
  sc.depth_camera->sensor.lateral_noise = LateralNoise::kNone;
  auto& t = sc.Trials<PoiClickTrials>();
  t.touch_trials = 10, t.hover_trials = 1, t.near_miss_trials = 0;
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = PoiClickRunner(sc).Run(pool, false, &frames);
  ASSERT_GE(m.at("click_tpr"), 0.3);  // (ideal depth still clicks some touches before contact)
  const double frame_ms = 1000 / sc.rgb_camera->options.fps;
  EXPECT_EQ(m.at("observed_seen_rate"), 1.0);
  EXPECT_LE(m.at("observed_minus_exact_ms_max_abs"), frame_ms);
  EXPECT_LT(std::abs(m.at("observed_latency_ms_mean") - m.at("latency_to_photon_ms_mean")),
            frame_ms);
  EXPECT_GT(m.at("observed_latency_ms_mean"), 50);  // sensor, transfer, projector lag at least
  std::printf("observed %.2f ms, exact %.2f ms, worst difference %.2f ms\n",
              m.at("observed_latency_ms_mean"), m.at("latency_to_photon_ms_mean"),
              m.at("observed_minus_exact_ms_max_abs"));
  // Without the rgb camera nothing is filmed.
  sc.rgb_camera.reset();
  EXPECT_EQ(PoiClickRunner(sc).Run(pool, false, &frames).count("observed_latency_ms_mean"), 0u);
}

// The user holds until the highlight shows (plus a reaction time) and taps
// again while nothing shows: a projector that answers a second late makes
// every user tap twice; one that answers at once, once.
TEST(PoiClickLatencyTest, UsersWaitForTheHighlightAndTapAgainWithoutIt) {
  Scenario sc = SmallClear("ideal");
  ThreadPool pool(2);
  int frames = 0;
  const Metrics fast = PoiClickRunner(sc).Run(pool, false, &frames);
  ASSERT_GT(fast.at("click_first_attempt_rate"), 0.5);
  EXPECT_EQ(fast.at("attempts_mean"), 1.0);  // every clicked touch ended with its first contact
  const int fast_frames = frames;
  sc.projector->options.input_lag_ms = 1000;  // the highlight after max_dwell_s (1 s)
  const Metrics late = PoiClickRunner(sc).Run(pool, false, &frames);
  // Seen during the second approach: lifts after it (a click well before
  // contact can still show within the first hold).
  EXPECT_GE(late.at("attempts_mean"), 1.5);
  EXPECT_GT(frames, fast_frames);
  // Users who do not react hold dwell_s once, whatever shows.
  sc.Trials<PoiClickTrials>().user.reacts = false;
  const Metrics fixed = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_EQ(fixed.count("attempts_mean"), 0u);
  std::printf("first-attempt clicks %.2f; attempts with a 21 ms / 1 s projector lag %.2f / %.2f\n",
              fast.at("click_first_attempt_rate"), fast.at("attempts_mean"),
              late.at("attempts_mean"));
}

}  // namespace
}  // namespace procamsim
