/// \file
/// \brief `SampleStatus` and `Filtered<T>`: what every filter and guard of `signal/` returns
/// per sample, so that a NaN, Inf or stale sample reaches the reactions as a flag, never as a
/// number.
///
/// The rule, the same for every filter: `value` is the filter's output when `status` is `ok`;
/// otherwise `value` is the last output that was `ok` (zero before the first), so it is always
/// finite, and `status` says why it is not fresh. Reactions treat anything but `ok` as "do not
/// act on this value"; `fault` maps to the `sensor_fault` verdict (DESIGN.md §5).
#pragma once

#include <cstdint>
#include <string_view>

#include <forcesense/detail/signal/sample_traits.hpp>

namespace forcesense {

/// \brief Health of one filter output.
enum class SampleStatus : std::uint8_t {
  ok,          ///< the output is computed from valid samples only and the window is full
  warming_up,  ///< fewer valid samples than the filter needs since construction or `reset()`
  fault,       ///< a NaN, Inf or stale sample is still inside the window (or block, or the
               ///< low-pass has not settled since one): a sensor fault
};

/// \brief Short name of a status, for messages and logs.
/// \note Real-time: noexcept, no allocation.
constexpr std::string_view to_string(SampleStatus status) noexcept {
  switch (status) {
    case SampleStatus::ok:
      return "ok";
    case SampleStatus::warming_up:
      return "warming_up";
    case SampleStatus::fault:
      return "fault";
  }
  return "unknown";
}

/// \brief A filter output and its health.
///
/// Invariant: `value` is finite. When `status != SampleStatus::ok` it is the last `ok` value of
/// the same filter, or zero if there was none.
/// \tparam T sample type: `double`, a fixed-size `Eigen::Matrix<double, R, C>`, or `Wrench`
template <detail::FilterSample T>
struct Filtered {
  T value = detail::SampleTraits<T>::zero();       ///< in the unit and frame of the input samples
  SampleStatus status = SampleStatus::warming_up;  ///< whether `value` may be acted on

  /// \brief True when `value` is fresh and computed from valid samples only.
  [[nodiscard]] bool ok() const noexcept { return status == SampleStatus::ok; }
};

}  // namespace forcesense
