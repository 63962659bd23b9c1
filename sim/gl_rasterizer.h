// An independent cross-check of the ray tracer: the same scene rasterized by
// OpenGL (OSMesa, llvmpipe) into a depth buffer, converted back to planar z.
// Pinhole only (no distortion): rasterizers cannot bend straight edges.
#pragma once

#include <opencv2/core.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/pose.h"
#include "sim/scene.h"

namespace procamsim {

// Planar z in metres per pixel, 0 where nothing was drawn. Spheres are
// tessellated with `sphere_segments` around (chord error r*(1-cos(pi/n))).
cv::Mat1f RasterizePlanarDepth(const Scene& scene, const CameraIntrinsics& intrinsics,
                               const Rigid3& world_from_camera, double near_m = 0.05,
                               double far_m = 20.0, int sphere_segments = 512);

}  // namespace procamsim
