/// \file
/// \brief Internals of isolation/payload.hpp: a column-scaled, row-weighted SVD least-squares
/// solve that reports its condition number, the covariance factor, the leverages (for unbiased
/// noise estimates) and the weakest parameter direction. Setup code only (allocates).
/// A template only to defer compiling Eigen's SVD to its callers.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/config.hpp>

namespace forcesense::detail {

/// Solution of min |W^(1/2) (A x - y)| with diagnostics.
struct WeightedLeastSquares {
  Eigen::VectorXd x;           ///< coefficients
  Eigen::MatrixXd cov_factor;  ///< (A^T W A)^-1: the covariance of x when W = Cov(y)^-1
  Eigen::VectorXd residual;    ///< y - A x
  Eigen::VectorXd leverage;    ///< diagonal of the weighted hat matrix, sums to rank
  double condition = 0.0;      ///< of W^(1/2) A with its columns scaled to unit norm
  Eigen::VectorXd weakest;     ///< right singular vector of the smallest singular value (scaled)
};

/// Row weights `w` (inverse variances, > 0); columns scaled to unit norm before the SVD so the
/// condition number measures how independent the regressors are, not their units. A zero column
/// gives an infinite condition number.
template <class = void>
WeightedLeastSquares weighted_least_squares(const Eigen::MatrixXd& A,
                                            const Eigen::VectorXd& y,
                                            const Eigen::VectorXd& w) {
  WeightedLeastSquares r;
  const Eigen::Index n = A.cols();
  const Eigen::VectorXd sw = w.cwiseSqrt();
  const Eigen::MatrixXd Aw = sw.asDiagonal() * A;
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
  r.x = scale.asDiagonal() * svd.solve(sw.asDiagonal() * y);
  r.cov_factor = scale.asDiagonal() * svd.matrixV() * inv_sv2.asDiagonal() *
                 svd.matrixV().transpose() * scale.asDiagonal();
  r.residual = y - A * r.x;
  r.leverage = svd.matrixU().rowwise().squaredNorm();
  return r;
}

}  // namespace forcesense::detail
