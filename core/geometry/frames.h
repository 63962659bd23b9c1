// Plain sensor frames: what a live rig would hand to the algorithms in core/.
#pragma once

#include <opencv2/core.hpp>

#include "core/geometry/camera.h"

namespace procamsim {

// Depth in millimetres (0 = invalid), planar z semantics.
struct DepthFrame {
  cv::Mat1w depth_mm;
  double timestamp_s = 0;
  CameraIntrinsics intrinsics;
};

}  // namespace procamsim
