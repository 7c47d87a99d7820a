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
///   - `G` is factored `L D L^T` (fixed size, unrolled, lower triangle only, semidefinite). Its
///     factorisation is that of `G~` up to the scaling, so a scaled pivot below
///     `rank_tolerance` (`D_j < tol G_jj`) is an unobservable direction: that gives the rank.
///     When it is full, `G^-1` gives the estimate `G^-1 A^T W r`, its covariance `G^-1` and,
///     through the scaling, the condition number. For the full wrench, `G^-1` is first tried by
///     3 x 3 blocks (adjugates and the Schur complement), the same pivot test taken from the
///     leading principal minors; the factorisation is the fallback when that test fails;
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

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Core>

#include <forcesense/chain/kinematics.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/core/packed_ldlt.hpp>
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

/// What the least-squares solve found besides the estimate.
struct SolveInfo {
  int rank = 0;
  double condition = std::numeric_limits<double>::infinity();
  bool near_singular = true;
};

/// Component i of the [f; n] vector of `w`.
inline double& component(Wrench& w, std::size_t i) noexcept {
  return i < 3 ? w.force(static_cast<Eigen::Index>(i)) : w.torque(static_cast<Eigen::Index>(i - 3));
}

/// The damped solve of `normal_solve` (near a singularity; out of the hot path): scales `G` to
/// unit diagonal, solves `(G~ + lambda^2 I) y = S b`, `x = S y`, covariance `S H^-1 G~ H^-1 S`.
template <int K>
[[gnu::noinline]] inline void normal_solve_damped(const Packed<K>& G,
                                                  const std::array<double, K>& b,
                                                  const WrenchEstimateOptions& opt,
                                                  WrenchEstimate& out) noexcept {
  using MatK = Eigen::Matrix<double, K, K>;
  using VecK = Eigen::Matrix<double, K, 1>;
  constexpr auto n = static_cast<std::size_t>(K);
  VecK sv;
  for (std::size_t i = 0; i < n; ++i) {
    const double gii = G[tri(i, i)];
    sv(static_cast<Eigen::Index>(i)) = gii > 0.0 ? 1.0 / std::sqrt(gii) : 0.0;
  }
  const MatK Gs = sv.asDiagonal() * unpack<K>(G) * sv.asDiagonal();
  Packed<K> H;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j <= i; ++j) {
      H[tri(i, j)] = Gs(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) +
                     (i == j ? opt.damping * opt.damping : 0.0);
    }
  }
  std::array<double, n> dinv;
  (void)ldlt_packed<K>(H, dinv, std::array<double, n>{});
  const MatK Hi = unpack<K>(ldlt_packed_inverse<K>(H, dinv));
  const VecK x = sv.cwiseProduct(Hi * sv.cwiseProduct(Eigen::Map<const VecK>(b.data())));
  const MatK HG = Hi * Gs;
  const MatK cov = sv.asDiagonal() * (HG * Hi) * sv.asDiagonal();
  for (std::size_t i = 0; i < n; ++i) {
    component(out.wrench, i) = x(static_cast<Eigen::Index>(i));
  }
  out.covariance.template topLeftCorner<K, K>() = cov;
}

/// Weighted least squares `min sum_i w_i ((A x - r)_i)^2` for the first `K` columns of `A`,
/// scaled to a unit-diagonal normal matrix, damped when near-singular (see the file comment).
/// Writes the first K components of `out.wrench` ([f; n] order) and the top-left K x K block of
/// `out.covariance`; returns the rank, condition number and near-singular flag.
template <int K, int N, int C>
inline SolveInfo normal_solve(const Eigen::Matrix<double, N, C>& A,
                              const Eigen::Matrix<double, N, 1>& r,
                              const Eigen::Matrix<double, N, 1>& w,
                              const WrenchEstimateOptions& opt,
                              WrenchEstimate& out) noexcept {
  static_assert(K <= C, "normal_solve: more unknowns than map columns");
  constexpr auto n = static_cast<std::size_t>(K);
  // G = A^T W A (packed lower triangle only) and b = A^T W r, as dot products of A's
  // contiguous columns.
  Eigen::Matrix<double, N, K> WA;
  WA.noalias() = w.asDiagonal() * A.template leftCols<K>();
  Packed<K> G;
  std::array<double, n> b;
  static_for<n>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    constexpr auto ie = static_cast<Eigen::Index>(i);
    b[i] = WA.col(ie).dot(r);
    static_for<i + 1>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      G[tri(i, j)] = A.col(ie).dot(WA.col(static_cast<Eigen::Index>(j)));
    });
  });
  // The factorisation of G equals that of the scaled G~ = S G S up to the scaling (D~_j =
  // D_j / G_jj), so the scaled rank test is D_j > tol G_jj and G~'s norms follow from G's.
  std::array<double, n> q;
  std::array<double, n> qinv;
  std::array<double, n> tol;
  static_for<n>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    q[i] = G[tri(i, i)];
    qinv[i] = q[i] > 0.0 ? 1.0 / q[i] : 0.0;
    tol[i] = opt.rank_tolerance * q[i];
  });
  SolveInfo info;
  Packed<K> inv;
  bool fast = false;
  if constexpr (K == 6) {
    fast = block_inverse6(G, tol, inv);
  }
  if (fast) {
    info.rank = K;
  } else {
    Packed<K> F = G;
    std::array<double, n> dinv;
    info.rank = ldlt_packed<K>(F, dinv, tol);
    if (info.rank == K) {
      inv = ldlt_packed_inverse<K>(F, dinv);
    }
  }
  if (info.rank == K) {
    double norm2 = 0.0;
    double inorm2 = 0.0;
    static_for<n>([&](auto ic) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t i = decltype(ic)::value;
      double xi = 0.0;
      static_for<n>([&](auto jc) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t j = decltype(jc)::value;
        constexpr std::size_t t = i >= j ? tri(i, j) : tri(j, i);
        xi += inv[t] * b[j];
        if constexpr (j <= i) {
          constexpr double twice = i == j ? 1.0 : 2.0;
          norm2 += twice * G[t] * G[t] * qinv[i] * qinv[j];
          inorm2 += twice * inv[t] * inv[t] * q[i] * q[j];
          out.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = inv[t];
          out.covariance(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) = inv[t];
        }
      });
      component(out.wrench, i) = xi;
    });
    info.condition = std::sqrt(norm2 * inorm2);
    if (info.condition <= opt.max_condition) {
      info.near_singular = false;
      return info;
    }
  }
  normal_solve_damped<K>(G, b, opt, out);
  return info;
}

/// True when every option is in its domain.
inline bool options_valid(const WrenchEstimateOptions& o) noexcept {
  return o.max_condition >= 1.0 && o.damping >= 1e-6 && o.damping <= 1e3 &&
         o.rank_tolerance >= 0.0 && o.rank_tolerance < 1.0 &&
         (o.part == WrenchPart::force || o.part == WrenchPart::wrench ||
          o.part == WrenchPart::automatic);
}

/// Turns an estimate that overflowed (extreme map entries) into a `not_finite` fault.
inline void finite_or_fault(WrenchEstimate& e) noexcept {
  // One sum: a NaN or Inf anywhere (or an overflowing total) makes it non-finite.
  if (std::isfinite(e.wrench.force.sum() + e.wrench.torque.sum() + e.covariance.sum()) &&
      !std::isnan(e.condition)) {
    return;
  }
  e = WrenchEstimate{};
  e.health.set(HealthFlag::not_finite);
}

/// The general estimate, written into `out` (see the public `estimate_wrench`).
template <int N>
inline void estimate_into(const Eigen::Matrix<double, N, 6>& map,
                          const Eigen::Matrix<double, N, 1>& residual,
                          const Eigen::Matrix<double, N, 1>& noise_sd,
                          const WrenchEstimateOptions& options,
                          WrenchEstimate& out) noexcept {
  bool noise_ok = true;
  for (int i = 0; i < N; ++i) {
    noise_ok = noise_ok && noise_sd(i) > 0.0 && std::isfinite(noise_sd(i));
  }
  if (!noise_ok || !options_valid(options)) {
    out.health.set(HealthFlag::invalid_input);
    return;
  }
  if (!map.allFinite() || !residual.allFinite()) {
    out.health.set(HealthFlag::not_finite);
    return;
  }
  const Eigen::Matrix<double, N, 1> w = noise_sd.cwiseInverse().cwiseAbs2();
  if (!w.allFinite()) {
    out.health.set(HealthFlag::invalid_input);
    return;
  }
  if (options.part != WrenchPart::force) {
    const SolveInfo full = normal_solve<6>(map, residual, w, options, out);
    if (!full.near_singular || options.part == WrenchPart::wrench) {
      out.estimated = WrenchPart::wrench;
      out.rank = full.rank;
      out.condition = full.condition;
      out.near_singular = full.near_singular;
      finite_or_fault(out);
      return;
    }
  }
  out.covariance.setZero();
  const SolveInfo f = normal_solve<3>(map, residual, w, options, out);
  out.estimated = WrenchPart::force;
  out.wrench.torque.setZero();
  out.rank = f.rank;
  out.condition = f.condition;
  out.near_singular = f.near_singular;
  finite_or_fault(out);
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
  detail::estimate_into<N>(map, residual, noise_sd, options, out);
  return out;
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
  // Into `out` (one returned object, no copy of the estimate).
  detail::estimate_into<S::size>(sensor.wrench_map(state, body, p_body), residual.value, noise_sd,
                                 options, out);
  out.body = body;
  out.p_body = p_body;
  out.frame = Frame::base;
  return out;
}

}  // namespace forcesense
