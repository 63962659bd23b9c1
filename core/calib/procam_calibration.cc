#include "core/calib/procam_calibration.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace procamsim {

std::vector<cv::Point3f> CircleGrid::Points() const {
  std::vector<cv::Point3f> p;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) p.emplace_back(float(x0 + i * spacing), float(y0 - j * spacing), 0.f);
  return p;
}

std::vector<cv::Point2f> DotPattern::Centres() const {
  std::vector<cv::Point2f> c;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
      c.emplace_back(float(centre_px.x + (i - (cols - 1) / 2.0) * spacing_px),
                     float(centre_px.y + (j - (rows - 1) / 2.0) * spacing_px));
  return c;
}

cv::Mat3b DotPattern::Image() const {
  // Anti-aliased dots (16x supersampled coverage) so their centres are sub-pixel exact.
  cv::Mat1f cover(height, width, 0.f);
  for (const auto& c : Centres()) {
    const int r = int(std::ceil(radius_px)) + 1;
    for (int v = std::max(0, int(c.y) - r); v <= std::min(height - 1, int(c.y) + r); ++v)
      for (int u = std::max(0, int(c.x) - r); u <= std::min(width - 1, int(c.x) + r); ++u) {
        int in = 0;
        for (int sy = 0; sy < 4; ++sy)
          for (int sx = 0; sx < 4; ++sx) {
            const double dx = u + (sx + 0.5) / 4 - 0.5 - c.x, dy = v + (sy + 0.5) / 4 - 0.5 - c.y;
            in += dx * dx + dy * dy <= radius_px * radius_px;
          }
        cover(v, u) = std::max(cover(v, u), in / 16.f);
      }
  }
  cv::Mat3b img(height, width);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      // Coverage is linear light; encode with the projector's 2.2 gamma.
      const uchar x = uchar(std::lround(255 * std::pow(cover(v, u), 1 / 2.2)));
      img(v, u) = cv::Vec3b(x, x, x);
    }
  return img;
}

bool DetectProcamView(const cv::Mat& image, const CircleGrid& printed, const DotPattern& projected, ProcamView* view) {
  cv::Mat gray;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else gray = image;
  // Printed circles are dark blobs; projected dots are bright ones (dark once inverted).
  if (!cv::findCirclesGrid(gray, cv::Size(printed.cols, printed.rows), view->printed_px, cv::CALIB_CB_SYMMETRIC_GRID))
    return false;
  cv::Mat inverted = 255 - gray;
  return cv::findCirclesGrid(inverted, cv::Size(projected.cols, projected.rows), view->projected_px,
                             cv::CALIB_CB_SYMMETRIC_GRID);
}

std::string ProcamCalibrationOptions::Validate() const {
  if (min_views < 3) return "min_views must be >= 3";
  return "";
}

std::optional<ProcamCalibration> CalibrateProcam(const std::vector<ProcamView>& views, const CircleGrid& printed,
                                                 const DotPattern& projected, cv::Size camera_size,
                                                 cv::Size projector_size, const ProcamCalibrationOptions& o) {
  if (int(views.size()) < o.min_views) return std::nullopt;
  const std::vector<cv::Point3f> board = printed.Points();
  const std::vector<cv::Point2f> dots = projected.Centres();
  std::vector<std::vector<cv::Point3f>> obj_cam;
  std::vector<std::vector<cv::Point2f>> img_cam;
  for (const auto& v : views) obj_cam.push_back(board), img_cam.push_back(v.printed_px);
  ProcamCalibration c;
  cv::Mat K, D;
  const int flags = o.fix_k3 ? cv::CALIB_FIX_K3 : 0;
  std::vector<cv::Mat> rvecs, tvecs;
  c.camera_rms_px = cv::calibrateCamera(obj_cam, img_cam, camera_size, K, D, rvecs, tvecs, flags);
  c.K_camera = cv::Matx33d(K);
  c.D_camera = cv::Vec<double, 5>(D.ptr<double>());
  for (size_t i = 0; i < views.size(); ++i) c.board_rvecs.emplace_back(rvecs[i]), c.board_tvecs.emplace_back(tvecs[i]);

  // Projected dots onto the board plane through the (undistorted) board-camera homography.
  std::vector<std::vector<cv::Point3f>> obj_proj;
  std::vector<std::vector<cv::Point2f>> img_proj, img_cam_dots;
  for (const auto& v : views) {
    std::vector<cv::Point2f> printed_u, projected_u;
    cv::undistortPoints(v.printed_px, printed_u, K, D, cv::noArray(), K);
    cv::undistortPoints(v.projected_px, projected_u, K, D, cv::noArray(), K);
    std::vector<cv::Point2f> board_xy;
    for (const auto& p : board) board_xy.emplace_back(p.x, p.y);
    const cv::Mat H_cb = cv::findHomography(board_xy, printed_u);  // board -> camera
    if (H_cb.empty()) return std::nullopt;
    std::vector<cv::Point2f> on_board;
    cv::perspectiveTransform(projected_u, on_board, H_cb.inv());
    std::vector<cv::Point3f> pts;
    for (const auto& p : on_board) pts.emplace_back(p.x, p.y, 0.f);
    obj_proj.push_back(pts);
    img_proj.push_back(dots);
    img_cam_dots.push_back(v.projected_px);
  }
  cv::Mat Kp, Dp;
  std::vector<cv::Mat> prv, ptv;
  c.projector_rms_px = cv::calibrateCamera(obj_proj, img_proj, projector_size, Kp, Dp, prv, ptv, flags);
  c.K_projector = cv::Matx33d(Kp);
  c.D_projector = cv::Vec<double, 5>(Dp.ptr<double>());
  cv::Mat R, T, E, F;
  c.stereo_rms_px = cv::stereoCalibrate(obj_proj, img_cam_dots, img_proj, K, D, Kp, Dp, camera_size, R, T, E, F,
                                        cv::CALIB_FIX_INTRINSIC);
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(T);
  return c;
}

cv::Point2d ProjectToProjector(const ProcamCalibration& c, const cv::Vec3d& x) {
  std::vector<cv::Point3d> in = {cv::Point3d(x[0], x[1], x[2])};
  std::vector<cv::Point2d> out;
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(c.R), rvec);
  cv::projectPoints(in, rvec, cv::Mat(c.T), cv::Mat(c.K_projector), cv::Mat(c.D_projector), out);
  return out[0];
}

void SaveProcamCalibration(const std::string& path, const ProcamCalibration& c) {
  const std::string tmp = path + ".partial.yaml";
  {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw std::runtime_error("cannot write " + path);
    fs << "camera_matrix" << cv::Mat(c.K_camera) << "camera_distortion" << cv::Mat(c.D_camera)
       << "projector_matrix" << cv::Mat(c.K_projector) << "projector_distortion" << cv::Mat(c.D_projector)
       << "R" << cv::Mat(c.R) << "T" << cv::Mat(c.T) << "camera_rms_px" << c.camera_rms_px
       << "projector_rms_px" << c.projector_rms_px << "stereo_rms_px" << c.stereo_rms_px;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

}  // namespace procamsim
