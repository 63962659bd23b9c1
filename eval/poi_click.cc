#include "eval/poi_click.h"
#include "eval/external_detector.h"
#include "eval/frame_cache.h"
#include "eval/output.h"
#include "eval/input_error.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "eval/progress.h"
#include "eval/touch_detectors.h"
#include "sim/gltf_mesh.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "core/touch/poi_touch.h"
#include "eval/progress.h"
#include "sim/hand.h"
#include "sim/motion.h"
#include "sim/projector.h"
#include "sim/raytracer.h"
#include "sim/rgb_camera.h"

namespace procamsim {

namespace {

enum class TrialKind { kTouch, kHover, kNearMiss, kDrag };
constexpr int kHandId = kHandObjectId;

// Where the projector ray through pixel q meets the horizontal plane z = h.
Eigen::Vector3d ProjectorRayAtZ(const Projector& proj, const cv::Point2d& q, double h) {
  return proj.RayAtWorldZ({q.x, q.y}, h);
}

cv::Point2d Apply(const cv::Matx23d& M, const cv::Point2d& p) {
  return {M(0, 0) * p.x + M(0, 1) * p.y + M(0, 2), M(1, 0) * p.x + M(1, 1) * p.y + M(1, 2)};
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
  // The detectors, set up: the scenario's in order, then the first's Tf
  // variants (extra_min_pixels; scored for click_tpr_tf<N> only).
  struct Slot {
    std::string label, kind;
    int tf = 0;  // > 0: a Tf variant of the first detector
    std::unique_ptr<TouchDetector> detector;
    bool set_up = false;
    // An earlier POI slot that measures every frame as this one does (the
    // same band, opening and plate; another Tf or debouncing): this one
    // decides on its measurement of the frame (exact: the same events), so
    // a sweep over Tf measures each frame once. -1: none.
    int measured_by = -1;
  };
  std::vector<Slot> slots;
  std::vector<int> tfs;  // the first detector's Tf, then extra_min_pixels
  bool plate_found = false;
  TouchSetupFrames setup;
  TouchSetup touch_setup;  // what the detectors were told (render writes it as app.json)
  cv::Matx23d M, Minv;
  double px_per_mm = 0;  // menu pixels per millimetre on the plate
  PixelRect roi;         // the depth pixels the pipelines read (everything with depth_roi: full)
  int setup_frames = 0;
  // The latency observer (rig.rgb_camera), cropped to the plate's image.
  struct Observer {
    std::unique_ptr<RgbCamera> camera;
    Rigid3 world_from_camera;
    RgbBackground background;
    std::vector<cv::Mat1b> button_masks;  // per button: pixels that see its light
    // For a detector that draws no projector image: [0] a menu, [1 + b] button b lit (linear).
    std::vector<cv::Mat3f> default_images;
    std::unique_ptr<RgbCamera> reference;  // the same camera without noise
    double ambient_lux = 0;
  };
  std::unique_ptr<Observer> observer;
};

struct PoiClickRunner::Plan {
  TrialKind kind = TrialKind::kTouch;
  HandOptions ho;
  HandModel hand;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Timeline path{{Keyframe{}}};
  double t_down = -1, t_up = -1;  // the first contact's onset and lift-off (< 0: none)
  // Every contact (a reacting user taps again when nothing shows): onset, lift-off (< 0: none).
  std::vector<std::pair<double, double>> contacts;
  double lowest_mm = 0;            // the fingertip's lowest height over the plate
  int true_button = -1;
  bool pose_changes = false;  // path keys carry pose weights (start_pose)
  // A reacting user's touch: the keys (changed when the highlight is seen),
  // the reaction time, where the final lift goes, and whether it has reacted.
  std::vector<Keyframe> keys;
  bool reacts = false, reacted = false;
  double reaction_s = 0;
  Eigen::Vector3d lift_to = Eigen::Vector3d::Zero();
  double plate_top = 0, contact_threshold_m = 0;
  // Sets path from keys and finds the contacts.
  void Build() {
    path = Timeline(keys);
    contacts.clear();
    const double top = plate_top, thr = contact_threshold_m;
    for (double from = 0;;) {
      const double d = path.FirstTime([&](const Eigen::Vector3d& p) { return p.z() - top <= thr; },
                                      from, 1e-4);
      if (d < 0) break;
      const double u = path.FirstTime([&](const Eigen::Vector3d& p) { return p.z() - top > thr; },
                                      d, 1e-4);
      contacts.emplace_back(d, u);
      if (u < 0) break;
      from = u;
    }
    t_down = contacts.empty() ? -1 : contacts[0].first;
    t_up = contacts.empty() ? -1 : contacts[0].second;
  }
  // The user sees the highlight at `seen_s`: lifts a reaction time later
  // (from a hold at once; during a move, at the move's end) and leaves.
  void React(double seen_s) {
    if (!reacts || reacted) return;
    reacted = true;
    const double t = seen_s + reaction_s;
    if (t >= keys.back().t_s) return;
    size_t i = 0;
    while (i + 1 < keys.size() && keys[i + 1].t_s <= t) ++i;
    Keyframe last = keys[i + 1];
    keys.resize(i + 1);
    if ((keys[i].position - last.position).norm() < 1e-12) {  // holding: lift now
      last.t_s = t;
      if (t > keys[i].t_s + 1e-6) keys.push_back(last);
    } else {
      keys.push_back(last);  // finish the move first
    }
    Keyframe away = keys.back();
    away.t_s += 0.35, away.position = lift_to;
    keys.push_back(away);
    Build();
  }
};

double HalfClickHeight(std::vector<std::pair<double, double>> passes) {
  std::sort(passes.begin(), passes.end());
  struct Block {
    double sum_h, sum_y, n;
  };
  std::vector<Block> blocks;
  for (const auto& [h, y] : passes) {
    blocks.push_back({h, y, 1});
    while (blocks.size() > 1) {  // decreasing: a block may not exceed the one before it
      Block& prev = blocks[blocks.size() - 2];
      const Block& last = blocks.back();
      if (last.sum_y / last.n <= prev.sum_y / prev.n) break;
      prev = {prev.sum_h + last.sum_h, prev.sum_y + last.sum_y, prev.n + last.n};
      blocks.pop_back();
    }
  }
  if (blocks.empty() || blocks[0].sum_y / blocks[0].n < 0.5) return 0;
  for (size_t i = 1; i < blocks.size(); ++i) {
    const double y0 = blocks[i - 1].sum_y / blocks[i - 1].n, y1 = blocks[i].sum_y / blocks[i].n;
    if (y1 >= 0.5) continue;
    const double h0 = blocks[i - 1].sum_h / blocks[i - 1].n, h1 = blocks[i].sum_h / blocks[i].n;
    return h0 + (h1 - h0) * (y0 - 0.5) / (y0 - y1);
  }
  return passes.back().first;
}

std::vector<double> LeaveOneOutResiduals(const std::vector<Eigen::Vector2d>& errors,
                                         const std::vector<int>& groups) {
  std::map<int, std::pair<Eigen::Vector2d, int>> sum_by_group;
  for (size_t i = 0; i < errors.size(); ++i) {
    auto& [sum, n] = sum_by_group.try_emplace(groups[i], Eigen::Vector2d::Zero(), 0).first->second;
    sum += errors[i], ++n;
  }
  std::vector<double> out;
  for (size_t i = 0; i < errors.size(); ++i) {
    const auto& [sum, n] = sum_by_group.at(groups[i]);
    if (n >= 2) out.push_back((errors[i] - (sum - errors[i]) / (n - 1)).norm());
  }
  return out;
}

PoiClickRunner::PoiClickRunner(const Scenario& sc) : sc_(sc), t_(sc.Trials<PoiClickTrials>()) {}
PoiClickRunner::~PoiClickRunner() = default;

std::unique_ptr<PoiClickRunner::Rig> PoiClickRunner::BuildRig(ThreadPool& pool,
                                                              size_t set_up_slots) const {
  auto rig = std::make_unique<Rig>();
  Rig& r = *rig;
  r.world = sc_.world;
  Rng plate_rng(StreamKey(sc_.seed, 0, "plate_rotation"));
  const double plate_rot = t_.plate_rotation_deg.Sample(plate_rng) * M_PI / 180;
  Scene empty;
  for (auto& o : r.world.objects) {
    if (o.id == t_.plate_object_id) {
      o.world_from_object.linear() =
          Eigen::AngleAxisd(plate_rot, Eigen::Vector3d::UnitZ()) * o.world_from_object.linear();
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
  const RayTracer empty_tracer(empty);
  r.setup.empty = r.sensor
                      ->Capture(empty_tracer, r.world_from_camera,
                                StreamKey(sc_.seed, 0, "setup_depth_noise"), 0, pool)
                      .frame;
  for (const auto& d : t_.detectors) r.slots.push_back({d.label, d.kind, 0, d.make()});
  // Tf variants of the first detector (a poi one: the parser checks), from its own options.
  const auto* first_poi = dynamic_cast<const PoiTouchDetector*>(r.slots[0].detector.get());
  const PoiTouchOptions base = first_poi ? first_poi->options() : t_.touch;
  r.tfs = {base.min_pixels};
  for (int tf : t_.extra_min_pixels) {
    PoiTouchOptions o = base;
    o.min_pixels = tf;
    r.tfs.push_back(tf);
    r.slots.push_back(
        {"tf" + std::to_string(tf), "poi", tf, std::make_unique<PoiTouchDetector>(o)});
  }
  int surface_frames = 1;
  for (const auto& slot : r.slots)
    surface_frames = std::max(surface_frames, slot.detector->SurfaceFramesWanted());
  for (int i = 0; i < surface_frames; ++i)
    r.setup.surface.push_back(r.sensor
                                  ->Capture(*r.world_tracer, r.world_from_camera,
                                            StreamKey(sc_.seed, 1 + i, "setup_depth_noise"), 0,
                                            pool)
                                  .frame);
  r.setup_frames = 1 + surface_frames;
  // The app places its menu on the plate it finds (the POI system's plate
  // finder with the scenario's top-level options); every detector is told where.
  PoiTouchPipeline app(t_.touch, r.menu, mapping);
  r.plate_found = app.SetReference(r.setup.empty) && app.DetectPlate(r.setup.surface[0]);
  if (!r.plate_found) return rig;
  TouchSetup setup;
  setup.depth_intrinsics = k;
  setup.fps = r.sensor->options().fps;
  setup.menu = r.menu;
  setup.menu_to_projector = app.plate()->menu_to_projector;
  setup.projector_size = {r.proj->options().intrinsics.width, r.proj->options().intrinsics.height};
  setup.plate_height_mm = app.plate()->height_mm;
  setup.calibration = mapping;
  bool whole_frame = !t_.depth_roi_plate;
  cv::Rect u;
  r.touch_setup = setup;
  for (size_t i = 0; i < r.slots.size(); ++i) {
    auto& slot = r.slots[i];
    if (i >= set_up_slots) {  // not run here (scoring an event log, rendering)
      slot.set_up = true;
      continue;
    }
    // Each detector gets the surface frames it asked for (the first N of the
    // same frames), whatever the other detectors of the scenario want.
    TouchSetupFrames own;
    own.empty = r.setup.empty;
    own.surface.assign(
        r.setup.surface.begin(),
        r.setup.surface.begin() + std::max(1, std::min(int(r.setup.surface.size()),
                                                       slot.detector->SurfaceFramesWanted())));
    std::string why;
    slot.set_up = slot.detector->SetUp(setup, own, &why);
    if (!slot.set_up) continue;
    const cv::Rect roi = slot.detector->InputRoi();
    if (roi.area() == 0) whole_frame = true;
    u = u.area() ? (u | roi) : roi;
  }
  // (Not with measured processing times: there a slot's own wall time is its chain's input.)
  for (size_t i = 0; i < r.slots.size() && !t_.latency.measured_processing; ++i) {
    const TouchDetector* a = r.slots[i].detector.get();
    for (size_t j = 0; j < i && a && r.slots[i].set_up && i < set_up_slots; ++j) {
      const TouchDetector* b = r.slots[j].detector.get();
      if (b && r.slots[j].set_up && r.slots[j].measured_by < 0 && a->MeasuresLike(*b)) {
        r.slots[i].measured_by = int(j);
        break;
      }
    }
  }
  // The first detector failing to set up fails the run as a missing plate did.
  if (!r.slots[0].set_up) {
    r.plate_found = false;
    return rig;
  }
  if (!whole_frame) r.roi = {u.x, u.y, u.x + u.width, u.y + u.height};
  r.M = app.plate()->menu_to_projector;
  cv::invertAffineTransform(r.M, r.Minv);
  // Menu pixels per millimetre along the plate (the menu's top edge, on the plate).
  r.px_per_mm =
      r.menu.size.width /
      (1000 * (ProjectorRayAtZ(*r.proj, Apply(r.M, {0, 0}), r.plate_top) -
               ProjectorRayAtZ(*r.proj, Apply(r.M, {double(r.menu.size.width), 0}), r.plate_top))
                  .norm());
  if (sc_.rgb_camera) BuildObserver(r, pool);
  return rig;
}

// The observer camera cropped to the plate, with the plate's cast, each
// button's pixels, and a menu for detectors that draw no projector image.
void PoiClickRunner::BuildObserver(Rig& r, ThreadPool& pool) const {
  auto obs = std::make_unique<Rig::Observer>();
  const cv::Size proj_size(r.proj->options().intrinsics.width,
                           r.proj->options().intrinsics.height);
  for (int lit = -1; lit < int(r.menu.buttons.size()); ++lit) {
    // A dark menu with grey buttons; the pressed one white (for detectors that draw none).
    cv::Mat3b menu(r.menu.size, cv::Vec3b(30, 30, 30));
    for (int b = 0; b < int(r.menu.buttons.size()); ++b)
      cv::rectangle(menu, r.menu.buttons[size_t(b)],
                    b == lit ? cv::Scalar(255, 255, 255) : cv::Scalar(120, 120, 120), cv::FILLED);
    cv::Mat3b shown(proj_size, cv::Vec3b(0, 0, 0));
    cv::warpAffine(menu, shown, r.M, proj_size, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    obs->default_images.push_back(r.proj->Linearize(shown));
  }
  // The plate's top corners in the full observer image: the crop, 8 px wider.
  const RgbCameraOptions full = sc_.rgb_camera->options;
  obs->world_from_camera = sc_.rgb_camera->WorldFromSensor();
  const Rigid3 cfw = obs->world_from_camera.inverse();
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (const auto& o : r.world.objects) {
    if (o.id != t_.plate_object_id) continue;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d c = o.world_from_object * Eigen::Vector3d((i & 1 ? 0.5 : -0.5) * o.size_m.x(),
                                                                      (i & 2 ? 0.5 : -0.5) * o.size_m.y(),
                                                                      0.5 * o.size_m.z());
      const Eigen::Vector3d pc = cfw * c;
      if (pc.z() <= 0) throw InputError(sc_.rgb_camera_where, "rig.rgb_camera: the plate is behind the latency observer");
      const Eigen::Vector2d px = full.intrinsics.Project(pc);
      x0 = std::min(x0, px.x()), y0 = std::min(y0, px.y());
      x1 = std::max(x1, px.x()), y1 = std::max(y1, px.y());
    }
  }
  const int W = full.intrinsics.width, H = full.intrinsics.height;
  const int cx0 = std::clamp(int(std::floor(x0)) - 8, 0, W), cy0 = std::clamp(int(std::floor(y0)) - 8, 0, H);
  const int cx1 = std::clamp(int(std::ceil(x1)) + 8, 0, W), cy1 = std::clamp(int(std::ceil(y1)) + 8, 0, H);
  if (cx1 - cx0 < 8 || cy1 - cy0 < 8)
    throw InputError(sc_.rgb_camera_where, "rig.rgb_camera: the plate is not in the latency observer's image");
  RgbCameraOptions crop = full.Cropped(cx0, cy0, cx1, cy1);
  obs->camera = std::make_unique<RgbCamera>(crop);
  obs->background = obs->camera->Background(*r.world_tracer, obs->world_from_camera, r.proj.get(), pool);
  obs->ambient_lux = AmbientLux(t_.observer_ambient);
  // Each button's pixels: where the plate is lit by the button's inner 80%.
  Projector menu_shown = *r.proj;
  menu_shown.ShowStillLinear(obs->default_images[0]);
  const RgbCapture truth = obs->camera->Capture(*r.world_tracer, obs->world_from_camera,
                                                &menu_shown, 0, 0, 0, pool, true);
  for (const cv::Rect& b : r.menu.buttons) {
    cv::Mat1b mask(truth.gt_ids.size(), uchar(0));
    for (int v = 0; v < mask.rows; ++v)
      for (int u = 0; u < mask.cols; ++u) {
        const cv::Vec2f q = truth.gt_projector_uv(v, u);
        if (std::isnan(q[0]) || truth.gt_ids(v, u) != t_.plate_object_id) continue;
        const cv::Point2d m = Apply(r.Minv, {q[0], q[1]});
        mask(v, u) = std::abs(m.x - (b.x + b.width / 2.0)) < 0.4 * b.width &&
                     std::abs(m.y - (b.y + b.height / 2.0)) < 0.4 * b.height;
      }
    if (cv::countNonZero(mask) < 4)
      throw InputError(sc_.rgb_camera_where,
                       "rig.rgb_camera: a menu button covers fewer than 4 of the latency observer's pixels");
    obs->button_masks.push_back(mask);
  }
  RgbCameraOptions clean = crop;
  clean.noise = false;
  obs->reference = std::make_unique<RgbCamera>(clean);
  r.observer = std::move(obs);
}

PoiClickRunner::Plan PoiClickRunner::PlanTrial(const Rig& rig, int trial) const {
  Plan pl;
  const int a = t_.touch_trials, b = a + t_.hover_trials, c = b + t_.near_miss_trials;
  pl.kind = trial < a   ? TrialKind::kTouch
            : trial < b ? TrialKind::kHover
            : trial < c ? TrialKind::kNearMiss
                        : TrialKind::kDrag;
  Rng rng(StreamKey(sc_.seed, trial, "poi_trial"));
  pl.ho.scale = t_.hand_scale.Sample(rng);
  pl.ho.capsule_segments = 16;
  pl.hand = PoseHand(pl.ho, HandJoints::Of(HandPose::kPoint));
  const double yaw = rng.Uniform(0, 2 * M_PI), pitch = t_.pitch_deg.Sample(rng) * M_PI / 180;
  pl.R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()))
             .toRotationMatrix();
  // Target: a button, an offset from its centre, projected onto the plate.
  const uint64_t draw = rng.Bits();
  const int button = t_.targets_in_turn ? trial % int(rig.menu.buttons.size())
                                        : int(draw % rig.menu.buttons.size());
  const cv::Rect& br = rig.menu.buttons[button];
  const cv::Point2d target_menu(
      br.x + br.width / 2.0 + t_.target_offset_mm.Sample(rng) * rig.px_per_mm,
      br.y + br.height / 2.0 + t_.target_offset_mm.Sample(rng) * rig.px_per_mm);
  pl.target = ProjectorRayAtZ(*rig.proj, Apply(rig.M, target_menu), rig.plate_top);
  const double approach = t_.approach_s.Sample(rng), dwell = t_.dwell_s.Sample(rng);
  // The approach starts 12 cm from the target: straight above it, or tilted
  // back along the finger by approach_angle_deg (from a stream of its own, so
  // the other draws do not depend on it).
  Rng angle_rng(StreamKey(sc_.seed, trial, "poi_approach_angle"));
  const double tilt = t_.approach_angle_deg.Sample(angle_rng) * M_PI / 180;
  const Eigen::Vector3d back =
      -Eigen::Vector3d(std::cos(yaw + M_PI / 2), std::sin(yaw + M_PI / 2), 0);
  const Eigen::Vector3d up =
      0.12 * (std::cos(tilt) * Eigen::Vector3d::UnitZ() + std::sin(tilt) * back);
  std::vector<Keyframe> keys;
  if (pl.kind == TrialKind::kHover) {
    const double h = t_.hover_height_m.Sample(rng);
    pl.lowest_mm = 1000 * h;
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
    const Eigen::Vector3d end = ProjectorRayAtZ(
        *rig.proj, Apply(rig.M, {ob.x + ob.width / 2.0, ob.y + ob.height / 2.0}), rig.plate_top);
    const double slide = t_.drag_s.Sample(rng);
    keys = {{0, pl.target + up},
            {approach, pl.target},
            {approach + dwell / 2, pl.target},
            {approach + dwell / 2 + slide, end},
            {approach + dwell + slide, end},
            {approach + dwell + slide + 0.35, end + up}};
  } else if (pl.kind == TrialKind::kTouch && t_.user.reacts) {
    // As if no highlight ever came: every attempt held max_dwell_s; React
    // cuts it short when one does.
    pl.reacts = true;
    Rng user_rng(StreamKey(sc_.seed, trial, "user_reaction"));
    pl.reaction_s = t_.user.reaction_ms.Sample(user_rng) / 1000;
    pl.lift_to = pl.target + up;
    const Eigen::Vector3d low = pl.target, retap = low + Eigen::Vector3d(0, 0, t_.user.retap_height_m);
    keys = {{0, pl.target + up}, {approach, low}};
    for (int a = 0; a < t_.user.attempts; ++a) {
      const double t = keys.back().t_s + t_.user.max_dwell_s;
      keys.push_back({t, low});
      if (a + 1 < t_.user.attempts)
        keys.push_back({t + t_.user.retap_s / 2, retap}), keys.push_back({t + t_.user.retap_s, low});
    }
    keys.push_back({keys.back().t_s + 0.35, pl.target + up});
    (void)dwell;  // drawn all the same: the other draws stay where they were
  } else {
    const double h = pl.kind == TrialKind::kTouch ? 0 : t_.near_miss_height_m.Sample(rng);
    pl.lowest_mm = 1000 * h;
    const Eigen::Vector3d low = pl.target + Eigen::Vector3d(0, 0, h);
    keys = {{0, pl.target + up},
            {approach, low},
            {approach + dwell, low},
            {approach + dwell + 0.35, pl.target + up}};
  }
  // The hand forms its pointing pose from start_pose over the approach
  // (min-jerk, like the motion); with start_pose point it keeps one pose.
  if (t_.start_pose != HandPose::kPoint) {
    std::vector<double> from(4, 0.0), to(4, 0.0);
    from[int(t_.start_pose)] = 1, to[int(HandPose::kPoint)] = 1;
    for (size_t i = 0; i < keys.size(); ++i) keys[i].weights = i == 0 ? from : to;
    pl.pose_changes = true;
  }
  pl.keys = keys;
  pl.plate_top = rig.plate_top;
  pl.contact_threshold_m = t_.contact_threshold_mm / 1000;
  pl.Build();
  if (pl.kind == TrialKind::kTouch) {
    // The true button: the one whose projected light falls on the contact point.
    Eigen::Vector2d q;
    rig.proj->ProjectToPixel(pl.target, &q);
    pl.true_button = rig.menu.ButtonAt(cv::Point2f(Apply(rig.Minv, {q.x(), q.y()})));
  }
  return pl;
}

namespace {

// The trial's hand over time: its pose (fixed, or blended along the path's
// pose weights), its surface as a rigid tracer (capsules, or the skinned glTF
// posed to the same joints; rebuilt only when the pose changes) and where
// it is (its contact point follows the path).
class TrialHand {
 public:
  TrialHand(const PoiClickRunner::Plan& pl, const Material& skin,
            std::shared_ptr<const SkinnedMesh> gltf)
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
    const Rigid3 world_from_hand = WorldFromHand(model_, t);
    tracer_->SetPose(world_from_hand);
    return world_from_hand;
  }
  const RayTracer& tracer() const { return *tracer_; }
  const HandModel& model() const { return model_; }
  // The hand as a camera sees it over its frame's window: keyframes of its
  // pose and articulation (motion blur, rolling shutter).
  std::unique_ptr<RayTracer> Over(std::pair<double, double> window) const {
    return std::make_unique<RayTracer>(KeyframedScene(
        [&](double t) {
          const HandModel m = pl_.pose_changes
                                  ? PoseHand(pl_.ho, HandJoints::FromWeights(pl_.path.WeightsAt(t)))
                                  : model_;
          return Object(m, WorldFromHand(m, t));
        },
        window));
  }

 private:
  Rigid3 WorldFromHand(const HandModel& m, double t) const {
    // The index tip's lowest point, in the hand frame: where it meets the plate.
    const Eigen::Vector3d contact_in_hand =
        FingertipSupport(m, 8, -(pl_.R.transpose() * Eigen::Vector3d::UnitZ()));
    Rigid3 world_from_hand = Rigid3::Identity();
    world_from_hand.linear() = pl_.R;
    world_from_hand.translation() = pl_.path.PositionAt(t) - pl_.R * contact_in_hand;
    return world_from_hand;
  }
  SceneObject Object(const HandModel& m, const Rigid3& world_from_hand) const {
    SceneObject o = HandObject(kHandId, pl_.ho, m, world_from_hand, skin_);
    if (gltf_) o.mesh = gltf_->Pose(HandSkeletonPoses(*gltf_, m));
    return o;
  }
  void Rebuild() {
    Scene s;
    s.objects.push_back(Object(model_, Rigid3::Identity()));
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

// A trial's frame times: sensor frames sample the path at their exposure
// midpoints, until 0.2 s past its end.
std::vector<double> FrameTimes(const PoiClickRunner::Rig& r, const PoiClickRunner::Plan& pl) {
  const double dt = 1.0 / r.sensor->options().fps;
  std::vector<double> times;
  for (double time = 0.5 * dt; time <= pl.path.end_s() + 0.2; time += dt) times.push_back(time);
  return times;
}

// The seed of a trial's latency-chain draws.
uint64_t ChainKey(const Scenario& sc, int trial) {
  return StreamKey(sc.seed, uint64_t(trial), "latency_chain");
}

// A trial's frames in order; `fn` returns false to stop early. `fn` may
// change the plan's future (Plan::React).
//
// With `cached`: its `stored` frames (the trial's, read from the frame cache:
// the region of each) replace rendering: no hand is posed and each frame is
// its stored region, 0 outside it, as CaptureOver gives it (TrialFrame::hand
// is null); or the region of each rendered frame is appended to its `record`.
struct CachedFrames {
  cv::Rect region;  // the part of each frame stored, inside the image
  const std::vector<cv::Mat1w>* stored = nullptr;
  std::vector<cv::Mat1w>* record = nullptr;
};
void ForEachFrame(const PoiClickRunner::Rig& r, const PoiClickRunner::Plan& pl, int trial,
                  const Scenario& sc, const PoiClickTrials& t, ThreadPool& pool, DepthWorkspace* ws,
                  const PixelRect& roi, const std::function<bool(const TrialFrame&)>& fn,
                  const CachedFrames& cached = {}) {
  const std::vector<cv::Mat1w>* stored = cached.stored;
  std::optional<TrialHand> hand;
  if (!stored) hand.emplace(pl, Skin(), t.hand_gltf);
  const auto& k = r.sensor->options().intrinsics;
  if (stored) {
    ws->capture.frame.intrinsics = k;
    ws->capture.frame.depth_mm = cv::Mat1w::zeros(k.height, k.width);
    ws->capture.gt_planar_z_m.release(), ws->capture.gt_ids.release();
  }
  // The path may change as the frames go (a reacting user): its end is read
  // every frame; the times are FrameTimes'.
  const double dt = 1.0 / r.sensor->options().fps;
  double time = 0.5 * dt;
  for (int frame = 0; time <= pl.path.end_s() + 0.2; ++frame, time += dt) {
    TrialFrame f;
    f.t = time, f.index = frame;
    if (stored) {
      ws->capture.frame.timestamp_s = time;
      (*stored)[size_t(frame)].copyTo(ws->capture.frame.depth_mm(cached.region));
      f.capture = &ws->capture;
    } else {
      f.hand = &hand->model();
      f.world_from_hand = hand->At(time);
      f.capture = &r.sensor->CaptureOver(
          r.background, hand->tracer(),
          StreamKey(sc.seed, (uint64_t(trial) << 16) + frame, "depth_noise"), time, pool, ws, roi);
      if (cached.record) cached.record->push_back(f.capture->frame.depth_mm(cached.region).clone());
    }
    f.in_contact = pl.path.PositionAt(time).z() - r.plate_top <= t.contact_threshold_mm / 1000;
    if (!fn(f)) return;
  }
}

const char* KindName(TrialKind k) {
  return k == TrialKind::kTouch      ? "touch"
         : k == TrialKind::kHover    ? "hover"
         : k == TrialKind::kNearMiss ? "near_miss"
                                     : "drag";
}

}  // namespace

namespace {

// Drag trials: the frames with the finger in contact over a button, and that button.
std::vector<std::pair<int, int>> DragContactFrames(const PoiClickRunner::Rig& r,
                                                   const PoiClickRunner::Plan& pl,
                                                   const PoiClickTrials& t) {
  std::vector<std::pair<int, int>> out;
  const std::vector<double> times = FrameTimes(r, pl);
  for (int f = 0; f < int(times.size()); ++f) {
    const Eigen::Vector3d p = pl.path.PositionAt(times[size_t(f)]);
    if (p.z() - r.plate_top > t.contact_threshold_mm / 1000) continue;
    // The button whose light falls on the finger's contact point now.
    Eigen::Vector2d px;
    if (!r.proj->ProjectToPixel(p, &px)) continue;
    const int under = r.menu.ButtonAt(cv::Point2f(Apply(r.Minv, {px.x(), px.y()})));
    if (under >= 0) out.emplace_back(f, under);
  }
  return out;
}

// The stages of latency to the photon, in order (metric latency_stage_<name>_ms_mean).
constexpr const char* kStages[] = {"detection",  "sensor", "transfer",   "queue",         "processing",
                                   "render",     "vsync_wait", "projector_lag", "scanout"};
constexpr int kNumStages = 9;

// The first row of the projector image the highlight of `button` lights.
double ButtonTopRow(const PoiClickRunner::Rig& r, int button) {
  const cv::Rect& b = r.menu.buttons[size_t(button)];
  double top = INFINITY;
  for (const cv::Point2d c : {cv::Point2d(b.x, b.y), cv::Point2d(b.x + b.width, b.y),
                              cv::Point2d(b.x, b.y + b.height),
                              cv::Point2d(b.x + b.width, b.y + b.height)})
    top = std::min(top, Apply(r.M, c).y);
  return std::max(0.0, top);
}

// Latency to the photon of the down event `down` (index into `events`) of a
// trial whose true contact began at t_down: false if its highlight was never
// on the surface (the app's image with it was replaced unseen before its up
// event). Fills the stage times (seconds).
bool PhotonStages(const PoiClickRunner::Rig& r, const std::vector<ChainFrame>& chain,
                  const std::vector<LoggedEvent>& events, size_t down, double t_down,
                  double stages[kNumStages]) {
  const LoggedEvent& e = events[down];
  int up_frame = 1 << 30;
  for (size_t j = down + 1; j < events.size(); ++j)
    if (events[j].event.kind == TouchEvent::kUp) {
      up_frame = events[j].frame;
      break;
    }
  const ChainFrame* taken = FindFrame(chain, e.frame);
  if (!taken) return false;
  const auto first = chain.begin() + (taken - chain.data());
  for (auto it = first; it != chain.end() && it->frame < up_frame; ++it) {
    const double vsync = r.proj->VsyncAtOrAfter(it->ready_s);
    if (std::next(it) != chain.end() && r.proj->VsyncAtOrAfter(std::next(it)->ready_s) <= vsync)
      continue;  // replaced before its vsync
    const ChainFrame& f = *first;
    const double s[kNumStages] = {f.exposure_s - t_down,
                                  f.sensor_out_s - f.exposure_s,
                                  f.at_app_s - f.sensor_out_s,
                                  f.start_s - f.at_app_s,
                                  f.done_s - f.start_s,
                                  f.ready_s - f.done_s,
                                  vsync - f.ready_s,
                                  r.proj->ShownFrom(it->ready_s) - vsync,
                                  r.proj->RowDelayS(ButtonTopRow(r, e.event.button))};
    std::copy(s, s + kNumStages, stages);
    return true;
  }
  return false;
}

// A touch's downs inside its click windows (each contact's onset to its
// lift-off plus the bound); returns the index in `events` of the first, or
// -1, and (if asked) the contact whose window holds it.
int WindowDowns(const PoiClickRunner::Plan& pl, const std::vector<LoggedEvent>& events,
                double bound_s, std::vector<TouchEvent>* in, int* contact = nullptr) {
  int first = -1;
  for (size_t i = 0; i < events.size(); ++i) {
    const TouchEvent& e = events[i].event;
    if (e.kind != TouchEvent::kDown) continue;
    int within = -1;
    for (size_t c = 0; c < pl.contacts.size(); ++c) {
      const auto& [down, up] = pl.contacts[c];
      if (e.timestamp_s >= down && e.timestamp_s <= (up >= 0 ? up : pl.path.end_s()) + bound_s)
        within = int(c);  // the latest contact begun before it
    }
    if (within < 0) continue;
    if (first < 0) {
      first = int(i);
      if (contact) *contact = within;
    }
    if (in) in->push_back(e);
  }
  return first;
}

// A reacting user sees the highlight of a down event the app produced from
// `frame` (any button: the system answered) from its first vsync plus the
// lag and scan-out, and reacts.
void SeeFeedback(const PoiClickRunner::Rig& r, const ChainFrame& frame, const TouchEvent& down,
                 PoiClickRunner::Plan* pl) {
  pl->React(r.proj->ShownFrom(frame.ready_s) + r.proj->RowDelayS(ButtonTopRow(r, down.button)));
}

// A detector's app takes `f` unless its latency chain drops it (the app still
// busy): the detector runs, its wall time goes to *seconds (if given), and a reacting
// `user` (the first detector's) sees each click-down's highlight. The events
// (none for a dropped frame) go to `log`.
// `measured` (if given) is an earlier slot's detector that MeasuresLike `det`
// and processed this frame just now. Returns whether `det` took the frame.
bool TakeFrame(const PoiClickRunner::Rig& r, const PoiClickTrials& t, int trial,
               const TrialFrame& f, TouchDetector& det, LatencyChain& chain,
               PoiClickRunner::Plan* user, double* seconds, std::vector<LoggedEvent>* log,
               const TouchDetector* measured = nullptr) {
  if (!chain.Takes(f.index)) return false;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<TouchEvent> out =
      measured ? det.ProcessMeasured(*measured, f.capture->frame) : det.Process(f.capture->frame);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (seconds) *seconds += took;
  chain.Done(f.index, t.latency.measured_processing ? took : -1);
  for (const TouchEvent& e : out) {
    if (log) log->push_back({trial, f.index, e});
    if (user && e.kind == TouchEvent::kDown) SeeFeedback(r, chain.frames().back(), e, user);
  }
  return true;
}

// What the latency observer saw of one touch.
struct Observation {
  bool exact = false;  // the highlight was shown (latency to the photon is defined)
  bool seen = false;   // the observer saw it light up
  double exact_ms = 0, observed_ms = 0;
  int frames = 0;      // observer frames rendered
};

// Films a clicked touch with the observer: the app's image after each frame
// it took goes to a projector of its own; the observer, free-running at its
// frame rate with a seeded phase, films from two frames before contact until
// it sees the highlight or the touch's click window ends.
// `images` are the app's images as (first frame showing it, linear image), in
// order; the first is up before the trial.
Observation Observe(const PoiClickRunner::Rig& r, const PoiClickRunner::Plan& pl, int trial,
                    const std::vector<LoggedEvent>& events, const std::vector<ChainFrame>& chain,
                    const std::vector<std::pair<int, cv::Mat3f>>& images, const Scenario& sc,
                    const PoiClickTrials& t, ThreadPool& pool, RgbWorkspace* ws) {
  Observation out;
  int contact = 0;
  const int first = WindowDowns(pl, events, t.latency_bound_ms / 1000, nullptr, &contact);
  if (first < 0 || images.empty()) return out;
  const double t_down = pl.contacts[size_t(contact)].first;
  double st[kNumStages];
  if (PhotonStages(r, chain, events, size_t(first), t_down, st)) {
    out.exact = true;
    for (double x : st) out.exact_ms += 1000 * x;
  }
  const auto& obs = *r.observer;
  // The image current after frame f.
  const auto image_after = [&](int f) -> const cv::Mat3f& {
    size_t i = 0;
    while (i + 1 < images.size() && images[i + 1].first <= f) ++i;
    return images[i].second;
  };
  Projector proj = *r.proj;
  proj.ShowStillLinear(images[0].second);
  for (const ChainFrame& f : chain) proj.SubmitLinear(image_after(f.frame), f.ready_s);
  // What the clicked button looks like unlit and lit, to a person who knows
  // the menu: the plate without the hand under the image before the trial
  // and the one the click brought.
  const auto look = [&](const cv::Mat3f& image) {
    Projector still = *r.proj;
    still.ShowStillLinear(image);
    cv::Mat3f f;
    obs.reference->Capture(*r.world_tracer, obs.world_from_camera, &still, 0, obs.ambient_lux, 0,
                           pool)
        .image.convertTo(f, CV_32F);
    return f;
  };
  const cv::Mat3f unlit = look(images[0].second), lit = look(image_after(events[size_t(first)].frame));
  const int button = events[size_t(first)].event.button;
  const cv::Mat1b& mask = obs.button_masks[size_t(button)];
  const auto dist = [](const cv::Vec3f& a, const cv::Vec3f& b) { return float(cv::norm(a - b)); };
  double contrast = 0;
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u)
      if (mask(v, u)) contrast += dist(unlit(v, u), lit(v, u));
  if (contrast < 16 * cv::countNonZero(mask)) return out;  // the highlight is not visible
  const double dt = 1 / obs.camera->options().fps;
  Rng phase_rng(StreamKey(sc.seed, uint64_t(trial), "observer_phase"));
  const double phase = phase_rng.Uniform(0, dt);
  // To the end of the click window (a click later is not this touch's).
  const double up = pl.contacts[size_t(contact)].second;
  const double to = std::min((up >= 0 ? up : pl.path.end_s()) + t.latency_bound_ms / 1000,
                             pl.path.end_s() + 0.2);
  const double from = t_down - 2 * dt;
  TrialHand hand(pl, Skin(), t.hand_gltf);
  // Frame by frame until the button shows its highlight: of its pixels that
  // look unlit in the contact frame (not hidden by the finger or in the
  // hand's shadow), half closer to lit than to unlit.
  double t_contact = NAN;
  cv::Mat1b visible;
  int n_visible = 0;
  for (double k = std::ceil((from - phase) / dt);; ++k) {
    const double time = phase + k * dt;
    if (time > to) break;
    const auto moving = hand.Over(obs.camera->Window(time));
    const RgbCapture c = obs.camera->CaptureOver(
        obs.background, *moving, &proj, time, obs.ambient_lux,
        StreamKey(sc.seed, (uint64_t(trial) << 16) + uint64_t(out.frames), "observer_noise"), pool,
        ws);
    ++out.frames;
    if (time < t_down) continue;
    const auto px = [&](int v, int u) {
      const cv::Vec3b b = c.image(v, u);
      return cv::Vec3f(b[0], b[1], b[2]);
    };
    if (std::isnan(t_contact)) {  // the contact frame
      t_contact = time;
      visible = cv::Mat1b(mask.size(), uchar(0));
      for (int v = 0; v < mask.rows; ++v)
        for (int u = 0; u < mask.cols; ++u)
          if (mask(v, u) && dist(px(v, u), unlit(v, u)) <= 12) visible(v, u) = 1, ++n_visible;
      if (n_visible < 4) break;  // the button cannot be seen
    }
    int now_lit = 0;
    for (int v = 0; v < mask.rows; ++v)
      for (int u = 0; u < mask.cols; ++u)
        now_lit += visible(v, u) && dist(px(v, u), lit(v, u)) < dist(px(v, u), unlit(v, u));
    if (2 * now_lit >= n_visible) {
      out.seen = true;
      out.observed_ms = 1000 * (time - t_contact);
      break;
    }
  }
  return out;
}

// The observer's metrics over the touches it filmed.
void ObservedMetrics(const std::vector<Observation>& obs, Metrics* m) {
  std::vector<double> seen, diff;
  int exact = 0;
  for (const Observation& o : obs) {
    exact += o.exact;
    if (!o.seen) continue;
    seen.push_back(o.observed_ms);
    if (o.exact) diff.push_back(o.observed_ms - o.exact_ms);
  }
  if (exact) (*m)["observed_seen_rate"] = double(diff.size()) / exact;
  if (seen.empty()) return;
  double sum = 0, sum2 = 0;
  for (double x : seen) sum += x;
  const double mean = sum / seen.size();
  for (double x : seen) sum2 += (x - mean) * (x - mean);
  (*m)["observed_touches"] = double(seen.size());
  (*m)["observed_latency_ms_mean"] = mean;
  (*m)["observed_latency_ms_std"] = seen.size() > 1 ? std::sqrt(sum2 / (seen.size() - 1)) : 0;
  (*m)["observed_latency_ms_max"] = *std::max_element(seen.begin(), seen.end());
  if (!diff.empty()) {
    double d = 0, worst = 0;
    for (double x : diff) d += x, worst = std::max(worst, std::abs(x));
    (*m)["observed_minus_exact_ms_mean"] = d / diff.size();
    (*m)["observed_minus_exact_ms_max_abs"] = worst;
  }
}

// One detector's metrics from its events over every trial (by trial, in order).
// A touch's click counts only between contact onset and lift-off plus
// latency_bound_ms; a click outside that window is an extra click.
Metrics ScoreEvents(const PoiClickRunner::Rig& r, const std::vector<PoiClickRunner::Plan>& plans,
                    const std::vector<std::vector<LoggedEvent>>& by_trial,
                    const std::vector<std::vector<ChainFrame>>& chains, const PoiClickTrials& t,
                    const std::string& label = "", PoiCurves* curves = nullptr,
                    bool first_detector = true) {
  int tp = 0, wrong = 0, extra = 0, tn = 0, negatives = 0, touches = 0;
  int attempts_sum = 0, first_attempt = 0, within_3 = 0;
  std::vector<double> latencies, position_errors, to_event, to_photon;
  double stage_sum[kNumStages] = {};
  std::vector<Eigen::Vector2d> click_errors;
  std::vector<int> click_buttons;
  std::vector<std::pair<double, double>> passes;  // (lowest height mm, clicked)
  int drag_contact = 0, drag_tracked = 0;
  const double bound_s = t.latency_bound_ms / 1000;
  for (size_t trial = 0; trial < plans.size(); ++trial) {
    const PoiClickRunner::Plan& pl = plans[trial];
    std::vector<TouchEvent> d;
    for (const LoggedEvent& e : by_trial[trial])
      if (e.event.kind == TouchEvent::kDown) d.push_back(e.event);
    if (pl.kind == TrialKind::kTouch) {
      ++touches;
      std::vector<TouchEvent> in;
      // index in by_trial[trial] of the window's first down
      int contact = 0;
      const size_t first_in =
          size_t(std::max(0, WindowDowns(pl, by_trial[trial], bound_s, &in, &contact)));
      const double t_down = in.empty() ? 0 : pl.contacts[size_t(contact)].first;
      attempts_sum += int(pl.contacts.size());
      if (!in.empty()) {
        first_attempt += contact == 0;
        within_3 += contact < 3;
      }
      tp += d.size() == 1 && in.size() == 1 && in[0].button == pl.true_button;
      extra += d.size() > in.size() || in.size() > 1;
      wrong += !in.empty() && in[0].button != pl.true_button;
      passes.emplace_back(pl.lowest_mm, in.empty() ? 0 : 1);
      if (!in.empty()) {
        latencies.push_back(1000 * (in[0].timestamp_s - t_down));
        const std::vector<ChainFrame>& chain = chains[trial];
        const int frame = by_trial[trial][first_in].frame;
        if (const ChainFrame* f = FindFrame(chain, frame))
          to_event.push_back(1000 * (f->done_s - t_down));
        double st[kNumStages];
        if (PhotonStages(r, chain, by_trial[trial], first_in, t_down, st)) {
          double sum = 0;
          for (int i = 0; i < kNumStages; ++i) stage_sum[i] += st[i], sum += st[i];
          to_photon.push_back(1000 * sum);
        }
        const Eigen::Vector3d p = ProjectorRayAtZ(*r.proj, Apply(r.M, in[0].menu_px), r.plate_top);
        click_errors.push_back(1000 * (p - pl.target).head<2>());
        click_buttons.push_back(pl.true_button);
        position_errors.push_back(click_errors.back().norm());
      }
    } else if (pl.kind == TrialKind::kDrag) {
      // The button held after each frame, from the events up to it.
      const auto& events = by_trial[trial];
      size_t next = 0;
      int pressed = -1, frame = 0;
      for (const auto& [f, under] : DragContactFrames(r, pl, t)) {
        for (; frame <= f; ++frame)
          for (; next < events.size() && events[next].frame <= frame; ++next)
            pressed = events[next].event.kind == TouchEvent::kDown ? events[next].event.button : -1;
        ++drag_contact, drag_tracked += pressed == under;
      }
    } else {
      ++negatives;
      tn += d.empty();
      passes.emplace_back(pl.lowest_mm, d.empty() ? 0 : 1);
    }
  }
  Metrics m;
  // Rates only where there were trials to take them over.
  if (touches) {
    m["click_tpr"] = double(tp) / touches;
    m["wrong_button_rate"] = double(wrong) / touches;
    m["extra_click_rate"] = double(extra) / touches;
    if (t.user.reacts && first_detector) {  // the user taps again while nothing shows
      m["click_first_attempt_rate"] = double(first_attempt) / touches;
      m["click_within_3_attempts_rate"] = double(within_3) / touches;
      m["attempts_mean"] = double(attempts_sum) / touches;
    }
    // Censored latency: the share of all touches clicked within each bound.
    const auto clicked_within = [&](int ms) {
      return double(std::count_if(latencies.begin(), latencies.end(),
                                  [&](double l) { return l <= ms; })) /
             touches;
    };
    for (const int ms : {100, 200, 500})
      m["clicked_within_" + std::to_string(ms) + "ms"] = clicked_within(ms);
    if (curves)
      for (int ms = 0; ms <= 1000; ms += 10) {
        char row[128];
        std::snprintf(row, sizeof row, "%s,%d,%.6f\n", label.c_str(), ms, 1 - clicked_within(ms));
        curves->survival += row;
      }
  }
  if (negatives) m["click_tnr"] = double(tn) / negatives;
  if (drag_contact) m["drag_tracked_fraction"] = double(drag_tracked) / drag_contact;
  if (negatives) {  // (touches alone, all at height 0, make no curve)
    // Click probability against the fingertip's lowest height: raw rates
    // within 1 mm of each reported height, and the half-click height.
    const auto passes_in = [&](double lo, double hi, int* n, int* c) {
      *n = *c = 0;
      for (const auto& [h, y] : passes)
        if (h >= lo && h < hi) ++*n, *c += int(y);
    };
    for (const int mm : {2, 5, 10, 20}) {
      int n, c;
      passes_in(mm - 1, mm + 1, &n, &c);
      if (n > 0) m["click_rate_at_" + std::to_string(mm) + "mm"] = double(c) / n;
    }
    m["click_height_50_mm"] = HalfClickHeight(passes);
    if (curves)
      for (int mm = 0; mm < 30; ++mm) {
        int n, c;
        passes_in(mm, mm + 1, &n, &c);
        char row[160];
        std::snprintf(row, sizeof row, "%s,%d,%d,%d,%d,%s\n", label.c_str(), mm, mm + 1, n, c,
                      n ? std::to_string(double(c) / n).c_str() : "");
        curves->by_height += row;
      }
  }
  if (!latencies.empty()) {  // over the clicked touches
    double s = 0;
    for (double l : latencies) s += l;
    m["latency_ms_mean"] = s / latencies.size();
    m["latency_ms_p95"] = Quantile(latencies, 0.95);
    double e = 0;
    for (double x : position_errors) e += x;
    m["position_error_mm_mean"] = e / position_errors.size();
    m["button_size_95_mm"] = 2 * Quantile(position_errors, 0.95);
    // Offset-corrected: each click against the mean of the other clicks on its
    // button (leave-one-out); a button clicked once has no estimate and is left out.
    const std::vector<double> corrected = LeaveOneOutResiduals(click_errors, click_buttons);
    if (!corrected.empty())
      m["button_size_95_mm_offset_corrected"] = 2 * Quantile(corrected, 0.95);
  }
  if (!to_event.empty()) {
    double sum = 0;
    for (double l : to_event) sum += l;
    m["latency_to_event_ms_mean"] = sum / to_event.size();
  }
  if (!to_photon.empty()) {
    double sum = 0;
    for (double l : to_photon) sum += l;
    m["latency_to_photon_ms_mean"] = sum / to_photon.size();
    m["latency_to_photon_ms_p95"] = Quantile(to_photon, 0.95);
    m["latency_to_photon_ms_max"] = *std::max_element(to_photon.begin(), to_photon.end());
    for (int i = 0; i < kNumStages; ++i)
      m[std::string("latency_stage_") + kStages[i] + "_ms_mean"] =
          1000 * stage_sum[i] / to_photon.size();
  }
  return m;
}

// Every slot's metrics: the first unprefixed, the others "<label>.", Tf variants as
// click_tpr_tf<N>.
Metrics ScoreSlots(const PoiClickRunner::Rig& r, const std::vector<PoiClickRunner::Plan>& plans,
                   const std::vector<const std::vector<std::vector<LoggedEvent>>*>& logs,
                   const std::vector<std::vector<std::vector<ChainFrame>>>& chains,
                   const PoiClickTrials& t, PoiCurves* curves = nullptr) {
  Metrics m;
  m["plate_found"] = 1;
  for (size_t s = 0; s < r.slots.size(); ++s) {
    const auto& slot = r.slots[s];
    if (!logs[s]) continue;
    const std::string prefix = s == 0 || slot.tf ? "" : slot.label + ".";
    if (!slot.set_up) {
      m[prefix + "set_up"] = 0;
      continue;
    }
    const Metrics d =
        ScoreEvents(r, plans, *logs[s], chains[s], t, slot.label, slot.tf ? nullptr : curves,
                    s == 0);
    if (slot.tf) {
      if (d.count("click_tpr")) m["click_tpr_tf" + std::to_string(slot.tf)] = d.at("click_tpr");
      continue;
    }
    for (const auto& [k, v] : d) m[prefix + k] = v;
    if (s == 0 && slot.kind == "poi" && d.count("click_tpr"))
      m["click_tpr_tf" + std::to_string(r.tfs[0])] = d.at("click_tpr");
  }
  return m;
}

}  // namespace

Metrics PoiClickRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered,
                            std::map<std::string, std::vector<LoggedEvent>>* events,
                            std::map<std::string, double>* ms_per_frame,
                            std::vector<std::pair<std::string, std::string>>* logs_out,
                            PoiCurves* curves) const {
  const std::unique_ptr<Rig> rig = BuildRig(pool);
  *frames_rendered = rig->setup_frames;
  if (!rig->plate_found) return {{"plate_found", 0}};
  const Rig& r = *rig;
  const int n_trials = t_.total_trials();
  const size_t n_slots = r.slots.size();
  Progress bar(sc_.name, n_trials, progress);
  std::mutex bar_mu;
  std::vector<Plan> plans;
  for (int trial = 0; trial < n_trials; ++trial) plans.push_back(PlanTrial(r, trial));
  // logs[slot][trial]: the slot's events in that trial.
  std::vector<std::vector<std::vector<LoggedEvent>>> logs(
      n_slots, std::vector<std::vector<LoggedEvent>>(n_trials));
  std::vector<int> frames(n_trials, 0);
  std::vector<std::vector<double>> seconds(n_trials, std::vector<double>(n_slots, 0.0));
  std::vector<Observation> observations(n_trials);  // the first detector's touches, filmed
  // chains[slot][trial]: the frames that slot's app took, with their instants.
  std::vector<std::vector<std::vector<ChainFrame>>> chains(
      n_slots, std::vector<std::vector<ChainFrame>>(n_trials));
  // The frame cache: trials whose frames depend only on the world (users who
  // do not react) are read from it, or rendered and stored in it.
  const auto& k = r.sensor->options().intrinsics;
  const cv::Rect region = cv::Rect(r.roi.x0, r.roi.y0, r.roi.x1 - r.roi.x0, r.roi.y1 - r.roi.y0) &
                          cv::Rect(0, 0, k.width, k.height);
  const FrameCache* cache = t_.user.reacts ? nullptr : sc_.frame_cache.get();
  const std::string cache_key =
      cache ? FramesKey(sc_, "region " + std::to_string(region.x) + " " + std::to_string(region.y) +
                                 " " + std::to_string(region.width) + " " +
                                 std::to_string(region.height))
            : "";
  // One trial per thread: its frames are rendered and processed in order on it.
  const auto run_trial = [&](int trial) {
    std::optional<std::vector<cv::Mat1w>> stored;
    std::vector<cv::Mat1w> record;
    if (cache)
      stored =
          cache->Read(cache_key, trial, int(FrameTimes(r, plans[trial]).size()), region.size());
    ThreadPool inline_pool(1);
    DepthWorkspace ws;
    std::vector<std::unique_ptr<TouchDetector>> dets(n_slots);
    std::vector<LatencyChain> chain;
    for (size_t s = 0; s < n_slots; ++s) {
      if (r.slots[s].set_up) dets[s] = r.slots[s].detector->Clone(), dets[s]->BeginTrial(trial);
      chain.emplace_back(t_.latency, r.sensor->options().fps, ChainKey(sc_, trial));
    }
    // The app's image (slot 0's), redrawn whenever its pressed button changes:
    // the detector's own drawing, or procamsim's menu for one that draws none.
    const bool filming = r.observer && plans[trial].kind == TrialKind::kTouch && dets[0];
    std::vector<std::pair<int, cv::Mat3f>> app_images;
    int drawn_for = -2;
    const auto draw_app = [&](int frame) {
      const int pressed = dets[0]->pressed();
      if (pressed == drawn_for) return;
      drawn_for = pressed;
      const auto& k = r.proj->options().intrinsics;
      const std::optional<cv::Mat3b> own = dets[0]->ProjectorImage({k.width, k.height});
      app_images.emplace_back(frame, own ? r.proj->Linearize(*own)
                                         : r.observer->default_images[size_t(pressed + 1)]);
    };
    if (filming) draw_app(-1);
    std::vector<char> took(n_slots, 0);  // which slots processed the current frame
    ForEachFrame(
        r, plans[trial], trial, sc_, t_, inline_pool, &ws, r.roi,
        [&](const TrialFrame& f) {
          ++frames[trial];
          for (size_t s = 0; s < n_slots; ++s) {
            took[s] = false;
            if (!dets[s]) continue;
            const int m = r.slots[s].measured_by;
            took[s] =
                TakeFrame(r, t_, trial, f, *dets[s], chain[s], s == 0 ? &plans[trial] : nullptr,
                          &seconds[trial][s], &logs[s][trial],
                          m >= 0 && took[size_t(m)] ? dets[size_t(m)].get() : nullptr);
            if (s == 0 && filming) draw_app(f.index);
          }
          return true;
        },
        CachedFrames{region, stored ? &*stored : nullptr, cache && !stored ? &record : nullptr});
    if (cache && !stored) cache->Write(cache_key, trial, record);
    for (size_t s = 0; s < n_slots; ++s) chains[s][trial] = chain[s].frames();
    if (filming) {
      RgbWorkspace rgb_ws;
      observations[trial] = Observe(r, plans[trial], trial, logs[0][trial], chains[0][trial],
                                    app_images, sc_, t_, inline_pool, &rgb_ws);
    }
    std::lock_guard<std::mutex> lock(bar_mu);
    bar.Step();
  };
  // A detector that fails (an external program's fault) stops the run: the
  // lowest failing trial's error is rethrown, whatever the thread count.
  std::vector<std::exception_ptr> errors(n_trials);
  std::atomic<bool> failed{false};
  pool.ParallelFor(n_trials, [&](int trial) {
    if (failed) return;
    try {
      run_trial(trial);
    } catch (...) {
      errors[trial] = std::current_exception();
      failed = true;
    }
  });
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  for (auto& slot : r.slots)
    if (slot.set_up)
      for (auto& log : slot.detector->Finish())
        if (logs_out) logs_out->push_back(std::move(log));
  int trial_frames = 0;
  for (int n : frames) trial_frames += n;
  *frames_rendered += trial_frames;
  std::vector<const std::vector<std::vector<LoggedEvent>>*> views;
  for (const auto& l : logs) views.push_back(&l);
  for (size_t s = 0; s < n_slots; ++s) {
    if (events && r.slots[s].set_up)
      for (const auto& trial_events : logs[s])
        (*events)[r.slots[s].label].insert((*events)[r.slots[s].label].end(), trial_events.begin(),
                                           trial_events.end());
    if (ms_per_frame && r.slots[s].set_up && trial_frames) {
      double total = 0;
      for (const auto& per_trial : seconds) total += per_trial[s];
      (*ms_per_frame)[r.slots[s].label] = 1000 * total / trial_frames;
    }
  }
  Metrics m = ScoreSlots(r, plans, views, chains, t_, curves);
  if (r.observer && m.count("click_tpr")) ObservedMetrics(observations, &m);
  return m;
}

Metrics PoiClickRunner::Score(ThreadPool& pool,
                              const std::map<std::string, std::vector<LoggedEvent>>& events) const {
  const std::unique_ptr<Rig> rig = BuildRig(pool, 0);
  if (!rig->plate_found) return {{"plate_found", 0}};
  const Rig& r = *rig;
  const int n_trials = t_.total_trials();
  for (const auto& [label, list] : events) {
    bool known = label.empty();
    std::string labels;
    for (const auto& slot : r.slots)
      known |= slot.label == label, labels += (labels.empty() ? "" : ", ") + slot.label;
    if (!known)
      throw std::invalid_argument(
          (list.empty() ? "" : "line " + std::to_string(list[0].line) + ": ") +
          "events for detector '" + label + "', which this scenario does not run (it runs: " +
          labels + ")");
  }
  if (events.count("") && events.count(r.slots[0].label))
    throw std::invalid_argument(
        "line " + std::to_string(events.at("")[0].line) +
        ": events both without \"detector\" (taken as '" + r.slots[0].label +
        "') and labelled '" + r.slots[0].label + "'");
  if (t_.latency.measured_processing)
    throw std::invalid_argument(
        "this scenario times its detectors' processing as measured (latency: processing: "
        "measured), which an event log does not record: score it with processing: modelled");
  std::vector<Plan> plans;
  for (int trial = 0; trial < n_trials; ++trial) plans.push_back(PlanTrial(r, trial));
  std::vector<std::vector<std::vector<LoggedEvent>>> logs(r.slots.size());
  std::vector<const std::vector<std::vector<LoggedEvent>>*> views(r.slots.size(), nullptr);
  std::vector<std::vector<double>> trial_times;
  for (size_t s = 0; s < r.slots.size(); ++s) {
    auto it = events.find(r.slots[s].label);
    if (it == events.end() && s == 0) it = events.find("");
    if (it == events.end()) continue;
    logs[s].resize(n_trials);
    const int n_buttons = int(r.menu.buttons.size());
    if (trial_times.empty())
      for (const Plan& pl : plans) trial_times.push_back(FrameTimes(r, pl));  // once, not per event
    for (LoggedEvent e : it->second) {
      const std::string at = "line " + std::to_string(e.line) + ": ";
      if (e.trial < 0 || e.trial >= n_trials)
        throw std::invalid_argument(at + "event for trial " + std::to_string(e.trial) +
                                    " of a scenario with " + std::to_string(n_trials) + " trials");
      const std::vector<double>& times = trial_times[size_t(e.trial)];
      if (e.frame < 0 || e.frame >= int(times.size()))
        throw std::invalid_argument(at + "event for frame " + std::to_string(e.frame) +
                                    " of trial " + std::to_string(e.trial) + ", which has " +
                                    std::to_string(times.size()) + " frames");
      if (e.event.button < 0 || e.event.button >= n_buttons)
        throw std::invalid_argument(at + "\"button\" must be 0.." + std::to_string(n_buttons - 1) +
                                    " (the menu's buttons)");
      // No timestamp given: the frame's own (what the detector would have stamped).
      if (std::isnan(e.event.timestamp_s)) e.event.timestamp_s = times[size_t(e.frame)];
      if (e.event.timestamp_s < times.front() || e.event.timestamp_s > times.back())
        throw std::invalid_argument(at + "\"timestamp_s\" must lie within the trial's frames (" +
                                    std::to_string(times.front()) + " .. " +
                                    std::to_string(times.back()) + " s)");
      logs[s][e.trial].push_back(e);
    }
    for (auto& l : logs[s]) {
      std::stable_sort(l.begin(), l.end(), [](const LoggedEvent& a, const LoggedEvent& b) {
        return a.frame < b.frame;
      });
      // Downs and ups alternate per trial, an up for the pressed button (as run requires of a
      // detector).
      int pressed = -1;
      for (const LoggedEvent& e : l) {
        const std::string at = "line " + std::to_string(e.line) + ": ";
        if (e.event.kind == TouchEvent::kDown && pressed >= 0)
          throw std::invalid_argument(at + "a \"down\" while button " + std::to_string(pressed) +
                                      " is pressed in trial " + std::to_string(e.trial));
        if (e.event.kind == TouchEvent::kUp && e.event.button != pressed)
          throw std::invalid_argument(
              at + "an \"up\" for button " + std::to_string(e.event.button) + " while " +
              (pressed < 0 ? std::string("none") : "button " + std::to_string(pressed)) +
              " is pressed");
        pressed = e.event.kind == TouchEvent::kDown ? e.event.button : -1;
      }
    }
    views[s] = &logs[s];
  }
  // Reacting users: their touches as they went, replayed from the first
  // detector's events through the modelled chain (as run reacted to them).
  const double fps = r.sensor->options().fps;
  for (int trial = 0; trial < n_trials; ++trial) {
    Plan& pl = plans[size_t(trial)];
    if (!pl.reacts) continue;
    if (!views[0])
      throw std::invalid_argument(
          "the simulated users react to the highlights of the first detector ('" +
          r.slots[0].label + "'): scoring these trials needs its events");
    LatencyChain chain(t_.latency, fps, ChainKey(sc_, trial));
    const std::vector<LoggedEvent>& ev = logs[0][size_t(trial)];
    size_t next = 0;
    const double dt = 1.0 / fps;
    double time = 0.5 * dt;
    for (int k = 0; time <= pl.path.end_s() + 0.2; ++k, time += dt) {
      const bool taken = chain.Takes(k);
      if (taken) chain.Done(k);
      for (; next < ev.size() && ev[next].frame == k; ++next)
        if (taken && ev[next].event.kind == TouchEvent::kDown)
          SeeFeedback(r, chain.frames().back(), ev[next].event, &pl);
    }
    // Every detector's events must lie in the trial as it went.
    const std::vector<double> times = FrameTimes(r, pl);
    for (size_t s = 0; s < r.slots.size(); ++s) {
      if (!views[s]) continue;
      for (const LoggedEvent& e : logs[s][size_t(trial)]) {
        const std::string at = "line " + std::to_string(e.line) + ": ";
        if (e.frame >= int(times.size()))
          throw std::invalid_argument(
              at + "event for frame " + std::to_string(e.frame) + " of trial " +
              std::to_string(trial) + ", which ends at frame " +
              std::to_string(times.size() - 1) +
              " (its user lifted the finger after seeing the highlight)");
        if (e.event.timestamp_s > times.back())
          throw std::invalid_argument(at + "\"timestamp_s\" " + std::to_string(e.event.timestamp_s) +
                                      " is past the end of trial " + std::to_string(trial) + " (" +
                                      std::to_string(times.back()) +
                                      " s: its user lifted the finger after seeing the highlight)");
      }
    }
  }
  // Every detector's frames through the modelled chain (a log does not say
  // how long its detector took).
  std::vector<std::vector<ChainFrame>> modelled;
  for (int trial = 0; trial < n_trials; ++trial)
    modelled.push_back(
        LatencyChain::Modelled(t_.latency, r.sensor->options().fps,
                               int(FrameTimes(r, plans[trial]).size()), ChainKey(sc_, trial)));
  for (size_t s = 0; s < r.slots.size(); ++s)
    if (views[s])
      for (const auto& l : logs[s])
        for (const LoggedEvent& e : l) {
          const auto& ch = modelled[size_t(e.trial)];
          if (!FindFrame(ch, e.frame))
            throw std::invalid_argument(
                "line " + std::to_string(e.line) + ": event for frame " + std::to_string(e.frame) +
                " of trial " + std::to_string(e.trial) +
                ", which the latency chain drops (the app is still busy with earlier frames; "
                "see latency: queue_frames)");
        }
  const std::vector<std::vector<std::vector<ChainFrame>>> chains(r.slots.size(), modelled);
  return ScoreSlots(r, plans, views, chains, t_);
}

int PoiClickRunner::Render(
    int max_frames, ThreadPool& pool, const std::function<void(const PoiFrameTruth&)>& fn,
    const std::function<void(const TouchSetupFrames&, const TouchSetup&)>& setup) const {
  // The first detector runs here as in `run` (through its latency chain):
  // its events go with the frames, and reacting users react to its
  // highlights, so the trials go as they went there.
  const std::unique_ptr<Rig> rig = BuildRig(pool, 1);
  if (!rig->plate_found)
    throw std::runtime_error(sc_.name + ": the POI plate was not found in the set-up frame");
  const Rig& r = *rig;
  if (setup) setup(r.setup, r.touch_setup);
  const int n_trials = t_.total_trials();
  DepthWorkspace ws;
  int n = 0;
  for (int trial = 0; trial < n_trials && (max_frames < 0 || n < max_frames); ++trial) {
    Plan pl = PlanTrial(r, trial);
    // (Slot 0 is set up: BuildRig fails the rig otherwise.)
    const std::unique_ptr<TouchDetector> det = r.slots[0].detector->Clone();
    det->BeginTrial(trial);
    LatencyChain chain(t_.latency, r.sensor->options().fps, ChainKey(sc_, trial));
    std::vector<LoggedEvent> events;
    ForEachFrame(r, pl, trial, sc_, t_, pool, &ws, PixelRect(), [&](const TrialFrame& tf) {
      events.clear();
      TakeFrame(r, t_, trial, tf, *det, chain, pl.reacts ? &pl : nullptr, nullptr, &events);
      PoiFrameTruth f;
      for (const LoggedEvent& e : events)
        f.detections.emplace_back(
            e.event, e.event.kind == TouchEvent::kDown
                         ? ProjectorRayAtZ(*r.proj, Apply(r.M, e.event.menu_px), r.plate_top)
                         : Eigen::Vector3d::Constant(std::nan("")));
      f.trial = trial, f.frame = tf.index, f.timestamp_s = tf.t, f.capture = tf.capture,
      f.hand_id = kHandId;
      for (int i = 0; i < 21; ++i)
        f.landmarks_world[i] = tf.world_from_hand * tf.hand->landmarks_in_hand[i];
      f.index_pad_world = tf.world_from_hand * tf.hand->index_pad_in_hand;
      f.in_contact = tf.in_contact;
      f.target_world = pl.target;
      f.target_button = pl.true_button;
      f.kind = KindName(pl.kind);
      fn(f);
      ++n;
      return max_frames < 0 || n < max_frames;
    });
  }
  // The first detector ends as in Run: an external program that exits badly
  // (or not at all) fails the render.
  r.slots[0].detector->Finish();
  return n;
}

namespace {

// `detectors: [poi, {wilson2010: {near_mm: 12}, label: w12}, ...]`; default [poi].
void ParseDetectors(YamlMap& m, const std::string& scenario_dir, std::vector<std::string>* inputs,
                    PoiClickTrials* t) {
  DetectorContext ctx{scenario_dir, inputs, t->touch, ""};
  if (!m.Has("detectors")) {
    ctx.label = "poi";
    t->detectors.push_back({"poi", "poi", FindTouchDetector("poi")->parse(nullptr, ctx)});
    return;
  }
  std::vector<std::string> known;
  for (const auto& k : TouchDetectors()) known.push_back(k.name);
  std::string known_list;
  for (const auto& k : known) known_list += (known_list.empty() ? "" : ", ") + k;
  auto items = m.NamesOrMaps("detectors");
  if (items.size() > size_t(kMaxPoiClickDetectors))
    throw m.Error("detectors", "at most " + std::to_string(kMaxPoiClickDetectors) +
                                   " detectors in one run (" + std::to_string(items.size()) +
                                   " given)");
  for (auto& item : items) {
    std::string kind = item.name, label;
    if (item.map) {
      std::vector<std::string> names;
      for (const std::string& key : item.map->Keys())
        if (key != "label") names.push_back(key);
      if (names.size() > 1) {
        // Two keys besides label: a typo of label, or two detectors in one item.
        std::vector<std::string> allowed = known;
        allowed.push_back("label");
        for (const std::string& key : names)
          if (!FindTouchDetector(key)) {
            const std::string guess = DidYouMean(key, allowed);
            throw InputError(
                item.map->Where(key),
                "unknown key '" + key + "' in " + item.context +
                    (guess.empty() ? " (a detector item is {NAME: {options}, label: L})"
                                   : " (did you mean '" + guess + "'?)"));
          }
        throw item.map->Error(
            names[1], "one detector per list item (this one already names '" + names[0] + "')");
      }
      if (!names.empty()) kind = names[0];
      if (kind.empty())
        throw InputError(item.where,
                         item.context + ": expected a detector name (known: " + known_list + ")");
    }
    const TouchDetectorKind* k = FindTouchDetector(kind);
    if (!k) {
      const std::string guess = DidYouMean(kind, known);
      const std::string where = item.map ? item.map->Where(kind) : item.where;
      throw InputError(where, item.context + ": unknown touch detector '" + kind + "' (" +
                                  (guess.empty() ? "" : "did you mean '" + guess + "'? ") +
                                  "known: " + known_list + ")");
    }
    label = item.map && item.map->Has("label") ? item.map->String("label") : kind;
    const bool label_ok =
        !label.empty() && label.size() <= 64 && std::all_of(label.begin(), label.end(), [](char c) {
          return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';  // ASCII only: no <cctype> on signed char
        });
    if (!label_ok)
      throw InputError(item.map && item.map->Has("label") ? item.map->Where("label") : item.where,
                       item.context + ": label '" + label +
                           "' must be 1-64 of a-z, 0-9, _ (it prefixes metric names)");
    for (const auto& d : t->detectors)
      if (d.label == label)
        throw InputError(item.where, item.context + ": a second detector labelled '" + label +
                                         "' (give one a `label:`)");
    ctx.label = label;
    std::optional<YamlMap> options;
    if (item.map) {
      options = item.map->OptionalMapIfMap(kind);
      if (!options)
        throw item.map->Error(kind,
                              "expected a map of the detector's options ({} for its defaults)");
      item.map->ReportUnused();
    }
    try {
      t->detectors.push_back({kind, label, k->parse(options ? &*options : nullptr, ctx)});
    } catch (const std::invalid_argument& e) {
      throw InputError(item.where, item.context + ": " + e.what());
    }
  }
}

PoiClickTrials ParsePoiClick(YamlMap& m, const Scene& world, const std::string& scenario_dir,
                             std::vector<std::string>* inputs) {
  PoiClickTrials t;
  t.plate_object_id = int(m.IntIn("plate_object_id", t.plate_object_id, 1, kMaxUserObjectId));
  bool found = false;
  for (const auto& o : world.objects)
    found |= o.id == t.plate_object_id && o.type == ShapeType::kBox;
  if (!found) throw m.Error("plate_object_id", "no box in world.objects has this id");
  t.plate_rotation_deg =
      ParseDistribution(m, "plate_rotation_deg", t.plate_rotation_deg, -360, 360);
  t.menu_cols = int(m.IntIn("menu_cols", t.menu_cols, 1, 20));
  t.menu_rows = int(m.IntIn("menu_rows", t.menu_rows, 1, 20));
  t.touch_trials = int(m.IntIn("touch_trials", t.touch_trials, 0, 1000000));
  t.hover_trials = int(m.IntIn("hover_trials", t.hover_trials, 0, 1000000));
  t.near_miss_trials = int(m.IntIn("near_miss_trials", t.near_miss_trials, 0, 1000000));
  t.drag_trials = int(m.IntIn("drag_trials", t.drag_trials, 0, 1000000));
  if (t.total_trials() == 0)
    throw m.Error("touch_trials", "a poi_click scenario needs at least one trial");
  t.hand_scale = ParseDistribution(m, "hand_scale", t.hand_scale, 0.3, 2.5);
  t.approach_s = ParseDistribution(m, "approach_s", t.approach_s, 0.05, 10);
  t.dwell_s = ParseDistribution(m, "dwell_s", t.dwell_s, 0, 10);
  t.pitch_deg = ParseDistribution(m, "pitch_deg", t.pitch_deg, 0, 90);
  t.target_offset_mm = ParseDistribution(m, "target_offset_mm", t.target_offset_mm, -100, 100);
  t.hover_height_m = ParseDistribution(m, "hover_height_m", t.hover_height_m, 0.005, 1);
  // Any height above the contact threshold (checked below): a near miss can
  // pass a fraction of a millimetre over the plate.
  t.near_miss_height_m = ParseDistribution(m, "near_miss_height_m", t.near_miss_height_m, 0, 0.2);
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
                                           " (expected the dlt.yaml a calib_dlt run writes: "
                                           "FileStorage YAML with camera_to_projector_dlt)");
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
      auto mesh =
          std::make_shared<SkinnedMesh>(LoadSkinnedGltf(path.string(), inputs));  // (+ its buffers)
      const auto& names = HandJointNames();
      for (const auto& name : mesh->joint_names)
        if (std::find(names.begin(), names.end(), name) == names.end())
          throw m.Error("hand_gltf",
                        "joint '" + name + "' of " + path.string() +
                            " is not a hand joint (expected the names procamsim make-hand writes)");
      for (const auto& name : names) {
        const auto n = std::count(mesh->joint_names.begin(), mesh->joint_names.end(), name);
        if (n != 1)
          throw m.Error("hand_gltf", path.string() + ": joint '" + name + "' " +
                                         (n ? "appears twice" : "is missing") +
                                         " (a hand needs each of the 21 joints once)");
      }
      t.hand_gltf = mesh;
    } catch (const AssetError& e) {
      throw m.Error("hand_gltf", std::string("cannot load skinned hand: ") + e.what());
    }
  }
  {
    const std::string sp = m.Choice("start_pose", "point", {"point", "flat", "pinch", "fist"});
    t.start_pose = sp == "flat"    ? HandPose::kFlat
                   : sp == "pinch" ? HandPose::kPinch
                   : sp == "fist"  ? HandPose::kFist
                                   : HandPose::kPoint;
  }
  t.targets_in_turn = m.Choice("targets", "random", {"random", "in_turn"}) == "in_turn";
  t.contact_threshold_mm = m.DoubleIn("contact_threshold_mm", t.contact_threshold_mm, 0, 100, true);
  t.latency_bound_ms = m.DoubleIn("latency_bound_ms", t.latency_bound_ms, 0, 10000);
  t.latency = ParseLatencyChain(m, "latency");
  {
    std::optional<YamlMap> u = m.OptionalMap("user");
    PoiClickTrials::User& user = t.user;
    if (u) {
      user.reacts = u->Bool("reacts", user.reacts);
      if (!user.reacts)
        for (const char* key :
             {"reaction_ms", "max_dwell_s", "attempts", "retap_height_m", "retap_s"})
          if (u->Has(key))
            throw u->Error(key, "applies to users who react (reacts: true); with reacts: false "
                                "each touch is held dwell_s once");
      user.reaction_ms = ParseDistribution(*u, "reaction_ms", user.reaction_ms, 100, 1000);
      user.max_dwell_s = u->DoubleIn("max_dwell_s", user.max_dwell_s, 0.05, 10);
      user.attempts = int(u->IntIn("attempts", user.attempts, 1, 10));
      user.retap_height_m = u->DoubleIn("retap_height_m", user.retap_height_m, 0.002, 0.2);
      user.retap_s = u->DoubleIn("retap_s", user.retap_s, 0.1, 5);
    }
    if (user.reacts && user.attempts > 1 &&
        !(1000 * user.retap_height_m > t.contact_threshold_mm)) {
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "a user who taps again must lift the finger above the contact threshold "
                    "(retap_height_m %g mm, contact_threshold_mm %g)",
                    1000 * user.retap_height_m, t.contact_threshold_mm);
      throw u && u->Has("retap_height_m") ? u->Error("retap_height_m", msg)
                                          : m.Error("contact_threshold_mm", msg);
    }
    if (u) u->ReportUnused();
  }
  t.observer_ambient = ParseAmbient(m, "observer_ambient", t.observer_ambient);
  // Hovers and near misses must stay out of contact (a normal's draws are
  // clipped to the key's range, so its lowest draw is that range's floor).
  for (const auto& [key, d, what] :
       {std::tuple<const char*, const Distribution&, const char*>{"near_miss_height_m",
                                                                  t.near_miss_height_m, "near miss"},
        {"hover_height_m", t.hover_height_m, "hover"}}) {
    const double lowest = d.kind == Distribution::kNormal ? d.lo : d.a;
    if (!(1000 * lowest > t.contact_threshold_mm)) {
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "a %s must stay above the contact threshold (contact_threshold_mm %g); its "
                    "lowest height is %g mm%s",
                    what, t.contact_threshold_mm, 1000 * lowest,
                    d.kind == Distribution::kNormal ? " (a normal's draws are clipped to it)" : "");
      throw m.Error(m.Has(key) ? key : "contact_threshold_mm", msg);
    }
  }
  t.touch = ParsePoiTouchOptions(m, t.touch);
  if (const std::string bad = t.touch.Validate(); !bad.empty()) Finish(m, bad);
  ParseDetectors(m, scenario_dir, inputs, &t);
  if (m.Has("extra_min_pixels") && m.Doubles("extra_min_pixels").size() > 32)
    throw m.Error("extra_min_pixels", "at most 32 extra Tf values");
  if (m.Has("extra_min_pixels"))
    for (double v : m.Doubles("extra_min_pixels")) {
      if (v < 1 || v > 1e6 || v != std::floor(v))
        throw m.Error("extra_min_pixels", "expected whole pixel counts in [1, 1000000]");
      t.extra_min_pixels.push_back(int(v));
    }
  CheckDistinctTags(m, "extra_min_pixels",
                    std::vector<double>(t.extra_min_pixels.begin(), t.extra_min_pixels.end()), "");
  if (!t.extra_min_pixels.empty() && t.detectors[0].kind != "poi")
    throw m.Error("extra_min_pixels", "applies to the poi detector, and the first detector is '" +
                                          t.detectors[0].kind + "'");
  Finish(m, t.touch.Validate());
  return t;
}
}  // namespace

namespace {

// One JSON object per line: {"detector", "trial", "frame", "timestamp_s", "kind": "down"|"up",
// "button", "menu_px"}; each detector's events follow a {"detector", "kind": "begin"} line (its
// log, even if empty).
void WriteEventLog(const std::string& path,
                   const std::map<std::string, std::vector<LoggedEvent>>& events,
                   const std::string& scenario, uint64_t seed) {
  std::ofstream f(path);
  for (const auto& [label, list] : events) {
    f << nlohmann::json(
             {{"detector", label}, {"kind", "begin"}, {"scenario", scenario}, {"seed", seed}})
             .dump()
      << "\n";
    for (const LoggedEvent& e : list) {
      nlohmann::json j = {{"detector", label},
                          {"trial", e.trial},
                          {"frame", e.frame},
                          {"timestamp_s", e.event.timestamp_s},
                          {"kind", e.event.kind == TouchEvent::kDown ? "down" : "up"},
                          {"button", e.event.button}};
      if (e.event.kind == TouchEvent::kDown) j["menu_px"] = {e.event.menu_px.x, e.event.menu_px.y};
      f << j.dump() << "\n";
    }
  }
  f.close();
  if (!f) throw std::runtime_error("cannot write " + path);
}

// The inverse; a line without "detector" is the scenario's first detector's ("").
std::map<std::string, std::vector<LoggedEvent>> ReadEventLog(const std::string& file,
                                                             const std::string& scenario,
                                                             uint64_t seed) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(file, ec)) throw InputError(file, "no such file (expected an events .jsonl)");
  if (!fs::is_regular_file(file, ec))
    throw InputError(file, "not a regular file (expected an events .jsonl)");
  if (fs::file_size(file, ec) > (256u << 20)) throw InputError(file, "larger than 256 MiB");
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot read");
  std::map<std::string, std::vector<LoggedEvent>> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string at = file + ":" + std::to_string(n);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (line.size() > 4096)
      throw InputError(at, "a line longer than 4096 bytes (an event is one short JSON object)");
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      throw InputError(at, "expected one JSON object per line");
    auto integer = [&](const char* key, bool required, int64_t lo, int64_t hi,
                       int64_t fallback) -> int64_t {
      if (!j.contains(key)) {
        if (required) throw InputError(at, std::string("missing \"") + key + "\"");
        return fallback;
      }
      const auto& v = j[key];
      if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
        throw InputError(at, std::string("\"") + key + "\" must be a whole number in [" +
                                 std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return v.get<int64_t>();
    };
    std::string label;
    if (j.contains("detector")) {
      if (!j["detector"].is_string() || j["detector"].get<std::string>().empty())
        throw InputError(at, "\"detector\" must be a detector label");
      label = j["detector"].get<std::string>();
    }
    if (j.contains("kind") && j["kind"] == "begin") {
      for (const auto& [key, value] : j.items())
        if (key != "detector" && key != "kind" && key != "scenario" && key != "seed")
          throw InputError(at,
                           "a \"begin\" line has \"detector\", \"kind\" and optionally "
                           "\"scenario\", \"seed\"; not \"" +
                               key + "\"");
      if (label.empty()) throw InputError(at, "a \"begin\" line needs its \"detector\"");
      if (j.contains("seed")) {
        if (!j["seed"].is_number_unsigned())
          throw InputError(at, "\"seed\" must be the run's seed, a whole number >= 0");
        if (j["seed"].get<uint64_t>() != seed)
          throw InputError(at, "these events come from a run with seed " +
                                   std::to_string(j["seed"].get<uint64_t>()) +
                                   "; this scenario scores seed " + std::to_string(seed) +
                                   " (score --seed " + std::to_string(j["seed"].get<uint64_t>()) +
                                   ")");
      }
      if (j.contains("scenario") && (!j["scenario"].is_string() || j["scenario"] != scenario))
        throw InputError(at, "these events come from scenario " + j["scenario"].dump() + ", not '" +
                                 scenario + "'");
      out[label];  // this detector's log, even if no event follows
      continue;
    }
    for (const auto& [key, value] : j.items())
      if (key != "detector" && key != "trial" && key != "frame" && key != "timestamp_s" &&
          key != "kind" && key != "button" && key != "menu_px")
        throw InputError(
            at, "unknown field \"" + key +
                    "\" (fields: detector, trial, frame, timestamp_s, kind, button, menu_px)");
    LoggedEvent e;
    e.line = n;
    e.trial = int(integer("trial", true, 0, 100000000, 0));
    e.frame = int(integer("frame", true, 0, 100000000, 0));
    e.event.button = int(integer("button", true, -1, 10000, 0));
    if (!j.contains("kind") || !j["kind"].is_string() || (j["kind"] != "down" && j["kind"] != "up"))
      throw InputError(at, "\"kind\" must be \"down\", \"up\" or \"begin\"");
    e.event.kind = j["kind"] == "down" ? TouchEvent::kDown : TouchEvent::kUp;
    e.event.timestamp_s = std::nan("");
    if (j.contains("timestamp_s")) {
      if (!j["timestamp_s"].is_number() || !std::isfinite(j["timestamp_s"].get<double>()))
        throw InputError(at, "\"timestamp_s\" must be a finite number of seconds");
      e.event.timestamp_s = j["timestamp_s"].get<double>();
    }
    if (e.event.kind == TouchEvent::kDown) {
      const auto& p = j.contains("menu_px") ? j["menu_px"] : nlohmann::json();
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
          !std::isfinite(p[0].get<double>()) || !std::isfinite(p[1].get<double>()) ||
          std::abs(p[0].get<double>()) > 1e6 || std::abs(p[1].get<double>()) > 1e6)
        throw InputError(at, "a \"down\" event needs \"menu_px\": [x, y] (menu pixels, finite)");
      e.event.menu_px = cv::Point2f(float(p[0].get<double>()), float(p[1].get<double>()));
      if (e.event.button < 0) throw InputError(at, "a \"down\" event needs a \"button\" >= 0");
    }
    auto& list = out[label];
    if (list.size() >= 10000000) throw InputError(at, "more than 10^7 events");
    list.push_back(e);
  }
  if (out.empty())
    throw InputError(file, "no events and no detector's \"begin\" line: nothing to score");
  return out;
}

}  // namespace

ExperimentKind PoiClickExperiment() {
  ExperimentKind k;
  k.name = "poi_click";
  k.summary =
      "a pointing hand taps projected buttons; a touch detector on depth frames, scored against "
      "contact truth";
  k.needs = {"depth_camera", "projector"};
  k.algorithm_keys = {"detectors"};
  k.parse = [](YamlMap& m, Scenario& sc) -> std::any {
    if (sc.rgb_camera && !sc.rgb_camera->options.auto_exposure &&
        (sc.rgb_camera->options.fps < sc.projector->options.refresh_hz ||
         sc.rgb_camera->options.fps > 1000)) {
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "rig.rgb_camera: the latency observer films at the projector's refresh rate "
                    "(%g Hz) or faster, and at most 1000 fps (fps %g)",
                    sc.projector->options.refresh_hz, sc.rgb_camera->options.fps);
      throw InputError(sc.rgb_camera_where, msg);
    }
    if (sc.rgb_camera && sc.rgb_camera->options.auto_exposure)
      throw InputError(sc.rgb_camera_where,
                       "rig.rgb_camera: poi_click films its latency with a fixed exposure, as a "
                       "high-speed camera is set (auto_exposure: false, exposure_s: ...)");
    if (!sc.rgb_camera && m.Has("observer_ambient"))
      throw m.Error("observer_ambient",
                    "applies to the latency observer, and the rig has no rgb_camera");
    return ParsePoiClick(m, sc.world, ScenarioDir(sc), &sc.inputs);
  };
  k.run = [](const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
    const PoiClickRunner runner(sc);
    auto events = std::make_shared<std::map<std::string, std::vector<LoggedEvent>>>();
    std::vector<std::pair<std::string, std::string>> logs;
    PoiCurves curves;
    const Metrics m = runner.Run(pool, progress, &stats->frames, events.get(),
                                 &stats->detector_ms_per_frame, &logs, &curves);
    stats->simulated_s = stats->frames / sc.depth_camera->sensor.fps;
    // Logs the detectors keep (an external program's stderr).
    auto text_file = [stats](const std::string& name, std::string text) {
      stats->artifacts.emplace_back(name, [text = std::move(text)](const std::string& path) {
        WriteText(path, text);
      });
    };
    for (auto& [name, text] : logs) text_file(name, std::move(text));
    // Click probability by the fingertip's lowest height, and the touches not
    // yet clicked against the time since contact.
    text_file("click_by_height.csv",
              "detector,height_mm_from,height_mm_to,passes,clicked,click_rate\n" + curves.by_height);
    text_file("latency_survival.csv",
              "detector,ms_since_contact,share_not_clicked\n" + curves.survival);
    // Every detector's events, the log `procamsim score` reads back.
    stats->artifacts.emplace_back(
        "events.jsonl", [events, name = sc.name, seed = sc.seed](const std::string& path) {
          WriteEventLog(path, *events, name, seed);
        });
    return m;
  };
  k.score = [](const Scenario& sc, ThreadPool& pool, const std::string& file) {
    const PoiClickRunner runner(sc);
    return runner.Score(pool, ReadEventLog(file, sc.name, sc.seed));
  };
  // Trials' frames in order, each with its truth: hand mask, 3D landmarks, contact.
  k.render = [](const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                bool progress) {
    const PoiClickRunner runner(sc);
    Progress bar(sc.name + " render", max_frames < 0 ? 0 : max_frames, progress && max_frames >= 0);
    int i = 0;
    auto vec = [](const Eigen::Vector3d& v) {
      return nlohmann::json::array({v.x(), v.y(), v.z()});
    };
    // The set-up frames first: what a detector builds its background from.
    const auto setup = [&](const TouchSetupFrames& s, const TouchSetup& app) {
      WriteJson(out.Path("app.json"), AppDescription(app, int(s.surface.size())));
      WriteImage(out.Path("setup_empty.png"), s.empty.depth_mm);
      WriteJson(out.Path("setup_empty.json"),
                DepthSidecar(sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), 0, -1));
      for (size_t j = 0; j < s.surface.size(); ++j) {
        WriteImage(out.Path(FrameStem("setup_surface", int(j)) + ".png"), s.surface[j].depth_mm);
        WriteJson(out.Path(FrameStem("setup_surface", int(j)) + ".json"),
                  DepthSidecar(sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), 0, -1));
      }
    };
    return runner.Render(
        max_frames, pool,
        [&](const PoiFrameTruth& f) {
          const DepthCapture& c = *f.capture;
          WriteDepthFrame(out, i, sc.depth_camera->sensor, sc.depth_camera->WorldFromSensor(), c,
                          f.timestamp_s, i);
          const cv::Mat1b mask = c.gt_ids == f.hand_id;
          WriteImage(out.Path(FrameStem("hand_mask", i) + ".png"), mask);
          nlohmann::json t;
          t["trial"] = f.trial, t["trial_frame"] = f.frame, t["trial_kind"] = f.kind,
          t["timestamp_s"] = f.timestamp_s;
          t["hand_id"] = f.hand_id;
          t["landmarks_world_m"] = nlohmann::json::array();
          for (const auto& l : f.landmarks_world) t["landmarks_world_m"].push_back(vec(l));
          t["index_pad_world_m"] = vec(f.index_pad_world);
          t["in_contact"] = f.in_contact;
          t["target_world_m"] = vec(f.target_world);
          t["target_button"] = f.target_button;
          // Where the depth camera sees the truth and the first detector's
          // touches (pixels; the report draws them over the frame).
          const auto& cam = *sc.depth_camera;
          const Rigid3 sensor_from_world = cam.WorldFromSensor().inverse();
          const auto px = [&](const Eigen::Vector3d& w) {
            const Eigen::Vector2d q = cam.sensor.intrinsics.Project(sensor_from_world * w);
            return nlohmann::json::array({q.x(), q.y()});
          };
          t["index_pad_depth_px"] = px(f.index_pad_world);
          t["target_depth_px"] = px(f.target_world);
          t["detector"] = sc.Trials<PoiClickTrials>().detectors[0].label;
          t["detections"] = nlohmann::json::array();
          for (const auto& [e, w] : f.detections) {
            nlohmann::json d = {{"kind", e.kind == TouchEvent::kDown ? "down" : "up"},
                                {"button", e.button}};
            if (e.kind == TouchEvent::kDown)
              d["menu_px"] = {e.menu_px.x, e.menu_px.y}, d["plate_world_m"] = vec(w),
              d["depth_px"] = px(w);
            t["detections"].push_back(d);
          }
          WriteJson(out.Path(FrameStem("truth", i) + ".json"), t);
          ++i;
          bar.Step();
        },
        setup);
  };
  return k;
}

}  // namespace procamsim
