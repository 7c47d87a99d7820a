/// \file
/// \brief The verdict vocabulary of the safety layer: `Verdict` {ok, contact, collision,
/// sensor_fault} and `Decision<N>`, the per-cycle result every monitor and detector returns.
///
/// Every reaction treats `sensor_fault` as stop (DESIGN.md §5): a NaN, Inf, saturated, stale or
/// missing input, invalid kinematics or an input the call cannot trust never reads as `ok`.
/// `collision` is also the verdict of a threshold monitor's upper limit ("limit exceeded").
#pragma once

#include <bitset>
#include <cstdint>
#include <limits>
#include <string_view>

#include <forcesense/config.hpp>
#include <forcesense/core/health.hpp>

namespace forcesense {

/// \brief What one safety check says about a cycle.
enum class Verdict : std::uint8_t {
  ok,            ///< nothing beyond the limits: carry on
  contact,       ///< a contact (or a load the model does not know) is seen: reported, not a stop
  collision,     ///< a collision, or a force beyond the upper limit: stop (latched)
  sensor_fault,  ///< the input cannot be trusted (NaN, Inf, saturated, stale, missing): stop
};

/// \brief Short name of a verdict, for messages and logs.
/// \note Real-time: noexcept, no allocation.
constexpr std::string_view to_string(Verdict verdict) noexcept {
  switch (verdict) {
    case Verdict::ok:
      return "ok";
    case Verdict::contact:
      return "contact";
    case Verdict::collision:
      return "collision";
    case Verdict::sensor_fault:
      return "sensor_fault";
  }
  return "unknown";
}

/// \brief True for the verdicts every reaction treats as stop: `collision` and `sensor_fault`.
/// \note Real-time: noexcept, no allocation.
constexpr bool must_stop(Verdict verdict) noexcept {
  return verdict == Verdict::collision || verdict == Verdict::sensor_fault;
}

/// \brief One per-cycle safety result: the verdict, the input's health, which components fired,
/// the worst component's ratio to its threshold and the time the data refers to.
///
/// Invariant: a default-constructed decision is `sensor_fault` with NaN figures (fail-safe: a
/// decision that was never filled in never reads as ok). When `verdict` is `sensor_fault`,
/// `ratio` is NaN.
/// \tparam N number of components that can fire (the measurement size, plus any norms)
template <int N>
struct [[nodiscard]] Decision {
  static_assert(N > 0, "a decision has at least one component");
  Verdict verdict = Verdict::sensor_fault;           ///< the verdict
  HealthFlags health{};                              ///< the input's health (why a sensor_fault)
  std::bitset<static_cast<std::size_t>(N)> fired{};  ///< bit i: component i passed its threshold
  int worst = -1;  ///< component with the largest ratio; -1 when none was computed
  double ratio = std::numeric_limits<double>::quiet_NaN();   ///< |value| / threshold of `worst`
  double stamp = std::numeric_limits<double>::quiet_NaN();   ///< time the data refers to [s]
                                                             ///< (the mean time of an average)
  double latest = std::numeric_limits<double>::quiet_NaN();  ///< stamp of the newest sample that
                                                             ///< went into the verdict [s]
  bool fresh = false;  ///< true when this call produced the verdict from new data (an averaging
                       ///< detector repeats the last data point's verdict in between)
  bool payload_mismatch = false;  ///< a steady residual shaped like an unknown tool mass is seen
  double payload_error = std::numeric_limits<double>::quiet_NaN();  ///< that mass, measured
                                                                    ///< minus modelled, at the
                                                                    ///< modelled CoG [kg]

  /// \brief True when the verdict is `ok`.
  [[nodiscard]] constexpr bool ok() const noexcept { return verdict == Verdict::ok; }

  /// \brief True when the verdict means stop (`collision` or `sensor_fault`).
  [[nodiscard]] constexpr bool stop() const noexcept { return must_stop(verdict); }
};

}  // namespace forcesense
