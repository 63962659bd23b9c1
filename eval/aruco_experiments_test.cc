#include "eval/aruco_experiments.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "sim/test_scenes.h"

namespace procamsim {
namespace {

Scenario HomographyScenario() {
  Scenario sc;
  sc.name = "t";
  sc.experiment = "aruco_homography";
  sc.seed = 4;
  sc.world.objects.push_back(MakeBox(1, {1.6, 1.2, 0.03}, {0, 0, -0.015}));
  sc.projector.emplace();
  sc.projector->position_m = {0, 0, 1.2};
  sc.rgb_camera.emplace();
  sc.rgb_camera->position_m = {0.15, -0.25, 1.1};
  ArucoHomographyTrials t;
  t.aruco.max_frames = 8;
  t.aruco.calibration.stable_frames = 3;
  sc.trials = t;
  return sc;
}

// The exact camera -> projector homography of the table plane, from geometry.
cv::Matx33d TrueHomography(const ArucoRunner& runner, const Scenario& sc) {
  const Projector proj(sc.projector->options, sc.projector->WorldFromSensor());
  const Rigid3 camera_from_world = sc.rgb_camera->WorldFromSensor().inverse();
  std::vector<cv::Point2f> cam, pro;
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(100, 100), Eigen::Vector2d(900, 120),
                                  Eigen::Vector2d(880, 650), Eigen::Vector2d(120, 700)}) {
    Eigen::Vector3d o, d;
    proj.PixelRay(q, &o, &d);
    const Eigen::Vector3d p = o + d * (-o.z() / d.z());
    const Eigen::Vector2d c = sc.rgb_camera->options.intrinsics.Project(camera_from_world * p);
    cam.emplace_back(float(c.x()), float(c.y()));
    pro.emplace_back(float(q.x()), float(q.y()));
  }
  return cv::Matx33d(cv::getPerspectiveTransform(cam, pro));
}

TEST(ArucoExperimentsTest, MarkerGridSpansTheMarkerQuadrilateral) {
  const ArucoPattern pat = MakeArucoCalibrationPattern({});
  const auto g = MarkerGrid(pat, 8, 6);
  ASSERT_EQ(g.size(), 48u);
  const double w = pat.centres[1].x - pat.centres[0].x, h = pat.centres[3].y - pat.centres[0].y;
  EXPECT_NEAR(g[0].x(), pat.centres[0].x + w / 16, 1e-4);
  EXPECT_NEAR(g[0].y(), pat.centres[0].y + h / 12, 1e-4);
  EXPECT_NEAR(g[47].x(), pat.centres[2].x - w / 16, 1e-4);
}

TEST(ArucoExperimentsTest, YawTurnsTowardsImageRightAndPitchTowardsImageDown) {
  const Rigid3 T = WorldFromCameraLookAt({0, 0, 1}, {0, 0, 0});
  const Eigen::Vector3d x = T.linear().col(0), y = T.linear().col(1), z = T.linear().col(2);
  const Rigid3 yawed = YawPitch(T, 0.1, 0), pitched = YawPitch(T, 0, 0.1);
  EXPECT_NEAR(yawed.linear().col(2).dot(x), std::sin(0.1), 1e-12);
  EXPECT_NEAR(pitched.linear().col(2).dot(y), std::sin(0.1), 1e-12);
  EXPECT_NEAR(yawed.linear().col(2).dot(z), std::cos(0.1), 1e-12);
}

TEST(ArucoExperimentsTest, ScoringAgreesWithExactGeometry) {
  const Scenario sc = HomographyScenario();
  const ArucoRunner runner(sc);
  const cv::Matx33d H = TrueHomography(runner, sc);
  const Rigid3 P = sc.projector->WorldFromSensor(), C = sc.rgb_camera->WorldFromSensor();
  // On the plane the exact homography maps every grid point exactly.
  EXPECT_LT(runner.Score(H, P, C, 0).max_px, 1e-3);
  // Above it, the error is pure parallax, which grows linearly with height for small heights.
  const double e10 = runner.Score(H, P, C, 0.010).rms_px, e50 = runner.Score(H, P, C, 0.050).rms_px;
  EXPECT_GT(e10, 1.0);
  EXPECT_NEAR(e50 / e10, 5.0, 0.5);
  EXPECT_TRUE(std::isnan(runner.Score(std::nullopt, P, C, 0).rms_px));
}

TEST(ArucoExperimentsTest, RenderedCalibrationIsSubPixelAndDeterministic) {
  const Scenario sc = HomographyScenario();
  const ArucoRunner runner(sc);
  ThreadPool one(1), two(2);
  int n1 = 0, n2 = 0;
  const Metrics a = runner.Run(one, false, &n1), b = runner.Run(two, false, &n2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(n1, 3);  // accepted on the third stable frame
  EXPECT_EQ(a.at("calibrated"), 1);
  EXPECT_LT(a.at("grid48_rms_px"), 0.5);
  EXPECT_LT(a.at("grid48_max_px"), 1.0);
  // Off-plane error is dominated by parallax: close to the exact homography's.
  const cv::Matx33d H = TrueHomography(runner, sc);
  const double parallax =
      runner.Score(H, sc.projector->WorldFromSensor(), sc.rgb_camera->WorldFromSensor(), 0.025)
          .rms_px;
  EXPECT_NEAR(a.at("offplane_rms_px_at_25mm"), parallax, 0.5);
}

// Uniform levels bracket 70% detection: office (400 lx) detects every time,
// 10000 lx never, so detect_rate_70pct_lux = 400 (10000 / 400)^0.3. The sun
// over the whole table (no window) lights every marker and none is found; the
// same sun through a window that lets it onto the floor only lights none.
TEST(ArucoExperimentsTest, AmbientLevelsTheSeventyPercentPointAndTheSun) {
  for (const bool window : {false, true}) {
    SCOPED_TRACE(window ? "the sun through a window, onto the floor" : "the sun over the table");
    Scenario sc = HomographyScenario();
    sc.experiment = "aruco_ambient";
    sc.world.sun.illuminance_lux = 70000;
    sc.world.sun.to_sun = Eigen::Vector3d(-1, 0, 1.5).normalized();
    if (window) {
      sc.world.sun.window = true;
      sc.world.sun.window_centre_m = {-1.5, 0, 0.2};  // low: the beam lands short of the table
      sc.world.sun.window_normal = {1, 0, 0};
      sc.world.sun.window_width_m = 1.2, sc.world.sun.window_height_m = 0.3;
    }
    ArucoAmbientTrials t;
    t.ambient_levels = {"office", "10000"};
    t.level_lux = {400, 10000};
    t.level_tags = {"office", "10000lx"};
    t.trials_per_level = 3;
    t.sun.on = true, t.sun.trials = 3, t.sun.ambient = "office";
    t.sun.elevation_deg = Distribution::Fixed(56.31);  // atan(1.5): the direction above
    t.sun.azimuth_deg = Distribution::Fixed(180);
    sc.trials = t;
    const ArucoRunner runner(sc);
    ThreadPool pool(2);
    int frames = 0;
    const Metrics m = runner.Run(pool, false, &frames);
    EXPECT_EQ(frames, 9);
    EXPECT_EQ(m.at("detect_rate_office"), 1);
    EXPECT_EQ(m.at("detect_rate_10000lx"), 0);
    EXPECT_NEAR(m.at("detect_rate_70pct_lux"), 400 * std::pow(25.0, 0.3), 1e-6);
    EXPECT_EQ(m.at("sunlit_marker_fraction"), window ? 0 : 1);
    EXPECT_EQ(m.at("detect_rate_direct_sun"), window ? 1 : 0);
  }
}

}  // namespace
}  // namespace procamsim
