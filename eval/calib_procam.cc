#include "eval/calib_procam.h"

#include <cmath>

#include <opencv2/calib3d.hpp>

#include "eval/progress.h"
#include "sim/projector.h"

namespace procamsim {

namespace {
// The printed board: white (0.85) with black (0.04) circles, 2 mm per texel.
std::shared_ptr<const cv::Mat3f> MakeBoardTexture(const CalibProcamTrials& t) {
  const double texel_m = 0.0005;
  const int W = int(std::lround(t.board_width_m / texel_m)), H = int(std::lround(t.board_height_m / texel_m));
  auto tex = std::make_shared<cv::Mat3f>(H, W, cv::Vec3f(0.85f, 0.85f, 0.85f));
  for (const auto& c : t.printed.Points()) {
    // Texel (u, v) covers board x in [-w/2 + u*texel, ...], y from +h/2 downwards.
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const double x = -t.board_width_m / 2 + (u + 0.5) * texel_m, y = t.board_height_m / 2 - (v + 0.5) * texel_m;
        if ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) <= t.printed_radius_m * t.printed_radius_m)
          (*tex)(v, u) = cv::Vec3f(0.04f, 0.04f, 0.04f);
      }
  }
  return tex;
}
}  // namespace

CalibProcamRunner::CalibProcamRunner(const Scenario& sc)
    : sc_(sc),
      t_(std::get<CalibProcamTrials>(sc.trials)),
      board_texture_(MakeBoardTexture(t_)),
      camera_(sc.rgb_camera->options),
      projector_(sc.projector->options, sc.projector->WorldFromSensor()) {
  projector_.Submit(t_.projected.Image(), 0.0);  // the app shows its dot grid
}

RgbCapture CalibProcamRunner::RenderView(int i, ThreadPool& pool, bool with_truth) const {
  const RayTracer tracer(BoardScene(i));
  return camera_.Capture(tracer, sc_.rgb_camera->WorldFromSensor(), &projector_, i / camera_.options().fps,
                         AmbientLux(t_.ambient), StreamKey(sc_.seed, i, "rgb_noise"), pool, with_truth);
}

Scene CalibProcamRunner::BoardScene(int view) const {
  // The operator holds the board so the projected dots land on its white part.
  Rng rng(StreamKey(sc_.seed, view, "board_pose"));
  const Projector& proj = projector_;
  Eigen::Vector3d o, d;
  proj.PixelRay({t_.projected.centre_px.x, t_.projected.centre_px.y}, &o, &d);
  const Eigen::Vector3d target = o + rng.Uniform(t_.min_distance_m, t_.max_distance_m) * d;
  // Facing the projector (board +z towards it, board x along the projector's x), then tilted.
  const Eigen::Matrix3d Rp = proj.world_from_projector().linear();
  Eigen::Matrix3d facing;
  facing.col(0) = Rp.col(0);
  facing.col(2) = -Rp.col(2);
  facing.col(1) = facing.col(2).cross(facing.col(0));
  const double tx = rng.Uniform(-t_.tilt_deg, t_.tilt_deg), ty = rng.Uniform(-t_.tilt_deg, t_.tilt_deg);
  const Eigen::Matrix3d R = facing * RotationFromEulerXyzDeg({tx, ty, rng.Uniform(-10, 10)});
  SceneObject board;
  board.id = 1;
  board.type = ShapeType::kPlane;
  board.size_m = {t_.board_width_m, t_.board_height_m, 0};
  board.material.texture = board_texture_;
  board.world_from_object.linear() = R;
  board.world_from_object.translation() =
      target - R * Eigen::Vector3d(t_.projected_on_board_m.x(), t_.projected_on_board_m.y(), 0);
  Scene s = sc_.world;
  s.objects.push_back(board);
  return s;
}

Metrics CalibProcamRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered) const {
  const RgbCamera& camera = camera_;
  const Projector& proj = projector_;
  const Rigid3 world_from_camera = sc_.rgb_camera->WorldFromSensor();
  std::vector<ProcamView> views;
  Progress bar(sc_.name, t_.views, progress);
  *frames_rendered = 0;
  for (int i = 0; i < t_.views; ++i) {
    const RgbCapture c = RenderView(i, pool, false);
    ++*frames_rendered;
    ProcamView v;
    if (DetectProcamView(c.image, t_.printed, t_.projected, &v)) views.push_back(v);
    bar.Step();
  }
  Metrics m;
  m["views_used"] = double(views.size());
  const CameraIntrinsics& kc = camera.options().intrinsics;
  const CameraIntrinsics& kp = proj.options().intrinsics;
  const auto cal = CalibrateProcam(views, t_.printed, t_.projected, cv::Size(kc.width, kc.height),
                                   cv::Size(kp.width, kp.height), t_.calibration);
  if (!cal) return m;
  m["camera_reproj_rms_px"] = cal->camera_rms_px;
  m["projector_reproj_rms_px"] = cal->projector_rms_px;
  m["stereo_reproj_rms_px"] = cal->stereo_rms_px;
  m["camera_fx_rel_error"] = std::abs(cal->K_camera(0, 0) - kc.fx) / kc.fx;
  m["fx_rel_error"] = std::abs(cal->K_projector(0, 0) - kp.fx) / kp.fx;
  m["principal_point_error_px"] = std::hypot(cal->K_projector(0, 2) - kp.cx, cal->K_projector(1, 2) - kp.cy);
  const Rigid3 projector_from_camera = proj.world_from_projector().inverse() * world_from_camera;
  Eigen::Matrix3d R_est;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_est(r, c) = cal->R(r, c);
  m["rotation_error_deg"] = Eigen::AngleAxisd(R_est * projector_from_camera.linear().transpose()).angle() * 180 / M_PI;
  m["translation_error_mm"] =
      1e3 * (Eigen::Vector3d(cal->T[0], cal->T[1], cal->T[2]) - projector_from_camera.translation()).norm();
  // Held-out points: random projector pixels at random depths, in the camera frame.
  Rng rng(StreamKey(sc_.seed, 0, "procam_volume"));
  double sum2 = 0;
  for (int i = 0; i < t_.volume_points; ++i) {
    Eigen::Vector3d o, d;
    const Eigen::Vector2d q(rng.Uniform(0, kp.width - 1), rng.Uniform(0, kp.height - 1));
    proj.PixelRay(q, &o, &d);
    const Eigen::Vector3d p_world = o + d * rng.Uniform(t_.volume_min_depth_m, t_.volume_max_depth_m) / d.dot(proj.world_from_projector().linear().col(2));
    const Eigen::Vector3d p_cam = world_from_camera.inverse() * p_world;
    Eigen::Vector2d q_true;
    proj.ProjectToPixel(p_world, &q_true);
    const cv::Point2d q_est = ProjectToProjector(*cal, cv::Vec3d(p_cam.x(), p_cam.y(), p_cam.z()));
    sum2 += (q_est.x - q_true.x()) * (q_est.x - q_true.x()) + (q_est.y - q_true.y()) * (q_est.y - q_true.y());
  }
  m["true_rms_px_volume"] = std::sqrt(sum2 / t_.volume_points);
  return m;
}

}  // namespace procamsim
