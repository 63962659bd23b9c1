#include "core/calib/disk_detector.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>
#include "core/util/options.h"

namespace procamsim {

std::string DiskDetectorOptions::Validate() const {
  if (!(min_rise_mm > 0)) return "min_rise_mm must be positive";
  if (open_iterations < 0) return "open_iterations must be >= 0";
  if (!(min_area_px >= 5 && max_area_px > min_area_px))
    return "need 5 <= min_area_px < max_area_px";
  if (!(min_axis_ratio >= 0 && min_axis_ratio < 1)) return "min_axis_ratio must be in [0, 1)";
  return "";
}

namespace {
double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

std::optional<DiskDetection> DetectDisk(const cv::Mat1f& before, const cv::Mat1f& after,
                                        const CameraIntrinsics& k, const Plane& reference,
                                        const DiskDetectorOptions& o) {
  RequireValid(o, "DiskDetectorOptions");
  cv::Mat1b mask(after.size(), uchar(0));
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u)
      if (before(v, u) > 0 && after(v, u) > 0 && before(v, u) - after(v, u) > o.min_rise_mm)
        mask(v, u) = 255;
  if (o.open_iterations > 0)
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1),
                     o.open_iterations);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  int best = -1;
  double best_area = 0;
  for (size_t i = 0; i < contours.size(); ++i) {
    const double a = cv::contourArea(contours[i]);
    if (a < o.min_area_px || a > o.max_area_px || a <= best_area || contours[i].size() < 5)
      continue;
    const cv::RotatedRect e = cv::fitEllipse(contours[i]);
    const double ratio = std::min(e.size.width, e.size.height) /
                         std::max(1e-9f, std::max(e.size.width, e.size.height));
    if (ratio >= o.min_axis_ratio) best = int(i), best_area = a;
  }
  if (best < 0) return std::nullopt;
  const cv::RotatedRect e = cv::fitEllipse(contours[best]);
  cv::Mat1b disk(mask.size(), uchar(0));
  cv::drawContours(disk, contours, best, cv::Scalar(255), cv::FILLED);
  const cv::Mat1f heights = HeightMapMm(after, k, reference);
  std::vector<double> h, z;
  for (int v = 0; v < disk.rows; ++v)
    for (int u = 0; u < disk.cols; ++u)
      if (disk(v, u) && mask(v, u)) h.push_back(heights(v, u)), z.push_back(after(v, u));
  if (h.empty()) return std::nullopt;
  DiskDetection d;
  d.centre_px = e.center;
  d.axes_px = e.size;
  d.height_mm = Median(h);
  d.depth_mm = Median(z);
  d.pixels = int(h.size());
  return d;
}

}  // namespace procamsim
