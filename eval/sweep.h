// Parameter sweeps over a base scenario (`procamsim sweep`, `procamsim merge`).
//
// A sweep file names a base scenario, values every point takes (`set:`), the
// points (`grid:`, `points:` or `random:`), the seeds each point runs with,
// and optionally an objective and a curve. Every (point, seed) run is scored
// as `procamsim run` scores the point's scenario. Work is cut into units; a
// unit's result is one file under DIR/units/, written to a temporary name and
// renamed, so a killed sweep run again skips what is done, and `--shard K/N`
// runs every N-th unit. When every unit is present the results are written
// from the unit files alone: a merged set of shards gives the same bytes.
//
// Render once: in poi_click with users who do not react, frames do not depend
// on the detectors, so points that differ only under `trials.detectors` share
// one run whose detectors are theirs side by side (at most kMaxSharedSlots).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace procamsim {

class FrameCache;

inline constexpr int kMaxSweepPoints = 10000;
inline constexpr int kMaxSweepSeeds = 1000;
inline constexpr int kMaxSweepParameters = 100;
inline constexpr int kMaxSweepRuns = 100000;  // points x seeds
inline constexpr double kMaxSweepNodeCopies = 2e6;  // points x the base's YAML nodes
inline constexpr int kMaxSharedSlots = 64;    // detectors in one shared run

struct SweepConstraint {
  std::string metric;
  std::optional<double> min, max;
};

struct SweepPlan {
  std::string file;  // the sweep file
  std::string name, description;
  std::string base;                     // the base scenario's path (as opened)
  std::string base_text;                // as written in the sweep file
  std::vector<std::string> parameters;  // the swept paths, in column order
  struct Point {
    std::vector<std::string> values;  // one per parameter, as flow YAML ("": not varied)
    std::string part;                 // grids: its part's name ("" otherwise)
    YAML::Node tree;                  // the base with set: and the point's values
    int detectors = 0;                // shareable points: their detectors' count
    std::string frames;  // what its frames depend on (experiment + frames_text); not in plan.json
  };
  std::vector<Point> points;
  std::vector<uint64_t> seeds;
  struct Unit {
    std::vector<int> points;  // several: one shared run
    uint64_t seed = 0;
    bool shared = false;  // metrics split from a run with the points' detectors side by side
  };
  std::vector<Unit> units;
  std::string objective_metric;  // "" if none
  bool maximize = true;
  std::vector<SweepConstraint> constraints;
  std::string curve_x, curve_y;  // "" if none
  std::string hash;              // of the points' scenarios, the seeds and every input file
  std::vector<std::string> inputs;
};

// Parses the sweep and checks every point's scenario (a bad one is an
// InputError naming the sweep's line and the point) before anything runs.
SweepPlan LoadSweep(const std::string& path);

// Runs this shard's units not yet in `out`; writes the results (results.csv,
// summary.json, curve.csv) when every unit is there. Returns the units run.
struct SweepRunReport {
  int run = 0, skipped = 0, other_shards = 0, missing = 0;
  bool complete = false;
  double wall_s = 0;
  // Without an on-disk cache: units of this shard whose frames are another's
  // (points that differ only in algorithm keys, same seed) share them in
  // memory: trials read, rendered and kept, not kept (over kSweepMemoryBytes).
  int memory_trials_read = 0, memory_trials_kept = 0, memory_trials_over_budget = 0;
};
// Frames a sweep keeps in memory for its units that share them, at most
// (compressed; beyond it, a unit renders its own).
inline constexpr int64_t kSweepMemoryBytes = int64_t(2) << 30;
// `cache` (if given): the on-disk frame cache its runs read and fill; if
// not, units that share their frames share them in memory.
SweepRunReport RunSweep(const SweepPlan& plan, const std::string& out, int shard, int shards,
                        int threads, bool progress,
                        std::shared_ptr<const FrameCache> cache = nullptr);

// Combines sweep directories of the same plan into `out` (units and results).
// Returns the number of units.
int MergeSweeps(const std::vector<std::string>& dirs, const std::string& out);

}  // namespace procamsim
