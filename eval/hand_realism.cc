#include "eval/hand_realism.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <sstream>

#include <Eigen/Geometry>

#include "core/util/random.h"
#include "eval/external_detector.h"
#include "eval/external_landmarks.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/progress.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "sim/raytracer.h"
#include "sim/rgb_camera.h"

namespace procamsim {

namespace {

constexpr int kHandId = 9000;

const char* PoseName(HandPose p) {
  switch (p) {
    case HandPose::kFlat: return "flat";
    case HandPose::kPoint: return "point";
    case HandPose::kPinch: return "pinch";
    case HandPose::kFist: return "fist";
  }
  return "?";
}

struct Condition {
  HandPose pose;
  std::string view;
  double yaw_deg, distance_m;
  int skin;
  std::string ambient;
  std::string Key() const {
    char b[160];
    std::snprintf(b, sizeof b, "%s,%s,%g,%g,%d,%s", PoseName(pose), view.c_str(), yaw_deg,
                  distance_m, skin, ambient.c_str());
    return b;
  }
};

struct Tally {
  int frames = 0, found = 0, right_side = 0;
  double lm = 0, index_tip = 0, thumb_tip = 0;  // sums over found frames
  void Add(const Tally& o) {
    frames += o.frames, found += o.found, right_side += o.right_side;
    lm += o.lm, index_tip += o.index_tip, thumb_tip += o.thumb_tip;
  }
};

std::vector<Condition> Conditions(const HandRealismTrials& t) {
  std::vector<Condition> conditions;
  for (HandPose pose : t.poses)
    for (const auto& view : t.views)
      for (double yaw : t.yaw_deg)
        for (double d : t.distances_m)
          for (int s = 0; s < int(t.skin_albedos.size()); ++s)
            for (const auto& amb : t.ambient_levels)
              conditions.push_back({pose, view, yaw, d, s, amb});
  return conditions;
}

// One rendered frame and its truth.
struct HandFrame {
  size_t condition = 0;
  int repeat = 0;
  RgbCapture capture;
  std::array<Eigen::Vector2d, 21> truth_px;
  std::array<Eigen::Vector3d, 21> landmarks_world;
};

// Renders every frame of the trials in order (the first `max_frames`, all if < 0) and calls fn.
int ForEachFrame(const Scenario& sc, ThreadPool& pool, int max_frames, bool with_truth,
                 const std::function<void(const HandFrame&)>& fn) {
  const auto& t = sc.Trials<HandRealismTrials>();
  const RgbCameraSpec& cs = *sc.rgb_camera;
  const RgbCamera cam(cs.options);
  const CameraIntrinsics& K = cs.options.intrinsics;
  const Rigid3 world_from_camera = cs.WorldFromSensor();
  const Rigid3 camera_from_world = world_from_camera.inverse();
  const std::vector<Condition> conditions = Conditions(t);
  HandOptions ho;
  ho.right = t.right;
  ho.scale = t.hand_scale;
  int n = 0;
  for (size_t c = 0; c < conditions.size(); ++c) {
    const Condition& cond = conditions[c];
    const HandModel hand = PoseHand(ho, HandJoints::Of(cond.pose));
    Material skin;
    skin.albedo = t.skin_albedos[size_t(cond.skin)];
    for (int r = 0; r < t.repeats; ++r) {
      if (max_frames >= 0 && n >= max_frames) return n;
      Rng rng(StreamKey(sc.seed, c * 1000003 + uint64_t(r), "hand_realism"));
      const double yaw =
          (cond.yaw_deg + rng.Uniform(-t.yaw_jitter_deg, t.yaw_jitter_deg)) * M_PI / 180;
      const Eigen::Vector2d shift(rng.Uniform(-t.position_jitter_m, t.position_jitter_m),
                                  rng.Uniform(-t.position_jitter_m, t.position_jitter_m));
      // The hand in the camera frame (x right, y down, z forward): fingers towards the image's
      // top (-y), its back towards the camera (hand +z = camera -z) or its palm.
      Eigen::Matrix3d camera_from_hand;
      camera_from_hand.col(1) = -Eigen::Vector3d::UnitY();
      camera_from_hand.col(2) = Eigen::Vector3d(0, 0, cond.view == "back" ? -1.0 : 1.0);
      camera_from_hand.col(0) = camera_from_hand.col(1).cross(camera_from_hand.col(2));
      camera_from_hand =
          Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * camera_from_hand;
      Rigid3 cam_hand = Rigid3::Identity();
      cam_hand.linear() = camera_from_hand;
      // The wrist below the image centre, so that the hand fills the middle of the frame.
      cam_hand.translation() =
          Eigen::Vector3d(shift.x(), shift.y() + 0.09 * t.hand_scale, cond.distance_m);
      const Rigid3 world_from_hand = world_from_camera * cam_hand;
      Scene scene = sc.world;
      scene.objects.push_back(HandObject(kHandId, ho, hand, world_from_hand, skin));
      const RayTracer tracer(scene);
      HandFrame f;
      f.condition = c;
      f.repeat = r;
      f.capture = cam.Capture(tracer, world_from_camera, nullptr, 0, AmbientLux(cond.ambient),
                              StreamKey(sc.seed, c * 1000003 + uint64_t(r), "hand_realism_noise"),
                              pool, with_truth);
      for (size_t i = 0; i < 21; ++i) {
        f.landmarks_world[i] = world_from_hand * hand.landmarks_in_hand[i];
        f.truth_px[i] = K.Project(camera_from_world * f.landmarks_world[i]);
      }
      fn(f);
      ++n;
    }
  }
  return n;
}

Metrics RunHandRealism(const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
  const auto& t = sc.Trials<HandRealismTrials>();
  const RgbCameraOptions& co = sc.rgb_camera->options;
  const std::vector<Condition> conditions = Conditions(t);
  ExternalLandmarkOptions lo;
  lo.command = t.command;
  lo.where = t.where;
  lo.label = t.label;
  lo.timeout_s = t.timeout_s;
  lo.ready_timeout_s = t.ready_timeout_s;
  ExternalLandmarkDetector detector(lo, co.intrinsics.width, co.intrinsics.height);
  Progress bar(sc.name, int(conditions.size()) * t.repeats, progress);
  std::vector<Tally> per(conditions.size());
  double round_trip_ms = 0, inference_ms = 0;
  const int frames = ForEachFrame(sc, pool, -1, false, [&](const HandFrame& f) {
    const auto hands = detector.Detect(f.capture.image);
    round_trip_ms += detector.last_round_trip_ms();
    inference_ms += detector.last_inference_ms();
    Tally& tl = per[f.condition];
    ++tl.frames;
    if (!hands.empty()) {
      const HandLandmarks& h = hands[0];
      ++tl.found;
      tl.right_side += h.right == t.right;
      double sum = 0;
      for (size_t i = 0; i < 21; ++i) {
        const double e = std::hypot(h.px[i].x - f.truth_px[i].x(), h.px[i].y - f.truth_px[i].y());
        sum += e;
        if (i == 8) tl.index_tip += e;
        if (i == 4) tl.thumb_tip += e;
      }
      tl.lm += sum / 21;
    }
    bar.Step();
  });
  const std::string end = detector.Finish();
  if (!end.empty()) throw InputError(t.where, end);
  // The program's stderr, kept beside the metrics as for external touch detectors.
  stats->artifacts.emplace_back(t.label + ".stderr", [text = detector.StderrText()](
                                                         const std::string& path) { WriteText(path, text); });
  Tally all;
  for (const Tally& tl : per) all.Add(tl);
  std::ostringstream csv;
  csv << "pose,view,yaw_deg,distance_m,skin,ambient,frames,detection_rate,handedness_correct_rate,"
         "landmark_error_px_mean,index_tip_error_px_mean,thumb_tip_error_px_mean\n";
  csv.precision(6);
  for (size_t c = 0; c < conditions.size(); ++c) {
    const Tally& tl = per[c];
    csv << conditions[c].Key() << "," << tl.frames << "," << double(tl.found) / tl.frames;
    if (tl.found)
      csv << "," << double(tl.right_side) / tl.found << "," << tl.lm / tl.found << ","
          << tl.index_tip / tl.found << "," << tl.thumb_tip / tl.found << "\n";
    else
      csv << ",,,,\n";
  }
  stats->frames = frames;
  stats->simulated_s = frames / co.fps;
  stats->detector_ms_per_frame[t.label] = round_trip_ms / std::max(1, frames);
  stats->detector_ms_per_frame[t.label + "_inference"] = inference_ms / std::max(1, frames);
  stats->artifacts.emplace_back("hand_realism_by_condition.csv",
                                [text = csv.str()](const std::string& path) { WriteText(path, text); });
  const std::string p = t.label + "_";
  Metrics m;
  m[p + "detection_rate"] = double(all.found) / all.frames;
  // The others only over frames with a hand found; left out (as calib_dlt's true_rms_px_n<N>)
  // when the detector found none.
  if (all.found) {
    m[p + "handedness_correct_rate"] = double(all.right_side) / all.found;
    m[p + "landmark_error_px_mean"] = all.lm / all.found;
    m[p + "index_tip_error_px_mean"] = all.index_tip / all.found;
    m[p + "thumb_tip_error_px_mean"] = all.thumb_tip / all.found;
  }
  return m;
}

// color_NNNN.png (sRGB), gt_ids_NNNN.png and truth_NNNN.json (the condition, the 21 landmarks in
// pixels and in world metres, the camera) per frame; the detector does not run.
int RenderHandRealism(const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                      bool progress) {
  const auto& t = sc.Trials<HandRealismTrials>();
  const std::vector<Condition> conditions = Conditions(t);
  const int total = FrameCount(max_frames, conditions.size() * size_t(t.repeats));
  Progress bar(sc.name + " render", total, progress);
  int i = 0;
  const RgbCameraSpec& cs = *sc.rgb_camera;
  return ForEachFrame(sc, pool, total, true, [&](const HandFrame& f) {
    WriteSrgbPng(out.Path(FrameStem("color", i) + ".png"), f.capture.image);
    WriteImage(out.Path(FrameStem("gt_ids", i) + ".png"), f.capture.gt_ids);
    const Condition& c = conditions[f.condition];
    nlohmann::json px = nlohmann::json::array(), world = nlohmann::json::array();
    for (size_t k = 0; k < 21; ++k) {
      px.push_back({f.truth_px[k].x(), f.truth_px[k].y()});
      world.push_back({f.landmarks_world[k].x(), f.landmarks_world[k].y(), f.landmarks_world[k].z()});
    }
    WriteJson(out.Path(FrameStem("truth", i) + ".json"),
              {{"frame", i}, {"repeat", f.repeat}, {"pose", PoseName(c.pose)}, {"view", c.view},
               {"yaw_deg", c.yaw_deg}, {"distance_m", c.distance_m},
               {"skin_albedo", {t.skin_albedos[size_t(c.skin)].x(), t.skin_albedos[size_t(c.skin)].y(),
                                t.skin_albedos[size_t(c.skin)].z()}},
               {"ambient", c.ambient}, {"ambient_lux", AmbientLux(c.ambient)},
               {"right", t.right}, {"hand_id", kHandId},
               {"landmarks_px", px}, {"landmarks_world_m", world},
               {"camera", {{"intrinsics", IntrinsicsJson(cs.options.intrinsics)},
                           {"world_from_camera", PoseJson(cs.WorldFromSensor())}}}});
    ++i;
    bar.Step();
  });
}

HandRealismTrials ParseHandRealism(YamlMap& m, Scenario& sc) {
  HandRealismTrials t;
  t.where = m.WhereMap();
  if (auto d = m.OptionalMap("detector")) {
    t.where = d->Where("command");
    t.command = d->Strings("command");
    t.timeout_s = d->DoubleIn("timeout_s", t.timeout_s, 0, 3600, true);
    t.ready_timeout_s = d->DoubleIn("ready_timeout_s", t.ready_timeout_s, 0, 3600, true);
    d->ReportUnused();
  }
  CheckLandmarkCommand(t.command, t.where);
  t.label = ParseLabel(m, "label", t.label);
  if (m.Has("poses")) {
    t.poses.clear();
    for (const auto& s : m.Strings("poses")) {
      const std::vector<std::string> names = {"flat", "point", "pinch", "fist"};
      const auto it = std::find(names.begin(), names.end(), s);
      if (it == names.end()) {
        const std::string hint = DidYouMean(s, names);
        throw m.Error("poses", "unknown pose '" + s + "' (flat, point, pinch, fist)" +
                                   (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
      }
      const HandPose poses[] = {HandPose::kFlat, HandPose::kPoint, HandPose::kPinch, HandPose::kFist};
      t.poses.push_back(poses[it - names.begin()]);
    }
  }
  if (m.Has("views")) {
    t.views = m.Strings("views");
    for (const auto& v : t.views)
      if (v != "back" && v != "palm") throw m.Error("views", "a view is 'back' or 'palm', got '" + v + "'");
  }
  if (m.Has("yaw_deg")) {
    t.yaw_deg = m.Doubles("yaw_deg");
    for (double y : t.yaw_deg)
      if (!(y >= -180 && y <= 180)) throw m.Error("yaw_deg", "angles must be in [-180, 180]");
  }
  if (m.Has("distances_m")) {
    t.distances_m = m.Doubles("distances_m");
    for (double d : t.distances_m)
      if (!(d >= 0.2 && d <= 3)) throw m.Error("distances_m", "distances must be in [0.2, 3] m");
  }
  if (m.Has("skin_albedos")) {
    const std::vector<double> a = m.Doubles("skin_albedos", 3);
    if (a.size() % 3 != 0 || a.size() > 300)
      throw m.Error("skin_albedos", "linear RGB triples, flattened: [r, g, b, r, g, b, ...]");
    t.skin_albedos.clear();
    for (size_t i = 0; i < a.size(); i += 3) {
      for (size_t k = 0; k < 3; ++k)
        if (!(a[i + k] >= 0 && a[i + k] <= 1)) throw m.Error("skin_albedos", "albedos are in [0, 1]");
      t.skin_albedos.emplace_back(a[i], a[i + 1], a[i + 2]);
    }
  }
  if (m.Has("ambient_levels")) {
    t.ambient_levels.clear();
    for (const auto& l : m.Strings("ambient_levels")) {
      try {
        AmbientLux(l);
      } catch (const std::invalid_argument&) {
        const std::string hint = DidYouMean(l, AmbientNames());
        throw m.Error("ambient_levels", "unknown ambient level '" + l + "'" +
                                            (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
      }
      t.ambient_levels.push_back(l);
    }
  }
  t.repeats = int(m.IntIn("repeats", t.repeats, 1, 10000));
  t.position_jitter_m = m.DoubleIn("position_jitter_m", t.position_jitter_m, 0, 0.2);
  t.yaw_jitter_deg = m.DoubleIn("yaw_jitter_deg", t.yaw_jitter_deg, 0, 90);
  t.right = m.Bool("right", t.right);
  t.hand_scale = m.DoubleIn("hand_scale", t.hand_scale, 0.2, 3, true);
  // The frame count, bounded before anything is allocated (each factor is at least 1, so the
  // running product only grows: stop at the limit, never overflow).
  double n = 1;
  for (const size_t f : {t.poses.size(), t.views.size(), t.yaw_deg.size(), t.distances_m.size(),
                         t.skin_albedos.size(), t.ambient_levels.size(), size_t(t.repeats)})
    n = std::min(n * double(f), 2e6);
  if (n > 1000000) throw InputError(m.WhereMap(), "more than 1000000 frames in trials");
  if (!sc.rgb_camera) throw InputError(m.WhereMap(), "hand_realism needs rig.rgb_camera");
  const CameraIntrinsics& k = sc.rgb_camera->options.intrinsics;
  if (k.width > 8192 || k.height > 8192)
    throw InputError(m.WhereMap(), "hand_realism sends frames of at most 8192 x 8192 pixels to "
                                   "its detector; rig.rgb_camera is " + std::to_string(k.width) +
                                   " x " + std::to_string(k.height));
  m.ReportUnused();
  return t;
}

}  // namespace

ExperimentKind HandRealismExperiment() {
  ExperimentKind k;
  k.name = "hand_realism";
  k.summary = "a hand tracker (MediaPipe Hands) on rendered hands over poses, views, rotations, "
              "distances, skin and light: detection rate and landmark error";
  k.needs = {"rgb_camera"};
  k.parse = [](YamlMap& m, Scenario& sc) -> std::any { return ParseHandRealism(m, sc); };
  k.run = RunHandRealism;
  k.render = RenderHandRealism;
  return k;
}

}  // namespace procamsim
