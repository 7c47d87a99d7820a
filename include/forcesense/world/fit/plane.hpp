/// \file
/// \brief Planes by total least squares: `fit_plane`, `PlaneFit`.
#pragma once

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

/// \brief A plane `normal · (x - point) = 0`, fitted by total least squares (SVD).
///
/// Invariant: `normal` has unit length; `basis` columns are unit, in the plane, orthogonal, and
/// `basis.col(0).cross(basis.col(1)) == normal`; `point` is the weighted centroid.
struct PlaneFit {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    ///< weighted centroid, in the plane [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit normal (sign arbitrary)
  /// In-plane axes (columns): direction of largest spread first; right-handed with `normal`.
  Eigen::Matrix<double, 3, 2> basis = Eigen::Matrix<double, 3, 2>::Zero();
  double rms = 0.0;        ///< weighted RMS of the distances to the plane [m]
  double r_squared = 0.0;  ///< share of the scatter within the plane: 1 - λ_3/(λ_1+λ_2+λ_3)
  double sigma = 0.0;      ///< noise standard deviation used for the covariance [m]
  /// Degrees of freedom of `sigma` when estimated (n - 3), infinity when `point_sd` was given.
  double dof = 0.0;
  /// Covariance of (offset along `normal` at `point` [m], tilt of `normal` toward basis col 0
  /// [rad], toward basis col 1 [rad]).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::size_t count = 0;  ///< number of points with non-zero weight

  /// \brief Signed distance of `p` from the plane along `normal` [m].
  [[nodiscard]] double signed_distance(const Eigen::Vector3d& p) const noexcept {
    return normal.dot(p - point);
  }

  /// \brief Covariance of `normal` (3 x 3, rank 2) [rad²].
  [[nodiscard]] Eigen::Matrix3d normal_covariance() const {
    return basis * covariance.bottomRightCorner<2, 2>() * basis.transpose();
  }
};

/// \brief Plane by total least squares: the normal is the least singular direction of the
/// centred, weighted points.
///
/// Eigenvalues λ_1 >= λ_2 >= λ_3 of the scatter; normal = eigenvector of λ_3, `basis` = those of
/// λ_1, λ_2. var(offset) = σ²/Σw, var(tilt toward basis col k) = σ² λ_k/(λ_k - λ_3)²,
/// σ² = λ_3/(n - 3) unless `options.point_sd` is given.
/// \param[in] points the points [m]: >= 3 with non-zero weight (>= 4 when `options.point_sd` is 0)
/// \param[in] weights empty (all 1) or one finite weight >= 0 per point (dimensionless)
/// \param[in] options tolerances and known noise
/// \return the plane, or the errors of `fit_line`; `degenerate` for collinear points when
///   s_2/s_1 < `singular_ratio_threshold`.
template <ContiguousRangeOf<Eigen::Vector3d> Points>
Expected<PlaneFit> fit_plane(const Points& points,
                             std::span<const double> weights = {},
                             const FitOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Eigen::Vector3d>>) {
    return fit_plane(std::span<const Eigen::Vector3d>(points), weights, options);
  } else {
    constexpr const char* what = "plane fit";
    if (Status s = detail::check_fit_options(options, what); !s) {
      return s.error();
    }
    auto m = detail::fit_moments<3>(points, weights, what);
    if (!m) {
      return m.error();
    }
    if (Status s = detail::check_fit_count(m->count, 3, 3, 1, options.point_sd, what); !s) {
      return s.error();
    }
    if (Status s = detail::check_spread(*m, options.coincident_tolerance, what); !s) {
      return s.error();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m->scatter);
    const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0);  // ascending
    const double ratio = std::sqrt(l(1)) / std::sqrt(l(2));
    if (!(ratio >= options.singular_ratio_threshold) || !(l(1) > l(0))) {
      return make_error(Errc::degenerate,
                        std::string(what) + ": the points are collinear (s2/s1 = " +
                            detail::format_number<3>(ratio) + " < singular_ratio_threshold " +
                            detail::format_number<3>(options.singular_ratio_threshold) +
                            "); a plane needs three non-collinear points");
    }
    PlaneFit fit;
    fit.point = m->centroid;
    fit.basis.col(0) = eig.eigenvectors().col(2).normalized();
    fit.basis.col(1) = eig.eigenvectors().col(1).normalized();
    fit.normal = fit.basis.col(0).cross(fit.basis.col(1)).normalized();
    fit.count = m->count;
    const double rss =
        detail::weighted_rss<3, 1>(points, weights, m->centroid, fit.normal, m->weight_scale);
    fit.rms = std::sqrt(rss / m->weight_sum);
    fit.r_squared = 1.0 - rss / m->scatter.trace();
    const double dof = static_cast<double>(m->count) - 3.0;
    const double var = detail::fit_variance(options.point_sd, rss, dof, m->weight_scale);
    fit.sigma = std::sqrt(var * m->weight_scale);
    fit.dof = detail::noise_dof(options.point_sd, dof);
    fit.covariance(0, 0) = var / m->weight_sum;
    fit.covariance(1, 1) = var * l(2) / ((l(2) - l(0)) * (l(2) - l(0)));
    fit.covariance(2, 2) = var * l(1) / ((l(1) - l(0)) * (l(1) - l(0)));
    if (Status s = detail::check_covariance(fit.covariance, what); !s) {
      return s.error();
    }
    return fit;
  }
}
FORCESENSE_SETUP_INSTANCE(Expected<PlaneFit> fit_plane<std::span<const Eigen::Vector3d>>(
    const std::span<const Eigen::Vector3d>&, std::span<const double>, const FitOptions&))

}  // namespace forcesense
