#include "eval/calib_procam.h"

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(CalibProcamTest, RenderedBoardViewsCalibrateBothDevices) {
  Scenario sc = LoadScenario("scenarios/calib_procam_board.yaml");
  auto& t = sc.Trials<CalibProcamTrials>();
  t.views = 8;
  t.volume_points = 100;
  t.repetitions = 1;
  ThreadPool one(1), two(2);
  int n1 = 0, n2 = 0;
  const CalibProcamRunner runner(sc);
  const Metrics a = runner.Run(one, false, &n1), b = runner.Run(two, false, &n2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(n1, 8);
  EXPECT_GE(a.at("views_used"), 7);
  // The fits look excellent on their own points ...
  EXPECT_LT(a.at("camera_reproj_rms_px"), 0.2);
  EXPECT_LT(a.at("stereo_reproj_rms_px"), 0.3);
  // ... and the truth says how good they really are.
  EXPECT_LT(a.at("camera_fx_rel_error"), 0.01);
  EXPECT_LT(a.at("rotation_error_deg"), 1.0);
  EXPECT_LT(a.at("translation_error_mm"), 10);
  EXPECT_LT(a.at("true_rms_px_volume"), 15);
  // The bundle adjustment fits its own points better than the OpenCV stages.
  EXPECT_LT(a.at("stereo_reproj_rms_px"), a.at("stereo_reproj_rms_px_opencv"));
  EXPECT_EQ(a.count("uncertainty_predicted_over_empirical"), 0u);  // needs >= 3 repetitions
}

TEST(CalibProcamTest, CovarianceIsCheckedByMonteCarlo) {
  Scenario sc = LoadScenario("scenarios/calib_procam_board.yaml");
  auto& t = sc.Trials<CalibProcamTrials>();
  t.views = 10;
  t.repetitions = 4;
  t.volume_points = 50;
  ThreadPool pool(2);
  int n = 0;
  const Metrics m = CalibProcamRunner(sc).Run(pool, false, &n);
  EXPECT_EQ(n, 40);
  // Propagated and observed spread of the projector pixel agree within a factor of two.
  EXPECT_GT(m.at("uncertainty_predicted_over_empirical"), 0.5);
  EXPECT_LT(m.at("uncertainty_predicted_over_empirical"), 2.0);
}

}  // namespace
}  // namespace procamsim
