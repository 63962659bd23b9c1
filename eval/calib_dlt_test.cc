#include "eval/calib_dlt.h"

#include <gtest/gtest.h>

#include "sim/test_scenes.h"

namespace procamsim {
namespace {

Scenario Small(const std::string& model) {
  Scenario sc;
  sc.name = "dlt";
  sc.experiment = "calib_dlt";
  sc.seed = 3;
  sc.world.objects.push_back(MakeBox(1, {1.6, 1.2, 0.03}, {0, 0, -0.015}));
  sc.depth_camera.emplace();
  sc.depth_camera->sensor.model = model;
  sc.depth_camera->position_m = {0, 0, 1.0};
  sc.projector.emplace();
  sc.projector->position_m = {0.12, 0.05, 1.05};
  sc.projector->options.intrinsics.fx = sc.projector->options.intrinsics.fy = 1100;
  CalibDltTrials t;
  t.grid_cols = 4, t.grid_rows = 3;
  t.subsets = {6, 12};
  t.frames_per_capture =
      model == "ideal" ? 1 : 3;  // as the scenario: single Kinect frames flicker at block edges
  t.volume_points = 100;
  t.placement_sigma_m = 0;
  sc.trials = t;
  return sc;
}

TEST(CalibDltTest, IdealDepthGivesASubPixelVolumeFitAndTheCoplanarWarning) {
  const Scenario sc = Small("ideal");
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = CalibDltRunner(sc).Run(pool, false, &frames);
  // The empty table; multi-height: 9 disks on blocks need a before frame, all 12 an after frame;
  // coplanar: 12 after.
  EXPECT_EQ(frames, 1 + (9 + 12) + 12);
  EXPECT_EQ(m.at("detected_fraction"), 1.0);
  EXPECT_LT(m.at("disk_centre_error_mm_rms"), 1.0);
  EXPECT_LT(m.at("true_rms_px_volume_metric"), 1.0);
  EXPECT_LT(m.at("true_rms_px_volume"), 1.5);
  EXPECT_EQ(m.at("coplanar_warning"), 1.0);
  // The paper's warning: coplanar points say nothing about heights off their plane.
  EXPECT_GT(m.at("true_rms_px_at_100mm_coplanar"), 5 * m.at("true_rms_px_at_100mm_multiheight"));
}

// (Under the sanitizers, which see no data race, the 1-thread run is left to
// the normal build: the pair took 136 s there.)
#ifdef PROCAMSIM_SANITIZED
constexpr bool kCompareRuns = false;
#else
constexpr bool kCompareRuns = true;
#endif

TEST(CalibDltTest, KinectNoiseCostsAccuracyAndResultsAreThreadInvariant) {
  const Scenario sc = Small("kinect_v1");
  ThreadPool one(1), two(2);
  int f1 = 0, f2 = 0;
  const Metrics a = CalibDltRunner(sc).Run(two, false, &f2);
  if (kCompareRuns) {
    EXPECT_EQ(CalibDltRunner(sc).Run(one, false, &f1), a);
  }
  EXPECT_GT(a.at("detected_fraction"), 0.9);
  EXPECT_LT(a.at("true_rms_px_volume_metric"), 5.0);
}

}  // namespace
}  // namespace procamsim
