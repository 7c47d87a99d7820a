/// \file
/// \brief The per-row operations of the chain kernels, dispatched at compile time on the row
/// adapter (`Row::is_axis`): D-H rows (compose.hpp) or axis rows (compose_axis.hpp). For a D-H
/// row every function here is exactly the D-H expression (the joint axis is z), so the D-H
/// kernels are unchanged.
#pragma once

#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/chain/compose.hpp>
#include <forcesense/detail/chain/compose_axis.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense::detail {

/// out = prev * T(row, q); see `compose_dh` and `compose_axis`.
template <class Row, bool Fixed = false>
FORCESENSE_DETAIL_INLINE inline void compose_row(
    const Isometry3& prev, double q, double c, double s, Isometry3& out) noexcept {
  if constexpr (Row::is_axis) {
    compose_axis<Row, Fixed>(prev, q, c, s, out);
  } else {
    compose_dh<Row, Fixed>(prev, q, c, s, out);
  }
}

/// v given in frame i-1, expressed in frame i.
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 row_to_child(const V3& v, double c, double s) noexcept {
  if constexpr (Row::is_axis) {
    return axis_to_child<Row>(v, c, s);
  } else {
    return to_child<Row>(v, c, s);
  }
}

/// v given in frame i, expressed in frame i-1.
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 row_to_parent(const V3& v, double c, double s) noexcept {
  if constexpr (Row::is_axis) {
    return axis_to_parent<Row>(v, c, s);
  } else {
    return to_parent<Row>(v, c, s);
  }
}

/// Origin of frame i in frame i-1 (q: the joint value, read by prismatic rows only).
template <class Row>
FORCESENSE_DETAIL_INLINE constexpr V3 row_origin(double q) noexcept {
  if constexpr (Row::is_axis) {
    return axis_offset<Row>(q);
  } else {
    return row_offset<Row>(q);
  }
}

/// The joint axis of row `Row` in the coordinates of the frame's parent, from the view of
/// frame i (z for D-H rows).
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 joint_axis(const FrameView& frame) noexcept {
  if constexpr (!Row::is_axis) {
    return frame.z();
  } else if constexpr (Row::axis_index < 3) {
    const V3 column = col3(frame.m4, Row::axis_index);
    if constexpr (Row::axis_sign == 1.0) {
      return column;
    } else {
      return -column;
    }
  } else {
    return frame.rotate(V3{Row::axis[0], Row::axis[1], Row::axis[2]});
  }
}

/// a . v: the component of v (frame i) along the joint axis a (z for D-H rows).
template <class Row>
FORCESENSE_DETAIL_INLINE inline double along_axis(const V3& v) noexcept {
  if constexpr (!Row::is_axis) {
    return v.z;
  } else if constexpr (Row::axis_index < 3) {
    const double x[3] = {v.x, v.y, v.z};
    return Row::axis_sign == 1.0 ? x[Row::axis_index] : -x[Row::axis_index];
  } else {
    return dot(V3{Row::axis[0], Row::axis[1], Row::axis[2]}, v);
  }
}

/// v + a x (frame i, a the joint axis; z for D-H rows).
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 plus_axis(const V3& v, double x) noexcept {
  if constexpr (!Row::is_axis) {
    return {v.x, v.y, v.z + x};
  } else if constexpr (Row::axis_index < 3) {
    double r[3] = {v.x, v.y, v.z};
    r[Row::axis_index] += Row::axis_sign == 1.0 ? x : -x;
    return {r[0], r[1], r[2]};
  } else {
    return v + x * V3{Row::axis[0], Row::axis[1], Row::axis[2]};
  }
}

/// w x a qd + a qdd (frame i, a the joint axis; for D-H rows (w.y qd, -w.x qd, qdd)).
template <class Row>
FORCESENSE_DETAIL_INLINE inline V3 axis_rate(const V3& w, double qd, double qdd) noexcept {
  if constexpr (!Row::is_axis) {
    return {w.y * qd, -w.x * qd, qdd};
  } else if constexpr (Row::axis_index < 3) {
    constexpr int k = Row::axis_index;
    constexpr int i = (k + 1) % 3;
    constexpr int j = (k + 2) % 3;
    // w x e_k = w_j e_i - w_i e_j (k, i, j cyclic)
    const double in[3] = {w.x, w.y, w.z};
    const double sqd = Row::axis_sign == 1.0 ? qd : -qd;
    double r[3];
    r[i] = in[j] * sqd;
    r[j] = -in[i] * sqd;
    r[k] = Row::axis_sign == 1.0 ? qdd : -qdd;
    return {r[0], r[1], r[2]};
  } else {
    constexpr V3 a{Row::axis[0], Row::axis[1], Row::axis[2]};
    return qd * cross_const(w, a) + qdd * a;
  }
}

/// Carries a pair from the frame of row `Child` into its parent's: a force f and its moment h
/// about the child's origin (or a linear and an angular momentum), f' = R f and
/// h' = R h + r x f' with r the child's origin in the parent frame (constant for a revolute
/// row, folded at compile time when zero; `q` is the prismatic joint's value, unused otherwise).
template <class Child>
FORCESENSE_DETAIL_INLINE inline void pair_to_parent(
    V3& f, V3& h, double c, double s, double q) noexcept {
  f = row_to_parent<Child>(f, c, s);
  h = row_to_parent<Child>(h, c, s);
  if constexpr (Child::revolute) {
    constexpr V3 r = row_origin<Child>(0.0);
    if constexpr (r.x != 0.0 || r.y != 0.0 || r.z != 0.0) {
      h += const_cross(r, f);
    }
  } else {
    h += cross(row_origin<Child>(q), f);
  }
}

}  // namespace forcesense::detail
