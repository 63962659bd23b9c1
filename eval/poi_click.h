// experiment: poi_click -- the POI touch pipeline (core/touch) on rendered
// Kinect frames of a pointing hand, scored against contact truth.
//
// Metrics: click_tpr (touch trials with exactly one click, on the touched
// button), click_tnr (hover and near-miss trials with no click),
// wrong_button_rate, extra_click_rate (touch trials with more than one click),
// latency_ms_mean / latency_ms_p95 (true touch-down -> click-down, simulated
// time), position_error_mm_mean (click position mapped back onto the plate vs
// the true contact point), button_size_95_mm (diameter of the circle around the
// true contact point that holds 95% of click positions; DIRECT's measure, here
// against the exact contact, so it is the tracker's own spread and offset),
// button_size_95_mm_offset_corrected (the same around each button's mean
// click position: what is left after a per-target offset correction);
// click_tpr_tf<N> for every extra Tf value; drag_tracked_fraction (drag
// trials: of the frames with the finger in contact over a button, the share
// in which the pipeline holds that button pressed).
//
// The table and plate are cast once (a depth background); each frame re-casts
// only the pixels the hand can change. Trials run in parallel, one per thread,
// each with its own noise streams, so results do not depend on thread count.
#pragma once

#include <array>
#include <functional>
#include <memory>

#include "eval/metrics.h"
#include "eval/scenario.h"
#include "sim/depth_sensor.h"
#include "sim/thread_pool.h"

namespace procamsim {

// One rendered frame of a trial with its ground truth (for `render`).
struct PoiFrameTruth {
  int trial = 0, frame = 0;
  double timestamp_s = 0;
  const DepthCapture* capture = nullptr;
  int hand_id = 0;
  std::array<Eigen::Vector3d, 21> landmarks_world;
  Eigen::Vector3d index_pad_world;     // the skin point of the index tip that touches
  bool in_contact = false;             // finger within contact_threshold_mm of the plate
  Eigen::Vector3d target_world;        // where the trial's finger lands (or passes over)
  std::string kind;                    // touch | hover | near_miss
};

class PoiClickRunner {
 public:
  explicit PoiClickRunner(const Scenario& scenario);
  ~PoiClickRunner();
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered) const;
  // Renders the trials' frames in order, from the first trial, until
  // `max_frames` (< 0: all); calls `fn` for each. Returns the frame count.
  int Render(int max_frames, ThreadPool& pool, const std::function<void(const PoiFrameTruth&)>& fn) const;

  struct Rig;
  struct Plan;

 private:
  std::unique_ptr<Rig> BuildRig(ThreadPool& pool) const;
  Plan PlanTrial(const Rig& rig, int trial) const;

  const Scenario& sc_;
  const PoiClickTrials& t_;
};

}  // namespace procamsim
