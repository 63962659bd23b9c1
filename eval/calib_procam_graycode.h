// experiment: calib_procam_graycode -- projector-camera calibration by
// structured light (Moreno & Taubin, 3DIMPVT 2012; core/calib/graycode_calibration.h)
// through render -> decode -> calibrate, scored against the true devices.
//
// Per view the operator holds a printed chessboard somewhere in the
// projector's light (its centre on the ray of a random projector pixel in the
// central `spread` of the image, so the views cover the projector's field);
// the projector shows white, black and the Gray-code frames while the board
// stays still; the camera locks the exposure its auto exposure chose on the
// white frame (a structured-light capture must not change exposure between
// a pattern and its inverse) and captures each frame.
//
// Metrics: what a real rig can report, camera_reproj_rms_px,
// projector_reproj_rms_px, stereo_reproj_rms_px (OpenCV's per-point RMS) and
// the same corrected for the fitted degrees of freedom (`*_dof`); what only a
// simulator can: ProcamTruth's (true_rms_px_volume first), and the two
// measurement steps' own errors, camera_corner_error_px_rms (detected corner vs
// the true corner's pixel) and projector_corner_error_px_rms (local homography vs
// the true corner's projector pixel); views_used, projector_views_used,
// decoded_fraction (window pixels that decoded), corners_decoded_fraction.
#pragma once

#include "core/calib/graycode_calibration.h"

#include "eval/calib_procam.h"

#include <nlohmann/json.hpp>

namespace procamsim {

struct CalibGrayCodeTrials {
  int views = 10;
  // A 10 x 7 chessboard of 40 mm squares (9 x 6 inner corners) with a 20 mm white margin.
  double board_width_m = 0.44, board_height_m = 0.32;
  CircleGrid corners{9, 6, 0.04, -0.16, 0.10};
  double min_distance_m = 0.75, max_distance_m = 1.05;
  double tilt_deg = 30;
  double spread = 0.5;  // share of the projector image the board's centre is aimed within
  std::string ambient = "office";
  int volume_points = 400;
  double volume_min_depth_m = 0.6, volume_max_depth_m = 1.2;
  int repetitions = 1;  // independent calibrations (means of the metrics)
  GrayCodeOptions graycode;
  BoardImperfection board;  // flat and true to size unless the scenario says
  // A hand-held board (0: on a stand): it sways during a view's frames, each
  // axis a sum of three sinusoids (0.4, 0.9 Hz sway and 9 Hz tremor, weights
  // 1, 0.5, 0.1, seeded phases) whose displacement from the white frame has
  // RMS hand_held_mm (position; on average over the phases) and hand_held_deg
  // (rotation about its centre); it is where BoardScene says at
  // the white frame, the one the corners are found in. Each frame is a
  // still of its instant: at a few mm/s, an exposure's motion blur is ~0.1 mm.
  double hand_held_mm = 0, hand_held_deg = 0;
};

// The hand's motion of a held board (t.hand_held_mm, t.hand_held_deg) in the
// world, `dt` seconds after view `view`'s white frame: a rotation about the
// board's centre `centre`, then a shift; the identity at dt = 0.
Rigid3 HandMotion(const CalibGrayCodeTrials& t, int view, uint64_t seed, double dt,
                  const Eigen::Vector3d& centre);

class CalibGrayCodeRunner {
 public:
  explicit CalibGrayCodeRunner(const Scenario& scenario);
  Scene BoardScene(int view, uint64_t seed) const;
  int views() const { return t_.views; }
  int frames_per_view() const { return int(frames_.size()); }
  // The camera's images of every frame of view `view`.
  std::vector<RgbCapture> RenderView(int view, uint64_t seed, ThreadPool& pool,
                                     bool with_truth) const;
  // `camera_corners` (optional): the first calibration's camera side for an
  // outside solver (imager size, board, every found view's corners, the
  // calibration's and the true camera), as JSON.
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered, double* solve_s,
              nlohmann::json* camera_corners = nullptr) const;

 private:
  const Scenario& sc_;
  const CalibGrayCodeTrials& t_;
  std::shared_ptr<const cv::Mat3f> board_texture_;
  RgbCamera camera_;
  std::vector<cv::Mat1b> frames_;  // what the projector shows, in order
};

ExperimentKind CalibGrayCodeExperiment();

}  // namespace procamsim
