#include "sim/motion.h"

#include <algorithm>
#include <stdexcept>

namespace procamsim {

double MinJerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 + s * (-15 + 6 * s));
}

Timeline::Timeline(std::vector<Keyframe> keys) : keys_(std::move(keys)) {
  if (keys_.empty()) throw std::invalid_argument("a timeline needs at least one keyframe");
  for (const auto& k : keys_)
    if (k.weights.size() != keys_.front().weights.size())
      throw std::invalid_argument("every keyframe of a timeline needs the same number of weights");
  std::stable_sort(keys_.begin(), keys_.end(),
                   [](const Keyframe& a, const Keyframe& b) { return a.t_s < b.t_s; });
}

void Timeline::Segment(double t, const Keyframe** a, const Keyframe** b, double* s) const {
  if (t <= keys_.front().t_s) {
    *a = *b = &keys_.front(), *s = 0;
    return;
  }
  if (t >= keys_.back().t_s) {
    *a = *b = &keys_.back(), *s = 0;
    return;
  }
  const auto it = std::upper_bound(keys_.begin(), keys_.end(), t,
                                   [](double x, const Keyframe& k) { return x < k.t_s; });
  *b = &*it;
  *a = &*(it - 1);
  const double span = (*b)->t_s - (*a)->t_s;
  *s = span > 0 ? MinJerk((t - (*a)->t_s) / span) : 1;
}

Eigen::Vector3d Timeline::PositionAt(double t) const {
  const Keyframe *a, *b;
  double s;
  Segment(t, &a, &b, &s);
  return a == b ? a->position : Eigen::Vector3d(a->position + (b->position - a->position) * s);
}

Eigen::Quaterniond Timeline::OrientationAt(double t) const {
  const Keyframe *a, *b;
  double s;
  Segment(t, &a, &b, &s);
  return a == b ? a->orientation.normalized()
                : a->orientation.normalized().slerp(s, b->orientation.normalized());
}

std::vector<double> Timeline::WeightsAt(double t) const {
  const Keyframe *a, *b;
  double s;
  Segment(t, &a, &b, &s);
  std::vector<double> w = a->weights;
  for (size_t i = 0; i < w.size(); ++i) w[i] += (b->weights[i] - a->weights[i]) * s;
  return w;
}

Rigid3 Timeline::PoseAt(double t) const {
  Rigid3 p = Rigid3::Identity();
  p.linear() = OrientationAt(t).toRotationMatrix();
  p.translation() = PositionAt(t);
  return p;
}

}  // namespace procamsim
