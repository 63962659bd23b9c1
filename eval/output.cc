#include "eval/output.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

namespace procamsim {

namespace fs = std::filesystem;

OutputDir::OutputDir(const std::string& dir) : dir_(dir) {
  fs::path p(dir);
  if (p.filename().empty()) p = p.parent_path();
  tmp_ = (p.parent_path() / ("." + p.filename().string() + ".partial-" + std::to_string(getpid()))).string();
  fs::remove_all(tmp_);
  fs::create_directories(tmp_);
}

OutputDir::~OutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
}

std::string OutputDir::Path(const std::string& name) const { return (fs::path(tmp_) / name).string(); }

void OutputDir::Commit() {
  std::error_code ec;
  fs::remove_all(dir_, ec);
  fs::rename(tmp_, dir_);
  committed_ = true;
}

void WriteJson(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  std::vector<int> params;
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".exr") == 0)
    params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};  // 32-bit, never half
  if (!cv::imwrite(path, image, params)) throw std::runtime_error("cannot write " + path);
}

nlohmann::json PoseJson(const Rigid3& T) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(T.matrix()(r, c));
    m.push_back(row);
  }
  const Eigen::Quaterniond q(T.linear());
  return {{"world_from_sensor", m},
          {"position_m", {T.translation().x(), T.translation().y(), T.translation().z()}},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"convention", "opencv camera frame: x right, y down, z forward"}};
}

nlohmann::json DepthSensorJson(const DepthSensorOptions& o) {
  const char* model = o.model == DepthModel::kIdeal ? "ideal" : "kinect_v1";
  const char* axial = o.axial_noise == AxialNoise::kNone         ? "none"
                      : o.axial_noise == AxialNoise::kNguyen2012 ? "nguyen2012"
                                                                 : "khoshelham2012";
  return {{"model", model},
          {"noise", axial},
          {"lateral_noise", o.lateral_noise == LateralNoise::kNone ? "none" : "nguyen2012"},
          {"fps", o.fps},
          {"emitter_in_camera_m", {o.emitter_in_camera_m.x(), o.emitter_in_camera_m.y(), o.emitter_in_camera_m.z()}},
          {"min_range_m", o.min_range_m},
          {"max_range_m", o.max_range_m},
          {"max_incidence_deg", o.max_incidence_deg},
          {"disparity_step_px", o.disparity_step_px},
          {"min_ir_return", o.min_ir_return},
          {"lateral_correlation_px", o.lateral_correlation_px}};
}

nlohmann::json IntrinsicsJson(const CameraIntrinsics& k) {
  return {{"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"distortion",
           {{"model", "brown_conrady"},
            {"k1", k.distortion.k1},
            {"k2", k.distortion.k2},
            {"p1", k.distortion.p1},
            {"p2", k.distortion.p2},
            {"k3", k.distortion.k3}}}};
}

nlohmann::json ColorSidecar(const RgbCameraOptions& c, const Rigid3& world_from_camera,
                            const Rigid3& world_from_projector, const ProjectorOptions& p, double timestamp_s,
                            double exposure_s, double ambient_lux, int frame) {
  return {{"frame", frame},
          {"timestamp_s", timestamp_s},
          {"exposure_s", exposure_s},
          {"ambient_lux", ambient_lux},
          {"encoding", "sRGB 8-bit"},
          {"camera", {{"intrinsics", IntrinsicsJson(c.intrinsics)}, {"pose", PoseJson(world_from_camera)},
                      {"gain", c.gain}, {"full_well_e", c.full_well_e}, {"read_noise_e", c.read_noise_e},
                      {"samples_per_pixel", c.samples_per_axis * c.samples_per_axis}}},
          {"projector", {{"intrinsics", IntrinsicsJson(p.intrinsics)}, {"pose", PoseJson(world_from_projector)},
                         {"brightness_lm", p.brightness_lm}, {"black_level", p.black_level}, {"gamma", p.gamma},
                         {"refresh_hz", p.refresh_hz}}}};
}

nlohmann::json DepthSidecar(const DepthSensorOptions& o, const Rigid3& world_from_sensor, double timestamp_s, int frame) {
  const CameraIntrinsics& k = o.intrinsics;
  const nlohmann::json intr = IntrinsicsJson(k);
  return {{"frame", frame},
          {"timestamp_s", timestamp_s},
          {"width", k.width},
          {"height", k.height},
          {"intrinsics", {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}}},
          {"distortion", intr["distortion"]},
          {"depth_scale", 0.001},
          {"depth_unit", "mm"},
          {"invalid_value", 0},
          {"semantics", "planar_z"},
          {"sensor_pose", PoseJson(world_from_sensor)},
          {"sensor", DepthSensorJson(o)}};
}

}  // namespace procamsim
