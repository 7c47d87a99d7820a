/// \file
/// \brief The circle through a known point with a prior on the direction to its centre (a
/// door's hinge from the pulled-ajar arc): `fit_circle_with_prior`, `CirclePrior`,
/// `PriorCircleFit`, `HingeSide`.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <numbers>
#include <span>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/config.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/fit/circle.hpp>
#include <forcesense/world/fit/common.hpp>

namespace forcesense {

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

namespace detail {

/// The prior fit's unknowns: signed curvature κ [1/m], angle φ [rad], latch offset δ [m].
struct PriorState {
  double kappa = 0.0;
  double phi = 0.0;
  Eigen::Vector2d delta = Eigen::Vector2d::Zero();
};

/// Residual vector and Jacobian of the prior fit (see `fit_circle_with_prior`).
inline void prior_residuals(std::span<const Eigen::Vector2d> points,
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
template <ContiguousRangeOf<Eigen::Vector2d> Points>
int prior_lm(const Points& points,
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
template <ContiguousRangeOf<Eigen::Vector2d> Points>
Expected<PriorCircleFit> fit_circle_with_prior(const Points& points,
                                               const CirclePrior& prior,
                                               const CircleFitOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Eigen::Vector2d>>) {
    return fit_circle_with_prior(std::span<const Eigen::Vector2d>(points), prior, options);
  } else {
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
                            detail::format_number<3>(length) + " m <= coincident_tolerance " +
                            detail::format_number<3>(options.coincident_tolerance) + " m)");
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
      return make_error(Errc::degenerate,
                        what +
                            ": the path is effectively straight (radius / RMS distance from the "
                            "latch point = " +
                            (std::isfinite(radius) ? detail::format_number<3>(radius / length)
                                                   : std::string("inf")) +
                            " > max_radius_ratio " +
                            detail::format_number<3>(options.max_radius_ratio) + ")");
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
    const Eigen::VectorXd sv = svd.singularValues();
    if (!(sv(sv.size() - 1) > 1e-10 * sv(0))) {
      return make_error(Errc::ill_conditioned,
                        what +
                            ": the posterior Jacobian is singular (smallest/largest singular "
                            "value " +
                            detail::format_number<3>(sv(sv.size() - 1) / sv(0)) + " <= 1e-10)");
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
    fit.circle.covariance =
        0.5 * (fit.circle.covariance + fit.circle.covariance.transpose()).eval();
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
}
FORCESENSE_SETUP_INSTANCE(
    Expected<PriorCircleFit> fit_circle_with_prior<std::span<const Eigen::Vector2d>>(
        const std::span<const Eigen::Vector2d>&, const CirclePrior&, const CircleFitOptions&))

}  // namespace forcesense
