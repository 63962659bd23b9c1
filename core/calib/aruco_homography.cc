#include "core/calib/aruco_homography.h"

#include "core/util/matrix_io.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include "core/util/options.h"

namespace procamsim {

std::string ArucoPatternOptions::Validate() const {
  if (width < 64 || height < 64) return "pattern size must be at least 64x64";
  if (marker_px < 16) return "marker_px must be >= 16";
  if (margin_px < 0 || 2 * (margin_px + marker_px) > std::min(width, height) + marker_px)
    return "markers and margins do not fit the image";
  if (dictionary < 0 || dictionary > cv::aruco::DICT_ARUCO_ORIGINAL)
    return "unknown ArUco dictionary";
  return "";
}

std::string ArucoCalibrationOptions::Validate() const {
  if (!(ransac_threshold_px > 0)) return "ransac_threshold_px must be positive";
  if (stable_frames < 1) return "stable_frames must be >= 1";
  if (!(stable_tolerance_px > 0)) return "stable_tolerance_px must be positive";
  return "";
}

ArucoPattern MakeArucoCalibrationPattern(const ArucoPatternOptions& o) {
  RequireValid(o, "ArucoPatternOptions");
  const auto dict = cv::aruco::getPredefinedDictionary(o.dictionary);
  ArucoPattern pat;
  pat.image = cv::Mat3b(o.height, o.width, cv::Vec3b(255, 255, 255));
  const int m = o.marker_px, g = o.margin_px;
  const cv::Point tl[4] = {
      {g, g}, {o.width - g - m, g}, {o.width - g - m, o.height - g - m}, {g, o.height - g - m}};
  for (int id = 0; id < 4; ++id) {
    cv::Mat marker, bgr;
    cv::aruco::drawMarker(dict, id, m, marker, 1);
    cv::cvtColor(marker, bgr, cv::COLOR_GRAY2BGR);
    bgr.copyTo(pat.image(cv::Rect(tl[id].x, tl[id].y, m, m)));
    // Pixel centres are integers, so a marker covering [x, x + m) has its centre at x + (m - 1)
    // / 2.
    pat.centres[id] = cv::Point2f(tl[id].x + (m - 1) / 2.f, tl[id].y + (m - 1) / 2.f);
  }
  return pat;
}

std::map<int, cv::Point2f> DetectMarkerCentres(const cv::Mat& image, int dictionary) {
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else
    gray = image;
  const auto dict = cv::aruco::getPredefinedDictionary(dictionary);
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, dict, corners, ids, params);
  std::map<int, cv::Point2f> centres;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0 || ids[i] > 3 || centres.count(ids[i])) continue;
    // The centre is where the diagonals cross: the mean of the corners is not
    // the projected centre under perspective (it was 0.6 px off in the tests).
    const cv::Vec3d l1 = cv::Vec3d(corners[i][0].x, corners[i][0].y, 1)
                             .cross(cv::Vec3d(corners[i][2].x, corners[i][2].y, 1));
    const cv::Vec3d l2 = cv::Vec3d(corners[i][1].x, corners[i][1].y, 1)
                             .cross(cv::Vec3d(corners[i][3].x, corners[i][3].y, 1));
    const cv::Vec3d c = l1.cross(l2);
    if (std::abs(c[2]) < 1e-12) continue;
    centres[ids[i]] = cv::Point2f(float(c[0] / c[2]), float(c[1] / c[2]));
  }
  return centres;
}

std::optional<cv::Matx33d> FitCameraToProjector(const std::map<int, cv::Point2f>& cam,
                                                const std::array<cv::Point2f, 4>& proj,
                                                double threshold) {
  std::vector<cv::Point2f> src, dst;
  for (const auto& [id, c] : cam) src.push_back(c), dst.push_back(proj[id]);
  if (src.size() < 4) return std::nullopt;
  const cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, threshold);
  if (H.empty()) return std::nullopt;
  return cv::Matx33d(H);
}

cv::Point2d ApplyHomography(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

ArucoHomographyCalibrator::ArucoHomographyCalibrator(const ArucoCalibrationOptions& options,
                                                     const ArucoPattern& pattern, int dictionary)
    : options_(options), pattern_(pattern), dictionary_(dictionary) {
  RequireValid(options, "ArucoCalibrationOptions");
}

bool ArucoHomographyCalibrator::AddFrame(const cv::Mat& image) {
  if (accepted_) return true;
  const auto centres = DetectMarkerCentres(image, dictionary_);
  bool stable = centres.size() == 4 && last_.size() == 4;
  if (stable)
    for (const auto& [id, c] : centres)
      stable &= cv::norm(c - last_.at(id)) <= options_.stable_tolerance_px;
  stable_ = centres.size() == 4 ? (stable ? stable_ + 1 : 1) : 0;
  last_ = centres;
  if (stable_ >= options_.stable_frames) {
    if (auto H = FitCameraToProjector(centres, pattern_.centres, options_.ransac_threshold_px)) {
      H_ = *H;
      accepted_ = true;
    }
  }
  return accepted_;
}

cv::Matx33d TranslationalPoseUpdate(const cv::Matx33d& H_old, double dyaw, double dpitch, int W,
                                    int Himg, double fov_v, double sign) {
  const double t = 2 * std::tan(fov_v / 2);
  const double dx = sign * W * std::tan(dyaw) / t, dy = sign * Himg * std::tan(dpitch) / t;
  const cv::Matx33d T(1, 0, dx, 0, 1, dy, 0, 0, 1);
  return T * H_old;
}

void SaveHomography(const std::string& path, const cv::Matx33d& H) {
  SaveMatrixYaml(path, "camera_to_projector", cv::Mat(H));
}

cv::Matx33d LoadHomography(const std::string& path) {
  return cv::Matx33d(LoadMatrixYaml(path, "camera_to_projector", 3, 3));
}

}  // namespace procamsim
