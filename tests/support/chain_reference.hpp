// Independent references for the chain tests (test support only): forward kinematics as plain
// products of 4x4 elementary matrices, written here without any forcesense code, plus two test
// robots defined only for the tests (a planar 2-link arm and a mixed chain that exercises every
// code path: prismatic joints, general alphas and theta offsets, a base row, a flange row, full
// inertia tensors and a massless link).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <random>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain.hpp>

namespace forcesense::test {

using Matrix4 = Eigen::Matrix4d;

inline Matrix4 rot_x(double a) {
  Matrix4 m = Matrix4::Identity();
  m(1, 1) = std::cos(a);
  m(1, 2) = -std::sin(a);
  m(2, 1) = std::sin(a);
  m(2, 2) = std::cos(a);
  return m;
}

inline Matrix4 rot_z(double a) {
  Matrix4 m = Matrix4::Identity();
  m(0, 0) = std::cos(a);
  m(0, 1) = -std::sin(a);
  m(1, 0) = std::sin(a);
  m(1, 1) = std::cos(a);
  return m;
}

inline Matrix4 trans_x(double a) {
  Matrix4 m = Matrix4::Identity();
  m(0, 3) = a;
  return m;
}

inline Matrix4 trans_z(double d) {
  Matrix4 m = Matrix4::Identity();
  m(2, 3) = d;
  return m;
}

/// Craig eq. 3.6 as the plain product RotX TransX RotZ TransZ.
inline Matrix4 reference_dh(const DhLink& l, double q) {
  const bool revolute = l.type == JointType::revolute;
  const double theta = revolute ? q + l.theta_offset : l.theta_offset;
  const double d = revolute ? l.d : q + l.d;
  return rot_x(l.alpha_prev) * trans_x(l.a_prev) * rot_z(theta) * trans_z(d);
}

template <class Robot>
constexpr bool robot_has_base = requires {
  Robot::base;
};

template <class Robot>
Matrix4 reference_base_row() {
  if constexpr (robot_has_base<Robot>) {
    return reference_dh(Robot::base, 0.0);
  } else {
    return Matrix4::Identity();
  }
}

/// Poses of every body (0 base, 1..dof links, dof+1 flange, dof+2 tool) in base frame 0.
template <class ChainT>
std::array<Matrix4, static_cast<std::size_t>(ChainT::body_count)> reference_poses(
    const typename ChainT::JointVector& q, const Isometry3& T_flange_tool = Isometry3::Identity()) {
  using Robot = typename ChainT::RobotType;
  constexpr auto n = static_cast<std::size_t>(ChainT::dof);
  std::array<Matrix4, n + 3> T;
  T[0] = Matrix4::Identity();
  Matrix4 prev = reference_base_row<Robot>();
  for (std::size_t i = 0; i < n; ++i) {
    prev = prev * reference_dh(Robot::links[i], q[static_cast<Eigen::Index>(i)]);
    T[i + 1] = prev;
  }
  T[n + 1] = T[n] * reference_dh(Robot::flange, 0.0);
  T[n + 2] = T[n + 1] * T_flange_tool.matrix();
  return T;
}

inline Vector3 apply(const Matrix4& T, const Vector3& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

/// Rotation vector (angle times axis) of R_plus R_minus^T divided by 2h: the angular velocity
/// from a central difference of two orientations a step h either side.
inline Vector3 rotation_rate(const Matrix4& T_plus, const Matrix4& T_minus, double h) {
  const Eigen::Matrix3d dR =
      T_plus.topLeftCorner<3, 3>() * T_minus.topLeftCorner<3, 3>().transpose();
  const Eigen::AngleAxisd aa(dR);
  return aa.angle() * aa.axis() / (2.0 * h);
}

/// Joint values uniform inside the limits (prismatic and revolute alike).
template <class ChainT, class Rng>
typename ChainT::JointVector random_q(Rng& rng) {
  typename ChainT::JointVector q;
  for (int i = 0; i < ChainT::dof; ++i) {
    const auto& lim = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
    q[i] = std::uniform_real_distribution<double>(lim.lower, lim.upper)(rng);
  }
  return q;
}

template <class ChainT, class Rng>
typename ChainT::JointVector random_vector(Rng& rng, double bound) {
  typename ChainT::JointVector v;
  std::uniform_real_distribution<double> u(-bound, bound);
  for (int i = 0; i < ChainT::dof; ++i) {
    v[i] = u(rng);
  }
  return v;
}

template <class Rng>
Vector3 random_vec3(Rng& rng, double bound) {
  std::uniform_real_distribution<double> u(-bound, bound);
  const double x = u(rng);
  const double y = u(rng);
  const double z = u(rng);
  return {x, y, z};
}

template <class Rng>
Isometry3 random_pose(Rng& rng, double bound) {
  const Vector3 axis = random_vec3(rng, 1.0).normalized();
  const double angle = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
  Isometry3 T = Isometry3::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  T.translation() = random_vec3(rng, bound);
  return T;
}

/// A planar 2-link arm in the x-y plane of frame 0 (joint axes along z0), link lengths l1, l2,
/// CoGs on the links at lc1, lc2 from their joints, inertias izz about the CoGs. The flange is the
/// tip of link 2.
struct Planar2 {
  static constexpr double l1 = 0.7;
  static constexpr double l2 = 0.5;
  static constexpr double lc1 = 0.3;
  static constexpr double lc2 = 0.2;
  static constexpr double m1 = 3.0;
  static constexpr double m2 = 2.0;
  static constexpr double i1 = 0.05;  // about the CoG, z axis [kg m^2]
  static constexpr double i2 = 0.02;
  static constexpr std::string_view name = "planar2";
  static constexpr std::array<DhLink, 2> links{DhLink{}, DhLink{0.0, l1, 0.0, 0.0}};
  static constexpr std::array<LinkMass, 2> masses{
      LinkMass{m1, {lc1, 0.0, 0.0}, {0.01, 0.04, i1, 0.0, 0.0, 0.0}, true},
      LinkMass{m2, {lc2, 0.0, 0.0}, {0.005, 0.018, i2, 0.0, 0.0, 0.0}, true}};
  static constexpr std::array<JointLimits, 2> limits{JointLimits{-3.0, 3.0, 1.0, 1.0},
                                                     JointLimits{-3.0, 3.0, 1.0, 1.0}};
  static constexpr DhLink flange{0.0, l2, 0.0, 0.0};
  static constexpr std::array<double, 3> gravity{0.0, -9.81, 0.0};
};

/// Every code path at once: a base row, prismatic joints (with theta offsets), general alphas
/// (35 deg, -60 deg), alpha of 180 deg, theta offsets of +-90 deg and general, a massless link,
/// point masses and full inertia tensors, and a flange row.
struct MixedChain {
  static constexpr std::string_view name = "mixed";
  static constexpr double deg = std::numbers::pi / 180.0;
  static constexpr DhLink base{0.0, 0.05, 0.1, 30.0 * deg};
  static constexpr std::array<DhLink, 6> links{
      DhLink{0.0, 0.0, 0.2, 10.0 * deg},
      DhLink{-90.0 * deg, 0.1, 0.15, 20.0 * deg, JointType::prismatic},
      DhLink{35.0 * deg, 0.3, -0.05, 0.0},
      DhLink{180.0 * deg, 0.0, 0.05, 90.0 * deg, JointType::prismatic},
      DhLink{90.0 * deg, 0.02, 0.1, -90.0 * deg},
      DhLink{-90.0 * deg, 0.0, 0.0, 0.0, JointType::prismatic},
  };
  static constexpr std::array<LinkMass, 6> masses{
      LinkMass{2.0, {0.01, 0.02, 0.1}, {0.03, 0.04, 0.02, 0.001, -0.002, 0.003}, true},
      LinkMass{1.5, {0.0, 0.05, -0.02}, {}, false},
      LinkMass{0.0, {}, {}, false},
      LinkMass{1.2, {0.1, -0.03, 0.02}, {0.01, 0.012, 0.008, -0.001, 0.0005, 0.002}, true},
      LinkMass{0.8, {-0.02, 0.0, 0.06}, {0.004, 0.005, 0.003, 0.0, 0.0, 0.0}, true},
      LinkMass{0.5, {0.03, 0.01, 0.04}, {0.002, 0.002, 0.001, 0.0001, 0.0, -0.0002}, true},
  };
  static constexpr std::array<JointLimits, 6> limits{
      JointLimits{-3.0, 3.0, 1.0, 1.0}, JointLimits{-0.1, 0.2, 1.0, 1.0},
      JointLimits{-3.0, 3.0, 1.0, 1.0}, JointLimits{-0.05, 0.1, 1.0, 1.0},
      JointLimits{-3.0, 3.0, 1.0, 1.0}, JointLimits{0.0, 0.1, 1.0, 1.0},
  };
  static constexpr DhLink flange{-60.0 * deg, 0.03, 0.07, 45.0 * deg};
  static constexpr std::array<double, 3> gravity{0.0, 0.0, -9.81};
};

}  // namespace forcesense::test
