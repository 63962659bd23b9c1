// The experiment registry: the one table where a scenario's `experiment:` name
// becomes the code that parses its trials, runs it and renders its frames. The
// scenario parser, `procamsim list`, `run`, `render` and `--help` all read it.
//
// To add an experiment:
//   1. write eval/<name>.h/.cc with
//        - its trials struct (options with their defaults),
//        - a parser of its `trials:` map (helpers in eval/scenario_parse.h;
//          every key checked, ReportUnused() at the end),
//        - its runner (metrics from frames and truth; eval/ sees both),
//        - `ExperimentKind <Name>Experiment()`: name, one-line summary, the rig
//          sensors it needs, parse, run and (optionally) render;
//   2. register it: one line in the table in eval/registry.cc;
//   3. add eval/<name>_test.cc beside it, a scenario in scenarios/, a golden if
//      it is fast enough for the suite, and a README row.
#pragma once

#include <any>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "eval/metrics.h"
#include "eval/output.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {

class YamlMap;

struct RunStats {
  int frames = 0;
  double simulated_s = 0;  // sensor time the frames cover (frames / fps)
  double solve_s = 0;      // wall time spent in calibration solvers (calibration experiments)
  // Files a run leaves beside metrics.json (e.g. the calibration it made): name, writer(path).
  std::vector<std::pair<std::string, std::function<void(const std::string&)>>> artifacts;
  // Mean wall time per frame of each algorithm under test, by label (timing.json).
  std::map<std::string, double> detector_ms_per_frame;
};

struct ExperimentKind {
  std::string name;
  std::string summary;             // one line, for --help
  std::vector<std::string> needs;  // rig sensors: "depth_camera", "projector", "rgb_camera"
  // The `trials:` map -> the experiment's trials struct (stored in
  // Scenario::trials); files it reads are added to scenario.inputs.
  std::function<std::any(YamlMap& trials, Scenario& scenario)> parse;
  std::function<Metrics(const Scenario&, ThreadPool&, bool progress, RunStats*)> run;
  // Writes the first `max_frames` frames (all if < 0) into `out`; returns how many.
  std::function<int(const Scenario&, int max_frames, ThreadPool&, const OutputDir& out,
                    bool progress)>
      render;
  // Scores an event log (`procamsim score`) with the code `run` scores with;
  // bad lines are InputErrors at file:line. Empty if the experiment has no events.
  std::function<Metrics(const Scenario&, ThreadPool&, const std::string& events_file)> score;
  // Keys of `trials:` that change no rendered frame (the algorithm under test,
  // how it is scored): left out of Scenario::frames_text, so scenarios and
  // sweep points that differ only in them share their frames (the frame
  // cache). An experiment that reads the frame cache lists them; a key listed
  // here wrongly would give a point another point's frames, so the list is
  // checked in eval/frame_cache_test.
  std::vector<std::string> algorithm_keys;
};

// In catalogue order.
const std::vector<ExperimentKind>& Experiments();
// nullptr if no experiment has that name.
const ExperimentKind* FindExperiment(const std::string& name);

}  // namespace procamsim
