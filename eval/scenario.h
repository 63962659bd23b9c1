// Scenario files, parsed once into typed structs that validate themselves.
// Runners never see YAML.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "sim/depth_sensor.h"
#include "sim/scene.h"

namespace procamsim {

struct DepthCameraSpec {
  DepthSensorOptions sensor;
  Eigen::Vector3d position_m{0, 0, 1};
  Eigen::Vector3d look_at_m{0, 0, 0};
  Eigen::Vector3d up_m{0, 1, 0};
  Rigid3 WorldFromCamera() const;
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

using ExperimentTrials = std::variant<DepthAccuracyTrials>;

struct Scenario {
  std::string file;
  std::string name;
  std::string description;
  std::string experiment;
  uint64_t seed = 0;
  Scene world;
  DepthCameraSpec depth_camera;
  ExperimentTrials trials;
};

// Names of the experiments this build knows, in catalogue order.
const std::vector<std::string>& ExperimentNames();

// Parses and validates; throws InputError naming file:line:column.
Scenario LoadScenario(const std::string& path);

}  // namespace procamsim
