/// \file
/// \brief The folded D-H step: pose of frame i in the base from the pose of frame i-1, written as
/// column operations on the rotation so that constant alphas, thetas, a and d cost nothing.
///
/// With `R_{i-1} = [r0 r1 r2]` and `RotX(alpha) = [e0, ca e1 + sa e2, -sa e1 + ca e2]`:
///   u1 = ca r1 + sa r2,  u2 = -sa r1 + ca r2   (the columns after RotX(alpha_{i-1}))
///   x_i = c r0 + s u1,   y_i = -s r0 + c u1,   z_i = u2
///   p_i = p_{i-1} + a_{i-1} r0 + d_i z_i
/// which equals `T_{i-1} RotX TransX RotZ TransZ` (Craig eq. 3.6) term by term.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dh.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense::detail {

/// Holds a constexpr D-H row as a type (Clang 14 rejects class NTTPs holding doubles).
template <class Robot, std::size_t I>
struct LinkRow {
  static constexpr DhLink value = Robot::links[I];
};

template <class Robot>
struct FlangeRow {
  static constexpr DhLink value = Robot::flange;
};

template <class Robot>
struct BaseRow {
  static constexpr DhLink value = base_row<Robot>();
};

/// True when the row is the identity transform at q = 0 (used to skip a fixed row).
constexpr bool is_identity_row(const DhLink& l) {
  return l.type == JointType::revolute && classify_angle(l.alpha_prev) == AngleKind::zero &&
         classify_angle(l.theta_offset) == AngleKind::zero && l.a_prev == 0.0 && l.d == 0.0;
}

/// out = prev * T(row, q). `Row::value` is the constexpr D-H row; `q` is the joint value. With
/// `Fixed` the row is evaluated at q = 0 entirely at compile time (flange and base rows) and `q`
/// is ignored. `out` may not alias `prev`.
template <class Row, bool Fixed = false>
inline void compose_dh(const Isometry3& prev, double q, Isometry3& out) noexcept {
  constexpr DhLink link = Row::value;
  constexpr AngleKind alpha_kind = classify_angle(link.alpha_prev);
  constexpr bool revolute = link.type == JointType::revolute;
  constexpr bool moving_theta = revolute && !Fixed;
  constexpr bool moving_d = !revolute && !Fixed;
  static_cast<void>(q);  // unused on fixed rows

  const auto r0 = prev.linear().col(0);
  const auto r1 = prev.linear().col(1);
  const auto r2 = prev.linear().col(2);

  Vector3 u1;
  Vector3 u2;
  if constexpr (alpha_kind == AngleKind::zero) {
    u1 = r1;
    u2 = r2;
  } else if constexpr (alpha_kind == AngleKind::plus_half_pi) {
    u1 = r2;
    u2 = -r1;
  } else if constexpr (alpha_kind == AngleKind::minus_half_pi) {
    u1 = -r2;
    u2 = r1;
  } else if constexpr (alpha_kind == AngleKind::pi) {
    u1 = -r1;
    u2 = -r2;
  } else {
    constexpr double ca = constexpr_cos(link.alpha_prev);
    constexpr double sa = constexpr_sin(link.alpha_prev);
    u1 = ca * r1 + sa * r2;
    u2 = ca * r2 - sa * r1;
  }

  // Translation first: it reads r0 and z_i = u2 only, so `out` may be written afterwards.
  Vector3 p = prev.translation();
  if constexpr (link.a_prev != 0.0) {
    p += link.a_prev * r0;
  }
  if constexpr (moving_d) {
    p += (q + link.d) * u2;
  } else if constexpr (link.d != 0.0) {
    p += link.d * u2;
  }

  if constexpr (moving_theta) {
    double c;
    double s;
    if constexpr (classify_angle(link.theta_offset) == AngleKind::zero) {
      c = std::cos(q);
      s = std::sin(q);
    } else {
      const double theta = q + link.theta_offset;
      c = std::cos(theta);
      s = std::sin(theta);
    }
    const Vector3 x = c * r0 + s * u1;
    const Vector3 y = c * u1 - s * r0;
    out.linear().col(0) = x;
    out.linear().col(1) = y;
  } else {
    constexpr AngleKind theta_kind = classify_angle(link.theta_offset);
    if constexpr (theta_kind == AngleKind::zero) {
      out.linear().col(0) = r0;
      out.linear().col(1) = u1;
    } else if constexpr (theta_kind == AngleKind::plus_half_pi) {
      const Vector3 x = u1;
      out.linear().col(1) = -r0;
      out.linear().col(0) = x;
    } else if constexpr (theta_kind == AngleKind::minus_half_pi) {
      const Vector3 x = -u1;
      out.linear().col(1) = r0;
      out.linear().col(0) = x;
    } else if constexpr (theta_kind == AngleKind::pi) {
      const Vector3 x = -r0;
      out.linear().col(1) = -u1;
      out.linear().col(0) = x;
    } else {
      constexpr double c = constexpr_cos(link.theta_offset);
      constexpr double s = constexpr_sin(link.theta_offset);
      const Vector3 x = c * r0 + s * u1;
      const Vector3 y = c * u1 - s * r0;
      out.linear().col(0) = x;
      out.linear().col(1) = y;
    }
  }
  out.linear().col(2) = u2;
  out.translation() = p;
}

/// out = a * b for rigid transforms, written as rotation and translation pieces.
inline void compose_rigid(const Isometry3& a, const Isometry3& b, Isometry3& out) noexcept {
  const Vector3 p = a.translation() + a.linear() * b.translation();
  out.linear() = a.linear() * b.linear();
  out.translation() = p;
}

}  // namespace forcesense::detail
