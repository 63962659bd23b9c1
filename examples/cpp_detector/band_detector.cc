#include "band_detector.h"

#include <opencv2/imgproc.hpp>

#include "eval/scenario_parse.h"
#include "eval/touch_detectors.h"
#include "eval/yaml_reader.h"

using namespace procamsim;

std::string BandOptions::Validate() const {
  if (!(low_mm >= 0 && low_mm < 200)) return "low_mm must be in [0, 200)";
  if (!(high_mm > low_mm && high_mm <= 200)) return "high_mm must be in (low_mm, 200]";
  if (min_blob_px < 1) return "min_blob_px must be >= 1";
  return "";
}

bool BandDetector::SetUp(const TouchSetup& setup, const TouchSetupFrames& frames,
                         std::string* why) {
  setup_ = setup;
  cv::invertAffineTransform(setup.menu_to_projector, projector_to_menu_);
  table_ = FitReferencePlane(frames.empty, ReferencePlaneOptions());
  if (!table_) *why = "no table plane";
  return bool(table_);
}

std::vector<TouchEvent> BandDetector::Process(const DepthFrame& frame) {
  const cv::Mat1f h = HeightMapMm(frame, *table_);
  const double base = setup_.plate_height_mm;
  const cv::Mat1b band = (h > base + o_.low_mm) & (h < base + o_.high_mm);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(band, labels, stats, centroids, 8, CV_32S);
  int best = -1, area = o_.min_blob_px - 1;
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) > area)
      best = i, area = stats.at<int>(i, cv::CC_STAT_AREA);
  int candidate = -1;
  cv::Point2f menu_px;
  if (best > 0) {
    const cv::Point2d c(centroids.at<double>(best, 0), centroids.at<double>(best, 1));
    const cv::Point2d q = setup_.calibration(c, base);
    const cv::Matx23d& A = projector_to_menu_;
    menu_px = cv::Point2f(float(A(0, 0) * q.x + A(0, 1) * q.y + A(0, 2)),
                          float(A(1, 0) * q.x + A(1, 1) * q.y + A(1, 2)));
    candidate = setup_.menu.ButtonAt(menu_px);
  }
  std::vector<TouchEvent> events;
  debounce_.Step(
      candidate, frame.timestamp_s, [&] { return menu_px; }, &events);
  return events;
}

void RegisterBandDetector() {
  RegisterTouchDetector(
      {"band_threshold",
       "example: heights above the table plane in a band over the plate, largest blob",
       [](YamlMap* m, const DetectorContext&) -> DetectorFactory {
         BandOptions o;
         if (m) {
           o.low_mm = m->Double("low_mm", o.low_mm);
           o.high_mm = m->Double("high_mm", o.high_mm);
           o.min_blob_px = int(m->Int("min_blob_px", o.min_blob_px));
           Finish(*m, o.Validate());
         }
         return [o] { return std::make_unique<BandDetector>(o); };
       }});
}
