/// \file
/// \brief Fixed-size symmetric kernels on a packed lower triangle: a semidefinite `L D L^T` with a
/// per-pivot rank test, the inverse from it, a 3 x 3 block inverse of a 6 x 6 matrix, and the
/// unpacking to a full matrix. Fully unrolled, noexcept, no allocation (the normal equations of
/// isolation/wrench_estimate.hpp).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include <forcesense/config.hpp>
#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense::detail {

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

}  // namespace forcesense::detail
