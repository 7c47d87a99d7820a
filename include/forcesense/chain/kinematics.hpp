/// \file
/// \brief Forward kinematics, points on bodies and the geometric Jacobian of any point on any body,
/// read from a `ChainState` (nothing here recomputes forward kinematics).
///
/// Fail-safe (chain.hpp): given an invalid state or a non-finite point, every function here
/// returns or fills NaN, and `jacobian` returns false.
#pragma once

#include <cstddef>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/chain/rows.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense {

/// \brief Coordinates in which a Jacobian or a point is expressed.
enum class Frame {
  base,   ///< D-H frame 0 of the chain
  world,  ///< the world frame, through the chain's mount `T_world_base`
};

/// \brief Pose of body `body` in base frame 0 (`s.T_base_body(body)`).
/// \param[in] s    an updated state
/// \param[in] body body index 0 .. dof + 2 (see chain.hpp)
/// \return T_base_body; rotation and translation NaN when `s` is invalid
/// \note Real-time: noexcept, no allocation. Source: Craig eq. 3.6, chained.
template <class ChainT>
[[nodiscard]] const Isometry3& forward_kinematics(const ChainState<ChainT>& s, int body) noexcept {
  return s.T_base_body(body);
}

/// \brief Position in base frame 0 of the point `p_body` fixed on body `body`.
/// \param[in] s      an updated state
/// \param[in] body   body index 0 .. dof + 2
/// \param[in] p_body the point in the body's frame [m]
/// \return the point in base frame 0 [m]; all NaN when `s` is invalid or `p_body` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] Vector3 point_position(const ChainState<ChainT>& s,
                                     int body,
                                     const Vector3& p_body) noexcept {
  if (!s.valid() || !detail::all_finite(p_body.data(), 3)) {
    return Vector3::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  const Isometry3& T = s.T_base_body(body);
  return T.translation() + T.linear() * p_body;
}

/// \brief Position of the point `p_body` fixed on body `body`, in base or world coordinates.
/// \param[in] s      an updated state
/// \param[in] body   body index 0 .. dof + 2
/// \param[in] p_body the point in the body's frame [m]
/// \param[in] frame  coordinates of the result
/// \return the point [m]; all NaN when `s` is invalid or `p_body` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] Vector3 point_position(const ChainState<ChainT>& s,
                                     int body,
                                     const Vector3& p_body,
                                     Frame frame) noexcept {
  const Vector3 p_base = point_position(s, body, p_body);
  if (frame == Frame::world) {
    return s.chain().T_world_base * p_base;
  }
  return p_base;
}

/// \brief Geometric Jacobian of the point `p_body` fixed on body `body`.
///
/// Column i (joint i, axis z_i through origin o_i, both in base frame 0; for an axis row z_i is
/// its `axis` in base frame 0):
/// revolute `[z_i x (p - o_i); z_i]`, prismatic `[z_i; 0]` (Craig ch. 5). Columns of joints
/// that do not move the body (i > body) are zero; for the base (body 0) J is zero. Rows 0-2 give
/// the velocity of the point [m/s per rad/s or m/s], rows 3-5 the body's angular velocity.
/// With `Frame::world` both row blocks are rotated into the world frame by the mount's rotation.
/// \param[in]  s      an updated state
/// \param[in]  body   body index 0 .. dof + 2
/// \param[in]  p_body the point in the body's frame [m]
/// \param[out] J      the 6 x dof Jacobian; all NaN on failure
/// \param[in]  frame  coordinates of the rows
/// \return true on success; false (J all NaN) when `s` is invalid or `p_body` is not finite
/// \note Real-time: noexcept, no allocation.
template <class ChainT>
[[nodiscard]] bool jacobian(const ChainState<ChainT>& s,
                            int body,
                            const Vector3& p_body,
                            typename ChainT::Jacobian& J,
                            Frame frame = Frame::base) noexcept {
  using Robot = typename ChainT::RobotType;
  using detail::FrameView;
  using detail::V3;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  FORCESENSE_ASSERT(body >= 0 && body < ChainT::body_count, "jacobian: body index out of range");
  if (!s.valid() || !detail::all_finite(p_body.data(), 3)) {
    detail::fill_nan(J.data(), 6 * n);
    return false;
  }
  const auto& poses = s.poses();
  const V3 p =
      FrameView{poses[static_cast<std::size_t>(body)].data()}.point(detail::load3(p_body.data()));
  double* out = J.data();  // column-major 6 x dof: column k at out[6k .. 6k+5]
  detail::for_each_joint<n>(
      body,
      [&](auto i) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t k = decltype(i)::value;
        const FrameView joint{poses[k + 1].data()};
        double* col = out + 6 * k;
        using Row = detail::LinkRow<Robot, k>;
        const V3 z = detail::joint_axis<Row>(joint);
        if constexpr (Row::revolute) {
          detail::store3(detail::cross(z, p - joint.origin()), col);  // z_i x (p - o_i)
          detail::store3(z, col + 3);                                 // z_i
        } else {
          detail::store3(z, col);  // z_i
          detail::store3(V3{0.0, 0.0, 0.0}, col + 3);
        }
      },
      [&](auto i) FORCESENSE_DETAIL_INLINE {
        constexpr std::size_t k = decltype(i)::value;
        double* col = out + 6 * k;
        detail::store3(V3{0.0, 0.0, 0.0}, col);
        detail::store3(V3{0.0, 0.0, 0.0}, col + 3);
      });
  if (frame == Frame::world) {
    const FrameView mount{s.chain().T_world_base.data()};
    for (std::size_t k = 0; k < n; ++k) {
      double* col = out + 6 * k;
      detail::store3(mount.rotate(detail::load3(col)), col);
      detail::store3(mount.rotate(detail::load3(col + 3)), col + 3);
    }
  }
  return true;
}

}  // namespace forcesense
