#include "core/touch/wilson_touch.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include "core/util/options.h"

namespace procamsim {

std::string WilsonTouchOptions::Validate() const {
  if (background_frames < 1 || background_frames > 1000)
    return "background_frames must be in 1..1000";
  if (!(far_margin_mm >= 0 && far_margin_mm <= 100)) return "far_margin_mm must be in [0, 100]";
  if (!(near_mm > far_margin_mm && near_mm <= 500))
    return "near_mm must be in (far_margin_mm, 500]";
  if (smooth_px < 1 || smooth_px > 15 || smooth_px % 2 == 0) return "smooth_px must be odd, 1..15";
  if (min_blob_px < 1 || min_blob_px > 1000000) return "min_blob_px must be in 1..1000000";
  if (press_frames < 1 || press_frames > 100 || release_frames < 1 || release_frames > 100)
    return "press_frames and release_frames must be in 1..100";
  return "";
}

WilsonTouchDetector::WilsonTouchDetector(const WilsonTouchOptions& options)
    : options_(options), debounce_(options.press_frames, options.release_frames) {
  RequireValid(options, "WilsonTouchOptions");
}

bool WilsonTouchDetector::SetUp(const TouchSetup& setup, const TouchSetupFrames& frames,
                                std::string* why) {
  setup_ = setup;
  cv::invertAffineTransform(setup.menu_to_projector, projector_to_menu_);
  table_ = FitReferencePlane(frames.empty, ReferencePlaneOptions());
  if (!table_) return *why = "no table plane in the empty frame", false;
  if (frames.surface.empty()) return *why = "no surface frames", false;
  const cv::Size size = frames.surface[0].depth_mm.size();
  near_mm_ = cv::Mat1f(size, 0.f), far_mm_ = cv::Mat1f(size, 0.f),
  surface_height_mm_ = cv::Mat1f(size, 0.f);
  const int n = int(frames.surface.size());
  std::vector<uint16_t> seen;
  const CameraIntrinsics& k = frames.surface[0].intrinsics;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      seen.clear();
      for (const DepthFrame& f : frames.surface)
        if (const uint16_t d = f.depth_mm(v, u)) seen.push_back(d);
      // A pixel the surface returns in fewer than half the frames has no usable background.
      if (2 * int(seen.size()) < n || seen.empty()) continue;
      std::sort(seen.begin(), seen.end());
      const double surface = seen[seen.size() / 2];
      const Eigen::Vector3d p = BackProject(k, u, v, surface / 1000);
      const double h = 1000 * table_->HeightM(p);
      // Heights change by n . ray (ray with z = 1) per unit of planar depth.
      const double cos_ray = std::max(0.2, std::abs(table_->normal.dot(p / p.z())));
      surface_height_mm_(v, u) = float(h);
      far_mm_(v, u) = float(seen.front() - options_.far_margin_mm / cos_ray);
      near_mm_(v, u) = float(surface - options_.near_mm / cos_ray);
    }
  touch_ = cv::Mat1b(size, uchar(0));
  return true;
}

std::vector<TouchEvent> WilsonTouchDetector::Process(const DepthFrame& frame) {
  Measure(frame);
  return Decide(stats_, centroids_, blobs_, frame.timestamp_s);
}

bool WilsonTouchDetector::MeasuresLike(const TouchDetector& other) const {
  const auto* o = dynamic_cast<const WilsonTouchDetector*>(&other);
  if (!o || near_mm_.empty() || o->near_mm_.empty()) return false;
  const WilsonTouchOptions &a = options_, &b = o->options_;
  const auto same = [](const cv::Mat1f& x, const cv::Mat1f& y) {
    return x.size() == y.size() && cv::norm(x, y, cv::NORM_INF) == 0;
  };
  return a.background_frames == b.background_frames && a.far_margin_mm == b.far_margin_mm &&
         a.near_mm == b.near_mm && a.smooth_px == b.smooth_px && same(near_mm_, o->near_mm_) &&
         same(far_mm_, o->far_mm_) && same(surface_height_mm_, o->surface_height_mm_);
}

std::vector<TouchEvent> WilsonTouchDetector::ProcessMeasured(const TouchDetector& measured,
                                                             const DepthFrame& frame) {
  const auto& m = static_cast<const WilsonTouchDetector&>(measured);
  return Decide(m.stats_, m.centroids_, m.blobs_, frame.timestamp_s);
}

void WilsonTouchDetector::Measure(const DepthFrame& frame) {
  if (touch_.u && touch_.u->refcount > 1)
    touch_ = cv::Mat1b(touch_.size(), uchar(0));  // a clone's own image
  for (int v = 0; v < touch_.rows; ++v) {
    const uint16_t* d = frame.depth_mm.ptr<uint16_t>(v);
    const float *lo = near_mm_.ptr<float>(v), *hi = far_mm_.ptr<float>(v);
    uchar* t = touch_.ptr<uchar>(v);
    for (int u = 0; u < touch_.cols; ++u)
      t[u] = d[u] && hi[u] > 0 && d[u] > lo[u] && d[u] < hi[u] ? 255 : 0;
  }
  if (options_.smooth_px > 1) cv::medianBlur(touch_, touch_, options_.smooth_px);
  cv::Mat labels;
  // (New matrices each frame: a clone must not write into its original's.)
  stats_ = cv::Mat(), centroids_ = cv::Mat();
  blobs_ = cv::connectedComponentsWithStats(touch_, labels, stats_, centroids_, 8, CV_32S);
}

std::vector<TouchEvent> WilsonTouchDetector::Decide(const cv::Mat& stats, const cv::Mat& centroids,
                                                    int blobs, double timestamp_s) {
  std::vector<TouchEvent> events;
  int best = -1, best_area = options_.min_blob_px - 1;
  for (int i = 1; i < blobs; ++i)
    if (const int a = stats.at<int>(i, cv::CC_STAT_AREA); a > best_area) best = i, best_area = a;
  last_point_.reset();
  int candidate = -1;
  cv::Point2f menu_px;
  if (best > 0) {
    const cv::Point2f c(float(centroids.at<double>(best, 0)), float(centroids.at<double>(best, 1)));
    last_point_ = c;
    const int u = std::clamp(int(std::lround(c.x)), 0, touch_.cols - 1),
              v = std::clamp(int(std::lround(c.y)), 0, touch_.rows - 1);
    const cv::Point2d q = setup_.calibration(c, surface_height_mm_(v, u));
    const cv::Matx23d& A = projector_to_menu_;
    menu_px = cv::Point2f(float(A(0, 0) * q.x + A(0, 1) * q.y + A(0, 2)),
                          float(A(1, 0) * q.x + A(1, 1) * q.y + A(1, 2)));
    candidate = setup_.menu.ButtonAt(menu_px);
  }
  debounce_.Step(
      candidate, timestamp_s, [&] { return menu_px; }, &events);
  return events;
}

}  // namespace procamsim
