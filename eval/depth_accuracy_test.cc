#include "eval/depth_accuracy.h"

#include <gtest/gtest.h>

#include "sim/test_scenes.h"

namespace procamsim {
namespace {

// Full Kinect resolution: the published sigmas include the quantization of a
// 580 px / 75 mm / 1/8 px disparity, which a coarser image would not dither.
Scenario SmallScenario(AxialNoise axial, LateralNoise lateral) {
  Scenario sc;
  sc.name = "small";
  sc.experiment = "depth_accuracy";
  sc.seed = 11;
  sc.world = TableWithClutter();
  sc.world.objects[0].size_m = {3, 3, 0.03};
  sc.depth_camera.emplace();
  DepthSensorOptions& s = sc.depth_camera->sensor;
  s.axial_noise = axial;
  s.lateral_noise = lateral;
  DepthAccuracyTrials t;
  t.heights_m = {0.7, 1.0};
  t.frames_per_height = 2;
  t.frontal_plane_distances_m = {1, 2};
  t.frames_per_distance = 2;
  sc.trials = t;
  return sc;
}

TEST(DepthAccuracyTest, NoiselessSensorErrorIsBoundedByQuantization) {
  const Scenario sc = SmallScenario(AxialNoise::kNone, LateralNoise::kNone);
  ThreadPool pool(2);
  const DepthAccuracyRunner runner(sc);
  EXPECT_EQ(runner.frames().size(), 2u * 2 + 2u * 2);
  const Metrics m = runner.Run(pool, false);
  for (double h : {0.7, 1.0}) {
    const double step_mm = 1000 * runner.sensor().DepthStepM(h);
    EXPECT_LE(m.at("mean_abs_error_mm_at_" + LengthTag(h)), step_mm / 2 + 0.5);
    // Clutter shadows and grazing sides cost a little of the table, not more.
    EXPECT_GT(m.at("valid_fraction_at_" + LengthTag(h)), 0.97);
    EXPECT_LT(m.at("valid_fraction_at_" + LengthTag(h)), 1.0);
  }
  EXPECT_EQ(m.at("worst_mean_abs_error_mm"),
            std::max(m.at("mean_abs_error_mm_at_0p70m"), m.at("mean_abs_error_mm_at_1m")));
  EXPECT_EQ(m.at("min_valid_fraction"),
            std::min(m.at("valid_fraction_at_0p70m"), m.at("valid_fraction_at_1m")));
  // Without noise the wall error is deterministic quantization: std below step / sqrt(12) +
  // rounding.
  EXPECT_LT(m.at("noise_std_mm_at_1m"),
            1000 * runner.sensor().DepthStepM(1.0) / std::sqrt(12.0) + 0.5);
}

TEST(DepthAccuracyTest, NoisyWallStdMatchesModelAndThreadsDoNotMatter) {
  const Scenario sc = SmallScenario(AxialNoise::kNguyen2012, LateralNoise::kNguyen2012);
  const DepthAccuracyRunner runner(sc);
  ThreadPool one(1), two(2);
  const Metrics a = runner.Run(one, false), b = runner.Run(two, false);
  EXPECT_EQ(a, b);
  for (double d : {1.0, 2.0}) {
    const double model_mm = 1000 * NguyenAxialSigmaM(d, 0);
    EXPECT_NEAR(a.at("noise_std_mm_at_" + LengthTag(d)) / model_mm, 1.0, 0.1) << d;
    EXPECT_LT(std::abs(a.at("bias_mm_at_" + LengthTag(d))), 0.1 * model_mm) << d;
  }
  // The tabletop-AR paper's claim holds for this model: well under 5 mm at 0.7-1.0 m.
  EXPECT_LT(a.at("worst_mean_abs_error_mm"), 5.0);
  Scenario other = sc;
  other.seed = 12;
  EXPECT_NE(DepthAccuracyRunner(other).Run(two, false), a);
}

}  // namespace
}  // namespace procamsim
