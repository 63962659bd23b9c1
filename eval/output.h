// Writing results users read: an output directory that appears whole or not
// at all, sorted-key JSON, 16-bit depth PNGs with JSON sidecars, float EXRs.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/geometry/pose.h"
#include "sim/depth_sensor.h"
#include "sim/projector.h"
#include "sim/rgb_camera.h"

namespace procamsim {

// Files go to a hidden sibling "<dir>.partial-<pid>"; Commit() replaces `dir`
// with it. If never committed (error, exception), the partial is removed.
class OutputDir {
 public:
  explicit OutputDir(const std::string& dir);
  ~OutputDir();
  std::string Path(const std::string& name) const;
  void Commit();

 private:
  std::string dir_, tmp_;
  bool committed_ = false;
};

// Pretty JSON (objects have sorted keys) with a trailing newline.
void WriteJson(const std::string& path, const nlohmann::json& j);
void WriteImage(const std::string& path, const cv::Mat& image);  // throws std::runtime_error on failure

nlohmann::json PoseJson(const Rigid3& world_from_sensor);
nlohmann::json DepthSensorJson(const DepthSensorOptions& o);
// Sidecar of color_NNNN.png.
nlohmann::json ColorSidecar(const RgbCameraOptions& camera, const Rigid3& world_from_camera,
                            const Rigid3& world_from_projector, const ProjectorOptions& projector, double timestamp_s,
                            double exposure_s, double ambient_lux, int frame);
nlohmann::json IntrinsicsJson(const CameraIntrinsics& k);
// Sidecar of depth_NNNN.png.
nlohmann::json DepthSidecar(const DepthSensorOptions& o, const Rigid3& world_from_sensor, double timestamp_s, int frame);

}  // namespace procamsim
