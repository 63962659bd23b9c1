// Running and rendering a parsed scenario through its experiment's registry entry.
#pragma once

#include "eval/metrics.h"
#include "eval/output.h"
#include "eval/registry.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {

// Every metric is a finite number: one that could not be computed throws an
// InputError naming it.
Metrics RunExperiment(const Scenario& scenario, ThreadPool& pool, bool progress, RunStats* stats);

// Writes the first `max_frames` frames (all if < 0) of the scenario into `out`;
// returns how many were written.
int RenderExperiment(const Scenario& scenario, int max_frames, ThreadPool& pool,
                     const OutputDir& out, bool progress);

}  // namespace procamsim
