/// \file
/// \brief `Filtered<T>`: what every filter of `signal/` returns per sample, so that a NaN, Inf or
/// stale sample reaches the reactions as a health flag and a NaN value, never as a plausible
/// number.
///
/// The rule, the same for every filter and every per-cycle call of forcesense (core/health.hpp):
/// `value` is the filter's output when `status` is `Health::ok`; otherwise `value` is all NaN, so
/// an output whose status was not checked poisons what is computed from it, and `status` says
/// why it is not fresh. Reactions treat anything but `ok` as "do not act on this value"; `fault`
/// maps to the `sensor_fault` verdict (DESIGN.md §5).
#pragma once

#include <forcesense/core/health.hpp>
#include <forcesense/detail/signal/sample_traits.hpp>

namespace forcesense {

/// \brief A filter output and its health.
///
/// Invariant: `status == Health::ok` exactly when `value` is a fresh output computed from valid
/// samples only, and then `value` is finite; otherwise every component of `value` is NaN.
/// \tparam T sample type: `double`, a fixed-size `Eigen::Matrix<double, R, C>`, or `Wrench`
template <detail::FilterSample T>
struct Filtered {
  T value = detail::nan_sample<T>();   ///< in the unit and frame of the input samples
  Health status = Health::warming_up;  ///< whether `value` may be acted on

  /// \brief True when `value` is fresh and computed from valid samples only.
  [[nodiscard]] bool ok() const noexcept { return status == Health::ok; }
};

}  // namespace forcesense
