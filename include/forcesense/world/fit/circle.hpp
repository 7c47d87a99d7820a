/// \file
/// \brief Free circle fits in the plane and in space: `fit_circle` by Kåsa, Pratt, Taubin,
/// Hyper or the geometric (maximum-likelihood) fit; `CircleFit`, `Circle3Fit`.
///
/// Which method to use when, with the Monte Carlo comparison on short door arcs:
/// docs/fitting.md. In short: `hyper` is the default algebraic fit, `geometric` when a
/// covariance at the maximum-likelihood estimate is wanted, and no free fit on arcs under about
/// 10° (use `fit_circle_with_prior`, world/fit/circle_prior.hpp, when a point on the circle and
/// the direction to the centre are known).
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <forcesense/config.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/fit/common.hpp>
#include <forcesense/world/fit/plane.hpp>

namespace forcesense {

/// \brief Which 2-D circle estimator to use (docs/fitting.md says when to use which).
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

namespace detail {

/// Geometric residuals |p_i - c| - r and their Jacobian with respect to (cx, cy, r).
inline void circle_residuals(std::span<const Eigen::Vector2d> points,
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
template <class Derived>
Eigen::Vector4d constrained_algebraic(const Eigen::MatrixBase<Derived>& X,
                                      const Eigen::Matrix4d& Ninv) {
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
template <ContiguousRangeOf<Eigen::Vector2d> Points>
bool algebraic_circle(const Points& u,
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
template <ContiguousRangeOf<Eigen::Vector2d> Points>
int geometric_circle(const Points& u,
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
template <ContiguousRangeOf<Eigen::Vector2d> Points>
Status circle_statistics(const Points& points, CircleFit& fit, double point_sd) {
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
                          format_number<3>(s(2) / s(0)) +
                          " <= 1e-10); centre and radius are not determined");
  }
  const Eigen::Matrix3d Vs = svd.matrixV() * s.cwiseInverse().asDiagonal();
  fit.covariance = var * Vs * Vs.transpose();
  fit.covariance = 0.5 * (fit.covariance + fit.covariance.transpose()).eval();
  return {};
}

}  // namespace detail

/// \brief Circle in 2-D by the chosen method (docs/fitting.md says which to use).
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
template <ContiguousRangeOf<Eigen::Vector2d> Points>
Expected<CircleFit> fit_circle(const Points& points,
                               CircleMethod method = CircleMethod::geometric,
                               const CircleFitOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Eigen::Vector2d>>) {
    return fit_circle(std::span<const Eigen::Vector2d>(points), method, options);
  } else {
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
      return make_error(
          Errc::degenerate,
          what + ": the points are collinear (s2/s1 = " + detail::format_number<3>(ratio) +
              " < collinear_ratio " + detail::format_number<3>(options.collinear_ratio) + ")");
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
                            (ok ? detail::format_number<3>(r) : std::string("inf")) +
                            " > max_radius_ratio " +
                            detail::format_number<3>(options.max_radius_ratio) + ")");
    }
    int iterations = 0;
    if (method == CircleMethod::geometric) {
      iterations = detail::geometric_circle(u, c, r, options);
      if (iterations == -2) {
        return make_error(Errc::degenerate,
                          what + ": the orthogonal-distance fit ran to radius / RMS spread = " +
                              detail::format_number<3>(r) + " > max_radius_ratio " +
                              detail::format_number<3>(options.max_radius_ratio) +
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
}
FORCESENSE_SETUP_INSTANCE(Expected<CircleFit> fit_circle<std::span<const Eigen::Vector2d>>(
    const std::span<const Eigen::Vector2d>&, CircleMethod, const CircleFitOptions&))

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
template <ContiguousRangeOf<Eigen::Vector3d> Points>
Expected<Circle3Fit> fit_circle(const Points& points,
                                CircleMethod method = CircleMethod::geometric,
                                const CircleFitOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Eigen::Vector3d>>) {
    return fit_circle(std::span<const Eigen::Vector3d>(points), method, options);
  } else {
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
}
FORCESENSE_SETUP_INSTANCE(Expected<Circle3Fit> fit_circle<std::span<const Eigen::Vector3d>>(
    const std::span<const Eigen::Vector3d>&, CircleMethod, const CircleFitOptions&))

}  // namespace forcesense
