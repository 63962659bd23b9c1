#include "eval/experiment.h"

#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "eval/depth_accuracy.h"
#include "eval/progress.h"

namespace procamsim {

std::map<std::string, double> RunExperiment(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
  const DepthAccuracyRunner runner(sc);
  const Metrics m = runner.Run(pool, progress);
  if (stats) {
    stats->frames = int(runner.frames().size());
    stats->simulated_s = stats->frames / sc.depth_camera.sensor.fps;
  }
  return m;
}

int RenderExperiment(const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out, bool progress) {
  const DepthAccuracyRunner runner(sc);
  const auto& frames = runner.frames();
  const int n = max_frames < 0 ? int(frames.size()) : std::min<int>(max_frames, int(frames.size()));
  Progress bar(sc.name + " render", n, progress);
  for (int i = 0; i < n; ++i) {
    const DepthAccuracyFrame& f = frames[i];
    const DepthCapture c = runner.Render(f, pool);
    char stem[32];
    std::snprintf(stem, sizeof stem, "%04d", i);
    WriteImage(out.Path(std::string("depth_") + stem + ".png"), c.frame.depth_mm);
    WriteJson(out.Path(std::string("depth_") + stem + ".json"),
              DepthSidecar(sc.depth_camera.sensor, f.world_from_camera, f.timestamp_s, f.index));
    WriteImage(out.Path(std::string("gt_depth_") + stem + ".exr"), c.gt_planar_z_m);
    WriteImage(out.Path(std::string("gt_ids_") + stem + ".png"), c.gt_ids);
    bar.Step();
  }
  return n;
}

}  // namespace procamsim
