#include "core/calib/dlt.h"

#include "core/calib/dof_rms.h"

#include "core/util/matrix_io.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <ceres/ceres.h>
#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include "core/util/options.h"

namespace procamsim {

std::string DltOptions::Validate() const {
  if (!(huber_px > 0)) return "huber_px must be positive";
  if (!(coplanar_ratio > 0 && coplanar_ratio < 1)) return "coplanar_ratio must be in (0, 1)";
  if (!(rank_threshold > 0 && rank_threshold < 1)) return "rank_threshold must be in (0, 1)";
  return "";
}

Eigen::Vector2d Dlt11::Apply(const Eigen::Vector3d& x) const {
  const Eigen::Vector3d q = P * x.homogeneous();
  return q.head<2>() / q.z();
}

namespace {

// Hartley: centroid to the origin, mean distance sqrt(dim).
template <int D>
Eigen::Matrix<double, D + 1, D + 1> Normalizer(const std::vector<Eigen::Matrix<double, D, 1>>& pts,
                                               bool enabled) {
  Eigen::Matrix<double, D + 1, D + 1> T = Eigen::Matrix<double, D + 1, D + 1>::Identity();
  if (!enabled) return T;
  Eigen::Matrix<double, D, 1> c = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& p : pts) c += p;
  c /= double(pts.size());
  double mean = 0;
  for (const auto& p : pts) mean += (p - c).norm();
  mean /= double(pts.size());
  const double s = mean > 0 ? std::sqrt(double(D)) / mean : 1.0;
  T.template topLeftCorner<D, D>() *= s;
  T.template topRightCorner<D, 1>() = -s * c;
  return T;
}

struct ReprojectionError {
  Eigen::Vector3d x;
  Eigen::Vector2d q;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const T u = p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3];
    const T v = p[4] * x[0] + p[5] * x[1] + p[6] * x[2] + p[7];
    const T w = p[8] * x[0] + p[9] * x[1] + p[10] * x[2] + p[11];
    r[0] = u / w - q[0];
    r[1] = v / w - q[1];
    return true;
  }
};

}  // namespace

std::optional<DltFit> FitDlt11(const std::vector<Eigen::Vector3d>& X,
                               const std::vector<Eigen::Vector2d>& q, const DltOptions& o) {
  RequireValid(o, "DltOptions");
  const size_t n = X.size();
  if (n < 6 || q.size() != n) return std::nullopt;
  const Eigen::Matrix4d T3 = Normalizer<3>(X, o.hartley_normalize);
  const Eigen::Matrix3d T2 = Normalizer<2>(q, o.hartley_normalize);
  // Rows: p1.X - u p3.X = u (with p34 = 1), likewise for v; 11 unknowns.
  Eigen::MatrixXd A(2 * n, 11);
  Eigen::VectorXd b(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector4d x = T3 * X[i].homogeneous();
    const Eigen::Vector3d y = T2 * q[i].homogeneous();
    const double u = y.x(), v = y.y();
    A.row(2 * i) << x(0), x(1), x(2), x(3), 0, 0, 0, 0, -u * x(0), -u * x(1), -u * x(2);
    A.row(2 * i + 1) << 0, 0, 0, 0, x(0), x(1), x(2), x(3), -v * x(0), -v * x(1), -v * x(2);
    b(2 * i) = u, b(2 * i + 1) = v;
  }
  // Complete orthogonal decomposition: column-pivoting QR plus a second QR of
  // R's leading rows, so directions below the rank threshold get the
  // minimum-norm (zero) solution. (ColPivHouseholderQR::solve ignores its threshold.)
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> qr(A.rows(), A.cols());
  qr.setThreshold(o.rank_threshold);
  qr.compute(A);
  const Eigen::VectorXd p = qr.solve(b);
  if (!p.allFinite()) return std::nullopt;
  Eigen::Matrix<double, 3, 4> Pn;
  Pn << p(0), p(1), p(2), p(3), p(4), p(5), p(6), p(7), p(8), p(9), p(10), 1.0;
  DltFit fit;
  fit.dlt.P = T2.inverse() * Pn * T3;
  fit.dlt.P /= fit.dlt.P.norm();

  if (o.refine) {
    double params[12];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) params[4 * r + c] = fit.dlt.P(r, c);
    ceres::Problem problem;
    for (size_t i = 0; i < n; ++i)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionError, 2, 12>(
                                   new ReprojectionError{X[i], q[i]}),
                               new ceres::HuberLoss(o.huber_px), params);
    // Fix the largest entry of the last row: the scale gauge.
    int fixed = 8;
    for (int k = 9; k < 12; ++k)
      if (std::abs(params[k]) > std::abs(params[fixed])) fixed = k;
    problem.SetManifold(params, new ceres::SubsetManifold(12, {fixed}));
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 100;
    so.num_threads = 1;  // deterministic
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) fit.dlt.P(r, c) = params[4 * r + c];
  }

  double sum2 = 0;
  for (size_t i = 0; i < n; ++i) sum2 += (fit.dlt.Apply(X[i]) - q[i]).squaredNorm();
  fit.reproj_rms_px = std::sqrt(sum2 / double(n));
  fit.reproj_rms_px_dof = DofCorrectedRms(fit.reproj_rms_px, int(n), 11);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : X) mean += x;
  mean /= double(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : X) cov += (x - mean) * (x - mean).transpose();
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
  fit.planarity = ev(2) > 0 ? ev(0) / ev(2) : 0;
  fit.coplanar = fit.planarity < o.coplanar_ratio;
  return fit;
}

void SaveDlt(const std::string& path, const Dlt11& dlt) {
  cv::Mat P;
  cv::eigen2cv(Eigen::Matrix<double, 3, 4>(dlt.P), P);
  SaveMatrixYaml(path, "camera_to_projector_dlt", P);
}

std::string Dlt11::Validate() const {
  if (!P.allFinite()) return "the DLT has non-finite coefficients";
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(P);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(0) > 0) || !(s(2) > 1e-12 * s(0)))
    return "the DLT is degenerate (rank < 3: all zeros, or rows dependent)";
  return "";
}

Dlt11 LoadDlt(const std::string& path) {
  Dlt11 d;
  cv::cv2eigen(LoadMatrixYaml(path, "camera_to_projector_dlt", 3, 4), d.P);
  return d;
}

}  // namespace procamsim
