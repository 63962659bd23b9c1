// Four-marker ArUco projector-camera calibration, as the ECE 445 interactive
// projection system does it (seed 003, sections 2.3.2 and 2.4.1-2.4.2): the
// app projects ArUco markers 0-3 near the corners of the projector image, the
// camera detects them, marker centres are paired with their projector
// coordinates, and cv::findHomography (RANSAC, 5 px) gives camera -> projector.
// The homography is accepted once all four markers have been seen, stable,
// for `stable_frames` consecutive frames.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace procamsim {

struct ArucoPatternOptions {
  int width = 1024, height = 768;  // projector image
  int marker_px = 160;             // marker side, including its black border
  int margin_px = 48;              // white margin between marker and image edge
  int dictionary = 0;              // cv::aruco::PREDEFINED_DICTIONARY_NAME; 0 = DICT_4X4_50
  std::string Validate() const;
};

struct ArucoPattern {
  cv::Mat3b image;                     // white background, markers 0..3 at TL, TR, BR, BL
  std::array<cv::Point2f, 4> centres;  // marker centres in projector pixels, by id
};

ArucoPattern MakeArucoCalibrationPattern(const ArucoPatternOptions& options);

// Centres (crossing of the diagonals of the four refined corners) of the markers with ids 0..3
// found in `image`.
std::map<int, cv::Point2f> DetectMarkerCentres(const cv::Mat& image, int dictionary);

struct ArucoCalibrationOptions {
  double ransac_threshold_px = 5.0;
  int stable_frames = 5;             // consecutive frames with all four markers
  double stable_tolerance_px = 1.0;  // max centre motion between those frames
  std::string Validate() const;
};

class ArucoHomographyCalibrator {
 public:
  ArucoHomographyCalibrator(const ArucoCalibrationOptions& options, const ArucoPattern& pattern,
                            int dictionary);
  // Feeds one camera frame; returns true once the homography is accepted.
  bool AddFrame(const cv::Mat& image);
  bool accepted() const { return accepted_; }
  int stable_count() const { return stable_; }
  // camera pixel -> projector pixel (valid once accepted).
  const cv::Matx33d& camera_to_projector() const { return H_; }
  const std::map<int, cv::Point2f>& last_centres() const { return last_; }

 private:
  ArucoCalibrationOptions options_;
  ArucoPattern pattern_;
  int dictionary_;
  std::map<int, cv::Point2f> last_;
  int stable_ = 0;
  bool accepted_ = false;
  cv::Matx33d H_ = cv::Matx33d::eye();
};

// H from >= 4 camera/projector pairs (RANSAC); nullopt if OpenCV finds none.
std::optional<cv::Matx33d> FitCameraToProjector(const std::map<int, cv::Point2f>& camera_centres,
                                                const std::array<cv::Point2f, 4>& projector_centres,
                                                double ransac_threshold_px);

cv::Point2d ApplyHomography(const cv::Matx33d& H, const cv::Point2d& p);

// The paper's platform-pose update (its equations 2-3): a yaw / pitch change
// becomes an image-plane shift dx = W tan(dyaw) / (2 tan(fov_v / 2)),
// dy = H tan(dpitch) / (2 tan(fov_v / 2)), applied as H_new = T(dx, dy) H_old.
// `sign` picks the direction convention (the paper leaves it open).
cv::Matx33d TranslationalPoseUpdate(const cv::Matx33d& H_old, double dyaw_rad, double dpitch_rad,
                                    int image_width, int image_height, double fov_v_rad,
                                    double sign = 1.0);

// OpenCV FileStorage YAML with key "camera_to_projector".
void SaveHomography(const std::string& path, const cv::Matx33d& H);
cv::Matx33d LoadHomography(const std::string& path);  // throws std::runtime_error

}  // namespace procamsim
