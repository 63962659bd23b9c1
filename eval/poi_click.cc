#include "eval/poi_click.h"
#include "eval/input_error.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "eval/progress.h"
#include "sim/gltf_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "core/touch/poi_touch.h"
#include "eval/progress.h"
#include "sim/hand.h"
#include "sim/motion.h"
#include "sim/projector.h"
#include "sim/raytracer.h"

namespace procamsim {

namespace {

enum class TrialKind { kTouch, kHover, kNearMiss, kDrag };
constexpr int kHandId = kHandObjectId;

// Where the projector ray through pixel q meets the horizontal plane z = h.
Eigen::Vector3d ProjectorRayAtZ(const Projector& proj, const cv::Point2d& q, double h) {
  Eigen::Vector3d o, d;
  proj.PixelRay({q.x, q.y}, &o, &d);
  return o + d * ((h - o.z()) / d.z());
}

cv::Point2d Apply(const cv::Matx23d& M, const cv::Point2d& p) {
  return {M(0, 0) * p.x + M(0, 1) * p.y + M(0, 2), M(1, 0) * p.x + M(1, 1) * p.y + M(1, 2)};
}

// The sorted sample's value at quantile q (the smallest value with at least q of the sample at or below it).
double Quantile(std::vector<double> x, double q) {
  std::sort(x.begin(), x.end());
  return x[std::min(x.size() - 1, size_t(std::max(1.0, std::ceil(q * x.size()))) - 1)];
}

}  // namespace

// Everything fixed for a scenario: the world with the plate turned, the
// sensor, its background cast, and the pipelines after their set-up frames.
struct PoiClickRunner::Rig {
  Scene world;
  double plate_top = 0;
  std::unique_ptr<DepthSensor> sensor;
  Rigid3 world_from_camera;
  std::unique_ptr<Projector> proj;
  std::unique_ptr<RayTracer> world_tracer;
  DepthBackground background;
  MenuLayout menu;
  std::vector<int> tfs;
  std::vector<PoiTouchPipeline> pipelines;  // one per Tf, reference and plate set
  bool plate_found = false;
  cv::Matx23d M, Minv;
  double px_per_mm = 0;  // menu pixels per millimetre on the plate
  PixelRect roi;         // the depth pixels the pipelines read (everything with depth_roi: full)
  int setup_frames = 0;
};

struct PoiClickRunner::Plan {
  TrialKind kind = TrialKind::kTouch;
  HandOptions ho;
  HandModel hand;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Timeline path{{Keyframe{}}};
  double t_down = -1;
  int true_button = -1;
  bool pose_changes = false;  // path keys carry pose weights (start_pose)
};

PoiClickRunner::PoiClickRunner(const Scenario& sc) : sc_(sc), t_(sc.Trials<PoiClickTrials>()) {}
PoiClickRunner::~PoiClickRunner() = default;

std::unique_ptr<PoiClickRunner::Rig> PoiClickRunner::BuildRig(ThreadPool& pool) const {
  auto rig = std::make_unique<Rig>();
  Rig& r = *rig;
  r.world = sc_.world;
  Rng plate_rng(StreamKey(sc_.seed, 0, "plate_rotation"));
  const double plate_rot = t_.plate_rotation_deg.Sample(plate_rng) * M_PI / 180;
  Scene empty;
  for (auto& o : r.world.objects) {
    if (o.id == t_.plate_object_id) {
      o.world_from_object.linear() = Eigen::AngleAxisd(plate_rot, Eigen::Vector3d::UnitZ()) * o.world_from_object.linear();
      r.plate_top = o.world_from_object.translation().z() + o.size_m.z() / 2;
    } else {
      empty.objects.push_back(o);
    }
  }
  r.sensor = std::make_unique<DepthSensor>(sc_.depth_camera->sensor);
  r.world_from_camera = sc_.depth_camera->WorldFromSensor();
  r.proj = std::make_unique<Projector>(sc_.projector->options, sc_.projector->WorldFromSensor());
  r.world_tracer = std::make_unique<RayTracer>(r.world);
  r.background = r.sensor->Background(*r.world_tracer, r.world_from_camera, pool);

  // The system's view of the rig: the sim's true camera -> projector mapping
  // (camera ray meets the plane `h` above the table, the projector sees that point).
  const CameraIntrinsics k = r.sensor->options().intrinsics;
  const Rigid3 wfc = r.world_from_camera;
  const Projector* proj = r.proj.get();
  const CameraToProjector truth_mapping = [k, wfc, proj](const cv::Point2d& px, double h_mm) {
    const Eigen::Vector3d ray = wfc.linear() * k.Unproject({px.x, px.y});
    const Eigen::Vector3d c = wfc.translation();
    const Eigen::Vector3d p = c + ray * ((h_mm / 1000 - c.z()) / ray.z());
    Eigen::Vector2d q;
    proj->ProjectToPixel(p, &q);
    return cv::Point2d(q.x(), q.y());
  };
  // Or a calibration's: the DLT takes the paper's (pixel x, pixel y, height mm above the table).
  CameraToProjector mapping = truth_mapping;
  if (t_.calibration_dlt) {
    const Dlt11 dlt = *t_.calibration_dlt;
    mapping = [dlt](const cv::Point2d& px, double h_mm) {
      const Eigen::Vector2d q = dlt.Apply({px.x, px.y, h_mm});
      return cv::Point2d(q.x(), q.y());
    };
  }
  r.menu = MenuLayout::Grid({600, 400}, t_.menu_cols, t_.menu_rows, 20);
  r.tfs = {t_.touch.min_pixels};
  r.tfs.insert(r.tfs.end(), t_.extra_min_pixels.begin(), t_.extra_min_pixels.end());
  for (int tf : r.tfs) {
    PoiTouchOptions o = t_.touch;
    o.min_pixels = tf;
    r.pipelines.emplace_back(o, r.menu, mapping);
  }
  const RayTracer empty_tracer(empty);
  const DepthFrame empty_frame =
      r.sensor->Capture(empty_tracer, r.world_from_camera, StreamKey(sc_.seed, 0, "setup_depth_noise"), 0, pool).frame;
  const DepthFrame plate_frame =
      r.sensor->Capture(*r.world_tracer, r.world_from_camera, StreamKey(sc_.seed, 1, "setup_depth_noise"), 0, pool).frame;
  r.setup_frames = 2;
  r.plate_found = true;
  for (auto& p : r.pipelines) r.plate_found = r.plate_found && p.SetReference(empty_frame) && p.DetectPlate(plate_frame);
  if (!r.plate_found) return rig;
  if (t_.depth_roi_plate) {
    cv::Rect u = r.pipelines[0].plate()->camera_roi;
    for (const auto& p : r.pipelines) u |= p.plate()->camera_roi;
    r.roi = {u.x, u.y, u.x + u.width, u.y + u.height};
  }
  r.M = r.pipelines[0].plate()->menu_to_projector;
  cv::invertAffineTransform(r.M, r.Minv);
  // Menu pixels per millimetre along the plate (the menu's top edge, on the plate).
  r.px_per_mm = r.menu.size.width / (1000 * (ProjectorRayAtZ(*r.proj, Apply(r.M, {0, 0}), r.plate_top) -
                                             ProjectorRayAtZ(*r.proj, Apply(r.M, {double(r.menu.size.width), 0}), r.plate_top))
                                                .norm());
  return rig;
}

PoiClickRunner::Plan PoiClickRunner::PlanTrial(const Rig& rig, int trial) const {
  Plan pl;
  const int a = t_.touch_trials, b = a + t_.hover_trials, c = b + t_.near_miss_trials;
  pl.kind = trial < a ? TrialKind::kTouch : trial < b ? TrialKind::kHover : trial < c ? TrialKind::kNearMiss : TrialKind::kDrag;
  Rng rng(StreamKey(sc_.seed, trial, "poi_trial"));
  pl.ho.scale = t_.hand_scale.Sample(rng);
  pl.ho.capsule_segments = 16;
  pl.hand = PoseHand(pl.ho, HandJoints::Of(HandPose::kPoint));
  const double yaw = rng.Uniform(0, 2 * M_PI), pitch = t_.pitch_deg.Sample(rng) * M_PI / 180;
  pl.R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX())).toRotationMatrix();
  // Target: a button, an offset from its centre, projected onto the plate.
  const uint64_t draw = rng.Bits();
  const int button = t_.targets_in_turn ? trial % int(rig.menu.buttons.size()) : int(draw % rig.menu.buttons.size());
  const cv::Rect& br = rig.menu.buttons[button];
  const cv::Point2d target_menu(br.x + br.width / 2.0 + t_.target_offset_mm.Sample(rng) * rig.px_per_mm,
                                br.y + br.height / 2.0 + t_.target_offset_mm.Sample(rng) * rig.px_per_mm);
  pl.target = ProjectorRayAtZ(*rig.proj, Apply(rig.M, target_menu), rig.plate_top);
  const double approach = t_.approach_s.Sample(rng), dwell = t_.dwell_s.Sample(rng);
  // The approach starts 12 cm from the target: straight above it, or tilted
  // back along the finger by approach_angle_deg (from a stream of its own, so
  // the other draws do not depend on it).
  Rng angle_rng(StreamKey(sc_.seed, trial, "poi_approach_angle"));
  const double tilt = t_.approach_angle_deg.Sample(angle_rng) * M_PI / 180;
  const Eigen::Vector3d back = -Eigen::Vector3d(std::cos(yaw + M_PI / 2), std::sin(yaw + M_PI / 2), 0);
  const Eigen::Vector3d up = 0.12 * (std::cos(tilt) * Eigen::Vector3d::UnitZ() + std::sin(tilt) * back);
  std::vector<Keyframe> keys;
  if (pl.kind == TrialKind::kHover) {
    const double h = t_.hover_height_m.Sample(rng);
    const Eigen::Vector3d dir(std::cos(yaw), std::sin(yaw), 0);
    keys = {{0, pl.target - 0.12 * dir + Eigen::Vector3d(0, 0, 0.16)},
            {approach, pl.target - 0.06 * dir + Eigen::Vector3d(0, 0, h)},
            {approach + 0.6, pl.target + 0.06 * dir + Eigen::Vector3d(0, 0, h)},
            {approach + 0.9, pl.target + 0.12 * dir + Eigen::Vector3d(0, 0, 0.16)}};
  } else if (pl.kind == TrialKind::kDrag) {
    // Land on the target, slide (in contact) to another button's centre, lift.
    const int n = int(rig.menu.buttons.size());
    const int other = n > 1 ? (button + 1 + int(rng.Bits() % uint64_t(n - 1))) % n : button;
    const cv::Rect& ob = rig.menu.buttons[other];
    const Eigen::Vector3d end =
        ProjectorRayAtZ(*rig.proj, Apply(rig.M, {ob.x + ob.width / 2.0, ob.y + ob.height / 2.0}), rig.plate_top);
    const double slide = t_.drag_s.Sample(rng);
    keys = {{0, pl.target + up},
            {approach, pl.target},
            {approach + dwell / 2, pl.target},
            {approach + dwell / 2 + slide, end},
            {approach + dwell + slide, end},
            {approach + dwell + slide + 0.35, end + up}};
  } else {
    const Eigen::Vector3d low = pl.kind == TrialKind::kTouch
                                    ? pl.target
                                    : Eigen::Vector3d(pl.target + Eigen::Vector3d(0, 0, t_.near_miss_height_m.Sample(rng)));
    keys = {{0, pl.target + up}, {approach, low}, {approach + dwell, low}, {approach + dwell + 0.35, pl.target + up}};
  }
  // The hand forms its pointing pose from start_pose over the approach
  // (min-jerk, like the motion); with start_pose point it keeps one pose.
  if (t_.start_pose != HandPose::kPoint) {
    std::vector<double> from(4, 0.0), to(4, 0.0);
    from[int(t_.start_pose)] = 1, to[int(HandPose::kPoint)] = 1;
    for (size_t i = 0; i < keys.size(); ++i) keys[i].weights = i == 0 ? from : to;
    pl.pose_changes = true;
  }
  pl.path = Timeline(keys);
  const double thr = t_.contact_threshold_mm / 1000;
  pl.t_down = pl.path.FirstTime([&](const Eigen::Vector3d& p) { return p.z() - rig.plate_top <= thr; }, 0, 1e-4);
  if (pl.kind == TrialKind::kTouch) {
    // The true button: the one whose projected light falls on the contact point.
    Eigen::Vector2d q;
    rig.proj->ProjectToPixel(pl.target, &q);
    pl.true_button = rig.menu.ButtonAt(cv::Point2f(Apply(rig.Minv, {q.x(), q.y()})));
  }
  return pl;
}

namespace {

struct Outcome {
  std::vector<std::vector<TouchEvent>> downs;  // click-downs per Tf
  int frames = 0;
  int contact_frames = 0, tracked_frames = 0;  // drag trials: in contact over a button / pressed button = that one
};

// The trial's hand over time: its pose (fixed, or blended along the path's
// pose weights), its surface as a rigid tracer (capsules, or the skinned glTF
// posed to the same joints; rebuilt only when the pose changes) and where
// it is (its contact point follows the path).
class TrialHand {
 public:
  TrialHand(const PoiClickRunner::Plan& pl, const Material& skin, std::shared_ptr<const SkinnedMesh> gltf)
      : pl_(pl), skin_(skin), gltf_(std::move(gltf)), model_(pl.hand) {
    Rebuild();
  }
  // Poses the hand for time t; returns world_from_hand.
  Rigid3 At(double t) {
    if (pl_.pose_changes) {
      const std::vector<double> w = pl_.path.WeightsAt(t);
      if (w != weights_) {
        weights_ = w;
        model_ = PoseHand(pl_.ho, HandJoints::FromWeights(w));
        Rebuild();
      }
    }
    // The index tip's lowest point, in the hand frame: where it meets the plate.
    const Eigen::Vector3d contact_in_hand =
        model_.landmarks_in_hand[8] - model_.radius_m[8] * (pl_.R.transpose() * Eigen::Vector3d::UnitZ());
    Rigid3 world_from_hand = Rigid3::Identity();
    world_from_hand.linear() = pl_.R;
    world_from_hand.translation() = pl_.path.PositionAt(t) - pl_.R * contact_in_hand;
    tracer_->SetPose(world_from_hand);
    return world_from_hand;
  }
  const RayTracer& tracer() const { return *tracer_; }
  const HandModel& model() const { return model_; }

 private:
  void Rebuild() {
    Scene s;
    s.objects.push_back(HandObject(kHandId, pl_.ho, model_, Rigid3::Identity(), skin_));
    if (gltf_) s.objects[0].mesh = gltf_->Pose(HandSkeletonPoses(*gltf_, model_));
    tracer_ = std::make_unique<RayTracer>(s, RayTracer::RigidTag{});
  }
  const PoiClickRunner::Plan& pl_;
  Material skin_;
  std::shared_ptr<const SkinnedMesh> gltf_;
  HandModel model_;
  std::vector<double> weights_;
  std::unique_ptr<RayTracer> tracer_;
};

Material Skin() {
  Material skin;
  skin.albedo = {0.85, 0.6, 0.5};
  skin.ir_reflectivity = 0.6;
  return skin;
}

// One rendered frame of a trial.
struct TrialFrame {
  double t = 0;
  int index = 0;
  const DepthCapture* capture = nullptr;
  Rigid3 world_from_hand;
  const HandModel* hand = nullptr;
  bool in_contact = false;  // the finger within contact_threshold_mm of the plate
};

// A trial's frames in order: sensor frames sample the path at their exposure
// midpoints, until 0.2 s past its end. `fn` returns false to stop early.
void ForEachFrame(const PoiClickRunner::Rig& r, const PoiClickRunner::Plan& pl, int trial, const Scenario& sc,
                  const PoiClickTrials& t, ThreadPool& pool, DepthWorkspace* ws, const PixelRect& roi,
                  const std::function<bool(const TrialFrame&)>& fn) {
  const double dt = 1.0 / r.sensor->options().fps;
  TrialHand hand(pl, Skin(), t.hand_gltf);
  int frame = 0;
  for (double time = 0.5 * dt; time <= pl.path.end_s() + 0.2; time += dt, ++frame) {
    TrialFrame f;
    f.t = time, f.index = frame, f.hand = &hand.model();
    f.world_from_hand = hand.At(time);
    f.capture = &r.sensor->CaptureOver(r.background, hand.tracer(),
                                       StreamKey(sc.seed, (uint64_t(trial) << 16) + frame, "depth_noise"), time, pool, ws, roi);
    f.in_contact = pl.path.PositionAt(time).z() - r.plate_top <= t.contact_threshold_mm / 1000;
    if (!fn(f)) return;
  }
}

const char* KindName(TrialKind k) {
  return k == TrialKind::kTouch ? "touch" : k == TrialKind::kHover ? "hover" : k == TrialKind::kNearMiss ? "near_miss" : "drag";
}

}  // namespace

Metrics PoiClickRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered) const {
  const std::unique_ptr<Rig> rig = BuildRig(pool);
  *frames_rendered = rig->setup_frames;
  if (!rig->plate_found) return {{"plate_found", 0}};
  const Rig& r = *rig;
  const int n_trials = t_.total_trials();
  Progress bar(sc_.name, n_trials, progress);
  std::mutex bar_mu;
  std::vector<Plan> plans;
  for (int trial = 0; trial < n_trials; ++trial) plans.push_back(PlanTrial(r, trial));
  std::vector<Outcome> outcomes(n_trials);
  // One trial per thread: its frames are rendered and processed in order on it.
  pool.ParallelFor(n_trials, [&](int trial) {
    ThreadPool inline_pool(1);
    DepthWorkspace ws;
    const Plan& pl = plans[trial];
    Outcome& out = outcomes[trial];
    std::vector<PoiTouchPipeline> pipes = r.pipelines;
    out.downs.resize(pipes.size());
    int frame = 0;
    ForEachFrame(r, pl, trial, sc_, t_, inline_pool, &ws, r.roi, [&](const TrialFrame& f) {
      ++frame;
      for (size_t i = 0; i < pipes.size(); ++i)
        for (const auto& e : pipes[i].Process(f.capture->frame))
          if (e.kind == TouchEvent::kDown) out.downs[i].push_back(e);
      if (pl.kind == TrialKind::kDrag && f.in_contact) {
        // The button whose light falls on the finger's contact point now.
        Eigen::Vector2d px;
        if (r.proj->ProjectToPixel(pl.path.PositionAt(f.t), &px)) {
          const int under = r.menu.ButtonAt(cv::Point2f(Apply(r.Minv, {px.x(), px.y()})));
          if (under >= 0) ++out.contact_frames, out.tracked_frames += pipes[0].pressed() == under;
        }
      }
      return true;
    });
    out.frames = frame;
    std::lock_guard<std::mutex> lock(bar_mu);
    bar.Step();
  });

  const std::vector<int>& tfs = r.tfs;
  std::vector<int> tp(tfs.size(), 0);
  int wrong = 0, extra = 0, tn = 0, negatives = 0, touches = 0;
  std::vector<double> latencies, position_errors;
  std::vector<Eigen::Vector2d> click_errors;
  std::vector<int> click_buttons;
  int drag_contact = 0, drag_tracked = 0;
  for (int trial = 0; trial < n_trials; ++trial) {
    const Plan& pl = plans[trial];
    const Outcome& o = outcomes[trial];
    *frames_rendered += o.frames;
    if (pl.kind == TrialKind::kTouch) {
      ++touches;
      for (size_t i = 0; i < tfs.size(); ++i) tp[i] += o.downs[i].size() == 1 && o.downs[i][0].button == pl.true_button;
      const auto& d = o.downs[0];
      extra += d.size() > 1;
      wrong += !d.empty() && d[0].button != pl.true_button;
      if (!d.empty() && pl.t_down >= 0) {
        latencies.push_back(1000 * (d[0].timestamp_s - pl.t_down));
        const Eigen::Vector3d p = ProjectorRayAtZ(*r.proj, Apply(r.M, d[0].menu_px), r.plate_top);
        click_errors.push_back(1000 * (p - pl.target).head<2>());
        click_buttons.push_back(pl.true_button);
        position_errors.push_back(click_errors.back().norm());
      }
    } else if (pl.kind == TrialKind::kDrag) {
      drag_contact += o.contact_frames, drag_tracked += o.tracked_frames;
    } else {
      ++negatives;
      tn += o.downs[0].empty();
    }
  }
  Metrics m;
  m["plate_found"] = 1;
  // Rates only where there were trials to take them over.
  if (touches) {
    m["click_tpr"] = double(tp[0]) / touches;
    for (size_t i = 0; i < tfs.size(); ++i) m["click_tpr_tf" + std::to_string(tfs[i])] = double(tp[i]) / touches;
    m["wrong_button_rate"] = double(wrong) / touches;
    m["extra_click_rate"] = double(extra) / touches;
  }
  if (negatives) m["click_tnr"] = double(tn) / negatives;
  if (drag_contact) m["drag_tracked_fraction"] = double(drag_tracked) / drag_contact;
  if (!latencies.empty()) {
    double s = 0;
    for (double l : latencies) s += l;
    m["latency_ms_mean"] = s / latencies.size();
    m["latency_ms_p95"] = Quantile(latencies, 0.95);
    double e = 0;
    for (double x : position_errors) e += x;
    m["position_error_mm_mean"] = e / position_errors.size();
    m["button_size_95_mm"] = 2 * Quantile(position_errors, 0.95);
    std::map<int, std::pair<Eigen::Vector2d, int>> mean_by_button;
    for (size_t i = 0; i < click_errors.size(); ++i) {
      auto& [sum, n] = mean_by_button.try_emplace(click_buttons[i], Eigen::Vector2d::Zero(), 0).first->second;
      sum += click_errors[i], ++n;
    }
    std::vector<double> corrected;
    for (size_t i = 0; i < click_errors.size(); ++i) {
      const auto& [sum, n] = mean_by_button.at(click_buttons[i]);
      corrected.push_back((click_errors[i] - sum / n).norm());
    }
    m["button_size_95_mm_offset_corrected"] = 2 * Quantile(corrected, 0.95);
  }
  return m;
}

int PoiClickRunner::Render(int max_frames, ThreadPool& pool, const std::function<void(const PoiFrameTruth&)>& fn) const {
  const std::unique_ptr<Rig> rig = BuildRig(pool);
  if (!rig->plate_found) throw std::runtime_error(sc_.name + ": the POI plate was not found in the set-up frame");
  const Rig& r = *rig;
  const int n_trials = t_.total_trials();
  DepthWorkspace ws;
  int n = 0;
  for (int trial = 0; trial < n_trials && (max_frames < 0 || n < max_frames); ++trial) {
    const Plan pl = PlanTrial(r, trial);
    ForEachFrame(r, pl, trial, sc_, t_, pool, &ws, PixelRect(), [&](const TrialFrame& tf) {
      PoiFrameTruth f;
      f.trial = trial, f.frame = tf.index, f.timestamp_s = tf.t, f.capture = tf.capture, f.hand_id = kHandId;
      for (int i = 0; i < 21; ++i) f.landmarks_world[i] = tf.world_from_hand * tf.hand->landmarks_in_hand[i];
      f.index_pad_world = tf.world_from_hand * tf.hand->index_pad_in_hand;
      f.in_contact = tf.in_contact;
      f.target_world = pl.target;
      f.kind = KindName(pl.kind);
      fn(f);
      ++n;
      return max_frames < 0 || n < max_frames;
    });
  }
  return n;
}

namespace {
PoiClickTrials ParsePoiClick(YamlMap& m, const Scene& world, const std::string& scenario_dir,
                             std::vector<std::string>* inputs) {
  PoiClickTrials t;
  t.plate_object_id = int(m.IntIn("plate_object_id", t.plate_object_id, 1, kMaxUserObjectId));
  bool found = false;
  for (const auto& o : world.objects) found |= o.id == t.plate_object_id && o.type == ShapeType::kBox;
  if (!found) throw m.Error("plate_object_id", "no box in world.objects has this id");
  t.plate_rotation_deg = ParseDistribution(m, "plate_rotation_deg", t.plate_rotation_deg, -360, 360);
  t.menu_cols = int(m.IntIn("menu_cols", t.menu_cols, 1, 20));
  t.menu_rows = int(m.IntIn("menu_rows", t.menu_rows, 1, 20));
  t.touch_trials = int(m.IntIn("touch_trials", t.touch_trials, 0, 1000000));
  t.hover_trials = int(m.IntIn("hover_trials", t.hover_trials, 0, 1000000));
  t.near_miss_trials = int(m.IntIn("near_miss_trials", t.near_miss_trials, 0, 1000000));
  t.drag_trials = int(m.IntIn("drag_trials", t.drag_trials, 0, 1000000));
  if (t.total_trials() == 0) throw m.Error("touch_trials", "a poi_click scenario needs at least one trial");
  t.hand_scale = ParseDistribution(m, "hand_scale", t.hand_scale, 0.3, 2.5);
  t.approach_s = ParseDistribution(m, "approach_s", t.approach_s, 0.05, 10);
  t.dwell_s = ParseDistribution(m, "dwell_s", t.dwell_s, 0, 10);
  t.pitch_deg = ParseDistribution(m, "pitch_deg", t.pitch_deg, 0, 90);
  t.target_offset_mm = ParseDistribution(m, "target_offset_mm", t.target_offset_mm, -100, 100);
  t.hover_height_m = ParseDistribution(m, "hover_height_m", t.hover_height_m, 0.005, 1);
  t.near_miss_height_m = ParseDistribution(m, "near_miss_height_m", t.near_miss_height_m, 0.002, 0.2);
  t.drag_s = ParseDistribution(m, "drag_s", t.drag_s, 0.05, 10);
  t.approach_angle_deg = ParseDistribution(m, "approach_angle_deg", t.approach_angle_deg, 0, 80);
  t.depth_roi_plate = m.Choice("depth_roi", "plate", {"plate", "full"}) == "plate";
  if (m.Has("calibration_dlt")) {
    const std::string file = m.String("calibration_dlt");
    const std::filesystem::path path = ResolvePath(scenario_dir, file);
    inputs->push_back(path.string());
    try {
      t.calibration_dlt = LoadDlt(path.string());
    } catch (const std::exception&) {
      throw m.Error("calibration_dlt", "cannot read " + path.string() +
                                           " (expected the dlt.yaml a calib_dlt run writes: FileStorage YAML with camera_to_projector_dlt)");
    }
    const std::string bad = t.calibration_dlt->Validate();
    if (!bad.empty()) throw m.Error("calibration_dlt", path.string() + ": " + bad);
    t.calibration_file = file;
  }
  if (m.Has("hand_gltf")) {
    const std::string file = m.String("hand_gltf");
    const std::filesystem::path path = ResolvePath(scenario_dir, file);
    inputs->push_back(path.string());
    try {
      auto mesh = std::make_shared<SkinnedMesh>(LoadSkinnedGltf(path.string()));
      const auto& names = HandJointNames();
      for (const auto& name : mesh->joint_names)
        if (std::find(names.begin(), names.end(), name) == names.end())
          throw m.Error("hand_gltf", "joint '" + name + "' of " + path.string() + " is not a hand joint (expected the names procamsim make-hand writes)");
      for (const auto& name : names) {
        const auto n = std::count(mesh->joint_names.begin(), mesh->joint_names.end(), name);
        if (n != 1)
          throw m.Error("hand_gltf", path.string() + ": joint '" + name + "' " + (n ? "appears twice" : "is missing") +
                                         " (a hand needs each of the 21 joints once)");
      }
      t.hand_gltf = mesh;
    } catch (const AssetError& e) {
      throw m.Error("hand_gltf", std::string("cannot load skinned hand: ") + e.what());
    }
  }
  {
    const std::string sp = m.Choice("start_pose", "point", {"point", "flat", "pinch", "fist"});
    t.start_pose = sp == "flat" ? HandPose::kFlat : sp == "pinch" ? HandPose::kPinch : sp == "fist" ? HandPose::kFist : HandPose::kPoint;
  }
  t.targets_in_turn = m.Choice("targets", "random", {"random", "in_turn"}) == "in_turn";
  t.contact_threshold_mm = m.DoubleIn("contact_threshold_mm", t.contact_threshold_mm, 0, 100, true);
  t.touch.band_low_mm = m.DoubleIn("band_low_mm", t.touch.band_low_mm, 0, 1000);
  t.touch.band_high_mm = m.DoubleIn("band_high_mm", t.touch.band_high_mm, 0, 1000, true);
  t.touch.min_pixels = int(m.IntIn("min_pixels", t.touch.min_pixels, 1, 1000000));
  t.touch.press_frames = int(m.IntIn("press_frames", t.touch.press_frames, 1, 100));
  t.touch.release_frames = int(m.IntIn("release_frames", t.touch.release_frames, 1, 100));
  if (m.Has("extra_min_pixels"))
    for (double v : m.Doubles("extra_min_pixels")) {
      if (v < 1 || v > 1e6 || v != std::floor(v)) throw m.Error("extra_min_pixels", "expected whole pixel counts in [1, 1000000]");
      t.extra_min_pixels.push_back(int(v));
    }
  CheckDistinctTags(m, "extra_min_pixels", std::vector<double>(t.extra_min_pixels.begin(), t.extra_min_pixels.end()), "");
  Finish(m, t.touch.Validate());
  return t;
}
}  // namespace

ExperimentKind PoiClickExperiment() {
  ExperimentKind k;
  k.name = "poi_click";
  k.summary = "a pointing hand taps projected buttons; a touch detector on depth frames, scored against contact truth";
  k.needs = {"depth_camera", "projector"};
  k.parse = [](YamlMap& m, Scenario& sc) -> std::any { return ParsePoiClick(m, sc.world, ScenarioDir(sc), &sc.inputs); };
  k.run = [](const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
    const PoiClickRunner runner(sc);
    const Metrics m = runner.Run(pool, progress, &stats->frames);
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    return m;
  };
  // Trials' frames in order, each with its truth: hand mask, 3D landmarks, contact.
  k.render = [](const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out, bool progress) {
    const PoiClickRunner runner(sc);
    Progress bar(sc.name + " render", max_frames < 0 ? 0 : max_frames, progress && max_frames >= 0);
    int i = 0;
    auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
    return runner.Render(max_frames, pool, [&](const PoiFrameTruth& f) {
      const DepthCapture& c = *f.capture;
      WriteDepthFrame(out, i, sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), c, f.timestamp_s, i);
      const cv::Mat1b mask = c.gt_ids == f.hand_id;
      WriteImage(out.Path(FrameStem("hand_mask", i) + ".png"), mask);
      nlohmann::json t;
      t["trial"] = f.trial, t["trial_frame"] = f.frame, t["trial_kind"] = f.kind, t["timestamp_s"] = f.timestamp_s;
      t["hand_id"] = f.hand_id;
      t["landmarks_world_m"] = nlohmann::json::array();
      for (const auto& l : f.landmarks_world) t["landmarks_world_m"].push_back(vec(l));
      t["index_pad_world_m"] = vec(f.index_pad_world);
      t["in_contact"] = f.in_contact;
      t["target_world_m"] = vec(f.target_world);
      WriteJson(out.Path(FrameStem("truth", i) + ".json"), t);
      ++i;
      bar.Step();
    });
  };
  return k;
}

}  // namespace procamsim
