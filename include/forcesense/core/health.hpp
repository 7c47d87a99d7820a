/// \file
/// \brief The one health vocabulary of every per-cycle call: `Health` (ok, warming up, fault)
/// and `HealthFlags`, the bits that say why.
///
/// The per-cycle failure rule (DESIGN.md §5), the same for every layer: a per-cycle call that
/// cannot give a trustworthy answer fills its outputs with NaN and returns a `[[nodiscard]]`
/// failure (a `false`, a `Health` other than `ok`, or a verdict of `sensor_fault`), so that an
/// ignored failure poisons what follows instead of reading as "no load". Samples, filter outputs,
/// guards and verdicts all report their health with these two types; the detail under them (the
/// ATI status word, the stale reasons) maps onto the bits.
#pragma once

#include <cstdint>
#include <string_view>

#include <forcesense/config.hpp>

namespace forcesense {

/// \brief Health of one per-cycle output.
enum class Health : std::uint8_t {
  ok,          ///< computed from valid inputs only: may be acted on
  warming_up,  ///< not enough valid inputs yet (a filter's window is not full): do not act
  fault,       ///< a bad input (NaN, Inf, saturated, stale, device error) is involved: stop
};

/// \brief Short name of a health value, for messages and logs.
/// \note Real-time: noexcept, no allocation.
constexpr std::string_view to_string(Health health) noexcept {
  switch (health) {
    case Health::ok:
      return "ok";
    case Health::warming_up:
      return "warming_up";
    case Health::fault:
      return "fault";
  }
  return "unknown";
}

/// \brief One reason bit of a `HealthFlags`.
enum class HealthFlag : std::uint32_t {
  saturated = 1U << 0U,        ///< a component reached its range (or the device said so)
  not_finite = 1U << 1U,       ///< a component or the time stamp is NaN or Inf
  device_fault = 1U << 2U,     ///< the device or transport reported an error
  stale = 1U << 3U,            ///< out of order, after lost samples, or late (`StaleGuard`)
  monitor_latched = 1U << 4U,  ///< a device-side monitor condition is latched (informational)
  invalid_state = 1U << 5U,    ///< the kinematics the call reads are not valid (`ChainState`)
  invalid_input = 1U << 6U,    ///< an argument other than the sample is NaN, Inf or out of domain
  warming_up = 1U << 7U,       ///< not enough valid inputs yet (not a fault)
};

/// \brief Health with its reasons: flag bits plus the first component found bad.
///
/// Invariant: `health()` is `fault` whenever any bit other than `monitor_latched` and
/// `warming_up` is set, including bits this version does not know (an unknown bit from a
/// transport is a fault, never dropped); `warming_up` when only that bit (and informational
/// ones) is set; `ok` otherwise.
struct HealthFlags {
  /// \brief Bits that do not make an output unusable.
  static constexpr std::uint32_t informational =
      static_cast<std::uint32_t>(HealthFlag::monitor_latched);
  /// \brief The warming-up bit.
  static constexpr std::uint32_t warming = static_cast<std::uint32_t>(HealthFlag::warming_up);

  std::uint32_t bits = 0;  ///< OR of `HealthFlag` values
  int component = -1;      ///< index of the first component found bad; -1 if none

  /// \brief The health these bits mean (see the invariant).
  [[nodiscard]] constexpr Health health() const noexcept {
    if ((bits & ~(informational | warming)) != 0U) {
      return Health::fault;
    }
    return (bits & warming) != 0U ? Health::warming_up : Health::ok;
  }

  /// \brief True when the output may be acted on: `health() == Health::ok`.
  [[nodiscard]] constexpr bool ok() const noexcept { return health() == Health::ok; }

  /// \brief True when flag `f` is set.
  [[nodiscard]] constexpr bool has(HealthFlag f) const noexcept {
    return (bits & static_cast<std::uint32_t>(f)) != 0U;
  }

  /// \brief Sets flag `f`; records `index` as the bad component if none was recorded yet.
  /// \param[in] f     the flag
  /// \param[in] index component index (0-based), or -1 when the flag is not about one component
  constexpr void set(HealthFlag f, int index = -1) noexcept {
    bits |= static_cast<std::uint32_t>(f);
    if (component < 0 && index >= 0) {
      component = index;
    }
  }

  /// \brief Adds the bits of `other` (an upstream result); keeps the first bad component.
  constexpr void merge(const HealthFlags& other) noexcept {
    bits |= other.bits;
    if (component < 0) {
      component = other.component;
    }
  }
};

/// \brief Short name of one flag, for messages and logs.
/// \note Real-time: noexcept, no allocation.
constexpr std::string_view to_string(HealthFlag flag) noexcept {
  switch (flag) {
    case HealthFlag::saturated:
      return "saturated";
    case HealthFlag::not_finite:
      return "not_finite";
    case HealthFlag::device_fault:
      return "device_fault";
    case HealthFlag::stale:
      return "stale";
    case HealthFlag::monitor_latched:
      return "monitor_latched";
    case HealthFlag::invalid_state:
      return "invalid_state";
    case HealthFlag::invalid_input:
      return "invalid_input";
    case HealthFlag::warming_up:
      return "warming_up";
  }
  return "unknown";
}

}  // namespace forcesense
