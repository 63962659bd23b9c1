#include "eval/metrics.h"

#include <cmath>
#include <cstdio>

namespace procamsim {

std::string ValueTag(double v, const std::string& unit) {
  char buf[32];
  if (std::abs(v - std::round(v)) < 1e-9) {
    std::snprintf(buf, sizeof buf, "%d", int(std::lround(v)));
  } else {
    std::snprintf(buf, sizeof buf, "%.2f", v);
    for (char* c = buf; *c; ++c)
      if (*c == '.') *c = 'p';
  }
  return buf + unit;
}

}  // namespace procamsim
