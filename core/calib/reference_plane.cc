#include "core/calib/reference_plane.h"

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "core/util/random.h"
#include "core/util/options.h"

namespace procamsim {

std::string ReferencePlaneOptions::Validate() const {
  if (iterations < 1) return "iterations must be >= 1";
  if (!(inlier_threshold_mm > 0)) return "inlier_threshold_mm must be positive";
  if (pixel_stride < 1) return "pixel_stride must be >= 1";
  return "";
}

Eigen::Vector3d BackProject(const CameraIntrinsics& k, double u, double v, double depth_m) {
  return k.Unproject({u, v}) * depth_m;
}

namespace {
Plane Oriented(Eigen::Vector3d n, double d) {
  // Camera at the origin is above the plane: height of the origin = d - 0 > 0.
  if (d < 0) n = -n, d = -d;
  return {n, d};
}
}  // namespace

std::optional<Plane> FitReferencePlane(const DepthFrame& f, const ReferencePlaneOptions& o,
                                       int* inliers_out) {
  RequireValid(o, "ReferencePlaneOptions");
  std::vector<Eigen::Vector3d> pts;
  for (int v = 0; v < f.depth_mm.rows; v += o.pixel_stride)
    for (int u = 0; u < f.depth_mm.cols; u += o.pixel_stride)
      if (const uint16_t mm = f.depth_mm(v, u))
        pts.push_back(BackProject(f.intrinsics, u, v, mm * 1e-3));
  if (pts.size() < 3) return std::nullopt;
  const double thr = o.inlier_threshold_mm * 1e-3;
  Rng rng(StreamKey(o.seed, 0, "reference_plane_ransac"));
  Plane best;
  int best_count = -1;
  for (int it = 0; it < o.iterations; ++it) {
    const auto& a = pts[rng.Bits() % pts.size()];
    const auto& b = pts[rng.Bits() % pts.size()];
    const auto& c = pts[rng.Bits() % pts.size()];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    const Plane p = Oriented(n, n.dot(a));
    int count = 0;
    for (const auto& x : pts) count += std::abs(p.HeightM(x)) < thr;
    if (count > best_count) best_count = count, best = p;
  }
  if (best_count < 3) return std::nullopt;
  // Least-squares refit on the inliers (smallest singular vector of the centred points).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<const Eigen::Vector3d*> in;
  for (const auto& x : pts)
    if (std::abs(best.HeightM(x)) < thr) in.push_back(&x), mean += x;
  mean /= double(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto* x : in) cov += (*x - mean) * (*x - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d n = es.eigenvectors().col(0);
  if (inliers_out) *inliers_out = int(in.size());
  return Oriented(n, n.dot(mean));
}

cv::Mat1f NormalDotRays(const CameraIntrinsics& k, const Plane& plane) {
  cv::Mat1f t(k.height, k.width);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
      t(v, u) = float(plane.normal.dot(k.Unproject({double(u), double(v)})));
  return t;
}

namespace {
template <typename T>
cv::Mat1f Heights(const cv::Mat_<T>& depth_mm, const cv::Mat1f& ndr, const Plane& plane) {
  CV_Assert(depth_mm.size() == ndr.size());
  cv::Mat1f h(depth_mm.size());
  const float d_mm = float(1000 * plane.d);
  for (int v = 0; v < h.rows; ++v) {
    const T* z = depth_mm.template ptr<T>(v);
    const float* nr = ndr.ptr<float>(v);
    float* out = h.ptr<float>(v);
    for (int u = 0; u < h.cols; ++u) out[u] = z[u] > 0 ? d_mm - float(z[u]) * nr[u] : 0.f;
  }
  return h;
}
}  // namespace

cv::Mat1f HeightMapMm(const cv::Mat1f& depth_mm, const CameraIntrinsics& k, const Plane& plane) {
  return Heights(depth_mm, NormalDotRays(k, plane), plane);
}

cv::Mat1f HeightMapMm(const DepthFrame& f, const cv::Mat1f& ndr, const Plane& plane) {
  return Heights(f.depth_mm, ndr, plane);
}

cv::Mat1f HeightMapMm(const cv::Mat1w& depth_mm, const cv::Mat1f& ndr, const Plane& plane) {
  return Heights(depth_mm, ndr, plane);
}

cv::Mat1f HeightMapMm(const DepthFrame& f, const Plane& plane) {
  return Heights(f.depth_mm, NormalDotRays(f.intrinsics, plane), plane);
}

cv::Mat1f AverageDepthMm(const std::vector<DepthFrame>& frames) {
  CV_Assert(!frames.empty());
  const cv::Size size = frames[0].depth_mm.size();
  cv::Mat1f sum(size, 0.f), count(size, 0.f);
  for (const auto& f : frames)
    for (int v = 0; v < size.height; ++v)
      for (int u = 0; u < size.width; ++u)
        if (const uint16_t mm = f.depth_mm(v, u)) sum(v, u) += mm, count(v, u) += 1;
  cv::Mat1f mean(size, 0.f);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u)
      if (count(v, u) > 0) mean(v, u) = sum(v, u) / count(v, u);
  return mean;
}

cv::Mat1f PlaneDepthMm(const CameraIntrinsics& k, const Plane& plane) {
  cv::Mat1f z(k.height, k.width, 0.f);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d ray = k.Unproject({double(u), double(v)});  // z = 1
      const double denom = plane.normal.dot(ray);
      if (std::abs(denom) > 1e-9) z(v, u) = float(1e3 * plane.d / denom);
    }
  return z;
}

}  // namespace procamsim
