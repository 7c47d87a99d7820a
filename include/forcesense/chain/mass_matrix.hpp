/// \file
/// \brief The joint-space mass matrix `M(q)` (composite-rigid-body algorithm) and the
/// Coriolis-transpose product `C(q, qd)^T qd` of a `ChainState`, for momentum observers.
///
/// Both kernels work like `inverse_dynamics` (dynamics.hpp): every vector in the frame of its
/// link, so that CoGs, inertia tensors and the D-H offsets `r_i = (a_{i-1}, -sin(alpha_{i-1}) d_i,
/// cos(alpha_{i-1}) d_i)` are compile-time constants, a change of frame is
/// `R_i = RotX(alpha_{i-1}) RotZ(theta_i)` with cos and sin of theta_i from the state, and the
/// loops over the links are unrolled at compile time. A point-mass payload rides on the tool
/// (its mass and CoG; `Payload::inertia_cog` is not read here, unlike `inverse_dynamics`, so the
/// two agree for point-mass payloads); links with `has_inertia == false` are point masses at their
/// CoG.
///
/// `C` is the Christoffel-symbol Coriolis matrix, `C_ij = sum_k c_ijk qd_k` with
/// `c_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2`, for which `dM/dt = C + C^T`. `C qd`
/// (the same for every factorisation) is `inverse_dynamics(q, qd, 0, g = 0)`.
///
/// Fail-safe (chain.hpp): given an invalid state or a non-finite input, each function fills its
/// output with NaN and returns false.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/chain/compose.hpp>
#include <forcesense/detail/chain/rows.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense {

/// \brief The `dof x dof` joint-space mass matrix of a chain [kg m^2, kg m or kg].
template <class ChainT>
using MassMatrix = Eigen::Matrix<double, ChainT::dof, ChainT::dof>;

namespace detail {

/// A symmetric 3x3 matrix, entries in the order of `LinkMass::inertia`.
struct Sym3 {
  double xx;
  double yy;
  double zz;
  double xy;
  double xz;
  double yz;
};

/// Mass properties of a (composite) rigid body about the origin of the frame they are given in:
/// mass `m`, first moment `h = m c` and rotational inertia `I` about the origin.
struct BodyInertia {
  double m;
  V3 h;
  Sym3 I;
};

FORCESENSE_DETAIL_INLINE inline BodyInertia operator+(const BodyInertia& a,
                                                      const BodyInertia& b) noexcept {
  return {a.m + b.m,
          a.h + b.h,
          {a.I.xx + b.I.xx, a.I.yy + b.I.yy, a.I.zz + b.I.zz, a.I.xy + b.I.xy, a.I.xz + b.I.xz,
           a.I.yz + b.I.yz}};
}

/// S v for a compile-time S (see `cmul`: zero entries drop their terms).
FORCESENSE_DETAIL_INLINE inline V3 sym_mul_const(const Sym3& S, const V3& v) noexcept {
  return {cmul(S.xx, v.x) + cmul(S.xy, v.y) + cmul(S.xz, v.z),
          cmul(S.xy, v.x) + cmul(S.yy, v.y) + cmul(S.yz, v.z),
          cmul(S.xz, v.x) + cmul(S.yz, v.y) + cmul(S.zz, v.z)};
}

/// A point mass `m` at `c`, about the origin: `h = m c`, `I = m (|c|^2 1 - c c^T)`.
constexpr BodyInertia point_inertia(double m, const V3& c) noexcept {
  return {m,
          {m * c.x, m * c.y, m * c.z},
          {m * (c.y * c.y + c.z * c.z), m * (c.x * c.x + c.z * c.z), m * (c.x * c.x + c.y * c.y),
           -m * c.x * c.y, -m * c.x * c.z, -m * c.y * c.z}};
}

/// Link K of `Robot` about the origin of its own frame (parallel-axis theorem, compile time).
template <class Robot, std::size_t K>
inline constexpr BodyInertia link_inertia = [] {
  constexpr LinkMass lm = Robot::masses[K];
  BodyInertia b = point_inertia(lm.mass, V3{lm.cog[0], lm.cog[1], lm.cog[2]});
  if (lm.has_inertia) {
    b.I.xx += lm.inertia[0];
    b.I.yy += lm.inertia[1];
    b.I.zz += lm.inertia[2];
    b.I.xy += lm.inertia[3];
    b.I.xz += lm.inertia[4];
    b.I.yz += lm.inertia[5];
  }
  return b;
}();

/// The joint axis of `Row` in its own frame, a compile-time unit vector (z for D-H rows).
template <class Row>
constexpr V3 row_axis() noexcept {
  if constexpr (Row::is_axis) {
    return V3{Row::axis[0], Row::axis[1], Row::axis[2]};
  } else {
    return V3{0.0, 0.0, 1.0};
  }
}

/// S a for a compile-time vector a (see `cmul`: zero entries of a drop their terms).
FORCESENSE_DETAIL_INLINE inline V3 sym_mul_by_const(const Sym3& S, const V3& a) noexcept {
  return {cmul(a.x, S.xx) + cmul(a.y, S.xy) + cmul(a.z, S.xz),
          cmul(a.x, S.xy) + cmul(a.y, S.yy) + cmul(a.z, S.yz),
          cmul(a.x, S.xz) + cmul(a.y, S.yz) + cmul(a.z, S.zz)};
}

/// S given in frame i of `Row`, expressed in frame i-1: `R S R^T` (six `to_parent` calls).
template <class Row>
FORCESENSE_DETAIL_INLINE inline Sym3 sym_to_parent(const Sym3& S, double c, double s) noexcept {
  const V3 a0 = row_to_parent<Row>(V3{S.xx, S.xy, S.xz}, c, s);  // columns of A = R S
  const V3 a1 = row_to_parent<Row>(V3{S.xy, S.yy, S.yz}, c, s);
  const V3 a2 = row_to_parent<Row>(V3{S.xz, S.yz, S.zz}, c, s);
  const V3 b0 = row_to_parent<Row>(V3{a0.x, a1.x, a2.x}, c, s);  // columns of R A^T = R S R^T
  const V3 b1 = row_to_parent<Row>(V3{a0.y, a1.y, a2.y}, c, s);
  const V3 b2 = row_to_parent<Row>(V3{a0.z, a1.z, a2.z}, c, s);
  return {b0.x, b1.y, b2.z, b0.y, b0.z, b1.z};
}

/// A body given about the origin of frame i of `Row`, about the origin of frame i-1 in its axes:
/// `b = R h`, `h' = b + m p`, `I' = R I R^T + m (|p|^2 1 - p p^T) + 2 (p . b) 1 - p b^T - b p^T`
/// with `p` the origin of frame i in frame i-1 (parallel-axis theorem for a shift by `p` of a
/// body whose CoG is not at the origin). `cmul` drops the terms of zero D-H offsets.
template <class Row>
FORCESENSE_DETAIL_INLINE inline BodyInertia body_to_parent(const BodyInertia& body,
                                                           const V3& p,
                                                           double c,
                                                           double s) noexcept {
  const V3 b = row_to_parent<Row>(body.h, c, s);
  const Sym3 R = sym_to_parent<Row>(body.I, c, s);
  const double m = body.m;
  const V3 mp{cmul(p.x, m), cmul(p.y, m), cmul(p.z, m)};
  const double pb = cmul(p.x, b.x) + cmul(p.y, b.y) + cmul(p.z, b.z);
  // m |p|^2 1 - m p p^T + 2 (p . b) 1 - p b^T - b p^T, entry by entry.
  const double dxx = cmul(p.y, mp.y) + cmul(p.z, mp.z) + 2.0 * (pb - cmul(p.x, b.x));
  const double dyy = cmul(p.x, mp.x) + cmul(p.z, mp.z) + 2.0 * (pb - cmul(p.y, b.y));
  const double dzz = cmul(p.x, mp.x) + cmul(p.y, mp.y) + 2.0 * (pb - cmul(p.z, b.z));
  const double dxy = -cmul(p.x, mp.y) - cmul(p.x, b.y) - cmul(p.y, b.x);
  const double dxz = -cmul(p.x, mp.z) - cmul(p.x, b.z) - cmul(p.z, b.x);
  const double dyz = -cmul(p.y, mp.z) - cmul(p.y, b.z) - cmul(p.z, b.y);
  return {m, b + mp, {R.xx + dxx, R.yy + dyy, R.zz + dzz, R.xy + dxy, R.xz + dxz, R.yz + dyz}};
}

/// The payload's CoG in the frame of the last link [m].
template <class ChainT>
FORCESENSE_DETAIL_INLINE inline V3 payload_in_last_link(const ChainState<ChainT>& s,
                                                        const Payload& payload) noexcept {
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  const auto& poses = s.poses();
  const FrameView last{poses[n].data()};
  const V3 c_base = FrameView{poses[n + 2].data()}.point(load3(payload.cog_tool.data()));
  return last.unrotate(c_base - last.origin());
}

}  // namespace detail

/// \brief Joint-space mass matrix `M(q)` by the composite-rigid-body algorithm, with a point-mass
/// payload on the tool.
///
/// Featherstone's CRBA (*Rigid Body Dynamics Algorithms*, 2008, section 6.2) in link frames, one
/// backward pass: the composite body of links k..n (and the payload), as mass, first moment `h`
/// and rotational inertia `I` about the origin of frame k, is link k's own (compile-time) plus
/// the composite of k+1.. moved into frame k (`R I R^T` and the parallel-axis terms). The force
/// that the unit motion of joint k needs from that composite is, about o_k, revolute
/// (`s = (z, 0)`): `f = z x h`, `n = I z`; prismatic (`s = (0, z)`): `f = m z`, `n = h x z`. Then
/// `M_kk = z . n` (revolute) or `z . f` (prismatic), and the force, carried to the frames of the
/// joints before k like the backward pass of `inverse_dynamics` (`f' = R f`,
/// `n' = R n + r x f'`), gives `M_jk = M_kj`. O(n^2) operations, all unrolled: n(n+1)/2
/// entries, each set once and mirrored (M is symmetric by construction).
/// \param[in]  s       an updated state (supplies q)
/// \param[in]  payload point mass on the tool (CoG in the tool frame)
/// \param[out] M       the mass matrix (dof x dof); all NaN on failure
/// \return false (M all NaN) when `s` is invalid or `payload` is not finite
/// \note Real-time: noexcept, no allocation. Equals the columns of
///       `inverse_dynamics(q, 0, e_k, g = 0)` for a point-mass payload (its `inertia_cog` is not
///       read).
template <class ChainT>
[[nodiscard]] bool mass_matrix(const ChainState<ChainT>& s,
                               const Payload& payload,
                               MassMatrix<ChainT>& M) noexcept {
  using Robot = typename ChainT::RobotType;
  using detail::BodyInertia;
  using detail::V3;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  if (!s.valid() || !detail::payload_finite(payload)) {
    return detail::fail(M);
  }
  const auto& cos_theta = s.joint_cos();
  const auto& sin_theta = s.joint_sin();
  const double* q_data = s.q().data();
  BodyInertia body{0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}};
  if (payload.mass != 0.0) {
    body = detail::point_inertia(payload.mass, detail::payload_in_last_link(s, payload));
  }
  double* out = M.data();  // column-major: M(r, c) = out[r + n c]
  detail::static_for_reverse<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (k + 1 < n) {
      using Child = detail::LinkRow<Robot, k + 1>;
      const auto [c, sn] = detail::link_cos_sin<Robot, k + 1>(cos_theta, sin_theta);
      body = detail::body_to_parent<Child>(body, detail::row_origin<Child>(q_data[k + 1]), c, sn);
    }
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      body = body + detail::link_inertia<Robot, k>;
    }
    using Row = detail::LinkRow<Robot, k>;
    V3 f;
    V3 h;
    if constexpr (!Row::is_axis) {
      if constexpr (Row::revolute) {
        f = V3{-body.h.y, body.h.x, 0.0};         // z x h
        h = V3{body.I.xz, body.I.yz, body.I.zz};  // I z
        out[k + n * k] = h.z;
      } else {
        f = V3{0.0, 0.0, body.m};          // m z
        h = V3{body.h.y, -body.h.x, 0.0};  // h x z
        out[k + n * k] = f.z;
      }
    } else {
      constexpr V3 a = detail::row_axis<Row>();  // the joint axis, frame k
      if constexpr (Row::revolute) {
        f = detail::const_cross(a, body.h);           // a x h
        h = detail::sym_mul_by_const(body.I, a);      // I a
        out[k + n * k] = detail::along_axis<Row>(h);  // a . I a
      } else {
        f = body.m * a;                               // m a
        h = detail::cross_const(body.h, a);           // h x a
        out[k + n * k] = detail::along_axis<Row>(f);  // a . m a
      }
    }
    detail::static_for_reverse<k>([&](auto jj) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t j = decltype(jj)::value;
      using Child = detail::LinkRow<Robot, j + 1>;
      const auto [c, sn] = detail::link_cos_sin<Robot, j + 1>(cos_theta, sin_theta);
      detail::pair_to_parent<Child>(f, h, c, sn, q_data[j + 1]);
      using Joint = detail::LinkRow<Robot, j>;
      const double v =
          Joint::revolute ? detail::along_axis<Joint>(h) : detail::along_axis<Joint>(f);
      out[j + n * k] = v;
      out[k + n * j] = v;
    });
  });
  return true;
}

/// \brief Joint-space mass matrix `M(q)` without payload. See the general overload.
/// \param[in]  s an updated state
/// \param[out] M the mass matrix (dof x dof); all NaN on failure
/// \return false (M all NaN) when `s` is invalid
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] bool mass_matrix(const ChainState<ChainT>& s, MassMatrix<ChainT>& M) noexcept {
  return mass_matrix(s, Payload{}, M);
}

/// \brief `C(q, qd)^T qd` for the Christoffel-symbol `C` (`dM/dt = C + C^T`), with a point-mass
/// payload on the tool: the term of the generalised-momentum dynamics
/// `dp/dt = tau + C^T qd - g` (p = M qd), in O(n).
///
/// Derivation (chosen over `dM/dt qd - C qd` with `C qd` from `inverse_dynamics`, which would
/// need a second recursion for `dM/dt qd` and a subtraction of two large terms): with link k's
/// spatial velocity `v_k = J_k qd` and spatial inertia `I_k` (world coordinates),
/// `M = sum_k J_k^T I_k J_k`, `dI_k/dt = v_k x* I_k - I_k v_k x` and
/// `C qd = sum_k J_k^T (I_k dJ_k/dt qd + v_k x* I_k v_k)`, so
/// `dM/dt qd - C qd = sum_k (dJ_k/dt)^T I_k v_k`. Column j of `J_k` (j <= k) is joint j's axis
/// `s_j`, fixed in link j, whose rate is `v_j x s_j`; hence
/// `(C^T qd)_j = (v_j x s_j) . H_j` with `H_j = sum_{k >= j} I_k v_k` the spatial momentum of
/// everything beyond joint j. (Echeandia and Wensing, "Numerical methods to compute the
/// Coriolis matrix and Christoffel symbols for rigid-body systems", J. Comput. Nonlinear Dyn.
/// 16(9), 2021, derive the same product.)
///
/// In link frames: a forward pass gives `w_k` and the velocity `v_k` of the origin o_k
/// (`v_k = R^T (v_{k-1} + w_{k-1} x r_k)`, plus `z qd_k` for a prismatic joint); each link's
/// momentum about o_k is `L = m v + w x h`, `A = I w + h x v` (I about o_k); a backward pass sums
/// them like the forces of `inverse_dynamics` (`L' = R L`, `A' = R A + r x L'`). Revolute
/// (`s = (z, 0)`): `(C^T qd)_j = (w x z) . A + (v x z) . L`; prismatic (`s = (0, z)`):
/// `(w x z) . L`.
/// \param[in]  s       an updated state (supplies q)
/// \param[in]  qd      joint velocities (dim dof) [rad/s or m/s]
/// \param[in]  payload point mass on the tool (CoG in the tool frame)
/// \param[out] out     `C(q, qd)^T qd` (dim dof) [N m or N]; all NaN on failure
/// \return false (out all NaN) when `s` is invalid or `qd`/`payload` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] bool coriolis_transpose_times_qd(const ChainState<ChainT>& s,
                                               const typename ChainT::JointVector& qd,
                                               const Payload& payload,
                                               typename ChainT::JointVector& out) noexcept {
  using Robot = typename ChainT::RobotType;
  using detail::cross;
  using detail::V3;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  if (!s.valid() || !detail::all_finite(qd.data(), n) || !detail::payload_finite(payload)) {
    return detail::fail(out);
  }
  const auto& cos_theta = s.joint_cos();
  const auto& sin_theta = s.joint_sin();
  const double* q_data = s.q().data();
  const double* qd_data = qd.data();

  // Forward pass: angular velocity w_k and velocity v_k of the origin o_k, frame k. The base (and
  // a fixed base row) is at rest.
  std::array<V3, n> w_link;
  std::array<V3, n> v_link;
  V3 w{0.0, 0.0, 0.0};
  V3 v{0.0, 0.0, 0.0};
  detail::static_for<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    using Row = detail::LinkRow<Robot, k>;
    const auto [c, sn] = detail::link_cos_sin<Robot, k>(cos_theta, sin_theta);
    if constexpr (Row::revolute) {
      constexpr V3 r = detail::row_origin<Row>(0.0);
      if constexpr (r.x != 0.0 || r.y != 0.0 || r.z != 0.0) {
        v += detail::cross_const(w, r);
      }
    } else {
      v += cross(w, detail::row_origin<Row>(q_data[k]));
    }
    v = detail::row_to_child<Row>(v, c, sn);
    w = detail::row_to_child<Row>(w, c, sn);
    if constexpr (Row::revolute) {
      w = detail::plus_axis<Row>(w, qd_data[k]);
    } else {
      v = detail::plus_axis<Row>(v, qd_data[k]);
    }
    w_link[k] = w;
    v_link[k] = v;
  });

  // Backward pass: momentum L (linear) and A (angular, about o_k) of links k.. and the payload.
  V3 L{0.0, 0.0, 0.0};
  V3 A{0.0, 0.0, 0.0};
  if (payload.mass != 0.0) {
    const V3 cp = detail::payload_in_last_link(s, payload);
    L = payload.mass * (v + cross(w, cp));
    A = cross(cp, L);
  }
  double* result = out.data();
  detail::static_for_reverse<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (k + 1 < n) {
      using Child = detail::LinkRow<Robot, k + 1>;
      const auto [c, sn] = detail::link_cos_sin<Robot, k + 1>(cos_theta, sin_theta);
      detail::pair_to_parent<Child>(L, A, c, sn, q_data[k + 1]);
    }
    const V3& wk = w_link[k];
    const V3& vk = v_link[k];
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      constexpr detail::BodyInertia b = detail::link_inertia<Robot, k>;
      L += b.m * vk + detail::cross_const(wk, b.h);                        // m v + w x h
      A += detail::sym_mul_const(b.I, wk) + detail::const_cross(b.h, vk);  // I w + h x v
    }
    using Row = detail::LinkRow<Robot, k>;
    if constexpr (!Row::is_axis) {
      if constexpr (Row::revolute) {
        result[k] = wk.y * A.x - wk.x * A.y + vk.y * L.x - vk.x * L.y;  // (w x z).A + (v x z).L
      } else {
        result[k] = wk.y * L.x - wk.x * L.y;  // (w x z) . L
      }
    } else if constexpr (Row::revolute) {
      // (w x a) . A + (v x a) . L = a . (A x w + L x v)
      result[k] = detail::along_axis<Row>(cross(A, wk) + cross(L, vk));
    } else {
      result[k] = detail::along_axis<Row>(cross(L, wk));  // (w x a) . L = a . (L x w)
    }
  });
  return true;
}

}  // namespace forcesense
