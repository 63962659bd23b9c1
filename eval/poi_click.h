// experiment: poi_click -- the POI touch pipeline (core/touch) on rendered
// Kinect frames of a pointing hand, scored against contact truth.
//
// Metrics: click_tpr (touch trials with exactly one click, on the touched
// button), click_tnr (hover and near-miss trials with no click),
// wrong_button_rate, extra_click_rate (touch trials with more than one click),
// latency_ms_mean / latency_ms_p95 (true touch-down -> click-down, simulated
// time), position_error_mm_mean (click position mapped back onto the plate vs
// the true contact point); click_tpr_tf<N> for every extra Tf value.
#pragma once

#include "eval/metrics.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {

class PoiClickRunner {
 public:
  explicit PoiClickRunner(const Scenario& scenario);
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered) const;

 private:
  const Scenario& sc_;
  const PoiClickTrials& t_;
};

}  // namespace procamsim
