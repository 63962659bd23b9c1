#include "eval/depth_accuracy.h"
#include "eval/depth_experiment.h"
#include "eval/input_error.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "eval/progress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/util/random.h"
#include "eval/input_error.h"
#include "eval/progress.h"

namespace procamsim {

DepthAccuracyRunner::DepthAccuracyRunner(const Scenario& scenario)
    : scenario_(scenario),
      trials_(scenario.Trials<DepthAccuracyTrials>()),
      sensor_(scenario.depth_camera->sensor) {
  tracers_.push_back(std::make_unique<RayTracer>(scenario.world));
  const DepthCameraSpec& cam = *scenario.depth_camera;
  const Eigen::Vector3d view = (cam.position_m - cam.look_at_m).normalized();
  const double dt = 1.0 / cam.sensor.fps;
  int index = 0;
  for (size_t h = 0; h < trials_.heights_m.size(); ++h)
    for (int f = 0; f < trials_.frames_per_height; ++f, ++index)
      frames_.push_back({index, 0, int(h),
                         WorldFromCameraLookAt(cam.look_at_m + trials_.heights_m[h] * view,
                                               cam.look_at_m, cam.up_m),
                         index * dt});
  for (size_t d = 0; d < trials_.frontal_plane_distances_m.size(); ++d) {
    // A wall of its own: the plane z = 0 seen head-on from z = distance.
    Scene wall;
    SceneObject plane;
    plane.id = 1;
    plane.type = ShapeType::kPlane;
    plane.size_m = {trials_.frontal_plane_size_m.x(), trials_.frontal_plane_size_m.y(), 0};
    plane.material = trials_.frontal_plane_material;
    wall.objects.push_back(plane);
    tracers_.push_back(std::make_unique<RayTracer>(wall));
    const double dist = trials_.frontal_plane_distances_m[d];
    for (int f = 0; f < trials_.frames_per_distance; ++f, ++index)
      frames_.push_back({index, int(d) + 1, int(d),
                         WorldFromCameraLookAt({0, 0, dist}, {0, 0, 0}, {0, 1, 0}), index * dt});
  }
}

DepthAccuracyRunner::~DepthAccuracyRunner() = default;

DepthCapture DepthAccuracyRunner::Render(const DepthAccuracyFrame& f, ThreadPool& pool) const {
  return sensor_.Capture(*tracers_[f.world], f.world_from_camera,
                         StreamKey(scenario_.seed, f.index, "depth_noise"), f.timestamp_s, pool);
}

namespace {
struct Accum {
  double sum = 0, sum_abs = 0, sum_sq = 0;
  int64_t valid = 0, seen = 0;
};
}  // namespace

Metrics DepthAccuracyRunner::Run(ThreadPool& pool, bool progress) const {
  std::vector<Accum> heights(trials_.heights_m.size()),
      walls(trials_.frontal_plane_distances_m.size());
  Progress bar(scenario_.name, int(frames_.size()), progress);
  for (const DepthAccuracyFrame& f : frames_) {
    const DepthCapture c = Render(f, pool);
    Accum& a = f.world == 0 ? heights[f.group] : walls[f.group];
    const int target_id = f.world == 0 ? trials_.ground_object_id : 1;
    for (int v = 0; v < c.gt_ids.rows; ++v) {
      const uint16_t* ids = c.gt_ids.ptr<uint16_t>(v);
      const uint16_t* mm = c.frame.depth_mm.ptr<uint16_t>(v);
      const float* z = c.gt_planar_z_m.ptr<float>(v);
      for (int u = 0; u < c.gt_ids.cols; ++u) {
        if (ids[u] != target_id) continue;
        ++a.seen;
        if (!mm[u]) continue;
        const double e = double(mm[u]) - 1000.0 * double(z[u]);
        ++a.valid;
        a.sum += e, a.sum_abs += std::abs(e), a.sum_sq += e * e;
      }
    }
    bar.Step();
  }
  Metrics m;
  double worst = 0, min_valid = 1;
  for (size_t h = 0; h < heights.size(); ++h) {
    const Accum& a = heights[h];
    const std::string tag = LengthTag(trials_.heights_m[h]);
    if (!a.valid)
      throw InputError(scenario_.file, "metric 'mean_abs_error_mm_at_" + tag +
                                           "' cannot be computed: no valid depth pixel on object " +
                                           std::to_string(trials_.ground_object_id) + " (" +
                                           std::to_string(a.seen) + " seen) from " + tag +
                                           "; does the depth camera see it within its range?");
    const double mae = a.sum_abs / a.valid;
    const double vf = double(a.valid) / a.seen;
    m["mean_abs_error_mm_at_" + tag] = mae;
    m["valid_fraction_at_" + tag] = vf;
    worst = std::max(worst, mae);
    min_valid = std::min(min_valid, vf);
  }
  if (!heights.empty()) {
    m["worst_mean_abs_error_mm"] = worst;
    m["min_valid_fraction"] = min_valid;
  }
  for (size_t d = 0; d < walls.size(); ++d) {
    const Accum& a = walls[d];
    const std::string tag = LengthTag(trials_.frontal_plane_distances_m[d]);
    if (!a.valid)
      throw InputError(scenario_.file,
                       "metric 'noise_std_mm_at_" + tag +
                           "' cannot be computed: no valid depth pixel on the frontal plane at " +
                           tag + "; is it within the depth camera's range?");
    const double mean = a.sum / a.valid;
    m["bias_mm_at_" + tag] = mean;
    m["noise_std_mm_at_" + tag] = std::sqrt(std::max(0.0, a.sum_sq / a.valid - mean * mean));
  }
  return m;
}

namespace {
DepthAccuracyTrials ParseDepthAccuracy(YamlMap& m, const Scene& world) {
  DepthAccuracyTrials t;
  t.ground_object_id = int(m.IntIn("ground_object_id", 1, 1, kMaxUserObjectId));
  bool found = false;
  for (const auto& o : world.objects) found |= o.id == t.ground_object_id;
  if (!found) throw m.Error("ground_object_id", "no object in world.objects has this id");
  t.heights_m = m.Doubles("heights_m");
  for (double h : t.heights_m)
    if (!(h > 0 && h <= 100))
      throw m.Error("heights_m", "heights must be distances in (0, 100] metres");
  CheckDistinctTags(m, "heights_m", t.heights_m, "m");
  t.frames_per_height = int(m.IntIn("frames_per_height", 10, 1, 100000));
  if (m.Has("frontal_plane_distances_m")) {
    t.frontal_plane_distances_m = m.Doubles("frontal_plane_distances_m");
    for (double d : t.frontal_plane_distances_m)
      if (!(d > 0 && d <= 100))
        throw m.Error("frontal_plane_distances_m", "distances must be in (0, 100] metres");
    CheckDistinctTags(m, "frontal_plane_distances_m", t.frontal_plane_distances_m, "m");
  }
  t.frames_per_distance = int(m.IntIn("frames_per_distance", 5, 1, 100000));
  if (m.Has("frontal_plane_size_m")) {
    const std::vector<double> s = m.Doubles("frontal_plane_size_m", 2);
    if (s.size() != 2 || !(s[0] > 0 && s[1] > 0 && s[0] <= kMaxWorldM && s[1] <= kMaxWorldM))
      throw m.Error("frontal_plane_size_m", "expected [width, height] in (0, 1000] metres");
    t.frontal_plane_size_m = {s[0], s[1]};
  }
  if (auto mat = m.OptionalMap("frontal_plane_material")) {
    t.frontal_plane_material = ParseMaterial(*mat);
    mat->ReportUnused();
  }
  m.ReportUnused();
  return t;
}
}  // namespace

ExperimentKind DepthAccuracyExperiment() {
  ExperimentKind k;
  k.name = "depth_accuracy";
  k.summary =
      "a depth sensor's error over a ground surface at several heights, and its noise on a frontal "
      "wall";
  k.needs = {"depth_camera"};
  k.parse = [](YamlMap& m, Scenario& sc) -> std::any { return ParseDepthAccuracy(m, sc.world); };
  SetDepthRunAndRender<DepthAccuracyRunner>(&k);
  return k;
}

}  // namespace procamsim
