// Scenario files, parsed once into typed structs that validate themselves.
// Runners never see YAML.
#pragma once

#include <cstdint>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <any>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/util/random.h"
#include "sim/depth_sensor.h"
#include "sim/projector.h"
#include "sim/rgb_camera.h"
#include "sim/scene.h"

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

class FrameCache;

struct Scenario {
  std::string file;
  std::vector<std::string>
      inputs;  // every file the scenario reads (itself first): outputs may not replace them
  std::string name;
  std::string description;
  std::string experiment;
  uint64_t seed = 0;
  Scene world;
  std::optional<DepthCameraSpec> depth_camera;
  std::optional<ProjectorSpec> projector;
  std::optional<RgbCameraSpec> rgb_camera;
  std::string rgb_camera_where;  // file:line of rig.rgb_camera (for messages)
  // The experiment's own options (its trials: map, parsed by the experiment's
  // registry entry); read with Trials<T>().
  std::any trials;
  // What determines the scenario's frames as written: the file (or sweep
  // point) without its name, description, seed and trials.detectors, as
  // text that depends neither on YAML style nor on key order (a part of the
  // frame cache's key, eval/frame_cache.h).
  std::string frames_text;
  // Not from the file: the on-disk frame cache a run reads and fills (run /
  // sweep --frame-cache), or none.
  std::shared_ptr<const FrameCache> frame_cache;
  template <class T>
  const T& Trials() const {
    return std::any_cast<const T&>(trials);
  }
  template <class T>
  T& Trials() {
    return std::any_cast<T&>(trials);
  }
};

// Parses and validates; throws InputError naming file:line:column.
Scenario LoadScenario(const std::string& path);
// The same from a YAML tree standing for the file at `path` (a sweep's point:
// the file with some values set); relative paths resolve against `path`'s folder.
Scenario LoadScenarioFromTree(const YAML::Node& tree, const std::string& path);
class YamlMap;
Scenario ParseScenario(YamlMap& root, const std::string& path);

}  // namespace procamsim
