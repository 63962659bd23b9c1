// experiment: depth_accuracy. Scores a depth sensor's output against the exact
// planar depth over a ground surface at several camera heights, and its noise
// on a frontal wall at several distances.
//
// Metrics (mm; fractions in 0..1):
//   mean_abs_error_mm_at_<h>  mean |measured - true| over valid ground pixels, all frames at height
//   h valid_fraction_at_<h>     valid ground pixels / ground pixels the camera sees
//   worst_mean_abs_error_mm   max over heights of mean_abs_error_mm_at_<h>
//   min_valid_fraction        min over heights of valid_fraction_at_<h>
//   noise_std_mm_at_<d>       std of (measured - true) over valid wall pixels, all frames at
//   distance d bias_mm_at_<d>            mean of (measured - true) over the same pixels
// <h> and <d> print as "1m" for whole metres, else "0p70m".
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "eval/registry.h"
#include "eval/scenario.h"
#include "sim/depth_sensor.h"

namespace procamsim {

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

struct DepthAccuracyFrame {
  int index = 0;  // frame number in the scenario
  int world = 0;  // 0: the scenario's world; k >= 1: frontal wall k-1
  int group = 0;  // index of the height (world 0) or distance
  Rigid3 world_from_camera = Rigid3::Identity();
  double timestamp_s = 0;
};

class DepthAccuracyRunner {
 public:
  explicit DepthAccuracyRunner(const Scenario& scenario);
  ~DepthAccuracyRunner();

  const std::vector<DepthAccuracyFrame>& frames() const { return frames_; }
  const DepthSensor& sensor() const { return sensor_; }
  DepthCapture Render(const DepthAccuracyFrame& frame, ThreadPool& pool) const;
  Metrics Run(ThreadPool& pool, bool progress) const;

 private:
  const Scenario& scenario_;
  const DepthAccuracyTrials& trials_;
  DepthSensor sensor_;
  std::vector<std::unique_ptr<RayTracer>> tracers_;  // [0] scenario world, [1..] walls
  std::vector<DepthAccuracyFrame> frames_;
};

// Registry entries (eval/registry.cc).
ExperimentKind DepthAccuracyExperiment();

}  // namespace procamsim
