#include "eval/tabletop_fingertips.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <Eigen/Geometry>

#include "core/util/random.h"
#include "eval/frame_cache.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/progress.h"
#include "eval/scenario_parse.h"
#include "eval/tabletop_common.h"
#include "eval/yaml_reader.h"
#include "sim/depth_sensor.h"
#include "sim/raytracer.h"
#include "sim/rgb_camera.h"

namespace procamsim {

namespace {

constexpr double kDeg = M_PI / 180;

HandModel PosedHand(const HandOptions& ho, double w) {
  return PoseHand(ho, HandJoints::Blend({{HandPose::kFlat, 1 - w}, {HandPose::kPinch, w}}));
}

Material Coloured(const Eigen::Vector3d& albedo, double ir) {
  Material m;
  m.albedo = albedo;
  m.ir_reflectivity = ir;
  return m;
}

}  // namespace

TabletopFingertipsRunner::TabletopFingertipsRunner(const Scenario& sc)
    : sc_(sc),
      t_(sc.Trials<TabletopFingertipsTrials>()),
      world_from_depth_(sc.depth_camera->WorldFromSensor()),
      world_from_colour_(sc.rgb_camera->WorldFromSensor()),
      table_top_z_(TableTopZ(sc.world, t_.table_object_id)) {
  ho_.scale = t_.hand_scale;
  const double dt = 1.0 / sc.depth_camera->sensor.fps;
  for (int i = 0; i < t_.trials; ++i) {
    Rng rng(StreamKey(sc.seed, uint64_t(i), "fingertip_trial"));
    TabletopFingertipsFrame f;
    f.index = i;
    f.timestamp_s = i * dt;
    f.pinch = rng.Uniform() < t_.pinch_fraction;
    f.weight = f.pinch ? 1.0 : t_.open_weight.Sample(rng);
    const double x = t_.x_m.Sample(rng), y = t_.y_m.Sample(rng), h = t_.tip_height_m.Sample(rng);
    const double yaw = t_.yaw_deg.Sample(rng), pitch = t_.pitch_deg.Sample(rng),
                 roll = t_.roll_deg.Sample(rng);
    f.x_m = x, f.y_m = y, f.tip_height_m = h, f.yaw_deg = yaw, f.pitch_deg = pitch,
    f.roll_deg = roll;
    const HandModel hm = PosedHand(ho_, f.weight);
    // Palm down with the fingers along world +y, then rolled about the
    // fingers (thumb side up), pitched fingertips down, yawed.
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw * kDeg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-pitch * kDeg, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(roll * kDeg, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
    const Eigen::Vector3d mid = 0.5 * (hm.landmarks_in_hand[4] + hm.landmarks_in_hand[8]);
    f.world_from_hand.linear() = R;
    f.world_from_hand.translation() = Eigen::Vector3d(x, y, table_top_z_ + h) - R * mid;
    // Never through the table: the lowest point of the hand (forearm
    // included) at least 2 mm above its top.
    double low = INFINITY;
    for (const auto& v : HandObject(kHandObjectId, ho_, hm, f.world_from_hand, {}).mesh.vertices)
      low = std::min(low, (f.world_from_hand * v.cast<double>()).z());
    if (low < table_top_z_ + 0.002)
      f.world_from_hand.translation().z() += table_top_z_ + 0.002 - low;
    f.thumb_centre_m = f.world_from_hand * FingertipCapCentre(hm, t_.thumb_cap);
    f.index_centre_m = f.world_from_hand * FingertipCapCentre(hm, t_.index_cap);
    frames_.push_back(f);
  }
}

Scene TabletopFingertipsRunner::HandScene(const TabletopFingertipsFrame& f) const {
  const HandModel hm = PosedHand(ho_, f.weight);
  Scene s;
  s.objects.push_back(
      HandObject(kHandObjectId, ho_, hm, f.world_from_hand, Coloured(t_.skin_albedo, 0.6)));
  s.objects.push_back(FingertipCapObject(kThumbCapId, ho_, hm, f.world_from_hand, t_.thumb_cap,
                                         Coloured(t_.thumb_albedo, 0.5)));
  s.objects.push_back(FingertipCapObject(kIndexCapId, ho_, hm, f.world_from_hand, t_.index_cap,
                                         Coloured(t_.index_albedo, 0.5)));
  return s;
}

Metrics TabletopFingertipsRunner::Run(ThreadPool& pool, bool progress) const {
  return RunFrames(int(frames_.size()), pool, progress, nullptr);
}

Metrics TabletopFingertipsRunner::RunFrames(int n, ThreadPool& pool, bool progress,
                                            const FrameSink& sink) const {
  const DepthSensor sensor(sc_.depth_camera->sensor);
  const RgbCamera camera(sc_.rgb_camera->options);
  const RayTracer statics(sc_.world);
  const DepthBackground dbg = sensor.Background(statics, world_from_depth_, pool);
  const RgbBackground cbg = camera.Background(statics, world_from_colour_, nullptr, pool);
  DepthWorkspace dws;
  RgbWorkspace cws;
  ColourDepthRig rig;
  rig.depth = sc_.depth_camera->sensor.intrinsics;
  rig.colour = sc_.rgb_camera->options.intrinsics;
  rig.colour_from_depth = world_from_colour_.inverse() * world_from_depth_;  // factory calibration
  const FingertipMarkerDetector detector(t_.detector);
  const double lux = AmbientLux(t_.ambient);
  const Rigid3 depth_from_world = world_from_depth_.inverse();

  int64_t caps = 0, visible = 0, found_visible = 0, reported = 0, false_found = 0;
  int64_t vis_cap[2] = {0, 0}, found_cap[2] = {0, 0};
  int64_t pinches = 0, pinch_hits = 0, opens = 0, open_ok = 0, both = 0;
  double dist_err = 0, open_gap = 0, pinch_gap = 0, depth_bias = 0;
  std::vector<double> errors;
  Progress bar(sc_.name, n, progress);
  // The frame cache (not when rendering for `render`): each frame's depth,
  // its object ids and the colour image, read or rendered and stored.
  const FrameCache* cache = sink ? nullptr : sc_.frame_cache.get();
  const CameraIntrinsics &dk = rig.depth, &ck = rig.colour;
  const std::vector<ImageShape> shapes = {{CV_16UC1, dk.height, dk.width},
                                          {CV_16UC1, dk.height, dk.width},
                                          {CV_8UC3, ck.height, ck.width}};
  const std::string cache_key = cache ? FramesKey(sc_, "depth, ids, colour") : "";
  DepthCapture stored_cap;
  for (int i = 0; i < n; ++i) {
    const TabletopFingertipsFrame& f = frames_[size_t(i)];
    const DepthCapture* capture = &stored_cap;
    RgbCapture colour;
    const auto stored = cache ? cache->Read(cache_key, i, shapes) : std::nullopt;
    if (stored) {
      stored_cap.frame.depth_mm = (*stored)[0];
      stored_cap.frame.intrinsics = dk;
      stored_cap.frame.timestamp_s = colour.timestamp_s = f.timestamp_s;
      stored_cap.gt_ids = (*stored)[1];
      colour.image = (*stored)[2];
    } else {
      const RayTracer moving(HandScene(f));
      capture = &sensor.CaptureOver(dbg, moving, StreamKey(sc_.seed, uint64_t(i), "depth_noise"),
                                    f.timestamp_s, pool, &dws);
      colour = camera.CaptureOver(cbg, moving, nullptr, f.timestamp_s, lux,
                                  StreamKey(sc_.seed, uint64_t(i), "colour_noise"), pool, &cws);
      if (cache)
        cache->Write(cache_key, i,
                     std::vector<cv::Mat>{capture->frame.depth_mm, capture->gt_ids, colour.image});
    }
    const DepthCapture& cap = *capture;
    const FingertipResult res = detector.Detect(colour.image, cap.frame, rig);
    int px[2] = {0, 0};
    for (const uint16_t id : cap.gt_ids) px[0] += id == kThumbCapId, px[1] += id == kIndexCapId;
    const FingertipMarker* got[2] = {&res.thumb, &res.index};
    const Eigen::Vector3d truth[2] = {depth_from_world * f.thumb_centre_m,
                                      depth_from_world * f.index_centre_m};
    for (int k = 0; k < 2; ++k) {
      ++caps;
      const bool seen = px[k] >= t_.min_visible_pixels;
      reported += got[k]->found;
      if (!seen) {
        false_found += got[k]->found;
        continue;
      }
      ++visible, ++vis_cap[k];
      if (!got[k]->found) continue;
      ++found_visible, ++found_cap[k];
      errors.push_back(1000 * (got[k]->centre_m - truth[k]).norm());
      depth_bias += 1000 * (got[k]->centre_m - truth[k]).z();
    }
    const double true_mm = 1000 * (truth[0] - truth[1]).norm();
    (f.pinch ? pinch_gap : open_gap) += true_mm;
    if (f.pinch) {
      ++pinches;
      pinch_hits += res.pinch;
    } else {
      ++opens;
      open_ok += !res.pinch;
    }
    if (res.thumb.found && res.index.found) {
      ++both;
      dist_err += std::abs(res.distance_mm - true_mm);
    }
    if (sink) sink(f, cap, colour, res);
    bar.Step();
  }
  if (sink) return {};
  auto need = [&](int64_t k, const char* metric, const char* why) {
    if (k <= 0)
      throw InputError(sc_.file, std::string("metric '") + metric + "' cannot be computed: " + why);
  };
  need(visible, "marker_found_rate",
       "no cap was visible to the depth camera; do the cameras see the hands' region?");
  need(found_visible, "fingertip_error_mm_mean", "no visible cap was found");
  need(pinches, "pinch_tpr", "no pinch trial (pinch_fraction 0 or too few trials)");
  need(opens, "pinch_tnr", "no open-hand trial (pinch_fraction 1 or too few trials)");
  Metrics m;
  m["marker_visible_fraction"] = double(visible) / double(caps);
  m["marker_found_rate"] = double(found_visible) / double(visible);
  if (vis_cap[0]) m["thumb_found_rate"] = double(found_cap[0]) / double(vis_cap[0]);
  if (vis_cap[1]) m["index_found_rate"] = double(found_cap[1]) / double(vis_cap[1]);
  m["false_marker_rate"] = reported ? double(false_found) / double(reported) : 0.0;
  double sum = 0;
  for (double e : errors) sum += e;
  m["fingertip_error_mm_mean"] = sum / double(errors.size());
  m["fingertip_error_mm_median"] = Quantile(errors, 0.5);
  m["fingertip_error_mm_p95"] = Quantile(errors, 0.95);
  m["fingertip_depth_bias_mm_mean"] = depth_bias / double(errors.size());
  m["pinch_tpr"] = double(pinch_hits) / double(pinches);
  m["pinch_tnr"] = double(open_ok) / double(opens);
  if (both) m["distance_error_mm_mean"] = dist_err / double(both);
  m["open_gap_mm_mean"] = open_gap / double(opens);
  m["pinch_gap_mm_mean"] = pinch_gap / double(pinches);
  return m;
}

int TabletopFingertipsRunner::Render(int max_frames, ThreadPool& pool, const OutputDir& out,
                                     bool progress) const {
  const int n = FrameCount(max_frames, frames_.size());
  RunFrames(n, pool, progress,
            [&](const TabletopFingertipsFrame& f, const DepthCapture& cap, const RgbCapture& colour,
                const FingertipResult& res) {
              const int i = f.index;
              WriteDepthFrame(out, i, sc_.depth_camera->sensor, world_from_depth_, cap,
                              f.timestamp_s, i);
              WriteSrgbPng(out.Path(FrameStem("color", i) + ".png"), colour.image);
              int px[2] = {0, 0};
              for (const uint16_t id : cap.gt_ids)
                px[0] += id == kThumbCapId, px[1] += id == kIndexCapId;
              auto marker = [&](const FingertipMarker& m, const Eigen::Vector3d& truth_world,
                                int visible_px) {
                nlohmann::json j = {
                    {"true_centre_world_m", {truth_world.x(), truth_world.y(), truth_world.z()}},
                    {"visible_depth_px", visible_px},
                    {"found", m.found},
                    {"area_px", m.area_px}};
                if (m.found) {
                  const Eigen::Vector3d w = world_from_depth_ * m.centre_m;
                  j["centre_world_m"] = {w.x(), w.y(), w.z()};
                }
                if (m.area_px > 0) j["centroid_colour_px"] = {m.centroid_px.x(), m.centroid_px.y()};
                return j;
              };
              WriteJson(out.Path(FrameStem("truth", i) + ".json"),
                        {{"frame", i},
                         {"timestamp_s", f.timestamp_s},
                         {"pinch", f.pinch},
                         {"pinch_weight", f.weight},
                         {"hand",
                          {{"tips_midpoint_m", {f.x_m, f.y_m}},
                           {"tip_height_m", f.tip_height_m},
                           {"yaw_deg", f.yaw_deg},
                           {"pitch_deg", f.pitch_deg},
                           {"roll_deg", f.roll_deg}}},
                         {"detected_pinch", res.pinch},
                         // Measured only when both caps are found.
                         {"detected_distance_mm", res.thumb.found && res.index.found
                                                      ? nlohmann::json(res.distance_mm)
                                                      : nlohmann::json(nullptr)},
                         {"thumb", marker(res.thumb, f.thumb_centre_m, px[0])},
                         {"index", marker(res.index, f.index_centre_m, px[1])}});
            });
  return n;
}

namespace {

HsvRange ParseHsv(YamlMap& m, const std::string& key, const HsvRange& fallback) {
  if (!m.Has(key)) return fallback;
  const std::vector<double> v = m.Doubles(key, 6);
  HsvRange r;
  if (v.size() == 6) r = {{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
  if (v.size() != 6 || !r.Validate().empty())
    throw m.Error(key,
                  "expected [h_lo, s_lo, v_lo, h_hi, s_hi, v_hi], lo <= hi, hue in 0..180, "
                  "saturation and value in 0..255");
  return r;
}

TabletopFingertipsTrials ParseTabletopFingertips(YamlMap& m, Scenario& sc) {
  TabletopFingertipsTrials t;
  t.table_object_id = ParseSurfaceId(m, sc.world, "table_object_id");
  t.trials = int(m.IntIn("trials", t.trials, 1, 100000));
  t.pinch_fraction = m.DoubleIn("pinch_fraction", t.pinch_fraction, 0, 1);
  t.open_weight = ParseDistribution(m, "open_weight", t.open_weight, 0, 1);
  if (auto h = m.OptionalMap("hand")) {
    t.x_m = ParseDistribution(*h, "x_m", t.x_m, -kMaxWorldM, kMaxWorldM);
    t.y_m = ParseDistribution(*h, "y_m", t.y_m, -kMaxWorldM, kMaxWorldM);
    t.tip_height_m = ParseDistribution(*h, "tip_height_m", t.tip_height_m, 0.005, 2);
    t.yaw_deg = ParseDistribution(*h, "yaw_deg", t.yaw_deg, -180, 180);
    t.pitch_deg = ParseDistribution(*h, "pitch_deg", t.pitch_deg, -60, 80);
    t.roll_deg = ParseDistribution(*h, "roll_deg", t.roll_deg, -90, 90);
    t.hand_scale = h->DoubleIn("scale", t.hand_scale, 0.5, 1.5);
    t.skin_albedo = ParseAlbedo(*h, "skin_albedo", t.skin_albedo);
    h->ReportUnused();
  }
  if (auto c = m.OptionalMap("caps")) {
    t.thumb_albedo = ParseAlbedo(*c, "thumb_albedo", t.thumb_albedo);
    t.index_albedo = ParseAlbedo(*c, "index_albedo", t.index_albedo);
    const double thick = c->DoubleIn("thickness_mm", 1000 * t.thumb_cap.thickness_m, 0.2, 10);
    const double from = c->DoubleIn("from_fraction", t.thumb_cap.from_fraction, 0, 1, false, true);
    for (FingertipCap* cap : {&t.thumb_cap, &t.index_cap})
      cap->thickness_m = thick / 1000, cap->from_fraction = from;
    c->ReportUnused();
  }
  if (auto d = m.OptionalMap("detector")) {
    FingertipMarkerOptions& o = t.detector;
    o.thumb = ParseHsv(*d, "thumb_hsv", o.thumb);
    o.index = ParseHsv(*d, "index_hsv", o.index);
    o.open_iterations = int(d->IntIn("open_iterations", o.open_iterations, 0, 20));
    o.min_area_px = int(d->IntIn("min_area_px", o.min_area_px, 1, 10000000));
    o.min_depth_px = int(d->IntIn("min_depth_px", o.min_depth_px, 1, 10000000));
    o.centre = d->Choice("centre", "mean", {"mean", "median"}) == "median" ? MarkerCentre::kMedian
                                                                           : MarkerCentre::kMean;
    o.pinch_threshold_mm = d->DoubleIn("pinch_threshold_mm", o.pinch_threshold_mm, 0, 1000, true);
    Finish(*d, o.Validate());
  }
  t.min_visible_pixels = int(m.IntIn("min_visible_pixels", t.min_visible_pixels, 1, 10000000));
  t.ambient = ParseAmbient(m, "ambient", t.ambient);
  // The table level; both cameras above it, the hands between it and them.
  CheckTable(m, sc.world, t.table_object_id);
  const double top = TableTopZ(sc.world, t.table_object_id);
  const double cam_z = std::min(sc.depth_camera->position_m.z(), sc.rgb_camera->position_m.z());
  const double min_range = sc.depth_camera->sensor.min_range_m;
  if (!(cam_z > top + min_range))
    throw InputError(
        m.WhereMap(),
        "the depth and RGB cameras must be more than the depth camera's min_range_m (" +
            NumText(min_range) + " m) above the table's top (z " + NumText(top) +
            " m); the lower is at z " + NumText(cam_z) + " m");
  {
    const Distribution& d = t.tip_height_m;
    const double highest = d.kind == Distribution::kUniform ? d.b : d.a;  // a normal's: its mean
    if (!(top + highest < cam_z - min_range))
      throw m.Error(m.Has("hand") ? "hand" : "trials",
                    "hand.tip_height_m reaches " + NumText(highest) +
                        " m above the table: the fingertips must stay more than min_range_m (" +
                        NumText(min_range) + " m) below the cameras, " + NumText(cam_z - top) +
                        " m above the table");
  }
  // ~100 bytes a depth pixel, ~400 an RGB pixel (measured: a 3000x3000
  // colour camera peaked at 3.13 GB; a background of 4 samples, a capture).
  CheckImageBudget(m, sc, "tabletop_fingertips", 100, 400, 0);
  m.ReportUnused();
  return t;
}

}  // namespace

ExperimentKind TabletopFingertipsExperiment() {
  ExperimentKind k = TabletopExperimentKind<TabletopFingertipsRunner>(
      "tabletop_fingertips",
      "seed 001's ARBlocks fingertips: coloured thumb and index caps found by HSV segmentation, "
      "their 3D centres from registered depth, pinch by distance, scored against the truth",
      {"depth_camera", "rgb_camera"}, ParseTabletopFingertips);
  k.algorithm_keys = {"detector", "min_visible_pixels"};
  return k;
}

}  // namespace procamsim
