/// \file
/// \brief Internals of sensors/calibration.hpp: a column-scaled SVD least-squares solve that
/// reports its condition number and the unscaled covariance factor, and number formatting for
/// error messages. Setup code only (allocates).
/// `cal_least_squares` is a template only to defer compiling Eigen's SVD to its callers.
#pragma once

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/config.hpp>

namespace forcesense::detail {

/// Solution of min |A x - y| with diagnostics.
struct CalLeastSquares {
  Eigen::VectorXd x;           ///< coefficients
  Eigen::MatrixXd cov_factor;  ///< (A^T A)^-1; times the residual variance gives Cov(x)
  Eigen::VectorXd residual;    ///< y - A x
  double rss = 0.0;            ///< sum of squared residuals
  double condition = 0.0;      ///< condition number of A after scaling its columns to unit norm
  Eigen::VectorXd weakest;     ///< right singular vector of the smallest singular value (scaled)
};

/// Column-scaled SVD solve. Columns are scaled to unit norm first so that the condition number
/// measures how independent the regressors are, not their units; a zero column gives an
/// infinite condition number.
template <class = void>
CalLeastSquares cal_least_squares(const Eigen::MatrixXd& A, const Eigen::VectorXd& y) {
  CalLeastSquares r;
  const Eigen::Index n = A.cols();
  Eigen::VectorXd scale(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double s = A.col(j).norm();
    scale(j) = s > 0.0 ? 1.0 / s : 0.0;
  }
  const Eigen::MatrixXd As = A * scale.asDiagonal();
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
  r.x = scale.asDiagonal() * svd.solve(y);
  r.cov_factor = scale.asDiagonal() * svd.matrixV() * inv_sv2.asDiagonal() *
                 svd.matrixV().transpose() * scale.asDiagonal();
  r.residual = y - A * r.x;
  r.rss = r.residual.squaredNorm();
  return r;
}

/// A number for a message, four significant digits.
inline std::string cal_num(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.4g", v);
  return std::string(buf.data());
}

}  // namespace forcesense::detail
