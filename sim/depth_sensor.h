// Depth sensor models over the ray tracer.
//
// `ideal`: exact planar depth of the first hit, rounded to 1 mm.
//
// `kinect_v1`: a structured-light camera whose IR emitter sits `emitter_in_camera_m`
// from the IR camera (default 75 mm along +x). Per pixel, in this order:
//   1. lateral noise (ICL-NUIM style): the pixel takes the clean return of the
//      pixel at a Gaussian offset (sigma from the lateral model, nearest
//      pixel). The offsets form a smooth random field, independent Gaussians at
//      nodes `lateral_correlation_px` apart interpolated bilinearly (and
//      renormalized to unit variance), because the Kinect's block matcher
//      correlates ~9x9 windows: edges wobble coherently and flat interiors stay
//      whole (independent per-pixel shifts would riddle them with holes).
//      Depth edges therefore jitter by about a pixel; values
//      are never interpolated across a discontinuity, so there are no
//      "flying pixels" between foreground and background (the Kinect v1's
//      block matcher reports one surface or the other, or nothing).
//   2. invalid (0) if nothing was hit, if the hit is not visible from the
//      emitter (shadow ray: the familiar band on the side of an object away
//      from the emitter), outside [min_range_m, max_range_m], at incidence
//      beyond max_incidence_deg, or if ir_reflectivity * cos(incidence) is
//      below min_ir_return.
//   3. disparity d = fx * b / z; Gaussian noise added in disparity space with
//      sigma_d = fx * b * sigma_z / z^2, where sigma_z is the chosen published
//      axial model; then d is quantized to disparity_step_px (1/8 px) and
//      z = fx * b / d. The published sigmas were measured on real sensors and
//      so already include the quantization; the model injects
//      sqrt(max(0, sigma_z^2 - step_z^2 / 12)) so that the total matches.
//   4. rounded to whole millimetres (uint16, 0 = invalid).
// All noise of a frame comes from one stream key; each pixel draws by counter,
// so the frame does not depend on thread count.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "core/geometry/frames.h"
#include "sim/raytracer.h"

namespace procamsim {

enum class DepthModel { kIdeal, kKinectV1 };
enum class AxialNoise { kNone, kNguyen2012, kKhoshelham2012 };
enum class LateralNoise { kNone, kNguyen2012 };

struct DepthSensorOptions {
  DepthModel model = DepthModel::kKinectV1;
  AxialNoise axial_noise = AxialNoise::kNguyen2012;
  LateralNoise lateral_noise = LateralNoise::kNguyen2012;
  CameraIntrinsics intrinsics;  // 640x480, f = 580 px by default
  double fps = 30;
  Eigen::Vector3d emitter_in_camera_m{0.075, 0, 0};
  double min_range_m = 0.5;
  double max_range_m = 4.0;
  double max_incidence_deg = 80;
  double disparity_step_px = 1.0 / 8;
  double min_ir_return = 0.02;
  int lateral_correlation_px = 3;  // node spacing of the lateral offset field (1: independent per pixel)

  std::string Validate() const;  // empty if valid
  bool Check() const { return Validate().empty(); }
  double baseline_m() const { return emitter_in_camera_m.norm(); }
};

// Published noise models (metres, radians).
// Nguyen, Izadi, Lovell 2012: axial sigma for 10..60 deg, plus their angle term beyond 60 deg.
double NguyenAxialSigmaM(double z_m, double theta_rad);
// Nguyen et al. 2012 lateral sigma, pixels.
double NguyenLateralSigmaPx(double theta_rad);
// Khoshelham & Elberink 2012: sigma_Z = 1.425e-3 Z^2.
double KhoshelhamAxialSigmaM(double z_m);

struct DepthCapture {
  DepthFrame frame;          // what the sensor outputs
  cv::Mat1f gt_planar_z_m;   // exact planar z of the first hit, 0 where nothing was hit
  cv::Mat1w gt_ids;          // object id per pixel, 0 where nothing was hit
};

class DepthSensor {
 public:
  explicit DepthSensor(const DepthSensorOptions& options);

  const DepthSensorOptions& options() const { return options_; }
  // The model's total axial sigma (metres) at depth z and incidence theta.
  double AxialSigmaM(double z_m, double theta_rad) const;
  // Depth quantization step (metres) at depth z.
  double DepthStepM(double z_m) const;

  DepthCapture Capture(const RayTracer& tracer, const Rigid3& world_from_camera, uint64_t noise_key, double timestamp_s,
                       ThreadPool& pool, CastMode mode = CastMode::kPackets16) const;

  // The bare cast a frame needs (primary + emitter visibility), for benchmarks.
  void CastOnly(const RayTracer& tracer, const Rigid3& world_from_camera, ThreadPool& pool, HitBuffer* hits,
                CastMode mode = CastMode::kPackets16) const;

 private:
  DepthSensorOptions options_;
  CameraRays rays_;
};

}  // namespace procamsim
