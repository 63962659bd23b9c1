// A reprojection RMS corrected for the degrees of freedom its fit used.
#pragma once

#include <cmath>

namespace procamsim {

// A per-point reprojection RMS (OpenCV's: sqrt(sum |e|^2 / n)) corrected for
// the degrees of freedom the fit used: sqrt(sum |e|^2 / (n - parameters / 2)),
// the estimate of the measurement noise that does not shrink with the
// number of fitted parameters. NaN when parameters >= 2 n.
inline double DofCorrectedRms(double rms_px, int points, int parameters) {
  const double dof = points - parameters / 2.0;
  return dof > 0 ? rms_px * std::sqrt(points / dof) : NAN;
}

}  // namespace procamsim
