#include "sim/depth_sensor.h"

#include <algorithm>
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

// The output of quantized disparity index i (disparity i * step): whole
// millimetres of z = fb / d, 0 where that is no valid depth.
inline uint16_t MmOfDisparityIndex(int i, float fb, float step) {
  const float dq = float(i) * step;
  const float mm = dq > 0 ? fb / dq * 1000.f + 0.5f : 0.f;
  return mm >= 1.f && mm < 65535.5f ? uint16_t(mm) : 0;
}

}  // namespace

void DepthReturns::Resize(int w, int h) {
  width = w, height = h;
  const size_t n = size_t(w) * h;
  disparity_px.resize(n), sigma_px.resize(n), lateral_px.resize(n);
}

DepthSensor::DepthSensor(const DepthSensorOptions& options)
    : options_(options), rays_(CameraRays::For(options.intrinsics)) {
  const DepthSensorOptions& o = options_;
  rc_.fb = float(o.intrinsics.fx * o.baseline_m());
  rc_.step = float(o.disparity_step_px);
  rc_.zmin = float(o.min_range_m), rc_.zmax = float(o.max_range_m);
  rc_.cos_max = float(std::cos(o.max_incidence_deg * M_PI / 180.0));
  rc_.min_ir = float(o.min_ir_return);
  rc_.lateral = o.lateral_noise == LateralNoise::kNguyen2012;
  rc_.noisy = o.axial_noise != AxialNoise::kNone;
  rc_.nguyen = o.axial_noise == AxialNoise::kNguyen2012;
  // Axial sigma = a0 + a1 (z - z0)^2 (+ Nguyen's angle term beyond 60 deg).
  rc_.a0 = rc_.nguyen ? 0.0012f : 0.f, rc_.a1 = rc_.nguyen ? 0.0019f : 1.425e-3f, rc_.z0 = rc_.nguyen ? 0.4f : 0.f;
  // Depth quantization step at z is z^2 * step / fb; its variance is step_z^2 / 12.
  rc_.q2 = rc_.step * rc_.step / (rc_.fb * rc_.fb * 12.f);
  if (options_.model != DepthModel::kKinectV1) return;
  // Output millimetres for every quantized disparity index a return nearer
  // than 5 cm cannot exceed (the rest are computed directly).
  const int n = int(std::min(1e6, rc_.fb / 0.05 / rc_.step)) + 2;
  mm_of_disparity_.resize(n);
  for (int i = 0; i < n; ++i) mm_of_disparity_[i] = MmOfDisparityIndex(i, rc_.fb, rc_.step);
}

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


// The clean return at pixel p: validity, disparity and its injected noise
// sigma at the hit there, and the sigma of the pixel's own lateral offset.
inline void DepthSensor::ReturnAt(const HitBuffer& hits, const std::vector<float>& ir, size_t p, DepthReturns* r) const {
  const ReturnConstants& k = rc_;
  const float c = hits.cos_incidence[p];
  if (k.lateral && hits.object_id[p]) {
    const float theta = FastAcos(c);
    r->lateral_px[p] = 0.8f + 0.035f * theta / std::max(1e-3f, float(M_PI / 2) - theta);
  } else {
    r->lateral_px[p] = 0.f;
  }
  const float z = hits.planar_z_m[p];
  if (!hits.object_id[p] || !hits.visible[p] || z < k.zmin || z > k.zmax || c < k.cos_max ||
      ir[hits.object_index[p]] * c < k.min_ir) {
    r->disparity_px[p] = 0.f;
    r->sigma_px[p] = 0.f;
    return;
  }
  const float inv_z = 1.f / z;
  r->disparity_px[p] = k.fb * inv_z;
  r->sigma_px[p] = 0.f;
  if (!k.noisy) return;
  float sigma = k.a0 + k.a1 * (z - k.z0) * (z - k.z0);
  if (k.nguyen && c < 0.5f) sigma = float(NguyenAxialSigmaM(z, FastAcos(c)));
  const float inj2 = sigma * sigma - k.q2 * z * z * z * z;
  if (inj2 > 0) r->sigma_px[p] = std::sqrt(inj2) * k.fb * inv_z * inv_z;
}

void DepthSensor::ComputeReturns(const HitBuffer& hits, const std::vector<float>& ir, DepthReturns* out,
                                 ThreadPool& pool) const {
  const int W = hits.width, H = hits.height;
  out->Resize(W, H);
  if (options_.model != DepthModel::kKinectV1) return;
  constexpr int kRows = 16;
  pool.ParallelFor((H + kRows - 1) / kRows, [&](int block) {
    const size_t a = size_t(block) * kRows * W, b = std::min(size_t(H), size_t(block + 1) * kRows) * W;
    for (size_t p = a; p < b; ++p) ReturnAt(hits, ir, p, out);
  });
}

void DepthSensor::ComputeReturns(const HitBuffer& hits, const std::vector<float>& ir,
                                 const std::vector<uint32_t>& pixels, DepthReturns* out) const {
  if (options_.model != DepthModel::kKinectV1) return;
  for (uint32_t p : pixels) ReturnAt(hits, ir, p, out);
}

namespace {
// IR reflectivity by object index, appended for `scene`'s objects.
void AppendIr(const Scene& scene, std::vector<float>* ir) {
  for (const auto& o : scene.objects) ir->push_back(float(o.material.ir_reflectivity));
}
}  // namespace

DepthCapture DepthSensor::Capture(const RayTracer& tracer, const Rigid3& world_from_camera, uint64_t noise_key,
                                  double timestamp_s, ThreadPool& pool, CastMode mode) const {
  // Reused across frames: fresh 5 MB buffers cost page faults on every frame.
  thread_local HitBuffer hits;
  thread_local DepthReturns returns;
  HitBuffer& h = hits;
  DepthReturns& r = returns;
  CastOnly(tracer, world_from_camera, pool, &h, mode);
  std::vector<float> ir;
  AppendIr(tracer.scene(), &ir);
  ComputeReturns(h, ir, &r, pool);
  return Synthesize(h, r, noise_key, timestamp_s, pool);
}

DepthBackground DepthSensor::Background(const RayTracer& statics, const Rigid3& world_from_camera,
                                        ThreadPool& pool) const {
  DepthBackground bg;
  bg.statics = &statics;
  bg.world_from_camera = world_from_camera;
  CastOnly(statics, world_from_camera, pool, &bg.hits);
  bg.far_z_m = RayTracer::BaseFarZ(bg.hits);
  AppendIr(statics.scene(), &bg.ir);
  ComputeReturns(bg.hits, bg.ir, &bg.returns, pool);
  return bg;
}

const DepthCapture& DepthSensor::CaptureOver(const DepthBackground& bg, const RayTracer& moving, uint64_t noise_key,
                                      double timestamp_s, ThreadPool& pool, DepthWorkspace* ws,
                                      const PixelRect& roi) const {
  if (ws->background != &bg) {
    ws->background = &bg;
    ws->hits = bg.hits;
    ws->returns = bg.returns;
  } else {
    for (uint32_t p : ws->changed) {
      ws->hits.CopyPixel(bg.hits, p);
      ws->returns.disparity_px[p] = bg.returns.disparity_px[p];
      ws->returns.sigma_px[p] = bg.returns.sigma_px[p];
      ws->returns.lateral_px[p] = bg.returns.lateral_px[p];
    }
  }
  ws->changed.clear();
  ws->ir = bg.ir;
  AppendIr(moving.scene(), &ws->ir);
  const bool kinect = options_.model == DepthModel::kKinectV1;
  const Eigen::Vector3d emitter = bg.world_from_camera * options_.emitter_in_camera_m;
  moving.CastCameraOver(*bg.statics, bg.hits, bg.far_z_m, rays_, bg.world_from_camera, kinect ? &emitter : nullptr,
                        uint16_t(bg.ir.size()), pool, &ws->hits, &ws->changed, roi.Grown(kRoiCastMargin));
  ComputeReturns(ws->hits, ws->ir, ws->changed, &ws->returns);
  Synthesize(ws->hits, ws->returns, noise_key, timestamp_s, pool, roi, &ws->capture);
  return ws->capture;
}

DepthCapture DepthSensor::Synthesize(const HitBuffer& hits, const DepthReturns& r, uint64_t noise_key,
                                     double timestamp_s, ThreadPool& pool, const PixelRect& roi) const {
  DepthCapture cap;
  Synthesize(hits, r, noise_key, timestamp_s, pool, roi, &cap);
  return cap;
}

void DepthSensor::Synthesize(const HitBuffer& hits, const DepthReturns& r, uint64_t noise_key, double timestamp_s,
                             ThreadPool& pool, const PixelRect& roi, DepthCapture* out_capture) const {
  const DepthSensorOptions& o = options_;
  const int W = o.intrinsics.width, H = o.intrinsics.height;
  DepthCapture& cap = *out_capture;
  cap.frame.intrinsics = o.intrinsics;
  cap.frame.timestamp_s = timestamp_s;
  cap.frame.depth_mm.create(H, W);
  cap.gt_planar_z_m.create(H, W);
  cap.gt_ids.create(H, W);

  const bool kinect = o.model == DepthModel::kKinectV1;
  const bool lateral = kinect && o.lateral_noise == LateralNoise::kNguyen2012;
  const float inv_step = 1.f / rc_.step;
  const int n_lut = int(mm_of_disparity_.size());

  // The lateral offset field's nodes: two unit normals each, drawn by counter;
  // pixel (u, v) interpolates the nodes around (u / B, v / B).
  const int B = o.lateral_correlation_px;
  const int nodes_x = W / B + 2, nodes_y = H / B + 2;
  std::vector<float> node_u, node_v;
  std::vector<int> col_node(W), row_node(H);
  std::vector<float> col_frac(W), row_frac(H);
  if (lateral) {
    node_u.resize(size_t(nodes_x) * nodes_y), node_v.resize(node_u.size());
    for (size_t i = 0; i < node_u.size(); ++i) {
      float unused;
      ThreeNormalsFromBits(BitsAt(noise_key ^ 0x6c617465726c6eULL, i), &node_u[i], &node_v[i], &unused);
    }
    const float inv_b = 1.f / float(B);
    for (int u = 0; u < W; ++u) col_node[u] = int(u * inv_b), col_frac[u] = u * inv_b - col_node[u];
    for (int v = 0; v < H; ++v) row_node[v] = int(v * inv_b), row_frac[v] = v * inv_b - row_node[v];
  }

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
          out[u] = roi.Contains(u, v) && hits.object_id[row + u] && mm < 65535.5f ? uint16_t(mm) : 0;
        }
        continue;
      }
      const int iy = row_node[v];
      const float fy = row_frac[v];
      const int u0 = std::clamp(roi.x0, 0, W), u1 = std::clamp(roi.x1, u0, W);
      const bool row_in = v >= roi.y0 && v < roi.y1;
      std::fill(out, out + (row_in ? u0 : W), uint16_t(0));
      if (!row_in) continue;
      std::fill(out + u1, out + W, uint16_t(0));
      for (int u = u0; u < u1; ++u) {
        const size_t p = row + u;
        size_t s = p;
        const float sl = r.lateral_px[p];
        if (sl > 0) {
          const int ix = col_node[u];
          const float fx = col_frac[u];
          const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
          const size_t n00 = size_t(iy) * nodes_x + ix, n01 = n00 + nodes_x;
          const float norm = 1.f / std::sqrt(w00 * w00 + w10 * w10 + w01 * w01 + w11 * w11);
          const float field_u = (w00 * node_u[n00] + w10 * node_u[n00 + 1] + w01 * node_u[n01] + w11 * node_u[n01 + 1]) * norm;
          const float field_v = (w00 * node_v[n00] + w10 * node_v[n00 + 1] + w01 * node_v[n01] + w11 * node_v[n01 + 1]) * norm;
          const int su = u + RoundToInt(sl * field_u);
          const int sv = v + RoundToInt(sl * field_v);
          if (su >= 0 && su < W && sv >= 0 && sv < H) s = size_t(sv) * W + su;
        }
        float d = r.disparity_px[s];
        if (d == 0.f) {
          out[u] = 0;
          continue;
        }
        // The pixel's own axial draw (the lateral offsets come from the node field).
        const float k = r.sigma_px[s];
        if (k != 0.f) d += k * NormalAt(noise_key, p);
        const int i = RoundToInt(d * inv_step);
        out[u] = i >= 0 && i < n_lut ? mm_of_disparity_[i] : MmOfDisparityIndex(i, rc_.fb, rc_.step);
      }
    }
  });
}

}  // namespace procamsim
