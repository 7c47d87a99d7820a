/// \file
/// \brief Geometric fits for world-model augmentation: lines, planes, circles (free and with a
/// prior, for a door's hinge) and polynomial curves with order escalation.
///
/// Setup-time code (thesis sections 5.5 and 6.2.2.5; future work 7.2.2.3): every function may
/// allocate and returns `Expected<...>`; none throws. Degenerate input (too few points, coincident,
/// collinear, non-finite values, negative weights) gives an error whose message names the measure
/// that failed and its threshold; no fit ever returns NaN.
///
/// Conventions shared by every fit:
///   - coordinates in metres, in whatever frame the caller uses (the result is in the same frame);
///   - the noise model is isotropic: every coordinate of point i has standard deviation
///     `sigma / sqrt(w_i)` with weights `w_i` (all 1 when no weights are given), where `sigma` is
///     `FitOptions::point_sd` when given, else estimated from the residuals as
///     `sigma^2 = sum(w_i r_i^2) / (degrees of freedom)`;
///   - `rms` is the weighted root mean square of the orthogonal residuals, `sqrt(sum(w r^2)/sum
///   w)`;
///   - covariances are first order (the inverse of the Gauss-Newton information matrix), in the
///     parameterisation named in each result type.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include <Eigen/Core>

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
  int max_iterations = 100;       ///< Levenberg-Marquardt iteration limit (geometric, prior)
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

/// \brief Prior knowledge for a circle through a known point: the door case (thesis 6.2.2.5).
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
  int min_order = 1;                   ///< first order tried (>= 0)
  int max_order = 8;                   ///< last order tried (>= min_order)
  double r_squared_threshold = 0.999;  ///< stop once R² reaches this (0 < threshold <= 1)
  OrderCriterion criterion = OrderCriterion::bic;  ///< the penalty for extra terms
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
  Eigen::MatrixXd covariance;       ///< covariance of `coefficients`
  OrderReason reason = OrderReason::fixed;  ///< why this order
  std::string explanation;                  ///< the same, for a person, with the figures
  std::size_t count = 0;                    ///< number of points

  /// \brief y at `x`.
  [[nodiscard]] double operator()(double x) const noexcept;

  /// \brief Standard deviation of the fitted curve at `x` (from `covariance`) [unit of y].
  [[nodiscard]] double standard_error(double x) const;

  /// \brief The coefficients of powers of x itself, a_0 .. a_order (worse conditioned).
  [[nodiscard]] Eigen::VectorXd power_coefficients() const;
};

/// \brief Line in 2-D by total least squares.
/// \param[in] points the points [m], >= 2 with non-zero weight (>= 3 when `options.point_sd` is 0)
/// \param[in] weights empty (all 1) or one finite weight >= 0 per point (dimensionless)
/// \param[in] options tolerances and known noise
/// \return the line, or: `not_finite` (a NaN/Inf coordinate or weight, index given),
///   `invalid_argument` (weights size mismatch, negative weight, bad options), `too_few_samples`,
///   `degenerate` (coincident points: RMS spread vs `coincident_tolerance`; no preferred
///   direction: (s_1 - s_2)/s_1 of the centred singular values vs `singular_ratio_threshold`).
Expected<Line2Fit> fit_line(std::span<const Eigen::Vector2d> points,
                            std::span<const double> weights = {},
                            const FitOptions& options = {});

/// \brief Line in 3-D by total least squares; as the 2-D version, failure on (s_1 - s_2)/s_1.
Expected<Line3Fit> fit_line(std::span<const Eigen::Vector3d> points,
                            std::span<const double> weights = {},
                            const FitOptions& options = {});

/// \brief Plane by total least squares (SVD of the centred points).
/// \return the plane, or the errors of `fit_line`, with `degenerate` for collinear points when
///   s_2/s_1 < `singular_ratio_threshold`; needs >= 3 points (>= 4 when `point_sd` is 0).
Expected<PlaneFit> fit_plane(std::span<const Eigen::Vector3d> points,
                             std::span<const double> weights = {},
                             const FitOptions& options = {});

/// \brief Circle in 2-D by the chosen method.
Expected<CircleFit> fit_circle(std::span<const Eigen::Vector2d> points,
                               CircleMethod method = CircleMethod::geometric,
                               const CircleFitOptions& options = {});

/// \brief Circle in 3-D: plane first, then a 2-D circle in it.
Expected<Circle3Fit> fit_circle(std::span<const Eigen::Vector3d> points,
                                CircleMethod method = CircleMethod::geometric,
                                const CircleFitOptions& options = {});

/// \brief Maximum a posteriori circle through a known point with a prior on the centre's
/// direction.
Expected<PriorCircleFit> fit_circle_with_prior(std::span<const Eigen::Vector2d> points,
                                               const CirclePrior& prior,
                                               const CircleFitOptions& options = {});

/// \brief Polynomial y(x) of a fixed order by least squares.
Expected<PolynomialFit> fit_polynomial(std::span<const double> x,
                                       std::span<const double> y,
                                       int order);

/// \brief Polynomial y(x) with order escalation by R² and a penalty.
Expected<PolynomialFit> fit_polynomial_escalating(std::span<const double> x,
                                                  std::span<const double> y,
                                                  const PolynomialOptions& options = {});

}  // namespace forcesense
