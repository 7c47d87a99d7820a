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

/// Inertia tensor of link K about its CoG in its own frame.
template <class Robot, std::size_t K>
inline Matrix3 link_inertia() noexcept {
  constexpr LinkMass m = link_mass<Robot, K>;
  Matrix3 I;
  I << m.inertia[0], m.inertia[3], m.inertia[4], m.inertia[3], m.inertia[1], m.inertia[5],
      m.inertia[4], m.inertia[5], m.inertia[2];
  return I;
}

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
/// quasi-static model (section 6.2) is this with `g_base = Robot::gravity`.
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
  if (!s.valid() || !g_base.allFinite() || !std::isfinite(payload.mass) ||
      !payload.cog_tool.allFinite()) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const auto& cogs = s.cogs();
  double M = 0.0;
  Vector3 S = Vector3::Zero();
  if (payload.mass != 0.0) {
    const Isometry3& T_tool = poses[n + 2];
    M = payload.mass;
    S = payload.mass * (T_tool.translation() + T_tool.linear() * payload.cog_tool);
  }
  detail::static_for_reverse<n>([&](auto i) {
    constexpr std::size_t k = decltype(i)::value;
    if constexpr (detail::link_has_mass<Robot, k>) {
      constexpr double m = detail::link_mass<Robot, k>.mass;
      M += m;
      S += m * cogs[k + 1];
    }
    const Isometry3& T = poses[k + 1];
    const auto z = T.linear().col(2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      tau[static_cast<Eigen::Index>(k)] = (S - M * T.translation()).dot(z.cross(g_base));
    } else {
      tau[static_cast<Eigen::Index>(k)] = -M * z.dot(g_base);
    }
  });
  return true;
}

/// \brief Holding torques for the robot's documented gravity (`ChainT::gravity_base()`), no
/// payload. See the general overload.
/// \param[in]  s   an updated state
/// \param[out] tau joint torques (dim dof) [N m or N]; zero on failure
/// \return false (tau zero) when `s` is invalid
/// \note Real-time: noexcept, no allocation. Source: thesis section 6.2 (quasi-static model).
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
/// \note Real-time: noexcept, no allocation. Source: Craig eq. 5.105 (tau = J^T F).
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
  if (!s.valid() || !p_body.allFinite() || !f_base.allFinite()) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const Isometry3& T_b = poses[static_cast<std::size_t>(body)];
  const Vector3 p = T_b.translation() + T_b.linear() * p_body;
  const int moving = body < dof ? body : dof;
  detail::static_for<static_cast<std::size_t>(dof)>([&](auto i) {
    constexpr std::size_t k = decltype(i)::value;
    constexpr auto row = static_cast<Eigen::Index>(k);
    if (static_cast<int>(k) >= moving) {
      tau[row] = 0.0;
      return;
    }
    const Isometry3& T = poses[k + 1];
    const auto z = T.linear().col(2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      tau[row] = z.dot((p - T.translation()).cross(f_base));
    } else {
      tau[row] = z.dot(f_base);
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
/// \note Real-time: noexcept, no allocation. Source: Craig eq. 5.105.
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
  if (!s.valid() || !p_body.allFinite() || !w_base.all_finite()) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const Isometry3& T_b = poses[static_cast<std::size_t>(body)];
  const Vector3 p = T_b.translation() + T_b.linear() * p_body;
  const int moving = body < dof ? body : dof;
  detail::static_for<static_cast<std::size_t>(dof)>([&](auto i) {
    constexpr std::size_t k = decltype(i)::value;
    constexpr auto row = static_cast<Eigen::Index>(k);
    if (static_cast<int>(k) >= moving) {
      tau[row] = 0.0;
      return;
    }
    const Isometry3& T = poses[k + 1];
    const auto z = T.linear().col(2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      tau[row] = z.dot((p - T.translation()).cross(w_base.force) + w_base.torque);
    } else {
      tau[row] = z.dot(w_base.force);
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
/// \note Real-time: noexcept, no allocation. Source: Craig section 6.5 (eqs. 6.45-6.53), written
///       in base coordinates (Featherstone, *Rigid Body Dynamics Algorithms*, section 5.3).
template <class ChainT>
bool inverse_dynamics(const ChainState<ChainT>& s,
                      const typename ChainT::JointVector& qd,
                      const typename ChainT::JointVector& qdd,
                      const Vector3& g_base,
                      const Payload& payload,
                      typename ChainT::JointVector& tau) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  if (!s.valid() || !qd.allFinite() || !qdd.allFinite() || !g_base.allFinite() ||
      !std::isfinite(payload.mass) || !payload.cog_tool.allFinite()) {
    return detail::fail(tau);
  }
  const auto& poses = s.poses();
  const auto& cogs = s.cogs();

  // Only entries of links that contribute (link_is_dynamic) are written and read.
  std::array<Vector3, n> force;   // F_j [N], base frame
  std::array<Vector3, n> moment;  // N_j + c_j x F_j about the base origin [N m]
  Vector3 w = Vector3::Zero();
  Vector3 wd = Vector3::Zero();
  Vector3 a = -g_base;  // acceleration of the previous origin, gravity folded in
  Vector3 o_prev = poses[0].translation();

  detail::static_for<n>([&](auto i) {
    constexpr std::size_t k = decltype(i)::value;
    constexpr auto j = static_cast<Eigen::Index>(k);
    const Isometry3& T = poses[k + 1];
    const auto z = T.linear().col(2);
    const Vector3 o = T.translation();
    const Vector3 r = o - o_prev;
    a += wd.cross(r) + w.cross(w.cross(r));
    if constexpr (Robot::links[k].type == JointType::revolute) {
      const Vector3 wz = qd[j] * z;
      wd += qdd[j] * z + w.cross(wz);
      w += wz;
    } else {
      a += 2.0 * w.cross(qd[j] * z) + qdd[j] * z;
    }
    o_prev = o;
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      constexpr double m = detail::link_mass<Robot, k>.mass;
      const Vector3& c = cogs[k + 1];
      const Vector3 rc = c - o;
      const Vector3 F = m * (a + wd.cross(rc) + w.cross(w.cross(rc)));
      Vector3 h = c.cross(F);
      if constexpr (detail::link_has_inertia<Robot, k>) {
        const Matrix3 I = detail::link_inertia<Robot, k>();
        const auto R = T.linear();
        const Vector3 w_l = R.transpose() * w;
        const Vector3 wd_l = R.transpose() * wd;
        h += R * (I * wd_l + w_l.cross(I * w_l));
      }
      force[k] = F;
      moment[k] = h;
    }
  });

  Vector3 f = Vector3::Zero();
  Vector3 h = Vector3::Zero();
  if (payload.mass != 0.0) {
    // a, w, wd now belong to the last link, which carries the flange, tool and payload.
    const Isometry3& T_tool = poses[n + 2];
    const Vector3 c = T_tool.translation() + T_tool.linear() * payload.cog_tool;
    const Vector3 rc = c - o_prev;
    f = payload.mass * (a + wd.cross(rc) + w.cross(w.cross(rc)));
    h = c.cross(f);
  }
  detail::static_for_reverse<n>([&](auto i) {
    constexpr std::size_t k = decltype(i)::value;
    constexpr auto j = static_cast<Eigen::Index>(k);
    if constexpr (detail::link_is_dynamic<Robot, k>) {
      f += force[k];
      h += moment[k];
    }
    const Isometry3& T = poses[k + 1];
    const auto z = T.linear().col(2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      tau[j] = z.dot(h - T.translation().cross(f));
    } else {
      tau[j] = z.dot(f);
    }
  });
  return true;
}

}  // namespace forcesense
