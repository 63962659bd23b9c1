// experiment: calib_dlt -- the POI disk calibration (seed 000, section 3.4)
// through render -> detect -> fit, scored against the true projector.
//
// Metrics (projector pixels unless named otherwise):
//   reproj_rms_px                     DLT fit on all multi-height points, on those points
//   true_rms_px_volume                that fit on held-out points filling the volume
//   (0..volume_max_height_m) true_rms_px_n<N>                  the same for a fit on the first N
//   points (seeded order) true_rms_px_at_<h>mm_coplanar     a fit on disks all on the table, at
//   points check_height_m above it true_rms_px_at_<h>mm_multiheight  the multi-height fit at the
//   same points coplanar_warning                  1 if the coplanar fit raised the coplanarity
//   warning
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

#include "core/calib/disk_detector.h"
#include "core/calib/dlt.h"
#include "core/calib/reference_plane.h"

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/calib/dlt.h"
#include "eval/metrics.h"
#include "sim/depth_sensor.h"
#include "eval/progress.h"
#include "eval/registry.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {

// experiment: calib_dlt (POI, seed 000 section 3.4). The app projects a grid;
// a disk is placed at each intersection (on the table, or on a block of one of
// `block_heights_m` for the multi-height set), with a seeded placement error;
// the depth camera sees it before/after; core detects it and fits the
// 11-parameter DLT. Scored on held-out points filling the working volume.
struct CalibDltTrials {
  int surface_object_id = 1;
  int grid_cols = 10, grid_rows = 6;
  int grid_margin_px = 96;
  double disk_diameter_m = 0.03, disk_thickness_m = 0.005;
  double placement_sigma_m = 0.001;
  std::vector<double> block_heights_m{0, 0.05, 0.10, 0.15};
  double block_size_m = 0.06;
  int frames_per_capture = 3;
  std::vector<int> subsets{10, 20, 30, 60};
  int volume_points = 400;
  double volume_max_height_m = 0.15;
  double check_height_m = 0.10;
  int repetitions =
      1;  // independent calibrations (fresh placement and sensor noise); metrics are their means
  DltOptions dlt;
  DiskDetectorOptions detector;
  ReferencePlaneOptions plane;
};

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
  Metrics RunOnce(uint64_t seed, ThreadPool& pool, Progress* bar, int* frames_rendered,
                  double* solve_s, std::vector<std::pair<std::string, Dlt11>>* fits,
                  const FrameFn* on_frame = nullptr) const;
  const Scenario& sc_;
  const CalibDltTrials& t_;
};

// Registry entries (eval/registry.cc).
ExperimentKind CalibDltExperiment();

}  // namespace procamsim
