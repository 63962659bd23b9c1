#include "sim/depth_sensor.h"

#include <cmath>
#include <cstring>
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
  if (lateral_correlation_px < 1 || lateral_correlation_px > 256) return "lateral_correlation_px must be in 1..256";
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

namespace {

// acos to ~7e-5 rad (Abramowitz & Stegun 4.4.45) for the noise sigmas, where
// that is far below what the published models resolve.
inline float FastAcos(float x) {
  const float ax = std::min(1.f, std::abs(x));
  const float r = std::sqrt(1.f - ax) * (1.5707288f + ax * (-0.2121144f + ax * (0.0742610f - 0.0187293f * ax)));
  return x >= 0 ? r : float(M_PI) - r;
}

// Round half up without a libm call (x within +-2^22).
inline int RoundToInt(float x) { return int(x + 8388608.5f) - 8388608; }

}  // namespace

DepthCapture DepthSensor::Capture(const RayTracer& tracer, const Rigid3& world_from_camera, uint64_t noise_key,
                                  double timestamp_s, ThreadPool& pool, CastMode mode) const {
  const DepthSensorOptions& o = options_;
  const int W = o.intrinsics.width, H = o.intrinsics.height;
  // Reused across frames: fresh 5 MB buffers cost page faults on every frame.
  // (Lambdas below must see this thread's buffer, not their own thread_local.)
  thread_local HitBuffer scratch;
  HitBuffer& hits = scratch;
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
  // Axial sigma = a0 + a1 (z - z0)^2 (+ Nguyen's angle term beyond 60 deg).
  const bool noisy = kinect && o.axial_noise != AxialNoise::kNone;
  const bool nguyen = o.axial_noise == AxialNoise::kNguyen2012;
  const float a0 = nguyen ? 0.0012f : 0.f, a1 = nguyen ? 0.0019f : 1.425e-3f, z0 = nguyen ? 0.4f : 0.f;
  // Depth quantization step at z is z^2 * step / fb; its variance is step_z^2 / 12.
  const float q2 = step * step / (fb * fb * 12.f);
  std::vector<float> ir(tracer.scene().objects.size());
  for (size_t i = 0; i < ir.size(); ++i) ir[i] = float(tracer.scene().objects[i].material.ir_reflectivity);

  // The lateral offset field's nodes: two unit normals each, drawn by counter.
  const int B = o.lateral_correlation_px;
  const int nodes_x = W / B + 2, nodes_y = H / B + 2;
  std::vector<float> node_u, node_v;
  if (lateral) {
    node_u.resize(size_t(nodes_x) * nodes_y), node_v.resize(node_u.size());
    for (size_t i = 0; i < node_u.size(); ++i) {
      float unused;
      ThreeNormalsFromBits(BitsAt(noise_key ^ 0x6c617465726c6eULL, i), &node_u[i], &node_v[i], &unused);
    }
  }
  const float inv_b = 1.f / float(B);

  constexpr int kRows = 8;
  pool.ParallelFor((H + kRows - 1) / kRows, [&](int block) {
    for (int v = block * kRows; v < std::min(H, (block + 1) * kRows); ++v) {
      const size_t row = size_t(v) * W;
      std::memcpy(cap.gt_planar_z_m.ptr<float>(v), &hits.planar_z_m[row], W * sizeof(float));
      std::memcpy(cap.gt_ids.ptr<uint16_t>(v), &hits.object_id[row], W * sizeof(uint16_t));
      uint16_t* out = cap.frame.depth_mm.ptr<uint16_t>(v);
      if (!kinect) {
        for (int u = 0; u < W; ++u) {
          const float mm = hits.planar_z_m[row + u] * 1000.f + 0.5f;
          out[u] = hits.object_id[row + u] && mm < 65535.5f ? uint16_t(mm) : 0;
        }
        continue;
      }
      for (int u = 0; u < W; ++u) {
        const size_t p = row + u;
        size_t s = p;
        if (lateral && hits.object_id[p]) {
          const float gx = u * inv_b, gy = v * inv_b;
          const int ix = int(gx), iy = int(gy);
          const float fx = gx - ix, fy = gy - iy;
          const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
          const size_t n00 = size_t(iy) * nodes_x + ix, n01 = n00 + nodes_x;
          const float norm = 1.f / std::sqrt(w00 * w00 + w10 * w10 + w01 * w01 + w11 * w11);
          const float field_u = (w00 * node_u[n00] + w10 * node_u[n00 + 1] + w01 * node_u[n01] + w11 * node_u[n01 + 1]) * norm;
          const float field_v = (w00 * node_v[n00] + w10 * node_v[n00 + 1] + w01 * node_v[n01] + w11 * node_v[n01 + 1]) * norm;
          const float theta = FastAcos(hits.cos_incidence[p]);
          const float sl = 0.8f + 0.035f * theta / std::max(1e-3f, float(M_PI / 2) - theta);
          const int su = u + RoundToInt(sl * field_u);
          const int sv = v + RoundToInt(sl * field_v);
          if (su >= 0 && su < W && sv >= 0 && sv < H) s = size_t(sv) * W + su;
        }
        const float z = hits.planar_z_m[s];
        const float c = hits.cos_incidence[s];
        if (!hits.object_id[s] || !hits.visible[s] || z < zmin || z > zmax || c < cos_max ||
            ir[hits.object_index[s]] * c < min_ir) {
          out[u] = 0;
          continue;
        }
        const float inv_z = 1.f / z;
        float d = fb * inv_z;
        if (noisy) {
          float sigma = a0 + a1 * (z - z0) * (z - z0);
          if (nguyen && c < 0.5f) sigma = float(NguyenAxialSigmaM(z, FastAcos(c)));
          const float inj2 = sigma * sigma - q2 * z * z * z * z;
          // The pixel's own axial draw (the lateral offsets come from the node field).
          if (inj2 > 0) d += std::sqrt(inj2) * fb * inv_z * inv_z * NormalAt(noise_key, p);
        }
        const float dq = float(RoundToInt(d * inv_step)) * step;
        const float mm = dq > 0 ? fb / dq * 1000.f + 0.5f : 0.f;
        out[u] = mm >= 1.f && mm < 65535.5f ? uint16_t(mm) : 0;
      }
    }
  });
  return cap;
}

}  // namespace procamsim
