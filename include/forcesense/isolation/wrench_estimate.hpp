/// \file
/// \brief `estimate_wrench()`: the force, or the full wrench where the sensor's map allows it,
/// at a known point on a known body, from an isolated residual, by weighted (and, near a
/// singularity, damped) least squares, with its covariance, condition number and rank.
///
/// Thesis eq. 4-29 reads the joint torques of a wrench at the flange, `tau = J^T F`; here it is
/// inverted for any point on any body and any policy that models `MapsWrenches`. With `A` the
/// policy's `wrench_map(state, body, p)` (`size x 6`), `r` the isolated residual and `sigma` the
/// caller's per-component noise or model-error budget (standard deviations, measurement units),
/// the estimate minimises `sum_i ((A w - r)_i / sigma_i)^2`:
///   - normal matrix `G = A^T W A`, `W = diag(1 / sigma^2)`, scaled to unit diagonal
///     (`G~ = S G S`, `S = diag(G)^(-1/2)`), so that its condition number does not depend on the
///     units of force and moment;
///   - `G~` is factored `L D L^T` (fixed size, lower triangle only, semidefinite: a pivot below
///     `rank_tolerance` is an unobservable direction), which gives the rank; when it is full,
///     `G~^-1` gives the estimate, its covariance `S G~^-1 S` and the condition number;
///   - near a singularity (rank deficient, or condition number above `max_condition`) the solve
///     is damped: `(G~ + lambda^2 I) y = S A^T W r`, covariance `S H^-1 G~ H^-1 S` (the noise
///     part only: the damping's bias is not in it), and the result says `near_singular`.
/// `WrenchPart::automatic` estimates the full wrench when that is well conditioned and otherwise
/// the force alone, the moment taken as zero (a point contact): a contact on an early link of a
/// joint-torque arm, or a wrist singularity, leaves the moment unobservable but often the force.
///
/// The condition number reported is the Frobenius one of the scaled normal matrix,
/// `|G~|_F |G~^-1|_F`, which bounds the 2-norm one: `k2 <= kF <= K k2` for K estimated
/// components; `k2(G~)` is the square of the scaled map's. It is +Inf when the rank is short.
///
/// Everything here is per cycle: noexcept, no allocation, fixed sizes.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include <forcesense/chain/kinematics.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Which part of the wrench at the point is estimated.
enum class WrenchPart {
  force,      ///< the force only; the moment at the point is taken as zero (a point contact)
  wrench,     ///< force and moment
  automatic,  ///< the wrench when well conditioned, otherwise the force only
};

/// \brief Tuning of the least-squares solve (all dimensionless: the normal matrix is scaled to
/// unit diagonal).
struct WrenchEstimateOptions {
  WrenchPart part = WrenchPart::automatic;  ///< what to estimate
  double max_condition = 1e8;     ///< Frobenius condition number of the scaled normal matrix above
                                  ///< which the solve is damped and flagged near-singular, >= 1
  double damping = 1e-2;          ///< lambda of the damped solve, in [1e-6, 1e3]
  double rank_tolerance = 1e-10;  ///< pivot of the scaled factorisation below which a
                                  ///< direction counts as unobservable, in [0, 1)
};

/// \brief A wrench at a named point, with its uncertainty.
///
/// Frame: force [N] and moment about the point [N·m], both in `frame` axes (base frame 0); the
/// covariance is in the [f; n] order ([N^2], [N^2 m]..., the units of the products).
/// Invariant: when `health` is not ok, `wrench`, `covariance` and `condition` are NaN and `rank`
/// is 0 (the per-cycle failure rule). When `estimated == WrenchPart::force`, the moment is the
/// assumption zero and its covariance rows and columns are zero.
struct [[nodiscard]] WrenchEstimate {
  Wrench wrench{Vector3::Constant(std::numeric_limits<double>::quiet_NaN()),
                Vector3::Constant(std::numeric_limits<double>::quiet_NaN())};  ///< at the point
  Matrix6 covariance = Matrix6::Constant(std::numeric_limits<double>::quiet_NaN());  ///< [f; n]
  int body = -1;  ///< the body the point is fixed to
  Vector3 p_body = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< the point,
                                                                                 ///< body frame [m]
  Frame frame = Frame::base;                 ///< axes of `wrench` and `covariance`
  WrenchPart estimated = WrenchPart::force;  ///< `force` or `wrench`: what was solved for
  int rank = 0;                              ///< numerical rank of the solved normal matrix
  double condition = std::numeric_limits<double>::quiet_NaN();  ///< see the file comment
  bool near_singular = false;  ///< damped solve: rank short or condition above the limit
  HealthFlags health{};        ///< fault on invalid input

  /// \brief True when the input was valid (the estimate may still be `near_singular`).
  [[nodiscard]] bool ok() const noexcept { return health.ok(); }

  /// \brief True when the estimate is valid and well conditioned: its covariance is honest.
  [[nodiscard]] bool trusted() const noexcept { return health.ok() && !near_singular; }
};

namespace detail {

/// Result of the scaled weighted least-squares solve of `K` unknowns.
template <int K>
struct NormalSolve {
  Eigen::Matrix<double, K, 1> x;  ///< the estimate
  Eigen::Matrix<double, K, K> covariance;
  int rank = 0;
  double condition = std::numeric_limits<double>::infinity();
  bool near_singular = true;
};

/// In-place semidefinite `L D L^T` of the lower triangle of `H` (unit diagonal L below the
/// diagonal, D on it); pivots <= `tol` become 0 with their column. Returns the rank.
template <int K>
inline int ldlt_lower(Eigen::Matrix<double, K, K>& H, double tol) noexcept {
  int rank = 0;
  for (int j = 0; j < K; ++j) {
    double d = H(j, j);
    for (int k = 0; k < j; ++k) {
      d -= H(j, k) * H(j, k) * H(k, k);
    }
    if (!(d > tol)) {
      H(j, j) = 0.0;
      for (int i = j + 1; i < K; ++i) {
        H(i, j) = 0.0;
      }
      continue;
    }
    ++rank;
    H(j, j) = d;
    for (int i = j + 1; i < K; ++i) {
      double v = H(i, j);
      for (int k = 0; k < j; ++k) {
        v -= H(i, k) * H(j, k) * H(k, k);
      }
      H(i, j) = v / d;
    }
  }
  return rank;
}

/// The inverse `L^-T D^-1 L^-1` of a factored `L D L^T` (zero pivots are skipped).
template <int K>
inline Eigen::Matrix<double, K, K> ldlt_inverse(const Eigen::Matrix<double, K, K>& F) noexcept {
  // X = L^-1 (unit lower), column by column.
  Eigen::Matrix<double, K, K> X = Eigen::Matrix<double, K, K>::Zero();
  for (int j = 0; j < K; ++j) {
    X(j, j) = 1.0;
    for (int i = j + 1; i < K; ++i) {
      double v = -F(i, j);
      for (int k = j + 1; k < i; ++k) {
        v -= F(i, k) * X(k, j);
      }
      X(i, j) = v;
    }
  }
  Eigen::Matrix<double, K, K> inv;
  for (int j = 0; j < K; ++j) {
    for (int i = j; i < K; ++i) {
      double v = 0.0;
      for (int k = i; k < K; ++k) {
        v += F(k, k) > 0.0 ? X(k, i) * X(k, j) / F(k, k) : 0.0;
      }
      inv(i, j) = v;
      inv(j, i) = v;
    }
  }
  return inv;
}

/// Weighted least squares `min sum_i w_i ((A x - r)_i)^2` for the first `K` columns of `A`,
/// scaled to a unit-diagonal normal matrix, damped when near-singular (see the file comment).
template <int K, int N, int C>
inline NormalSolve<K> normal_solve(const Eigen::Matrix<double, N, C>& A,
                                   const Eigen::Matrix<double, N, 1>& r,
                                   const Eigen::Matrix<double, N, 1>& w,
                                   const WrenchEstimateOptions& opt) noexcept {
  static_assert(K <= C, "normal_solve: more unknowns than map columns");
  using MatK = Eigen::Matrix<double, K, K>;
  using VecK = Eigen::Matrix<double, K, 1>;
  // G = A^T W A (lower triangle) and b = A^T W r.
  MatK G;
  VecK b;
  for (int j = 0; j < K; ++j) {
    double bj = 0.0;
    for (int i = 0; i < N; ++i) {
      bj += A(i, j) * w(i) * r(i);
    }
    b(j) = bj;
    for (int k = j; k < K; ++k) {
      double g = 0.0;
      for (int i = 0; i < N; ++i) {
        g += A(i, k) * w(i) * A(i, j);
      }
      G(k, j) = g;
    }
  }
  // Scale to unit diagonal; a zero column stays zero (an unobservable component).
  VecK s;
  for (int j = 0; j < K; ++j) {
    s(j) = G(j, j) > 0.0 ? 1.0 / std::sqrt(G(j, j)) : 0.0;
  }
  double norm2 = 0.0;
  for (int j = 0; j < K; ++j) {
    b(j) *= s(j);
    for (int k = j; k < K; ++k) {
      G(k, j) *= s(k) * s(j);
      norm2 += (k == j ? 1.0 : 2.0) * G(k, j) * G(k, j);
    }
  }
  NormalSolve<K> out;
  MatK F = G;
  out.rank = ldlt_lower<K>(F, opt.rank_tolerance);
  if (out.rank == K) {
    const MatK inv = ldlt_inverse<K>(F);
    out.condition = std::sqrt(norm2) * inv.norm();
    if (out.condition <= opt.max_condition) {
      out.near_singular = false;
      out.x = s.cwiseProduct(inv * b);
      out.covariance = s.asDiagonal() * inv * s.asDiagonal();
      return out;
    }
  }
  // Damped: H = G~ + lambda^2 I is positive definite.
  MatK H = G;
  const double l2 = opt.damping * opt.damping;
  for (int j = 0; j < K; ++j) {
    H(j, j) += l2;
  }
  (void)ldlt_lower<K>(H, 0.0);
  const MatK Hi = ldlt_inverse<K>(H);
  const MatK Gs = G.template selfadjointView<Eigen::Lower>();
  out.x = s.cwiseProduct(Hi * b);
  out.covariance = s.asDiagonal() * (Hi * Gs * Hi) * s.asDiagonal();
  return out;
}

/// True when every option is in its domain.
inline bool options_valid(const WrenchEstimateOptions& o) noexcept {
  return o.max_condition >= 1.0 && o.damping >= 1e-6 && o.damping <= 1e3 &&
         o.rank_tolerance >= 0.0 && o.rank_tolerance < 1.0 &&
         (o.part == WrenchPart::force || o.part == WrenchPart::wrench ||
          o.part == WrenchPart::automatic);
}

/// The estimate itself, or a `not_finite` fault when it overflowed (extreme map entries).
inline WrenchEstimate finite_or_fault(const WrenchEstimate& e) noexcept {
  if (e.wrench.all_finite() && e.covariance.allFinite() && !std::isnan(e.condition)) {
    return e;
  }
  WrenchEstimate out;
  out.health.set(HealthFlag::not_finite);
  return out;
}

}  // namespace detail

/// \brief The wrench at a point from a residual and the map of a wrench at that point to it.
///
/// The general form, for any `N x 6` map (e.g. a policy's `wrench_map`, or a stack of
/// several sensors' maps). Faults (all NaN, see `WrenchEstimate`): `invalid_input` when the
/// noise budget is not finite and > 0 or an option is out of its domain; `not_finite` when the
/// map or the residual holds NaN/Inf. A near-singular map is not a fault: the result is
/// damped, flagged `near_singular`, and never NaN.
/// \param[in] map       `N x 6`: reading change per [f; n] at the point [measurement units]
/// \param[in] residual  isolated residual (measured - bias - internal) [measurement units]
/// \param[in] noise_sd  per-component noise or model-error budget (standard deviation) of the
///                      residual [measurement units], each > 0 and finite
/// \param[in] options   what to estimate and the solve's tuning
/// \return the estimate; `body`, `p_body` are left unset (-1, NaN), `frame` is the map's
/// \note Real-time: noexcept, no allocation.
template <int N>
[[nodiscard]] WrenchEstimate estimate_wrench(const Eigen::Matrix<double, N, 6>& map,
                                             const Eigen::Matrix<double, N, 1>& residual,
                                             const Eigen::Matrix<double, N, 1>& noise_sd,
                                             const WrenchEstimateOptions& options = {}) noexcept {
  WrenchEstimate out;
  bool noise_ok = true;
  for (int i = 0; i < N; ++i) {
    noise_ok = noise_ok && noise_sd(i) > 0.0 && std::isfinite(noise_sd(i));
  }
  if (!noise_ok || !detail::options_valid(options)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  if (!map.allFinite() || !residual.allFinite()) {
    out.health.set(HealthFlag::not_finite);
    return out;
  }
  const Eigen::Matrix<double, N, 1> w = noise_sd.cwiseInverse().cwiseAbs2();
  if (!w.allFinite()) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  if (options.part != WrenchPart::force) {
    const auto full = detail::normal_solve<6>(map, residual, w, options);
    if (!full.near_singular || options.part == WrenchPart::wrench) {
      out.estimated = WrenchPart::wrench;
      out.wrench = Wrench::from_vector_fn(full.x);
      out.covariance = full.covariance;
      out.rank = full.rank;
      out.condition = full.condition;
      out.near_singular = full.near_singular;
      return detail::finite_or_fault(out);
    }
  }
  const auto f = detail::normal_solve<3>(map, residual, w, options);
  out.estimated = WrenchPart::force;
  out.wrench = Wrench{f.x, Vector3::Zero()};
  out.covariance.setZero();
  out.covariance.topLeftCorner<3, 3>() = f.covariance;
  out.rank = f.rank;
  out.condition = f.condition;
  out.near_singular = f.near_singular;
  return detail::finite_or_fault(out);
}

/// \brief The wrench at the point `p_body` on body `body` from an isolated residual of a
/// sensor that models `MapsWrenches` (joint torques: `-J^T`; wrist sensor: the adjoint).
///
/// Faults, all NaN (see `WrenchEstimate`), in the order checked: the residual's own flags when
/// it is not ok; `invalid_state` when `!state.valid()`; `invalid_input` for a body outside
/// [0, dof+2], a non-finite point, a bad noise budget or option; `not_finite` when the map or
/// the residual holds NaN/Inf. A body the sensor cannot see gives a zero map: rank 0,
/// `near_singular`, a zero estimate (not trusted), never NaN.
/// \param[in] sensor   the policy
/// \param[in] state    chain state of this cycle (the one the residual was isolated with)
/// \param[in] residual the isolated residual (`isolate()`), policy units and frame
/// \param[in] body     body the point is fixed to (0 base .. dof+2 tool)
/// \param[in] p_body   the point, in that body's frame [m]
/// \param[in] noise_sd per-component noise or model-error budget of the residual (standard
///                     deviations, policy units), each > 0 and finite
/// \param[in] options  what to estimate and the solve's tuning
/// \return force [N] and moment about the point [N·m] in base-frame axes, with covariance
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires MapsWrenches<S, State>

[[nodiscard]] WrenchEstimate estimate_wrench(const S& sensor,
                                             const State& state,
                                             const Isolated<typename S::Measurement>& residual,
                                             int body,
                                             const Vector3& p_body,
                                             const typename S::Measurement& noise_sd,
                                             const WrenchEstimateOptions& options = {}) noexcept {
  WrenchEstimate out;
  out.body = body;
  out.p_body = p_body;
  if (!residual.ok()) {
    out.health = residual.health;
    return out;
  }
  if (!state.valid()) {
    out.health.set(HealthFlag::invalid_state);
    return out;
  }
  if (body < 0 || body > State::dof + 2 || !p_body.allFinite()) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  WrenchEstimate e = estimate_wrench<S::size>(sensor.wrench_map(state, body, p_body),
                                              residual.value, noise_sd, options);
  e.body = body;
  e.p_body = p_body;
  e.frame = Frame::base;
  return e;
}

}  // namespace forcesense
