#include "eval/metrics.h"

#include <cmath>
#include <cstdio>

namespace procamsim {

std::string ValueTag(double v, const std::string& unit) {
  char buf[48];
  if (!(std::abs(v) < 1e9)) {  // parsers bound the values named in metrics; never overflow a name
    std::snprintf(buf, sizeof buf, "%.3e", v);
    for (char* c = buf; *c; ++c)
      if (*c == '.') *c = 'p';
      else if (*c == '+' || *c == '-') *c = *c == '+' ? 'P' : 'm';
  } else if (std::abs(v - std::round(v)) < 1e-9) {
    std::snprintf(buf, sizeof buf, "%lld", std::llround(v));
  } else {
    std::snprintf(buf, sizeof buf, "%.2f", v);
    for (char* c = buf; *c; ++c)
      if (*c == '.') *c = 'p';
  }
  return buf + unit;
}

}  // namespace procamsim
