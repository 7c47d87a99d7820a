/// \file
/// \brief `isolate_collision()`: which body was hit, where, and with what force, from one
/// external residual and a set of candidate contact points, for every `ForceSensor` policy.
///
/// Method. A single contact force `f` [N, base axes] at a point `p` on body `b` shows in the
/// residual (`measured - bias - internal`, from `isolate()`) as `A f`, with
/// `A = contact_map(state, b, p)`. With the per-component noise `sigma_i` the residual is
/// whitened (`w_i = 1 / sigma_i`), and for every candidate the force that best explains it is
/// the weighted least-squares solution
///   f* = argmin_f  chi2(f) = sum_i ((A f - r)_i / sigma_i)^2,
/// taken as the minimum-norm solution when `A` has rank < 3 (the unobservable part of the force
/// is set to zero). With `push_only` (the default) the force is constrained to push into the
/// surface, `f . n <= 0` along the candidate's outward normal `n`: a contact can press on an arm
/// but not pull it, and the constraint is what tells the two sides of a link apart (without it
/// a pull on the far side explains the residual as well as the push on the near side). It is a
/// half-space rather than a friction cone because the friction coefficient of an unknown
/// obstacle is unknown; the half-space is exact and closed-form (when the free solution pulls,
/// the optimum lies on the plane `f . n = 0`: a 2-D least-squares problem).
///
/// The answer is the candidate with the smallest `chi2`. Its quality and its ambiguity are
/// reported: `chi2` against the noise (the right point gives about `components - 3`), `chi2_null`
/// (`chi2` of "no contact", the whitened residual's squared norm) and the best `chi2` of any
/// other body, with the likelihood ratio `exp(-(chi2_second - chi2) / 2)` of the two
/// Gaussian-noise hypotheses. The answer is `confident` only when the residual stands above the
/// noise, the best fit explains it, and no other body comes within `min_gap_chi2`; otherwise the
/// best candidate is still reported, with `confident` false and the reason: "ambiguous" rather
/// than a confident wrong answer.
///
/// Rank limits (joint torque sensors). A contact on link k shows only in joints 1..k (the rows
/// of later joints are zero): k equations. The unknowns are the force's line of action and its
/// magnitude, 5 numbers (moving the point along its line of action changes no torque; the point
/// is where the line enters the surface, the push constraint picks the side). So on a 7-joint
/// arm the point is determined only on links 5 to 7; on links 3 and 4 a whole family of points
/// fits exactly and only the fit, not the point, is meaningful. A contact on link 1 or 2 gives a
/// map of rank 1 or 2 (`force_rank`): the force is seen only in part. Links are told apart by
/// the joints beyond the lower one: a contact on link k is explained by a point of link k+1 as
/// soon as its line of action passes close to joint k+1's axis (within about
/// `sigma * sqrt(min_gap_chi2) / |f|`). On short links with the next axis inside them (the
/// K1207i's roll links 3 and 5) that is the common case, and the answer is "ambiguous". A wrist
/// sensor sees only the tool; a skin reads only the normal force on the taxel under the point.
/// \code
///   const auto ext = forcesense::isolate(joints, state, sample, payload, bias);
///   const auto hit = forcesense::isolate_collision(joints, state, ext.value, candidates, opts);
///   if (!hit.ok()) { stop(); }                       // bad input: everything NaN
///   else if (hit.confident) { report(hit.body, hit.point_base, hit.force); }
///   else { std::puts(hit.reason); }                  // within the noise, ambiguous, poor fit
/// \endcode
/// Cost: one contact map and one 3x3 solve per candidate (Cholesky; an eigen-decomposition
/// when the map is nearly rank-deficient; a 2x2 one more when the free solution pulls); see
/// benchmarks/isolation_bench.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/isolation/link_geometry.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Settings of `isolate_collision`.
///
/// The noise has no default: estimate it from the data, as the standard deviation of each
/// residual component at rest without contact (e.g. `BiasState::noise` of a tare,
/// isolation/bias.hpp; a zero there, a quantised reading, must be raised to the resolution).
/// \tparam N number of measurement components (`S::size`)
template <int N>
struct CollisionOptions {
  /// Standard deviation of each residual component [policy units], > 0; +Inf leaves the
  /// component out (a joint without a working sensor). NaN until set: a call with it faults.
  Eigen::Matrix<double, N, 1> noise_sigma =
      Eigen::Matrix<double, N, 1>::Constant(std::numeric_limits<double>::quiet_NaN());
  bool push_only = true;  ///< constrain the force to push into the surface (`f . n <= 0`)
  /// `chi2_null` below this counts as within the noise (no contact to isolate); 25 is a
  /// 5-sigma single component and above the 99.9 % chi-square quantile for up to 7 components.
  double min_signal_chi2 = 25.0;
  /// Smallest `chi2_second - chi2` for a confident answer; 9 is a likelihood ratio of 1/90.
  double min_gap_chi2 = 9.0;
  /// Largest `chi2 / components` of a confident answer. The right point gives about
  /// `(components - 3) / components` from the noise alone; the rest of the allowance is for the
  /// distance between candidates and the model's error.
  double max_chi2_per_component = 4.0;
};

/// \brief The result of `isolate_collision`.
///
/// Invariant (fail-safe): when `health.ok()` is false every number is NaN, `body` and
/// `candidate` are -1 and `confident` is false.
struct [[nodiscard]] CollisionEstimate {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();  ///< fill value
  int body = -1;                                ///< body of the best candidate
  int candidate = -1;                           ///< its index in the candidate span
  Vector3 point_body = Vector3::Constant(nan);  ///< the point, body frame [m]
  Vector3 point_base = Vector3::Constant(nan);  ///< the point, base frame [m]
  Vector3 force = Vector3::Constant(nan);       ///< force on the body, base axes [N]
  int force_rank = 0;                           ///< directions of the force the map sees
  double chi2 = nan;              ///< whitened residual sum of squares of the best fit
  double chi2_null = nan;         ///< the same for "no contact": the whitened residual's norm^2
  int second_body = -1;           ///< the body with the next best fit (-1 if none)
  double chi2_second = nan;       ///< its best `chi2` (+Inf when no other body has a candidate)
  double likelihood_ratio = nan;  ///< `exp(-(chi2_second - chi2) / 2)`, in [0, 1]
  int components = 0;             ///< residual components weighed (finite noise)
  bool detected = false;          ///< `chi2_null >= min_signal_chi2`
  bool ambiguous = true;          ///< another body within `min_gap_chi2`
  bool fit_ok = false;            ///< `chi2 <= max_chi2_per_component * components`
  bool confident = false;         ///< detected, fit ok and not ambiguous
  const char* reason = "not computed";  ///< why not confident (a literal); "" when confident
  HealthFlags health{};                 ///< why the inputs were unusable, if they were

  /// \brief True when the inputs were usable (the numbers are meaningful; see `confident`).
  [[nodiscard]] bool ok() const noexcept { return health.ok(); }
};

namespace detail {

/// Relative eigenvalue below which a direction of the normal matrix counts as unobservable.
inline constexpr double collision_rank_tol = 1e-10;

/// Reciprocal condition number (1-norm) above which the normal matrix is solved by Cholesky.
inline constexpr double collision_cholesky_rcond = 1e-8;

/// A force and its whitened chi2.
struct ForceFit {
  Vector3 f = Vector3::Zero();
  double chi2 = 0.0;
  int rank = 0;
};

/// Cholesky solve of `H x = g` for a symmetric 3x3 `H`, written out (Eigen's LDLT and its
/// condition estimator cost every including file about a second of compile time).
/// \return the reciprocal condition number of `H` in the 1-norm, exact (from the inverse); 0
///         when `H` is not positive definite or not finite (then `x` is not written)
inline double cholesky_solve3(const Matrix3& H, const Vector3& g, Vector3& x) noexcept {
  Matrix3 L = Matrix3::Zero();
  for (int j = 0; j < 3; ++j) {
    double d = H(j, j);
    for (int k = 0; k < j; ++k) {
      d -= L(j, k) * L(j, k);
    }
    if (!(d > 0.0) || !std::isfinite(d)) {
      return 0.0;
    }
    L(j, j) = std::sqrt(d);
    for (int i = j + 1; i < 3; ++i) {
      double v = H(i, j);
      for (int k = 0; k < j; ++k) {
        v -= L(i, k) * L(j, k);
      }
      L(i, j) = v / L(j, j);
    }
  }
  const auto solve = [&L](const Vector3& b) {
    Vector3 y;
    for (int i = 0; i < 3; ++i) {  // L y = b
      double v = b(i);
      for (int k = 0; k < i; ++k) {
        v -= L(i, k) * y(k);
      }
      y(i) = v / L(i, i);
    }
    for (int i = 2; i >= 0; --i) {  // L^T x = y
      double v = y(i);
      for (int k = i + 1; k < 3; ++k) {
        v -= L(k, i) * y(k);
      }
      y(i) = v / L(i, i);
    }
    return y;
  };
  double norm_inv = 0.0;
  for (int j = 0; j < 3; ++j) {
    norm_inv = std::max(norm_inv, solve(Vector3::Unit(j)).cwiseAbs().sum());
  }
  const double rcond = 1.0 / (H.cwiseAbs().colwise().sum().maxCoeff() * norm_inv);
  if (!(rcond > 0.0) || !std::isfinite(rcond)) {
    return 0.0;
  }
  x = solve(g);
  return rcond;
}

/// Minimum-norm weighted least squares `min |A f - r|^2` from `H = A^T A`, `g = A^T r`,
/// `rr = r^T r`; with `push_only`, subject to `f . n <= 0`.
inline ForceFit fit_force(const Matrix3& H,
                          const Vector3& g,
                          const Vector3& n,
                          bool push_only) noexcept {
  ForceFit out;
  // Well-conditioned (the common case): a Cholesky solve. Otherwise the minimum-norm solution
  // from the eigen-decomposition, dropping the unobservable directions.
  if (cholesky_solve3(H, g, out.f) > collision_cholesky_rcond) {
    out.rank = 3;
  } else {
    out.f.setZero();
    const Eigen::SelfAdjointEigenSolver<Matrix3> es(H);
    const Vector3& lam = es.eigenvalues();  // ascending
    const double tol = collision_rank_tol * lam(2);
    for (int i = 0; i < 3; ++i) {
      if (lam(i) > tol && lam(i) > 0.0) {
        out.f += es.eigenvectors().col(i) * (es.eigenvectors().col(i).dot(g) / lam(i));
        ++out.rank;
      }
    }
  }
  if (push_only && out.f.dot(n) > 0.0) {
    // The optimum lies on the plane f . n = 0: solve in an orthonormal basis of it.
    Eigen::Index k = 0;
    n.cwiseAbs().minCoeff(&k);
    Eigen::Matrix<double, 3, 2> T;
    T.col(0) = n.cross(Vector3::Unit(k)).normalized();
    T.col(1) = n.cross(T.col(0));
    const Eigen::Matrix2d H2 = T.transpose() * H * T;
    const Eigen::Vector2d g2 = T.transpose() * g;
    // computeDirect: Eigen's closed form for 2x2 (the iterative solver's Householder path for
    // 2x2 costs every including file seconds of compile time).
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2;
    es2.computeDirect(H2);
    const Eigen::Vector2d& l2 = es2.eigenvalues();
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (int i = 0; i < 2; ++i) {
      if (l2(i) > collision_rank_tol * l2(1) && l2(i) > 0.0) {
        c += es2.eigenvectors().col(i) * (es2.eigenvectors().col(i).dot(g2) / l2(i));
      }
    }
    out.f = T * c;
  }
  return out;
}

inline CollisionEstimate collision_fault(HealthFlag flag, const char* reason) noexcept {
  CollisionEstimate r;
  r.health.set(flag);
  r.reason = reason;
  return r;
}

}  // namespace detail

/// \brief The body, point and force that best explain one external residual, among
/// `candidates`, with the fit's quality and its ambiguity (see the file comment).
///
/// Faults (all NaN, `confident` false, `health` not ok): `state.valid()` false
/// (`invalid_state`); a non-finite residual (`not_finite`, first bad component); bad options
/// (a `noise_sigma` NaN or <= 0, none finite, or a threshold NaN or < 0), no candidates, a
/// candidate on a body outside [0, dof+2], or a non-finite candidate point or normal
/// (`invalid_input`); a non-finite contact map, a finite residual whose whitened square
/// overflows the double range, or no candidate with a finite fit (`not_finite`).
/// \param[in] sensor     the sensor policy
/// \param[in] state      chain state of this cycle
/// \param[in] residual   external residual [policy units], e.g. `isolate(...).value`
/// \param[in] candidates candidate points (setup-time storage, e.g. `capsule_candidates`);
///                       normals are unit outward normals in the body frame
/// \param[in] options    noise and decision thresholds
/// \return the estimate
/// \note Real-time: noexcept, no allocation (fixed-size per-body storage). Time is linear in
///       the number of candidates.
template <class S, class State>

  requires ForceSensor<S, State> && requires(const State& s, int b) {
    { s.T_base_body(b) } -> std::convertible_to<const Isometry3&>;
  }

[[nodiscard]] CollisionEstimate isolate_collision(
    const S& sensor,
    const State& state,
    const typename S::Measurement& residual,
    std::span<const ContactCandidate> candidates,
    const CollisionOptions<S::size>& options) noexcept {
  constexpr int bodies = static_cast<int>(State::dof) + 3;
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (!state.valid()) {
    return detail::collision_fault(HealthFlag::invalid_state, "the chain state is not valid");
  }
  for (Eigen::Index i = 0; i < residual.size(); ++i) {
    if (!std::isfinite(residual(i))) {
      CollisionEstimate r =
          detail::collision_fault(HealthFlag::not_finite, "the residual holds NaN or Inf");
      r.health.component = static_cast<int>(i);
      return r;
    }
  }
  typename S::Measurement w;
  int components = 0;
  for (Eigen::Index i = 0; i < residual.size(); ++i) {
    const double s = options.noise_sigma(i);
    if (std::isnan(s) || !(s > 0.0)) {
      return detail::collision_fault(HealthFlag::invalid_input,
                                     "a noise sigma is NaN or <= 0 (use +Inf to leave it out)");
    }
    w(i) = std::isfinite(s) ? 1.0 / s : 0.0;
    components += std::isfinite(s) ? 1 : 0;
  }
  if (components == 0 || !(options.min_signal_chi2 >= 0.0) || !(options.min_gap_chi2 >= 0.0) ||
      !(options.max_chi2_per_component >= 0.0) || candidates.empty()) {
    return detail::collision_fault(
        HealthFlag::invalid_input,
        "no finite noise sigma, a threshold NaN or < 0, or no candidates");
  }
  const typename S::Measurement rw = w.cwiseProduct(residual);
  const double rr = rw.squaredNorm();
  if (!std::isfinite(rr)) {
    return detail::collision_fault(HealthFlag::not_finite,
                                   "the whitened residual overflows the double range");
  }

  std::array<double, bodies> body_chi2{};
  body_chi2.fill(inf);
  CollisionEstimate out;
  detail::ForceFit best;
  best.chi2 = inf;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const ContactCandidate& cand = candidates[c];
    if (cand.body < 0 || cand.body >= bodies || !cand.p_body.allFinite() ||
        !cand.n_body.allFinite()) {
      return detail::collision_fault(
          HealthFlag::invalid_input,
          "a candidate is on a body outside [0, dof+2] or is not finite");
    }
    const typename S::ContactMap A =
        w.asDiagonal() * sensor.contact_map(state, cand.body, cand.p_body);
    if (!A.allFinite()) {
      return detail::collision_fault(HealthFlag::not_finite, "a contact map is not finite");
    }
    const Matrix3 H = A.transpose() * A;
    const Vector3 g = A.transpose() * rw;
    const Vector3 n_base = state.T_base_body(cand.body).linear() * cand.n_body;
    detail::ForceFit fit = detail::fit_force(H, g, n_base, options.push_only);
    fit.chi2 = (A * fit.f - rw).squaredNorm();  // direct: no cancellation against rr
    auto& slot = body_chi2[static_cast<std::size_t>(cand.body)];
    slot = std::min(slot, fit.chi2);
    if (fit.chi2 < best.chi2) {
      best = fit;
      out.candidate = static_cast<int>(c);
    }
  }
  if (out.candidate < 0) {
    return detail::collision_fault(HealthFlag::not_finite, "no candidate's fit is finite");
  }
  const ContactCandidate& hit = candidates[static_cast<std::size_t>(out.candidate)];
  out.body = hit.body;
  out.point_body = hit.p_body;
  out.point_base = state.T_base_body(hit.body) * hit.p_body;
  out.force = best.f;
  out.force_rank = best.rank;
  out.chi2 = best.chi2;
  out.chi2_null = rr;
  out.components = components;
  out.chi2_second = inf;
  for (int b = 0; b < bodies; ++b) {
    if (b != out.body && body_chi2[static_cast<std::size_t>(b)] < out.chi2_second) {
      out.chi2_second = body_chi2[static_cast<std::size_t>(b)];
      out.second_body = b;
    }
  }
  const double gap = out.chi2_second - out.chi2;
  out.likelihood_ratio = std::exp(-0.5 * gap);
  out.detected = rr >= options.min_signal_chi2;
  out.ambiguous = gap < options.min_gap_chi2;
  out.fit_ok = out.chi2 <= options.max_chi2_per_component * components;
  out.confident = out.detected && out.fit_ok && !out.ambiguous;
  if (!out.detected) {
    out.reason = "the residual is within the noise: no contact to isolate";
  } else if (!out.fit_ok) {
    out.reason =
        "no candidate explains the residual (several contacts, a contact off the candidates, "
        "or model error)";
  } else if (out.ambiguous) {
    out.reason = "ambiguous: another body explains the residual nearly as well";
  } else {
    out.reason = "";
  }
  return out;
}

}  // namespace forcesense
