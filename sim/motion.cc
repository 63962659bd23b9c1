#include "sim/motion.h"

#include <algorithm>
#include <cassert>

namespace procamsim {

double MinJerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 + s * (-15 + 6 * s));
}

Timeline::Timeline(std::vector<Keyframe> keys) : keys_(std::move(keys)) {
  assert(!keys_.empty());
  std::stable_sort(keys_.begin(), keys_.end(), [](const Keyframe& a, const Keyframe& b) { return a.t_s < b.t_s; });
}

Eigen::Vector3d Timeline::PositionAt(double t) const {
  if (t <= keys_.front().t_s) return keys_.front().position;
  if (t >= keys_.back().t_s) return keys_.back().position;
  const auto it = std::upper_bound(keys_.begin(), keys_.end(), t, [](double x, const Keyframe& k) { return x < k.t_s; });
  const Keyframe& b = *it;
  const Keyframe& a = *(it - 1);
  const double span = b.t_s - a.t_s;
  return span > 0 ? Eigen::Vector3d(a.position + (b.position - a.position) * MinJerk((t - a.t_s) / span)) : b.position;
}

}  // namespace procamsim
