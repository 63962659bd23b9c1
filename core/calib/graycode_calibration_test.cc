#include "core/calib/graycode_calibration.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/pose.h"
#include "core/util/random.h"

namespace procamsim {
namespace {

const cv::Size kProjector(1024, 768);

TEST(GrayCodeTest, FramesAreWhiteBlackThenBitPairs) {
  const auto f = GrayCodeFrames(kProjector);
  ASSERT_EQ(f.size(), 42u);  // 2 + 2 * (10 column bits + 10 row bits)
  EXPECT_EQ(cv::countNonZero(f[0] == 255), 1024 * 768);
  EXPECT_EQ(cv::countNonZero(f[1]), 0);
  for (size_t i = 2; i < f.size(); i += 2) {
    ASSERT_EQ(f[i].size(), kProjector);
    EXPECT_EQ(cv::countNonZero(f[i] + f[i + 1] == 255), 1024 * 768) << "frame " << i;
  }
}

// A chessboard (9 x 6 inner corners, 25 px squares in the camera, albedo
// 0.9 / 0.1) seen through a known camera -> projector homography: each
// camera pixel shows the projector pixel its centre maps to. The decoded
// corners must land where the homography takes the true corners.
TEST(GrayCodeTest, LocalHomographiesCarryCornersIntoTheProjector) {
  const CircleGrid corners{9, 6, 25, 0, 0};  // in camera pixels, y0 - j s: rows go up
  const cv::Size cam(640, 480);
  // Board square (i, j) in camera pixels: x = 170 + 25 i .. , y = 140 + 25 j (a 10 x 7 board).
  auto albedo = [&](double x, double y) {
    const int i = int(std::floor((x - 170) / 25)), j = int(std::floor((y - 140) / 25));
    if (i < 0 || j < 0 || i >= 10 || j >= 7) return 0.9;  // white margin
    return (i + j) % 2 ? 0.1 : 0.9;
  };
  cv::Matx33d H(2.1, 0.12, 40, -0.05, 1.95, 30, 1e-4, -5e-5, 1);  // camera -> projector
  const auto frames = GrayCodeFrames(kProjector);
  std::vector<cv::Mat> captured;
  for (const auto& f : frames) {
    cv::Mat1b img(cam);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        // 4x4 supersampled albedo (the corners must be sub-pixel exact), the
        // projector pixel at the pixel centre.
        double a = 0;
        for (int s = 0; s < 16; ++s) a += albedo(x - 0.375 + 0.25 * (s % 4), y - 0.375 + 0.25 * (s / 4));
        const cv::Vec3d q = H * cv::Vec3d(x, y, 1);
        const int u = int(std::lround(q[0] / q[2])), v = int(std::lround(q[1] / q[2]));
        const double lit = (u >= 0 && v >= 0 && u < 1024 && v < 768) ? f(v, u) : 0;
        img(y, x) = cv::saturate_cast<uchar>(a / 16 * (0.9 * lit + 20));
      }
    captured.push_back(img);
  }
  GrayCodeView view;
  ASSERT_TRUE(DecodeGrayCodeView(captured, corners, kProjector, GrayCodeOptions(), &view));
  ASSERT_EQ(view.camera_px.size(), 54u);
  EXPECT_EQ(view.projector_px.size(), 54u);
  double worst_cam = 0, worst_proj = 0;
  for (size_t k = 0; k < view.projector_index.size(); ++k) {
    const int c = view.projector_index[k];
    const cv::Point2d truth(170 + 25 * (1 + c % 9), 140 + 25 * (1 + c / 9));
    worst_cam = std::max(worst_cam, cv::norm(cv::Point2d(view.camera_px[c]) - truth));
    const cv::Vec3d q = H * cv::Vec3d(truth.x, truth.y, 1);
    worst_proj = std::max(worst_proj, cv::norm(cv::Point2d(view.projector_px[k]) -
                                               cv::Point2d(q[0] / q[2], q[1] / q[2])));
  }
  EXPECT_LT(worst_cam, 0.05);
  // Each decoded pixel is the nearest projector pixel (+-0.5 px, ~2 projector
  // pixels per camera pixel); the window's fit averages that down.
  EXPECT_LT(worst_proj, 0.25);
  EXPECT_GT(worst_proj, 0.0);
  // The black squares (albedo 0.1: white - black = 23 codes) are not lit enough to decode.
  EXPECT_LT(view.decoded_pixels, 0.7 * view.window_pixels);
  EXPECT_GT(view.decoded_pixels, 0.3 * view.window_pixels);

  // Unlit (projector off): the chessboard is still found, no corner decodes.
  std::vector<cv::Mat> dark(captured.size(), captured[0] * 0.3);
  ASSERT_TRUE(DecodeGrayCodeView(dark, corners, kProjector, GrayCodeOptions(), &view));
  EXPECT_EQ(view.projector_px.size(), 0u);
  EXPECT_THROW(DecodeGrayCodeView(std::vector<cv::Mat>(3, captured[0]), corners, kProjector,
                                  GrayCodeOptions(), &view),
               std::invalid_argument);
}

// Exact corners of a known rig (camera with distortion, projector, stereo
// pose) plus 0.05 px noise: both devices and the extrinsics come back.
TEST(GrayCodeTest, CalibratesARigFromItsCorners) {
  CameraIntrinsics kc;
  kc.fx = 620, kc.fy = 618, kc.distortion = {-0.12, 0.08, 0.0005, -0.0004, 0};
  CameraIntrinsics kp;
  kp.width = 1024, kp.height = 768, kp.fx = kp.fy = 1450, kp.cx = 511.5, kp.cy = 383.5;
  Rigid3 projector_from_camera = Rigid3::Identity();
  projector_from_camera.linear() = RotationFromEulerXyzDeg({1, 4, -1});
  projector_from_camera.translation() = Eigen::Vector3d(-0.15, 0.01, 0.005);
  const CircleGrid corners{9, 6, 0.04, -0.16, 0.1};
  Rng rng(StreamKey(3, 0, "graycode_views"));
  std::vector<GrayCodeView> views;
  for (int v = 0; v < 10; ++v) {
    Rigid3 camera_from_board = Rigid3::Identity();
    camera_from_board.linear() = RotationFromEulerXyzDeg(
        {180 + rng.Uniform(-30, 30), rng.Uniform(-30, 30), rng.Uniform(-10, 10)});
    camera_from_board.translation() =
        Eigen::Vector3d(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.08, 0.08), rng.Uniform(0.8, 1.1));
    GrayCodeView view;
    int k = 0;
    for (const auto& p : corners.Points()) {
      const Eigen::Vector3d x = camera_from_board * Eigen::Vector3d(p.x, p.y, p.z);
      const Eigen::Vector2d c = kc.Project(x), q = kp.Project(projector_from_camera * x);
      view.camera_px.emplace_back(float(c.x() + rng.Normal(0, 0.05)),
                                  float(c.y() + rng.Normal(0, 0.05)));
      if (k % 7 != 3) {  // some corners did not decode
        view.projector_px.emplace_back(float(q.x() + rng.Normal(0, 0.05)),
                                       float(q.y() + rng.Normal(0, 0.05)));
        view.projector_index.push_back(k);
      }
      ++k;
    }
    views.push_back(view);
  }
  int nc = 0, np = 0, nv = 0;
  const auto c = CalibrateProcamGrayCode(views, corners, cv::Size(640, 480), cv::Size(1024, 768),
                                         GrayCodeOptions(), &nc, &np, &nv);
  ASSERT_TRUE(c);
  EXPECT_EQ(nc, 540);
  EXPECT_EQ(np, 460);
  EXPECT_EQ(nv, 10);
  EXPECT_NEAR(c->K_camera(0, 0), 620, 2);
  EXPECT_NEAR(c->K_projector(0, 0), 1450, 6);
  EXPECT_NEAR(c->D_camera[0], -0.12, 0.01);
  // The per-point RMS of 0.05 px-per-axis noise is 0.05 sqrt(2) less what the fit absorbs.
  EXPECT_NEAR(c->camera_rms_px, 0.0707, 0.01);
  EXPECT_NEAR(DofCorrectedRms(c->camera_rms_px, nc, 8 + 6 * 10), 0.0707, 0.008);
  EXPECT_NEAR(c->T[0], -0.15, 0.003);
  const Eigen::Matrix3d R = projector_from_camera.linear();  // column-major
  EXPECT_LT(cv::norm(cv::Mat(c->R) - cv::Mat(cv::Matx33d(R.data()).t())), 2e-3);
  // Too few views for the projector: no calibration.
  views.resize(3);
  EXPECT_FALSE(CalibrateProcamGrayCode(views, corners, cv::Size(640, 480), cv::Size(1024, 768),
                                       GrayCodeOptions()));
}

TEST(GrayCodeTest, OptionsNameTheField) {
  GrayCodeOptions o;
  o.window_half_px = 0;
  EXPECT_NE(o.Validate().find("window_half_px"), std::string::npos);
}

}  // namespace
}  // namespace procamsim
