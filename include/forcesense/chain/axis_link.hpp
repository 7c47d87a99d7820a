/// \file
/// \brief The second row kind of a robot description: a joint given, as in URDF, by a fixed
/// transform followed by a motion about or along an arbitrary unit axis; and constexpr builders.
///
/// A description whose `links` are `AxisLink` rows (instead of D-H rows) has a `FixedTransform`
/// flange; the kernels dispatch on the row type at compile time. Link i's frame is the joint's
/// child frame: the transform from frame i-1 to frame i is
/// `T_{i-1,i}(q) = [R p] Motion(axis, q)`, with `Motion` a rotation by q about `axis`
/// (revolute) or a translation by q along it (prismatic); the axis passes through frame i's
/// origin and has the same coordinates in frames i and "i-1 after [R p]". Masses (`LinkMass`)
/// are given in frame i, as for D-H rows. Constant rotation entries of 0 and +-1, zero
/// translations and axes along +-x, +-y or +-z are folded away at compile time.
///
/// \code
/// struct MyArm {
///   static constexpr std::string_view name = "my_arm";
///   static constexpr std::array<forcesense::AxisLink, 2> links{
///       forcesense::axis_link_rpy({0.0, 0.0, 0.3}, {0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}),
///       forcesense::axis_link_rpy({0.25, 0.0, 0.0}, {1.5707963267948966, 0.0, 0.0},
///                                 {0.0, 0.6, 0.8})};
///   static constexpr std::array<forcesense::LinkMass, 2> masses{};
///   static constexpr std::array<forcesense::JointLimits, 2> limits{};
///   static constexpr forcesense::FixedTransform flange =
///       forcesense::fixed_transform_rpy({0.0, 0.0, 0.08}, {0.0, 0.0, 0.0});
///   static constexpr std::array<double, 3> gravity{0.0, 0.0, -9.80665};
/// };
/// \endcode
#pragma once

#include <array>

#include <forcesense/chain/dh.hpp>
#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense {

/// \brief A rigid transform `[R p]`: rotation `R` (row-major 3x3, orthonormal) and translation
/// `p` [m], both in the parent frame.
struct FixedTransform {
  std::array<double, 3> xyz{};                                                  ///< p [m]
  std::array<double, 9> rotation{1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};  ///< R, row-major
};

/// \brief One joint as a fixed transform `origin` followed by a motion about or along the unit
/// vector `axis` (coordinates in the joint's child frame), URDF's joint model.
struct AxisLink {
  FixedTransform origin{};                    ///< pose of the joint frame at q = 0 in frame i-1
  std::array<double, 3> axis{0.0, 0.0, 1.0};  ///< unit axis of the joint [unitless]
  JointType type = JointType::revolute;       ///< what the joint variable moves
};

/// \brief The rotation `Rz(yaw) Ry(pitch) Rx(roll)` of URDF's `rpy` (fixed axes x, y, z), with
/// multiples of 90 degrees exact.
/// \param[in] rpy roll, pitch, yaw [rad]
/// \return the rotation, row-major
constexpr std::array<double, 9> rotation_rpy(const std::array<double, 3>& rpy) noexcept {
  const double cr = detail::exact_cos(rpy[0]);
  const double sr = detail::exact_sin(rpy[0]);
  const double cp = detail::exact_cos(rpy[1]);
  const double sp = detail::exact_sin(rpy[1]);
  const double cy = detail::exact_cos(rpy[2]);
  const double sy = detail::exact_sin(rpy[2]);
  return {cy * cp,
          cy * sp * sr - sy * cr,
          cy * sp * cr + sy * sr,
          sy * cp,
          sy * sp * sr + cy * cr,
          sy * sp * cr - cy * sr,
          -sp,
          cp * sr,
          cp * cr};
}

/// \brief A fixed transform from a translation and a row-major rotation.
/// \param[in] xyz      translation [m]
/// \param[in] rotation rotation matrix, row-major (orthonormal)
/// \return the transform
constexpr FixedTransform fixed_transform(const std::array<double, 3>& xyz,
                                         const std::array<double, 9>& rotation) noexcept {
  return FixedTransform{xyz, rotation};
}

/// \brief A fixed transform from URDF's `origin xyz rpy`.
/// \param[in] xyz translation [m]
/// \param[in] rpy roll, pitch, yaw [rad] (see `rotation_rpy`)
/// \return the transform
constexpr FixedTransform fixed_transform_rpy(const std::array<double, 3>& xyz,
                                             const std::array<double, 3>& rpy) noexcept {
  return FixedTransform{xyz, rotation_rpy(rpy)};
}

/// \brief An axis row from a translation and a row-major rotation.
/// \param[in] xyz      translation of the joint frame in frame i-1 [m]
/// \param[in] rotation rotation of the joint frame in frame i-1, row-major (orthonormal)
/// \param[in] axis     unit axis in the joint frame
/// \param[in] type     what the joint variable moves
/// \return the row
constexpr AxisLink axis_link(const std::array<double, 3>& xyz,
                             const std::array<double, 9>& rotation,
                             const std::array<double, 3>& axis,
                             JointType type = JointType::revolute) noexcept {
  return AxisLink{FixedTransform{xyz, rotation}, axis, type};
}

/// \brief An axis row from URDF's `origin xyz rpy` and `axis xyz`.
/// \param[in] xyz  translation of the joint frame in frame i-1 [m]
/// \param[in] rpy  roll, pitch, yaw of the joint frame [rad] (see `rotation_rpy`)
/// \param[in] axis unit axis in the joint frame
/// \param[in] type what the joint variable moves
/// \return the row
constexpr AxisLink axis_link_rpy(const std::array<double, 3>& xyz,
                                 const std::array<double, 3>& rpy,
                                 const std::array<double, 3>& axis,
                                 JointType type = JointType::revolute) noexcept {
  return AxisLink{fixed_transform_rpy(xyz, rpy), axis, type};
}

/// \brief The transform of a fixed transform, as an `Isometry3` (reference and setup code).
/// \param[in] t the transform
/// \return `[R p]`
/// \note Real-time: noexcept, no allocation.
inline Isometry3 to_isometry(const FixedTransform& t) noexcept {
  Isometry3 T = Isometry3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      T.linear()(r, c) = t.rotation[static_cast<std::size_t>(3 * r + c)];
    }
    T.translation()(r) = t.xyz[static_cast<std::size_t>(r)];
  }
  return T;
}

/// \brief The transform `T_{i-1,i}` of one axis row at joint value `q`, as the plain product
/// `[R p] Motion(axis, q)` (the readable reference; `ChainState::update` folds it).
/// \param[in] link the row
/// \param[in] q    joint value: angle [rad] (revolute) or length [m] (prismatic)
/// \return pose of frame i in frame i-1 (non-finite `q` gives a non-finite transform)
/// \note Real-time: noexcept, no allocation.
inline Isometry3 axis_transform(const AxisLink& link, double q) noexcept {
  const Vector3 a(link.axis[0], link.axis[1], link.axis[2]);
  Isometry3 T = to_isometry(link.origin);
  if (link.type == JointType::revolute) {
    T.rotate(Eigen::AngleAxisd(q, a));
  } else {
    T.translate(q * a);
  }
  return T;
}

}  // namespace forcesense
