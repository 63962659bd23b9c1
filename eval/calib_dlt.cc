#include "eval/calib_dlt.h"
#include "eval/input_error.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "eval/progress.h"
#include "sim/depth_sensor.h"
#include "sim/projector.h"

namespace procamsim {

namespace {

// One correspondence as both kinds of camera point.
struct Pair {
  Eigen::Vector3d pixel_height;  // (u px, v px, height mm): the paper's V_C
  Eigen::Vector3d metric;        // camera frame, metres
  Eigen::Vector2d projector;
};

double Rms(const std::optional<DltFit>& fit, const std::vector<Pair>& pts, bool metric) {
  if (!fit || pts.empty()) return NAN;
  double s = 0;
  for (const auto& p : pts)
    s += (fit->dlt.Apply(metric ? p.metric : p.pixel_height) - p.projector).squaredNorm();
  return std::sqrt(s / double(pts.size()));
}

std::optional<DltFit> Fit(const std::vector<Pair>& pts, bool metric, const DltOptions& o) {
  std::vector<Eigen::Vector3d> x;
  std::vector<Eigen::Vector2d> q;
  for (const auto& p : pts)
    x.push_back(metric ? p.metric : p.pixel_height), q.push_back(p.projector);
  return FitDlt11(x, q, o);
}

}  // namespace

CalibDltRunner::CalibDltRunner(const Scenario& sc) : sc_(sc), t_(sc.Trials<CalibDltTrials>()) {}

Metrics CalibDltRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered, double* solve_s,
                            std::vector<std::pair<std::string, Dlt11>>* fits) const {
  *frames_rendered = 0;
  Progress bar(sc_.name, t_.repetitions * 2 * t_.grid_cols * t_.grid_rows, progress);
  Metrics sum;
  for (int r = 0; r < t_.repetitions; ++r) {
    // Repetition 0 uses the scenario seed itself; the others derive from it.
    const uint64_t rep_seed = r == 0 ? sc_.seed : StreamKey(sc_.seed, r, "calib_dlt_repetition");
    for (const auto& [k, v] :
         RunOnce(rep_seed, pool, &bar, frames_rendered, solve_s, r == 0 ? fits : nullptr))
      sum[k] += v / t_.repetitions;
  }
  return sum;
}

namespace {
struct RenderDone {};  // thrown by Render's callback once it has its frames
}  // namespace

int CalibDltRunner::Render(int max_frames, ThreadPool& pool, const FrameFn& fn) const {
  int n = 0, unused = 0;
  const FrameFn count = [&](const DepthCapture& c, int frame, double t) {
    if (max_frames >= 0 && n >= max_frames) throw RenderDone{};
    fn(c, frame, t);
    ++n;
  };
  Progress bar(sc_.name, t_.grid_cols * t_.grid_rows * 2, false);
  try {
    RunOnce(sc_.seed, pool, &bar, &unused, nullptr, nullptr, &count);
  } catch (const RenderDone&) {
  }
  return n;
}

Metrics CalibDltRunner::RunOnce(uint64_t seed, ThreadPool& pool, Progress* bar,
                                int* frames_rendered, double* solve_s,
                                std::vector<std::pair<std::string, Dlt11>>* fits,
                                const FrameFn* on_frame) const {
  const DepthSensor sensor(sc_.depth_camera->sensor);
  const CameraIntrinsics& k = sensor.options().intrinsics;
  const Rigid3 world_from_camera = sc_.depth_camera->WorldFromSensor();
  const Rigid3 camera_from_world = world_from_camera.inverse();
  const Projector proj(sc_.projector->options, sc_.projector->WorldFromSensor());
  const CameraIntrinsics& pk = proj.options().intrinsics;
  int frame = 0;
  auto capture = [&](const Scene& scene) {
    const RayTracer tracer(scene);
    std::vector<DepthFrame> frames;
    for (int i = 0; i < t_.frames_per_capture; ++i, ++frame) {
      const double t = frame / sensor.options().fps;
      const DepthCapture c =
          sensor.Capture(tracer, world_from_camera, StreamKey(seed, frame, "depth_noise"), t, pool);
      if (on_frame) (*on_frame)(c, frame, t);
      frames.push_back(c.frame);
    }
    *frames_rendered += t_.frames_per_capture;
    return frames;
  };

  // 3.3: the reference plane from one frame of the empty surface.
  const std::vector<DepthFrame> empty = capture(sc_.world);
  ReferencePlaneOptions po = t_.plane;
  po.seed = StreamKey(seed, 0, "reference_plane");
  const auto plane = FitReferencePlane(empty[0], po);
  Metrics m;
  if (!plane) {
    m["reference_plane_found"] = 0;
    return m;
  }
  const cv::Mat1f empty_mm = AverageDepthMm(empty);

  // The projected grid.
  std::vector<Eigen::Vector2d> grid;
  for (int j = 0; j < t_.grid_rows; ++j)
    for (int i = 0; i < t_.grid_cols; ++i)
      grid.emplace_back(
          t_.grid_margin_px + i * (pk.width - 1 - 2.0 * t_.grid_margin_px) / (t_.grid_cols - 1),
          t_.grid_margin_px + j * (pk.height - 1 - 2.0 * t_.grid_margin_px) / (t_.grid_rows - 1));
  // Which block height each intersection gets in the multi-height set: a seeded shuffle.
  std::vector<int> order(grid.size());
  std::iota(order.begin(), order.end(), 0);
  Rng shuffle(StreamKey(seed, 0, "placement_order"));
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[shuffle.Bits() % i]);

  double centre_err2 = 0;
  int placed = 0, found = 0;
  auto place_all = [&](bool multiheight) {
    std::vector<Pair> pairs;
    for (size_t n = 0; n < grid.size(); ++n) {
      const int idx = order[n];
      const double block = multiheight ? t_.block_heights_m[n % t_.block_heights_m.size()] : 0.0;
      Rng rng(StreamKey(seed, idx + (multiheight ? 100000 : 0), "disk_placement"));
      // The person centres the disk on the projected crosshair: where the
      // projector ray meets the disk's top, plus a placement error.
      const double top = block + t_.disk_thickness_m;
      Eigen::Vector3d centre = proj.RayAtWorldZ(grid[idx], top);
      centre.x() += rng.Normal(0, t_.placement_sigma_m);
      centre.y() += rng.Normal(0, t_.placement_sigma_m);
      Scene before = sc_.world;
      if (block > 0) {
        SceneObject b;
        b.id = kCalibBlockId;
        b.type = ShapeType::kBox;
        b.size_m = {t_.block_size_m, t_.block_size_m, block};
        b.world_from_object.translation() = Eigen::Vector3d(centre.x(), centre.y(), block / 2);
        before.objects.push_back(b);
      }
      Scene after = before;
      SceneObject disk;
      disk.id = kCalibDiskId;
      disk.type = ShapeType::kCylinder;
      disk.radius_m = t_.disk_diameter_m / 2;
      disk.height_m = t_.disk_thickness_m;
      disk.world_from_object.translation() =
          Eigen::Vector3d(centre.x(), centre.y(), block + t_.disk_thickness_m / 2);
      after.objects.push_back(disk);
      const cv::Mat1f before_mm = block > 0 ? AverageDepthMm(capture(before)) : empty_mm;
      const cv::Mat1f after_mm = AverageDepthMm(capture(after));
      ++placed;
      const auto det = DetectDisk(before_mm, after_mm, k, *plane, t_.detector);
      bar->Step();
      if (!det) continue;
      ++found;
      const Eigen::Vector3d metric = det->PointInCamera(k);
      centre_err2 += (metric - camera_from_world * centre).squaredNorm();
      pairs.push_back({{det->centre_px.x, det->centre_px.y, det->height_mm}, metric, grid[idx]});
    }
    return pairs;
  };
  const std::vector<Pair> multi = place_all(true), flat = place_all(false);

  // Held-out points: random projector pixels inside the grid, random heights.
  auto volume = [&](std::optional<double> fixed_height) {
    Rng rng(StreamKey(seed, fixed_height ? 1 : 0, "volume_points"));
    std::vector<Pair> pts;
    for (int i = 0; i < t_.volume_points; ++i) {
      const Eigen::Vector2d q(rng.Uniform(t_.grid_margin_px, pk.width - 1 - t_.grid_margin_px),
                              rng.Uniform(t_.grid_margin_px, pk.height - 1 - t_.grid_margin_px));
      const double h = fixed_height ? *fixed_height : rng.Uniform(0, t_.volume_max_height_m);
      const Eigen::Vector3d p_cam = camera_from_world * proj.RayAtWorldZ(q, h);
      const Eigen::Vector2d px = k.Project(p_cam);
      pts.push_back({{px.x(), px.y(), 1e3 * plane->HeightM(p_cam)}, p_cam, q});
    }
    return pts;
  };
  const std::vector<Pair> vol = volume(std::nullopt), check = volume(t_.check_height_m);

  m["detected_fraction"] = double(found) / placed;
  m["disk_centre_error_mm_rms"] = found ? 1e3 * std::sqrt(centre_err2 / found) : NAN;
  const std::string at = "at_" + ValueTag(1e3 * t_.check_height_m, "mm");
  const auto solve_start = std::chrono::steady_clock::now();
  for (const bool metric : {false, true}) {
    const std::string suffix = metric ? "_metric" : "";
    const auto fit_multi = Fit(multi, metric, t_.dlt), fit_flat = Fit(flat, metric, t_.dlt);
    m["reproj_rms_px" + suffix] = fit_multi ? fit_multi->reproj_rms_px : NAN;
    m["reproj_rms_px_dof" + suffix] = fit_multi ? fit_multi->reproj_rms_px_dof : NAN;
    m["true_rms_px_volume" + suffix] = Rms(fit_multi, vol, metric);
    // A subset larger than the disks detected has no metric (the key is left
    // out; regress reports it missing).
    for (int n : t_.subsets)
      if (size_t(n) <= multi.size()) {
        const std::vector<Pair> sub(multi.begin(), multi.begin() + n);
        m["true_rms_px_n" + std::to_string(n) + suffix] =
            Rms(Fit(sub, metric, t_.dlt), vol, metric);
      }
    m["true_rms_px_" + at + "_coplanar" + suffix] = Rms(fit_flat, check, metric);
    m["true_rms_px_" + at + "_multiheight" + suffix] = Rms(fit_multi, check, metric);
    if (!metric) m["coplanar_warning"] = fit_flat && fit_flat->coplanar ? 1 : 0;
    if (!metric && fits) {
      if (fit_multi) fits->emplace_back("dlt.yaml", fit_multi->dlt);
      if (fit_flat) fits->emplace_back("dlt_coplanar.yaml", fit_flat->dlt);
    }
  }
  if (solve_s)
    *solve_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
  return m;
}

namespace {
CalibDltTrials ParseCalibDlt(YamlMap& m, const Scene& world) {
  CalibDltTrials t;
  t.surface_object_id = ParseSurfaceId(m, world);
  ParseGrid(m, &t.grid_cols, &t.grid_rows);
  if (t.grid_cols < 2 || t.grid_rows < 2)
    throw m.Error("grid", "needs at least 2 x 2 intersections");
  t.grid_margin_px = int(m.IntIn("grid_margin_px", t.grid_margin_px, 0, 10000));
  t.disk_diameter_m = m.DoubleIn("disk_diameter_m", t.disk_diameter_m, 0, 1, true);
  t.disk_thickness_m = m.DoubleIn("disk_thickness_m", t.disk_thickness_m, 0, 1, true);
  t.placement_sigma_m = m.DoubleIn("placement_sigma_m", t.placement_sigma_m, 0, 0.1);
  if (m.Has("block_heights_m")) t.block_heights_m = m.Doubles("block_heights_m");
  for (double h : t.block_heights_m)
    if (!(h >= 0 && h < 2)) throw m.Error("block_heights_m", "heights must be in [0, 2) metres");
  t.block_size_m = m.DoubleIn("block_size_m", t.block_size_m, 0, 2, true);
  t.frames_per_capture = int(m.IntIn("frames_per_capture", t.frames_per_capture, 1, 100));
  if (m.Has("subsets")) {
    t.subsets.clear();
    for (double n : m.Doubles("subsets")) {
      if (n < 6 || n > 1e6 || n != std::floor(n))
        throw m.Error("subsets",
                      "subset sizes must be whole numbers >= 6 (the DLT needs 6 points)");
      t.subsets.push_back(int(n));
    }
    CheckDistinctTags(m, "subsets", std::vector<double>(t.subsets.begin(), t.subsets.end()), "");
  }
  for (int n : t.subsets)
    if (n > t.grid_cols * t.grid_rows)
      throw m.Error("subsets", "a subset is larger than the grid (" +
                                   std::to_string(t.grid_cols * t.grid_rows) + " points)");
  t.volume_points = int(m.IntIn("volume_points", t.volume_points, 1, 1000000));
  t.volume_max_height_m = m.DoubleIn("volume_max_height_m", t.volume_max_height_m, 0, 2);
  t.check_height_m = m.DoubleIn("check_height_m", t.check_height_m, 0, 2);
  t.repetitions = int(m.IntIn("repetitions", t.repetitions, 1, 10000));
  t.dlt.refine = m.Bool("refine", t.dlt.refine);
  t.dlt.hartley_normalize = m.Bool("hartley_normalize", t.dlt.hartley_normalize);
  t.detector.min_rise_mm = m.DoubleIn("min_rise_mm", t.detector.min_rise_mm, 0, 1000, true);
  m.ReportUnused();
  return t;
}
}  // namespace

ExperimentKind CalibDltExperiment() {
  ExperimentKind k;
  k.name = "calib_dlt";
  k.summary =
      "POI calibration: disks at projected grid intersections, the 11-parameter DLT, true error "
      "over the volume";
  k.needs = {"depth_camera", "projector"};
  k.parse = [](YamlMap& m, Scenario& sc) -> std::any { return ParseCalibDlt(m, sc.world); };
  k.run = [](const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
    const CalibDltRunner runner(sc);
    std::vector<std::pair<std::string, Dlt11>> fits;
    const Metrics m = runner.Run(pool, progress, &stats->frames, &stats->solve_s, &fits);
    for (const auto& [name, dlt] : fits)
      stats->artifacts.emplace_back(name,
                                    [dlt = dlt](const std::string& path) { SaveDlt(path, dlt); });
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    return m;
  };
  // The first calibration's captures in order: empty table, then before / after each disk.
  k.render = [](const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                bool progress) {
    const CalibDltRunner runner(sc);
    Progress bar(sc.name + " render", max_frames < 0 ? 0 : max_frames, progress && max_frames >= 0);
    int i = 0;
    return runner.Render(max_frames, pool, [&](const DepthCapture& c, int, double t) {
      WriteDepthFrame(out, i, sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), c, t, i);
      ++i;
      bar.Step();
    });
  };
  return k;
}

}  // namespace procamsim
