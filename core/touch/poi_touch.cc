#include "core/touch/poi_touch.h"
#include "core/touch/touch_detector.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include "core/util/options.h"

namespace procamsim {

std::string PoiTouchOptions::Validate() const {
  if (!(band_low_mm >= 0 && band_low_mm <= 1000)) return "band_low_mm must be in [0, 1000] mm";
  if (!(band_high_mm > band_low_mm && band_high_mm <= 1000))
    return "band_high_mm must be in (band_low_mm, 1000] mm";
  if (min_pixels < 1 || min_pixels > 1000000) return "min_pixels must be in 1..1000000";
  if (open_iterations < 0 || open_iterations > 20) return "open_iterations must be in 0..20";
  if (!(plate_min_height_mm > 0 && plate_max_height_mm > plate_min_height_mm))
    return "need 0 < plate_min_height_mm < plate_max_height_mm";
  if (plate_min_area_px < 16) return "plate_min_area_px must be >= 16";
  if (press_frames < 1 || press_frames > 100) return "press_frames must be in 1..100";
  if (release_frames < 1 || release_frames > 100) return "release_frames must be in 1..100";
  return "";
}

MenuLayout MenuLayout::Grid(cv::Size size, int cols, int rows, int gap) {
  MenuLayout m;
  m.size = size;
  const int w = (size.width - (cols + 1) * gap) / cols, h = (size.height - (rows + 1) * gap) / rows;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
      m.buttons.emplace_back(gap + i * (w + gap), gap + j * (h + gap), w, h);
  return m;
}

int MenuLayout::ButtonAt(const cv::Point2f& p) const {
  for (size_t i = 0; i < buttons.size(); ++i)
    if (buttons[i].contains(cv::Point(int(p.x), int(p.y)))) return int(i);
  return -1;
}

PoiTouchPipeline::PoiTouchPipeline(const PoiTouchOptions& options, const MenuLayout& menu,
                                   CameraToProjector calibration)
    : options_(options),
      menu_(menu),
      calibration_(std::move(calibration)),
      debounce_(options.press_frames, options.release_frames) {
  RequireValid(options, "PoiTouchOptions");
}

bool PoiTouchPipeline::SetReference(const DepthFrame& empty, const ReferencePlaneOptions& options) {
  reference_ = FitReferencePlane(empty, options);
  if (!reference_) return false;
  n_dot_ray_ = NormalDotRays(empty.intrinsics, *reference_);
  return true;
}

bool PoiTouchPipeline::DetectPlate(const DepthFrame& frame) {
  if (!reference_) return false;
  const cv::Mat1f h = HeightMapMm(frame, n_dot_ray_, *reference_);
  cv::Mat1b mask = (h > options_.plate_min_height_mm) & (h < options_.plate_max_height_mm);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  int best = -1;
  double best_area = options_.plate_min_area_px;
  for (size_t i = 0; i < contours.size(); ++i)
    if (const double a = cv::contourArea(contours[i]); a >= best_area) best = int(i), best_area = a;
  if (best < 0) return false;
  PlateGeometry g;
  g.outline_camera = cv::minAreaRect(contours[best]);
  std::vector<float> heights;
  cv::Mat1b inside(mask.size(), uchar(0));
  cv::drawContours(inside, contours, best, cv::Scalar(255), cv::FILLED);
  for (int v = 0; v < h.rows; ++v)
    for (int u = 0; u < h.cols; ++u)
      if (inside(v, u) && mask(v, u)) heights.push_back(h(v, u));
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  g.height_mm = heights[heights.size() / 2];
  // Corners in camera pixels, ordered so that the menu's top-left goes to the
  // corner nearest the image's top-left along the rectangle's long side.
  cv::Point2f c[4];
  g.outline_camera.points(c);
  std::array<cv::Point2f, 4> pc;
  // Start at the corner with the smallest u + v; go round so that the first edge is the long one.
  int start = 0;
  for (int i = 1; i < 4; ++i)
    if (c[i].x + c[i].y < c[start].x + c[start].y) start = i;
  const cv::Point2f next = c[(start + 1) % 4], prev = c[(start + 3) % 4];
  const bool forward = cv::norm(next - c[start]) >= cv::norm(prev - c[start]);
  for (int i = 0; i < 4; ++i) pc[i] = c[(start + (forward ? i : 4 - i)) % 4];
  for (int i = 0; i < 4; ++i) {
    const cv::Point2d q = calibration_(pc[i], g.height_mm);
    g.corners_projector[i] = cv::Point2f(float(q.x), float(q.y));
  }
  const cv::Point2f menu_corners[3] = {
      {0, 0}, {float(menu_.size.width), 0}, {float(menu_.size.width), float(menu_.size.height)}};
  const cv::Point2f dst[3] = {g.corners_projector[0], g.corners_projector[1],
                              g.corners_projector[2]};
  g.menu_to_projector = cv::Matx23d(cv::getAffineTransform(menu_corners, dst));
  // The band image's warp: camera pixel -> projector (at the band's middle height) -> menu (inverse
  // of M).
  const double band_h = g.height_mm + (options_.band_low_mm + options_.band_high_mm) / 2;
  std::vector<cv::Point2f> cam_pts, menu_pts;
  cv::Matx23d Minv;
  cv::invertAffineTransform(g.menu_to_projector, Minv);
  for (const auto& p : pc) {
    const cv::Point2d q = calibration_(p, band_h);
    cam_pts.push_back(p);
    menu_pts.emplace_back(float(Minv(0, 0) * q.x + Minv(0, 1) * q.y + Minv(0, 2)),
                          float(Minv(1, 0) * q.x + Minv(1, 1) * q.y + Minv(1, 2)));
  }
  g.camera_to_menu = cv::Matx33d(cv::getPerspectiveTransform(cam_pts, menu_pts));
  g.menu_to_camera = g.camera_to_menu.inv();
  // Camera pixels outside the menu's quad warp outside the menu image: only the
  // quad's bounding box needs heights.
  std::vector<cv::Point2f> menu_quad = {{0, 0},
                                        {float(menu_.size.width), 0},
                                        {float(menu_.size.width), float(menu_.size.height)},
                                        {0, float(menu_.size.height)}};
  std::vector<cv::Point2f> cam_quad;
  cv::perspectiveTransform(menu_quad, cam_quad, cv::Mat(g.menu_to_camera));
  g.camera_roi = (cv::boundingRect(cam_quad) + cv::Size(4, 4) - cv::Point(2, 2)) &
                 cv::Rect(0, 0, frame.depth_mm.cols, frame.depth_mm.rows);
  plate_ = g;
  return true;
}

std::vector<TouchEvent> PoiTouchPipeline::Process(const DepthFrame& frame) {
  Measure(frame);
  return Decide(menu_mask_, best_, best_count_, frame.timestamp_s);
}

bool PoiTouchPipeline::MeasuresLike(const PoiTouchPipeline& o) const {
  if (!reference_ || !plate_ || !o.reference_ || !o.plate_) return false;
  const auto same33 = [](const cv::Matx33d& a, const cv::Matx33d& b) {
    for (int i = 0; i < 9; ++i)
      if (a.val[i] != b.val[i]) return false;
    return true;
  };
  bool same = options_.band_low_mm == o.options_.band_low_mm &&
              options_.band_high_mm == o.options_.band_high_mm &&
              std::max(0, options_.open_iterations) == std::max(0, o.options_.open_iterations) &&
              menu_.size == o.menu_.size && menu_.buttons == o.menu_.buttons &&
              reference_->normal == o.reference_->normal && reference_->d == o.reference_->d &&
              plate_->height_mm == o.plate_->height_mm &&
              plate_->camera_roi == o.plate_->camera_roi &&
              same33(plate_->camera_to_menu, o.plate_->camera_to_menu) &&
              same33(plate_->menu_to_camera, o.plate_->menu_to_camera) &&
              n_dot_ray_.size() == o.n_dot_ray_.size();
  return same && cv::norm(n_dot_ray_, o.n_dot_ray_, cv::NORM_INF) == 0;
}

std::vector<TouchEvent> PoiTouchPipeline::ProcessMeasured(const PoiTouchPipeline& measured,
                                                          double timestamp_s) {
  return Decide(measured.menu_mask_, measured.best_, measured.best_count_, timestamp_s);
}

void PoiTouchPipeline::Measure(const DepthFrame& frame) {
  best_ = -1, best_count_ = 0;
  if (reference_ && plate_) {
    const cv::Rect& r = plate_->camera_roi;
    const cv::Mat1f h = HeightMapMm(frame.depth_mm(r), n_dot_ray_(r), *reference_);
    const cv::Mat1b band = (h > plate_->height_mm + options_.band_low_mm) &
                           (h < plate_->height_mm + options_.band_high_mm);
    // (A copy of a pipeline must not write into its original's mask.)
    if (menu_mask_.size() != menu_.size || (menu_mask_.u && menu_mask_.u->refcount > 1))
      menu_mask_ = cv::Mat1b(menu_.size, uchar(0));
    else
      menu_mask_.setTo(0);
    // Warp and open only the menu window the band's pixels can reach (the
    // rest stays 0 either way: an opening never grows a mask): the result is
    // the full-image one.
    const cv::Rect nz = cv::boundingRect(band);
    if (nz.area() > 0) {
      std::vector<cv::Point2f> cam = {{float(r.x + nz.x - 1), float(r.y + nz.y - 1)},
                                      {float(r.x + nz.br().x + 1), float(r.y + nz.y - 1)},
                                      {float(r.x + nz.br().x + 1), float(r.y + nz.br().y + 1)},
                                      {float(r.x + nz.x - 1), float(r.y + nz.br().y + 1)}};
      std::vector<cv::Point2f> men;
      cv::perspectiveTransform(cam, men, cv::Mat(plate_->camera_to_menu));
      const int m = 2 * std::max(0, options_.open_iterations) + 2;
      const cv::Rect w = (cv::boundingRect(men) + cv::Size(2 * m, 2 * m) - cv::Point(m, m)) &
                         cv::Rect(cv::Point(0, 0), menu_.size);
      if (w.area() > 0) {
        // Menu pixel (x, y) of the window samples camera pixel menu_to_camera (x + w.x, y + w.y),
        // in band coordinates.
        const cv::Matx33d shift_dst(1, 0, w.x, 0, 1, w.y, 0, 0, 1),
            shift_src(1, 0, -r.x, 0, 1, -r.y, 0, 0, 1);
        const cv::Matx33d map = shift_src * plate_->menu_to_camera * shift_dst;
        cv::Mat win = menu_mask_(w);
        cv::warpPerspective(band, win, cv::Mat(map), w.size(),
                            cv::INTER_NEAREST | cv::WARP_INVERSE_MAP);
        if (options_.open_iterations > 0)
          cv::morphologyEx(win, win, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1),
                           options_.open_iterations);
      }
    }
    for (size_t b = 0; b < menu_.buttons.size(); ++b) {
      const int n = cv::countNonZero(menu_mask_(menu_.buttons[b]));
      if (n > best_count_) best_count_ = n, best_ = int(b);
    }
  }
}

std::vector<TouchEvent> PoiTouchPipeline::Decide(const cv::Mat1b& mask, int best, int count,
                                                 double timestamp_s) {
  std::vector<TouchEvent> events;
  last_candidate_ = best, last_count_ = count;
  if (last_count_ < options_.min_pixels) last_candidate_ = -1;
  // Debouncing; the click position is the band's centroid in the winning button.
  debounce_.Step(
      last_candidate_, timestamp_s,
      [&] {
        const cv::Rect& b = menu_.buttons[last_candidate_];
        const cv::Moments mo = cv::moments(mask(b), true);
        return mo.m00 > 0 ? cv::Point2f(float(mo.m10 / mo.m00 + b.x), float(mo.m01 / mo.m00 + b.y))
                          : cv::Point2f();
      },
      &events);
  return events;
}

cv::Mat3b PoiTouchPipeline::ProjectorImage(cv::Size projector_size) const {
  cv::Mat3b menu(menu_.size, cv::Vec3b(40, 40, 40));
  for (size_t b = 0; b < menu_.buttons.size(); ++b)
    cv::rectangle(
        menu, menu_.buttons[b],
        int(b) == debounce_.pressed() ? cv::Scalar(60, 220, 60) : cv::Scalar(200, 200, 200),
        cv::FILLED);
  cv::Mat3b out(projector_size, cv::Vec3b(0, 0, 0));
  if (plate_)
    cv::warpAffine(menu, out, cv::Mat(plate_->menu_to_projector), projector_size, cv::INTER_LINEAR,
                   cv::BORDER_TRANSPARENT);
  return out;
}

}  // namespace procamsim
