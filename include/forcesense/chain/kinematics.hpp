/// \file
/// \brief Forward kinematics, points on bodies and the geometric Jacobian of any point on any body,
/// read from a `ChainState` (nothing here recomputes forward kinematics).
#pragma once

#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense {

/// \brief Coordinates in which a Jacobian or a point is expressed.
enum class Frame {
  base,   ///< D-H frame 0 of the chain
  world,  ///< the world frame, through the chain's mount `T_world_base`
};

/// \brief Pose of body `body` in base frame 0 (`s.T_base_body(body)`).
/// \param[in] s    an updated state
/// \param[in] body body index 0 .. dof + 2 (see chain.hpp)
/// \return T_base_body; the identity when `s` is invalid
/// \note Real-time: noexcept, no allocation. Source: Craig eq. 3.6 chained (eq. 3.64).
template <class ChainT>
[[nodiscard]] const Isometry3& forward_kinematics(const ChainState<ChainT>& s, int body) noexcept {
  return s.T_base_body(body);
}

/// \brief Position in base frame 0 of the point `p_body` fixed on body `body`.
/// \param[in] s      an updated state
/// \param[in] body   body index 0 .. dof + 2
/// \param[in] p_body the point in the body's frame [m]
/// \return the point in base frame 0 [m]; zero when `s` is invalid or `p_body` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] Vector3 point_position(const ChainState<ChainT>& s,
                                     int body,
                                     const Vector3& p_body) noexcept {
  if (!s.valid() || !p_body.allFinite()) {
    return Vector3::Zero();
  }
  const Isometry3& T = s.T_base_body(body);
  return T.translation() + T.linear() * p_body;
}

/// \brief Position of the point `p_body` fixed on body `body`, in base or world coordinates.
/// \param[in] s      an updated state
/// \param[in] body   body index 0 .. dof + 2
/// \param[in] p_body the point in the body's frame [m]
/// \param[in] frame  coordinates of the result
/// \return the point [m]; zero when `s` is invalid or `p_body` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] Vector3 point_position(const ChainState<ChainT>& s,
                                     int body,
                                     const Vector3& p_body,
                                     Frame frame) noexcept {
  if (!s.valid() || !p_body.allFinite()) {
    return Vector3::Zero();
  }
  const Vector3 p_base = point_position(s, body, p_body);
  if (frame == Frame::world) {
    return s.chain().T_world_base * p_base;
  }
  return p_base;
}

/// \brief Geometric Jacobian of the point `p_body` fixed on body `body`.
///
/// Column i (joint i, axis z_i through origin o_i, both in base frame 0):
/// revolute `[z_i x (p - o_i); z_i]`, prismatic `[z_i; 0]` (Craig eq. 5.64 ff.). Columns of joints
/// that do not move the body (i > body) are zero; for the base (body 0) J is zero. Rows 0-2 give
/// the velocity of the point [m/s per rad/s or m/s], rows 3-5 the body's angular velocity.
/// With `Frame::world` both row blocks are rotated into the world frame by the mount's rotation.
/// \param[in]  s      an updated state
/// \param[in]  body   body index 0 .. dof + 2
/// \param[in]  p_body the point in the body's frame [m]
/// \param[out] J      the 6 x dof Jacobian; all zeros on failure
/// \param[in]  frame  coordinates of the rows
/// \return true on success; false (J zero) when `s` is invalid or `p_body` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
bool jacobian(const ChainState<ChainT>& s,
              int body,
              const Vector3& p_body,
              typename ChainT::Jacobian& J,
              Frame frame = Frame::base) noexcept {
  using Robot = typename ChainT::RobotType;
  constexpr int dof = ChainT::dof;
  FORCESENSE_ASSERT(body >= 0 && body < ChainT::body_count, "jacobian: body index out of range");
  if (!s.valid() || !p_body.allFinite()) {
    J.setZero();
    return false;
  }
  const auto& poses = s.poses();
  const Isometry3& T_b = poses[static_cast<std::size_t>(body)];
  const Vector3 p = T_b.translation() + T_b.linear() * p_body;
  const int moving = body < dof ? body : dof;
  detail::static_for<static_cast<std::size_t>(dof)>([&](auto i) {
    constexpr std::size_t k = decltype(i)::value;
    constexpr auto col = static_cast<Eigen::Index>(k);
    if (static_cast<int>(k) >= moving) {
      J.col(col).setZero();
      return;
    }
    const Isometry3& T = poses[k + 1];
    const auto z = T.linear().col(2);
    if constexpr (Robot::links[k].type == JointType::revolute) {
      J.template block<3, 1>(0, col) = z.cross(p - T.translation());
      J.template block<3, 1>(3, col) = z;
    } else {
      J.template block<3, 1>(0, col) = z;
      J.template block<3, 1>(3, col).setZero();
    }
  });
  if (frame == Frame::world) {
    const Matrix3 R = s.chain().T_world_base.linear();
    J.template topRows<3>() = (R * J.template topRows<3>()).eval();
    J.template bottomRows<3>() = (R * J.template bottomRows<3>()).eval();
  }
  return true;
}

}  // namespace forcesense
