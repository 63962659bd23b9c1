// Metric maps and the names they use.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace procamsim {

using Metrics = std::map<std::string, double>;

// "1m" for whole metres, else "0p70m"; likewise with other units ("2deg", "10mm", "2p5deg").
std::string ValueTag(double value, const std::string& unit);
inline std::string LengthTag(double metres) { return ValueTag(metres, "m"); }

// The sorted sample's value at quantile q (the smallest value with at least q of the sample at or
// below it); the sample must not be empty.
double Quantile(std::vector<double> x, double q);

}  // namespace procamsim
