#include "eval/calib_procam.h"

#include <cstdio>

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
  const Metrics real = CalibProcamRunner(sc).Run(two, false, &n2);  // the default camera
  // The same rig with the camera of before (a pinhole; no Bayer mosaic,
  // vignetting, fixed pattern or raw ADC): the bounds below were set on it.
  sc.rgb_camera->options = sc.rgb_camera->options.Ideal();
  const CalibProcamRunner runner(sc);
  const Metrics a = runner.Run(one, false, &n1), b = runner.Run(two, false, &n2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(n1, 8);
  EXPECT_GE(a.at("views_used"), 7);
  // The sensor's effects show in the fit's residual and in the true error.
  std::printf(
      "camera reprojection rms %.5f px (the camera of before %.5f), true rms over the volume %.4f "
      "px "
      "(%.4f)\n",
      real.at("camera_reproj_rms_px"), a.at("camera_reproj_rms_px"), real.at("true_rms_px_volume"),
      a.at("true_rms_px_volume"));
  EXPECT_GT(real.at("camera_reproj_rms_px"), 1.2 * a.at("camera_reproj_rms_px"));
  EXPECT_LT(real.at("camera_reproj_rms_px"), 0.2);
  EXPECT_GE(real.at("views_used"), 7);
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
