/// \file
/// \brief Joint torques from a `ChainState`: gravity (holding) torques, `J^T f`, `J^T [f; n]` and
/// the full recursive Newton-Euler inverse dynamics.
///
/// Sign convention (the thesis' and the robots' data files): torques are the actuator torques
/// tau of `M(q) qdd + C(q, qd) qd + g(q) = tau`, about +z_i (revolute) or forces along +z_i
/// (prismatic); at rest, `tau = g(q)` is what a joint torque sensor reads. Links whose
/// description has `has_inertia == false` are point masses at their CoG (zero inertia tensor).
///
/// Fail-safe (chain.hpp): every function returns a `[[nodiscard]]` true on success. Given an
/// invalid state or a non-finite input it fills its output with NaN and returns false, so that an
/// ignored failure poisons what is computed from the output instead of reading as "no load".
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/chain/rows.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense {

namespace detail {

template <class Robot, std::size_t K>
inline constexpr LinkMass link_mass = Robot::masses[K];

template <class Robot, std::size_t K>
inline constexpr bool link_has_mass = link_mass<Robot, K>.mass != 0.0;

template <class Robot, std::size_t K>
inline constexpr bool link_has_inertia =
    link_mass<Robot, K>.has_inertia &&
    (link_mass<Robot, K>.inertia[0] != 0.0 || link_mass<Robot, K>.inertia[1] != 0.0 ||
     link_mass<Robot, K>.inertia[2] != 0.0 || link_mass<Robot, K>.inertia[3] != 0.0 ||
     link_mass<Robot, K>.inertia[4] != 0.0 || link_mass<Robot, K>.inertia[5] != 0.0);

/// True when link K contributes to the Newton-Euler sums at all.
template <class Robot, std::size_t K>
inline constexpr bool link_is_dynamic = link_has_mass<Robot, K> || link_has_inertia<Robot, K>;

/// cos and sin of theta of link K: from the state (revolute) or constant (prismatic).
template <class Robot, std::size_t K, class Array>
FORCESENSE_DETAIL_INLINE inline std::array<double, 2> link_cos_sin(
    const Array& cos_theta, const Array& sin_theta) noexcept {
  using Row = LinkRow<Robot, K>;
  if constexpr (Row::revolute) {
    return {cos_theta[K], sin_theta[K]};
  } else {
    return {exact_cos(Row::theta_offset), exact_sin(Row::theta_offset)};
  }
}

/// The fail-safe exit of every kernel: `out` all NaN, false.
template <class V>
inline bool fail(V& out) noexcept {
  fill_nan(out.data(), static_cast<std::size_t>(out.size()));
  return false;
}

/// True when the payload's mass and CoG are finite.
inline bool payload_finite(const Payload& payload) noexcept {
  return std::isfinite(payload.mass) && all_finite(payload.cog_tool.data(), 3);
}

}  // namespace detail

/// \brief Holding torques that balance gravity at rest, with an optional payload on the tool:
/// `tau = g(q)`.
///
/// O(n) backward recursion over the accumulated mass M_i and mass-weighted CoG S_i of everything
/// beyond joint i (links i..dof and the payload), no Jacobian: revolute
/// `tau_i = (S_i - M_i o_i) . (z_i x g)`, prismatic `tau_i = -M_i z_i . g`. This is the
/// derivative of the potential energy `V = -sum m_j g . c_j` with respect to q_i; the thesis'
/// quasi-static model (thesis chapter 6; shared/data/thesis/rrc_collision_demo.md) is this with
/// `g_base = Robot::gravity`.
/// \param[in]  s       an updated state
/// \param[in]  g_base  gravitational acceleration in base frame 0 [m/s^2] (e.g. (0, 0, -9.81))
/// \param[in]  payload point mass on the tool (CoG in the tool frame)
/// \param[out] tau     joint torques (dim dof) [N m or N]; all NaN on failure
/// \return false (tau all NaN) when `s` is invalid or `g_base`/`payload` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] bool gravity_torques(const ChainState<ChainT>& s,
                                   const Vector3& g_base,
                                   const Payload& payload,
                                   typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  using detail::FrameView;
  using detail::V3;
  if (!s.valid() || !detail::all_finite(g_base.data(), 3) || !detail::payload_finite(payload)) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const auto& cogs = s.cogs();
  const V3 g = detail::load3(g_base.data());
  double M = 0.0;       // M_i: mass beyond joint i [kg]
  V3 S{0.0, 0.0, 0.0};  // S_i: mass-weighted CoG beyond joint i [kg m]
  if (payload.mass != 0.0) {
    M = payload.mass;
    S = payload.mass * FrameView{poses[n + 2].data()}.point(detail::load3(payload.cog_tool.data()));
  }
  double* out = tau.data();
  detail::static_for_reverse<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (detail::link_has_mass<Robot, k>) {
      constexpr double m = detail::link_mass<Robot, k>.mass;
      M += m;
      S += m * detail::load3(cogs[k + 1].data());
    }
    const FrameView joint{poses[k + 1].data()};
    using Row = detail::LinkRow<Robot, k>;
    const V3 z = detail::joint_axis<Row>(joint);
    if constexpr (Row::revolute) {
      out[k] = detail::dot(S - M * joint.origin(), detail::cross(z, g));
    } else {
      out[k] = -M * detail::dot(z, g);
    }
  });
  return true;
}

/// \brief Holding torques for the robot's documented gravity (`ChainT::gravity_base()`), no
/// payload. See the general overload.
/// \param[in]  s   an updated state
/// \param[out] tau joint torques (dim dof) [N m or N]; all NaN on failure
/// \return false (tau all NaN) when `s` is invalid
/// \note Real-time: noexcept, no allocation. Source: the thesis' quasi-static
///       model (chapter 6).
template <class ChainT>
[[nodiscard]] bool gravity_torques(const ChainState<ChainT>& s,
                                   typename ChainT::JointVector& tau) noexcept {
  return gravity_torques(s, ChainT::gravity_base(), Payload{}, tau);
}

namespace detail {

/// `tau = J_p^T [f; n]` for a load at the point `p_body` on body `body` (the public
/// `joint_torques_from_wrench`); with `WithMoment` false the moment is absent (force only, the
/// public `joint_torques_from_force`) and `n_base` is not read.
template <bool WithMoment, class ChainT>
FORCESENSE_DETAIL_INLINE inline bool joint_torques_from_point_load(
    const ChainState<ChainT>& s,
    int body,
    const Vector3& p_body,
    const Vector3& f_base,
    const Vector3& n_base,
    typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  FORCESENSE_ASSERT(body >= 0 && body < ChainT::body_count,
                    "joint_torques_from_wrench: body index out of range");
  bool finite = s.valid() && all_finite(p_body.data(), 3) && all_finite(f_base.data(), 3);
  if constexpr (WithMoment) {
    finite = finite && all_finite(n_base.data(), 3);
  }
  if (!finite) {
    return fail(tau);
  }
  const auto& poses = s.poses();
  const V3 p = FrameView{poses[static_cast<std::size_t>(body)].data()}.point(load3(p_body.data()));
  const V3 f = load3(f_base.data());
  V3 m{0.0, 0.0, 0.0};
  if constexpr (WithMoment) {
    m = load3(n_base.data());
  }
  double* out = tau.data();
  for_each_joint<n>(
      body,
      [&](auto i) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t k = decltype(i)::value;
        const FrameView joint{poses[k + 1].data()};
        using Row = LinkRow<Robot, k>;
        const V3 z = joint_axis<Row>(joint);
        if constexpr (Row::revolute) {
          const V3 moment = cross(p - joint.origin(), f);  // about o_i
          if constexpr (WithMoment) {
            out[k] = dot(z, moment + m);
          } else {
            out[k] = dot(z, moment);
          }
        } else {
          out[k] = dot(z, f);
        }
      },
      [&](auto i) FORCESENSE_DETAIL_INLINE { out[decltype(i)::value] = 0.0; });
  return true;
}

}  // namespace detail

/// \brief Joint torques that a force at a point on a body produces: `tau = J_p^T f`, without
/// forming J: revolute `tau_i = z_i . ((p - o_i) x f)`, prismatic `tau_i = z_i . f`, zero for
/// joints beyond the body. The force-only case of `joint_torques_from_wrench` (same kernel, the
/// moment terms removed at compile time).
/// \param[in]  s      an updated state
/// \param[in]  body   body index 0 .. dof + 2 carrying the point
/// \param[in]  p_body point of application in the body's frame [m]
/// \param[in]  f_base the force, in base frame 0 [N]
/// \param[out] tau    joint torques (dim dof) [N m or N]; all NaN on failure
/// \return false (tau all NaN) when `s` is invalid or an input is not finite
/// \note Real-time: noexcept, no allocation. Source: Craig ch. 5, Jacobians in the
///       force domain (tau = J^T F).
template <class ChainT>
[[nodiscard]] bool joint_torques_from_force(const ChainState<ChainT>& s,
                                            int body,
                                            const Vector3& p_body,
                                            const Vector3& f_base,
                                            typename ChainT::JointVector& tau) noexcept {
  return detail::joint_torques_from_point_load<false>(s, body, p_body, f_base, f_base, tau);
}

/// \brief Joint torques that a wrench at a point on a body produces: `tau = J^T [f; n]` with the
/// geometric Jacobian of that point; `w_base.torque` is the moment about the point (not about the
/// base origin). Revolute `tau_i = z_i . ((p - o_i) x f + n)`, prismatic `tau_i = z_i . f`, zero
/// for joints beyond the body.
/// \param[in]  s      an updated state
/// \param[in]  body   body index 0 .. dof + 2 carrying the point
/// \param[in]  p_body point of application in the body's frame [m]
/// \param[in]  w_base force [N] and moment about the point [N m], both in base frame 0
/// \param[out] tau    joint torques (dim dof) [N m or N]; all NaN on failure
/// \return false (tau all NaN) when `s` is invalid or an input is not finite
/// \note Real-time: noexcept, no allocation. Source: Craig ch. 5 (tau = J^T F).
template <class ChainT>
[[nodiscard]] bool joint_torques_from_wrench(const ChainState<ChainT>& s,
                                             int body,
                                             const Vector3& p_body,
                                             const Wrench& w_base,
                                             typename ChainT::JointVector& tau) noexcept {
  return detail::joint_torques_from_point_load<true>(s, body, p_body, w_base.force, w_base.torque,
                                                     tau);
}

/// \brief Recursive Newton-Euler inverse dynamics: `tau = M(q) qdd + C(q, qd) qd + g(q)`, with a
/// rigid-body payload on the tool.
///
/// Craig's iterative Newton-Euler formulation, every vector in the frame of its link, so that
/// inertia tensors, CoGs and the D-H offsets `r_i = (a_{i-1}, -sin(alpha_{i-1}) d_i,
/// cos(alpha_{i-1}) d_i)` are compile-time constants, and a change of frame is
/// `R_i = RotX(alpha_{i-1}) RotZ(theta_i)` (cos and sin of theta_i from the state). For axis
/// rows, `r_i` is the row's translation `p` (plus `q_i R a` when prismatic),
/// `R_i = R Rot(a, q_i)` and `z` below is the row's axis `a`. Forward pass
/// (base at rest, accelerated by `-g_base` so that gravity enters every link), revolute joint i:
/// `w_i = R_i^T w_{i-1} + z qd_i`, `wd_i = R_i^T wd_{i-1} + (R_i^T w_{i-1}) x z qd_i + z qdd_i`,
/// origin acceleration `a_i = R_i^T (a_{i-1} + wd_{i-1} x r_i + w_{i-1} x (w_{i-1} x r_i))`
/// (prismatic: w and wd only turn, and `a_i` gains `2 w_i x z qd_i + z qdd_i`). Link force
/// `F_i = m_i (a_i + wd_i x c_i + w_i x (w_i x c_i))` and moment about the CoG
/// `N_i = I_i wd_i + w_i x I_i w_i` (zero for point masses). Backward pass, moments about the
/// frame origins: `f_i = R_{i+1} f_{i+1} + F_i`, `n_i = R_{i+1} n_{i+1} + r_{i+1} x R_{i+1}
/// f_{i+1} + N_i + c_i x F_i`; revolute `tau_i = z . n_i`, prismatic `tau_i = z . f_i`. The
/// payload adds its force `m a_c` and its moment `c x F + I wd + w x I w` (its inertia about the
/// CoG, `Payload::inertia_cog`, turned from tool axes; zero for a point mass) to the last link.
/// With `qd = qdd = 0` this equals `gravity_torques`.
/// \param[in]  s       an updated state (supplies q)
/// \param[in]  qd      joint velocities (dim dof) [rad/s or m/s]
/// \param[in]  qdd     joint accelerations (dim dof) [rad/s^2 or m/s^2]
/// \param[in]  g_base  gravitational acceleration in base frame 0 [m/s^2]
/// \param[in]  payload rigid body on the tool (mass, CoG in the tool frame, inertia about the CoG)
/// \param[out] tau     joint torques (dim dof) [N m or N]; all NaN on failure
/// \return false (tau all NaN) when `s` is invalid or an input (the payload's inertia included)
///         is not finite
/// \note Real-time: noexcept, no allocation. Source: Craig, *Introduction to Robotics*, ch. 6,
///       section 6.5, iterative Newton-Euler formulation.
template <class ChainT>
[[nodiscard]] bool inverse_dynamics(const ChainState<ChainT>& s,
                                    const typename ChainT::JointVector& qd,
                                    const typename ChainT::JointVector& qdd,
                                    const Vector3& g_base,
                                    const Payload& payload,
                                    typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  using detail::cross;
  using detail::FrameView;
  using detail::V3;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  if (!s.valid() || !detail::all_finite(qd.data(), n) || !detail::all_finite(qdd.data(), n) ||
      !detail::all_finite(g_base.data(), 3) || !detail::payload_finite(payload) ||
      !detail::all_finite(payload.inertia_cog.data(), 9)) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const auto& cos_theta = s.joint_cos();
  const auto& sin_theta = s.joint_sin();
  const double* qd_data = qd.data();
  const double* qdd_data = qdd.data();
  const double* q_data = s.q().data();

  // Forward pass, every vector in the frame of the current link: w, wd and the acceleration a of
  // the frame origin (the base accelerated by -g, so that gravity enters every link).
  V3 w{0.0, 0.0, 0.0};
  V3 wd{0.0, 0.0, 0.0};
  V3 a = -detail::load3(g_base.data());
  if constexpr (!detail::is_identity_row(detail::base_row<Robot>())) {
    using Base = detail::BaseRow<Robot>;  // fixed: the base is at rest, only a turns
    a = detail::to_child<Base>(a, detail::exact_cos(Base::theta_offset),
                               detail::exact_sin(Base::theta_offset));
  }
  // Only entries of links that contribute (link_is_dynamic) are written and read.
  std::array<V3, n> force;   // F_i = m_i a_ci, frame i [N]
  std::array<V3, n> moment;  // N_i + c_i x F_i about o_i, frame i [N m]
  detail::static_for<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    using Row = detail::LinkRow<Robot, k>;
    const auto [c, sn] = detail::link_cos_sin<Robot, k>(cos_theta, sin_theta);
    // a_i = R^T (a_{i-1} + wd_{i-1} x r + w_{i-1} x (w_{i-1} x r)), r = o_i in frame i-1
    if constexpr (Row::revolute) {
      constexpr V3 r = detail::row_origin<Row>(0.0);
      if constexpr (r.x != 0.0 || r.y != 0.0 || r.z != 0.0) {
        a += detail::cross_const(wd, r) + cross(w, detail::cross_const(w, r));
      }
    } else {
      const V3 r = detail::row_origin<Row>(q_data[k]);
      a += cross(wd, r) + cross(w, cross(w, r));
    }
    a = detail::row_to_child<Row>(a, c, sn);
    w = detail::row_to_child<Row>(w, c, sn);
    wd = detail::row_to_child<Row>(wd, c, sn);
    if constexpr (Row::revolute) {
      // w_i = w + z qd, wd_i = wd + w x z qd + z qdd (z: the joint axis, (0, 0, 1) for D-H)
      wd += detail::axis_rate<Row>(w, qd_data[k], qdd_data[k]);
      w = detail::plus_axis<Row>(w, qd_data[k]);
    } else {
      // a_i += 2 w x z qd + z qdd
      a += detail::axis_rate<Row>(2.0 * w, qd_data[k], qdd_data[k]);
    }
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      constexpr LinkMass lm = detail::link_mass<Robot, k>;
      constexpr V3 cg{lm.cog[0], lm.cog[1], lm.cog[2]};
      const V3 F = lm.mass * (a + detail::cross_const(wd, cg) +
                              cross(w, detail::cross_const(w, cg)));  // F = m a_c
      V3 h = detail::const_cross(cg, F);
      if constexpr (detail::link_has_inertia<Robot, k>) {
        h += detail::sym_mul(lm.inertia, wd) + cross(w, detail::sym_mul(lm.inertia, w));
      }
      force[k] = F;
      moment[k] = h;
    }
  });

  // The payload rides on the last link: its CoG in frame n, then its force and moment about o_n.
  V3 f{0.0, 0.0, 0.0};
  V3 h{0.0, 0.0, 0.0};
  // With an inertia tensor, its moment about the CoG, I wd + w x I w, is formed in tool axes.
  const Matrix3& I_cog = payload.inertia_cog;
  const bool payload_rotates = !I_cog.isZero(0.0);
  if (payload.mass != 0.0 || payload_rotates) {
    const FrameView last{poses[n].data()};
    const FrameView tool{poses[n + 2].data()};
    const V3 c_base = tool.point(detail::load3(payload.cog_tool.data()));
    const V3 c = last.unrotate(c_base - last.origin());
    f = payload.mass * (a + cross(wd, c) + cross(w, cross(w, c)));
    h = cross(c, f);
    if (payload_rotates) {
      const std::array<double, 6> I{I_cog(0, 0),
                                    I_cog(1, 1),
                                    I_cog(2, 2),
                                    0.5 * (I_cog(0, 1) + I_cog(1, 0)),
                                    0.5 * (I_cog(0, 2) + I_cog(2, 0)),
                                    0.5 * (I_cog(1, 2) + I_cog(2, 1))};
      const V3 w_tool = tool.unrotate(last.rotate(w));
      const V3 wd_tool = tool.unrotate(last.rotate(wd));
      const V3 n_tool = detail::sym_mul(I, wd_tool) + cross(w_tool, detail::sym_mul(I, w_tool));
      h += last.unrotate(tool.rotate(n_tool));
    }
  }

  // Backward pass: f_i = R f_{i+1} + F_i, n_i = R n_{i+1} + r_{i+1} x R f_{i+1} + N_i + c_i x F_i.
  double* out = tau.data();
  detail::static_for_reverse<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (k + 1 < n) {
      using Child = detail::LinkRow<Robot, k + 1>;
      const auto [c, sn] = detail::link_cos_sin<Robot, k + 1>(cos_theta, sin_theta);
      detail::pair_to_parent<Child>(f, h, c, sn, q_data[k + 1]);
    }
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      f += force[k];
      h += moment[k];
    }
    using Row = detail::LinkRow<Robot, k>;
    if constexpr (Row::revolute) {
      out[k] = detail::along_axis<Row>(h);  // z_i . n_i
    } else {
      out[k] = detail::along_axis<Row>(f);  // z_i . f_i
    }
  });
  return true;
}

}  // namespace forcesense
