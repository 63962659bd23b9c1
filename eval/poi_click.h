// experiment: poi_click -- the POI touch pipeline (core/touch) on rendered
// Kinect frames of a pointing hand, scored against contact truth.
//
// Metrics: click_tpr (touch trials with exactly one click, inside the touch's
// window, on the touched button; the window runs from contact onset to
// lift-off plus latency_bound_ms), click_tnr (hover and near-miss trials with
// no click), wrong_button_rate (the first click in the window on another
// button), extra_click_rate (touch trials with a click outside the window or
// more than one), latency_ms_mean / latency_ms_p95 (over the clicked touches:
// true touch-down -> the window's first click-down, simulated time),
// clicked_within_100ms / 200ms / 500ms (of all touches: the censored view),
// click_rate_at_2mm / 5mm / 10mm / 20mm (touch, hover and near-miss passes
// whose lowest fingertip height lies within 1 mm of it: the share that
// clicked; a touch's lowest height is 0), click_height_50_mm (where a
// decreasing fit of click against lowest height falls through 1/2); these
// two only with hover or near-miss trials,
// position_error_mm_mean (click position mapped back onto the plate vs
// the true contact point), button_size_95_mm (diameter of the circle around the
// true contact point that holds 95% of click positions; DIRECT's measure, here
// against the exact contact, so it is the tracker's own spread and offset),
// button_size_95_mm_offset_corrected (the same after a per-target offset
// correction, left out: each click against the mean of the other clicks on
// its button; buttons clicked once are left out);
// click_tpr_tf<N> for every extra Tf value; drag_tracked_fraction (drag
// trials: of the frames with the finger in contact over a button, the share
// in which the pipeline holds that button pressed);
// latency_to_event_ms_mean (contact -> the app is done with the frame that
// clicks), latency_to_photon_ms_mean / _p95 / _max (contact -> the first
// instant the pressed button's highlight is on the surface: the latency chain,
// then the projector's vsync, input lag and scan-out; over the clicked touches
// whose highlight was shown) and latency_stage_<stage>_ms_mean, the same
// touches' mean time in each stage (detection: contact -> the clicking
// frame's exposure; sensor, transfer, queue, processing, render, vsync_wait,
// projector_lag, scanout), which add up to latency_to_photon_ms_mean;
// with rig.rgb_camera (an observer camera, e.g. 120 fps, fixed exposure,
// rendering only the plate's region): observed_latency_ms_mean / _std / _max,
// from the frames it films: the frame at or after true contact to the first
// frame in which half of the clicked button's visible pixels look lit (as
// seed 003 counted frames of a high-speed video), over the clicked touches it
// saw light up (observed_touches; all left out when it saw none);
// observed_seen_rate (of the touches whose highlight was shown, the share it
// saw) and observed_minus_exact_ms_mean / _max_abs (against latency to the
// photon, touch by touch). `score` does not film: no observed_*.
// `run` also writes click_by_height.csv and latency_survival.csv (PoiCurves).
//
// The table and plate are cast once (a depth background); each frame re-casts
// only the pixels the hand can change. Trials run in parallel, one per thread,
// each with its own noise streams, so results do not depend on thread count.
#pragma once

#include "core/calib/dlt.h"
#include "core/touch/poi_touch.h"
#include "core/touch/touch_detector.h"
#include "sim/hand.h"
#include "sim/skinned_mesh.h"

#include <array>
#include <cstdint>
#include <map>
#include <functional>
#include <memory>

#include "eval/latency_chain.h"
#include "eval/metrics.h"
#include "eval/registry.h"
#include "eval/scenario.h"
#include "eval/touch_detectors.h"
#include "sim/depth_sensor.h"
#include "sim/rgb_camera.h"
#include "sim/thread_pool.h"

namespace procamsim {

// Detectors side by side on one run's frames (a sweep's shared runs fill them).
inline constexpr int kMaxPoiClickDetectors = 64;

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
  Distribution near_miss_height_m{Distribution::kUniform, 0.002, 0.025};
  Distribution drag_s{Distribution::kUniform, 0.5,
                      1.0};  // drag trials: slide time between two buttons
  Distribution approach_angle_deg = Distribution::Fixed(
      0);  // touch / near miss / drag: from vertical, the hand coming from behind the finger
  double contact_threshold_mm = 1.0;
  // A touch's click counts from contact onset to lift-off plus this; later
  // (or earlier) clicks are extra clicks.
  double latency_bound_ms = 300;
  // Sensor to the app's image (eval/latency_chain.h); the projector's side is the rig's projector.
  LatencyChainOptions latency;
  // The user of a touch trial. Reacting (the default): holds the contact
  // until the highlight is on the surface plus a reaction time, for at most
  // max_dwell_s; with no highlight by then lifts retap_height_m and taps
  // again, up to `attempts` contacts. Otherwise: holds dwell_s, once.
  struct User {
    bool reacts = true;
    Distribution reaction_ms{Distribution::kNormal, 190, 30, 100, 1000};
    double max_dwell_s = 1.0;
    int attempts = 3;
    double retap_height_m = 0.03;
    double retap_s = 0.4;
  } user;
  // With rig.rgb_camera: an observer filming the plate (seed 003's 120 fps
  // method) under this ambient light; observed_latency_* (run only).
  std::string observer_ambient = "office";
  std::vector<int> extra_min_pixels;  // also score these Tf values (click_tpr_tf<N>)
  bool depth_roi_plate =
      true;  // output only the pixels the pipeline reads (its plate ROI); else whole frames
  bool targets_in_turn = false;
  HandPose start_pose =
      HandPose::kPoint;  // the pose the hand forms "point" from during the approach
  // The camera -> projector mapping the pipeline uses: the sim's true one, or
  // a DLT file written by a calib_dlt run (calibration_dlt: path).
  std::optional<Dlt11> calibration_dlt;
  std::string calibration_file;
  // The hand's surface: the parametric capsules, or a skinned glTF whose
  // joints carry the hand joint names (hand_gltf: path, e.g. from
  // `procamsim make-hand`), posed by linear blend skinning to the same joints.
  std::shared_ptr<const SkinnedMesh>
      hand_gltf;  // touch trial i aims at button i mod buttons (else a seeded random button)
  PoiTouchOptions
      touch;  // the top-level POI keys: the app's plate finder and the poi detector's defaults
  // The detectors under test (`detectors:`; default [poi]), all on the same
  // frames. The first's metrics are unprefixed, the others' are "<label>.<metric>".
  struct Detector {
    std::string kind, label;
    DetectorFactory make;
  };
  std::vector<Detector> detectors;
};

// One rendered frame of a trial with its ground truth (for `render`).
struct PoiFrameTruth {
  int trial = 0, frame = 0;
  double timestamp_s = 0;
  const DepthCapture* capture = nullptr;
  int hand_id = 0;
  std::array<Eigen::Vector3d, 21> landmarks_world;
  Eigen::Vector3d index_pad_world;  // the skin point of the index tip that touches
  bool in_contact = false;          // finger within contact_threshold_mm of the plate
  Eigen::Vector3d target_world;     // where the trial's finger lands (or passes over)
  int target_button = -1;  // touch trials: the button whose light falls on the contact point
  std::string kind;        // touch | hover | near_miss
  // The first detector's events on this frame (none if it dropped the frame),
  // each with the point on the plate its menu position stands for (down
  // events; NaN for up events).
  std::vector<std::pair<TouchEvent, Eigen::Vector3d>> detections;
};

// One detector's event, at the trial frame that completed it.
struct LoggedEvent {
  int trial = 0, frame = 0;
  TouchEvent event;
  int line = 0;  // read from an event log: its line (for messages)
};

// The curves a run writes beside its metrics: CSV rows, the detector's label first.
struct PoiCurves {
  std::string by_height;  // click_by_height.csv: 1 mm bins of the lowest fingertip height, 0-30 mm
  std::string survival;   // latency_survival.csv: touches not clicked, every 10 ms to 1 s
};

class PoiClickRunner {
 public:
  explicit PoiClickRunner(const Scenario& scenario);
  ~PoiClickRunner();
  // Runs every detector on the trials' frames; `events` (if given) receives
  // each detector's events by label, `ms_per_frame` its mean processing time.
  Metrics Run(ThreadPool& pool, bool progress, int* frames_rendered,
              std::map<std::string, std::vector<LoggedEvent>>* events = nullptr,
              std::map<std::string, double>* ms_per_frame = nullptr,
              std::vector<std::pair<std::string, std::string>>* logs = nullptr,
              PoiCurves* curves = nullptr) const;
  // Scores event logs by detector label (from `run`'s events.jsonl or any
  // tool's) with the code Run uses: the same metrics for the same events.
  // Labels not in the scenario are refused; detectors with no log are skipped.
  Metrics Score(ThreadPool& pool,
                const std::map<std::string, std::vector<LoggedEvent>>& events) const;
  // Renders the trials' frames in order, from the first trial, until
  // `max_frames` (< 0: all); calls `fn` for each. Returns the frame count.
  // `setup` (if given) first receives the set-up frames (empty table, then the
  // surface) and what the detectors are told about the app. The first
  // detector runs on the frames (through its latency chain) as in Run: its
  // events are the frames' `detections`, and reacting users react to it, so
  // each trial lasts as long and moves as it did there.
  int Render(
      int max_frames, ThreadPool& pool, const std::function<void(const PoiFrameTruth&)>& fn,
      const std::function<void(const TouchSetupFrames&, const TouchSetup&)>& setup = {}) const;

  struct Rig;
  struct Plan;

 private:
  // Sets up the first `set_up_slots` detectors (run: all; render with
  // reacting users: the first, whose highlights they react to; score and
  // render otherwise: none, the rig and the app only).
  std::unique_ptr<Rig> BuildRig(ThreadPool& pool, size_t set_up_slots = SIZE_MAX) const;
  Plan PlanTrial(const Rig& rig, int trial) const;
  void BuildObserver(Rig& rig, ThreadPool& pool) const;

  const Scenario& sc_;
  const PoiClickTrials& t_;
};

// Scoring helpers (used by ScoreEvents; tested in eval/poi_click_test).
// A decreasing fit of click (y, 0..1) against height (pool adjacent
// violators) over (height, y) passes: the height where it falls through 1/2,
// interpolated between the means of the blocks on either side; 0 if it starts
// below 1/2, the highest height if it never falls below. (Written by hand:
// OpenCV, Eigen and Ceres have no isotonic fit.)
double HalfClickHeight(std::vector<std::pair<double, double>> passes);
// Each error minus the mean of the other errors of its group (leave-one-out
// offset correction), as lengths; groups of one are left out.
std::vector<double> LeaveOneOutResiduals(const std::vector<Eigen::Vector2d>& errors,
                                         const std::vector<int>& groups);

// Registry entries (eval/registry.cc).
ExperimentKind PoiClickExperiment();

}  // namespace procamsim
