// Projector-camera calibration by structured light, the way Moreno & Taubin
// (3DIMPVT 2012) do it and most structured-light rigs since: per pose of a
// printed chessboard, the projector shows a full-white and a black frame and
// the Gray-code sequence of its columns and rows, each with its inverse
// (OpenCV contrib's cv::structured_light::GrayCodePattern makes and decodes
// them). The camera finds the chessboard's inner corners in the white frame;
// every camera pixel near a corner that decodes (lit, and every bit's pattern
// and inverse differ by the threshold) gives a camera -> projector
// correspondence; a homography fitted by least squares to the pixels of a
// window around the corner (a "local homography") carries the corner into the
// projector image with sub-pixel precision. The corners' board points then
// calibrate the camera and, with their projector pixels, the projector as an
// inverse camera (Zhang, cv::calibrateCamera); the stereo extrinsics follow with
// both intrinsics fixed (cv::stereoCalibrate).
#pragma once

#include "core/calib/dof_rms.h"

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "core/calib/procam_calibration.h"

namespace procamsim {

struct GrayCodeOptions {
  // A bit counts only where |pattern - inverse| >= bit_threshold (8-bit codes),
  // a pixel only where white - black >= lit_threshold (OpenCV's white and black thresholds).
  int bit_threshold = 5;
  int lit_threshold = 40;
  // The local homography's window: pixels within window_half_px of the corner (a square),
  // at least min_window_pixels of them decoded.
  int window_half_px = 12;
  int min_window_pixels = 40;
  // The chessboard's corners: the classic detector Moreno & Taubin used
  // (cv::findChessboardCorners, then cv::cornerSubPix over an 11 x 11 window),
  // or OpenCV's sector-based one (cv::findChessboardCornersSB with
  // CALIB_CB_ACCURACY; on calib_procam_graycode's renders it finds fewer boards).
  enum class Corners { kClassic, kSectorBased } corners = Corners::kClassic;
  ProcamCalibrationOptions calibration;
  std::string Validate() const;
};

// The frames to project, in order: white, black, then OpenCV's Gray-code
// sequence (each column bit and its inverse, then each row bit and its inverse).
std::vector<cv::Mat1b> GrayCodeFrames(cv::Size projector);

// One board pose: the chessboard's inner corners in the camera (all of them,
// row-major as `corners` lists them) and, for those whose local homography
// could be fitted, their projector pixels (`projector_index` names the corner).
struct GrayCodeView {
  std::vector<cv::Point2f> camera_px;
  std::vector<cv::Point2f> projector_px;
  std::vector<int> projector_index;
  int decoded_pixels = 0;  // window pixels that decoded (diagnostics)
  int window_pixels = 0;   // window pixels examined
};

// `captured`: the camera's images of GrayCodeFrames(projector), in the same
// order (8-bit gray or BGR). False if the chessboard is not found whole.
bool DecodeGrayCodeView(const std::vector<cv::Mat>& captured, const CircleGrid& corners,
                        cv::Size projector, const GrayCodeOptions& options, GrayCodeView* view);

// Calibrates both devices and the stereo extrinsics from the views (views
// with fewer than 6 projector corners serve the camera only). Fills the
// OpenCV stages' RMS (camera_rms_px, projector_rms_px, stereo_rms_px: per
// point, over the points each stage fitted) and the board poses.
std::optional<ProcamCalibration> CalibrateProcamGrayCode(const std::vector<GrayCodeView>& views,
                                                         const CircleGrid& corners,
                                                         cv::Size camera_size,
                                                         cv::Size projector_size,
                                                         const GrayCodeOptions& options,
                                                         int* camera_points = nullptr,
                                                         int* projector_points = nullptr,
                                                         int* projector_views = nullptr);

}  // namespace procamsim
