// The run and render of an experiment that only renders depth frames: its
// Runner is built from the scenario and has frames() (each with index,
// world_from_camera and timestamp_s), Render(frame, pool) -> DepthCapture and
// Run(pool, progress) -> Metrics.
#pragma once

#include "eval/output.h"
#include "eval/progress.h"
#include "eval/registry.h"

namespace procamsim {

template <class Runner>
void SetDepthRunAndRender(ExperimentKind* k) {
  k->run = [](const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
    const Runner runner(sc);
    const Metrics m = runner.Run(pool, progress);
    stats->frames = int(runner.frames().size());
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    return m;
  };
  k->render = [](const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                 bool progress) {
    const Runner runner(sc);
    const int n = FrameCount(max_frames, runner.frames().size());
    Progress bar(sc.name + " render", n, progress);
    for (int i = 0; i < n; ++i) {
      const auto& f = runner.frames()[i];
      const DepthCapture c = runner.Render(f, pool);
      WriteDepthFrame(out, i, sc.depth_camera->sensor, f.world_from_camera, c, f.timestamp_s,
                      f.index);
      bar.Step();
    }
    return n;
  };
}

}  // namespace procamsim
