#include "eval/tabletop_heightmap.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "core/calib/reference_plane.h"
#include "core/util/random.h"
#include "eval/frame_cache.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/progress.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "sim/texture.h"

namespace procamsim {

namespace {

// Marker object of the world (validated at parse time).
const SceneObject& MarkerObject(const Scenario& sc, int id) {
  for (const SceneObject& o : sc.world.objects)
    if (o.id == id) return o;
  throw std::logic_error("tabletop_heightmap: no marker object");
}

// |errors| to 0.01 mm, for quantiles without keeping every cell's error.
class ErrorHistogram {
 public:
  void Add(double abs_mm) {
    const size_t b = std::min(kBins - 1, size_t(std::max(0.0, abs_mm) * 100));
    ++bins_[b], ++n_;
  }
  int64_t n() const { return n_; }
  double Quantile(double q) const {
    const int64_t want = int64_t(std::ceil(q * double(n_)));
    int64_t seen = 0;
    for (size_t b = 0; b < kBins; ++b)
      if ((seen += bins_[b]) >= want) return (double(b) + 0.5) / 100;
    return double(kBins) / 100;
  }

 private:
  static constexpr size_t kBins = 100001;  // 0 .. 1000 mm, and over
  std::vector<int64_t> bins_ = std::vector<int64_t>(kBins, 0);
  int64_t n_ = 0;
};

constexpr double kOutlierMm = 50;

struct Sum {
  double s = 0;
  int64_t n = 0;
  void Add(double v) { s += v, ++n; }
  double Mean() const { return s / double(n); }
};

struct Totals {
  int64_t scenes = 0, registered = 0, frames = 0, missing_cells = 0;
  int64_t outliers = 0;  // scored cells more than kOutlierMm off
  int64_t hand_inpainted = 0;  // hand cells with no depth of their own
  Sum reg_err, size_err, cells, ground, ground_signed, objects, inpainted, inpaint_fraction,
      missing_fraction, hand;
  std::vector<Sum> ground_at;
  ErrorHistogram hist;
};

}  // namespace

TabletopHeightmapRunner::TabletopHeightmapRunner(const Scenario& sc)
    : sc_(sc),
      t_(sc.Trials<TabletopHeightmapTrials>()),
      sensor_(sc.depth_camera->sensor),
      depth_from_colour_(sc.depth_camera->WorldFromSensor().inverse() *
                         sc.rgb_camera->WorldFromSensor()),
      table_top_z_(TableTopZ(sc.world, t_.table_object_id)) {
  const SceneObject& m = MarkerObject(sc, t_.marker_object_id);
  marker_z_ = m.world_from_object.translation().z();
  marker_size_m_ = m.size_m.head<2>();
  const double w = 0.5 * m.size_m.x(), h = 0.5 * m.size_m.y();
  // The texture's top-left is at the plane's (-x, +y) corner (sim/scene.h).
  corners_ = {m.world_from_object * Eigen::Vector3d(-w, h, 0),
              m.world_from_object * Eigen::Vector3d(w, h, 0),
              m.world_from_object * Eigen::Vector3d(w, -h, 0),
              m.world_from_object * Eigen::Vector3d(-w, -h, 0)};
  reference_ = SrgbFromLinearTexture(*m.material.texture);

  TabletopLayoutOptions lo = t_.layout;
  lo.table_top_z_m = table_top_z_;
  const int scenes = int(t_.camera_heights_m.size()) * t_.scenes_per_height;
  const double dt = 1.0 / sc.depth_camera->sensor.fps;
  int index = 0;
  for (TableFrameItems& f :
       TableLayoutFrames(sc.seed, scenes, t_.frames_per_scene, lo, t_.changes)) {
    Rng hand_rng(StreamKey(sc.seed, uint64_t(index), "table_hand"));
    std::optional<TableHand> hand = HandOverTable(hand_rng, t_.hands, lo, f.items);
    // A hand is never still: a frame with one, or after one, is a new arrangement.
    const bool changed = f.changed || hand || (!frames_.empty() && frames_.back().hand);
    frames_.push_back({index, f.scene, f.frame_in_scene, f.scene / t_.scenes_per_height, changed,
                       std::move(f.items), std::move(hand), index * dt});
    ++index;
  }
}

Rigid3 TabletopHeightmapRunner::WorldFromDepth(int height) const {
  const DepthCameraSpec& cam = *sc_.depth_camera;
  const Eigen::Vector3d view = (cam.position_m - cam.look_at_m).normalized();
  return WorldFromCameraLookAt(cam.look_at_m + t_.camera_heights_m[size_t(height)] * view,
                               cam.look_at_m, cam.up_m);
}

Rigid3 TabletopHeightmapRunner::WorldFromColour(int height) const {
  return WorldFromDepth(height) * depth_from_colour_;
}

Scene TabletopHeightmapRunner::SceneAt(const TabletopHeightmapFrame& f) const {
  Scene scene = sc_.world;
  for (const TableItem& it : f.items)
    scene.objects.push_back(it.ToObject(table_top_z_, t_.layout.ir_reflectivity));
  if (f.hand) scene.objects.push_back(f.hand->Object(t_.hands));
  return scene;
}

ColourDepthRig TabletopHeightmapRunner::AppRig(int scene) const {
  ColourDepthRig rig;
  rig.depth = sc_.depth_camera->sensor.intrinsics;
  rig.colour = sc_.rgb_camera->options.intrinsics;
  Rng rng(StreamKey(sc_.seed, uint64_t(scene), "colour_calibration_error"));
  const auto& e = t_.colour_calibration_error;
  rig.colour_from_depth =
      RandomRigidError(rng, e.rotation_deg, e.translation_mm) * depth_from_colour_.inverse();
  return rig;
}

Metrics TabletopHeightmapRunner::Run(ThreadPool& pool, bool progress) const {
  return RunFrames(int(frames_.size()), pool, progress, nullptr);
}

Metrics TabletopHeightmapRunner::RunFrames(int n, ThreadPool& pool, bool progress,
                                           const FrameSink& sink) const {
  Totals tot;
  tot.ground_at.resize(t_.camera_heights_m.size());
  const CameraIntrinsics& dk = sc_.depth_camera->sensor.intrinsics;
  const MarkerRegistrar registrar(reference_, t_.registration);
  const RgbCamera colour_camera(sc_.rgb_camera->options);
  const double lux = AmbientLux(t_.ambient);
  std::unique_ptr<RayTracer> tracer;
  DepthBackground background;
  DepthCapture cap;
  MarkerRegistration reg;
  std::unique_ptr<HeightMapper> mapper;
  HeightMap map;
  const Eigen::Vector3d truth_corners[4] = {{0, 0, 0},
                                            {marker_size_m_.x(), 0, 0},
                                            {marker_size_m_.x(), -marker_size_m_.y(), 0},
                                            {0, -marker_size_m_.y(), 0}};
  // The frame cache (not when rendering for `render`): each frame's depth,
  // its truth (object ids, planar z) and, on a scene's first frame, the
  // colour image, read or rendered and stored.
  const FrameCache* cache = sink ? nullptr : sc_.frame_cache.get();
  const CameraIntrinsics& ck = sc_.rgb_camera->options.intrinsics;
  const std::string cache_key = cache ? FramesKey(sc_, "depth, ids, planar z, colour") : "";
  Progress bar(sc_.name, n, progress);
  for (int i = 0; i < n; ++i) {
    const TabletopHeightmapFrame& f = frames_[size_t(i)];
    const Rigid3 world_from_depth = WorldFromDepth(f.height);
    std::vector<ImageShape> shapes = {{CV_16UC1, dk.height, dk.width},
                                      {CV_16UC1, dk.height, dk.width},
                                      {CV_32FC1, dk.height, dk.width}};
    if (f.frame_in_scene == 0) shapes.push_back({CV_8UC3, ck.height, ck.width});
    const auto stored = cache ? cache->Read(cache_key, i, shapes) : std::nullopt;
    RgbCapture colour;
    if (stored) {
      cap.frame.depth_mm = (*stored)[0];
      cap.frame.intrinsics = dk;
      cap.frame.timestamp_s = f.timestamp_s;
      cap.gt_ids = (*stored)[1];
      cap.gt_planar_z_m = (*stored)[2];
      if (f.frame_in_scene == 0) colour.image = (*stored)[3], colour.timestamp_s = f.timestamp_s;
      if (f.changed) tracer.reset();  // a later rendered frame of this arrangement builds its own
    } else {
      if (f.changed || !tracer) {
        tracer = std::make_unique<RayTracer>(SceneAt(f));
        background = sensor_.Background(*tracer, world_from_depth, pool);
      }
      sensor_.Synthesize(background.hits, background.returns,
                         StreamKey(sc_.seed, uint64_t(f.index), "depth_noise"), f.timestamp_s, pool,
                         PixelRect(), &cap);
      if (f.frame_in_scene == 0)
        colour = colour_camera.Capture(*tracer, WorldFromColour(f.height), nullptr, f.timestamp_s,
                                       lux, StreamKey(sc_.seed, uint64_t(f.index), "colour_noise"),
                                       pool, false);
      if (cache) {
        std::vector<cv::Mat> images = {cap.frame.depth_mm, cap.gt_ids, cap.gt_planar_z_m};
        if (f.frame_in_scene == 0) images.push_back(colour.image);
        cache->Write(cache_key, i, images);
      }
    }
    if (f.frame_in_scene == 0) {  // the initialization phase: register the marker
      reg = registrar.Register(colour.image, cap.frame, AppRig(f.scene));
      ++tot.scenes;
      mapper.reset();
      if (reg.found) {
        ++tot.registered;
        double e = 0;
        for (int k = 0; k < 4; ++k)
          e += 250 * (reg.marker_from_depth * world_from_depth.inverse() * corners_[size_t(k)] -
                      truth_corners[k])
                         .norm();
        tot.reg_err.Add(e);
        for (int k = 0; k < 2; ++k)
          tot.size_err.Add(1000 * std::abs(reg.size_m[k] - marker_size_m_[k]));
        mapper = std::make_unique<HeightMapper>(dk, reg.marker_from_depth, t_.heightmap);
      }
    }
    if (!mapper) {
      if (sink) sink(f, cap, f.frame_in_scene == 0 ? &colour : nullptr, reg, nullptr);
      bar.Step();
      continue;
    }
    mapper->Compute(cap.frame, &map);
    ++tot.frames;
    tot.inpaint_fraction.Add(map.inpainted_fraction);
    tot.missing_fraction.Add(map.missing_fraction);
    std::map<int, size_t> item_of;
    for (size_t k = 0; k < f.items.size(); ++k) item_of[f.items[k].id] = k;
    std::vector<std::vector<float>> tops(f.items.size());
    for (int r = 0; r < map.height_mm.rows; ++r)
      for (int c = 0; c < map.height_mm.cols; ++c) {
        const int s = map.source(r, c), u = s % dk.width, v = s / dk.width;
        const int id = cap.gt_ids(v, u);
        const bool ground = id == t_.table_object_id || id == t_.marker_object_id;
        const bool hand = id == kHandObjectId;
        const auto it = item_of.find(id);
        if (!ground && !hand && it == item_of.end()) continue;
        const Eigen::Vector3d q =
            world_from_depth * BackProject(dk, u, v, double(cap.gt_planar_z_m(v, u)));
        const double truth = 1000 * (q.z() - marker_z_);
        const float est = map.height_mm(r, c);
        if (!(est == est)) {
          ++tot.missing_cells;
          continue;
        }
        const double err = double(est) - truth;
        tot.cells.Add(std::abs(err));
        tot.hist.Add(std::abs(err));
        tot.outliers += std::abs(err) > kOutlierMm;
        if (map.inpainted(r, c)) tot.inpainted.Add(std::abs(err));
        if (ground) {
          tot.ground.Add(std::abs(err));
          tot.ground_signed.Add(err);
          tot.ground_at[size_t(f.height)].Add(std::abs(err));
        } else if (hand) {
          tot.hand.Add(std::abs(err));
          tot.hand_inpainted += map.inpainted(r, c) != 0;
        } else {
          const TableItem& item = f.items[it->second];
          const double top = 1000 * (table_top_z_ + item.size_m.z() - marker_z_);
          if (truth > top - 2) tops[it->second].push_back(est);
        }
      }
    for (size_t k = 0; k < f.items.size(); ++k) {
      std::vector<float>& h = tops[k];
      if (int(h.size()) < t_.min_top_cells) continue;
      std::nth_element(h.begin(), h.begin() + h.size() / 2, h.end());
      const double top = 1000 * (table_top_z_ + f.items[k].size_m.z() - marker_z_);
      tot.objects.Add(std::abs(double(h[h.size() / 2]) - top));
    }
    if (sink) sink(f, cap, f.frame_in_scene == 0 ? &colour : nullptr, reg, &map);
    bar.Step();
  }

  if (sink) return {};
  auto need = [&](int64_t k, const char* metric, const char* why) {
    if (k <= 0)
      throw InputError(sc_.file, std::string("metric '") + metric + "' cannot be computed: " + why);
  };
  need(tot.registered, "marker_registration_error_mm",
       "the marker was registered in no scene; do the depth and colour cameras see it, "
       "within the depth camera's range (min_range_m, max_range_m)?");
  need(tot.cells.n, "heightmap_error_mm_mean",
       "no height-map cell saw the table, the marker or an object");
  need(tot.ground.n, "ground_error_mm_mean", "no height-map cell saw the table or the marker");
  Metrics m;
  m["marker_registration_rate"] = double(tot.registered) / double(tot.scenes);
  m["marker_registration_error_mm"] = tot.reg_err.Mean();
  m["marker_size_error_mm_mean"] = tot.size_err.Mean();
  m["heightmap_error_mm_mean"] = tot.cells.Mean();
  m["heightmap_error_mm_p95"] = tot.hist.Quantile(0.95);
  m["heightmap_valid_fraction"] = double(tot.cells.n) / double(tot.cells.n + tot.missing_cells);
  m["ground_error_mm_mean"] = tot.ground.Mean();
  m["ground_bias_mm_mean"] = tot.ground_signed.Mean();
  double worst = 0;
  for (size_t h = 0; h < tot.ground_at.size(); ++h) {
    if (!tot.ground_at[h].n)
      throw InputError(sc_.file, "metric 'ground_error_mm_mean_at_" +
                                     LengthTag(t_.camera_heights_m[h]) +
                                     "' cannot be computed: no table was registered (or no ground "
                                     "seen) at camera height " +
                                     NumText(t_.camera_heights_m[h]) + " m");
    const double e = tot.ground_at[h].Mean();
    m["ground_error_mm_mean_at_" + LengthTag(t_.camera_heights_m[h])] = e;
    worst = std::max(worst, e);
  }
  m["worst_ground_error_mm_mean"] = worst;
  if (tot.objects.n) m["object_height_error_mm_mean"] = tot.objects.Mean();
  m["objects_scored"] = double(tot.objects.n);
  m["inpainted_fraction"] = tot.inpaint_fraction.Mean();
  m["missing_depth_fraction"] = tot.missing_fraction.Mean();
  m["heightmap_outlier_fraction"] = double(tot.outliers) / double(tot.cells.n);
  if (tot.inpainted.n) m["inpainted_error_mm_mean"] = tot.inpainted.Mean();
  if (t_.hands.chance > 0) {
    need(tot.hand.n, "hand_heightmap_error_mm_mean",
         "no height-map cell saw a hand (hands.chance, hands.height_m, the depth camera's "
         "min_range_m?)");
    m["hand_heightmap_error_mm_mean"] = tot.hand.Mean();
    m["hand_cells_fraction"] = double(tot.hand.n) / double(tot.cells.n);
    m["hand_inpainted_fraction"] = double(tot.hand_inpainted) / double(tot.hand.n);
  }
  return m;
}

int TabletopHeightmapRunner::Render(int max_frames, ThreadPool& pool, const OutputDir& out,
                                    bool progress) const {
  const int n = FrameCount(max_frames, frames_.size());
  RunFrames(n, pool, progress,
            [&](const TabletopHeightmapFrame& f, const DepthCapture& cap, const RgbCapture* colour,
                const MarkerRegistration& reg, const HeightMap* map) {
              const int i = f.index;
              const Rigid3 world_from_depth = WorldFromDepth(f.height);
              WriteDepthFrame(out, i, sc_.depth_camera->sensor, world_from_depth, cap,
                              f.timestamp_s, f.index);
              if (colour) WriteSrgbPng(out.Path(FrameStem("color", i) + ".png"), colour->image);
              if (map) {
                WriteImage(out.Path(FrameStem("heightmap", i) + ".exr"), map->height_mm);
                // 0..255 over 0..255 mm above the marker (below: 0; none: 0).
                cv::Mat1b vis;
                cv::Mat1f h = map->height_mm.clone();
                cv::patchNaNs(h, 0);
                h.convertTo(vis, CV_8U);
                WriteImage(out.Path(FrameStem("heightmap", i) + ".png"), vis);
              }
              nlohmann::json objects = nlohmann::json::array();
              for (const TableItem& it : f.items)
                objects.push_back({{"id", it.id},
                                   {"shape", it.ShapeName()},
                                   {"footprint_centre_m", {it.xy.x(), it.xy.y(), table_top_z_}},
                                   {"yaw_deg", it.yaw_rad * 180 / M_PI},
                                   {"size_m", {it.size_m.x(), it.size_m.y(), it.size_m.z()}}});
              nlohmann::json marker = {{"registered", reg.found}};
              if (!reg.found) marker["why"] = reg.why;
              nlohmann::json truth_c = nlohmann::json::array(), est_c = nlohmann::json::array();
              for (int k = 0; k < 4; ++k) {
                const Eigen::Vector3d& c = corners_[size_t(k)];
                truth_c.push_back({c.x(), c.y(), c.z()});
                if (reg.found) {
                  const Eigen::Vector3d e = world_from_depth * reg.corners_depth_m[size_t(k)];
                  est_c.push_back({e.x(), e.y(), e.z()});
                }
              }
              marker["corners_world_m"] = truth_c;
              if (reg.found) {
                marker["registered_corners_world_m"] = est_c;
                marker["registered_size_m"] = {reg.size_m.x(), reg.size_m.y()};
                marker["inliers"] = reg.inliers;
              }
              WriteJson(out.Path(FrameStem("truth", i) + ".json"),
                        {{"frame", f.index},
                         {"scene", f.scene},
                         {"frame_in_scene", f.frame_in_scene},
                         {"camera_height_m", t_.camera_heights_m[size_t(f.height)]},
                         {"timestamp_s", f.timestamp_s},
                         {"objects", objects},
                         {"hand", HandTruth(f.hand)},
                         {"marker", marker},
                         {"heightmap_marker_frame",
                          "origin at the marker's top-left corner, x along its top edge, z up, "
                          "y = z x x; heights in mm"}});
            });
  return n;
}

namespace {

TabletopHeightmapTrials ParseTabletopHeightmap(YamlMap& m, Scenario& sc) {
  TabletopHeightmapTrials t;
  t.table_object_id = ParseSurfaceId(m, sc.world, "table_object_id");
  t.marker_object_id = ParseSurfaceId(m, sc.world, "marker_object_id");
  if (t.marker_object_id == t.table_object_id)
    throw m.Error("marker_object_id", "the marker must be an object of its own, not the table");
  t.camera_heights_m = m.Doubles("camera_heights_m");
  if (t.camera_heights_m.empty() || t.camera_heights_m.size() > 64)
    throw m.Error("camera_heights_m", "expected 1 to 64 distances in metres");
  for (double h : t.camera_heights_m)
    if (!(h > 0.1 && h <= 20))
      throw m.Error("camera_heights_m", "heights must be distances in (0.1, 20] metres");
  CheckDistinctTags(m, "camera_heights_m", t.camera_heights_m, "m");
  t.scenes_per_height = int(m.IntIn("scenes_per_height", t.scenes_per_height, 1, 10000));
  t.frames_per_scene = int(m.IntIn("frames_per_scene", t.frames_per_scene, 1, 1000));
  if (int64_t(t.camera_heights_m.size()) * t.scenes_per_height * t.frames_per_scene > 100000)
    throw InputError(m.WhereMap(),
                     "more than 100000 frames in trials (heights x scenes_per_height x "
                     "frames_per_scene)");
  ParseTableLayout(m, sc, &t.layout);
  ParseTableChanges(m, &t.changes);
  ParseTableHands(m, &t.hands);
  if (auto r = m.OptionalMap("registration")) {
    MarkerRegistrationOptions& o = t.registration;
    o.max_features = int(r->IntIn("max_features", o.max_features, 8, 100000));
    o.ratio = r->DoubleIn("ratio", o.ratio, 0, 1, true, true);
    o.ransac_threshold_px = r->DoubleIn("ransac_threshold_px", o.ransac_threshold_px, 0, 100, true);
    o.min_inliers = int(r->IntIn("min_inliers", o.min_inliers, 4, 100000));
    o.corner_depth = r->Choice("corner_depth", "pixel", {"pixel", "plane"}) == "plane"
                         ? CornerDepth::kPlane
                         : CornerDepth::kPixel;
    o.corner_window_px = int(r->IntIn("corner_window_px", o.corner_window_px, 0, 50));
    o.plane_inlier_mm = r->DoubleIn("plane_inlier_mm", o.plane_inlier_mm, 0, 1000, true);
    Finish(*r, o.Validate());
  }
  if (auto h = m.OptionalMap("heightmap")) {
    HeightMapOptions& o = t.heightmap;
    o.width = int(h->IntIn("width", o.width, 2, 4096));
    o.height = int(h->IntIn("height", o.height, 2, 4096));
    o.inpaint = h->Bool("inpaint", o.inpaint);
    o.inpaint_radius_px = h->DoubleIn("inpaint_radius_px", o.inpaint_radius_px, 0, 100, true);
    Finish(*h, o.Validate());
    const CameraIntrinsics& dk = sc.depth_camera->sensor.intrinsics;
    if (o.width > dk.width || o.height > dk.height)
      throw h->Error(o.width > dk.width ? "width" : "height",
                     "the map cannot have more cells than the depth image (" +
                         std::to_string(dk.width) + " x " + std::to_string(dk.height) + ")");
  }
  if (auto e = m.OptionalMap("colour_calibration_error")) {
    auto& c = t.colour_calibration_error;
    c.rotation_deg = e->DoubleIn("rotation_deg", c.rotation_deg, 0, 30);
    c.translation_mm = e->DoubleIn("translation_mm", c.translation_mm, 0, 1000);
    e->ReportUnused();
  }
  t.min_top_cells = int(m.IntIn("min_top_cells", t.min_top_cells, 1, 1000000));
  t.ambient = ParseAmbient(m, "ambient", t.ambient);
  CheckTableAndLayout(m, sc.world, t.table_object_id, t.layout, t.frames_per_scene);

  // The marker: a flat, level, textured plane lying on the table's top (at
  // most 5 mm above it), clear of the objects' region.
  const SceneObject* marker = nullptr;
  for (const SceneObject& o : sc.world.objects)
    if (o.id == t.marker_object_id) marker = &o;
  const Eigen::Vector3d up = marker->world_from_object.linear() * Eigen::Vector3d::UnitZ();
  if (marker->type != ShapeType::kPlane || !marker->material.texture ||
      marker->bow_m != Eigen::Vector2d::Zero() || up.z() < 1 - 1e-9)
    throw m.Error("marker_object_id",
                  "the marker must be a flat plane with a texture (the marker's image), level "
                  "(turned about z at most)");
  const double top = TableTopZ(sc.world, t.table_object_id);
  {
    const DepthCameraSpec& cam = *sc.depth_camera;
    const Eigen::Vector3d view = (cam.position_m - cam.look_at_m).normalized();
    double lowest = INFINITY;
    for (double h : t.camera_heights_m) lowest = std::min(lowest, cam.look_at_m.z() + h * view.z());
    // (a camera at or below the table top is refused below, with its own message)
    if (lowest > top) CheckUnderCamera(m, t.layout, t.hands, lowest - top, cam.sensor.min_range_m);
  }
  const double lift = marker->world_from_object.translation().z() - top;
  if (!(lift >= 5e-5 && lift <= 0.005))
    throw m.Error("marker_object_id",
                  "the marker must lie on the table's top: 0.05 to 5 mm above it (a surface "
                  "coinciding with the table's is not seen; it is " +
                      NumText(1000 * lift) + " mm above)");
  // Every camera height: the rig above the table's top, the look-at point
  // within the depth camera's range.
  {
    const DepthCameraSpec& cam = *sc.depth_camera;
    const Eigen::Vector3d view = (cam.position_m - cam.look_at_m).normalized();
    const DepthSensorOptions& so = cam.sensor;
    for (double h : t.camera_heights_m) {
      const Eigen::Vector3d p = cam.look_at_m + h * view;
      if (!(p.z() > top + 0.05))
        throw m.Error("camera_heights_m",
                      "at " + NumText(h) +
                          " m from rig.depth_camera.look_at_m the camera is at z " +
                          NumText(p.z()) + " m, not above the table's top (z " + NumText(top) +
                          " m); heights are distances along the camera's viewing line");
      if (!(h >= so.min_range_m && h <= so.max_range_m))
        throw m.Error("camera_heights_m", NumText(h) + " m is outside the depth camera's range [" +
                                              NumText(so.min_range_m) + ", " +
                                              NumText(so.max_range_m) + "] m");
    }
  }
  if (t.registration.min_inliers > t.registration.max_features)
    throw m.Error("registration", "min_inliers (" + std::to_string(t.registration.min_inliers) +
                                      ") cannot exceed max_features (" +
                                      std::to_string(t.registration.max_features) + ")");
  {
    const SceneObject* table = nullptr;
    for (const SceneObject& o : sc.world.objects)
      if (o.id == t.table_object_id) table = &o;
    Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d c =
          marker->world_from_object * Eigen::Vector3d((k & 1 ? 0.5 : -0.5) * marker->size_m.x(),
                                                      (k & 2 ? 0.5 : -0.5) * marker->size_m.y(), 0);
      const Eigen::Vector3d tc = table->world_from_object.inverse() * c;
      if (std::abs(tc.x()) > 0.5 * table->size_m.x() + 1e-9 ||
          std::abs(tc.y()) > 0.5 * table->size_m.y() + 1e-9)
        throw m.Error("marker_object_id", "the marker must lie within the table's top");
      lo = lo.cwiseMin(c.head<2>()), hi = hi.cwiseMax(c.head<2>());
    }
    const TabletopLayoutOptions& l = t.layout;
    const double g = l.min_gap_m;
    if (l.max_objects > 0 && lo.x() - g < l.region_max_m.x() && l.region_min_m.x() < hi.x() + g &&
        lo.y() - g < l.region_max_m.y() && l.region_min_m.y() < hi.y() + g)
      throw InputError(LayoutRegionWhere(m),
                       "layout.region_m overlaps the marker (object " +
                           std::to_string(t.marker_object_id) +
                           "): objects would stand on it; keep the region min_gap_m clear of it");
  }
  // ~100 bytes a depth pixel (background, capture, registration), ~400 an
  // RGB pixel (measured: a 3000x3000 colour camera peaked at 3.26 GB; the
  // capture's samples and its SIFT pyramid).
  CheckImageBudget(m, sc, "tabletop_heightmap", 100, 400, 0);
  m.ReportUnused();
  return t;
}

}  // namespace

ExperimentKind TabletopHeightmapExperiment() {
  ExperimentKind k = TabletopExperimentKind<TabletopHeightmapRunner>(
      "tabletop_heightmap",
      "seed 001's environment mapping: image-marker registration (colour + depth), inpainted "
      "160x120 height map above the marker's plane, scored against the truth",
      {"depth_camera", "rgb_camera"}, ParseTabletopHeightmap);
  k.algorithm_keys = {"registration", "heightmap", "colour_calibration_error", "min_top_cells"};
  return k;
}

}  // namespace procamsim
