/// \file
/// \brief What the world fits share: `FitOptions` (tolerances and known noise of the line and
/// plane fits) and the checks and moments under every fit (points, weights, counts, spread,
/// residual sums, covariance overflow).
///
/// Conventions shared by every fit (docs/fitting.md has the guide and the measured comparison):
///   - coordinates in metres, in whatever frame the caller uses (the result is in the same frame);
///   - the noise model is isotropic: every coordinate of point i has standard deviation
///     `sigma / sqrt(w_i)` with weights `w_i` (all 1 when no weights are given), where `sigma` is
///     the known point standard deviation when given, else estimated from the residuals as
///     `sigma^2 = sum(w_i r_i^2) / (degrees of freedom)`;
///   - `rms` is the weighted root mean square of the orthogonal residuals,
///     `sqrt(sum(w r^2) / sum(w))`;
///   - covariances are first order (the inverse of the Gauss-Newton information matrix), in the
///     parameterisation named in each result type. With `sigma` estimated from few residuals the
///     chi-square regions they imply are slightly optimistic (k·F(k, dof) instead of chi-square).
///
/// Setup-time code: every fit may allocate and returns `Expected<...>`; none throws. Degenerate
/// input (too few points, coincident, collinear, non-finite values, negative weights) gives an
/// error whose message names the measure that failed and its threshold; no fit returns NaN.
///
/// \par Inputs, and where the fits are compiled
/// Every fit takes its points as any contiguous range (`ContiguousRangeOf`, core/ranges.hpp:
/// `std::vector`, `std::array`, `std::span`, a C array) and forwards it to its instantiation for
/// `std::span<const T>`, which holds the algorithm. As templates, the fits are compiled only in
/// the translation units that call them: including all of them costs GCC 12 about 3 s per
/// translation unit (mostly Eigen's own headers) instead of the 30 s of compiling every
/// decomposition. A project that calls them from many files links `forcesense::setup`, which holds
/// the span instantiations compiled once (config.hpp). Helpers without a decomposition (the
/// residual functions, the data checks) are plain inline functions: they add nothing measurable.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>

#include <Eigen/Core>

#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>

namespace forcesense {

/// \brief Tolerances and noise knowledge shared by the line and plane fits.
struct FitOptions {
  /// Known standard deviation of each point coordinate at unit weight [m]; 0 means "estimate it
  /// from the residuals" (then the fit needs more points than parameters).
  double point_sd = 0.0;
  /// Points whose RMS distance from their centroid is below this count as coincident [m].
  double coincident_tolerance = 1e-9;
  /// Threshold on a singular-value ratio that marks the geometry as degenerate; each fit states
  /// which ratio it compares (dimensionless).
  double singular_ratio_threshold = 1e-6;
};

namespace detail {

/// Weighted first and second moments of a point set (two passes: centroid, then scatter).
template <int D>
struct FitMoments {
  Eigen::Matrix<double, D, 1> centroid = Eigen::Matrix<double, D, 1>::Zero();
  Eigen::Matrix<double, D, D> scatter = Eigen::Matrix<double, D, D>::Zero();  // Σ w q qᵀ
  double weight_sum = 0.0;    // of the weights divided by weight_scale
  double weight_scale = 1.0;  // the largest weight: moments use w / weight_scale (no overflow)
  std::size_t count = 0;      // points with non-zero weight
};

/// Checks points and weights and returns their moments; `what` names the fit in messages.
template <int D>
Expected<FitMoments<D>> fit_moments(std::span<const Eigen::Matrix<double, D, 1>> points,
                                    std::span<const double> weights,
                                    const char* what) {
  if (!weights.empty() && weights.size() != points.size()) {
    return make_error(Errc::invalid_argument, std::string(what) + ": " +
                                                  std::to_string(weights.size()) + " weights for " +
                                                  std::to_string(points.size()) +
                                                  " points; give one weight per point or none");
  }
  FitMoments<D> m;
  double largest = 0.0;
  for (const double w : weights) {
    largest = std::isfinite(w) ? std::max(largest, w) : largest;
  }
  m.weight_scale = largest > 0.0 ? largest : 1.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return make_error(Errc::not_finite,
                        std::string(what) + ": point " + std::to_string(i) + " holds NaN or Inf");
    }
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!std::isfinite(w) || w < 0.0) {
      return make_error(std::isfinite(w) ? Errc::invalid_argument : Errc::not_finite,
                        std::string(what) + ": weight " + std::to_string(i) + " = " +
                            format_number<3>(w) + " (weights must be finite and >= 0)");
    }
    if (w > 0.0) {
      m.centroid += (w / m.weight_scale) * points[i];
      m.weight_sum += w / m.weight_scale;
      ++m.count;
    }
  }
  if (m.count == 0) {
    return m;
  }
  m.centroid /= m.weight_sum;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (w > 0.0) {
      const Eigen::Matrix<double, D, 1> q = points[i] - m.centroid;
      m.scatter.noalias() += (w / m.weight_scale) * q * q.transpose();
    }
  }
  if (!m.centroid.allFinite() || !m.scatter.allFinite()) {
    double largest_coordinate = 0.0;
    for (const auto& p : points) {
      largest_coordinate = std::max(largest_coordinate, p.cwiseAbs().maxCoeff());
    }
    return make_error(Errc::out_of_range,
                      std::string(what) +
                          ": overflow: the points' scatter exceeds the double range (largest "
                          "|coordinate| " +
                          format_number<3>(largest_coordinate) +
                          " m); shift the points near the origin or use a larger unit");
  }
  return m;
}

/// Checks the shared options of the line and plane fits.
inline Status check_fit_options(const FitOptions& o, const char* what) {
  if (!(std::isfinite(o.point_sd) && o.point_sd >= 0.0) ||
      !(std::isfinite(o.coincident_tolerance) && o.coincident_tolerance >= 0.0) ||
      !(std::isfinite(o.singular_ratio_threshold) && o.singular_ratio_threshold >= 0.0 &&
        o.singular_ratio_threshold < 1.0)) {
    return make_error(Errc::invalid_argument,
                      std::string(what) +
                          ": options need point_sd >= 0, coincident_tolerance >= 0 and "
                          "0 <= singular_ratio_threshold < 1");
  }
  return {};
}

/// Count check shared by the line and plane fits: `params` parameters, `per_point` residual
/// components per point.
inline Status check_fit_count(std::size_t count,
                              std::size_t minimum,
                              std::size_t params,
                              std::size_t per_point,
                              double point_sd,
                              const char* what) {
  if (count < minimum) {
    return make_error(Errc::too_few_samples,
                      std::string(what) + " needs >= " + std::to_string(minimum) +
                          " points with non-zero weight; got " + std::to_string(count));
  }
  if (point_sd == 0.0 && count * per_point <= params) {
    return make_error(Errc::too_few_samples,
                      std::string(what) + ": " + std::to_string(count) +
                          " points determine the fit exactly and leave no residual to estimate "
                          "its uncertainty; give options.point_sd or at least " +
                          std::to_string(params / per_point + 1) + " points");
  }
  return {};
}

/// Coincidence check: RMS distance of the points from their centroid against the tolerance.
template <int D>
Status check_spread(const FitMoments<D>& m, double tolerance, const char* what) {
  const double spread = std::sqrt(std::max(0.0, m.scatter.trace()) / m.weight_sum);
  if (!(spread > tolerance)) {
    return make_error(Errc::degenerate, std::string(what) +
                                            ": the points coincide (RMS distance from their "
                                            "centroid " +
                                            format_number<3>(spread) +
                                            " m <= coincident_tolerance " +
                                            format_number<3>(tolerance) + " m)");
  }
  return {};
}

/// Σ w_i |Pᵀ(p_i - centroid)|² computed from the points (not from an eigenvalue, whose absolute
/// error eps·λ_max would dominate a near-exact fit).
/// Weights are divided by `weight_scale` (as in the moments).
template <int D, int K>
double weighted_rss(std::span<const Eigen::Matrix<double, D, 1>> points,
                    std::span<const double> weights,
                    const Eigen::Matrix<double, D, 1>& centroid,
                    const Eigen::Matrix<double, D, K>& P,
                    double weight_scale = 1.0) {
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (w > 0.0) {
      sum += (w / weight_scale) * (P.transpose() * (points[i] - centroid)).squaredNorm();
    }
  }
  return sum;
}

/// Noise variance at weight `weight_scale` (the weights divided by it are 1 there): known, or
/// the weighted residual sum over the degrees of freedom.
inline double fit_variance(double point_sd,
                           double weighted_rss,
                           double dof,
                           double weight_scale = 1.0) {
  return point_sd > 0.0 ? point_sd * point_sd / weight_scale : std::max(0.0, weighted_rss) / dof;
}

/// Degrees of freedom of the noise: infinity when it is known.
inline double noise_dof(double point_sd, double dof) {
  return point_sd > 0.0 ? std::numeric_limits<double>::infinity() : dof;
}

/// Refuses a covariance that is not finite (the data's range exceeds double precision).
template <class M>
Status check_covariance(const M& covariance, const char* what) {
  if (!covariance.allFinite()) {
    return make_error(Errc::ill_conditioned,
                      std::string(what) +
                          ": overflow: the covariance is not finite (the weights or coordinates "
                          "span more than the double range); rescale them");
  }
  return {};
}

}  // namespace detail

}  // namespace forcesense
