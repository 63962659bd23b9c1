#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace procamsim {

std::string ValueTag(double v, const std::string& unit) {
  char buf[48];
  if (!(std::abs(v) < 1e9)) {  // parsers bound the values named in metrics; never overflow a name
    std::snprintf(buf, sizeof buf, "%.3e", v);
  } else if (std::abs(v - std::round(v)) < 1e-9) {
    std::snprintf(buf, sizeof buf, "%lld", std::llround(v));
  } else {
    // Two decimals, or as many more (up to 6) as the value needs: 0.7 -> 0p70, 1.004 -> 1p004.
    int d = 2;
    while (d < 6 && std::abs(std::round(v * std::pow(10, d)) / std::pow(10, d) - v) > 1e-9) ++d;
    std::snprintf(buf, sizeof buf, "%.*f", d, v);
  }
  for (char* c = buf; *c; ++c)
    if (*c == '.')
      *c = 'p';
    else if (*c == '+')
      *c = 'P';
    else if (*c == '-')
      *c = 'm';
  return buf + unit;
}

double Quantile(std::vector<double> x, double q) {
  std::sort(x.begin(), x.end());
  return x[std::min(x.size() - 1, size_t(std::max(1.0, std::ceil(q * x.size()))) - 1)];
}

}  // namespace procamsim
