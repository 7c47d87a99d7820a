/// \file
/// \brief `Motion<N>`: the joint velocities and accelerations of one cycle, the input of every
/// in-motion model (inverse dynamics in the sensor policies, friction).
#pragma once

#include <Eigen/Core>

#include <forcesense/config.hpp>

namespace forcesense {

/// \brief Joint velocities and accelerations of one cycle, for a chain with `N` joints.
///
/// Velocities [rad/s for revolute, m/s for prismatic joints], accelerations [rad/s², m/s²],
/// joint i in component i-1, in the sign convention of the chain's joint vector. Where they come
/// from (encoder differences, an observer, the trajectory generator's reference) is the caller's
/// choice; a model given a `Motion` that is not `finite()` fails (NaN result, `invalid_input`).
/// \tparam N number of joints (`ChainT::dof`)
template <int N>
struct Motion {
  using JointVector = Eigen::Matrix<double, N, 1>;  ///< one value per joint
  static constexpr int dof = N;                     ///< number of joints

  JointVector qd = JointVector::Zero();   ///< joint velocities [rad/s or m/s]
  JointVector qdd = JointVector::Zero();  ///< joint accelerations [rad/s² or m/s²]

  /// \brief True when every velocity and acceleration is finite.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool finite() const noexcept { return qd.allFinite() && qdd.allFinite(); }
};

}  // namespace forcesense
