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
#include <forcesense/detail/chain/unroll.hpp>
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

/// Index of (i, j), i >= j, in a packed lower triangle stored row by row.
constexpr std::size_t tri(std::size_t i, std::size_t j) noexcept {
  return i * (i + 1) / 2 + j;
}

/// A packed lower triangle of a K x K matrix.
template <int K>
using Packed = std::array<double, static_cast<std::size_t>(K*(K + 1) / 2)>;

/// In-place semidefinite `L D L^T` of a packed symmetric matrix: L (unit diagonal) below the
/// diagonal, D on it; pivot j <= `tol[j]` becomes 0 with its column. `dinv` receives 1/D (0 for a
/// zero pivot). Fully unrolled at compile time. Returns the rank.
template <int K>
FORCESENSE_DETAIL_INLINE inline int ldlt_packed(Packed<K>& H,
                                                std::array<double, K>& dinv,
                                                const std::array<double, K>& tol) noexcept {
  constexpr auto n = static_cast<std::size_t>(K);
  int rank = 0;
  static_for<n>([&](auto jc) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t j = decltype(jc)::value;
    std::array<double, n> ld{};  // L(j, k) D(k), k < j
    double d = H[tri(j, j)];
    static_for<j>([&](auto kc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t k = decltype(kc)::value;
      ld[k] = H[tri(j, k)] * H[tri(k, k)];
      d -= H[tri(j, k)] * ld[k];
    });
    const bool pivot = d > tol[j];
    rank += pivot ? 1 : 0;
    const double di = pivot ? 1.0 / d : 0.0;
    H[tri(j, j)] = pivot ? d : 0.0;
    dinv[j] = di;
    static_for<n - j - 1>([&](auto ic) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t i = j + 1 + decltype(ic)::value;
      double v = H[tri(i, j)];
      static_for<j>([&](auto kc) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t k = decltype(kc)::value;
        v -= H[tri(i, k)] * ld[k];
      });
      H[tri(i, j)] = v * di;  // 0 for a zero pivot: the column drops out
    });
  });
  return rank;
}

/// The packed inverse `L^-T D^-1 L^-1` of a factored `L D L^T` (zero pivots drop out).
template <int K>
FORCESENSE_DETAIL_INLINE inline Packed<K> ldlt_packed_inverse(
    const Packed<K>& F, const std::array<double, K>& dinv) noexcept {
  constexpr auto n = static_cast<std::size_t>(K);
  Packed<K> X{};  // L^-1, unit diagonal implied, row by row
  static_for<n>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<i>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      double v = -F[tri(i, j)];
      static_for<i - j - 1>([&](auto kc) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t k = j + 1 + decltype(kc)::value;
        v -= F[tri(i, k)] * X[tri(k, j)];
      });
      X[tri(i, j)] = v;
    });
  });
  // inv(i, j) = sum_{k >= i} X(k, i) Y(k, j), Y(k, j) = X(k, j) / D(k), i >= j.
  Packed<K> Y;
  static_for<n>([&](auto kc) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(kc)::value;
    static_for<k + 1>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      Y[tri(k, j)] = (k == j ? 1.0 : X[tri(k, j)]) * dinv[k];
    });
  });
  Packed<K> inv{};
  static_for<n>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<i + 1>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      double v = Y[tri(i, j)];
      static_for<n - i - 1>([&](auto kc) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t k = i + 1 + decltype(kc)::value;
        v += X[tri(k, i)] * Y[tri(k, j)];
      });
      inv[tri(i, j)] = v;
    });
  });
  return inv;
}

/// The packed inverse of a symmetric positive definite 6 x 6 `G` by 3 x 3 blocks (adjugates and
/// the Schur complement: two divisions, short dependency chains), when every pivot of its
/// `L D L^T` passes `D_j > tol[j]`; false (and `inv` unspecified) otherwise, or when a block
/// determinant is out of the normal range, in which case the caller factors `G` instead. The
/// pivots follow from the leading principal minors, `D_j = M_(j+1) / M_j`, so the test needs no
/// division.
FORCESENSE_DETAIL_INLINE inline bool block_inverse6(const Packed<6>& G,
                                                    const std::array<double, 6>& tol,
                                                    Packed<6>& inv) noexcept {
  // Adjugate of the symmetric 3 x 3 (a00, a10, a11, a20, a21, a22), packed like `tri`; its
  // determinant and its 2 x 2 leading minor c[5].
  const auto adjugate = [](double a00, double a10, double a11, double a20, double a21, double a22,
                           std::array<double, 6>& c) FORCESENSE_DETAIL_INLINE {
    c[0] = a11 * a22 - a21 * a21;
    c[1] = a20 * a21 - a10 * a22;
    c[2] = a00 * a22 - a20 * a20;
    c[3] = a10 * a21 - a11 * a20;
    c[4] = a10 * a20 - a00 * a21;
    c[5] = a00 * a11 - a10 * a10;
    return a00 * c[0] + a10 * c[1] + a20 * c[3];
  };
  constexpr double smallest = std::numeric_limits<double>::min();
  constexpr double largest = std::numeric_limits<double>::max();
  std::array<double, 6> ca;
  const double det_a = adjugate(G[0], G[1], G[2], G[3], G[4], G[5], ca);
  const bool a_ok = G[0] > tol[0] && ca[5] > tol[1] * G[0] && det_a > tol[2] * ca[5] &&
                    det_a >= smallest && det_a <= largest;
  const double ra = 1.0 / det_a;
  std::array<double, 6> ai;  // A^-1, packed
  static_for<6>([&](auto t) FORCESENSE_DETAIL_INLINE { ai[t] = ca[t] * ra; });
  const auto at = [&](std::size_t i, std::size_t j) { return ai[i >= j ? tri(i, j) : tri(j, i)]; };
  // B(i, j) = G(i, 3 + j); X = A^-1 B.
  std::array<double, 9> x;
  static_for<3>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<3>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      x[3 * i + j] =
          at(i, 0) * G[tri(3 + j, 0)] + at(i, 1) * G[tri(3 + j, 1)] + at(i, 2) * G[tri(3 + j, 2)];
    });
  });
  // S = C - B^T X, packed.
  std::array<double, 6> sc;
  static_for<3>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<i + 1>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      sc[tri(i, j)] =
          G[tri(3 + i, 3 + j)] -
          (G[tri(3 + i, 0)] * x[j] + G[tri(3 + i, 1)] * x[3 + j] + G[tri(3 + i, 2)] * x[6 + j]);
    });
  });
  std::array<double, 6> cs;
  const double det_s = adjugate(sc[0], sc[1], sc[2], sc[3], sc[4], sc[5], cs);
  const bool s_ok = sc[0] > tol[3] && cs[5] > tol[4] * sc[0] && det_s > tol[5] * cs[5] &&
                    det_s >= smallest && det_s <= largest;
  const double rs = 1.0 / det_s;
  static_for<3>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<i + 1>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      inv[tri(3 + i, 3 + j)] = cs[tri(i, j)] * rs;
    });
  });
  const auto st = [&](std::size_t i, std::size_t j) {
    return inv[i >= j ? tri(3 + i, 3 + j) : tri(3 + j, 3 + i)];
  };
  // Y = X S^-1; G^-1 = [A^-1 + Y X^T, -Y; -Y^T, S^-1].
  std::array<double, 9> y;
  static_for<3>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<3>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      y[3 * i + j] = x[3 * i] * st(0, j) + x[3 * i + 1] * st(1, j) + x[3 * i + 2] * st(2, j);
      inv[tri(3 + j, i)] = -y[3 * i + j];
    });
  });
  static_for<3>([&](auto ic) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t i = decltype(ic)::value;
    static_for<i + 1>([&](auto jc) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jc)::value;
      inv[tri(i, j)] = ai[tri(i, j)] + (y[3 * i] * x[3 * j] + y[3 * i + 1] * x[3 * j + 1] +
                                        y[3 * i + 2] * x[3 * j + 2]);
    });
  });
  return a_ok && s_ok;
}

/// A packed symmetric matrix as a full one.
template <int K>
inline Eigen::Matrix<double, K, K> unpack(const Packed<K>& P) noexcept {
  Eigen::Matrix<double, K, K> M;
  for (int i = 0; i < K; ++i) {
    for (int j = 0; j <= i; ++j) {
      M(i, j) = P[tri(static_cast<std::size_t>(i), static_cast<std::size_t>(j))];
      M(j, i) = M(i, j);
    }
  }
  return M;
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
