// experiment: calib_dlt -- the POI disk calibration (seed 000, section 3.4)
// through render -> detect -> fit, scored against the true projector.
//
// Metrics (projector pixels unless named otherwise):
//   reproj_rms_px                     DLT fit on all multi-height points, on those points
//   true_rms_px_volume                that fit on held-out points filling the volume (0..volume_max_height_m)
//   true_rms_px_n<N>                  the same for a fit on the first N points (seeded order)
//   true_rms_px_at_<h>mm_coplanar     a fit on disks all on the table, at points check_height_m above it
//   true_rms_px_at_<h>mm_multiheight  the multi-height fit at the same points
//   coplanar_warning                  1 if the coplanar fit raised the coplanarity warning
//   *_metric variants                 the same with metric 3D camera points instead of the paper's
//                                     (pixel x, pixel y, height above the plane)
//   disk_centre_error_mm_rms          detected disk centre (3D, from depth) vs the true one
//   detected_fraction                 disks found / disks placed
// With `repetitions` > 1 every metric is the mean over independent calibrations.
// The first calibration's fits are handed out (run writes them as dlt.yaml,
// multi-height, and dlt_coplanar.yaml, disks on the table only; both in the
// paper's (pixel x, pixel y, height mm) form, usable by poi_click's
// calibration_dlt).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/calib/dlt.h"
#include "eval/metrics.h"
#include "sim/depth_sensor.h"
#include "eval/progress.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {

class CalibDltRunner {
 public:
  explicit CalibDltRunner(const Scenario& scenario);
  // `solve_s` (optional) accumulates the wall time spent fitting.
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered, double* solve_s = nullptr,
              std::vector<std::pair<std::string, Dlt11>>* fits = nullptr) const;
  // The first calibration's frames in the order it takes them (the empty
  // table, then before / after each disk), until `max_frames` (< 0: all);
  // `fn` gets each with its frame index and timestamp. Returns the count.
  using FrameFn = std::function<void(const DepthCapture&, int frame, double timestamp_s)>;
  int Render(int max_frames, ThreadPool& pool, const FrameFn& fn) const;

 private:
  Metrics RunOnce(uint64_t seed, ThreadPool& pool, Progress* bar, int* frames_rendered, double* solve_s,
                  std::vector<std::pair<std::string, Dlt11>>* fits, const FrameFn* on_frame = nullptr) const;
  const Scenario& sc_;
  const CalibDltTrials& t_;
};

}  // namespace procamsim
