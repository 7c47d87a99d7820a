/// \file
/// \brief Geometric fits for world-model augmentation: lines, planes, circles (free and with a
/// prior, for a door's hinge) and polynomial curves with order escalation.
///
/// Setup-time code (issue 5; thesis sections 5.5, 6.2.2.2, 6.2.2.5, future work 7.2.2.3): every
/// function may allocate and returns `Expected<...>`; none throws. Degenerate input (too few
/// points, coincident, collinear, non-finite values, negative weights) gives an error whose message
/// names the measure that failed and its threshold; no fit ever returns NaN.
///
/// Conventions shared by every fit:
///   - coordinates in metres, in whatever frame the caller uses (the result is in the same frame);
///   - the noise model is isotropic: every coordinate of point i has standard deviation
///     `sigma / sqrt(w_i)` with weights `w_i` (all 1 when no weights are given), where `sigma` is
///     `FitOptions::point_sd` when given, else estimated from the residuals as
///     `sigma^2 = sum(w_i r_i^2) / (degrees of freedom)`;
///   - `rms` is the weighted root mean square of the orthogonal residuals,
///     `sqrt(sum(w r^2) / sum(w))`;
///   - covariances are first order (the inverse of the Gauss-Newton information matrix), in the
///     parameterisation named in each result type. With `sigma` estimated from few residuals the
///     chi-square regions they imply are slightly optimistic (k·F(k, dof) instead of chi-square).
///
/// \par Which circle fit to use when (measured)
/// Monte-Carlo of tests/world/fitting_montecarlo_test.cpp: the door pulled ajar, arcs of a 0.45 m
/// radius, 50 points with 0.5 mm noise per coordinate, 2000 trials per arc, seed 20261212. Radius
/// bias is the mean of r̂ - r; the centre error is |ĉ - c|; the coverage is how often the truth
/// lies inside the reported 95 % centre ellipse. Prior = `fit_circle_with_prior` with p0 the first
/// point as measured (sd 0.5 mm) and a direction prior of sd 0.3° whose mean carries noise of that
/// sd. Pratt and Taubin gave the same figures as Hyper to 0.01 mm (their differences are of order
/// sigma²/r = 0.6 µm here).
/// \verbatim
///   centre error, median / 90th percentile [mm]
///   arc   Kasa          Hyper          geometric      prior
///    5°   418 / 441     154 / 1031     154 / 1040     52.9 / 139
///   10°   205 / 235     39.2 / 101     39.2 / 101     19.0 / 46.9
///   20°   22.3 / 38.7   10.4 / 24.5    10.3 / 24.5    6.77 / 17.0
///   40°   2.81 / 6.8    2.68 / 6.3     2.68 / 6.3     2.39 / 5.6
///   mean radius bias [mm], share of truths inside the reported 95 % centre ellipse
///   arc   Kasa          Hyper          geometric      prior
///    5°   -416, 0 %     +674, 85 %     +671, 85 %     +15, 92 %
///   10°   -204, 0 %     +7.5, 94 %     +7.5, 94 %     +2.1, 95 %
///   20°   -21.8, 71 %   +0.52, 95 %    +0.52, 95 %    +0.32, 95 %
///   40°   -1.44, 91 %   -0.02, 93 %    -0.01, 93 %    -0.07, 93 %
/// \endverbatim
/// At 5° the free fits' mean radius bias is dominated by their heavy tail (median bias -10 mm);
/// one free fit in 2000 was refused there (counted as an infinite error). Hence:
///   - `kasa` only as a baseline or for well-spread points on most of a circle: on short arcs it
///     shrinks the circle (radius 416 mm too small at 5°, 22 mm at 20°) and its ellipses lie.
///   - `hyper` is the default algebraic fit: direct (one SVD), no essential bias, and as accurate
///     as the geometric fit here. `pratt` and `taubin` are kept for comparison.
///   - `geometric` (the maximum-likelihood fit, ~10 LM iterations from Hyper) when the noise is
///     large relative to the arc's sagitta or a covariance at the ML estimate is wanted; its
///     95 % ellipse held 93-95 % of the truths from 10° up.
///   - Free fits on arcs under ~10° are not usable for a hinge (median centre error 154 mm, 90th
///     percentile over 1 m at 5°). When a point on the circle and the direction to the centre are
///     known (the door), use `fit_circle_with_prior`: its median centre error was 0.34 of Hyper's
///     at 5°, 0.49 at 10°, 0.65 at 20° and 0.89 at 40°. The prior's gain shrinks as the arc grows;
///     at 20° the linearised (small-noise) limit of that ratio for a 0.3° prior is 0.70, so the
///     measured 0.65 is partly sampling luck of this seed (other seeds gave 0.67-0.75).
///   - Always check `side_sigmas` before trusting the hinge side, and treat the fits' ellipses on
///     arcs under ~10° as optimistic (85 % held at 5° for the free fits, 92 % for the prior fit).
///
/// \par Why the fits are templates
/// Each fit is a function template with one defaulted, unused parameter (`template <class =
/// void>`), called as an ordinary function. Its body, with Eigen's decompositions, is then
/// compiled only in the translation units that call it: including this header costs GCC 12 about
/// 3 s per translation unit (mostly Eigen's own headers) instead of 30 s. A project that calls a
/// fit from many files can compile it once with an explicit instantiation
/// (tests/support/compiled_fits.hpp shows how).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>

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

/// \brief Which 2-D circle estimator to use (see the file's guide for when to use which).
enum class CircleMethod {
  kasa,       ///< Kåsa (1976): algebraic, constraint A = 1; biased low on short arcs (baseline)
  pratt,      ///< Pratt (1987): algebraic, constraint B²+C²-4AD = 1
  taubin,     ///< Taubin (1991): algebraic, gradient-weighted constraint
  hyper,      ///< Al-Sharadqah and Chernov (2009) "hyperaccurate": no essential bias
  geometric,  ///< orthogonal distances, Levenberg-Marquardt started from `hyper`
};

/// \brief Short name of a circle method, for messages and logs.
constexpr const char* to_string(CircleMethod method) noexcept {
  switch (method) {
    case CircleMethod::kasa:
      return "kasa";
    case CircleMethod::pratt:
      return "pratt";
    case CircleMethod::taubin:
      return "taubin";
    case CircleMethod::hyper:
      return "hyper";
    case CircleMethod::geometric:
      return "geometric";
  }
  return "unknown";
}

/// \brief Tolerances for the circle fits.
struct CircleFitOptions {
  /// Known standard deviation of each point coordinate [m]; 0 means "estimate it from the
  /// geometric residuals" with n - 3 degrees of freedom (then 4 or more points are needed).
  double point_sd = 0.0;
  /// Points whose RMS distance from their centroid is below this count as coincident [m].
  double coincident_tolerance = 1e-9;
  /// Collinear when the smaller singular value of the centred points over the larger is below
  /// this (dimensionless).
  double collinear_ratio = 1e-6;
  /// A radius above this multiple of the points' RMS spread means the data are effectively
  /// straight; the fit is refused as degenerate (dimensionless).
  double max_radius_ratio = 1e6;
  int max_iterations = 1000;      ///< Levenberg-Marquardt iteration limit (geometric, prior)
  double step_tolerance = 1e-12;  ///< LM stops when a step is below this times the radius
};

/// \brief A circle in the plane.
///
/// Invariant: `radius > 0`; `covariance` is symmetric positive semi-definite.
struct CircleFit {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< [m]
  double radius = 0.0;                               ///< [m]
  double rms = 0.0;    ///< RMS of the geometric residuals |p_i - centre| - radius [m]
  double sigma = 0.0;  ///< noise standard deviation used for the covariance [m]
  /// Covariance of (centre x [m], centre y [m], radius [m]): sigma² (JᵀJ)⁻¹ with J the Jacobian
  /// of the geometric residuals at this estimate. For the algebraic methods this is the geometric
  /// fit's first-order covariance evaluated at their estimate.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  CircleMethod method = CircleMethod::geometric;  ///< estimator that produced it
  int iterations = 0;                             ///< LM iterations (0 for the algebraic methods)
  std::size_t count = 0;                          ///< number of points

  /// \brief Covariance of the centre alone [m²].
  [[nodiscard]] Eigen::Matrix2d centre_covariance() const {
    return covariance.topLeftCorner<2, 2>();
  }
};

/// \brief A circle in space: a plane fit, then a 2-D circle fit in the plane's `basis`.
///
/// Invariant: `normal` has unit length; `centre` lies in the fitted plane.
struct Circle3Fit {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();   ///< [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit normal of the circle's plane
  double radius = 0.0;                                ///< [m]
  double rms = 0.0;    ///< RMS of the 3-D distances from the points to the circle [m]
  PlaneFit plane;      ///< the plane the circle was fitted in
  CircleFit in_plane;  ///< the 2-D fit, in coordinates (plane.basis col 0, col 1) about plane.point
  /// Covariance of `centre` [m²]: in-plane part from `in_plane`, plus the plane's offset and tilt
  /// uncertainty along `normal`.
  Eigen::Matrix3d centre_covariance = Eigen::Matrix3d::Zero();
};

/// \brief Where the door's hinge (the fitted centre) lies relative to the latch point.
enum class HingeSide {
  left,   ///< centre counter-clockwise of `CirclePrior::facing` (seen from +z of the plane)
  right,  ///< centre clockwise of `CirclePrior::facing`
};

/// \brief Prior knowledge for a circle through a known point: the door case (cabinet
/// demonstration, step 4: pull the door ajar, fit a circle; shared/data/thesis/cabinet_demo.md).
///
/// The hand first held the latch at `point`; touching the door face gave the face's direction
/// in the plane, on which the hinge (the centre) lies, known to `direction_sd`. The side is not
/// assumed: the centre may lie along +`direction` or -`direction`, and the fit decides.
struct CirclePrior {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  ///< measured point on the circle [m]
  /// Standard deviation of each coordinate of `point` [m]; 0 = the point is exact.
  double point_sd = 0.0;
  /// Direction from `point` toward the centre, up to sign (need not be unit; must be non-zero).
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
  double direction_sd = 0.0;  ///< standard deviation of that direction's angle [rad], > 0
  /// The direction an observer faces (e.g. from the robot into the door), used only to name the
  /// side: `left` when the centre lies counter-clockwise of it. Need not be unit; non-zero.
  Eigen::Vector2d facing = Eigen::Vector2d::UnitY();
};

/// \brief A maximum a posteriori circle through a known point with a direction prior.
struct PriorCircleFit {
  CircleFit circle;  ///< centre, radius, rms, covariance of (centre x, centre y, radius)
  /// Signed distance from the (estimated) latch point to the centre along the prior's unit
  /// direction [m]: positive when the centre lies along +`CirclePrior::direction`.
  double signed_radius = 0.0;
  double angle = 0.0;  ///< MAP angle of the direction from the latch point to the centre [rad]
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  ///< MAP latch point on the circle [m]
  HingeSide side = HingeSide::left;  ///< which side of the latch point the centre lies
  /// How sure the side is: |signed_radius| over its standard deviation (dimensionless).
  double side_sigmas = 0.0;
  double prior_residual = 0.0;  ///< (angle - prior angle) / direction_sd at the solution
};

/// \brief Which information criterion penalises extra polynomial terms.
enum class OrderCriterion {
  bic,                 ///< Bayesian (Schwarz): n ln(RSS/n) + p ln n
  aicc,                ///< Akaike, small-sample corrected: n ln(RSS/n) + 2p + 2p(p+1)/(n-p-1)
  adjusted_r_squared,  ///< 1 - (1-R²)(n-1)/(n-p), larger is better
};

/// \brief Why the order escalation stopped where it did.
enum class OrderReason {
  threshold_reached,  ///< R² reached the threshold at an order the penalty accepted
  penalty_stopped,    ///< more terms no longer improved the criterion: they would fit noise
  max_order_reached,  ///< the order limit came first; returns the best order by the criterion
  data_limited,       ///< too few (distinct) points for a higher order
  fixed,              ///< the order was given (`fit_polynomial` with a fixed order)
};

/// \brief Short name of an order reason, for messages and logs.
constexpr const char* to_string(OrderReason reason) noexcept {
  switch (reason) {
    case OrderReason::threshold_reached:
      return "threshold_reached";
    case OrderReason::penalty_stopped:
      return "penalty_stopped";
    case OrderReason::max_order_reached:
      return "max_order_reached";
    case OrderReason::data_limited:
      return "data_limited";
    case OrderReason::fixed:
      return "fixed";
  }
  return "unknown";
}

/// \brief Settings of the polynomial order escalation (thesis future work 7.2.2.3.1).
struct PolynomialOptions {
  int min_order = 1;  ///< first order tried (>= 0)
  int max_order = 8;  ///< last order tried (>= min_order)
  /// Stop once R² reaches this (0 < threshold <= 1). The default 1 leaves the order to the
  /// criterion: a high R² says little when y is dominated by a low-order term (y = 10x + 0.3x³
  /// with a 6-sigma cubic term has R² = 0.9999 at order 1), so a lower threshold can stop
  /// before a significant term. Set one (e.g. 0.999) only to cap the order for a known purpose.
  double r_squared_threshold = 1.0;
  /// The penalty for extra terms. BIC is the default: on a noisy cubic (100 trials) it chose
  /// order 3 in 94, while adjusted R² chose order 5 or more in 23 (it penalises too little).
  OrderCriterion criterion = OrderCriterion::bic;
  /// Orders tried past the best one before giving up on improvement (>= 1); 2 lets an odd or
  /// even shape skip one order whose term is ~zero.
  int patience = 2;
};

/// \brief A polynomial y(x) = Σ c_k t^k with t = (x - x_offset) / x_scale (scaled for
/// conditioning).
struct PolynomialFit {
  Eigen::VectorXd coefficients;     ///< c_0 .. c_order in the scaled variable t [unit of y]
  double x_offset = 0.0;            ///< [unit of x]
  double x_scale = 1.0;             ///< [unit of x], > 0
  int order = 0;                    ///< chosen order
  double rms = 0.0;                 ///< RMS of the residuals [unit of y]
  double r_squared = 0.0;           ///< 1 - RSS/TSS (1 when y is constant and fitted exactly)
  double adjusted_r_squared = 0.0;  ///< 1 - (1 - R²)(n - 1)/(n - p)
  double bic = 0.0;                 ///< n ln(RSS/n) + p ln n (RSS floored to avoid -inf)
  double aicc = 0.0;                ///< n ln(RSS/n) + 2p + 2p(p+1)/(n-p-1)
  double sigma = 0.0;               ///< residual standard deviation sqrt(RSS/(n-p)) [unit of y]
  double dof = 0.0;                 ///< degrees of freedom of `sigma`, n - p
  Eigen::MatrixXd covariance;       ///< covariance of `coefficients`
  OrderReason reason = OrderReason::fixed;  ///< why this order
  std::string explanation;                  ///< the same, for a person, with the figures
  std::size_t count = 0;                    ///< number of points

  /// \brief y at `x`.
  [[nodiscard]] double operator()(double x) const noexcept;

  /// \brief Standard deviation of the fitted curve at `x` (from `covariance`) [unit of y].
  [[nodiscard]] double standard_error(double x) const;

  /// \brief Half-width of the two-sided confidence interval of the curve at `x`:
  /// `interval_factor(probability, dof) · standard_error(x)` (Student's t, since `sigma` is
  /// estimated from n - p residuals; with 6 points and a line, 95 % needs 2.78 standard errors,
  /// not 1.96) [unit of y].
  /// \param[in] x           where [unit of x]
  /// \param[in] probability coverage, 0 < probability < 1 (e.g. 0.95)
  [[nodiscard]] double confidence_half_width(double x, double probability) const;

  /// \brief The coefficients of powers of x itself, a_0 .. a_order (worse conditioned).
  [[nodiscard]] Eigen::VectorXd power_coefficients() const;
};

namespace detail {

/// Formats a number for error messages ("1.23e-07").
inline std::string fit_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return std::string(buf);
}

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
                        std::string(what) + ": weight " + std::to_string(i) + " = " + fit_num(w) +
                            " (weights must be finite and >= 0)");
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
                          fit_num(largest_coordinate) +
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
                                            fit_num(spread) + " m <= coincident_tolerance " +
                                            fit_num(tolerance) + " m)");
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

/// Geometric residuals |p_i - c| - r and their Jacobian with respect to (cx, cy, r).
template <class = void>
void circle_residuals(std::span<const Eigen::Vector2d> points,
                      const Eigen::Vector2d& c,
                      double r,
                      Eigen::VectorXd& d,
                      Eigen::MatrixXd& J) {
  const auto n = static_cast<Eigen::Index>(points.size());
  d.resize(n);
  J.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d v = points[static_cast<std::size_t>(i)] - c;
    const double rho = v.norm();
    d(i) = rho - r;
    // A point at the centre has no radial direction; any unit vector is a valid subgradient.
    const Eigen::Vector2d u = rho > 0.0 ? Eigen::Vector2d(v / rho) : Eigen::Vector2d::UnitX();
    J(i, 0) = -u.x();
    J(i, 1) = -u.y();
    J(i, 2) = -1.0;
  }
}

/// Algebraic circle A z + B x + C y + D = 0 (z = x² + y²) to centre and radius.
inline bool algebraic_to_circle(const Eigen::Vector4d& a, Eigen::Vector2d& centre, double& radius) {
  const double disc = a(1) * a(1) + a(2) * a(2) - 4.0 * a(0) * a(3);
  if (!(std::abs(a(0)) > 0.0) || !(disc > 0.0)) {
    return false;
  }
  centre = Eigen::Vector2d(-a(1), -a(2)) / (2.0 * a(0));
  radius = std::sqrt(disc) / (2.0 * std::abs(a(0)));
  return centre.allFinite() && std::isfinite(radius);
}

/// Pratt and Hyper: minimise aᵀMa subject to aᵀNa = 1 through the SVD of the data matrix
/// X = U S Vᵀ, Y = V S Vᵀ, the eigenvector b of Y N⁻¹ Y with the smallest positive eigenvalue and
/// a = Y⁻¹ b (Chernov's PrattSVD/HyperSVD; Al-Sharadqah and Chernov 2009, section 7).
template <class = void>
Eigen::Vector4d constrained_algebraic(const Eigen::MatrixXd& X, const Eigen::Matrix4d& Ninv) {
  // Three points give a 3 x 4 matrix; a zero row leaves XᵀX unchanged and gives four singular
  // values.
  Eigen::MatrixXd Xp = Eigen::MatrixXd::Zero(std::max<Eigen::Index>(X.rows(), 4), 4);
  Xp.topRows(X.rows()) = X;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Xp, Eigen::ComputeThinV);
  const Eigen::Vector4d s = svd.singularValues();
  const Eigen::Matrix4d V = svd.matrixV();
  if (s(3) < 1e-12 * s(0)) {
    return V.col(3);  // the points lie exactly on a circle: the null vector is the answer
  }
  const Eigen::Matrix4d Y = V * s.asDiagonal() * V.transpose();
  const Eigen::Matrix4d K = Y * Ninv * Y;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(0.5 * (K + K.transpose()));
  Eigen::Index pick = 1;  // N has exactly one negative eigenvalue, so this is the least positive
  for (Eigen::Index k = 0; k < 4; ++k) {
    if (eig.eigenvalues()(k) > 0.0) {
      pick = k;
      break;
    }
  }
  const Eigen::Vector4d b = eig.eigenvectors().col(pick);
  return V * (s.cwiseInverse().asDiagonal() * (V.transpose() * b));
}

/// Algebraic circle fit of centred, scaled points u_i (RMS distance 1 from the origin).
template <class = void>
bool algebraic_circle(const std::vector<Eigen::Vector2d>& u,
                      CircleMethod method,
                      Eigen::Vector2d& centre,
                      double& radius) {
  const auto n = static_cast<Eigen::Index>(u.size());
  Eigen::MatrixXd X(n, 4);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = u[static_cast<std::size_t>(i)];
    X(i, 0) = p.squaredNorm();
    X(i, 1) = p.x();
    X(i, 2) = p.y();
    X(i, 3) = 1.0;
  }
  Eigen::Vector4d a = Eigen::Vector4d::Zero();
  switch (method) {
    case CircleMethod::kasa: {
      // A = 1: least squares B x + C y + D = -z.
      const Eigen::Vector3d bcd = X.rightCols<3>().colPivHouseholderQr().solve(-X.col(0));
      a << 1.0, bcd;
      break;
    }
    case CircleMethod::pratt: {
      Eigen::Matrix4d Ninv = Eigen::Matrix4d::Zero();  // inverse of Pratt's B²+C²-4AD form
      Ninv(0, 3) = Ninv(3, 0) = -0.5;
      Ninv(1, 1) = Ninv(2, 2) = 1.0;
      a = constrained_algebraic(X, Ninv);
      break;
    }
    case CircleMethod::taubin: {
      // Centred data: D = -mean(z) A; with A' = 2 sqrt(mean z) A the constraint is |(A',B,C)| = 1,
      // so the answer is the last right singular vector of [(z - z̄)/(2 sqrt z̄), x, y].
      const double zmean = X.col(0).mean();
      Eigen::MatrixXd Z(n, 3);
      Z.col(0) = (X.col(0).array() - zmean) / (2.0 * std::sqrt(zmean));
      Z.col(1) = X.col(1);
      Z.col(2) = X.col(2);
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Z, Eigen::ComputeThinV);
      const Eigen::Vector3d v = svd.matrixV().col(2);
      const double A = v(0) / (2.0 * std::sqrt(zmean));
      a << A, v(1), v(2), -zmean * A;
      break;
    }
    case CircleMethod::hyper:
    case CircleMethod::geometric: {
      // Hyper's constraint matrix for centred data is [[8z̄,0,0,2],[0,1,0,0],[0,0,1,0],[2,0,0,0]].
      const double zmean = X.col(0).mean();
      Eigen::Matrix4d Ninv = Eigen::Matrix4d::Zero();
      Ninv(0, 3) = Ninv(3, 0) = 0.5;
      Ninv(1, 1) = Ninv(2, 2) = 1.0;
      Ninv(3, 3) = -2.0 * zmean;
      a = constrained_algebraic(X, Ninv);
      break;
    }
  }
  return algebraic_to_circle(a, centre, radius);
}

/// Levenberg-Marquardt on the geometric residuals, in scaled coordinates (spread 1).
/// Returns the number of iterations, or -1 when not converged, -2 when the radius ran away.
template <class = void>
int geometric_circle(const std::vector<Eigen::Vector2d>& u,
                     Eigen::Vector2d& centre,
                     double& radius,
                     const CircleFitOptions& options) {
  Eigen::VectorXd d;
  Eigen::MatrixXd J;
  circle_residuals(u, centre, radius, d, J);
  double cost = d.squaredNorm();
  double lambda = 1e-3;
  for (int iter = 1; iter <= options.max_iterations; ++iter) {
    const Eigen::Matrix3d H = J.transpose() * J;
    const Eigen::Vector3d g = J.transpose() * d;
    bool accepted = false;
    while (!accepted) {
      Eigen::Matrix3d Hl = H;
      Hl.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      const Eigen::Vector3d step = Hl.ldlt().solve(-g);
      const Eigen::Vector2d c_new = centre + step.head<2>();
      const double r_new = radius + step(2);
      Eigen::VectorXd d_new;
      Eigen::MatrixXd J_new;
      circle_residuals(u, c_new, r_new, d_new, J_new);
      const double cost_new = d_new.squaredNorm();
      if (step.allFinite() && r_new > 0.0 && cost_new <= cost) {
        accepted = true;
        centre = c_new;
        radius = r_new;
        d = std::move(d_new);
        J = std::move(J_new);
        const bool small = step.norm() <= options.step_tolerance * (1.0 + radius);
        const bool flat = cost - cost_new <= 1e-15 * cost;
        cost = cost_new;
        lambda = std::max(lambda * 0.1, 1e-12);
        if (radius > options.max_radius_ratio) {
          return -2;
        }
        if (small || flat) {
          return iter;
        }
      } else {
        lambda *= 10.0;
        if (lambda > 1e12) {
          return iter;  // no descent left at machine precision: this is the minimum
        }
      }
    }
  }
  return -1;
}

/// Fills rms, sigma and covariance of a 2-D circle from its geometric residuals.
template <class = void>
Status circle_statistics(std::span<const Eigen::Vector2d> points, CircleFit& fit, double point_sd) {
  Eigen::VectorXd d;
  Eigen::MatrixXd J;
  circle_residuals(points, fit.centre, fit.radius, d, J);
  const double n = static_cast<double>(points.size());
  const double rss = d.squaredNorm();
  fit.rms = std::sqrt(rss / n);
  const double var = fit_variance(point_sd, rss, n - 3.0);
  fit.sigma = std::sqrt(var);
  // SVD of J itself rather than of JᵀJ: near-straight arcs have huge but honest covariances
  // that squaring the condition number would lose.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(2) > 1e-10 * s(0))) {
    return make_error(Errc::ill_conditioned,
                      "circle fit: the residual Jacobian is singular (smallest/largest singular "
                      "value " +
                          fit_num(s(2) / s(0)) +
                          " <= 1e-10); centre and radius are not determined");
  }
  const Eigen::Matrix3d Vs = svd.matrixV() * s.cwiseInverse().asDiagonal();
  fit.covariance = var * Vs * Vs.transpose();
  fit.covariance = 0.5 * (fit.covariance + fit.covariance.transpose()).eval();
  return {};
}

}  // namespace detail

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
template <class = void>
Expected<Line2Fit> fit_line(std::span<const Eigen::Vector2d> points,
                            std::span<const double> weights = {},
                            const FitOptions& options = {}) {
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
                          detail::fit_num(gap) + " < singular_ratio_threshold " +
                          detail::fit_num(options.singular_ratio_threshold) + ")");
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
template <class = void>
Expected<Line3Fit> fit_line(std::span<const Eigen::Vector3d> points,
                            std::span<const double> weights = {},
                            const FitOptions& options = {}) {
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
                          detail::fit_num(gap) + " < singular_ratio_threshold " +
                          detail::fit_num(options.singular_ratio_threshold) + ")");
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
template <class = void>
Expected<PlaneFit> fit_plane(std::span<const Eigen::Vector3d> points,
                             std::span<const double> weights = {},
                             const FitOptions& options = {}) {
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
    return make_error(
        Errc::degenerate,
        std::string(what) + ": the points are collinear (s2/s1 = " + detail::fit_num(ratio) +
            " < singular_ratio_threshold " + detail::fit_num(options.singular_ratio_threshold) +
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

/// \brief Circle in 2-D by the chosen method (see the file's guide for which to use).
///
/// The points are centred on their centroid and scaled to unit RMS spread before any algebra
/// (every method here is invariant to translation, rotation and scale). The algebraic methods
/// follow Chernov's SVD-based codes (Al-Sharadqah and Chernov, "Error analysis for circle fitting
/// algorithms", Electron. J. Stat. 3, 2009); `geometric` runs Levenberg-Marquardt on the
/// orthogonal distances |p_i - c| - r from the `hyper` solution. Every result carries the
/// geometric residual RMS and the first-order covariance sigma² (JᵀJ)⁻¹ at its estimate,
/// sigma² = Σ d_i²/(n - 3) unless `options.point_sd` is given.
/// \param[in] points the points [m]: >= 3 (>= 4 when `options.point_sd` is 0)
/// \param[in] method the estimator
/// \param[in] options tolerances, LM limits and known noise
/// \return the circle, or an error: `not_finite` (index given), `invalid_argument` (bad options),
///   `too_few_samples`, `degenerate` (coincident: RMS spread vs `coincident_tolerance`; collinear:
///   s_2/s_1 of the centred points vs `collinear_ratio`; effectively straight: radius / RMS spread
///   vs `max_radius_ratio`), `not_converged` (LM hit `max_iterations`), `ill_conditioned` (the
///   residual Jacobian's smallest/largest singular value <= 1e-10).
template <class = void>
Expected<CircleFit> fit_circle(std::span<const Eigen::Vector2d> points,
                               CircleMethod method = CircleMethod::geometric,
                               const CircleFitOptions& options = {}) {
  const std::string what = std::string("circle fit (") + to_string(method) + ")";
  if (!(std::isfinite(options.point_sd) && options.point_sd >= 0.0) ||
      !(options.coincident_tolerance >= 0.0) || !(options.collinear_ratio >= 0.0) ||
      !(options.max_radius_ratio > 1.0) || options.max_iterations < 1 ||
      !(options.step_tolerance > 0.0)) {
    return make_error(Errc::invalid_argument,
                      what +
                          ": options need point_sd >= 0, coincident_tolerance >= 0, "
                          "collinear_ratio >= 0, max_radius_ratio > 1, max_iterations >= 1, "
                          "step_tolerance > 0");
  }
  auto m = detail::fit_moments<2>(points, {}, what.c_str());
  if (!m) {
    return m.error();
  }
  if (Status s = detail::check_fit_count(m->count, 3, 3, 1, options.point_sd, what.c_str()); !s) {
    return s.error();
  }
  if (Status s = detail::check_spread(*m, options.coincident_tolerance, what.c_str()); !s) {
    return s.error();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;  // closed form (see isolate_collision)
  eig.computeDirect(m->scatter);
  const double ratio =
      std::sqrt(std::max(0.0, eig.eigenvalues()(0))) / std::sqrt(eig.eigenvalues()(1));
  if (!(ratio >= options.collinear_ratio)) {
    return make_error(Errc::degenerate,
                      what + ": the points are collinear (s2/s1 = " + detail::fit_num(ratio) +
                          " < collinear_ratio " + detail::fit_num(options.collinear_ratio) + ")");
  }
  const double scale = std::sqrt(m->scatter.trace() / m->weight_sum);
  std::vector<Eigen::Vector2d> u(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    u[i] = (points[i] - m->centroid) / scale;
  }
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  double r = 0.0;
  const CircleMethod algebraic = method == CircleMethod::geometric ? CircleMethod::hyper : method;
  const bool ok = detail::algebraic_circle(u, algebraic, c, r);
  if (!ok || !(r <= options.max_radius_ratio)) {
    return make_error(Errc::degenerate,
                      what + ": the points are effectively straight (radius / RMS spread = " +
                          (ok ? detail::fit_num(r) : std::string("inf")) + " > max_radius_ratio " +
                          detail::fit_num(options.max_radius_ratio) + ")");
  }
  int iterations = 0;
  if (method == CircleMethod::geometric) {
    iterations = detail::geometric_circle(u, c, r, options);
    if (iterations == -2) {
      return make_error(Errc::degenerate,
                        what + ": the orthogonal-distance fit ran to radius / RMS spread = " +
                            detail::fit_num(r) + " > max_radius_ratio " +
                            detail::fit_num(options.max_radius_ratio) +
                            "; the points are effectively straight");
    }
    if (iterations < 0) {
      return make_error(Errc::not_converged, what + ": Levenberg-Marquardt did not converge in " +
                                                 std::to_string(options.max_iterations) +
                                                 " iterations");
    }
  }
  CircleFit fit;
  fit.centre = m->centroid + scale * c;
  fit.radius = scale * r;
  fit.method = method;
  fit.iterations = iterations;
  fit.count = m->count;
  if (Status s = detail::circle_statistics(points, fit, options.point_sd); !s) {
    return s.error();
  }
  return fit;
}

/// \brief Circle in 3-D: `fit_plane` first, then the 2-D `fit_circle` of the points projected
/// into the plane's `basis`.
///
/// `centre_covariance` = B Σ_c Bᵀ + var_n n nᵀ with Σ_c the in-plane centre covariance,
/// B the plane basis and var_n = var(offset) + Σ_k var(tilt_k) x_k² the plane's uncertainty at
/// the centre's in-plane coordinates x_k.
/// \param[in] points the points [m]: >= 3 (>= 4 when `options.point_sd` is 0)
/// \param[in] method the 2-D estimator used in the plane
/// \param[in] options as for the 2-D fit; `collinear_ratio` also guards the plane fit
/// \return the circle, or the errors of `fit_plane` and the 2-D `fit_circle`.
template <class = void>
Expected<Circle3Fit> fit_circle(std::span<const Eigen::Vector3d> points,
                                CircleMethod method = CircleMethod::geometric,
                                const CircleFitOptions& options = {}) {
  FitOptions plane_options;
  plane_options.point_sd = options.point_sd;
  plane_options.coincident_tolerance = options.coincident_tolerance;
  plane_options.singular_ratio_threshold = std::min(options.collinear_ratio, 0.5);
  auto plane = fit_plane(points, {}, plane_options);
  if (!plane) {
    return Error{plane.code(), "3-D circle fit: " + plane.error().message};
  }
  std::vector<Eigen::Vector2d> q(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    q[i] = plane->basis.transpose() * (points[i] - plane->point);
  }
  auto circle = fit_circle(q, method, options);
  if (!circle) {
    return Error{circle.code(), "3-D circle fit: " + circle.error().message};
  }
  Circle3Fit fit;
  fit.plane = *plane;
  fit.in_plane = *circle;
  fit.normal = plane->normal;
  fit.radius = circle->radius;
  fit.centre = plane->point + plane->basis * circle->centre;
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double h = plane->signed_distance(points[i]);
    const double d = (q[i] - circle->centre).norm() - circle->radius;
    sum += h * h + d * d;
  }
  fit.rms = std::sqrt(sum / static_cast<double>(points.size()));
  const Eigen::Vector2d x = circle->centre;
  const double var_n = plane->covariance(0, 0) + plane->covariance(1, 1) * x(0) * x(0) +
                       plane->covariance(2, 2) * x(1) * x(1);
  fit.centre_covariance = plane->basis * circle->centre_covariance() * plane->basis.transpose() +
                          var_n * plane->normal * plane->normal.transpose();
  return fit;
}

namespace detail {

/// The prior fit's unknowns: signed curvature κ [1/m], angle φ [rad], latch offset δ [m].
struct PriorState {
  double kappa = 0.0;
  double phi = 0.0;
  Eigen::Vector2d delta = Eigen::Vector2d::Zero();
};

/// Residual vector and Jacobian of the prior fit (see `fit_circle_with_prior`).
template <class = void>
void prior_residuals(std::span<const Eigen::Vector2d> points,
                     const CirclePrior& prior,
                     double phi0,
                     double sigma_p,
                     const PriorState& x,
                     bool free_point,
                     Eigen::VectorXd& e,
                     Eigen::MatrixXd& J) {
  const auto n = static_cast<Eigen::Index>(points.size());
  const Eigen::Index np = free_point ? 4 : 2;
  const Eigen::Index m = n + 1 + (free_point ? 2 : 0);
  e.resize(m);
  J.setZero(m, np);
  const Eigen::Vector2d u(std::cos(x.phi), std::sin(x.phi));
  const Eigen::Vector2d u_perp(-u.y(), u.x());
  const Eigen::Vector2d p0 = prior.point + x.delta;
  for (Eigen::Index i = 0; i < n; ++i) {
    // Signed distance to the circle through p0 with centre p0 + u/κ, in a form that stays smooth
    // through κ = 0 (a straight line): e = N/(1 + D), N = κ|q|² - 2 q·u, D = |u - κ q|.
    const Eigen::Vector2d q = points[static_cast<std::size_t>(i)] - p0;
    const double qq = q.squaredNorm();
    const double N = x.kappa * qq - 2.0 * q.dot(u);
    const double D = std::max((u - x.kappa * q).norm(), 1e-300);
    const double a = 1.0 / (1.0 + D) - x.kappa * N / (2.0 * D * (1.0 + D) * (1.0 + D));
    e(i) = N / (1.0 + D) / sigma_p;
    J(i, 0) = (qq * a - N * N / (2.0 * D * (1.0 + D) * (1.0 + D))) / sigma_p;
    J(i, 1) = a * (-2.0 * q.dot(u_perp)) / sigma_p;
    if (free_point) {
      const Eigen::Vector2d dN_dq = 2.0 * x.kappa * q - 2.0 * u;
      J(i, 2) = -a * dN_dq.x() / sigma_p;
      J(i, 3) = -a * dN_dq.y() / sigma_p;
    }
  }
  const double dphi = std::remainder(x.phi - phi0, 2.0 * std::numbers::pi);
  e(n) = dphi / prior.direction_sd;
  J(n, 1) = 1.0 / prior.direction_sd;
  if (free_point) {
    e(n + 1) = x.delta.x() / prior.point_sd;
    e(n + 2) = x.delta.y() / prior.point_sd;
    J(n + 1, 2) = 1.0 / prior.point_sd;
    J(n + 2, 3) = 1.0 / prior.point_sd;
  }
}

/// Levenberg-Marquardt for the prior fit; returns iterations or -1 when not converged.
template <class = void>
int prior_lm(std::span<const Eigen::Vector2d> points,
             const CirclePrior& prior,
             double phi0,
             double sigma_p,
             double length,
             bool free_point,
             PriorState& x,
             const CircleFitOptions& options) {
  Eigen::VectorXd e;
  Eigen::MatrixXd J;
  prior_residuals(points, prior, phi0, sigma_p, x, free_point, e, J);
  double cost = e.squaredNorm();
  double lambda = 1e-3;
  for (int iter = 1; iter <= options.max_iterations; ++iter) {
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * e;
    bool accepted = false;
    while (!accepted) {
      Eigen::MatrixXd Hl = H;
      Hl.diagonal() += lambda * H.diagonal().cwiseMax(1e-300);
      const Eigen::VectorXd step = Hl.ldlt().solve(-g);
      PriorState x_new = x;
      x_new.kappa += step(0);
      x_new.phi += step(1);
      if (free_point) {
        x_new.delta += step.tail<2>();
      }
      Eigen::VectorXd e_new;
      Eigen::MatrixXd J_new;
      prior_residuals(points, prior, phi0, sigma_p, x_new, free_point, e_new, J_new);
      const double cost_new = e_new.squaredNorm();
      if (step.allFinite() && cost_new <= cost) {
        accepted = true;
        x = x_new;
        e = std::move(e_new);
        J = std::move(J_new);
        // Step size as a length: curvature times length², angle times length, offsets.
        double size = std::abs(step(0)) * length * length + std::abs(step(1)) * length;
        if (free_point) {
          size += step.tail<2>().norm();
        }
        const bool flat = cost - cost_new <= 1e-15 * cost;
        cost = cost_new;
        lambda = std::max(lambda * 0.1, 1e-12);
        if (size <= options.step_tolerance * length || flat) {
          return iter;
        }
      } else {
        lambda *= 10.0;
        if (lambda > 1e12) {
          return iter;
        }
      }
    }
  }
  return -1;
}

}  // namespace detail

/// \brief Maximum a posteriori circle through a known point with a Gaussian prior on the
/// direction from that point to the centre: the door's hinge from a few degrees of opening.
///
/// Model (cabinet demonstration, step 4, where the hand pulls the door ajar): the latch was held at
/// p0 = `prior.point` + δ; the centre is c = p0 + u(φ)/κ with u(φ) = (cos φ, sin φ) and signed
/// curvature κ (κ > 0: centre along +u, κ < 0: along -u; κ = 0 is a straight path, so nearly
/// straight data are handled smoothly). Unknowns (κ, φ) and, when `prior.point_sd > 0`, δ.
/// Residuals: e_i = (signed distance of p_i from the circle)/σ_p for the data,
/// (φ - φ0)/`direction_sd` for the prior (φ0 = angle of `prior.direction`, taken mod π so the
/// side is not assumed), δ/`point_sd` for the latch measurement. Solved by Levenberg-Marquardt
/// from φ = φ0, δ = 0 and the small-curvature algebraic κ = 2 Σ|q|²(q·u)/Σ|q|⁴; the covariance is
/// the inverse of the posterior Gauss-Newton Hessian JᵀJ mapped to (centre, radius).
/// σ_p is `options.point_sd` when given, else estimated from the data residuals with n - 2
/// degrees of freedom and the fit repeated (up to 5 times, until σ_p changes by < 1 %).
/// Do not repeat p0's measurement among `points` (it would count twice).
///
/// \code
/// // Hand positions while pulling the door ajar, in the Global x-y plane [m]; the first is where
/// // the hand took the latch. The door face (touched in step 2) runs along face_x.
/// forcesense::CirclePrior prior;
/// prior.point = path.front();
/// prior.point_sd = 0.5e-3;                                // as the other hand positions
/// prior.direction = face_x;                               // the hinge lies on the face line
/// prior.direction_sd = forcesense::units::from_deg(0.3);  // how well the face is known
/// prior.facing = -face_normal;                            // from the robot into the door
/// const auto hinge = forcesense::fit_circle_with_prior(
///     std::span<const Eigen::Vector2d>(path).subspan(1), prior);
/// if (hinge && hinge->side_sigmas > 3.0) {
///   // hinge->circle.centre, .radius, .covariance; hinge->side is left or right
/// }
/// \endcode
///
/// `side` is `left` when the centre lies counter-clockwise of `prior.facing` (cross product > 0,
/// seen from +z of the fitting plane); `side_sigmas` = |κ|/sd(κ) says how sure that is (the
/// data must curve visibly for the side to be known; below ~3 treat it as unknown).
/// \param[in] points the arc points [m], p0 excluded: >= 2 (>= 3 when `options.point_sd` is 0)
/// \param[in] prior the latch point, the centre direction up to sign, their uncertainties, and
///   the facing direction that names the side
/// \param[in] options known noise, tolerances and LM limits (as for `fit_circle`)
/// \return the fit, or an error: `not_finite`, `invalid_argument` (direction or facing zero,
///   `direction_sd` <= 0, `prior.point_sd` < 0, bad options), `too_few_samples`, `degenerate`
///   (every point within `coincident_tolerance` of p0; or the path is effectively straight:
///   radius / RMS distance of the points from p0 above `max_radius_ratio`), `not_converged`,
///   `ill_conditioned` (the posterior Jacobian's smallest/largest singular value <= 1e-10).
template <class = void>
Expected<PriorCircleFit> fit_circle_with_prior(std::span<const Eigen::Vector2d> points,
                                               const CirclePrior& prior,
                                               const CircleFitOptions& options = {}) {
  const std::string what = "circle fit with prior";
  if (!prior.point.allFinite() || !prior.direction.allFinite() || !prior.facing.allFinite() ||
      !std::isfinite(prior.direction_sd) || !std::isfinite(prior.point_sd)) {
    return make_error(Errc::not_finite, what + ": the prior holds NaN or Inf");
  }
  if (!(prior.direction.norm() > 0.0) || !(prior.facing.norm() > 0.0) ||
      !(prior.direction_sd > 0.0) || !(prior.point_sd >= 0.0) ||
      !(std::isfinite(options.point_sd) && options.point_sd >= 0.0) ||
      !(options.max_radius_ratio > 1.0) || options.max_iterations < 1 ||
      !(options.step_tolerance > 0.0)) {
    return make_error(Errc::invalid_argument,
                      what +
                          ": needs non-zero direction and facing, direction_sd > 0, "
                          "point_sd >= 0, and valid options");
  }
  auto m = detail::fit_moments<2>(points, {}, what.c_str());
  if (!m) {
    return m.error();
  }
  if (Status s = detail::check_fit_count(m->count, 2, 2, 1, options.point_sd, what.c_str()); !s) {
    return s.error();
  }
  double length2 = 0.0;
  for (const auto& p : points) {
    length2 += (p - prior.point).squaredNorm();
  }
  const double length = std::sqrt(length2 / static_cast<double>(points.size()));
  if (!(length > options.coincident_tolerance)) {
    return make_error(Errc::degenerate,
                      what + ": the points coincide with the latch point (RMS distance " +
                          detail::fit_num(length) + " m <= coincident_tolerance " +
                          detail::fit_num(options.coincident_tolerance) + " m)");
  }
  const double phi0 = std::atan2(prior.direction.y(), prior.direction.x());
  const bool free_point = prior.point_sd > 0.0;
  detail::PriorState x;
  x.phi = phi0;
  {
    const Eigen::Vector2d u(std::cos(phi0), std::sin(phi0));
    double num = 0.0;
    double den = 0.0;
    for (const auto& p : points) {
      const Eigen::Vector2d q = p - prior.point;
      num += 2.0 * q.squaredNorm() * q.dot(u);
      den += q.squaredNorm() * q.squaredNorm();
    }
    x.kappa = num / den;
  }
  const detail::PriorState start = x;
  const auto n_points = static_cast<Eigen::Index>(points.size());
  const double n = static_cast<double>(points.size());
  const bool estimate = !(options.point_sd > 0.0);
  // Starting σ_p small makes the first pass a data-dominated fit, whose residuals then give σ_p.
  double sigma_p = estimate ? 1e-3 * length : options.point_sd;
  int iterations = 0;
  Eigen::VectorXd e;
  Eigen::MatrixXd J;
  for (int pass = 0; pass < (estimate ? 6 : 1); ++pass) {
    x = start;
    iterations = detail::prior_lm(points, prior, phi0, sigma_p, length, free_point, x, options);
    if (iterations < 0) {
      return make_error(Errc::not_converged, what + ": Levenberg-Marquardt did not converge in " +
                                                 std::to_string(options.max_iterations) +
                                                 " iterations");
    }
    detail::prior_residuals(points, prior, phi0, sigma_p, x, free_point, e, J);
    if (!estimate) {
      break;
    }
    const double next = sigma_p * e.head(n_points).norm() / std::sqrt(n - 2.0);
    if (!(next > 0.0) || std::abs(next - sigma_p) <= 0.01 * sigma_p) {
      break;  // self-consistent (or an exact fit, where the prior alone sets the spread)
    }
    sigma_p = next;
  }
  const double radius = 1.0 / std::abs(x.kappa);
  if (!(radius <= options.max_radius_ratio * length)) {
    return make_error(
        Errc::degenerate,
        what +
            ": the path is effectively straight (radius / RMS distance from the "
            "latch point = " +
            (std::isfinite(radius) ? detail::fit_num(radius / length) : std::string("inf")) +
            " > max_radius_ratio " + detail::fit_num(options.max_radius_ratio) + ")");
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv(sv.size() - 1) > 1e-10 * sv(0))) {
    return make_error(Errc::ill_conditioned,
                      what +
                          ": the posterior Jacobian is singular (smallest/largest singular "
                          "value " +
                          detail::fit_num(sv(sv.size() - 1) / sv(0)) + " <= 1e-10)");
  }
  const Eigen::MatrixXd Vs = svd.matrixV() * sv.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd P = Vs * Vs.transpose();  // posterior covariance of (κ, φ[, δ])
  const Eigen::Vector2d u(std::cos(x.phi), std::sin(x.phi));
  const Eigen::Vector2d u_perp(-u.y(), u.x());
  // (cx, cy, r) as functions of (κ, φ, δ).
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3, P.rows());
  G.block<2, 1>(0, 0) = -u / (x.kappa * x.kappa);
  G.block<2, 1>(0, 1) = u_perp / x.kappa;
  G(2, 0) = -(x.kappa > 0.0 ? 1.0 : -1.0) / (x.kappa * x.kappa);
  if (free_point) {
    G.block<2, 2>(0, 2) = Eigen::Matrix2d::Identity();
  }
  PriorCircleFit fit;
  fit.point = prior.point + x.delta;
  fit.circle.centre = fit.point + u / x.kappa;
  fit.circle.radius = radius;
  fit.circle.method = CircleMethod::geometric;
  fit.circle.iterations = iterations;
  fit.circle.count = m->count;
  fit.circle.sigma = sigma_p;
  double rss = 0.0;
  for (const auto& p : points) {
    const double d = (p - fit.circle.centre).norm() - radius;
    rss += d * d;
  }
  fit.circle.rms = std::sqrt(rss / n);
  fit.circle.covariance = G * P * G.transpose();
  fit.circle.covariance = 0.5 * (fit.circle.covariance + fit.circle.covariance.transpose()).eval();
  const Eigen::Vector2d u0(std::cos(phi0), std::sin(phi0));
  fit.signed_radius = (fit.circle.centre - fit.point).dot(u0) > 0.0 ? radius : -radius;
  fit.angle = x.phi;
  const Eigen::Vector2d to_centre = fit.circle.centre - fit.point;
  const double cross = prior.facing.x() * to_centre.y() - prior.facing.y() * to_centre.x();
  fit.side = cross > 0.0 ? HingeSide::left : HingeSide::right;
  fit.side_sigmas = std::abs(x.kappa) / std::sqrt(std::max(P(0, 0), 1e-300));
  fit.prior_residual = std::remainder(x.phi - phi0, 2.0 * std::numbers::pi) / prior.direction_sd;
  return fit;
}

namespace detail {

/// One least-squares polynomial of order k in the scaled variable t; false when rank-deficient.
template <class = void>
bool polynomial_order(const Eigen::VectorXd& t,
                      const Eigen::VectorXd& y,
                      int order,
                      PolynomialFit& fit) {
  const Eigen::Index n = t.size();
  const Eigen::Index p = order + 1;
  Eigen::MatrixXd V(n, p);
  V.col(0).setOnes();
  for (Eigen::Index k = 1; k < p; ++k) {
    V.col(k) = V.col(k - 1).cwiseProduct(t);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(V);
  if (qr.rank() < p) {
    return false;
  }
  fit.coefficients = qr.solve(y);
  fit.order = order;
  const double rss = (V * fit.coefficients - y).squaredNorm();
  const double mean = y.mean();
  const double tss = (y.array() - mean).square().sum();
  const double nd = static_cast<double>(n);
  const double pd = static_cast<double>(p);
  fit.rms = std::sqrt(rss / nd);
  fit.r_squared = tss > 0.0 ? 1.0 - rss / tss : 1.0;
  fit.adjusted_r_squared = 1.0 - (1.0 - fit.r_squared) * (nd - 1.0) / (nd - pd);
  // Floor the RSS so a noise-free fit gives a very low, finite criterion rather than -inf.
  const double floor = std::max(tss, y.squaredNorm()) * 1e-28 + 1e-300;
  const double ll = nd * std::log(std::max(rss, floor) / nd);
  fit.bic = ll + pd * std::log(nd);
  fit.aicc = ll + 2.0 * pd +
             (nd - pd - 1.0 > 0.0 ? 2.0 * pd * (pd + 1.0) / (nd - pd - 1.0)
                                  : std::numeric_limits<double>::max());
  const double var = rss / (nd - pd);
  fit.sigma = std::sqrt(var);
  fit.dof = nd - pd;
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p);
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd cov_z = var * Rinv * Rinv.transpose();
  const auto& perm = qr.colsPermutation();
  fit.covariance = perm * cov_z * perm.transpose();
  return true;
}

/// R² for a message: "1 - 1.4e-04" near 1, where "%.3g" would print a misleading "1".
inline std::string r_squared_text(double r2) {
  if (r2 >= 0.999 && r2 < 1.0) {
    return "1 - " + fit_num(1.0 - r2);
  }
  return fit_num(r2);
}

/// Criterion value where smaller is better.
inline double order_score(const PolynomialFit& f, OrderCriterion c) {
  switch (c) {
    case OrderCriterion::bic:
      return f.bic;
    case OrderCriterion::aicc:
      return f.aicc;
    case OrderCriterion::adjusted_r_squared:
      return -f.adjusted_r_squared;
  }
  return f.bic;
}

/// Checks x and y and builds the scaled variable.
template <class = void>
Status polynomial_data(std::span<const double> x,
                       std::span<const double> y,
                       Eigen::VectorXd& t,
                       Eigen::VectorXd& yv,
                       double& offset,
                       double& scale) {
  if (x.size() != y.size()) {
    return make_error(Errc::invalid_argument, "polynomial fit: " + std::to_string(x.size()) +
                                                  " x values but " + std::to_string(y.size()) +
                                                  " y values");
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      return make_error(Errc::not_finite,
                        "polynomial fit: sample " + std::to_string(i) + " holds NaN or Inf");
    }
  }
  const auto n = static_cast<Eigen::Index>(x.size());
  t.resize(n);
  yv.resize(n);
  double lo = std::numeric_limits<double>::max();
  double hi = std::numeric_limits<double>::lowest();
  for (std::size_t i = 0; i < x.size(); ++i) {
    lo = std::min(lo, x[i]);
    hi = std::max(hi, x[i]);
  }
  offset = n > 0 ? 0.5 * (lo + hi) : 0.0;
  scale = n > 0 && hi > lo ? 0.5 * (hi - lo) : 1.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    t(i) = (x[static_cast<std::size_t>(i)] - offset) / scale;
    yv(i) = y[static_cast<std::size_t>(i)];
  }
  return {};
}

}  // namespace detail

inline double PolynomialFit::operator()(double x) const noexcept {
  const double t = (x - x_offset) / x_scale;
  double v = 0.0;
  for (Eigen::Index k = coefficients.size() - 1; k >= 0; --k) {
    v = v * t + coefficients(k);
  }
  return v;
}

inline double PolynomialFit::standard_error(double x) const {
  const double t = (x - x_offset) / x_scale;
  Eigen::VectorXd v(coefficients.size());
  double tk = 1.0;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    v(k) = tk;
    tk *= t;
  }
  return std::sqrt(std::max(0.0, v.dot(covariance * v)));
}

inline double PolynomialFit::confidence_half_width(double x, double probability) const {
  return interval_factor(probability, dof) * standard_error(x);
}

inline Eigen::VectorXd PolynomialFit::power_coefficients() const {
  // Σ c_k ((x - o)/s)^k: expand each (x - o)^k binomially.
  const Eigen::Index p = coefficients.size();
  Eigen::VectorXd a = Eigen::VectorXd::Zero(p);
  for (Eigen::Index k = 0; k < p; ++k) {
    const double ck = coefficients(k) / std::pow(x_scale, static_cast<double>(k));
    double binom = 1.0;  // C(k, j)
    for (Eigen::Index j = 0; j <= k; ++j) {
      a(j) += ck * binom * std::pow(-x_offset, static_cast<double>(k - j));
      binom = binom * static_cast<double>(k - j) / static_cast<double>(j + 1);
    }
  }
  return a;
}

/// \brief Polynomial y(x) of a fixed order by least squares (QR of the Vandermonde matrix in the
/// scaled variable t = (x - x_offset)/x_scale, t in [-1, 1]).
/// \param[in] x abscissae [any unit]
/// \param[in] y ordinates [any unit], as many as `x`
/// \param[in] order the polynomial order, >= 0
/// \return the fit (`reason` = `fixed`), or an error: `invalid_argument` (sizes differ, order
///   < 0), `not_finite` (index given), `too_few_samples` (needs order + 2 samples so the noise
///   can be estimated), `degenerate` (fewer distinct x values than order + 1: QR rank),
///   `out_of_range` (finite data so large that the fit's sums overflow).
template <class = void>
Expected<PolynomialFit> fit_polynomial(std::span<const double> x,
                                       std::span<const double> y,
                                       int order) {
  if (order < 0) {
    return make_error(Errc::invalid_argument,
                      "polynomial fit: order " + std::to_string(order) + " < 0");
  }
  Eigen::VectorXd t;
  Eigen::VectorXd yv;
  PolynomialFit fit;
  if (Status s = detail::polynomial_data(x, y, t, yv, fit.x_offset, fit.x_scale); !s) {
    return s.error();
  }
  const auto needed = static_cast<std::size_t>(order) + 2;
  if (x.size() < needed) {
    return make_error(Errc::too_few_samples, "polynomial fit: order " + std::to_string(order) +
                                                 " needs >= " + std::to_string(needed) +
                                                 " samples (one more than its coefficients, "
                                                 "to estimate the noise); got " +
                                                 std::to_string(x.size()));
  }
  if (!detail::polynomial_order(t, yv, order, fit)) {
    return make_error(Errc::degenerate,
                      "polynomial fit: order " + std::to_string(order) +
                          " needs >= " + std::to_string(order + 1) +
                          " distinct x values (the Vandermonde matrix is rank-deficient)");
  }
  if (!fit.coefficients.allFinite() || !std::isfinite(fit.rms) || !std::isfinite(fit.sigma) ||
      !fit.covariance.allFinite()) {
    return make_error(Errc::out_of_range,
                      "polynomial fit: order " + std::to_string(order) +
                          ": the residual sums or coefficients overflow the double range (values "
                          "near 1e154 or beyond); rescale x or y");
  }
  fit.count = x.size();
  fit.reason = OrderReason::fixed;
  fit.explanation =
      "order " + std::to_string(order) + " given; R² = " + detail::r_squared_text(fit.r_squared);
  return fit;
}

/// \brief Polynomial y(x) with order escalation by R² and a penalty (thesis future work
/// 7.2.2.3.1): orders `min_order`, `min_order + 1`, ... are fitted in turn.
///
/// An order becomes the best when it improves the criterion on the best so far (BIC, AICc, or
/// adjusted R²); if its R² also reaches `r_squared_threshold` it is returned
/// (`threshold_reached`). An order that does not improve the criterion is not accepted even if its
/// R² passes the threshold (it would be fitting noise); after `patience` such orders in a row the
/// best is returned (`penalty_stopped`). Running past `max_order` gives `max_order_reached`,
/// running out of samples or distinct x values gives `data_limited`; both return the best.
/// With the default `r_squared_threshold` of 1 the criterion alone decides (R² reaches 1 only on
/// exact data). `explanation` states the figures (an R² near 1 as "1 - 1.4e-04").
/// \param[in] x abscissae [any unit]
/// \param[in] y ordinates [any unit], as many as `x`
/// \param[in] options orders, threshold, criterion and patience
/// \return the chosen fit, or an error: `invalid_argument` (sizes or options), `not_finite`,
///   `too_few_samples` / `degenerate` when not even `min_order` can be fitted.
template <class = void>
Expected<PolynomialFit> fit_polynomial_escalating(std::span<const double> x,
                                                  std::span<const double> y,
                                                  const PolynomialOptions& options = {}) {
  if (options.min_order < 0 || options.max_order < options.min_order || options.patience < 1 ||
      !(options.r_squared_threshold > 0.0 && options.r_squared_threshold <= 1.0)) {
    return make_error(Errc::invalid_argument,
                      "polynomial escalation: options need 0 <= min_order <= max_order, "
                      "patience >= 1 and 0 < r_squared_threshold <= 1");
  }
  auto first = fit_polynomial(x, y, options.min_order);
  if (!first) {
    return first.error();
  }
  const char* crit = options.criterion == OrderCriterion::bic    ? "BIC"
                     : options.criterion == OrderCriterion::aicc ? "AICc"
                                                                 : "adjusted R²";
  PolynomialFit best = std::move(*first);
  const std::string thr = detail::fit_num(options.r_squared_threshold);
  auto finish = [&](OrderReason reason, const std::string& why) {
    best.reason = reason;
    best.explanation = "order " + std::to_string(best.order) +
                       ", R² = " + detail::r_squared_text(best.r_squared) + " (threshold " + thr +
                       "): " + why;
    return best;
  };
  if (best.r_squared >= options.r_squared_threshold) {
    return finish(OrderReason::threshold_reached, "R² reached the threshold");
  }
  int misses = 0;
  for (int k = options.min_order + 1; k <= options.max_order; ++k) {
    auto next = fit_polynomial(x, y, k);
    if (!next) {
      return finish(
          OrderReason::data_limited,
          "order " + std::to_string(k) + " cannot be fitted (" + next.error().message + ")");
    }
    if (detail::order_score(*next, options.criterion) <
        detail::order_score(best, options.criterion)) {
      best = std::move(*next);
      misses = 0;
      if (best.r_squared >= options.r_squared_threshold) {
        return finish(OrderReason::threshold_reached,
                      "R² reached the threshold and " + std::string(crit) + " improved");
      }
    } else if (++misses >= options.patience) {
      return finish(OrderReason::penalty_stopped,
                    std::string(crit) + " did not improve over " + std::to_string(misses) +
                        " further order(s) (up to " + std::to_string(k) +
                        "): more terms would fit noise");
    }
  }
  return finish(OrderReason::max_order_reached, "max_order " + std::to_string(options.max_order) +
                                                    " reached; best order by " + crit);
}

}  // namespace forcesense
