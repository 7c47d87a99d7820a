/// \file
/// \brief Sine and cosine of N angles at once, for the joint angles of a chain.
///
/// Cody-Waite reduction by pi/2 in two parts and the fdlibm kernel polynomials on
/// [-pi/4, pi/4] (Sun Microsystems fdlibm k_sin.c, k_cos.c, e_rem_pio2.c): error within a few
/// units in the last place for |x| < 2^20 pi/2, written branch-free over an array so the compiler
/// can keep N independent evaluations in flight (and vectorise them). Angles beyond that range
/// (or non-finite ones, which callers exclude beforehand) go through std::sin and std::cos.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense::detail {

/// Array length N rounded up to an even count, so that GCC's -O2 vectoriser (which takes no
/// epilogue loops) can use two-lane SSE2 operations.
template <std::size_t N>
inline constexpr std::size_t padded_size = (N + 1) / 2 * 2;

/// s[i] = sin(x[i]), c[i] = cos(x[i]) for every i < M (M even; pad unused lanes with 0).
template <std::size_t M>
FORCESENSE_DETAIL_INLINE inline void sincos_array(const std::array<double, M>& x,
                                                  std::array<double, M>& s,
                                                  std::array<double, M>& c) noexcept {
  static_assert(M % 2 == 0, "pad the array with padded_size<N>");
  constexpr double reduction_limit = 1.6e6;  // below 2^20 pi/2: k pio2_1 is exact
  double largest = 0.0;
  for (std::size_t i = 0; i < M; ++i) {
    largest = std::max(largest, std::abs(x[i]));
  }
  if (!(largest < reduction_limit)) {
    for (std::size_t i = 0; i < M; ++i) {
      s[i] = std::sin(x[i]);
      c[i] = std::cos(x[i]);
    }
    return;
  }
  // fdlibm e_rem_pio2.c: pi/2 split so that k * pio2_1 is exact for |k| < 2^20.
  constexpr double inv_pio2 = 6.36619772367581382433e-01;
  constexpr double pio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double pio2_1t = 6.07710050650619224932e-11;  // pi/2 - pio2_1
  constexpr double round_magic = 6755399441055744.0;  // 1.5 * 2^52: (v + magic) - magic rounds v
  // fdlibm k_sin.c and k_cos.c minimax coefficients on [-pi/4, pi/4].
  constexpr double s1 = -1.66666666666666324348e-01;
  constexpr double s2 = 8.33333333332248946124e-03;
  constexpr double s3 = -1.98412698298579493134e-04;
  constexpr double s4 = 2.75573137070700676789e-06;
  constexpr double s5 = -2.50507602534068634195e-08;
  constexpr double s6 = 1.58969099521155010221e-10;
  constexpr double c1 = 4.16666666666666019037e-02;
  constexpr double c2 = -1.38888888888741095749e-03;
  constexpr double c3 = 2.48015872894767294178e-05;
  constexpr double c4 = -2.75573143513906633035e-07;
  constexpr double c5 = 2.08757232129817482790e-09;
  constexpr double c6 = -1.13596475577881948265e-11;
  for (std::size_t i = 0; i < M; ++i) {
    const double k = (x[i] * inv_pio2 + round_magic) - round_magic;
    // Absolute error of r below |k| 1e-26: enough for sine and cosine to 1e-16 absolute.
    const double r = (x[i] - k * pio2_1) - k * pio2_1t;
    const double z = r * r;
    const double z2 = z * z;
    const double z4 = z2 * z2;
    // Estrin's scheme: shorter dependency chains than Horner for the same polynomial.
    const double ps = (s1 + z * s2) + z2 * (s3 + z * s4) + z4 * (s5 + z * s6);
    const double pc = (c1 + z * c2) + z2 * (c3 + z * c4) + z4 * (c5 + z * c6);
    const double sr = r + r * z * ps;
    const double cr = (1.0 - 0.5 * z) + z2 * pc;
    // Quadrant n = k - 4 round(k / 4) in {-2, -1, 0, 1, 2}, selected with exact small-integer
    // arithmetic instead of branches: n even -> (+-sr, +-cr), n odd -> (n cr, -n sr).
    const double n = k - 4.0 * ((0.25 * k + round_magic) - round_magic);
    const double abs_n = std::abs(n);                      // 0, 1 or 2
    const double odd = abs_n * (2.0 - abs_n);              // 1 when |n| == 1, else 0
    const double even_sign = (1.0 - odd) * (1.0 - abs_n);  // +1 (n = 0), -1 (|n| = 2), 0 (odd)
    s[i] = even_sign * sr + odd * n * cr;
    c[i] = even_sign * cr - odd * n * sr;
  }
}

}  // namespace forcesense::detail
