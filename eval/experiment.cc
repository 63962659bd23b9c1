#include "eval/experiment.h"

#include <cmath>

#include "eval/input_error.h"

namespace procamsim {

namespace {

const ExperimentKind& KindOf(const Scenario& sc) {
  const ExperimentKind* k = FindExperiment(sc.experiment);
  if (!k) throw InputError(sc.file, "unknown experiment '" + sc.experiment + "'");
  return *k;
}

}  // namespace

// Every metric a run reports is a number: one that could not be computed
// fails the run (exit 2) instead of reading as null or as a perfect 0.
Metrics RunExperiment(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
  const Metrics m = KindOf(sc).run(sc, pool, progress, stats);
  for (const auto& [name, v] : m)
    if (!std::isfinite(v))
      throw InputError(
          sc.file, "metric '" + name + "' could not be computed (" +
                       (std::isnan(v) ? "NaN" : "infinite") +
                       "): the trials gave it no data; check the rig sees what the trials score");
  return m;
}

int RenderExperiment(const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                     bool progress) {
  const ExperimentKind& k = KindOf(sc);
  if (!k.render) throw InputError(sc.file, "experiment " + k.name + " cannot render frames");
  return k.render(sc, max_frames, pool, out, progress);
}

}  // namespace procamsim
