// Random samples for chain tests and benchmarks (test/bench support only): joint positions inside
// a robot's limits, joint velocities and accelerations, points, rigid transforms and payloads.
#pragma once

#include <cmath>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/dynamics.hpp>

namespace forcesense::test {

/// Joint positions drawn uniformly inside each joint's [lower, upper] limit [rad].
template <class ChainT, class Rng>
typename ChainT::JointVector random_joint_positions(Rng& rng) {
  typename ChainT::JointVector q;
  for (int i = 0; i < ChainT::dof; ++i) {
    const auto& limit = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
    q(i) = std::uniform_real_distribution<double>(limit.lower, limit.upper)(rng);
  }
  return q;
}

/// Each entry uniform in [-bound, bound]; used for joint velocities [rad/s] and accelerations
/// [rad/s^2]. The inverse-dynamics cross-checks compare two implementations of the same
/// equations, so the values need not be reachable by the real drives.
template <class ChainT, class Rng>
typename ChainT::JointVector random_joint_vector(Rng& rng, double bound) {
  typename ChainT::JointVector v;
  std::uniform_real_distribution<double> u(-bound, bound);
  for (int i = 0; i < ChainT::dof; ++i) {
    v(i) = u(rng);
  }
  return v;
}

/// A point with each coordinate uniform in [-half_width, half_width] [m].
template <class Rng>
Vector3 random_point(Rng& rng, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  const double x = u(rng);
  const double y = u(rng);
  const double z = u(rng);
  return {x, y, z};
}

/// A unit vector, uniform on the sphere (normalised Gaussian sample).
template <class Rng>
Vector3 random_unit_vector(Rng& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector3 v;
  do {
    const double x = n(rng);
    const double y = n(rng);
    const double z = n(rng);
    v = Vector3(x, y, z);
  } while (v.norm() < 1e-6);
  return v.normalized();
}

/// A rigid transform: uniformly random rotation (unit quaternion from a 4-D Gaussian) and a
/// translation with coordinates in [-half_width, half_width] [m].
template <class Rng>
Isometry3 random_isometry(Rng& rng, double half_width) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond r;
  do {
    const double w = n(rng);
    const double x = n(rng);
    const double y = n(rng);
    const double z = n(rng);
    r = Eigen::Quaterniond(w, x, y, z);
  } while (r.norm() < 1e-6);
  Isometry3 T = Isometry3::Identity();
  T.linear() = r.normalized().toRotationMatrix();
  T.translation() = random_point(rng, half_width);
  return T;
}

/// A payload of mass in [0.2, 5] kg with its CoG within 0.1 m of the tool origin.
template <class Rng>
Payload random_payload(Rng& rng) {
  Payload p;
  p.mass = std::uniform_real_distribution<double>(0.2, 5.0)(rng);
  p.cog_tool = random_point(rng, 0.1);
  return p;
}

}  // namespace forcesense::test
