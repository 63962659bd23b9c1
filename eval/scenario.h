// Scenario files, parsed once into typed structs that validate themselves.
// Runners never see YAML.
#pragma once

#include <cstdint>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/calib/aruco_homography.h"
#include "core/calib/disk_detector.h"
#include "core/calib/dlt.h"
#include "core/calib/procam_calibration.h"
#include "core/touch/poi_touch.h"
#include "core/util/random.h"
#include "sim/depth_sensor.h"
#include "sim/projector.h"
#include "sim/hand.h"
#include "sim/rgb_camera.h"
#include "sim/scene.h"
#include "sim/skinned_mesh.h"

namespace procamsim {

// A value that is fixed or drawn per trial from the trial's own stream:
// `0.5`, `{uniform: [a, b]}` or `{normal: {mean: m, std: s}}`. A key with a
// valid range checks fixed values, uniform bounds and normal means against
// it, and clips normal draws to it.
struct Distribution {
  enum Kind { kFixed, kUniform, kNormal } kind = kFixed;
  double a = 0, b = 0;  // fixed: a; uniform: [a, b]; normal: mean a, std b
  double lo = -INFINITY, hi = INFINITY;
  double Sample(Rng& rng) const;
  static Distribution Fixed(double v) { return {kFixed, v, 0}; }
};

// Where a sensor sits: at position_m, looking at look_at_m, image up towards up_m.
struct SensorPlacement {
  Eigen::Vector3d position_m{0, 0, 1};
  Eigen::Vector3d look_at_m{0, 0, 0};
  Eigen::Vector3d up_m{0, 1, 0};
  Rigid3 WorldFromSensor() const { return WorldFromCameraLookAt(position_m, look_at_m, up_m); }
};

struct DepthCameraSpec : SensorPlacement {
  DepthSensorOptions sensor;
};
struct ProjectorSpec : SensorPlacement {
  ProjectorOptions options;
};
struct RgbCameraSpec : SensorPlacement {
  RgbCameraOptions options;
};

// experiment: depth_accuracy. The camera looks at rig.depth_camera.look_at_m
// along the rig's viewing line, from each of `heights_m` (distance to the
// look-at point); then, in a world of its own, at a frontal wall at each of
// `frontal_plane_distances_m`.
struct DepthAccuracyTrials {
  int ground_object_id = 1;  // the surface whose error is scored
  std::vector<double> heights_m;
  int frames_per_height = 10;
  std::vector<double> frontal_plane_distances_m;
  int frames_per_distance = 5;
  Eigen::Vector2d frontal_plane_size_m{10, 8};
  Material frontal_plane_material;
};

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
  std::vector<std::string> ambient_levels;
  int trials_per_level = 30;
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

// experiment: calib_dlt (POI, seed 000 section 3.4). The app projects a grid;
// a disk is placed at each intersection (on the table, or on a block of one of
// `block_heights_m` for the multi-height set), with a seeded placement error;
// the depth camera sees it before/after; core detects it and fits the
// 11-parameter DLT. Scored on held-out points filling the working volume.
struct CalibDltTrials {
  int surface_object_id = 1;
  int grid_cols = 10, grid_rows = 6;
  int grid_margin_px = 96;
  double disk_diameter_m = 0.03, disk_thickness_m = 0.005;
  double placement_sigma_m = 0.001;
  std::vector<double> block_heights_m{0, 0.05, 0.10, 0.15};
  double block_size_m = 0.06;
  int frames_per_capture = 3;
  std::vector<int> subsets{10, 20, 30, 60};
  int volume_points = 400;
  double volume_max_height_m = 0.15;
  double check_height_m = 0.10;
  int repetitions = 1;  // independent calibrations (fresh placement and sensor noise); metrics are their means
  DltOptions dlt;
  DiskDetectorOptions detector;
  ReferencePlaneOptions plane;
};

// experiment: calib_procam (seed 002 section 2.1). A board with printed black
// circles (left part) is held in `views` seeded poses so that the projector's
// white dot grid lands on its white right part; the camera sees both.
struct CalibProcamTrials {
  int views = 12;
  double board_width_m = 0.40, board_height_m = 0.30;
  CircleGrid printed{4, 5, 0.035, -0.175, 0.07};
  double printed_radius_m = 0.009;
  DotPattern projected;
  Eigen::Vector2d projected_on_board_m{0.09, 0.0};  // where the dot grid's centre lands on the board
  double min_distance_m = 0.75, max_distance_m = 1.05;
  double tilt_deg = 20;
  std::string ambient = "office";
  int volume_points = 400;
  double volume_min_depth_m = 0.6, volume_max_depth_m = 1.2;
  int repetitions = 1;  // independent calibrations: means of the metrics, and the Monte-Carlo check of the covariance
  ProcamCalibrationOptions calibration;
};

// experiment: poi_click (POI, seed 000 section 3.5). A pointing hand taps the
// menu buttons projected onto a plate (touch trials), passes over it (hover)
// or stops just short of it (near miss); the core POI pipeline runs on the
// Kinect frames; clicks are scored against contact truth.
struct PoiClickTrials {
  int plate_object_id = 2;
  Distribution plate_rotation_deg = Distribution::Fixed(0);  // drawn once per scenario seed
  int menu_cols = 3, menu_rows = 2;
  int touch_trials = 200, hover_trials = 200, near_miss_trials = 100, drag_trials = 0;
  int total_trials() const { return touch_trials + hover_trials + near_miss_trials + drag_trials; }
  Distribution hand_scale = Distribution::Fixed(1.0);
  Distribution approach_s{Distribution::kUniform, 0.3, 0.6};
  Distribution dwell_s{Distribution::kUniform, 0.25, 0.5};
  Distribution pitch_deg{Distribution::kUniform, 40, 65};  // finger below horizontal
  Distribution target_offset_mm{Distribution::kNormal, 0, 8};
  Distribution hover_height_m{Distribution::kUniform, 0.03, 0.15};
  Distribution near_miss_height_m{Distribution::kUniform, 0.010, 0.025};
  Distribution drag_s{Distribution::kUniform, 0.5, 1.0};  // drag trials: slide time between two buttons
  Distribution approach_angle_deg = Distribution::Fixed(0);  // touch / near miss / drag: from vertical, the hand coming from behind the finger
  double contact_threshold_mm = 1.0;
  std::vector<int> extra_min_pixels;  // also score these Tf values (click_tpr_tf<N>)
  bool depth_roi_plate = true;        // output only the pixels the pipeline reads (its plate ROI); else whole frames
  bool targets_in_turn = false;
  HandPose start_pose = HandPose::kPoint;  // the pose the hand forms "point" from during the approach
  // The camera -> projector mapping the pipeline uses: the sim's true one, or
  // a DLT file written by a calib_dlt run (calibration_dlt: path).
  std::optional<Dlt11> calibration_dlt;
  std::string calibration_file;
  // The hand's surface: the parametric capsules, or a skinned glTF whose
  // joints carry the hand joint names (hand_gltf: path, e.g. from
  // `procamsim make-hand`), posed by linear blend skinning to the same joints.
  std::shared_ptr<const SkinnedMesh> hand_gltf;       // touch trial i aims at button i mod buttons (else a seeded random button)
  PoiTouchOptions touch;
};

using ExperimentTrials = std::variant<DepthAccuracyTrials, ArucoHomographyTrials, ArucoAmbientTrials,
                                      PlatformPoseTrials, CalibDltTrials, CalibProcamTrials, PoiClickTrials>;

struct Scenario {
  std::string file;
  std::string name;
  std::string description;
  std::string experiment;
  uint64_t seed = 0;
  Scene world;
  std::optional<DepthCameraSpec> depth_camera;
  std::optional<ProjectorSpec> projector;
  std::optional<RgbCameraSpec> rgb_camera;
  ExperimentTrials trials;
};

// Names of the experiments this build knows, in catalogue order.
const std::vector<std::string>& ExperimentNames();

// Parses and validates; throws InputError naming file:line:column.
Scenario LoadScenario(const std::string& path);

}  // namespace procamsim
