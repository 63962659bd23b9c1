// Dispatch from a parsed scenario to its experiment's runner.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <map>
#include <string>

#include "eval/metrics.h"
#include "eval/output.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {

struct RunStats {
  int frames = 0;
  double simulated_s = 0;  // sensor time the frames cover (frames / fps)
  double solve_s = 0;      // wall time spent in calibration solvers (calibration experiments)
  // Files a run leaves beside metrics.json (e.g. the calibration it made): name, writer(path).
  std::vector<std::pair<std::string, std::function<void(const std::string&)>>> artifacts;
};

Metrics RunExperiment(const Scenario& scenario, ThreadPool& pool, bool progress, RunStats* stats);

// Writes the first `max_frames` frames (all if < 0) of the scenario into `out`;
// returns how many were written.
int RenderExperiment(const Scenario& scenario, int max_frames, ThreadPool& pool, const OutputDir& out, bool progress);

}  // namespace procamsim
