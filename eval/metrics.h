// Metric maps and the names they use.
#pragma once

#include <map>
#include <string>

namespace procamsim {

using Metrics = std::map<std::string, double>;

// "1m" for whole metres, else "0p70m"; likewise with other units ("2deg", "10mm", "2p5deg").
std::string ValueTag(double value, const std::string& unit);
inline std::string LengthTag(double metres) { return ValueTag(metres, "m"); }

}  // namespace procamsim
