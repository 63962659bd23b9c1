#include "eval/poi_click.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "eval/progress.h"
#include "sim/depth_sensor.h"
#include "sim/hand.h"
#include "sim/motion.h"
#include "sim/projector.h"

namespace procamsim {

PoiClickRunner::PoiClickRunner(const Scenario& sc) : sc_(sc), t_(std::get<PoiClickTrials>(sc.trials)) {}

namespace {

enum class TrialKind { kTouch, kHover, kNearMiss };

// Where the projector ray through pixel q meets the horizontal plane z = h.
Eigen::Vector3d ProjectorRayAtZ(const Projector& proj, const cv::Point2d& q, double h) {
  Eigen::Vector3d o, d;
  proj.PixelRay({q.x, q.y}, &o, &d);
  return o + d * ((h - o.z()) / d.z());
}

cv::Point2d Apply(const cv::Matx23d& M, const cv::Point2d& p) {
  return {M(0, 0) * p.x + M(0, 1) * p.y + M(0, 2), M(1, 0) * p.x + M(1, 1) * p.y + M(1, 2)};
}

}  // namespace

Metrics PoiClickRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered) const {
  // The world, with the plate turned by its seeded rotation.
  Scene world = sc_.world;
  Rng plate_rng(StreamKey(sc_.seed, 0, "plate_rotation"));
  const double plate_rot = t_.plate_rotation_deg.Sample(plate_rng) * M_PI / 180;
  double plate_top = 0;
  Scene empty;
  for (auto& o : world.objects) {
    if (o.id == t_.plate_object_id) {
      o.world_from_object.linear() = Eigen::AngleAxisd(plate_rot, Eigen::Vector3d::UnitZ()) * o.world_from_object.linear();
      plate_top = o.world_from_object.translation().z() + o.size_m.z() / 2;
    } else {
      empty.objects.push_back(o);
    }
  }
  const DepthSensor sensor(sc_.depth_camera->sensor);
  const CameraIntrinsics& k = sensor.options().intrinsics;
  const Rigid3 world_from_camera = sc_.depth_camera->WorldFromSensor();
  const Projector proj(sc_.projector->options, sc_.projector->WorldFromSensor());
  const double dt = 1.0 / sensor.options().fps;
  int frame = 0;
  *frames_rendered = 0;
  auto render = [&](const Scene& scene, double t) {
    ++*frames_rendered;
    return sensor.Capture(RayTracer(scene), world_from_camera, StreamKey(sc_.seed, frame++, "depth_noise"), t, pool).frame;
  };

  // The system's view of the rig: the sim's true camera -> projector mapping
  // (camera ray meets the plane `h` above the table, the projector sees that point).
  const CameraToProjector truth_mapping = [&](const cv::Point2d& px, double h_mm) {
    const Eigen::Vector3d ray = world_from_camera.linear() * k.Unproject({px.x, px.y});
    const Eigen::Vector3d c = world_from_camera.translation();
    const Eigen::Vector3d p = c + ray * ((h_mm / 1000 - c.z()) / ray.z());
    Eigen::Vector2d q;
    proj.ProjectToPixel(p, &q);
    return cv::Point2d(q.x(), q.y());
  };
  const MenuLayout menu = MenuLayout::Grid({600, 400}, t_.menu_cols, t_.menu_rows, 20);
  std::vector<int> tfs = {t_.touch.min_pixels};
  tfs.insert(tfs.end(), t_.extra_min_pixels.begin(), t_.extra_min_pixels.end());
  std::vector<PoiTouchPipeline> base;
  for (int tf : tfs) {
    PoiTouchOptions o = t_.touch;
    o.min_pixels = tf;
    base.emplace_back(o, menu, truth_mapping);
  }
  const DepthFrame empty_frame = render(empty, 0), plate_frame = render(world, 0);
  for (auto& p : base)
    if (!p.SetReference(empty_frame) || !p.DetectPlate(plate_frame)) return {{"plate_found", 0}};
  const cv::Matx23d M = base[0].plate()->menu_to_projector;
  cv::Matx23d Minv;
  cv::invertAffineTransform(M, Minv);
  // Menu pixels per millimetre along the plate (the menu's top edge, on the plate).
  const double px_per_mm = menu.size.width / (1000 * (ProjectorRayAtZ(proj, Apply(M, {0, 0}), plate_top) -
                                                      ProjectorRayAtZ(proj, Apply(M, {double(menu.size.width), 0}), plate_top))
                                                         .norm());

  const int n_trials = t_.touch_trials + t_.hover_trials + t_.near_miss_trials;
  Progress bar(sc_.name, n_trials, progress);
  std::vector<int> tp(tfs.size(), 0);
  int wrong = 0, extra = 0, tn = 0, negatives = 0, touches = 0;
  std::vector<double> latencies, position_errors;
  for (int trial = 0; trial < n_trials; ++trial) {
    const TrialKind kind = trial < t_.touch_trials                     ? TrialKind::kTouch
                           : trial < t_.touch_trials + t_.hover_trials ? TrialKind::kHover
                                                                       : TrialKind::kNearMiss;
    Rng rng(StreamKey(sc_.seed, trial, "poi_trial"));
    HandOptions ho;
    ho.scale = t_.hand_scale.Sample(rng);
    ho.capsule_segments = 16;
    const HandModel hand = PoseHand(ho, HandJoints::Of(HandPose::kPoint));
    const double yaw = rng.Uniform(0, 2 * M_PI), pitch = t_.pitch_deg.Sample(rng) * M_PI / 180;
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX())).toRotationMatrix();
    // The index tip's lowest point, in the hand frame: where it meets the plate.
    const Eigen::Vector3d contact_in_hand = hand.landmarks_in_hand[8] - hand.radius_m[8] * (R.transpose() * Eigen::Vector3d::UnitZ());
    // Target: a button, an offset from its centre, projected onto the plate.
    const int button = int(rng.Bits() % menu.buttons.size());
    const cv::Rect& br = menu.buttons[button];
    const cv::Point2d target_menu(br.x + br.width / 2.0 + t_.target_offset_mm.Sample(rng) * px_per_mm,
                                  br.y + br.height / 2.0 + t_.target_offset_mm.Sample(rng) * px_per_mm);
    const Eigen::Vector3d target = ProjectorRayAtZ(proj, Apply(M, target_menu), plate_top);
    const double approach = t_.approach_s.Sample(rng), dwell = t_.dwell_s.Sample(rng);
    const Eigen::Vector3d up(0, 0, 0.12);
    std::vector<Keyframe> keys;
    if (kind == TrialKind::kHover) {
      const double h = t_.hover_height_m.Sample(rng);
      const Eigen::Vector3d dir(std::cos(yaw), std::sin(yaw), 0);
      keys = {{0, target - 0.12 * dir + Eigen::Vector3d(0, 0, 0.16)},
              {approach, target - 0.06 * dir + Eigen::Vector3d(0, 0, h)},
              {approach + 0.6, target + 0.06 * dir + Eigen::Vector3d(0, 0, h)},
              {approach + 0.9, target + 0.12 * dir + Eigen::Vector3d(0, 0, 0.16)}};
    } else {
      const Eigen::Vector3d low = kind == TrialKind::kTouch ? target : Eigen::Vector3d(target + Eigen::Vector3d(0, 0, t_.near_miss_height_m.Sample(rng)));
      keys = {{0, target + up}, {approach, low}, {approach + dwell, low}, {approach + dwell + 0.35, target + up}};
    }
    const Timeline path(keys);
    const double thr = t_.contact_threshold_mm / 1000;
    const double t_down = path.FirstTime([&](const Eigen::Vector3d& p) { return p.z() - plate_top <= thr; }, 0, 1e-4);

    std::vector<PoiTouchPipeline> pipes = base;
    std::vector<std::vector<TouchEvent>> downs(tfs.size());
    for (double t = 0.5 * dt; t <= path.end_s() + 0.2; t += dt) {
      Rigid3 world_from_hand = Rigid3::Identity();
      world_from_hand.linear() = R;
      world_from_hand.translation() = path.PositionAt(t) - R * contact_in_hand;
      Material skin;
      skin.albedo = {0.85, 0.6, 0.5};
      skin.ir_reflectivity = 0.6;
      Scene scene = world;
      scene.objects.push_back(HandObject(60003, ho, hand, world_from_hand, skin));
      const DepthFrame f = render(scene, t);
      for (size_t i = 0; i < pipes.size(); ++i)
        for (const auto& e : pipes[i].Process(f))
          if (e.kind == TouchEvent::kDown) downs[i].push_back(e);
    }
    if (kind == TrialKind::kTouch) {
      ++touches;
      // The true button: the one whose projected light falls on the contact point.
      Eigen::Vector2d q;
      proj.ProjectToPixel(target, &q);
      const int true_button = menu.ButtonAt(cv::Point2f(Apply(Minv, {q.x(), q.y()})));
      for (size_t i = 0; i < tfs.size(); ++i)
        tp[i] += downs[i].size() == 1 && downs[i][0].button == true_button;
      const auto& d = downs[0];
      extra += d.size() > 1;
      wrong += !d.empty() && d[0].button != true_button;
      if (!d.empty() && t_down >= 0) {
        latencies.push_back(1000 * (d[0].timestamp_s - t_down));
        const Eigen::Vector3d p = ProjectorRayAtZ(proj, Apply(M, d[0].menu_px), plate_top);
        position_errors.push_back(1000 * (p - target).head<2>().norm());
      }
    } else {
      ++negatives;
      tn += downs[0].empty();
    }
    bar.Step();
  }
  Metrics m;
  m["plate_found"] = 1;
  m["click_tpr"] = touches ? double(tp[0]) / touches : NAN;
  for (size_t i = 0; i < tfs.size(); ++i) m["click_tpr_tf" + std::to_string(tfs[i])] = touches ? double(tp[i]) / touches : NAN;
  m["click_tnr"] = negatives ? double(tn) / negatives : NAN;
  m["wrong_button_rate"] = touches ? double(wrong) / touches : NAN;
  m["extra_click_rate"] = touches ? double(extra) / touches : NAN;
  if (!latencies.empty()) {
    double s = 0;
    for (double l : latencies) s += l;
    m["latency_ms_mean"] = s / latencies.size();
    std::vector<double> sorted = latencies;
    std::sort(sorted.begin(), sorted.end());
    m["latency_ms_p95"] = sorted[std::min(sorted.size() - 1, size_t(std::ceil(0.95 * sorted.size())) - 1)];
    double e = 0;
    for (double x : position_errors) e += x;
    m["position_error_mm_mean"] = e / position_errors.size();
  }
  return m;
}

}  // namespace procamsim
