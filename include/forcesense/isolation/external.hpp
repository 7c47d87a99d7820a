/// \file
/// \brief `isolate()`: the external part of one reading, `measured - bias - internal(state,
/// payload)`, for every `ForceSensor` policy, with its health.
///
/// The thesis' isolation step (sections 5.2.5 and 5.5.1.1; eq. 4-29 for the joint torques, the
/// tool weight in the sensor frame for the wrist sensor): what the sensor reads at rest is the
/// weight of everything it carries plus the contacts, so the contacts' part is the reading minus
/// the bias minus the weights. One function serves the wrist sensor, the joint torque sensors and
/// the skin, because each policy says what its internal sources produce (`internal()`).
///
/// \code
///   const auto ext = forcesense::isolate(wrist, state, sample, payload, bias);
///   if (!ext.ok()) { stop(); }           // a bad sample or bad kinematics: never "no load"
///   use(ext.value);                      // [N, N·m] in the sensor frame
/// \endcode
///
/// Two forms. The quasi-static `isolate(sensor, state, sample, payload, bias)` subtracts the
/// weights only (`internal(state, payload)`), so for a moving arm its result also holds the
/// inertial and friction forces. The in-motion `isolate(sensor, state, motion, sample, payload,
/// bias)` takes the cycle's q̇ and q̈ (`Motion<N>`) and subtracts `internal(state, motion,
/// payload)`, the weights plus the inertial forces of everything the sensor carries (joint
/// torques: the rigid-body inverse dynamics with the payload as a rigid body; wrist: the
/// downstream bodies' inertial wrench at the sensor); it compiles for policies that model
/// motion (`ModelsMotion`: the wrist and the joint torque sensors, not the skin, on which no
/// internal force presses). For joint torque sensors a `JointFriction` model may be subtracted
/// too. The accuracy of the in-motion result is that of q̇, q̈ and of the mass model: an error
/// δq̈ leaves about `M(q) δq̈` in the joint torques.
///
/// \code
///   const forcesense::Motion<7> motion{qd, qdd};                      // [rad/s], [rad/s²]
///   const auto ext = forcesense::isolate(joints, state, motion, sample, payload, bias, friction);
/// \endcode
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/motion.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief A per-cycle isolation result: the external part of a reading and its health.
///
/// Invariant: when `health.ok()` is false, every component of `value` is NaN (the per-cycle
/// failure rule: an ignored failure poisons what follows instead of reading as "no load").
/// \tparam M the sensor policy's `Measurement` type
template <class M>
struct [[nodiscard]] Isolated {
  M value = M::Constant(std::numeric_limits<double>::quiet_NaN());  ///< external part, the policy's
                                                                    ///< units and frame
  HealthFlags health{};                                             ///< why it is not ok, if not

  /// \brief True when `value` may be acted on.
  [[nodiscard]] bool ok() const noexcept { return health.ok(); }
};

namespace detail {

/// True when `payload` is finite and its mass >= 0.
inline bool payload_valid(const Payload& payload) noexcept {
  return std::isfinite(payload.mass) && payload.mass >= 0.0 && payload.cog_tool.allFinite();
}

/// The checks every `isolate()` makes before it predicts anything: the sample's flags, the
/// state, the bias and the payload.
template <class S, class State>
HealthFlags isolation_checks(const S& sensor,
                             const State& state,
                             const typename S::Sample& sample,
                             const Payload& payload,
                             const typename S::Measurement& bias) noexcept {
  HealthFlags health = sensor.check(sample);
  if (!state.valid()) {
    health.set(HealthFlag::invalid_state);
  }
  if (!bias.allFinite() || !payload_valid(payload)) {
    health.set(HealthFlag::invalid_input);
  }
  return health;
}

/// Stores `v` in `out` when it is finite; otherwise flags the first bad component.
template <class M>
void isolation_result(Isolated<M>& out, const M& v) noexcept {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      out.health.set(HealthFlag::not_finite, static_cast<int>(i));
      return;
    }
  }
  out.value = v;
}

}  // namespace detail

/// \brief The external part of one reading: `sample.value - bias - sensor.internal(state,
/// payload)`, for any `ForceSensor` policy.
///
/// Faults (the result is all NaN and `health` is not ok), in the order they are checked:
///   - the sample fails `sensor.check()` (NaN/Inf value or time stamp, saturation, device fault,
///     stale, as set by the transport or found by the check): the sample's flags;
///   - `state.valid()` is false (the cycle's joint vector was not finite): `invalid_state`;
///   - the bias or the payload is not finite, or the payload mass is negative: `invalid_input`;
///   - the result is not finite: `not_finite`, with the first bad component.
/// A latched device monitor (`monitor_latched`) is informational and keeps the result.
/// \param[in] sensor  the sensor policy
/// \param[in] state   chain state of this cycle (updated from the joint vector of the sample)
/// \param[in] sample  the reading, in the policy's units and frame
/// \param[in] payload mass [kg] held at the tool frame, CoG in the tool frame [m]
/// \param[in] bias    the reading's offset (from a tare, `Bias::at()`), policy units
/// \return the external part and its health
/// \note Real-time: noexcept, no allocation. Thesis 5.2.5 and 5.5.1.1, eq. 4-29.
template <class S, class State>
  requires ForceSensor<S, State>

[[nodiscard]] Isolated<typename S::Measurement> isolate(
    const S& sensor,
    const State& state,
    const typename S::Sample& sample,
    const Payload& payload,
    const typename S::Measurement& bias) noexcept {
  Isolated<typename S::Measurement> out;
  out.health = detail::isolation_checks(sensor, state, sample, payload, bias);
  if (!out.health.ok()) {
    return out;
  }
  detail::isolation_result<typename S::Measurement>(
      out, sample.value - bias - sensor.internal(state, payload));
  return out;
}

/// \brief The external part of one reading taken while the chain moves: `sample.value - bias -
/// sensor.internal(state, motion, payload)`, for any policy that models motion.
///
/// Faults as the quasi-static `isolate()`, and `invalid_input` also when the motion is not
/// finite or the payload's inertia is not finite. With `motion` at rest it equals the
/// quasi-static result.
/// \param[in] sensor  the sensor policy (`ModelsMotion`)
/// \param[in] state   chain state of this cycle (updated from the joint vector of the sample)
/// \param[in] motion  q̇ [rad/s] and q̈ [rad/s²] of this cycle
/// \param[in] sample  the reading, in the policy's units and frame
/// \param[in] payload rigid body held at the tool frame: mass [kg], CoG [m] and inertia about
///                    the CoG [kg·m²] in the tool frame
/// \param[in] bias    the reading's offset (from a tare, `Bias::at()`), policy units
/// \return the external part and its health
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires ModelsMotion<S, State>

[[nodiscard]] Isolated<typename S::Measurement> isolate(
    const S& sensor,
    const State& state,
    const Motion<State::dof>& motion,
    const typename S::Sample& sample,
    const Payload& payload,
    const typename S::Measurement& bias) noexcept {
  Isolated<typename S::Measurement> out;
  out.health = detail::isolation_checks(sensor, state, sample, payload, bias);
  if (!motion.finite() || !payload.inertia_cog.allFinite()) {
    out.health.set(HealthFlag::invalid_input);
  }
  if (!out.health.ok()) {
    return out;
  }
  detail::isolation_result<typename S::Measurement>(
      out, sample.value - bias - sensor.internal(state, motion, payload));
  return out;
}

/// \brief The in-motion `isolate()` for joint torque sensors, with joint friction also removed:
/// `sample.value - bias - sensor.internal(state, motion, payload) - friction.torque(motion.qd)`.
///
/// Faults as the in-motion `isolate()`, and `invalid_input` also when the friction model is not
/// `valid()`.
/// \param[in] sensor   the joint torque sensor policy (`JointTorqueArray` and `ModelsMotion`)
/// \param[in] state    chain state of this cycle
/// \param[in] motion   q̇ [rad/s] and q̈ [rad/s²] of this cycle
/// \param[in] sample   the joint torques read [N·m]
/// \param[in] payload  rigid body held at the tool frame (mass, CoG, inertia)
/// \param[in] bias     the readings' offsets [N·m]
/// \param[in] friction Coulomb and viscous friction seen by the sensors (isolation/friction.hpp)
/// \return the external part and its health
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires ModelsMotion<S, State> && JointTorqueArray<S, State>

[[nodiscard]] Isolated<typename S::Measurement> isolate(
    const S& sensor,
    const State& state,
    const Motion<State::dof>& motion,
    const typename S::Sample& sample,
    const Payload& payload,
    const typename S::Measurement& bias,
    const JointFriction<State::dof>& friction) noexcept {
  Isolated<typename S::Measurement> out;
  out.health = detail::isolation_checks(sensor, state, sample, payload, bias);
  if (!motion.finite() || !payload.inertia_cog.allFinite() || !friction.valid()) {
    out.health.set(HealthFlag::invalid_input);
  }
  if (!out.health.ok()) {
    return out;
  }
  detail::isolation_result<typename S::Measurement>(
      out,
      sample.value - bias - sensor.internal(state, motion, payload) - friction.torque(motion.qd));
  return out;
}

}  // namespace forcesense
