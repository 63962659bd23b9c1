#include "eval/aruco_experiments.h"
#include "eval/frame_cache.h"
#include "eval/input_error.h"
#include "eval/metrics.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "eval/progress.h"

#include <algorithm>
#include <sstream>
#include <set>
#include <map>
#include <cmath>

#include "eval/progress.h"

namespace procamsim {

std::vector<Eigen::Vector2d> MarkerGrid(const ArucoPattern& pat, int cols, int rows) {
  const auto c = pat.centres;  // TL, TR, BR, BL
  std::vector<Eigen::Vector2d> out;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      const double s = (i + 0.5) / cols, t = (j + 0.5) / rows;
      const cv::Point2f top = c[0] * float(1 - s) + c[1] * float(s),
                        bottom = c[3] * float(1 - s) + c[2] * float(s);
      const cv::Point2f p = top * float(1 - t) + bottom * float(t);
      out.emplace_back(p.x, p.y);
    }
  return out;
}

Rigid3 YawPitch(const Rigid3& T, double yaw, double pitch) {
  Rigid3 out = T;
  out.linear() = T.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                 Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return out;
}

namespace {

const ArucoSpec& SpecOf(const Scenario& sc) {
  if (const auto* t = std::any_cast<ArucoHomographyTrials>(&sc.trials)) return t->aruco;
  if (const auto* t = std::any_cast<ArucoAmbientTrials>(&sc.trials)) return t->aruco;
  return sc.Trials<PlatformPoseTrials>().aruco;
}

Scene WithAlbedo(Scene s, int id, double albedo) {
  for (auto& o : s.objects)
    if (o.id == id) o.material.albedo = Eigen::Vector3d::Constant(std::clamp(albedo, 0.0, 1.0));
  return s;
}

}  // namespace

ArucoRunner::ArucoRunner(const Scenario& sc)
    : sc_(sc),
      aruco_(SpecOf(sc)),
      pattern_(MakeArucoCalibrationPattern([&] {
        ArucoPatternOptions p = SpecOf(sc).pattern;
        p.width = sc.projector->options.intrinsics.width;
        p.height = sc.projector->options.intrinsics.height;
        return p;
      }())),
      camera_(sc.rgb_camera->options) {
  const Rigid3 proj0 = sc.projector->WorldFromSensor(), cam0 = sc.rgb_camera->WorldFromSensor();
  const double dt = 1.0 / sc.rgb_camera->options.fps;
  int index = 0;
  if (const auto* t = std::any_cast<ArucoHomographyTrials>(&sc.trials)) {
    surface_id_ = t->surface_object_id, grid_cols_ = t->grid_cols, grid_rows_ = t->grid_rows;
    tracers_.push_back(std::make_unique<RayTracer>(sc.world));
    for (int k = 0; k < aruco_.max_frames; ++k, ++index)
      frames_.push_back({index, 0, proj0, cam0, AmbientLux(t->ambient), k * dt, 0, 0});
  } else if (const auto* t = std::any_cast<ArucoAmbientTrials>(&sc.trials)) {
    surface_id_ = t->surface_object_id;
    // The sun's group follows the levels'; its trials draw from streams of their own.
    const size_t groups = t->level_lux.size() + (t->sun.on ? 1 : 0);
    for (size_t l = 0; l < groups; ++l) {
      const bool sun = l == t->level_lux.size();
      const int trials = sun ? t->sun.trials : t->trials_per_level;
      for (int i = 0; i < trials; ++i, ++index) {
        // Every trial draws from its own stream: (seed, level, trial); the
        // sun's trials from streams of their own, whatever the number of levels.
        Rng rng(sun ? StreamKey(sc.seed, i, "aruco_ambient_sun_trial")
                    : StreamKey(sc.seed, l * 1000003 + i, "aruco_ambient_trial"));
        const double albedo = t->albedo.Sample(rng);
        const Eigen::Vector3d shift(t->position_jitter_m.Sample(rng),
                                    t->position_jitter_m.Sample(rng),
                                    t->position_jitter_m.Sample(rng));
        const double yaw = t->angle_jitter_deg.Sample(rng) * M_PI / 180;
        // The whole rig moves: rotate about the vertical through the look-at point, then shift.
        Rigid3 move = Rigid3::Identity();
        move.translation() = sc.projector->look_at_m;
        move.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
        move.translate(-sc.projector->look_at_m);
        Rigid3 shift_t = Rigid3::Identity();
        shift_t.translation() = shift;
        Scene world = WithAlbedo(sc.world, surface_id_, albedo);
        if (sun) {
          Rng srng(StreamKey(sc.seed, i, "aruco_ambient_sun"));
          const double el = t->sun.elevation_deg.Sample(srng);
          world.sun.to_sun = SunDirection(el, t->sun.azimuth_deg.Sample(srng));
        } else {
          world.sun.illuminance_lux = 0;  // the uniform levels: the room's light alone
        }
        tracers_.push_back(std::make_unique<RayTracer>(world));
        frames_.push_back({index, int(tracers_.size()) - 1, shift_t * move * proj0,
                           shift_t * move * cam0,
                           sun ? AmbientLux(t->sun.ambient) : t->level_lux[l], 0.0, i, int(l)});
      }
    }
  } else if (const auto* t = std::any_cast<PlatformPoseTrials>(&sc.trials)) {
    surface_id_ = t->surface_object_id, grid_cols_ = t->grid_cols, grid_rows_ = t->grid_rows;
    tracers_.push_back(std::make_unique<RayTracer>(sc.world));
    for (int k = 0; k < aruco_.max_frames; ++k, ++index)
      frames_.push_back({index, 0, proj0, cam0, AmbientLux(t->ambient), k * dt, -1, -1});
    for (size_t a = 0; a < t->angles_deg.size(); ++a) {
      const double r = t->angles_deg[a] * M_PI / 180;
      const Rigid3 proj = YawPitch(proj0, r, r);
      const Rigid3 cam = t->move_camera ? Rigid3(proj * proj0.inverse() * cam0) : cam0;
      for (int k = 0; k < aruco_.max_frames; ++k, ++index)
        frames_.push_back({index, 0, proj, cam, AmbientLux(t->ambient), k * dt, int(a), int(a)});
    }
  }
}

ArucoRunner::~ArucoRunner() = default;

const Scene& ArucoRunner::WorldOf(const RgbFrameSpec& f) const { return tracers_[f.world]->scene(); }

RgbCapture ArucoRunner::Render(const RgbFrameSpec& f, ThreadPool& pool, bool with_truth) const {
  Projector projector(sc_.projector->options, f.world_from_projector);
  projector.ShowStill(pattern_.image);  // the app's pattern is up before any capture
  return camera_.Capture(*tracers_[f.world], f.world_from_camera, &projector, f.timestamp_s,
                         f.ambient_lux, StreamKey(sc_.seed, f.index, "rgb_noise"), pool,
                         with_truth);
}

cv::Mat3b ArucoRunner::Image(const RgbFrameSpec& f, ThreadPool& pool) const {
  const FrameCache* cache = sc_.frame_cache.get();
  if (!cache) return Render(f, pool, false).image;
  if (cache_key_.empty()) cache_key_ = FramesKey(sc_, "aruco camera image");
  const CameraIntrinsics& k = camera_.options().intrinsics;
  if (const auto stored = cache->Read(cache_key_, f.index, {{CV_8UC3, k.height, k.width}}))
    return (*stored)[0];
  cv::Mat3b image = Render(f, pool, false).image;
  cache->Write(cache_key_, f.index, std::vector<cv::Mat>{image});
  return image;
}

ArucoRunner::Calibration ArucoRunner::Calibrate(int trial, ThreadPool& pool,
                                                int* frames_rendered) const {
  ArucoHomographyCalibrator cal(aruco_.calibration, pattern_, aruco_.pattern.dictionary);
  Calibration out;
  for (const RgbFrameSpec& f : frames_) {
    if (f.trial != trial) continue;
    const cv::Mat3b image = Image(f, pool);
    ++out.frames;
    ++*frames_rendered;
    if (cal.AddFrame(image)) {
      out.camera_to_projector = cal.camera_to_projector();
      break;
    }
  }
  return out;
}

ArucoRunner::MappingError ArucoRunner::Score(const std::optional<cv::Matx33d>& H,
                                             const Rigid3& world_from_projector,
                                             const Rigid3& world_from_camera,
                                             double height_m) const {
  MappingError e;
  if (!H) return e;
  const Projector projector(sc_.projector->options, world_from_projector);
  const CameraIntrinsics& k = camera_.options().intrinsics;
  const Rigid3 camera_from_world = world_from_camera.inverse();
  double sum2 = 0, worst = 0;
  int n = 0;
  for (const Eigen::Vector2d& q : MarkerGrid(pattern_, grid_cols_, grid_rows_)) {
    Eigen::Vector3d o, d;
    projector.PixelRay(q, &o, &d);
    RayTracer::Hit hit;
    if (!tracers_[0]->Intersect(o, d, &hit) || hit.object_id != surface_id_) continue;
    // A point `height_m` above the surface where projector pixel q lands (a fingertip, say).
    const Eigen::Vector3d p = o + hit.distance_m * d + height_m * hit.normal_world;
    Eigen::Vector2d q_true;
    if (!projector.ProjectToPixel(p, &q_true)) continue;
    const Eigen::Vector2d cam_px = k.Project(camera_from_world * p);
    const cv::Point2d mapped = ApplyHomography(*H, {cam_px.x(), cam_px.y()});
    const double err = std::hypot(mapped.x - q_true.x(), mapped.y - q_true.y());
    sum2 += err * err, worst = std::max(worst, err), ++n;
  }
  if (n) e.rms_px = std::sqrt(sum2 / n), e.max_px = worst;
  return e;
}

Metrics ArucoRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered) const {
  *frames_rendered = 0;
  if (sc_.trials.type() == typeid(ArucoHomographyTrials))
    return RunHomography(pool, progress, frames_rendered);
  if (sc_.trials.type() == typeid(ArucoAmbientTrials))
    return RunAmbient(pool, progress, frames_rendered);
  return RunPlatform(pool, progress, frames_rendered);
}

Metrics ArucoRunner::RunHomography(ThreadPool& pool, bool progress, int* frames_rendered) const {
  const auto& t = sc_.Trials<ArucoHomographyTrials>();
  const Rigid3 proj = sc_.projector->WorldFromSensor(), cam = sc_.rgb_camera->WorldFromSensor();
  Progress bar(sc_.name, 1, progress);
  const Calibration c = Calibrate(0, pool, frames_rendered);
  bar.Step();
  Metrics m;
  m["calibrated"] = c.camera_to_projector ? 1 : 0;
  m["frames_to_accept"] = c.camera_to_projector ? c.frames : NAN;
  const std::string grid = "grid" + std::to_string(grid_cols_ * grid_rows_);
  const MappingError on = Score(c.camera_to_projector, proj, cam, 0.0);
  m[grid + "_rms_px"] = on.rms_px;
  m[grid + "_max_px"] = on.max_px;
  for (double h : t.offplane_heights_mm)
    m["offplane_rms_px_at_" + ValueTag(h, "mm")] =
        Score(c.camera_to_projector, proj, cam, h / 1000).rms_px;
  return m;
}

Metrics ArucoRunner::RunAmbient(ThreadPool& pool, bool progress, int* frames_rendered) const {
  const auto& t = sc_.Trials<ArucoAmbientTrials>();
  const size_t levels = t.level_lux.size();
  std::vector<int> found(levels + 1, 0), markers(levels + 1, 0);
  int sunlit_markers = 0;
  Progress bar(sc_.name, int(frames_.size()), progress);
  for (const RgbFrameSpec& f : frames_) {
    const cv::Mat3b image = Image(f, pool);
    ++*frames_rendered;
    const auto centres = DetectMarkerCentres(image, aruco_.pattern.dictionary);
    found[f.group] += centres.size() == 4;
    markers[f.group] += int(centres.size());
    if (size_t(f.group) == levels) {
      // Truth: which markers' centres the sun reaches on the surface.
      const RayTracer& tracer = *tracers_[f.world];
      const SunLight& sun = tracer.scene().sun;
      const Projector projector(sc_.projector->options, f.world_from_projector);
      for (const cv::Point2f& q : pattern_.centres) {
        Eigen::Vector3d o, d;
        projector.PixelRay({q.x, q.y}, &o, &d);
        RayTracer::Hit hit;
        if (!tracer.Intersect(o, d, &hit)) continue;
        const Eigen::Vector3d x = o + hit.distance_m * d + 1e-4 * hit.normal_world;
        RayTracer::Hit blocker;
        sunlit_markers += hit.normal_world.dot(sun.to_sun) > 0 && sun.ThroughWindow(x) &&
                          !tracer.Intersect(x, sun.to_sun, &blocker);
      }
    }
    bar.Step();
  }
  Metrics m;
  for (size_t l = 0; l < levels; ++l) {
    m["detect_rate_" + t.level_tags[l]] = double(found[l]) / t.trials_per_level;
    m["markers_found_rate_" + t.level_tags[l]] = double(markers[l]) / (4.0 * t.trials_per_level);
  }
  // Where detection falls through 70%: between the brightest level at or above
  // it and the next brighter level below it, linear in log illuminance. Left
  // out when no level pair brackets it.
  std::vector<size_t> order(levels);
  for (size_t l = 0; l < levels; ++l) order[l] = l;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return t.level_lux[a] < t.level_lux[b]; });
  for (size_t k = 0; k + 1 < order.size(); ++k) {
    const size_t a = order[k], b = order[k + 1];
    const double ra = m["detect_rate_" + t.level_tags[a]], rb = m["detect_rate_" + t.level_tags[b]];
    if (ra >= 0.7 && rb < 0.7 && t.level_lux[a] > 0) {
      const double la = std::log(t.level_lux[a]), lb = std::log(t.level_lux[b]);
      m["detect_rate_70pct_lux"] = std::exp(la + (lb - la) * (ra - 0.7) / (ra - rb));
      break;
    }
  }
  if (t.sun.on) {
    m["detect_rate_direct_sun"] = double(found[levels]) / t.sun.trials;
    m["markers_found_rate_direct_sun"] = double(markers[levels]) / (4.0 * t.sun.trials);
    m["sunlit_marker_fraction"] = double(sunlit_markers) / (4.0 * t.sun.trials);
  }
  return m;
}

Metrics ArucoRunner::RunPlatform(ThreadPool& pool, bool progress, int* frames_rendered) const {
  const auto& t = sc_.Trials<PlatformPoseTrials>();
  const Rigid3 proj0 = sc_.projector->WorldFromSensor(), cam0 = sc_.rgb_camera->WorldFromSensor();
  Progress bar(sc_.name, int(t.angles_deg.size()) + 1, progress);
  const Calibration rest = Calibrate(-1, pool, frames_rendered);
  bar.Step();
  const CameraIntrinsics& k = camera_.options().intrinsics;
  const double fov_v = 2 * std::atan(k.height / (2 * k.fy));
  Metrics m;
  m["calibrated_at_rest"] = rest.camera_to_projector ? 1 : 0;
  for (size_t a = 0; a < t.angles_deg.size(); ++a) {
    const double r = t.angles_deg[a] * M_PI / 180;
    const Rigid3 proj = YawPitch(proj0, r, r);
    const Rigid3 cam = t.move_camera ? Rigid3(proj * proj0.inverse() * cam0) : cam0;
    const std::string tag = ValueTag(t.angles_deg[a], "deg");
    std::optional<cv::Matx33d> updated;
    // Yaw turning the axis towards image +x moves a fixed point towards -x in
    // the projector image, hence the minus sign.
    if (rest.camera_to_projector)
      updated =
          TranslationalPoseUpdate(*rest.camera_to_projector, r, r, k.width, k.height, fov_v, -1.0);
    m["update_error_px_at_" + tag] = Score(updated, proj, cam, 0).rms_px;
    // The same formula fed the projector's image size and field of view, which
    // is what converts its rotation into projector-pixel offsets.
    std::optional<cv::Matx33d> updated_proj;
    const CameraIntrinsics& pk = sc_.projector->options.intrinsics;
    if (rest.camera_to_projector)
      updated_proj = TranslationalPoseUpdate(*rest.camera_to_projector, r, r, pk.width, pk.height,
                                             2 * std::atan(pk.height / (2 * pk.fy)), -1.0);
    m["update_projector_fov_error_px_at_" + tag] = Score(updated_proj, proj, cam, 0).rms_px;
    // ... and with each axis's own field of view (the paper's dx uses the
    // vertical one): first-order exact, so what remains is the model's own
    // error (rotation is not a translation of the image).
    std::optional<cv::Matx33d> updated_hv;
    if (rest.camera_to_projector)
      updated_hv = TranslationalPoseUpdate(
          TranslationalPoseUpdate(*rest.camera_to_projector, r, 0, pk.width, pk.height,
                                  2 * std::atan(pk.width / (2 * pk.fx)), -1.0),
          0, r, pk.width, pk.height, 2 * std::atan(pk.height / (2 * pk.fy)), -1.0);
    m["update_per_axis_fov_error_px_at_" + tag] = Score(updated_hv, proj, cam, 0).rms_px;
    m["stale_error_px_at_" + tag] = Score(rest.camera_to_projector, proj, cam, 0).rms_px;
    const Calibration re = Calibrate(int(a), pool, frames_rendered);
    m["recalib_error_px_at_" + tag] = Score(re.camera_to_projector, proj, cam, 0).rms_px;
    bar.Step();
  }
  return m;
}

namespace {
ArucoSpec ParseAruco(std::optional<YamlMap> m, const Scenario& sc) {
  ArucoSpec a;
  if (m) {
    a.pattern.marker_px = int(m->IntIn("marker_px", a.pattern.marker_px, 16, 4096));
    a.pattern.margin_px = int(m->IntIn("margin_px", a.pattern.margin_px, 0, 4096));
    a.calibration.ransac_threshold_px = m->DoubleIn("ransac_threshold_px", 5.0, 0, 1e3, true);
    a.calibration.stable_frames = int(m->IntIn("stable_frames", 5, 1, 1000));
    a.calibration.stable_tolerance_px = m->DoubleIn("stable_tolerance_px", 1.0, 0, 1e3, true);
    a.max_frames = int(m->IntIn("max_frames", a.max_frames, 1, 100000));
    if (a.max_frames < a.calibration.stable_frames)
      throw m->Error("max_frames", "must be >= stable_frames");
    Finish(*m, a.calibration.Validate());
  }
  // The markers must fit the projector's image (the runner draws them at its size).
  ArucoPatternOptions p = a.pattern;
  p.width = sc.projector->options.intrinsics.width,
  p.height = sc.projector->options.intrinsics.height;
  const std::string err = p.Validate();
  if (!err.empty())
    throw InputError(m ? m->WhereMap() : sc.file,
                     "the ArUco pattern on a " + std::to_string(p.width) + "x" +
                         std::to_string(p.height) + " projector: " + err);
  return a;
}

ArucoHomographyTrials ParseArucoHomography(YamlMap& m, const Scenario& sc) {
  const Scene& world = sc.world;
  ArucoHomographyTrials t;
  t.aruco = ParseAruco(m.OptionalMap("aruco"), sc);
  t.ambient = ParseAmbient(m, "ambient", t.ambient);
  t.surface_object_id = ParseSurfaceId(m, world);
  ParseGrid(m, &t.grid_cols, &t.grid_rows);
  if (m.Has("offplane_heights_mm")) t.offplane_heights_mm = m.Doubles("offplane_heights_mm");
  for (double h : t.offplane_heights_mm)
    if (!(h > 0 && h <= 1000))
      throw m.Error("offplane_heights_mm", "heights must be in (0, 1000] millimetres");
  CheckDistinctTags(m, "offplane_heights_mm", t.offplane_heights_mm, "mm");
  m.ReportUnused();
  return t;
}

// A number for a message (six significant digits).
std::string Plain(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

ArucoAmbientTrials ParseArucoAmbient(YamlMap& m, const Scenario& sc) {
  const Scene& world = sc.world;
  ArucoAmbientTrials t;
  t.aruco = ParseAruco(m.OptionalMap("aruco"), sc);
  if (!m.Has("ambient_levels"))
    throw InputError(m.WhereMap(), "missing required key 'ambient_levels' in trials");
  t.ambient_levels = m.Strings("ambient_levels");
  // Every level takes at least one trial, and trials are capped below.
  if (t.ambient_levels.size() > 20000)
    throw m.Error("ambient_levels", "at most 20000 levels");
  for (const auto& l : t.ambient_levels) {
    if (std::find(AmbientNames().begin(), AmbientNames().end(), l) != AmbientNames().end()) {
      t.level_lux.push_back(AmbientLux(l)), t.level_tags.push_back(l);
      continue;
    }
    char* end = nullptr;
    const double lux = std::strtod(l.c_str(), &end);
    if (!l.empty() && end && *end == 0 && std::isfinite(lux)) {
      if (!(lux >= 0 && lux <= 200000))
        throw m.Error("ambient_levels",
                      "an illuminance must be in [0, 200000] lux (got " + l + ")");
      t.level_lux.push_back(lux), t.level_tags.push_back(ValueTag(lux, "lx"));
      continue;
    }
    const std::string hint = DidYouMean(l, AmbientNames());
    throw m.Error("ambient_levels", "unknown ambient level '" + l + "'" +
                                        (hint.empty() ? "" : "; did you mean '" + hint + "'?") +
                                        " (a level's name or an illuminance in lux)");
  }
  {
    std::map<double, size_t> seen;  // by illuminance: one level under two names is one level
    std::set<std::string> tags;
    for (size_t i = 0; i < t.level_lux.size(); ++i)
      if (!seen.emplace(t.level_lux[i], i).second || !tags.insert(t.level_tags[i]).second)
        throw m.Error("ambient_levels", "'" + t.ambient_levels[i] + "' is given twice (as " +
                                            Plain(t.level_lux[i]) + " lx)");
  }
  if (auto sm = m.OptionalMap("sun")) {
    if (!sc.world.sun.On())
      throw InputError(sm->WhereMap(),
                       "trials.sun needs world.sun with illuminance_lux above 0 (the sun's "
                       "illuminance and window)");
    t.sun.on = true;
    // By default every trial has world.sun's own direction.
    const Eigen::Vector3d& d = sc.world.sun.to_sun;
    t.sun.azimuth_deg = Distribution::Fixed(std::atan2(d.y(), d.x()) * 180 / M_PI);
    t.sun.elevation_deg = Distribution::Fixed(std::asin(std::clamp(d.z(), -1.0, 1.0)) * 180 / M_PI);
    t.sun.trials = int(sm->IntIn("trials", t.sun.trials, 1, 1000000));
    t.sun.ambient = ParseAmbient(*sm, "ambient", t.sun.ambient);
    t.sun.elevation_deg = ParseDistribution(*sm, "elevation_deg", t.sun.elevation_deg, 0.5, 90);
    t.sun.azimuth_deg = ParseDistribution(*sm, "azimuth_deg", t.sun.azimuth_deg, -360, 360);
    // Through a window every drawn direction must come in: the draws' range
    // (a uniform's bounds, a normal's mean +- 4 std, the fixed value) within
    // the half turn in front of the wall, and below the zenith.
    if (sc.world.sun.window) {
      const Distribution& az = t.sun.azimuth_deg;
      const Eigen::Vector3d& n = sc.world.sun.window_normal;
      const double facing = std::atan2(n.y(), n.x()) * 180 / M_PI;
      double lo = az.a, hi = az.a;
      if (az.kind == Distribution::kUniform) lo = std::min(az.a, az.b), hi = std::max(az.a, az.b);
      if (az.kind == Distribution::kNormal) lo = az.a - 4 * az.b, hi = az.a + 4 * az.b;
      // In front: the direction toward the sun against the window's normal,
      // |azimuth - (facing + 180)| < 90 (mod 360).
      auto in_front = [&](double a) {
        const double d = std::remainder(a - (facing + 180), 360.0);
        return std::abs(d) < 90;
      };
      if (!(hi - lo < 180 && in_front(lo) && in_front(hi)))
        throw sm->Error("azimuth_deg", "the sun's azimuths must all lie in front of the window "
                                       "(within 90 deg of " +
                                           Plain(std::remainder(facing + 180, 360.0)) + " deg" +
                                           "): from behind its wall it cannot shine in");
      const Distribution& el = t.sun.elevation_deg;
      const double el_hi = el.kind == Distribution::kUniform  ? std::max(el.a, el.b)
                           : el.kind == Distribution::kNormal ? el.a + 4 * el.b
                                                              : el.a;
      if (!(el_hi < 90))
        throw sm->Error("elevation_deg",
                        "through a window in a wall the sun must stand below 90 deg");
    }
    sm->ReportUnused();
  }
  t.trials_per_level = int(m.IntIn("trials_per_level", t.trials_per_level, 1, 1000000));
  // Each trial holds a scene of its own until the run ends.
  if (double(t.trials_per_level) * double(t.level_lux.size()) + (t.sun.on ? t.sun.trials : 0) >
      20000)
    throw m.Error("trials_per_level",
                  "levels x trials_per_level (plus the sun's trials) must be at most 20000");
  t.surface_object_id = ParseSurfaceId(m, world);
  t.albedo = ParseDistribution(m, "albedo", t.albedo, 0, 1);
  t.position_jitter_m = ParseDistribution(m, "position_jitter_m", t.position_jitter_m, -0.5, 0.5);
  t.angle_jitter_deg = ParseDistribution(m, "angle_jitter_deg", t.angle_jitter_deg, -45, 45);
  m.ReportUnused();
  return t;
}

PlatformPoseTrials ParsePlatformPose(YamlMap& m, const Scenario& sc) {
  const Scene& world = sc.world;
  PlatformPoseTrials t;
  t.aruco = ParseAruco(m.OptionalMap("aruco"), sc);
  t.ambient = ParseAmbient(m, "ambient", t.ambient);
  t.surface_object_id = ParseSurfaceId(m, world);
  t.angles_deg = m.Doubles("angles_deg");
  for (double a : t.angles_deg)
    if (!(a >= 0 && a <= 45)) throw m.Error("angles_deg", "angles must be in [0, 45] degrees");
  CheckDistinctTags(m, "angles_deg", t.angles_deg, "deg");
  t.move_camera = m.Bool("move_camera", t.move_camera);
  ParseGrid(m, &t.grid_cols, &t.grid_rows);
  m.ReportUnused();
  return t;
}

// The frames of an ArUco experiment in order, colour + sidecar + truth.
int RenderAruco(const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                bool progress) {
  const ArucoRunner runner(sc);
  const int n = FrameCount(max_frames, runner.frames().size());
  Progress bar(sc.name + " render", n, progress);
  for (int i = 0; i < n; ++i) {
    const RgbFrameSpec& f = runner.frames()[i];
    const RgbCapture c = runner.Render(f, pool, true);
    WriteColorFrame(out, i, sc.rgb_camera->options, sc.projector->options, f.world_from_camera,
                    f.world_from_projector, c, f.ambient_lux, f.index, &runner.WorldOf(f));
    bar.Step();
  }
  return n;
}

Metrics RunAruco(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
  const ArucoRunner runner(sc);
  const Metrics m = runner.Run(pool, progress, &stats->frames);
  stats->simulated_s = stats->frames / sc.rgb_camera->options.fps;
  return m;
}

ExperimentKind ArucoKind(const char* name, const char* summary,
                         std::function<std::any(YamlMap&, Scenario&)> parse) {
  ExperimentKind k;
  k.name = name;
  k.summary = summary;
  k.needs = {"projector", "rgb_camera"};
  k.parse = std::move(parse);
  // The app's calibration loop (it stops when the homography is stable; each
  // frame is the same whatever its settings).
  // The scoring (the off-plane heights, the grid of points scored) too.
  k.algorithm_keys = {"aruco.ransac_threshold_px", "aruco.stable_frames",
                      "aruco.stable_tolerance_px", "offplane_heights_mm", "grid"};
  k.run = RunAruco;
  k.render = RenderAruco;
  return k;
}

}  // namespace

ExperimentKind ArucoHomographyExperiment() {
  return ArucoKind(
      "aruco_homography",
      "four projected ArUco markers -> camera-projector homography; grid and off-plane error",
      [](YamlMap& m, Scenario& sc) -> std::any { return ParseArucoHomography(m, sc); });
}

ExperimentKind ArucoAmbientExperiment() {
  return ArucoKind("aruco_ambient",
                   "ArUco detection rate per ambient light level, randomized rig pose and albedo",
                   [](YamlMap& m, Scenario& sc) -> std::any { return ParseArucoAmbient(m, sc); });
}

ExperimentKind PlatformPoseExperiment() {
  return ArucoKind(
      "platform_pose_update",
      "the translational homography update after the projector yaws / pitches vs recalibration",
      [](YamlMap& m, Scenario& sc) -> std::any { return ParsePlatformPose(m, sc); });
}

}  // namespace procamsim
