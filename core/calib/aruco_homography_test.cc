#include "core/calib/aruco_homography.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace procamsim {
namespace {

// A camera image of the projector pattern through a known projector -> camera homography.
cv::Mat3b Observe(const ArucoPattern& pat, const cv::Matx33d& projector_to_camera) {
  cv::Mat3b img;
  cv::warpPerspective(pat.image, img, cv::Mat(projector_to_camera), cv::Size(640, 480),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(90, 90, 90));
  return img;
}

cv::Matx33d TruePtoC() {
  // Scale down, shear a little, perspective.
  return cv::Matx33d(0.52, 0.04, 40, -0.03, 0.50, 50, 0.00004, 0.00006, 1);
}

TEST(ArucoHomographyTest, PatternCentresAreWhereMarkersAre) {
  const ArucoPattern pat = MakeArucoCalibrationPattern({});
  EXPECT_FLOAT_EQ(pat.centres[0].x, 48 + 79.5f);
  EXPECT_FLOAT_EQ(pat.centres[2].y, 768 - 48 - 160 + 79.5f);
  const auto found = DetectMarkerCentres(pat.image, 0);
  ASSERT_EQ(found.size(), 4u);
  for (int id = 0; id < 4; ++id) EXPECT_LT(cv::norm(found.at(id) - pat.centres[id]), 0.6) << id;
}

TEST(ArucoHomographyTest, RecoversTheHomographyWithinAFractionOfAPixel) {
  const ArucoPattern pat = MakeArucoCalibrationPattern({});
  const cv::Matx33d PtoC = TruePtoC();
  ArucoHomographyCalibrator cal({}, pat, 0);
  const cv::Mat3b img = Observe(pat, PtoC);
  int frames = 0;
  while (!cal.AddFrame(img)) ASSERT_LT(++frames, 10);
  EXPECT_EQ(frames + 1, 5);  // accepted on the fifth stable frame
  // 48 points on an 8 x 6 grid inside the marker quadrilateral.
  double sum2 = 0, worst = 0;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 8; ++i) {
      const cv::Point2d q(pat.centres[0].x + (pat.centres[1].x - pat.centres[0].x) * (i + 0.5) / 8,
                          pat.centres[0].y + (pat.centres[3].y - pat.centres[0].y) * (j + 0.5) / 6);
      const cv::Point2d p = ApplyHomography(PtoC, q);
      const double e = cv::norm(ApplyHomography(cal.camera_to_projector(), p) - q);
      sum2 += e * e, worst = std::max(worst, e);
    }
  std::printf("warped-image 48-point check: rms %.3f px, max %.3f px\n", std::sqrt(sum2 / 48),
              worst);
  EXPECT_LT(std::sqrt(sum2 / 48), 0.5);  // measured 0.367
  EXPECT_LT(worst, 0.8);                 // measured 0.555
}

TEST(ArucoHomographyTest, StabilityCountResetsOnMissingOrMovingMarkers) {
  const ArucoPattern pat = MakeArucoCalibrationPattern({});
  ArucoCalibrationOptions o;
  o.stable_frames = 3;
  ArucoHomographyCalibrator cal(o, pat, 0);
  const cv::Mat3b a = Observe(pat, TruePtoC());
  cv::Matx33d shifted = TruePtoC();
  shifted(0, 2) += 6;  // everything moves 6 px
  const cv::Mat3b b = Observe(pat, shifted);
  cv::Mat3b blank(480, 640, cv::Vec3b(200, 200, 200));
  EXPECT_FALSE(cal.AddFrame(a));
  EXPECT_FALSE(cal.AddFrame(a));
  EXPECT_EQ(cal.stable_count(), 2);
  EXPECT_FALSE(cal.AddFrame(b));  // moved: starts again
  EXPECT_EQ(cal.stable_count(), 1);
  EXPECT_FALSE(cal.AddFrame(blank));
  EXPECT_EQ(cal.stable_count(), 0);
  EXPECT_FALSE(cal.AddFrame(b));
  EXPECT_FALSE(cal.AddFrame(b));
  EXPECT_TRUE(cal.AddFrame(b));
}

TEST(ArucoHomographyTest, TranslationalUpdateMatchesThePapersFormula) {
  const cv::Matx33d H = cv::Matx33d::eye();
  const double fov = 2 * std::atan(240.0 / 600);
  const cv::Matx33d U = TranslationalPoseUpdate(H, 5 * M_PI / 180, -2 * M_PI / 180, 640, 480, fov);
  EXPECT_NEAR(U(0, 2), 640 * std::tan(5 * M_PI / 180) / (2 * std::tan(fov / 2)), 1e-9);
  EXPECT_NEAR(U(1, 2), 480 * std::tan(-2 * M_PI / 180) / (2 * std::tan(fov / 2)), 1e-9);
  EXPECT_EQ(U(0, 0), 1);
  EXPECT_EQ(U(2, 2), 1);
}

TEST(ArucoHomographyTest, SaveLoadRoundTripAndBadFiles) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_h_test.yaml").string();
  SaveHomography(path, TruePtoC());
  const cv::Matx33d back = LoadHomography(path);
  EXPECT_EQ(cv::norm(back - TruePtoC()), 0);
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("%YAML:1.0\n---\nother: 1\n", f);
  std::fclose(f);
  EXPECT_THROW(LoadHomography(path), std::runtime_error);
  EXPECT_THROW(LoadHomography(path + ".missing"), std::runtime_error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace procamsim
