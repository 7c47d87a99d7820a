/// \file
/// \brief Craig's modified Denavit-Hartenberg link, link mass properties and joint limits.
///
/// Convention (Craig, *Introduction to Robotics*, 3rd ed., eq. 3.6): the transform from frame
/// i-1 to frame i is `RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)`. Joint i moves
/// frame i about (revolute) or along (prismatic) its own z axis, and frame i's origin lies on the
/// joint axis. Lengths [m], angles [rad], masses [kg], inertias [kg m^2].
#pragma once

#include <array>
#include <cmath>

#include <forcesense/core/spatial.hpp>

namespace forcesense {

/// \brief Kind of a joint: rotation about or translation along its z axis.
enum class JointType {
  revolute,   ///< joint variable is an angle [rad] added to `theta_offset`
  prismatic,  ///< joint variable is a length [m] added to `d`
};

/// \brief One row of a modified D-H table (Craig eq. 3.6).
///
/// The transform from frame i-1 to frame i is
/// `RotX(alpha_prev) TransX(a_prev) RotZ(theta) TransZ(d)` with
/// - revolute: `theta = q + theta_offset`, `d` fixed;
/// - prismatic: `d = q + d` (the member is the offset), `theta = theta_offset`.
struct DhLink {
  double alpha_prev = 0.0;               ///< alpha_{i-1}: twist about x_{i-1} [rad]
  double a_prev = 0.0;                   ///< a_{i-1}: length along x_{i-1} [m]
  double d = 0.0;                        ///< d_i: offset along z_i [m] (prismatic: at q = 0)
  double theta_offset = 0.0;             ///< theta_i at q = 0: angle about z_i [rad]
  JointType type = JointType::revolute;  ///< what the joint variable moves
};

/// \brief The transform `T_{i-1}_i` of one D-H row at joint value `q`, as a plain product of the
/// four elementary transforms.
///
/// This is the readable reference used by tests and setup code; `ChainState::update` uses a
/// folded fast path that gives the same result.
/// \param[in] link the D-H row
/// \param[in] q    joint value: angle [rad] (revolute) or length [m] (prismatic)
/// \return pose of frame i in frame i-1. Non-finite `q` gives a non-finite transform (this
///         reference function does not check; `ChainState::update` does).
/// \note Real-time: noexcept, no allocation. Source: Craig eq. 3.6.
inline Isometry3 dh_transform(const DhLink& link, double q) noexcept {
  const bool revolute = link.type == JointType::revolute;
  const double theta = revolute ? q + link.theta_offset : link.theta_offset;
  const double d = revolute ? link.d : q + link.d;
  Isometry3 T = Isometry3::Identity();
  T.rotate(Eigen::AngleAxisd(link.alpha_prev, Vector3::UnitX()));
  T.translate(Vector3(link.a_prev, 0.0, 0.0));
  T.rotate(Eigen::AngleAxisd(theta, Vector3::UnitZ()));
  T.translate(Vector3(0.0, 0.0, d));
  return T;
}

/// \brief Mass properties of one link.
///
/// `inertia` holds the entries of the inertia tensor about the CoG with axes parallel to the
/// link's D-H frame (the tensor is `[[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]`, i.e. `xy` is the
/// tensor entry, not the negated product of inertia). When `has_inertia` is false the link is a
/// point mass at its CoG: every dynamics function then treats its inertia tensor as zero.
struct LinkMass {
  double mass = 0.0;                ///< [kg]
  std::array<double, 3> cog{};      ///< centre of gravity in the link's D-H frame [m]
  std::array<double, 6> inertia{};  ///< about the CoG, link axes: xx, yy, zz, xy, xz, yz [kg m^2]
  bool has_inertia = false;         ///< false: point mass (inertia taken as zero)
};

/// \brief Limits of one joint. A value of 0 for `velocity` or `effort` means "not published" (see
/// the robot description's documentation); it is never a real limit of zero.
struct JointLimits {
  double lower = 0.0;     ///< lowest position [rad] (prismatic: [m])
  double upper = 0.0;     ///< highest position [rad] (prismatic: [m])
  double velocity = 0.0;  ///< largest speed [rad/s] (prismatic: [m/s]); 0 = not published
  double effort = 0.0;    ///< largest torque [N m] (prismatic: force [N]); 0 = not published
};

}  // namespace forcesense
