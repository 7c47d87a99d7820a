/// \file
/// \brief Straight lines in the plane and in space by total least squares (orthogonal
/// distances): `fit_line`, `Line2Fit`, `Line3Fit`.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <forcesense/config.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/fit/common.hpp>

namespace forcesense {

/// \brief A straight line in the plane, fitted by total least squares (orthogonal distances).
///
/// Invariant: `direction` has unit length; `point` is the weighted centroid of the data.
struct Line2Fit {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();       ///< weighted centroid, on the line [m]
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< unit direction (sign arbitrary)
  Eigen::Vector2d normal = Eigen::Vector2d::UnitY();     ///< unit normal, `direction` turned +90°
  double rms = 0.0;        ///< weighted RMS of the orthogonal residuals [m]
  double r_squared = 0.0;  ///< share of the data's scatter along the line: 1 - λ_min/(λ_1+λ_2)
  double sigma = 0.0;      ///< noise standard deviation used for the covariance [m]
  /// Degrees of freedom of `sigma` when estimated (n - 2), infinity when `point_sd` was given:
  /// a 95 % interval is ± `interval_factor(0.95, dof)` standard deviations (Student's t).
  double dof = 0.0;
  /// Covariance of (offset of the line along `normal` at `point` [m], angle of `direction`
  /// [rad]); the two are uncorrelated at the centroid.
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  std::size_t count = 0;  ///< number of points with non-zero weight

  /// \brief Signed distance of `p` from the line along `normal` [m].
  [[nodiscard]] double signed_distance(const Eigen::Vector2d& p) const noexcept {
    return normal.dot(p - point);
  }
};

/// \brief A straight line in space, fitted by total least squares (orthogonal distances).
///
/// Invariant: `direction` has unit length; `basis` columns are unit, orthogonal to each other
/// and to `direction`; `point` is the weighted centroid of the data.
struct Line3Fit {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< weighted centroid, on the line [m]
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< unit direction (sign arbitrary)
  /// Two unit vectors normal to the line (columns), the axes of `covariance`'s offsets and tilts.
  Eigen::Matrix<double, 3, 2> basis = Eigen::Matrix<double, 3, 2>::Zero();
  double rms = 0.0;        ///< weighted RMS of the orthogonal distances [m]
  double r_squared = 0.0;  ///< share of the scatter along the line: λ_1/(λ_1+λ_2+λ_3)
  double sigma = 0.0;      ///< per-coordinate noise standard deviation used [m]
  /// Degrees of freedom of `sigma` when estimated (2n - 4), infinity when `point_sd` was given.
  double dof = 0.0;
  /// Covariance of (offset of the line at `point` along basis col 0 [m], along col 1 [m], tilt of
  /// `direction` toward col 0 [rad], toward col 1 [rad]).
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
  std::size_t count = 0;  ///< number of points with non-zero weight

  /// \brief Covariance of `point` (3 x 3, rank 2, across the line) [m²].
  [[nodiscard]] Eigen::Matrix3d point_covariance() const {
    return basis * covariance.topLeftCorner<2, 2>() * basis.transpose();
  }

  /// \brief Covariance of `direction` (3 x 3, rank 2) [rad²].
  [[nodiscard]] Eigen::Matrix3d direction_covariance() const {
    return basis * covariance.bottomRightCorner<2, 2>() * basis.transpose();
  }
};

/// \brief Line in 2-D by total least squares (the principal axis of the weighted scatter).
///
/// The direction is the eigenvector of the largest eigenvalue λ_1 of S = Σ w_i q_i q_iᵀ
/// (q_i = p_i - centroid). Covariance (first order, errors in both coordinates):
/// var(offset) = σ²/Σw, var(angle) = σ² λ_1/(λ_1 - λ_2)², with σ² = λ_2/(n - 2) unless
/// `options.point_sd` is given.
/// \param[in] points the points [m]: >= 2 with non-zero weight (>= 3 when `options.point_sd` is 0)
/// \param[in] weights empty (all 1) or one finite weight >= 0 per point (relative inverse
///   variances, dimensionless); zero-weight points are ignored
/// \param[in] options tolerances and known noise
/// \return the line, or an error: `not_finite` (a NaN/Inf coordinate or weight, index given),
///   `invalid_argument` (weight count, negative weight, bad options), `too_few_samples`,
///   `degenerate` (coincident points: RMS spread vs `coincident_tolerance`; no preferred
///   direction: (s_1 - s_2)/s_1 of the centred singular values vs `singular_ratio_threshold`).
template <ContiguousRangeOf<Eigen::Vector2d> Points>
Expected<Line2Fit> fit_line(const Points& points,
                            std::span<const double> weights = {},
                            const FitOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Eigen::Vector2d>>) {
    return fit_line(std::span<const Eigen::Vector2d>(points), weights, options);
  } else {
    constexpr const char* what = "2-D line fit";
    if (Status s = detail::check_fit_options(options, what); !s) {
      return s.error();
    }
    auto m = detail::fit_moments<2>(points, weights, what);
    if (!m) {
      return m.error();
    }
    if (Status s = detail::check_fit_count(m->count, 2, 2, 1, options.point_sd, what); !s) {
      return s.error();
    }
    if (Status s = detail::check_spread(*m, options.coincident_tolerance, what); !s) {
      return s.error();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;  // closed form (see isolate_collision)
    eig.computeDirect(m->scatter);
    const double l2 = std::max(0.0, eig.eigenvalues()(0));
    const double l1 = eig.eigenvalues()(1);
    const double s1 = std::sqrt(l1);
    const double gap = (s1 - std::sqrt(l2)) / s1;
    if (!(gap >= options.singular_ratio_threshold) || !(l1 > l2)) {
      return make_error(Errc::degenerate,
                        std::string(what) +
                            ": the points have no preferred direction ((s1 - s2)/s1 = " +
                            detail::format_number<3>(gap) + " < singular_ratio_threshold " +
                            detail::format_number<3>(options.singular_ratio_threshold) + ")");
    }
    Line2Fit fit;
    fit.point = m->centroid;
    fit.direction = eig.eigenvectors().col(1).normalized();
    fit.normal = Eigen::Vector2d(-fit.direction.y(), fit.direction.x());
    fit.count = m->count;
    const double rss =
        detail::weighted_rss<2, 1>(points, weights, m->centroid, fit.normal, m->weight_scale);
    fit.rms = std::sqrt(rss / m->weight_sum);
    fit.r_squared = 1.0 - rss / m->scatter.trace();
    const double dof = static_cast<double>(m->count) - 2.0;
    const double var = detail::fit_variance(options.point_sd, rss, dof, m->weight_scale);
    fit.sigma = std::sqrt(var * m->weight_scale);
    fit.dof = detail::noise_dof(options.point_sd, dof);
    fit.covariance(0, 0) = var / m->weight_sum;
    fit.covariance(1, 1) = var * l1 / ((l1 - l2) * (l1 - l2));
    if (Status s = detail::check_covariance(fit.covariance, what); !s) {
      return s.error();
    }
    return fit;
  }
}
FORCESENSE_SETUP_INSTANCE(Expected<Line2Fit> fit_line<std::span<const Eigen::Vector2d>>(
    const std::span<const Eigen::Vector2d>&, std::span<const double>, const FitOptions&))

/// \brief Line in 3-D by total least squares (the principal axis of the weighted scatter).
///
/// Eigenvalues λ_1 >= λ_2 >= λ_3 of the scatter; direction = eigenvector of λ_1, `basis` = those
/// of λ_2 and λ_3. var(offset_k) = σ²/Σw, var(tilt_k) = σ² λ_1/(λ_1 - λ_k)², σ² =
/// (λ_2 + λ_3)/(2n - 4) unless `options.point_sd` is given.
/// \param[in] points the points [m]: >= 2 with non-zero weight (>= 3 when `options.point_sd` is 0)
/// \param[in] weights empty (all 1) or one finite weight >= 0 per point (dimensionless)
/// \param[in] options tolerances and known noise
/// \return the line, or the errors of the 2-D `fit_line`; `degenerate` when
///   (s_1 - s_2)/s_1 < `singular_ratio_threshold` (no preferred direction).
template <ContiguousRangeOf<Eigen::Vector3d> Points>
Expected<Line3Fit> fit_line(const Points& points,
                            std::span<const double> weights = {},
                            const FitOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Eigen::Vector3d>>) {
    return fit_line(std::span<const Eigen::Vector3d>(points), weights, options);
  } else {
    constexpr const char* what = "3-D line fit";
    if (Status s = detail::check_fit_options(options, what); !s) {
      return s.error();
    }
    auto m = detail::fit_moments<3>(points, weights, what);
    if (!m) {
      return m.error();
    }
    if (Status s = detail::check_fit_count(m->count, 2, 4, 2, options.point_sd, what); !s) {
      return s.error();
    }
    if (Status s = detail::check_spread(*m, options.coincident_tolerance, what); !s) {
      return s.error();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m->scatter);
    const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0);  // ascending
    const double s1 = std::sqrt(l(2));
    const double gap = (s1 - std::sqrt(l(1))) / s1;
    if (!(gap >= options.singular_ratio_threshold) || !(l(2) > l(1))) {
      return make_error(Errc::degenerate,
                        std::string(what) +
                            ": the points have no preferred direction ((s1 - s2)/s1 = " +
                            detail::format_number<3>(gap) + " < singular_ratio_threshold " +
                            detail::format_number<3>(options.singular_ratio_threshold) + ")");
    }
    Line3Fit fit;
    fit.point = m->centroid;
    fit.direction = eig.eigenvectors().col(2).normalized();
    fit.basis.col(0) = eig.eigenvectors().col(1).normalized();
    fit.basis.col(1) = fit.direction.cross(fit.basis.col(0)).normalized();
    fit.count = m->count;
    const double rss =
        detail::weighted_rss<3, 2>(points, weights, m->centroid, fit.basis, m->weight_scale);
    fit.rms = std::sqrt(rss / m->weight_sum);
    fit.r_squared = 1.0 - rss / m->scatter.trace();
    const double dof = 2.0 * static_cast<double>(m->count) - 4.0;
    const double var = detail::fit_variance(options.point_sd, rss, dof, m->weight_scale);
    fit.sigma = std::sqrt(var * m->weight_scale);
    fit.dof = detail::noise_dof(options.point_sd, dof);
    fit.covariance(0, 0) = fit.covariance(1, 1) = var / m->weight_sum;
    fit.covariance(2, 2) = var * l(2) / ((l(2) - l(1)) * (l(2) - l(1)));
    fit.covariance(3, 3) = var * l(2) / ((l(2) - l(0)) * (l(2) - l(0)));
    if (Status s = detail::check_covariance(fit.covariance, what); !s) {
      return s.error();
    }
    return fit;
  }
}
FORCESENSE_SETUP_INSTANCE(Expected<Line3Fit> fit_line<std::span<const Eigen::Vector3d>>(
    const std::span<const Eigen::Vector3d>&, std::span<const double>, const FitOptions&))

}  // namespace forcesense
