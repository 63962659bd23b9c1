#include "eval/depth_validation.h"

#include <cmath>

#include <gtest/gtest.h>

namespace procamsim {
namespace {

Scenario Small(const std::string& model) {
  Scenario sc;
  sc.name = "small";
  sc.experiment = "depth_validation";
  sc.seed = 5;
  sc.depth_camera.emplace();
  sc.depth_camera->sensor.model = model;
  DepthValidationTrials t;
  t.wall_distances_m = {1.5};
  t.frames_per_distance = 3;
  t.bar_widths_mm = {2, 14, 30};
  t.frames_per_bar = 1;
  t.edge_frames = 1;
  sc.trials = t;
  return sc;
}

Metrics RunSmall(const Scenario& sc) {
  ThreadPool pool(2);
  RunStats stats;
  const Metrics m = DepthValidationExperiment().run(sc, pool, false, &stats);
  EXPECT_EQ(stats.frames, 3 + 1 + 1);
  return m;
}

// Exact depth: a frontal wall's planar depth is the same whole number of
// millimetres everywhere, nothing changes between frames, every bar is whole,
// the edge is where it is.
TEST(DepthValidationTest, IdealDepthGivesTheAnalyticFigures) {
  const Metrics m = RunSmall(Small("ideal"));
  EXPECT_NEAR(m.at("noise_std_mm_at_1p50m"), 0, 1e-3);
  EXPECT_NEAR(m.at("bias_mm_at_1p50m"), 0, 1e-3);
  EXPECT_EQ(m.at("valid_fraction_at_1p50m"), 1);
  EXPECT_EQ(m.at("temporal_over_spatial_std_at_1p50m"), 0);
  EXPECT_EQ(m.at("thin_bar_valid_fraction_2mm"), 1);
  EXPECT_EQ(m.at("thin_bar_min_width_mm_at_1m"), 2);
  EXPECT_LT(m.at("thin_bar_depth_error_mm"), 0.5);
  EXPECT_EQ(m.at("edge_fattening_px"), 0);
}

// The fast model's noise is fresh every frame and white; the speckle model's
// is mostly frozen (the pattern is fixed) and loses the 2 mm bar more often.
TEST(DepthValidationTest, TheSpeckleModelsErrorIsFrozenAndTheFastModelsIsNot) {
  const Metrics fast = RunSmall(Small("kinect_v1"));
  const Metrics speckle = RunSmall(Small("kinect_v1_speckle"));
  EXPECT_NEAR(fast.at("temporal_over_spatial_std_at_1p50m"), 1, 0.05);
  EXPECT_LT(speckle.at("temporal_over_spatial_std_at_1p50m"), 0.75);
  EXPECT_LT(fast.at("error_correlation_px_at_1p50m"), 1);
  EXPECT_GT(speckle.at("error_correlation_px_at_1p50m"), fast.at("error_correlation_px_at_1p50m"));
  EXPECT_LT(speckle.at("thin_bar_valid_fraction_2mm"), fast.at("thin_bar_valid_fraction_2mm"));
  EXPECT_GT(speckle.at("thin_bar_valid_fraction_30mm"), 0.8);
}

}  // namespace
}  // namespace procamsim
