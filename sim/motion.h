// Keyframed motion with minimum-jerk profiles (Flash & Hogan): between two
// keyframes the position follows p0 + (p1 - p0) * (10 s^3 - 15 s^4 + 6 s^5),
// s = normalized time, so velocity and acceleration are zero at every keyframe.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace procamsim {

double MinJerk(double s);  // s clamped to [0, 1]

struct Keyframe {
  double t_s = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

class Timeline {
 public:
  explicit Timeline(std::vector<Keyframe> keyframes);  // sorted by time; at least one
  Eigen::Vector3d PositionAt(double t_s) const;
  double start_s() const { return keys_.front().t_s; }
  double end_s() const { return keys_.back().t_s; }
  // First time at or after `from` (searched at `step`) when `pred(position)` holds; < 0 if never.
  template <typename Pred>
  double FirstTime(Pred pred, double from, double step) const {
    for (double t = from; t <= end_s() + 1e-12; t += step)
      if (pred(PositionAt(t))) return t;
    return -1;
  }

 private:
  std::vector<Keyframe> keys_;
};

}  // namespace procamsim
