/// \file
/// \brief The folded D-H step: pose of frame i in the base from the pose of frame i-1, written as
/// column operations on the rotation so that constant alphas, thetas, a and d cost nothing.
///
/// With `R_{i-1} = [r0 r1 r2]` and `RotX(alpha) = [e0, ca e1 + sa e2, -sa e1 + ca e2]`:
///   u1 = ca r1 + sa r2,  u2 = -sa r1 + ca r2   (the columns after RotX(alpha_{i-1}))
///   x_i = c r0 + s u1,   y_i = -s r0 + c u1,   z_i = u2
///   p_i = p_{i-1} + a_{i-1} r0 + d_i z_i
/// which equals `T_{i-1} RotX TransX RotZ TransZ` (Craig eq. 3.6) term by term.
///
/// A row is a type with `static constexpr double alpha_prev, a_prev, d, theta_offset` and
/// `static constexpr bool revolute` (the chain layer adapts its `DhLink` rows to this), so that
/// this header depends on nothing above `detail/` and `core/`.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense::detail {

/// out = prev * T(row, q). `Row` is the constexpr D-H row (see the file comment); `q` is the joint
/// value, and for a moving revolute row `c`, `s` are cos and sin of `q + theta_offset` (computed
/// for all joints at once by the caller). With `Fixed` the row is evaluated at q = 0 entirely at
/// compile time (flange and base rows) and `q`, `c`, `s` are ignored. `out` may not alias `prev`.
///
/// Works on whole columns of the 4x4 storage (two SSE2 packets each): rotation columns end in 0
/// and the translation column in 1, and every step below keeps that bottom row exact (`prev`
/// must have the bottom row 0 0 0 1).
template <class Row, bool Fixed = false>
FORCESENSE_DETAIL_INLINE inline void compose_dh(
    const Isometry3& prev, double q, double c, double s, Isometry3& out) noexcept {
  constexpr AngleKind alpha_kind = classify_angle(Row::alpha_prev);
  constexpr bool revolute = Row::revolute;
  constexpr bool moving_theta = revolute && !Fixed;
  constexpr bool moving_d = !revolute && !Fixed;
  static_cast<void>(q);  // unused on fixed and revolute rows
  static_cast<void>(c);  // unused on fixed and prismatic rows
  static_cast<void>(s);

  const double* P = prev.data();
  double* O = out.data();
  const V4 r0 = load4(P);

  V4 u1;
  V4 u2;
  if constexpr (alpha_kind == AngleKind::zero) {
    u1 = load4(P + 4);
    u2 = load4(P + 8);
  } else if constexpr (alpha_kind == AngleKind::plus_half_pi) {
    u1 = load4(P + 8);
    u2 = -load4(P + 4);
  } else if constexpr (alpha_kind == AngleKind::minus_half_pi) {
    u1 = -load4(P + 8);
    u2 = load4(P + 4);
  } else if constexpr (alpha_kind == AngleKind::pi) {
    u1 = -load4(P + 4);
    u2 = -load4(P + 8);
  } else {
    constexpr double ca = constexpr_cos(Row::alpha_prev);
    constexpr double sa = constexpr_sin(Row::alpha_prev);
    u1 = ca * load4(P + 4) + sa * load4(P + 8);
    u2 = ca * load4(P + 8) - sa * load4(P + 4);
  }

  V4 p = load4(P + 12);
  if constexpr (Row::a_prev != 0.0) {
    p = p + Row::a_prev * r0;
  }
  if constexpr (moving_d) {
    p = p + (q + Row::d) * u2;
  } else if constexpr (Row::d != 0.0) {
    p = p + Row::d * u2;
  }

  if constexpr (moving_theta) {
    store4(c * r0 + s * u1, O);
    store4(c * u1 - s * r0, O + 4);
  } else {
    constexpr AngleKind theta_kind = classify_angle(Row::theta_offset);
    if constexpr (theta_kind == AngleKind::zero) {
      store4(r0, O);
      store4(u1, O + 4);
    } else if constexpr (theta_kind == AngleKind::plus_half_pi) {
      store4(u1, O);
      store4(-r0, O + 4);
    } else if constexpr (theta_kind == AngleKind::minus_half_pi) {
      store4(-u1, O);
      store4(r0, O + 4);
    } else if constexpr (theta_kind == AngleKind::pi) {
      store4(-r0, O);
      store4(-u1, O + 4);
    } else {
      constexpr double ct = constexpr_cos(Row::theta_offset);
      constexpr double st = constexpr_sin(Row::theta_offset);
      store4(ct * r0 + st * u1, O);
      store4(ct * u1 - st * r0, O + 4);
    }
  }
  store4(u2, O + 8);
  store4(p, O + 12);
}

/// v given in frame i-1, expressed in frame i of the D-H row `Row`: `R^T v` with
/// `R = RotX(alpha_{i-1}) RotZ(theta_i)`; `c`, `s` are cos and sin of theta_i. Constant alphas of
/// 0, +-90 and 180 degrees are exact permutations and sign changes.
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 to_child(const V3& v, double c, double s) noexcept {
  constexpr AngleKind kind = classify_angle(Row::alpha_prev);
  V3 u;  // RotX(alpha)^T v
  if constexpr (kind == AngleKind::zero) {
    u = v;
  } else if constexpr (kind == AngleKind::plus_half_pi) {
    u = {v.x, v.z, -v.y};
  } else if constexpr (kind == AngleKind::minus_half_pi) {
    u = {v.x, -v.z, v.y};
  } else if constexpr (kind == AngleKind::pi) {
    u = {v.x, -v.y, -v.z};
  } else {
    constexpr double ca = constexpr_cos(Row::alpha_prev);
    constexpr double sa = constexpr_sin(Row::alpha_prev);
    u = {v.x, ca * v.y + sa * v.z, ca * v.z - sa * v.y};
  }
  return {c * u.x + s * u.y, c * u.y - s * u.x, u.z};  // RotZ(theta)^T u
}

/// v given in frame i of the D-H row `Row`, expressed in frame i-1: `R v` (see `to_child`).
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 to_parent(const V3& v, double c, double s) noexcept {
  const V3 u{c * v.x - s * v.y, s * v.x + c * v.y, v.z};  // RotZ(theta) v
  constexpr AngleKind kind = classify_angle(Row::alpha_prev);
  if constexpr (kind == AngleKind::zero) {
    return u;
  } else if constexpr (kind == AngleKind::plus_half_pi) {
    return {u.x, -u.z, u.y};
  } else if constexpr (kind == AngleKind::minus_half_pi) {
    return {u.x, u.z, -u.y};
  } else if constexpr (kind == AngleKind::pi) {
    return {u.x, -u.y, -u.z};
  } else {
    constexpr double ca = constexpr_cos(Row::alpha_prev);
    constexpr double sa = constexpr_sin(Row::alpha_prev);
    return {u.x, ca * u.y - sa * u.z, sa * u.y + ca * u.z};
  }
}

/// Origin of frame i in frame i-1 for the D-H row `Row`: `(a_{i-1}, -sin(alpha) d, cos(alpha) d)`
/// with `d = Row::d` (revolute) or `q + Row::d` (prismatic).
template <class Row>
FORCESENSE_DETAIL_INLINE constexpr V3 row_offset(double q) noexcept {
  constexpr double ca = exact_cos(Row::alpha_prev);
  constexpr double sa = exact_sin(Row::alpha_prev);
  if constexpr (Row::revolute) {
    static_cast<void>(q);
    constexpr V3 p{Row::a_prev, -sa * Row::d, ca * Row::d};
    return p;
  } else {
    const double d = q + Row::d;
    return {Row::a_prev, -sa * d, ca * d};
  }
}

/// out = a * b for rigid transforms, written as rotation and translation pieces (bottom row of
/// `out` set to 0 0 0 1).
FORCESENSE_DETAIL_INLINE inline void compose_rigid(const Isometry3& a,
                                                   const Isometry3& b,
                                                   Isometry3& out) noexcept {
  const double* A = a.data();
  const double* B = b.data();
  double* O = out.data();
  V4 col[4];
  for (int j = 0; j < 4; ++j) {
    col[j] = B[4 * j] * load4(A) + B[4 * j + 1] * load4(A + 4) + B[4 * j + 2] * load4(A + 8);
  }
  col[3] = col[3] + load4(A + 12);
  for (int j = 0; j < 4; ++j) {
    store4(col[j], O + 4 * j);
  }
  O[3] = 0.0;
  O[7] = 0.0;
  O[11] = 0.0;
  O[15] = 1.0;
}

}  // namespace forcesense::detail
