#include "core/calib/dlt.h"

#include <filesystem>

#include <stdexcept>

#include <gtest/gtest.h>

#include "core/util/testing.h"

#include "core/geometry/camera.h"
#include "core/geometry/pose.h"
#include "core/util/random.h"

namespace procamsim {
namespace {

// A true projector: camera-frame point -> projector pixel.
struct TrueProjector {
  CameraIntrinsics k = [] {
    CameraIntrinsics c;
    c.width = 1024, c.height = 768, c.fx = c.fy = 1100, c.cx = 511.5, c.cy = 383.5;
    return c;
  }();
  Rigid3 projector_from_camera = [] {
    Rigid3 T = Rigid3::Identity();
    T.linear() = RotationFromEulerXyzDeg({3, -5, 2});
    T.translation() = Eigen::Vector3d(0.12, -0.03, 0.02);
    return T;
  }();
  Eigen::Vector2d operator()(const Eigen::Vector3d& x) const {
    return k.Project(projector_from_camera * x);
  }
};

std::vector<Eigen::Vector3d> Points(int n, double z_spread, uint64_t seed) {
  Rng rng(StreamKey(seed, 0, "dlt"));
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i)
    out.emplace_back(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.2, 0.2),
                     1.0 - rng.Uniform(0, z_spread));
  return out;
}

TEST(DltTest, ExactOnNoiselessNonCoplanarPoints) {
  const TrueProjector proj;
  const auto X = Points(30, 0.15, 1);
  std::vector<Eigen::Vector2d> q;
  for (const auto& x : X) q.push_back(proj(x));
  const auto fit = FitDlt11(X, q, {});
  ASSERT_TRUE(fit);
  EXPECT_LT(fit->reproj_rms_px, 1e-6);
  EXPECT_FALSE(fit->coplanar);
  // And off the calibration points, anywhere in the volume.
  for (const auto& x : Points(50, 0.3, 2)) EXPECT_LT((fit->dlt.Apply(x) - proj(x)).norm(), 1e-5);
}

// Pixel noise of 0.5 px per axis on 12 points: the residual shrinks by the 11
// parameters fitted, the corrected RMS comes back to the noise's sqrt(2) * 0.5
// (averaged over 200 draws; one draw's estimate varies by ~20%).
TEST(DltTest, DofCorrectedRmsRecoversThePixelNoise) {
  const TrueProjector proj;
  double raw2 = 0, dof2 = 0;
  const int draws = 200;
  for (int d = 0; d < draws; ++d) {
    const auto X = Points(12, 0.15, 100 + d);
    Rng rng(StreamKey(100 + d, 0, "pixel_noise"));
    std::vector<Eigen::Vector2d> q;
    for (const auto& x : X)
      q.push_back(proj(x) + Eigen::Vector2d(rng.Normal(0, 0.5), rng.Normal(0, 0.5)));
    DltOptions o;
    o.refine = true, o.huber_px = 1e3;  // geometric least squares: the correction's premise
    const auto fit = FitDlt11(X, q, o);
    ASSERT_TRUE(fit);
    raw2 += fit->reproj_rms_px * fit->reproj_rms_px;
    dof2 += fit->reproj_rms_px_dof * fit->reproj_rms_px_dof;
  }
  const double sigma = 0.5 * std::sqrt(2.0);
  EXPECT_NEAR(std::sqrt(dof2 / draws), sigma, 0.05 * sigma);
  EXPECT_NEAR(std::sqrt(raw2 / draws), sigma * std::sqrt(1 - 11.0 / 24), 0.05 * sigma);
}

TEST(DltTest, NormalizationAndRefinementHelpUnderNoise) {
  const TrueProjector proj;
  const auto X = Points(40, 0.15, 3);
  Rng rng(StreamKey(4, 0, "noise"));
  std::vector<Eigen::Vector2d> q;
  for (const auto& x : X)
    q.push_back(proj(x) + Eigen::Vector2d(rng.Normal(0, 0.5), rng.Normal(0, 0.5)));
  q[7] += Eigen::Vector2d(40, -25);  // one gross outlier
  auto held_out_rms = [&](const Dlt11& d) {
    double s = 0;
    const auto Y = Points(200, 0.15, 5);
    for (const auto& y : Y) s += (d.Apply(y) - proj(y)).squaredNorm();
    return std::sqrt(s / Y.size());
  };
  DltOptions plain;
  const double linear = held_out_rms(FitDlt11(X, q, plain)->dlt);
  DltOptions robust;
  robust.refine = true;
  const double refined = held_out_rms(FitDlt11(X, q, robust)->dlt);
  EXPECT_LT(refined, linear);
  EXPECT_LT(refined, 1.0);
}

TEST(DltTest, CoplanarPointsAreFlagged) {
  const TrueProjector proj;
  const auto X = Points(30, 0.0, 6);
  std::vector<Eigen::Vector2d> q;
  for (const auto& x : X) q.push_back(proj(x));
  const auto fit = FitDlt11(X, q, {});
  ASSERT_TRUE(fit);
  EXPECT_TRUE(fit->coplanar);
  EXPECT_LT(fit->reproj_rms_px, 1e-6);  // fits its own plane perfectly
  EXPECT_FALSE(FitDlt11({X.begin(), X.begin() + 5}, {q.begin(), q.begin() + 5}, {}));
}

TEST(DltTest, SaveLoadRoundTrip) {
  Dlt11 d;
  d.P << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12;
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_dlt_test.yaml").string();
  SaveDlt(path, d);
  EXPECT_EQ(LoadDlt(path).P, d.P);
  std::filesystem::remove(path);
  EXPECT_THROW(LoadDlt(path), std::runtime_error);
}

}  // namespace
}  // namespace procamsim

namespace procamsim {
namespace {

TEST(DltTest, ValidateRefusesNonFiniteAndDegenerateMaps) {
  Dlt11 d;
  EXPECT_NE(d.Validate(), "");  // all zeros
  d.P << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1;
  EXPECT_EQ(d.Validate(), "");
  Dlt11 line = d;
  line.P.row(1) = 2 * line.P.row(0);  // rows dependent: the image collapses to a line
  EXPECT_NE(line.Validate().find("degenerate"), std::string::npos);
  d.P(0, 0) = NAN;
  EXPECT_NE(d.Validate().find("non-finite"), std::string::npos);
}

}  // namespace
}  // namespace procamsim

namespace procamsim {
namespace {

TEST(DltTestOptions, BadOptionsThrowNamingTheField) {
  DltOptions o;
  o.huber_px = 0;
  ExpectThrowsNaming([&] { FitDlt11({}, {}, o); }, "huber_px");
}

}  // namespace
}  // namespace procamsim
