#include "eval/experiment.h"

#include <cmath>
#include <cstdio>

#include "eval/aruco_experiments.h"
#include "core/calib/dlt.h"
#include "eval/calib_dlt.h"
#include "eval/calib_procam.h"
#include "eval/poi_click.h"
#include "eval/input_error.h"
#include "eval/depth_accuracy.h"
#include "eval/progress.h"

namespace procamsim {

namespace {
std::string Stem(const char* prefix, int i) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%04d", prefix, i);
  return buf;
}
// Frame i of a depth camera: depth PNG + sidecar, truth depth EXR, truth ids.
void WriteDepthFrame(const OutputDir& out, int i, const DepthSensorOptions& cam, const Rigid3& world_from_camera,
                     const DepthCapture& c, double timestamp_s, int frame) {
  WriteImage(out.Path(Stem("depth", i) + ".png"), c.frame.depth_mm);
  WriteJson(out.Path(Stem("depth", i) + ".json"), DepthSidecar(cam, world_from_camera, timestamp_s, frame));
  WriteImage(out.Path(Stem("gt_depth", i) + ".exr"), c.gt_planar_z_m);
  WriteImage(out.Path(Stem("gt_ids", i) + ".png"), c.gt_ids);
}

}  // namespace

// Every metric a run reports is a number: one that could not be computed
// fails the run (exit 2) instead of reading as null or as a perfect 0.
Metrics Checked(const Scenario& sc, Metrics m) {
  for (const auto& [name, v] : m)
    if (!std::isfinite(v))
      throw InputError(sc.file, "metric '" + name + "' could not be computed (" + (std::isnan(v) ? "NaN" : "infinite") +
                                    "): the trials gave it no data; check the rig sees what the trials score");
  return m;
}

Metrics RunExperimentUnchecked(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats);

Metrics RunExperiment(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
  return Checked(sc, RunExperimentUnchecked(sc, pool, progress, stats));
}

Metrics RunExperimentUnchecked(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
  if (sc.experiment == "depth_accuracy") {
    const DepthAccuracyRunner runner(sc);
    const Metrics m = runner.Run(pool, progress);
    stats->frames = int(runner.frames().size());
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    return m;
  }
  if (sc.experiment == "poi_click") {
    const PoiClickRunner runner(sc);
    const Metrics m = runner.Run(pool, progress, &stats->frames);
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    return m;
  }
  if (sc.experiment == "calib_procam") {
    const CalibProcamRunner runner(sc);
    const Metrics m = runner.Run(pool, progress, &stats->frames, &stats->solve_s);
    stats->simulated_s = stats->frames / sc.rgb_camera->options.fps;
    return m;
  }
  if (sc.experiment == "calib_dlt") {
    const CalibDltRunner runner(sc);
    std::vector<std::pair<std::string, Dlt11>> fits;
    const Metrics m = runner.Run(pool, progress, &stats->frames, &stats->solve_s, &fits);
    for (const auto& [name, dlt] : fits)
      stats->artifacts.emplace_back(name, [dlt = dlt](const std::string& path) { SaveDlt(path, dlt); });
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    return m;
  }
  const ArucoRunner runner(sc);
  const Metrics m = runner.Run(pool, progress, &stats->frames);
  stats->simulated_s = stats->frames / sc.rgb_camera->options.fps;
  return m;
}

int RenderExperiment(const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out, bool progress) {
  auto count = [&](size_t available) { return max_frames < 0 ? int(available) : std::min<int>(max_frames, int(available)); };
  if (sc.experiment == "depth_accuracy") {
    const DepthAccuracyRunner runner(sc);
    const int n = count(runner.frames().size());
    Progress bar(sc.name + " render", n, progress);
    for (int i = 0; i < n; ++i) {
      const DepthAccuracyFrame& f = runner.frames()[i];
      const DepthCapture c = runner.Render(f, pool);
      WriteDepthFrame(out, i, sc.depth_camera->sensor, f.world_from_camera, c, f.timestamp_s, f.index);
      bar.Step();
    }
    return n;
  }
  if (sc.experiment == "poi_click") {
    // Trials' frames in order, each with its truth: hand mask, 3D landmarks, contact.
    const PoiClickRunner runner(sc);
    Progress bar(sc.name + " render", max_frames < 0 ? 0 : max_frames, progress && max_frames >= 0);
    int i = 0;
    auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
    const int n = runner.Render(max_frames, pool, [&](const PoiFrameTruth& f) {
      const DepthCapture& c = *f.capture;
      WriteDepthFrame(out, i, sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), c, f.timestamp_s, i);
      const cv::Mat1b mask = c.gt_ids == f.hand_id;
      WriteImage(out.Path(Stem("hand_mask", i) + ".png"), mask);
      nlohmann::json t;
      t["trial"] = f.trial, t["trial_frame"] = f.frame, t["trial_kind"] = f.kind, t["timestamp_s"] = f.timestamp_s;
      t["hand_id"] = f.hand_id;
      t["landmarks_world_m"] = nlohmann::json::array();
      for (const auto& l : f.landmarks_world) t["landmarks_world_m"].push_back(vec(l));
      t["index_pad_world_m"] = vec(f.index_pad_world);
      t["in_contact"] = f.in_contact;
      t["target_world_m"] = vec(f.target_world);
      WriteJson(out.Path(Stem("truth", i) + ".json"), t);
      ++i;
      bar.Step();
    });
    return n;
  }
  if (sc.experiment == "calib_dlt") {
    // The first calibration's captures in order: empty table, then before / after each disk.
    const CalibDltRunner runner(sc);
    Progress bar(sc.name + " render", max_frames < 0 ? 0 : max_frames, progress && max_frames >= 0);
    int i = 0;
    return runner.Render(max_frames, pool, [&](const DepthCapture& c, int, double t) {
      WriteDepthFrame(out, i, sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), c, t, i);
      ++i;
      bar.Step();
    });
  }
  std::unique_ptr<ArucoRunner> aruco;
  std::unique_ptr<CalibProcamRunner> procam;
  if (sc.experiment == "calib_procam") procam = std::make_unique<CalibProcamRunner>(sc);
  else aruco = std::make_unique<ArucoRunner>(sc);
  const int n = count(procam ? size_t(procam->views()) : aruco->frames().size());
  Progress bar(sc.name + " render", n, progress);
  for (int i = 0; i < n; ++i) {
    RgbFrameSpec f;
    RgbCapture c;
    if (procam) {
      f = {i, 0, sc.projector->WorldFromSensor(), sc.rgb_camera->WorldFromSensor(), procam->ambient_lux(),
           i / sc.rgb_camera->options.fps, i, 0};
      c = procam->RenderView(i, sc.seed, pool, true);
    } else {
      f = aruco->frames()[i];
      c = aruco->Render(f, pool, true);
    }
    WriteImage(out.Path(Stem("color", i) + ".png"), c.image);
    WriteJson(out.Path(Stem("color", i) + ".json"),
              ColorSidecar(sc.rgb_camera->options, f.world_from_camera, f.world_from_projector,
                           sc.projector->options, c.timestamp_s, c.exposure_s, f.ambient_lux, f.index));
    // (u, v, 1) where a projector pixel lights the camera pixel, NaN elsewhere.
    cv::Mat3f uv(c.gt_projector_uv.rows, c.gt_projector_uv.cols);
    for (int v = 0; v < uv.rows; ++v)
      for (int u = 0; u < uv.cols; ++u) {
        const cv::Vec2f q = c.gt_projector_uv(v, u);
        uv(v, u) = cv::Vec3f(q[0], q[1], std::isnan(q[0]) ? NAN : 1.f);
      }
    WriteImage(out.Path(Stem("gt_projector_uv", i) + ".exr"), uv);
    WriteImage(out.Path(Stem("gt_ids", i) + ".png"), c.gt_ids);
    bar.Step();
  }
  return n;
}

}  // namespace procamsim
