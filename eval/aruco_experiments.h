// The ArUco projector-camera experiments (ECE 445 reproduction, seed 003):
//   aruco_homography      grid and off-plane mapping error of a calibration made
//                         through render -> detect -> fit
//   aruco_ambient         marker detection rate per ambient light level
//   platform_pose_update  the paper's translational homography update after a
//                         yaw/pitch of the projector vs full recalibration vs truth
// The app under test (core/calib) produces the projector image; the sim shows it.
#pragma once

#include "core/calib/aruco_homography.h"

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "eval/metrics.h"
#include "eval/output.h"
#include "eval/registry.h"
#include "eval/scenario.h"

namespace procamsim {

// Shared by the ArUco experiments: the pattern the app projects and how it calibrates.
struct ArucoSpec {
  ArucoPatternOptions pattern;
  ArucoCalibrationOptions calibration;
  int max_frames = 30;  // give up calibrating after this many camera frames
};

// experiment: aruco_homography. Calibrate through render -> detect -> fit,
// then score the homography on a grid of projector points inside the marker
// quadrilateral, on the surface and at heights above it.
struct ArucoHomographyTrials {
  ArucoSpec aruco;
  std::string ambient = "office";
  int surface_object_id = 1;
  int grid_cols = 8, grid_rows = 6;
  std::vector<double> offplane_heights_mm{10, 25, 50};
};

// experiment: aruco_ambient. Per ambient level, randomized trials (rig pose
// jitter, surface albedo); a trial succeeds if one frame shows all four markers.
struct ArucoAmbientTrials {
  ArucoSpec aruco;
  // Named levels (AmbientNames) or illuminances in lux ("7000"); the metrics
  // take the name, or the number as a tag (detect_rate_7000lx).
  std::vector<std::string> ambient_levels;
  std::vector<double> level_lux;        // each level's illuminance
  std::vector<std::string> level_tags;  // each level's name in the metrics
  int trials_per_level = 30;
  // Direct sun (world.sun) on top of a room level: per trial the sun's
  // elevation and azimuth are drawn, so its patch (through the window) lands
  // on a different part of the table; metrics *_direct_sun.
  struct Sun {
    bool on = false;
    int trials = 40;
    std::string ambient = "window_daylight";
    Distribution elevation_deg = Distribution::Fixed(35);  // the parser's default: world.sun's
    Distribution azimuth_deg = Distribution::Fixed(0);     // the parser's default: world.sun's
  } sun;
  int surface_object_id = 1;
  Distribution albedo = Distribution::Fixed(0.8);
  Distribution position_jitter_m = Distribution::Fixed(0);
  Distribution angle_jitter_deg = Distribution::Fixed(0);
};

// experiment: platform_pose_update. Calibrate at rest, then yaw and pitch the
// projector (and the camera with it, if move_camera) by each angle about the
// projector's centre; compare the paper's translational update and a full
// recalibration with the true mapping.
struct PlatformPoseTrials {
  ArucoSpec aruco;
  std::string ambient = "office";
  int surface_object_id = 1;
  std::vector<double> angles_deg;
  bool move_camera = false;
  int grid_cols = 8, grid_rows = 6;
};

// One RGB frame of an experiment: which world, where the rig is, what light.
struct RgbFrameSpec {
  int index = 0;
  int world = 0;  // index into the runner's tracers
  Rigid3 world_from_projector = Rigid3::Identity();
  Rigid3 world_from_camera = Rigid3::Identity();
  double ambient_lux = 0;
  double timestamp_s = 0;
  int trial = 0;  // what the frame belongs to (trial / angle; -1: the rest pose)
  int group = 0;
};

class ArucoRunner {
 public:
  explicit ArucoRunner(const Scenario& scenario);
  ~ArucoRunner();

  const std::vector<RgbFrameSpec>& frames() const { return frames_; }
  RgbCapture Render(const RgbFrameSpec& f, ThreadPool& pool, bool with_truth) const;
  // The frame's camera image: from the scenario's frame cache if it holds it,
  // else rendered (and stored there).
  cv::Mat3b Image(const RgbFrameSpec& f, ThreadPool& pool) const;
  const Scene& WorldOf(const RgbFrameSpec& f) const;  // the frame's world (its albedo, its sun)
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered) const;

  const ArucoPattern& pattern() const { return pattern_; }

  // RMS and max of |H(camera pixel) - projector pixel| over the marker grid,
  // for points `height_m` above the surface; NaN if H is missing.
  struct MappingError {
    double rms_px = NAN, max_px = NAN;
  };
  MappingError Score(const std::optional<cv::Matx33d>& H, const Rigid3& world_from_projector,
                     const Rigid3& world_from_camera, double height_m) const;

 private:
  struct Calibration {
    std::optional<cv::Matx33d> camera_to_projector;
    int frames = 0;
  };
  // The app's calibration loop over the frames of `trial` (one rig pose):
  // frames until accepted or max_frames.
  Calibration Calibrate(int trial, ThreadPool& pool, int* frames_rendered) const;
  Metrics RunHomography(ThreadPool& pool, bool progress, int* frames_rendered) const;
  Metrics RunAmbient(ThreadPool& pool, bool progress, int* frames_rendered) const;
  Metrics RunPlatform(ThreadPool& pool, bool progress, int* frames_rendered) const;

  const Scenario& sc_;
  const ArucoSpec& aruco_;
  int surface_id_ = 1;
  int grid_cols_ = 8, grid_rows_ = 6;
  ArucoPattern pattern_;
  RgbCamera camera_;
  std::vector<std::unique_ptr<RayTracer>> tracers_;
  std::vector<RgbFrameSpec> frames_;
  mutable std::string cache_key_;  // the frame cache's key, made on first use
};

// Projector pixels on a cols x rows grid of cell centres inside the quadrilateral of marker
// centres.
std::vector<Eigen::Vector2d> MarkerGrid(const ArucoPattern& pattern, int cols, int rows);

// Rotates a pose about its own centre: yaw turns the optical axis towards
// image +x, pitch towards image +y.
Rigid3 YawPitch(const Rigid3& world_from_sensor, double yaw_rad, double pitch_rad);

// Registry entries (eval/registry.cc).
ExperimentKind ArucoHomographyExperiment();
ExperimentKind ArucoAmbientExperiment();
ExperimentKind PlatformPoseExperiment();

}  // namespace procamsim
