#include "sim/depth_sensor.h"

#include <cmath>
#include <sstream>

#include "core/util/random.h"

namespace procamsim {

double NguyenAxialSigmaM(double z, double theta) {
  double s = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
  if (theta > M_PI / 3) {
    const double g = theta / (M_PI / 2 - theta);
    s += 0.0001 / std::sqrt(z) * g * g;
  }
  return s;
}

double NguyenLateralSigmaPx(double theta) { return 0.8 + 0.035 * theta / (M_PI / 2 - theta); }

double KhoshelhamAxialSigmaM(double z) { return 1.425e-3 * z * z; }

std::string DepthSensorOptions::Validate() const {
  const std::string k = intrinsics.Validate();
  if (!k.empty()) return k;
  if (!(fps > 0 && std::isfinite(fps))) return "fps must be positive";
  if (!emitter_in_camera_m.allFinite()) return "emitter_in_camera_m must be finite";
  if (model == DepthModel::kKinectV1 && !(baseline_m() > 1e-4)) return "kinect_v1 needs an emitter baseline > 0.1 mm";
  if (!(min_range_m >= 0 && max_range_m > min_range_m && std::isfinite(max_range_m)))
    return "range must satisfy 0 <= min_range_m < max_range_m";
  if (!(max_incidence_deg > 0 && max_incidence_deg <= 90)) return "max_incidence_deg must be in (0, 90]";
  if (!(disparity_step_px > 0 && disparity_step_px <= 1)) return "disparity_step_px must be in (0, 1]";
  if (!(min_ir_return >= 0 && min_ir_return < 1)) return "min_ir_return must be in [0, 1)";
  return "";
}

DepthSensor::DepthSensor(const DepthSensorOptions& options)
    : options_(options), rays_(CameraRays::For(options.intrinsics)) {}

double DepthSensor::AxialSigmaM(double z, double theta) const {
  switch (options_.axial_noise) {
    case AxialNoise::kNone: return 0;
    case AxialNoise::kNguyen2012: return NguyenAxialSigmaM(z, theta);
    case AxialNoise::kKhoshelham2012: return KhoshelhamAxialSigmaM(z);
  }
  return 0;
}

double DepthSensor::DepthStepM(double z) const {
  if (options_.model == DepthModel::kIdeal) return 1e-3;
  return z * z / (options_.intrinsics.fx * options_.baseline_m()) * options_.disparity_step_px;
}

void DepthSensor::CastOnly(const RayTracer& tracer, const Rigid3& world_from_camera, ThreadPool& pool,
                           HitBuffer* hits, CastMode mode) const {
  if (options_.model == DepthModel::kKinectV1) {
    const Eigen::Vector3d emitter_in_world = world_from_camera * options_.emitter_in_camera_m;
    tracer.CastCamera(rays_, world_from_camera, &emitter_in_world, pool, hits, mode);
  } else {
    tracer.CastCamera(rays_, world_from_camera, nullptr, pool, hits, mode);
  }
}

DepthCapture DepthSensor::Capture(const RayTracer& tracer, const Rigid3& world_from_camera, uint64_t noise_key,
                                  double timestamp_s, ThreadPool& pool, CastMode mode) const {
  const DepthSensorOptions& o = options_;
  const int W = o.intrinsics.width, H = o.intrinsics.height;
  HitBuffer hits;
  CastOnly(tracer, world_from_camera, pool, &hits, mode);

  DepthCapture cap;
  cap.frame.intrinsics = o.intrinsics;
  cap.frame.timestamp_s = timestamp_s;
  cap.frame.depth_mm.create(H, W);
  cap.gt_planar_z_m.create(H, W);
  cap.gt_ids.create(H, W);

  const bool kinect = o.model == DepthModel::kKinectV1;
  const bool lateral = kinect && o.lateral_noise == LateralNoise::kNguyen2012;
  const float fb = float(o.intrinsics.fx * o.baseline_m());
  const float step = float(o.disparity_step_px), inv_step = 1.f / step;
  const float zmin = float(o.min_range_m), zmax = float(o.max_range_m);
  const float cos_max = float(std::cos(o.max_incidence_deg * M_PI / 180.0));
  const float min_ir = float(o.min_ir_return);
  std::vector<float> ir(tracer.scene().objects.size());
  for (size_t i = 0; i < ir.size(); ++i) ir[i] = float(tracer.scene().objects[i].material.ir_reflectivity);

  constexpr int kRows = 8;
  pool.ParallelFor((H + kRows - 1) / kRows, [&](int block) {
    for (int v = block * kRows; v < std::min(H, (block + 1) * kRows); ++v) {
      uint16_t* out = cap.frame.depth_mm.ptr<uint16_t>(v);
      float* gtz = cap.gt_planar_z_m.ptr<float>(v);
      uint16_t* gti = cap.gt_ids.ptr<uint16_t>(v);
      for (int u = 0; u < W; ++u) {
        const size_t p = size_t(v) * W + u;
        gtz[u] = hits.planar_z_m[p];
        gti[u] = hits.object_id[p];
        if (!kinect) {
          const float mm = std::round(hits.planar_z_m[p] * 1000.f);
          out[u] = hits.object_id[p] && mm <= 65535.f ? uint16_t(mm) : 0;
          continue;
        }
        size_t s = p;
        if (lateral && hits.object_id[p]) {
          const float theta = std::acos(std::min(1.f, hits.cos_incidence[p]));
          const float sl = 0.8f + 0.035f * theta / (float(M_PI / 2) - theta);
          const int su = u + int(std::lround(sl * NormalAt(noise_key, 3 * p)));
          const int sv = v + int(std::lround(sl * NormalAt(noise_key, 3 * p + 1)));
          if (su >= 0 && su < W && sv >= 0 && sv < H) s = size_t(sv) * W + su;
        }
        const float z = hits.planar_z_m[s];
        const float c = hits.cos_incidence[s];
        if (!hits.object_id[s] || !hits.visible[s] || z < zmin || z > zmax || c < cos_max ||
            ir[hits.object_index[s]] * c < min_ir) {
          out[u] = 0;
          continue;
        }
        float d = fb / z;
        if (o.axial_noise != AxialNoise::kNone) {
          const double sigma_z = AxialSigmaM(z, c >= 0.5f ? 0.0 : std::acos(double(c)));
          const double step_z = double(z) * z / fb * step;
          const double inj2 = sigma_z * sigma_z - step_z * step_z / 12;
          if (inj2 > 0) d += float(std::sqrt(inj2)) * fb / (z * z) * NormalAt(noise_key, 3 * p + 2);
        }
        const float dq = std::round(d * inv_step) * step;
        const float zq = dq > 0 ? fb / dq : 0.f;
        const float mm = std::round(zq * 1000.f);
        out[u] = (dq > 0 && mm <= 65535.f) ? uint16_t(mm) : 0;
      }
    }
  });
  return cap;
}

}  // namespace procamsim
