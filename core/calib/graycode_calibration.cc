#include "core/calib/graycode_calibration.h"

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/structured_light.hpp>

#include "core/util/options.h"

namespace procamsim {

std::string GrayCodeOptions::Validate() const {
  if (bit_threshold < 0 || bit_threshold > 255) return "bit_threshold must be in [0, 255]";
  if (lit_threshold < 0 || lit_threshold > 255) return "lit_threshold must be in [0, 255]";
  if (window_half_px < 1 || window_half_px > 200) return "window_half_px must be in [1, 200]";
  if (min_window_pixels < 8) return "min_window_pixels must be >= 8";
  if ((2 * window_half_px + 1) * (2 * window_half_px + 1) < min_window_pixels)
    return "window_half_px must give a window of at least min_window_pixels pixels";
  const std::string c = calibration.Validate();
  return c.empty() ? "" : "calibration." + c;
}

namespace {
cv::Ptr<cv::structured_light::GrayCodePattern> Pattern(cv::Size projector) {
  cv::structured_light::GrayCodePattern::Params p;
  p.width = projector.width, p.height = projector.height;
  return cv::structured_light::GrayCodePattern::create(p);
}

cv::Mat Gray(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  if (image.type() != CV_8UC3) throw std::invalid_argument("DecodeGrayCodeView: 8-bit images only");
  cv::Mat g;
  cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  return g;
}
}  // namespace

std::vector<cv::Mat1b> GrayCodeFrames(cv::Size projector) {
  const auto pattern = Pattern(projector);
  std::vector<cv::Mat> seq;
  pattern->generate(seq);
  cv::Mat black, white;
  pattern->getImagesForShadowMasks(black, white);
  std::vector<cv::Mat1b> out = {white, black};
  for (const auto& m : seq) out.emplace_back(m);
  return out;
}

bool DecodeGrayCodeView(const std::vector<cv::Mat>& captured, const CircleGrid& corners,
                        cv::Size projector, const GrayCodeOptions& o, GrayCodeView* view) {
  RequireValid(o, "GrayCodeOptions");
  const auto pattern = Pattern(projector);
  if (captured.size() != pattern->getNumberOfPatternImages() + 2)
    throw std::invalid_argument("DecodeGrayCodeView: " + std::to_string(captured.size()) +
                                " images, expected " +
                                std::to_string(pattern->getNumberOfPatternImages() + 2));
  const cv::Mat white = Gray(captured[0]), black = Gray(captured[1]);
  std::vector<cv::Mat> bits;
  for (size_t i = 2; i < captured.size(); ++i) {
    bits.push_back(Gray(captured[i]));
    if (bits.back().size() != white.size())
      throw std::invalid_argument("DecodeGrayCodeView: images of different sizes");
  }
  pattern->setWhiteThreshold(size_t(o.bit_threshold));

  *view = GrayCodeView();
  const cv::Size grid(corners.cols, corners.rows);
  if (o.corners == GrayCodeOptions::Corners::kSectorBased) {
    if (!cv::findChessboardCornersSB(white, grid, view->camera_px,
                                     cv::CALIB_CB_ACCURACY | cv::CALIB_CB_NORMALIZE_IMAGE))
      return false;
  } else {
    if (!cv::findChessboardCorners(white, grid, view->camera_px,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
      return false;
    cv::cornerSubPix(white, view->camera_px, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
  }
  // OpenCV may list the corners from either end; the board is held upright
  // (its top left at the image's top left), so start from that end.
  const cv::Point2f d = view->camera_px.back() - view->camera_px.front();
  if (d.x + d.y < 0) std::reverse(view->camera_px.begin(), view->camera_px.end());

  const int h = o.window_half_px;
  for (size_t k = 0; k < view->camera_px.size(); ++k) {
    const cv::Point2f c = view->camera_px[k];
    std::vector<cv::Point2f> cam, proj;
    for (int y = int(std::lround(c.y)) - h; y <= int(std::lround(c.y)) + h; ++y)
      for (int x = int(std::lround(c.x)) - h; x <= int(std::lround(c.x)) + h; ++x) {
        if (x < 0 || y < 0 || x >= white.cols || y >= white.rows) continue;
        ++view->window_pixels;
        if (int(white.at<uchar>(y, x)) - int(black.at<uchar>(y, x)) < o.lit_threshold) continue;
        cv::Point p;
        if (pattern->getProjPixel(bits, x, y, p)) continue;  // true: a bit did not decode
        cam.emplace_back(float(x), float(y));
        proj.emplace_back(float(p.x), float(p.y));
      }
    view->decoded_pixels += int(cam.size());
    if (int(cam.size()) < o.min_window_pixels) continue;
    const cv::Mat H = cv::findHomography(cam, proj, 0);  // least squares over the window
    if (H.empty()) continue;
    std::vector<cv::Point2f> in = {c}, out;
    cv::perspectiveTransform(in, out, H);
    if (!(out[0].x >= -0.5f && out[0].y >= -0.5f && out[0].x <= projector.width - 0.5f &&
          out[0].y <= projector.height - 0.5f))
      continue;
    view->projector_px.push_back(out[0]);
    view->projector_index.push_back(int(k));
  }
  return true;
}

std::optional<ProcamCalibration> CalibrateProcamGrayCode(const std::vector<GrayCodeView>& views,
                                                         const CircleGrid& corners,
                                                         cv::Size camera_size,
                                                         cv::Size projector_size,
                                                         const GrayCodeOptions& o,
                                                         int* camera_points, int* projector_points,
                                                         int* projector_views) {
  RequireValid(o, "GrayCodeOptions");
  const ProcamCalibrationOptions& co = o.calibration;
  if (int(views.size()) < co.min_views) return std::nullopt;
  const std::vector<cv::Point3f> board = corners.Points();
  std::vector<std::vector<cv::Point3f>> obj_cam, obj_proj;
  std::vector<std::vector<cv::Point2f>> img_cam, img_proj, img_cam_sub;
  int n_cam = 0, n_proj = 0;
  for (const auto& v : views) {
    if (v.camera_px.size() != board.size())
      throw std::invalid_argument("CalibrateProcamGrayCode: a view's corners do not match the grid");
    obj_cam.push_back(board), img_cam.push_back(v.camera_px), n_cam += int(board.size());
    if (v.projector_px.size() < 6) continue;
    std::vector<cv::Point3f> o3;
    std::vector<cv::Point2f> c2;
    for (int k : v.projector_index) o3.push_back(board[k]), c2.push_back(v.camera_px[k]);
    obj_proj.push_back(o3), img_cam_sub.push_back(c2), img_proj.push_back(v.projector_px);
    n_proj += int(o3.size());
  }
  if (camera_points) *camera_points = n_cam;
  if (projector_points) *projector_points = n_proj;
  if (projector_views) *projector_views = int(obj_proj.size());
  if (int(obj_proj.size()) < co.min_views) return std::nullopt;
  // LU instead of SVD inside the Levenberg-Marquardt steps: same minimum, a fraction of the time.
  const int flags = (co.fix_k3 ? cv::CALIB_FIX_K3 : 0) | cv::CALIB_USE_LU;
  ProcamCalibration c;
  cv::Mat K, D, Kp, Dp;
  std::vector<cv::Mat> rvecs, tvecs, prv, ptv;
  c.camera_rms_px = cv::calibrateCamera(obj_cam, img_cam, camera_size, K, D, rvecs, tvecs, flags);
  c.projector_rms_px =
      cv::calibrateCamera(obj_proj, img_proj, projector_size, Kp, Dp, prv, ptv, flags);
  if (!std::isfinite(c.camera_rms_px) || !std::isfinite(c.projector_rms_px)) return std::nullopt;
  c.K_camera = cv::Matx33d(K), c.K_projector = cv::Matx33d(Kp);
  c.D_camera = cv::Vec<double, 5>(D.ptr<double>());
  c.D_projector = cv::Vec<double, 5>(Dp.ptr<double>());
  for (size_t i = 0; i < views.size(); ++i)
    c.board_rvecs.emplace_back(rvecs[i]), c.board_tvecs.emplace_back(tvecs[i]);
  cv::Mat R, T, E, F;
  c.stereo_rms_px = cv::stereoCalibrate(obj_proj, img_cam_sub, img_proj, K, D, Kp, Dp, camera_size,
                                        R, T, E, F, cv::CALIB_FIX_INTRINSIC | cv::CALIB_USE_LU);
  if (!std::isfinite(c.stereo_rms_px)) return std::nullopt;
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(T);
  return c;
}

}  // namespace procamsim
