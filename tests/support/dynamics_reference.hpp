// Dynamics references the chain tests share (test support only): a random tool payload and the
// mass matrix read column by column from recursive Newton-Euler (qdd = e_k, qd = 0, g = 0).
#pragma once

#include <random>

#include <Eigen/Core>

#include <forcesense/chain.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"

namespace forcesense::test {

/// A payload of mass in [0.2, 3] kg with its CoG in the box of half-width 0.15 m about the tool
/// origin.
inline Payload random_dynamics_payload(std::mt19937& rng) {
  const double m = std::uniform_real_distribution<double>(0.2, 3.0)(rng);
  return Payload{m, random_vec3(rng, 0.15)};
}

/// The joint-space mass matrix at `s` from inverse dynamics: column k is the torque for
/// qdd = e_k with qd = 0 and no gravity.
template <class ChainT>
Eigen::Matrix<double, ChainT::dof, ChainT::dof> mass_matrix_from_rnea(const ChainState<ChainT>& s,
                                                                      const Payload& payload) {
  using Vec = typename ChainT::JointVector;
  Eigen::Matrix<double, ChainT::dof, ChainT::dof> M;
  Vec tau;
  for (int k = 0; k < ChainT::dof; ++k) {
    REQUIRE(inverse_dynamics(s, Vec::Zero(), Vec::Unit(k), Vector3::Zero(), payload, tau));
    M.col(k) = tau;
  }
  return M;
}

}  // namespace forcesense::test
