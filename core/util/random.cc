#include "core/util/random.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

namespace procamsim {

uint64_t HashName(std::string_view name) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : name) h = (h ^ c) * 0x100000001b3ULL;
  return Mix64(h);
}

Hash128& Hash128::Add(uint64_t v) {
  a_ = Mix64(a_ ^ v);
  b_ = Mix64(b_ + v * 0x9e3779b97f4a7c15ULL + 0x632be59bd9b4e019ULL);
  return *this;
}

Hash128& Hash128::Add(std::string_view bytes) {
  Add(uint64_t(bytes.size()));
  size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    Add(w);
  }
  uint64_t tail = 0;
  std::memcpy(&tail, bytes.data() + i, bytes.size() - i);
  return Add(tail);
}

std::string Hash128::Hex() const {
  char b[40];
  std::snprintf(b, sizeof b, "%016llx%016llx", static_cast<unsigned long long>(a_),
                static_cast<unsigned long long>(b_));
  return b;
}

uint64_t StreamKey(uint64_t seed, uint64_t index, std::string_view name) {
  return Mix64(Mix64(seed ^ 0x5bd1e995ULL) ^ Mix64(index + 0x27d4eb2fULL) ^ HashName(name));
}

double InverseNormalCdf(double p) {
  // Acklam's rational approximation (rel. error 1.15e-9) ...
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double plow = 0.02425;
  double x;
  if (p < plow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - plow) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // ... polished by one Halley step on the exact CDF.
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

namespace detail {

float normal_knots[(1 << kNormalBinsLog2) + 1];

namespace {
// Fills normal_knots during static initialization of this library.
const bool kNormalKnotsReady = [] {
  constexpr int kBins = 1 << kNormalBinsLog2;
  std::vector<double> t(kBins + 1);
  for (int i = 0; i <= kBins; ++i) {
    // Knots at the bin edges, except the outermost, which sit half a bin in.
    const double p = i == 0 ? 0.5 / kBins : i == kBins ? 1 - 0.5 / kBins : double(i) / kBins;
    t[i] = InverseNormalCdf(p);
  }
  // Variance of the piecewise-linear distribution (each bin equally likely).
  double var = 0;
  for (int i = 0; i < kBins; ++i) var += (t[i] * t[i] + t[i] * t[i + 1] + t[i + 1] * t[i + 1]) / 3;
  var /= kBins;
  const double s = 1 / std::sqrt(var);
  for (int i = 0; i <= kBins; ++i) normal_knots[i] = float(t[i] * s);
  return true;
}();
}  // namespace

}  // namespace detail

}  // namespace procamsim
