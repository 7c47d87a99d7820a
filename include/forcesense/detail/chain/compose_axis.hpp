/// \file
/// \brief The folded step of an axis row (chain/axis_link.hpp): a fixed transform `[R p]` then a
/// rotation about, or translation along, a unit axis a, on the columns of the previous pose.
///
/// With `T_{i-1} = [r0 r1 r2 | o]`, the fixed part gives `u_j = sum_m R_mj r_m` and
/// `o' = o + sum_m p_m r_m`; the motion then gives, for a = +-e_k (k, i, j cyclic) and
/// `s` the sign of a times sin q, `x_i = c u_i + s u_j`, `x_j = c u_j - s u_i`, `x_k = u_k`
/// (RotK(q) column by column), and for a general axis `x_j = c u_j + s U (a x e_j) +
/// (1 - c) a_j U a` (Rodrigues); a prismatic joint moves `o'` by `q U a`. Constant entries of
/// 0 and +-1 cost nothing: every sum is folded at compile time (`fold3`).
///
/// A row is a type with `static constexpr std::array<double, 12> values` (R row-major, then p),
/// `static constexpr std::array<double, 3> axis`, `static constexpr int axis_index` (0, 1, 2 for
/// +-x, +-y, +-z, 3 for a general axis), `static constexpr double axis_sign` (+-1) and
/// `static constexpr bool revolute`; a fixed transform is the same without the axis members.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense::detail {

/// Entry I of `Src::values`, as a type (the factor of one folded term).
template <class Src, std::size_t I>
struct Entry {
  static constexpr double value = Src::values[I];
};

/// k x for a compile-time factor `K::value` of +-1 or other (zero is handled by the callers).
template <class K, class T>
FORCESENSE_DETAIL_INLINE inline T scaled(const T& x) noexcept {
  if constexpr (K::value == 1.0) {
    return x;
  } else if constexpr (K::value == -1.0) {
    return -x;
  } else {
    return K::value * x;
  }
}

/// acc + k x for a compile-time factor `K::value`: nothing for 0, an addition for +-1.
template <class K, class T>
FORCESENSE_DETAIL_INLINE inline T accumulate(const T& acc, const T& x) noexcept {
  if constexpr (K::value == 0.0) {
    return acc;
  } else if constexpr (K::value == 1.0) {
    return acc + x;
  } else if constexpr (K::value == -1.0) {
    return acc - x;
  } else {
    return acc + K::value * x;
  }
}

/// `v[I0] x0 + v[I1] x1 + v[I2] x2` with v = `Src::values`, zero terms dropped at compile time
/// (all three zero: `zero`).
template <class Src, std::size_t I0, std::size_t I1, std::size_t I2, class T>
FORCESENSE_DETAIL_INLINE inline T fold3(const T& x0,
                                        const T& x1,
                                        const T& x2,
                                        const T& zero) noexcept {
  using K0 = Entry<Src, I0>;
  using K1 = Entry<Src, I1>;
  using K2 = Entry<Src, I2>;
  if constexpr (K0::value != 0.0) {
    return accumulate<K2>(accumulate<K1>(scaled<K0>(x0), x1), x2);
  } else if constexpr (K1::value != 0.0) {
    return accumulate<K2>(scaled<K1>(x1), x2);
  } else if constexpr (K2::value != 0.0) {
    return scaled<K2>(x2);
  } else {
    return zero;
  }
}

/// out = prev * [R p] for the constant transform `Fixed` (see the file comment). `out` may not
/// alias `prev`.
template <class Fixed>
FORCESENSE_DETAIL_INLINE inline void compose_fixed(const Isometry3& prev, Isometry3& out) noexcept {
  const double* P = prev.data();
  double* O = out.data();
  const V4 r0 = load4(P);
  const V4 r1 = load4(P + 4);
  const V4 r2 = load4(P + 8);
  const V4 zero{{0.0, 0.0, 0.0, 0.0}};
  store4(fold3<Fixed, 0, 3, 6>(r0, r1, r2, zero), O);
  store4(fold3<Fixed, 1, 4, 7>(r0, r1, r2, zero), O + 4);
  store4(fold3<Fixed, 2, 5, 8>(r0, r1, r2, zero), O + 8);
  using P0 = Entry<Fixed, 9>;
  using P1 = Entry<Fixed, 10>;
  using P2 = Entry<Fixed, 11>;
  store4(accumulate<P2>(accumulate<P1>(accumulate<P0>(load4(P + 12), r0), r1), r2), O + 12);
}

/// out = prev * [R p] * Motion(a, q) for the axis row `Row`; `c`, `s` are cos q and sin q of a
/// revolute row (unused otherwise). With `Fixed` only the fixed part is applied. `out` may not
/// alias `prev`.
template <class Row, bool Fixed = false>
FORCESENSE_DETAIL_INLINE inline void compose_axis(
    const Isometry3& prev, double q, double c, double s, Isometry3& out) noexcept {
  static_cast<void>(q);
  static_cast<void>(c);
  static_cast<void>(s);
  const double* P = prev.data();
  double* O = out.data();
  const V4 r0 = load4(P);
  const V4 r1 = load4(P + 4);
  const V4 r2 = load4(P + 8);
  const V4 zero{{0.0, 0.0, 0.0, 0.0}};
  const V4 u[3] = {fold3<Row, 0, 3, 6>(r0, r1, r2, zero), fold3<Row, 1, 4, 7>(r0, r1, r2, zero),
                   fold3<Row, 2, 5, 8>(r0, r1, r2, zero)};
  using P0 = Entry<Row, 9>;
  using P1 = Entry<Row, 10>;
  using P2 = Entry<Row, 11>;
  V4 o = accumulate<P2>(accumulate<P1>(accumulate<P0>(load4(P + 12), r0), r1), r2);
  constexpr int k = Row::axis_index;
  if constexpr (Fixed || !Row::revolute) {
    for (int j = 0; j < 3; ++j) {
      store4(u[j], O + 4 * j);
    }
    if constexpr (!Fixed) {  // prismatic: o' + q U a
      if constexpr (k < 3) {
        o = o + (Row::axis_sign * q) * u[k];
      } else {
        o = o + q * (Row::axis[0] * u[0] + Row::axis[1] * u[1] + Row::axis[2] * u[2]);
      }
    }
  } else if constexpr (k < 3) {
    constexpr int i = (k + 1) % 3;
    constexpr int j = (k + 2) % 3;
    const double sn = Row::axis_sign == 1.0 ? s : -s;
    store4(c * u[i] + sn * u[j], O + 4 * i);
    store4(c * u[j] - sn * u[i], O + 4 * j);
    store4(u[k], O + 4 * k);
  } else {
    constexpr double ax = Row::axis[0];
    constexpr double ay = Row::axis[1];
    constexpr double az = Row::axis[2];
    const V4 w = ax * u[0] + ay * u[1] + az * u[2];  // U a
    const double t = 1.0 - c;
    store4(c * u[0] + s * (az * u[1] - ay * u[2]) + (t * ax) * w, O);      // a x e0 = (0, az, -ay)
    store4(c * u[1] + s * (ax * u[2] - az * u[0]) + (t * ay) * w, O + 4);  // (-az, 0, ax)
    store4(c * u[2] + s * (ay * u[0] - ax * u[1]) + (t * az) * w, O + 8);  // (ay, -ax, 0)
  }
  store4(o, O + 12);
}

/// Rot(a, q)^T v (`Inverse` false: Rot(a, q) v) for the axis of a revolute row; `c`, `s` are
/// cos q and sin q.
template <class Row, bool Inverse>
FORCESENSE_DETAIL_INLINE inline V3 axis_rotate(const V3& v, double c, double s) noexcept {
  constexpr int k = Row::axis_index;
  const double sn = (Row::axis_sign == 1.0) == Inverse ? s : -s;
  if constexpr (k < 3) {
    constexpr int i = (k + 1) % 3;
    constexpr int j = (k + 2) % 3;
    double in[3] = {v.x, v.y, v.z};
    double r[3];
    r[i] = c * in[i] + sn * in[j];
    r[j] = c * in[j] - sn * in[i];
    r[k] = in[k];
    return {r[0], r[1], r[2]};
  } else {
    constexpr V3 a{Row::axis[0], Row::axis[1], Row::axis[2]};
    // Rot v = c v + s (a x v) + (1 - c)(a . v) a; the inverse flips s (here: sn = -s).
    return c * v - sn * const_cross(a, v) + ((1.0 - c) * dot(a, v)) * a;
  }
}

/// v given in frame i-1, expressed in frame i of the axis row `Row`: `Rot(a, q)^T R^T v`.
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 axis_to_child(const V3& v, double c, double s) noexcept {
  const V3 u{fold3<Row, 0, 3, 6>(v.x, v.y, v.z, 0.0), fold3<Row, 1, 4, 7>(v.x, v.y, v.z, 0.0),
             fold3<Row, 2, 5, 8>(v.x, v.y, v.z, 0.0)};
  if constexpr (Row::revolute) {
    return axis_rotate<Row, true>(u, c, s);
  } else {
    static_cast<void>(c);
    static_cast<void>(s);
    return u;
  }
}

/// v given in frame i of the axis row `Row`, expressed in frame i-1: `R Rot(a, q) v`.
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 axis_to_parent(const V3& v, double c, double s) noexcept {
  V3 u = v;
  if constexpr (Row::revolute) {
    u = axis_rotate<Row, false>(v, c, s);
  } else {
    static_cast<void>(c);
    static_cast<void>(s);
  }
  return {fold3<Row, 0, 1, 2>(u.x, u.y, u.z, 0.0), fold3<Row, 3, 4, 5>(u.x, u.y, u.z, 0.0),
          fold3<Row, 6, 7, 8>(u.x, u.y, u.z, 0.0)};
}

/// Origin of frame i in frame i-1 for the axis row `Row`: p, plus q R a for a prismatic row.
template <class Row>
FORCESENSE_DETAIL_INLINE constexpr V3 axis_offset(double q) noexcept {
  constexpr V3 p{Row::values[9], Row::values[10], Row::values[11]};
  if constexpr (Row::revolute) {
    static_cast<void>(q);
    return p;
  } else {
    constexpr V3 Ra{Row::values[0] * Row::axis[0] + Row::values[1] * Row::axis[1] +
                        Row::values[2] * Row::axis[2],
                    Row::values[3] * Row::axis[0] + Row::values[4] * Row::axis[1] +
                        Row::values[5] * Row::axis[2],
                    Row::values[6] * Row::axis[0] + Row::values[7] * Row::axis[1] +
                        Row::values[8] * Row::axis[2]};
    return p + q * Ra;
  }
}

}  // namespace forcesense::detail
