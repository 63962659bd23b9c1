// Deterministic random streams. Every stream is keyed by hashing
// (scenario seed, trial/frame index, stream name), so a value never depends on
// thread count, shard count or evaluation order. Hand-written because the
// standard distributions are implementation-defined (results would differ
// between standard libraries) and a counter-based generator lets each pixel
// draw its own numbers without shared state.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace procamsim {

// SplitMix64 finalizer: a bijective 64-bit mix.
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// FNV-1a of a name, then mixed.
uint64_t HashName(std::string_view name);

// Incremental 128-bit hash of strings and numbers (two 64-bit lanes of
// SplitMix64 over 8-byte words), as 32 hex digits: the key of content
// (the frame cache's entries, a sweep's plan). Not cryptographic.
class Hash128 {
 public:
  Hash128& Add(std::string_view bytes);  // its length first: "ab"+"c" != "a"+"bc"
  Hash128& Add(uint64_t v);
  std::string Hex() const;

 private:
  uint64_t a_ = 0x243f6a8885a308d3ULL, b_ = 0x13198a2e03707344ULL;
};

// Key of the stream `name` for `index` (trial, frame, ...) under `seed`.
uint64_t StreamKey(uint64_t seed, uint64_t index, std::string_view name);

// Counter-based draws: the n-th number of stream `key` (SplitMix64 with the
// key as its seed: one mix per draw).
inline uint64_t BitsAt(uint64_t key, uint64_t n) { return Mix64(key + n * 0x9e3779b97f4a7c15ULL); }
inline double UniformAt(uint64_t key, uint64_t n) {
  return double(BitsAt(key, n) >> 11) * 0x1.0p-53;
}

namespace detail {
constexpr int kNormalBinsLog2 = 14;
// Inverse-CDF knots, filled before main() runs (see random.cc).
extern float normal_knots[(1 << kNormalBinsLog2) + 1];
}  // namespace detail

// Standard normal draw from 64 random bits by a tabulated inverse CDF (16384
// bins, linear within a bin, tails cut at 3.99 sigma, rescaled so that the
// variance is exactly 1). Fast enough for several draws per pixel per frame.
inline float NormalFromBits(uint64_t bits) {
  const uint32_t bin = uint32_t(bits >> (64 - detail::kNormalBinsLog2));
  const float f = float((bits >> 16) & 0xffffff) * 0x1.0p-24f;
  const float* q = detail::normal_knots;
  return q[bin] + (q[bin + 1] - q[bin]) * f;
}
inline float NormalAt(uint64_t key, uint64_t n) { return NormalFromBits(BitsAt(key, n)); }

// Three standard normals from one 64-bit draw, 21 bits each (14 bits of bin,
// 7 of position inside it): for per-pixel noise, where a draw costs more than
// the rest of the sensor model.
inline void ThreeNormalsFromBits(uint64_t bits, float* a, float* b, float* c) {
  const float* q = detail::normal_knots;
  auto one = [q](uint32_t v21) {
    const uint32_t bin = v21 >> 7;
    const float f = float(v21 & 127) * (1.f / 128) + (1.f / 256);
    return q[bin] + (q[bin + 1] - q[bin]) * f;
  };
  *a = one(uint32_t(bits >> 43));
  *b = one(uint32_t(bits >> 22) & 0x1fffff);
  *c = one(uint32_t(bits >> 1) & 0x1fffff);
}

// Inverse of the standard normal CDF, accurate to ~1e-15 (Acklam + Newton).
double InverseNormalCdf(double p);

// Sequential generator for code that is not per pixel.
class Rng {
 public:
  explicit Rng(uint64_t key) : key_(key) {}
  uint64_t Bits() { return BitsAt(key_, n_++); }
  double Uniform() { return double(Bits() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Exact Gaussian via the inverse CDF.
  double Normal() {
    double u;
    do u = Uniform();
    while (u <= 0.0);
    return InverseNormalCdf(u);
  }
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }

 private:
  uint64_t key_;
  uint64_t n_ = 0;
};

}  // namespace procamsim
