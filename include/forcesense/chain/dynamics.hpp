/// \file
/// \brief Joint torques from a `ChainState`: gravity (holding) torques, `J^T f`, `J^T [f; n]` and
/// the full recursive Newton-Euler inverse dynamics.
///
/// Sign convention (the thesis' and the robots' data files): torques are the actuator torques
/// tau of `M(q) qdd + C(q, qd) qd + g(q) = tau`, about +z_i (revolute) or forces along +z_i
/// (prismatic); at rest, `tau = g(q)` is what a joint torque sensor reads. Links whose
/// description has `has_inertia == false` are point masses at their CoG (zero inertia tensor).
///
/// Every function returns true on success. Given an invalid state or a non-finite input it writes
/// zeros to its output and returns false (fail-safe: finite, never NaN, never UB); the caller
/// treats false as a fault.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense {

/// \brief A point mass carried by the tool (a grasped object, an unmodelled tool weight).
struct Payload {
  double mass = 0.0;                   ///< [kg]; 0 for none
  Vector3 cog_tool = Vector3::Zero();  ///< centre of gravity in the tool frame [m]
};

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

template <class V>
inline bool fail(V& out) noexcept {
  out.setZero();
  return false;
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
/// \param[out] tau     joint torques (dim dof) [N m or N]; zero on failure
/// \return false (tau zero) when `s` is invalid or `g_base`/`payload` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
bool gravity_torques(const ChainState<ChainT>& s,
                     const Vector3& g_base,
                     const Payload& payload,
                     typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  if (!s.valid() || !detail::all_finite(g_base.data(), 3) || !std::isfinite(payload.mass) ||
      !detail::all_finite(payload.cog_tool.data(), 3)) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const auto& cogs = s.cogs();
  const detail::V3 g = detail::load3(g_base.data());
  double M = 0.0;
  detail::V3 S{0.0, 0.0, 0.0};
  if (payload.mass != 0.0) {
    const double* T_tool = poses[n + 2].data();
    M = payload.mass;
    S = payload.mass *
        (detail::col3(T_tool, 3) + detail::rotate(T_tool, detail::load3(payload.cog_tool.data())));
  }
  double* out = tau.data();
  detail::static_for_reverse<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (detail::link_has_mass<Robot, k>) {
      constexpr double m = detail::link_mass<Robot, k>.mass;
      M += m;
      S += m * detail::load3(cogs[k + 1].data());
    }
    const double* T = poses[k + 1].data();
    const detail::V3 z = detail::col3(T, 2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      out[k] = detail::dot(S - M * detail::col3(T, 3), detail::cross(z, g));
    } else {
      out[k] = -M * detail::dot(z, g);
    }
  });
  return true;
}

/// \brief Holding torques for the robot's documented gravity (`ChainT::gravity_base()`), no
/// payload. See the general overload.
/// \param[in]  s   an updated state
/// \param[out] tau joint torques (dim dof) [N m or N]; zero on failure
/// \return false (tau zero) when `s` is invalid
/// \note Real-time: noexcept, no allocation. Source: the thesis' quasi-static
///       model (chapter 6).
template <class ChainT>
bool gravity_torques(const ChainState<ChainT>& s, typename ChainT::JointVector& tau) noexcept {
  return gravity_torques(s, ChainT::gravity_base(), Payload{}, tau);
}

/// \brief Joint torques that a force at a point on a body produces: `tau = J_p^T f`, without
/// forming J: revolute `tau_i = z_i . ((p - o_i) x f)`, prismatic `tau_i = z_i . f`, zero for
/// joints beyond the body.
/// \param[in]  s      an updated state
/// \param[in]  body   body index 0 .. dof + 2 carrying the point
/// \param[in]  p_body point of application in the body's frame [m]
/// \param[in]  f_base the force, in base frame 0 [N]
/// \param[out] tau    joint torques (dim dof) [N m or N]; zero on failure
/// \return false (tau zero) when `s` is invalid or an input is not finite
/// \note Real-time: noexcept, no allocation. Source: Craig ch. 5, Jacobians in the
///       force domain (tau = J^T F).
template <class ChainT>
bool joint_torques_from_force(const ChainState<ChainT>& s,
                              int body,
                              const Vector3& p_body,
                              const Vector3& f_base,
                              typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr int dof = ChainT::dof;
  FORCESENSE_ASSERT(body >= 0 && body < ChainT::body_count,
                    "joint_torques_from_force: body index out of range");
  if (!s.valid() || !detail::all_finite(p_body.data(), 3) ||
      !detail::all_finite(f_base.data(), 3)) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const double* T_b = poses[static_cast<std::size_t>(body)].data();
  const detail::V3 p = detail::col3(T_b, 3) + detail::rotate(T_b, detail::load3(p_body.data()));
  const detail::V3 f = detail::load3(f_base.data());
  const int moving = body < dof ? body : dof;
  double* out = tau.data();
  detail::static_for<static_cast<std::size_t>(dof)>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if (static_cast<int>(k) >= moving) {
      out[k] = 0.0;
      return;
    }
    const double* T = poses[k + 1].data();
    const detail::V3 z = detail::col3(T, 2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      out[k] = detail::dot(z, detail::cross(p - detail::col3(T, 3), f));
    } else {
      out[k] = detail::dot(z, f);
    }
  });
  return true;
}

/// \brief Joint torques that a wrench at a point on a body produces: `tau = J^T [f; n]` with the
/// geometric Jacobian of that point; `w_base.torque` is the moment about the point (not about the
/// base origin). Revolute `tau_i = z_i . ((p - o_i) x f + n)`, prismatic `tau_i = z_i . f`.
/// \param[in]  s      an updated state
/// \param[in]  body   body index 0 .. dof + 2 carrying the point
/// \param[in]  p_body point of application in the body's frame [m]
/// \param[in]  w_base force [N] and moment about the point [N m], both in base frame 0
/// \param[out] tau    joint torques (dim dof) [N m or N]; zero on failure
/// \return false (tau zero) when `s` is invalid or an input is not finite
/// \note Real-time: noexcept, no allocation. Source: Craig ch. 5 (tau = J^T F).
template <class ChainT>
bool joint_torques_from_wrench(const ChainState<ChainT>& s,
                               int body,
                               const Vector3& p_body,
                               const Wrench& w_base,
                               typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr int dof = ChainT::dof;
  FORCESENSE_ASSERT(body >= 0 && body < ChainT::body_count,
                    "joint_torques_from_wrench: body index out of range");
  if (!s.valid() || !detail::all_finite(p_body.data(), 3) ||
      !detail::all_finite(w_base.force.data(), 3) || !detail::all_finite(w_base.torque.data(), 3)) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const double* T_b = poses[static_cast<std::size_t>(body)].data();
  const detail::V3 p = detail::col3(T_b, 3) + detail::rotate(T_b, detail::load3(p_body.data()));
  const detail::V3 f = detail::load3(w_base.force.data());
  const detail::V3 nt = detail::load3(w_base.torque.data());
  const int moving = body < dof ? body : dof;
  double* out = tau.data();
  detail::static_for<static_cast<std::size_t>(dof)>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if (static_cast<int>(k) >= moving) {
      out[k] = 0.0;
      return;
    }
    const double* T = poses[k + 1].data();
    const detail::V3 z = detail::col3(T, 2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      out[k] = detail::dot(z, detail::cross(p - detail::col3(T, 3), f) + nt);
    } else {
      out[k] = detail::dot(z, f);
    }
  });
  return true;
}

/// \brief Recursive Newton-Euler inverse dynamics: `tau = M(q) qdd + C(q, qd) qd + g(q)`, with a
/// point-mass payload on the tool.
///
/// Works in base frame 0 throughout, reading the frames of the state. Forward pass (base at rest,
/// accelerated by `-g_base` so that gravity enters every link): for joint i with axis z_i and
/// origin o_i, revolute `w_i = w_{i-1} + z_i qd_i`, `wd_i = wd_{i-1} + z_i qdd_i + w_{i-1} x z_i
/// qd_i`; origin acceleration `a_i = a_{i-1} + wd_{i-1} x r + w_{i-1} x (w_{i-1} x r)` with
/// `r = o_i - o_{i-1}`, plus `2 w_{i-1} x z_i qd_i + z_i qdd_i` for a prismatic joint. Link force
/// `F_i = m_i a_ci`, moment about the CoG `N_i = I_i wd_i + w_i x I_i w_i` (I_i rotated into the
/// base; zero for point masses). Backward pass, moments about the base origin:
/// `f_i = sum_{j>=i} F_j`, `h_i = sum_{j>=i} (N_j + c_j x F_j)`, revolute `tau_i = z_i . (h_i -
/// o_i x f_i)`, prismatic `tau_i = z_i . f_i`. With `qd = qdd = 0` this equals
/// `gravity_torques`.
/// \param[in]  s       an updated state (supplies q)
/// \param[in]  qd      joint velocities (dim dof) [rad/s or m/s]
/// \param[in]  qdd     joint accelerations (dim dof) [rad/s^2 or m/s^2]
/// \param[in]  g_base  gravitational acceleration in base frame 0 [m/s^2]
/// \param[in]  payload point mass on the tool (CoG in the tool frame)
/// \param[out] tau     joint torques (dim dof) [N m or N]; zero on failure
/// \return false (tau zero) when `s` is invalid or an input is not finite
/// \note Real-time: noexcept, no allocation. Source: Craig ch. 6, iterative Newton-Euler
///       formulation, written in base coordinates (as in Featherstone, *Rigid Body Dynamics
///       Algorithms*, ch. 5).
template <class ChainT>
bool inverse_dynamics(const ChainState<ChainT>& s,
                      const typename ChainT::JointVector& qd,
                      const typename ChainT::JointVector& qdd,
                      const Vector3& g_base,
                      const Payload& payload,
                      typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  if (!s.valid() || !detail::all_finite(qd.data(), n) || !detail::all_finite(qdd.data(), n) ||
      !detail::all_finite(g_base.data(), 3) || !std::isfinite(payload.mass) ||
      !detail::all_finite(payload.cog_tool.data(), 3)) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const auto& cogs = s.cogs();
  using detail::V3;

  // Only entries of links that contribute (link_is_dynamic) are written and read.
  std::array<V3, n> force;   // F_j [N], base frame
  std::array<V3, n> moment;  // N_j + c_j x F_j about the base origin [N m]
  V3 w{0.0, 0.0, 0.0};
  V3 wd{0.0, 0.0, 0.0};
  V3 a = -detail::load3(g_base.data());  // acceleration of the previous origin, gravity folded in
  V3 o_prev = detail::col3(poses[0].data(), 3);
  const double* qd_data = qd.data();
  const double* qdd_data = qdd.data();

  detail::static_for<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    const double* T = poses[k + 1].data();
    const V3 z = detail::col3(T, 2);
    const V3 o = detail::col3(T, 3);
    const V3 r = o - o_prev;
    a += detail::cross(wd, r) + detail::cross(w, detail::cross(w, r));
    if constexpr (Robot::links[k].type == JointType::revolute) {
      const V3 wz = qd_data[k] * z;
      wd += qdd_data[k] * z + detail::cross(w, wz);
      w += wz;
    } else {
      a += 2.0 * detail::cross(w, qd_data[k] * z) + qdd_data[k] * z;
    }
    o_prev = o;
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      constexpr double m = detail::link_mass<Robot, k>.mass;
      const V3 c = detail::load3(cogs[k + 1].data());
      const V3 rc = c - o;
      const V3 F = m * (a + detail::cross(wd, rc) + detail::cross(w, detail::cross(w, rc)));
      V3 h = detail::cross(c, F);
      if constexpr (detail::link_has_inertia<Robot, k>) {
        constexpr LinkMass lm = detail::link_mass<Robot, k>;
        const V3 w_l = detail::rotate_transpose(T, w);
        const V3 wd_l = detail::rotate_transpose(T, wd);
        const V3 Iw{lm.inertia[0] * w_l.x + lm.inertia[3] * w_l.y + lm.inertia[4] * w_l.z,
                    lm.inertia[3] * w_l.x + lm.inertia[1] * w_l.y + lm.inertia[5] * w_l.z,
                    lm.inertia[4] * w_l.x + lm.inertia[5] * w_l.y + lm.inertia[2] * w_l.z};
        const V3 Iwd{lm.inertia[0] * wd_l.x + lm.inertia[3] * wd_l.y + lm.inertia[4] * wd_l.z,
                     lm.inertia[3] * wd_l.x + lm.inertia[1] * wd_l.y + lm.inertia[5] * wd_l.z,
                     lm.inertia[4] * wd_l.x + lm.inertia[5] * wd_l.y + lm.inertia[2] * wd_l.z};
        h += detail::rotate(T, Iwd + detail::cross(w_l, Iw));
      }
      force[k] = F;
      moment[k] = h;
    }
  });

  V3 f{0.0, 0.0, 0.0};
  V3 h{0.0, 0.0, 0.0};
  if (payload.mass != 0.0) {
    // a, w, wd now belong to the last link, which carries the flange, tool and payload.
    const double* T_tool = poses[n + 2].data();
    const V3 c =
        detail::col3(T_tool, 3) + detail::rotate(T_tool, detail::load3(payload.cog_tool.data()));
    const V3 rc = c - o_prev;
    f = payload.mass * (a + detail::cross(wd, rc) + detail::cross(w, detail::cross(w, rc)));
    h = detail::cross(c, f);
  }
  double* out = tau.data();
  detail::static_for_reverse<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      f += force[k];
      h += moment[k];
    }
    const double* T = poses[k + 1].data();
    const V3 z = detail::col3(T, 2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      out[k] = detail::dot(z, h - detail::cross(detail::col3(T, 3), f));
    } else {
      out[k] = detail::dot(z, f);
    }
  });
  return true;
}

}  // namespace forcesense
