// experiment: calib_procam -- full projector-camera calibration (seed 002,
// section 2.1) through render -> detect -> calibrate, scored against the true
// devices. Metrics: camera_reproj_rms_px, projector_reproj_rms_px,
// stereo_reproj_rms_px (what a real rig can report), and what only a simulator
// can: fx_rel_error / principal_point_error_px (projector), camera_fx_rel_error,
// rotation_error_deg, translation_error_mm (projector_from_camera), and
// true_rms_px_volume (held-out camera-frame points in the projector's frustum,
// true vs estimated projector pixel); views_used.
#pragma once

#include "eval/metrics.h"
#include "eval/scenario.h"
#include "sim/projector.h"
#include "sim/rgb_camera.h"

namespace procamsim {

class CalibProcamRunner {
 public:
  explicit CalibProcamRunner(const Scenario& scenario);
  // The board and the two device poses of view i.
  Scene BoardScene(int view) const;
  int views() const { return t_.views; }
  RgbCapture RenderView(int view, ThreadPool& pool, bool with_truth) const;
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered) const;

 private:
  const Scenario& sc_;
  const CalibProcamTrials& t_;
  std::shared_ptr<const cv::Mat3f> board_texture_;
  RgbCamera camera_;
  Projector projector_;
};

}  // namespace procamsim
