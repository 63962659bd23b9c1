#include "sim/depth_models.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "core/util/random.h"
#include "sim/speckle_model.h"

namespace procamsim {

void CopyTruth(const HitBuffer& hits, DepthCapture* cap) {
  const size_t n = size_t(hits.width) * hits.height;
  std::memcpy(cap->gt_planar_z_m.ptr<float>(), hits.planar_z_m.data(), n * sizeof(float));
  std::memcpy(cap->gt_ids.ptr<uint16_t>(), hits.object_id.data(), n * sizeof(uint16_t));
}

void CopyTruthPixel(const HitBuffer& hits, size_t p, DepthCapture* cap) {
  cap->gt_planar_z_m.ptr<float>()[p] = hits.planar_z_m[p];
  cap->gt_ids.ptr<uint16_t>()[p] = hits.object_id[p];
}

namespace {

constexpr int kSynthRows = 8;  // rows per parallel block of a frame

// Row v of a W-wide depth image: zero outside the region's columns [u0, u1),
// and everywhere if the row is outside the region (then false).
bool ZeroOutsideRoi(uint16_t* out, int W, int v, const PixelRect& roi, int* u0, int* u1) {
  *u0 = std::clamp(roi.x0, 0, W), *u1 = std::clamp(roi.x1, *u0, W);
  const bool row_in = v >= roi.y0 && v < roi.y1;
  std::fill(out, out + (row_in ? *u0 : W), uint16_t(0));
  if (!row_in) return false;
  std::fill(out + *u1, out + W, uint16_t(0));
  return true;
}

// acos to ~7e-5 rad (Abramowitz & Stegun 4.4.45) for the noise sigmas, where
// that is far below what the published models resolve.
inline float FastAcos(float x) {
  const float ax = std::min(1.f, std::abs(x));
  const float r =
      std::sqrt(1.f - ax) * (1.5707288f + ax * (-0.2121144f + ax * (0.0742610f - 0.0187293f * ax)));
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

// A smooth unit-variance random field: independent normals at nodes B pixels
// apart, drawn by counter from `key`, interpolated bilinearly and
// renormalized (B = 1: independent per pixel).
class NodeField {
 public:
  NodeField(int W, int H, int B, uint64_t key) : B_(B), nx_(W / B + 2) {
    const int ny = H / B + 2;
    nodes_.resize(size_t(nx_) * ny);
    for (size_t i = 0; i < nodes_.size(); ++i) nodes_[i] = NormalAt(key, i);
    const float inv_b = 1.f / float(B);
    col_.resize(W), colf_.resize(W), row_.resize(H), rowf_.resize(H);
    for (int u = 0; u < W; ++u) col_[u] = int(u * inv_b), colf_[u] = u * inv_b - col_[u];
    for (int v = 0; v < H; ++v) row_[v] = int(v * inv_b), rowf_[v] = v * inv_b - row_[v];
  }
  float At(int u, int v) const {
    if (B_ == 1) return nodes_[size_t(v) * nx_ + u];
    const float fx = colf_[u], fy = rowf_[v];
    const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
    const size_t n00 = size_t(row_[v]) * nx_ + col_[u], n01 = n00 + nx_;
    return (w00 * nodes_[n00] + w10 * nodes_[n00 + 1] + w01 * nodes_[n01] + w11 * nodes_[n01 + 1]) /
           std::sqrt(w00 * w00 + w10 * w10 + w01 * w01 + w11 * w11);
  }

 private:
  int B_, nx_;
  std::vector<float> nodes_, colf_, rowf_;
  std::vector<int> col_, row_;
};

const char* AxialName(AxialNoise a) {
  switch (a) {
    case AxialNoise::kNone:
      return "none";
    case AxialNoise::kNguyen2012:
      return "nguyen2012";
    case AxialNoise::kKhoshelham2012:
      return "khoshelham2012";
  }
  return "none";
}

// `ideal`: the planar depth of the first hit, rounded to 1 mm; no noise, no
// shadow, no range limits.
class IdealModel final : public DepthModel {
 public:
  std::string_view name() const override { return "ideal"; }
  bool UsesEmitter() const override { return false; }
  double AxialSigmaM(double, double) const override { return 0; }
  double DepthStepM(double) const override { return 1e-3; }
  void ComputeReturns(const HitBuffer&, const std::vector<float>&, DepthReturns*,
                      ThreadPool&) const override {}
  void ComputeReturns(const HitBuffer&, const std::vector<float>&, const std::vector<uint32_t>&,
                      DepthReturns*) const override {}
  void Synthesize(const HitBuffer& hits, const DepthReturns&, uint64_t, ThreadPool& pool,
                  const PixelRect& roi, DepthCapture* cap) const override {
    const int W = hits.width, H = hits.height;
    pool.ParallelFor((H + kSynthRows - 1) / kSynthRows, [&](int block) {
      for (int v = block * kSynthRows; v < std::min(H, (block + 1) * kSynthRows); ++v) {
        const size_t row = size_t(v) * W;
        uint16_t* out = cap->frame.depth_mm.ptr<uint16_t>(v);
        int u0, u1;
        if (!ZeroOutsideRoi(out, W, v, roi, &u0, &u1)) continue;
        for (int u = u0; u < u1; ++u) {
          const float mm = hits.planar_z_m[row + u] * 1000.f + 0.5f;
          out[u] = hits.object_id[row + u] && mm < 65535.5f ? uint16_t(mm) : 0;
        }
      }
    });
  }
  SidecarFields Sidecar() const override {
    return {{"noise", std::string("none")}, {"lateral_noise", std::string("none")}};
  }
};

// `kinect_v1`: see the header of sim/depth_sensor.h for the model, step by step.
class KinectV1Model final : public DepthModel {
 public:
  explicit KinectV1Model(const DepthSensorOptions& o) : o_(o) {
    using N = NguyenConstants;
    rc_.fb = float(o.intrinsics.fx * o.baseline_m());
    rc_.step = float(o.disparity_step_px);
    rc_.zmin = float(o.min_range_m), rc_.zmax = float(o.max_range_m);
    rc_.cos_max = float(std::cos(o.max_incidence_deg * M_PI / 180.0));
    rc_.min_ir = float(o.min_ir_return);
    rc_.lateral = o.lateral_noise == LateralNoise::kNguyen2012;
    rc_.noisy = o.axial_noise != AxialNoise::kNone;
    rc_.nguyen = o.axial_noise == AxialNoise::kNguyen2012;
    // Axial sigma = a0 + a1 (z - z0)^2 (+ Nguyen's angle term beyond 60 deg).
    rc_.a0 = rc_.nguyen ? float(N::a0) : 0.f,
    rc_.a1 = rc_.nguyen ? float(N::a1) : float(kKhoshelhamK);
    rc_.z0 = rc_.nguyen ? float(N::z0) : 0.f;
    // Depth quantization step at z is z^2 * step / fb; its variance is step_z^2 / 12.
    rc_.q2 = rc_.step * rc_.step / (rc_.fb * rc_.fb * 12.f);
    // Output millimetres for every quantized disparity index a return nearer
    // than 5 cm cannot exceed (the rest are computed directly).
    const int n = int(std::min(1e6, rc_.fb / 0.05 / rc_.step)) + 2;
    mm_of_disparity_.resize(n);
    for (int i = 0; i < n; ++i) mm_of_disparity_[i] = MmOfDisparityIndex(i, rc_.fb, rc_.step);
    if (o.noise_field == NoiseField::kMatcher)
      static_field_ = std::make_unique<NodeField>(o.intrinsics.width, o.intrinsics.height,
                                                  o.axial_correlation_px, 0x737461746963ULL);
  }

  std::string_view name() const override { return "kinect_v1"; }
  bool UsesEmitter() const override { return true; }
  double AxialSigmaM(double z, double theta) const override {
    switch (o_.axial_noise) {
      case AxialNoise::kNone:
        return 0;
      case AxialNoise::kNguyen2012:
        return NguyenAxialSigmaM(z, theta);
      case AxialNoise::kKhoshelham2012:
        return KhoshelhamAxialSigmaM(z);
    }
    return 0;
  }
  double DepthStepM(double z) const override {
    return z * z / (o_.intrinsics.fx * o_.baseline_m()) * o_.disparity_step_px;
  }

  void ComputeReturns(const HitBuffer& hits, const std::vector<float>& ir, DepthReturns* out,
                      ThreadPool& pool) const override {
    const int W = hits.width, H = hits.height;
    constexpr int kRows = 16;
    pool.ParallelFor((H + kRows - 1) / kRows, [&](int block) {
      const size_t a = size_t(block) * kRows * W,
                   b = std::min(size_t(H), size_t(block + 1) * kRows) * W;
      for (size_t p = a; p < b; ++p) ReturnAt(hits, ir, p, out);
    });
  }
  void ComputeReturns(const HitBuffer& hits, const std::vector<float>& ir,
                      const std::vector<uint32_t>& pixels, DepthReturns* out) const override {
    for (uint32_t p : pixels) ReturnAt(hits, ir, p, out);
  }

  void Synthesize(const HitBuffer& hits, const DepthReturns& r, uint64_t noise_key,
                  ThreadPool& pool, const PixelRect& roi, DepthCapture* cap) const override;

  SidecarFields Sidecar() const override {
    SidecarFields f = Fields();
    if (o_.noise_field == NoiseField::kMatcher) {
      f.push_back({"axial_correlation_px", o_.axial_correlation_px});
      f.push_back({"temporal_persistence", o_.temporal_persistence});
      f.push_back({"window_px", o_.window_px});
      f.push_back({"window_mix_px", o_.window_mix_px});
      f.push_back({"thin_valid_floor", o_.thin_valid_floor});
    }
    return f;
  }

 private:
  SidecarFields Fields() const {
    return {{"noise", std::string(AxialName(o_.axial_noise))},
            {"lateral_noise",
             std::string(o_.lateral_noise == LateralNoise::kNone ? "none" : "nguyen2012")},
            {"emitter_in_camera_m", o_.emitter_in_camera_m},
            {"min_range_m", o_.min_range_m},
            {"max_range_m", o_.max_range_m},
            {"max_incidence_deg", o_.max_incidence_deg},
            {"disparity_step_px", o_.disparity_step_px},
            {"min_ir_return", o_.min_ir_return},
            {"lateral_correlation_px", o_.lateral_correlation_px},
            {"noise_field", std::string(o_.noise_field == NoiseField::kWhite ? "white" : "matcher")}};
  }

  // The clean return at pixel p: validity, disparity and its injected noise
  // sigma at the hit there, and the sigma of the pixel's own lateral offset.
  inline void ReturnAt(const HitBuffer& hits, const std::vector<float>& ir, size_t p,
                       DepthReturns* r) const {
    const ReturnConstants& k = rc_;
    const float c = hits.cos_incidence[p];
    if (k.lateral && hits.object_id[p]) {
      const float theta = FastAcos(c);
      r->lateral_px[p] = float(NguyenConstants::l0) + float(NguyenConstants::l1) * theta /
                                                          std::max(1e-3f, float(M_PI / 2) - theta);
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

  DepthSensorOptions o_;
  // Per-pixel constants of the return model, derived once from the options.
  struct ReturnConstants {
    float fb = 0, step = 0, zmin = 0, zmax = 0, cos_max = 0, min_ir = 0, a0 = 0, a1 = 0, z0 = 0,
          q2 = 0;
    bool lateral = false, noisy = false, nguyen = false;
  } rc_;
  std::vector<uint16_t> mm_of_disparity_;  // output millimetres by quantized disparity index
  // noise_field matcher: the frozen share of the axial field (one per device,
  // like the speckle pattern it stands for) and the frozen thin-structure draws.
  std::unique_ptr<NodeField> static_field_;
  static constexpr uint64_t kThinKey = 0x7468696e737570ULL;
};

void KinectV1Model::Synthesize(const HitBuffer& hits, const DepthReturns& r, uint64_t noise_key,
                               ThreadPool& pool, const PixelRect& roi,
                               DepthCapture* out_capture) const {
  const int W = o_.intrinsics.width, H = o_.intrinsics.height;
  DepthCapture& cap = *out_capture;
  const bool lateral = o_.lateral_noise == LateralNoise::kNguyen2012;
  const float inv_step = 1.f / rc_.step;
  const int n_lut = int(mm_of_disparity_.size());

  // The lateral offset field's nodes: two unit normals each, drawn by counter;
  // pixel (u, v) interpolates the nodes around (u / B, v / B).
  const int B = o_.lateral_correlation_px;
  const int nodes_x = W / B + 2, nodes_y = H / B + 2;
  std::vector<float> node_u, node_v;
  std::vector<int> col_node(W), row_node(H);
  std::vector<float> col_frac(W), row_frac(H);
  if (lateral) {
    node_u.resize(size_t(nodes_x) * nodes_y), node_v.resize(node_u.size());
    const float inv_b = 1.f / float(B);
    for (int u = 0; u < W; ++u) col_node[u] = int(u * inv_b), col_frac[u] = u * inv_b - col_node[u];
    for (int v = 0; v < H; ++v) row_node[v] = int(v * inv_b), row_frac[v] = v * inv_b - row_node[v];
    // Only the nodes the region's pixels interpolate (each node's draw is
    // its own, by index, so the others' are not needed).
    const int u0 = std::clamp(roi.x0, 0, W), u1 = std::clamp(roi.x1, u0, W);
    const int v0 = std::clamp(roi.y0, 0, H), v1 = std::clamp(roi.y1, v0, H);
    if (u0 < u1 && v0 < v1)
      for (int iy = row_node[v0]; iy <= row_node[v1 - 1] + 1; ++iy)
        for (int ix = col_node[u0]; ix <= col_node[u1 - 1] + 1; ++ix) {
          const size_t i = size_t(iy) * nodes_x + ix;
          float unused;
          ThreeNormalsFromBits(BitsAt(noise_key ^ 0x6c617465726c6eULL, i), &node_u[i],
                               &node_v[i], &unused);
        }
  }

  // noise_field matcher: the clean disparity's window statistics (valid
  // pixels only) over the region a pixel's lateral offset can reach, and this
  // frame's share of the axial field.
  const bool matcher = o_.noise_field == NoiseField::kMatcher;
  cv::Mat1f win_sum, win_cnt, win_max, win_min;
  cv::Rect stats_rect;
  std::unique_ptr<NodeField> frame_field;
  const float persist = float(std::sqrt(o_.temporal_persistence)),
              fresh = float(std::sqrt(1 - o_.temporal_persistence));
  if (matcher) {
    const PixelRect g = roi.Grown(DepthSensor::kRoiCastMargin + o_.window_px);
    const int x0 = std::clamp(g.x0, 0, W), y0 = std::clamp(g.y0, 0, H);
    stats_rect = cv::Rect(x0, y0, std::clamp(g.x1, x0, W) - x0, std::clamp(g.y1, y0, H) - y0);
    const cv::Mat1f all(H, W, const_cast<float*>(r.disparity_px.data()));
    const cv::Mat1f d = all(stats_rect);
    const cv::Mat1f valid = cv::Mat1f(d > 0) / 255.f;
    const cv::Size k(o_.window_px, o_.window_px);
    cv::boxFilter(d, win_sum, CV_32F, k, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    cv::boxFilter(valid, win_cnt, CV_32F, k, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, k);
    cv::dilate(d, win_max, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, 0);
    cv::Mat1f d_or_big = d.clone();
    d_or_big.setTo(1e9f, d <= 0);
    cv::erode(d_or_big, win_min, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, 1e9);
    frame_field = std::make_unique<NodeField>(W, H, o_.axial_correlation_px,
                                              noise_key ^ 0x617869616c66ULL);
  }
  const float mix = float(o_.window_mix_px), floor = float(o_.thin_valid_floor);

  pool.ParallelFor((H + kSynthRows - 1) / kSynthRows, [&](int block) {
    for (int v = block * kSynthRows; v < std::min(H, (block + 1) * kSynthRows); ++v) {
      const size_t row = size_t(v) * W;
      uint16_t* out = cap.frame.depth_mm.ptr<uint16_t>(v);
      const int iy = row_node[v];
      const float fy = row_frac[v];
      int u0, u1;
      if (!ZeroOutsideRoi(out, W, v, roi, &u0, &u1)) continue;
      for (int u = u0; u < u1; ++u) {
        const size_t p = row + u;
        size_t s = p;
        const float sl = r.lateral_px[p];
        if (sl > 0) {
          const int ix = col_node[u];
          const float fx = col_frac[u];
          const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy,
                      w11 = fx * fy;
          const size_t n00 = size_t(iy) * nodes_x + ix, n01 = n00 + nodes_x;
          const float norm = 1.f / std::sqrt(w00 * w00 + w10 * w10 + w01 * w01 + w11 * w11);
          const float field_u = (w00 * node_u[n00] + w10 * node_u[n00 + 1] + w01 * node_u[n01] +
                                 w11 * node_u[n01 + 1]) *
                                norm;
          const float field_v = (w00 * node_v[n00] + w10 * node_v[n00 + 1] + w01 * node_v[n01] +
                                 w11 * node_v[n01 + 1]) *
                                norm;
          const int su = u + RoundToInt(sl * field_u);
          const int sv = v + RoundToInt(sl * field_v);
          if (su >= 0 && su < W && sv >= 0 && sv < H) s = size_t(sv) * W + su;
        }
        float d = r.disparity_px[s];
        if (d == 0.f) {
          out[u] = 0;
          continue;
        }
        const float k = r.sigma_px[s];
        if (matcher) {
          // The window effects at the source pixel, then the correlated, partly frozen field.
          const int sx = int(s % size_t(W)) - stats_rect.x, sy = int(s / size_t(W)) - stats_rect.y;
          if (sx >= 0 && sy >= 0 && sx < stats_rect.width && sy < stats_rect.height) {
            const float mean = win_sum(sy, sx) / win_cnt(sy, sx);
            const float spread = win_max(sy, sx) - win_min(sy, sx);
            if (spread <= mix) {
              d = mean;
            } else {
              const float own = 1.f - std::abs(d - mean) / spread;
              if (float(UniformAt(kThinKey, s)) >= floor + (1.f - floor) * own) {
                out[u] = 0;
                continue;
              }
            }
          }
          if (k != 0.f) d += k * (persist * static_field_->At(u, v) + fresh * frame_field->At(u, v));
        } else if (k != 0.f) {
          // The pixel's own axial draw (the lateral offsets come from the node field).
          d += k * NormalAt(noise_key, p);
        }
        const int i = RoundToInt(d * inv_step);
        out[u] =
            i >= 0 && i < n_lut ? mm_of_disparity_[i] : MmOfDisparityIndex(i, rc_.fb, rc_.step);
      }
    }
  });
}

template <class M>
std::unique_ptr<DepthModel> Make(const DepthSensorOptions& o) {
  if constexpr (std::is_constructible_v<M, const DepthSensorOptions&>)
    return std::make_unique<M>(o);
  else
    return std::make_unique<M>();
}

}  // namespace

const std::vector<DepthModelInfo>& DepthModels() {
  static const std::vector<DepthModelInfo> models = {
      {"kinect_v1",
       "structured-light Kinect v1: emitter shadow, range and incidence limits, published axial "
       "and lateral noise, 1/8 px disparity steps",
       Make<KinectV1Model>},
      {"kinect_v1_speckle",
       "structured-light Kinect v1 simulated as it works: a projected dot pattern, the IR image "
       "ray traced, block matching against a reference image (slower; see sim/speckle_model.h)",
       Make<SpeckleModel>},
      {"ideal",
       "exact planar depth of the first hit in whole millimetres (no noise, no shadow, no range "
       "limits)",
       Make<IdealModel>},
  };
  return models;
}

const DepthModelInfo* FindDepthModel(std::string_view name) {
  for (const DepthModelInfo& m : DepthModels())
    if (name == m.name) return &m;
  return nullptr;
}

}  // namespace procamsim
