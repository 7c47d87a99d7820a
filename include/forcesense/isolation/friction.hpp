/// \file
/// \brief `JointFriction<N>`: per-joint Coulomb and viscous friction with a smooth sign, the
/// friction model of the in-motion `isolate()` for joint torque sensors.
///
/// Model, joint i (component i-1), in the actuator (holding) convention of the joint torques:
///
///     tau_f,i = F_c,i tanh(q̇_i / v_s,i) + F_v,i q̇_i
///
/// `F_c` is the Coulomb level [N·m], `F_v` the viscous coefficient [N·m·s/rad] and `v_s` the
/// smoothing velocity [rad/s] > 0: the sign function `sign(q̇)` of Coulomb friction is replaced
/// by `tanh(q̇ / v_s)`, which is smooth and odd, reaches 76 % of the Coulomb level at `q̇ = v_s`
/// and 99.5 % at `3 v_s`, and is 0 at rest (a joint at rest carries no friction in this model:
/// stiction is not modelled). Pick `v_s` near the noise level of the velocity estimate, so that
/// noise around `q̇ = 0` does not flip the full Coulomb torque. The torque sensors read this term
/// when the friction acts between the sensor and the driven link (for a sensor on the motor side
/// of the gear, all of it); identify the coefficients with `identify_friction`
/// (isolation/friction_fit.hpp).
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include <forcesense/config.hpp>

namespace forcesense {

/// \brief Coulomb and viscous friction of `N` joints with a smooth sign (see the file comment).
///
/// A model is `valid()` when every coefficient is finite and every `v_smooth` is > 0; the
/// zero-initialised default is valid and predicts no friction.
/// \tparam N number of joints (`ChainT::dof`)
template <int N>
struct JointFriction {
  using JointVector = Eigen::Matrix<double, N, 1>;  ///< one value per joint

  JointVector coulomb = JointVector::Zero();  ///< Coulomb level F_c [N·m] (prismatic: [N])
  JointVector viscous = JointVector::Zero();  ///< viscous coefficient F_v [N·m·s/rad]
                                              ///< (prismatic: [N·s/m])
  /// Smoothing velocity v_s of the sign, > 0 [rad/s] (prismatic: [m/s]).
  JointVector v_smooth = JointVector::Constant(0.01);

  /// \brief True when every coefficient is finite and every `v_smooth` is > 0.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool valid() const noexcept {
    return coulomb.allFinite() && viscous.allFinite() && v_smooth.allFinite() &&
           (v_smooth.array() > 0.0).all();
  }

  /// \brief The friction torque of every joint at velocities `qd`:
  /// `F_c tanh(q̇ / v_s) + F_v q̇`.
  /// \param[in] qd joint velocities [rad/s]
  /// \return tau_f [N·m]; all NaN (fail-safe) when the model is not `valid()` or `qd` is not
  ///         finite
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] JointVector torque(const JointVector& qd) const noexcept {
    if (!valid() || !qd.allFinite()) {
      return JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    JointVector tau;
    for (Eigen::Index i = 0; i < N; ++i) {
      tau(i) = coulomb(i) * std::tanh(qd(i) / v_smooth(i)) + viscous(i) * qd(i);
    }
    return tau;
  }
};

}  // namespace forcesense
