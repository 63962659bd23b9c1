#include "eval/calib_procam_graycode.h"

#include <optional>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "eval/frame_cache.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/progress.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"

namespace procamsim {

namespace {
// The printed chessboard: white (0.85) and black (0.04) squares, 0.5 mm texels;
// the corner grid's first corner is the top left square's bottom right corner.
std::shared_ptr<const cv::Mat3f> MakeChessboardTexture(const CalibGrayCodeTrials& t) {
  const double texel_m = 0.0005;
  const int W = int(std::lround(t.board_width_m / texel_m)),
            H = int(std::lround(t.board_height_m / texel_m));
  auto tex = std::make_shared<cv::Mat3f>(H, W, cv::Vec3f(0.85f, 0.85f, 0.85f));
  const double s = t.corners.spacing;
  const double left = t.corners.x0 - s, top = t.corners.y0 + s;  // the squares' outer edge
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const double x = -t.board_width_m / 2 + (u + 0.5) * texel_m,
                   y = t.board_height_m / 2 - (v + 0.5) * texel_m;
      const int i = int(std::floor((x - left) / s)), j = int(std::floor((top - y) / s));
      if (i < 0 || j < 0 || i > t.corners.cols || j > t.corners.rows) continue;
      if ((i + j) % 2 == 0) (*tex)(v, u) = cv::Vec3f(0.04f, 0.04f, 0.04f);
    }
  return tex;
}
}  // namespace

CalibGrayCodeRunner::CalibGrayCodeRunner(const Scenario& sc)
    : sc_(sc),
      t_(sc.Trials<CalibGrayCodeTrials>()),
      board_texture_(MakeChessboardTexture(t_)),
      camera_(sc.rgb_camera->options) {
  const CameraIntrinsics& kp = sc.projector->options.intrinsics;
  frames_ = GrayCodeFrames(cv::Size(kp.width, kp.height));
}

Scene CalibGrayCodeRunner::BoardScene(int view, uint64_t seed) const {
  Rng rng(StreamKey(seed, view, "graycode_board_pose"));
  const CameraIntrinsics& kp = sc_.projector->options.intrinsics;
  const Eigen::Vector2d target(kp.width * (0.5 + t_.spread * (rng.Uniform() - 0.5)),
                               kp.height * (0.5 + t_.spread * (rng.Uniform() - 0.5)));
  const double distance = rng.Uniform(t_.min_distance_m, t_.max_distance_m);
  const double tx = rng.Uniform(-t_.tilt_deg, t_.tilt_deg),
               ty = rng.Uniform(-t_.tilt_deg, t_.tilt_deg);
  const Projector projector(sc_.projector->options, sc_.projector->WorldFromSensor());
  Scene s = sc_.world;
  s.objects.push_back(HeldBoard(projector, target, distance, tx, ty, rng.Uniform(-10, 10), {0, 0},
                                {t_.board_width_m, t_.board_height_m}, board_texture_));
  t_.board.Apply(&s.objects.back());
  return s;
}

Rigid3 HandMotion(const CalibGrayCodeTrials& t, int view, uint64_t seed, double dt,
                  const Eigen::Vector3d& centre) {
  static constexpr double kHz[3] = {0.4, 0.9, 9.0}, kWeight[3] = {1, 0.5, 0.1};
  // sin(w dt + phase) - sin(phase) has mean square 1/2 + sin^2(phase): 1 over
  // the phases, so the displacement from the white frame has RMS ~1 per unit.
  const double norm = std::sqrt(1 + 0.25 + 0.01);
  Rng rng(StreamKey(seed, view, "graycode_hand_held"));
  Eigen::Vector3d shift = Eigen::Vector3d::Zero(), turn = Eigen::Vector3d::Zero();
  for (int axis = 0; axis < 6; ++axis)
    for (int i = 0; i < 3; ++i) {
      const double phase = rng.Uniform(0, 2 * M_PI);
      // Zero at the white frame: sin(w dt + phase) - sin(phase).
      const double v =
          kWeight[i] * (std::sin(2 * M_PI * kHz[i] * dt + phase) - std::sin(phase)) / norm;
      if (axis < 3)
        shift[axis] += t.hand_held_mm / 1000 * v;
      else
        turn[axis - 3] += t.hand_held_deg * M_PI / 180 * v;
    }
  Rigid3 m = Rigid3::Identity();
  m.translation() = centre + shift;
  if (turn.norm() > 0) m.rotate(Eigen::AngleAxisd(turn.norm(), turn.normalized()));
  m.translate(-centre);
  return m;
}

std::vector<RgbCapture> CalibGrayCodeRunner::RenderView(int view, uint64_t seed, ThreadPool& pool,
                                                        bool with_truth) const {
  const Scene still = BoardScene(view, seed);
  const bool held = t_.hand_held_mm > 0 || t_.hand_held_deg > 0;
  std::optional<RayTracer> fixed;
  if (!held) fixed.emplace(still);
  Projector projector(sc_.projector->options, sc_.projector->WorldFromSensor());
  const Rigid3 world_from_camera = sc_.rgb_camera->WorldFromSensor();
  const double lux = AmbientLux(t_.ambient);
  const int n = int(frames_.size());
  std::vector<RgbCapture> out;
  // The white frame with the camera's own exposure control, then the exposure locked.
  std::optional<RgbCamera> locked;
  cv::Mat3b bgr;
  for (int k = 0; k < n; ++k) {
    cv::cvtColor(frames_[k], bgr, cv::COLOR_GRAY2BGR);
    projector.ShowStill(bgr);
    const RgbCamera& cam = locked ? *locked : camera_;
    std::optional<RayTracer> moved;
    const double fps = camera_.options().fps, stamp = (view * n + k) / fps;
    if (held) {  // the sway over the frame's window (motion blur, rolling shutter)
      Scene s = still;
      SceneObject& board = s.objects.back();
      const Rigid3 rest = board.world_from_object;
      const Scene swaying = KeyframedScene(
          [&](double t) {
            SceneObject b = board;
            b.world_from_object =
                HandMotion(t_, view, seed, k / fps + (t - stamp), rest.translation()) * rest;
            return b;
          },
          cam.Window(stamp));
      s.motion = swaying.motion;
      board = swaying.objects[0];
      board.world_from_object = HandMotion(t_, view, seed, k / fps, rest.translation()) * rest;
      moved.emplace(s);
    }
    const RayTracer& tracer = held ? *moved : *fixed;
    out.push_back(cam.Capture(tracer, world_from_camera, &projector, stamp, lux,
                              StreamKey(seed, view * n + k, "graycode_rgb_noise"), pool,
                              with_truth));
    if (k == 0) {
      RgbCameraOptions o = camera_.options();
      o.auto_exposure = false;
      o.exposure_s = out[0].exposure_s;
      locked.emplace(o);
    }
  }
  return out;
}

Metrics CalibGrayCodeRunner::Run(ThreadPool& pool, bool progress, int* frames_rendered,
                                 double* solve_s, nlohmann::json* camera_corners) const {
  const Projector projector(sc_.projector->options, sc_.projector->WorldFromSensor());
  const ProcamTruth truth(sc_, projector, t_.volume_points, t_.volume_min_depth_m,
                          t_.volume_max_depth_m);
  const CameraIntrinsics& kc = truth.kc;
  const CameraIntrinsics& kp = truth.kp;
  const cv::Size cam_size(kc.width, kc.height), proj_size(kp.width, kp.height);
  const Rigid3 camera_from_world = sc_.rgb_camera->WorldFromSensor().inverse();
  const int n_corners = t_.corners.cols * t_.corners.rows;
  // Parameters each OpenCV stage fits: 4 intrinsics, 4 or 5 distortion terms, 6 per board pose.
  const int lens_params = 4 + (t_.graycode.calibration.fix_k3 ? 4 : 5);

  // The frame cache: each pose's camera images (the pattern sequence).
  const FrameCache* cache = sc_.frame_cache.get();
  const std::string cache_key = cache ? FramesKey(sc_, "graycode pose images") : "";
  const std::vector<ImageShape> shapes(frames_.size(), {CV_8UC3, kc.height, kc.width});
  Progress bar(sc_.name, t_.repetitions * t_.views, progress);
  *frames_rendered = 0;
  Metrics measured, sum;  // over every repetition; over those that calibrated
  int calibrated = 0;
  double max_projector_views = 0;  // the most views any repetition had for the projector
  for (int r = 0; r < t_.repetitions; ++r) {
    const uint64_t seed = r == 0 ? sc_.seed : StreamKey(sc_.seed, r, "graycode_repetition");
    std::vector<GrayCodeView> views;
    double cam_e2 = 0, proj_e2 = 0;
    int cam_n = 0, proj_n = 0;
    long decoded = 0, window = 0;
    for (int i = 0; i < t_.views; ++i) {
      // A pose's camera images, read from the frame cache or rendered (and stored).
      const int trial = r * t_.views + i;
      std::optional<std::vector<cv::Mat>> images =
          cache ? cache->Read(cache_key, trial, shapes) : std::nullopt;
      if (!images) {
        images.emplace();
        for (const auto& c : RenderView(i, seed, pool, false)) images->push_back(c.image);
        if (cache) cache->Write(cache_key, trial, *images);
      }
      *frames_rendered += int(images->size());
      GrayCodeView v;
      const auto t0 = std::chrono::steady_clock::now();
      const bool found = DecodeGrayCodeView(*images, t_.corners, proj_size, t_.graycode, &v);
      if (solve_s)
        *solve_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      bar.Step();
      if (!found) continue;
      decoded += v.decoded_pixels, window += v.window_pixels;
      // The two measurement steps against the true corners.
      const Scene scene = BoardScene(i, seed);  // kept: `board` refers into it
      const SceneObject& board = scene.objects.back();
      const auto pts = t_.corners.Points();
      for (int k = 0; k < n_corners; ++k) {
        const Eigen::Vector3d X = t_.board.TruePoint(board, pts[k].x, pts[k].y);
        const Eigen::Vector2d c = kc.Project(camera_from_world * X);
        cam_e2 += std::pow(v.camera_px[k].x - c.x(), 2) + std::pow(v.camera_px[k].y - c.y(), 2);
        ++cam_n;
      }
      for (size_t k = 0; k < v.projector_index.size(); ++k) {
        const auto& p = pts[v.projector_index[k]];
        Eigen::Vector2d q;
        projector.ProjectToPixel(t_.board.TruePoint(board, p.x, p.y), &q);
        proj_e2 +=
            std::pow(v.projector_px[k].x - q.x(), 2) + std::pow(v.projector_px[k].y - q.y(), 2);

        ++proj_n;
      }
      views.push_back(std::move(v));
    }
    measured["views_used"] += double(views.size());
    measured["decoded_fraction"] += window ? double(decoded) / window : 0;
    measured["corners_decoded_fraction"] += cam_n ? double(proj_n) / cam_n : 0;
    // No corner measured: NaN, which fails the run naming the metric.
    measured["camera_corner_error_px_rms"] += cam_n ? std::sqrt(cam_e2 / cam_n) : NAN;
    measured["projector_corner_error_px_rms"] += proj_n ? std::sqrt(proj_e2 / proj_n) : NAN;
    Metrics m;
    int np = 0, nc = 0, nv = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const auto cal =
        CalibrateProcamGrayCode(views, t_.corners, cam_size, proj_size, t_.graycode, &nc, &np, &nv);
    if (solve_s)
      *solve_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r == 0 && camera_corners) {
      nlohmann::json& j = *camera_corners;
      j["imager_size"] = {kc.width, kc.height};
      j["board"] = {{"cols", t_.corners.cols},
                    {"rows", t_.corners.rows},
                    {"spacing_m", t_.corners.spacing},
                    {"order", "row-major from the top left, x right, y down the board"}};
      j["views"] = nlohmann::json::array();
      for (const auto& v : views) {
        nlohmann::json pts = nlohmann::json::array();
        for (const auto& p : v.camera_px) pts.push_back({p.x, p.y});
        j["views"].push_back(pts);
      }
      j["truth"] = {{"fx", kc.fx},
                    {"fy", kc.fy},
                    {"cx", kc.cx},
                    {"cy", kc.cy},
                    {"distortion", kc.distortion.OpenCvCoefficients()}};
      if (cal) {
        const cv::Matx33d& K = cal->K_camera;
        const auto& D = cal->D_camera;
        j["opencv"] = {{"fx", K(0, 0)},
                       {"fy", K(1, 1)},
                       {"cx", K(0, 2)},
                       {"cy", K(1, 2)},
                       {"distortion", {D[0], D[1], D[2], D[3], D[4]}},
                       {"rms_px", cal->camera_rms_px}};
      }
    }
    max_projector_views = std::max(max_projector_views, double(nv));
    if (!cal) continue;
    ++calibrated;
    m["projector_views_used"] = nv;
    m["camera_reproj_rms_px"] = cal->camera_rms_px;
    m["projector_reproj_rms_px"] = cal->projector_rms_px;
    m["stereo_reproj_rms_px"] = cal->stereo_rms_px;
    m["camera_reproj_rms_px_dof"] =
        DofCorrectedRms(cal->camera_rms_px, nc, lens_params + 6 * int(views.size()));
    m["projector_reproj_rms_px_dof"] =
        DofCorrectedRms(cal->projector_rms_px, np, lens_params + 6 * nv);
    truth.Score(*cal, &m);
    for (const auto& [k, v] : m) sum[k] += v;
  }
  Metrics m;
  m["calibrated_fraction"] = double(calibrated) / t_.repetitions;
  for (const auto& [k, v] : measured) m[k] = v / t_.repetitions;
  for (const auto& [k, v] : sum) m[k] = calibrated ? v / calibrated : NAN;
  // No repetition calibrated: say which side failed instead of leaving NaNs.
  if (!calibrated) {
    const int need = t_.graycode.calibration.min_views;
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "calib_procam_graycode: no calibration: %.0f of %d boards found by the camera, "
                  "%.0f of them with 6 or more corners decoded in the projector (%.1f%% of "
                  "corners); each device needs %d views (check the rig sees the boards and the "
                  "projector's light on them decodes: ambient, bit_threshold, lit_threshold, "
                  "window_half_px, the projector's focus)",
                  m["views_used"], t_.views, max_projector_views,
                  100 * m["corners_decoded_fraction"], need);
    throw InputError(sc_.file, msg);
  }
  return m;
}

namespace {
CalibGrayCodeTrials ParseCalibGrayCode(YamlMap& m) {
  CalibGrayCodeTrials t;
  ParseHeldBoards(m, t.graycode.calibration.min_views, &t);
  t.spread = m.DoubleIn("spread", t.spread, 0, 1);
  t.hand_held_mm = m.DoubleIn("hand_held_mm", t.hand_held_mm, 0, 50);
  t.hand_held_deg = m.DoubleIn("hand_held_deg", t.hand_held_deg, 0, 10);
  t.graycode.bit_threshold = int(m.IntIn("bit_threshold", t.graycode.bit_threshold, 0, 255));
  t.graycode.lit_threshold = int(m.IntIn("lit_threshold", t.graycode.lit_threshold, 0, 255));
  // A window of (2h + 1)^2 pixels must be able to hold min_window_pixels (40): h >= 3.
  t.graycode.window_half_px = int(m.IntIn("window_half_px", t.graycode.window_half_px, 3, 200));
  t.graycode.calibration.fix_k3 = m.Bool("fix_k3", t.graycode.calibration.fix_k3);
  t.graycode.corners = m.Choice("corners", "classic", {"classic", "sector_based"}) == "classic"
                           ? GrayCodeOptions::Corners::kClassic
                           : GrayCodeOptions::Corners::kSectorBased;
  m.ReportUnused();
  return t;
}
}  // namespace

ExperimentKind CalibGrayCodeExperiment() {
  ExperimentKind k;
  k.algorithm_keys = {"bit_threshold", "lit_threshold", "window_half_px", "fix_k3", "corners"};
  k.name = "calib_procam_graycode";
  k.summary =
      "projector-camera calibration by Gray-code structured light and local homographies "
      "(Moreno & Taubin 2012) against the true devices";
  k.needs = {"projector", "rgb_camera"};
  k.parse = [](YamlMap& m, Scenario& sc) -> std::any {
    CalibGrayCodeTrials t = ParseCalibGrayCode(m);
    // The projector's 42 frames are kept (one byte a pixel each) for the whole run.
    const CameraIntrinsics& kp = sc.projector->options.intrinsics;
    const double need = 42.0 * kp.width * kp.height;
    if (need > 2.0 * (1ull << 30)) {
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "calib_procam_graycode: the 42 Gray-code frames of a %d x %d projector need "
                    "%.1f GiB, over the 2 GiB budget",
                    kp.width, kp.height, need / (1ull << 30));
      throw InputError(sc.file, msg);
    }
    return t;
  };
  k.run = [](const Scenario& sc, ThreadPool& pool, bool progress, RunStats* stats) {
    const CalibGrayCodeRunner runner(sc);
    nlohmann::json corners;
    const Metrics m = runner.Run(pool, progress, &stats->frames, &stats->solve_s, &corners);
    stats->artifacts.emplace_back("camera_corners.json",
                                  [corners](const std::string& path) { WriteJson(path, corners); });
    stats->simulated_s = stats->frames / sc.rgb_camera->options.fps;
    return m;
  };
  k.render = [](const Scenario& sc, int max_frames, ThreadPool& pool, const OutputDir& out,
                bool progress) {
    const CalibGrayCodeRunner runner(sc);
    const int per_view = runner.frames_per_view();
    const int n = FrameCount(max_frames, size_t(runner.views()) * per_view);
    Progress bar(sc.name + " render", n, progress);
    int written = 0;
    for (int i = 0; written < n; ++i) {
      const std::vector<RgbCapture> caps = runner.RenderView(i, sc.seed, pool, true);
      for (int f = 0; f < per_view && written < n; ++f, ++written) {
        WriteColorFrame(out, written, sc.rgb_camera->options, sc.projector->options,
                        sc.rgb_camera->WorldFromSensor(), sc.projector->WorldFromSensor(), caps[f],
                        AmbientLux(sc.Trials<CalibGrayCodeTrials>().ambient), written, &sc.world);
        bar.Step();
      }
    }
    return n;
  };
  return k;
}

}  // namespace procamsim
