/// \file
/// \brief Internals of the fitting entry points (sensors/calibration.hpp, isolation/payload.hpp):
/// one column-scaled, optionally row-weighted SVD least-squares solve that reports its condition
/// number, the covariance factor, the leverages (for unbiased noise estimates) and the weakest
/// parameter direction. Setup code only (allocates). A template over Eigen's matrix expressions, so
/// that the SVD is compiled only where it is called.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/config.hpp>

namespace forcesense::detail {

/// Solution of min |W^(1/2) (A x - y)| (W = I when unweighted) with diagnostics.
struct LeastSquares {
  Eigen::VectorXd x;           ///< coefficients
  Eigen::MatrixXd cov_factor;  ///< (A^T W A)^-1: Cov(x) when W = Cov(y)^-1; unweighted, times
                               ///< the residual variance
  Eigen::VectorXd residual;    ///< y - A x (unweighted)
  Eigen::VectorXd leverage;    ///< diagonal of the (weighted) hat matrix, sums to the rank
  double rss = 0.0;            ///< sum of squared (unweighted) residuals
  double condition = 0.0;      ///< of W^(1/2) A with its columns scaled to unit norm
  Eigen::VectorXd weakest;     ///< right singular vector of the smallest singular value (scaled)
};

/// Row weights `w` (inverse variances, > 0; empty: unweighted). Columns are scaled to unit norm
/// before the SVD so that the condition number measures how independent the regressors are, not
/// their units; a zero column gives an infinite condition number.
template <class DerivedA, class DerivedY>
LeastSquares least_squares(const Eigen::MatrixBase<DerivedA>& A,
                           const Eigen::MatrixBase<DerivedY>& y,
                           const Eigen::VectorXd& w = Eigen::VectorXd()) {
  LeastSquares r;
  const bool weighted = w.size() != 0;
  const Eigen::VectorXd sw = weighted ? Eigen::VectorXd(w.cwiseSqrt()) : Eigen::VectorXd();
  const Eigen::MatrixXd Aw = weighted ? Eigen::MatrixXd(sw.asDiagonal() * A) : Eigen::MatrixXd(A);
  const Eigen::Index n = A.cols();
  Eigen::VectorXd scale(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double s = Aw.col(j).norm();
    scale(j) = s > 0.0 ? 1.0 / s : 0.0;
  }
  const Eigen::MatrixXd As = Aw * scale.asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(As, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double smax = sv(0);
  const double smin = sv(sv.size() - 1);
  r.condition = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  r.weakest = svd.matrixV().col(sv.size() - 1);
  Eigen::VectorXd inv_sv2(sv.size());
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    inv_sv2(i) = sv(i) > 0.0 ? 1.0 / (sv(i) * sv(i)) : 0.0;
  }
  const Eigen::VectorXd yw = weighted ? Eigen::VectorXd(sw.asDiagonal() * y) : Eigen::VectorXd(y);
  r.x = scale.asDiagonal() * svd.solve(yw);
  r.cov_factor = scale.asDiagonal() * svd.matrixV() * inv_sv2.asDiagonal() *
                 svd.matrixV().transpose() * scale.asDiagonal();
  r.residual = y - A * r.x;
  r.rss = r.residual.squaredNorm();
  r.leverage = svd.matrixU().rowwise().squaredNorm();
  return r;
}

}  // namespace forcesense::detail
