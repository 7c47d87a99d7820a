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
/// Quasi-static: `internal()` holds the weights only, so the result also contains the inertial
/// and friction forces of a moving arm (the motion terms are not modelled here).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/core/health.hpp>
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
  out.health = sensor.check(sample);
  if (!state.valid()) {
    out.health.set(HealthFlag::invalid_state);
  }
  if (!bias.allFinite() || !detail::payload_valid(payload)) {
    out.health.set(HealthFlag::invalid_input);
  }
  if (!out.health.ok()) {
    return out;
  }
  const typename S::Measurement v = sample.value - bias - sensor.internal(state, payload);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      out.health.set(HealthFlag::not_finite, static_cast<int>(i));
      return out;
    }
  }
  out.value = v;
  return out;
}

}  // namespace forcesense
