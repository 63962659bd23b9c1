// Keyframed motion with minimum-jerk profiles (Flash & Hogan): between two
// keyframes the position follows p0 + (p1 - p0) * (10 s^3 - 15 s^4 + 6 s^5),
// s = normalized time, so velocity and acceleration are zero at every keyframe.
// Orientations follow the same profile along the shortest rotation (slerp),
// and per-key weights (e.g. hand pose blend weights, indexed by HandPose)
// blend component-wise with it.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry/pose.h"

namespace procamsim {

double MinJerk(double s);  // s clamped to [0, 1]

struct Keyframe {
  Keyframe() = default;
  Keyframe(double t, const Eigen::Vector3d& p) : t_s(t), position(p) {}
  double t_s = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::vector<double> weights;  // all keys of a timeline carry the same count (or none)
};

class Timeline {
 public:
  // Sorted by time; at least one; throws std::invalid_argument if the keys' weight counts differ.
  explicit Timeline(std::vector<Keyframe> keyframes);
  Eigen::Vector3d PositionAt(double t_s) const;
  Eigen::Quaterniond OrientationAt(double t_s) const;
  std::vector<double> WeightsAt(double t_s) const;
  Rigid3 PoseAt(double t_s) const;  // orientation and position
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
  // The keys around t and the min-jerk fraction between them (s = 0 at or before the first key).
  void Segment(double t, const Keyframe** a, const Keyframe** b, double* s) const;
  std::vector<Keyframe> keys_;
};

}  // namespace procamsim
