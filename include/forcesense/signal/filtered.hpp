/// \file
/// \brief `Filtered<T>`: what every filter of `signal/` returns per sample, so that a NaN, Inf or
/// stale sample reaches the reactions as a health flag and a NaN value, never as a plausible
/// number; `FilterSample`, the sample types the filters accept.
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

/// \brief A sample type the filters accept: `double`, a fixed-size `Eigen::Matrix<double, R, C>`
/// or `Wrench`. Dynamic-size Eigen types are rejected (they would allocate per sample).
template <class T>
concept FilterSample = detail::FilterSample<T>;

namespace detail {

/// Latches a filter's output and implements the `Filtered<T>` rule.
///
/// Invariant: `out_.value` is the last value passed to `publish` while `out_.status` is `ok`,
/// and all NaN otherwise; `faulted_` is true from a `fault()` until the next `publish`, and then
/// `pending()` reports `fault` rather than `warming_up`.
template <FilterSample T>
class OutputLatch {
 public:
  /// Back to the state after construction: NaN, warming up, no fault seen.
  void reset() noexcept {
    out_ = Filtered<T>{};
    faulted_ = false;
  }

  /// A bad sample: NaN, flagged `fault` until the next `publish`.
  Filtered<T> fault() noexcept {
    faulted_ = true;
    out_ = {nan_sample<T>(), Health::fault};
    return out_;
  }

  /// Not enough valid samples yet: NaN, `fault` if a fault came since the last `publish`, else
  /// `warming_up`.
  Filtered<T> pending() noexcept {
    out_ = {nan_sample<T>(), faulted_ ? Health::fault : Health::warming_up};
    return out_;
  }

  /// A fresh output. Precondition: `value` is finite (the callers check it).
  Filtered<T> publish(const T& value) noexcept {
    out_ = {value, Health::ok};
    faulted_ = false;
    return out_;
  }

  /// The latched output.
  [[nodiscard]] const Filtered<T>& get() const noexcept { return out_; }

 private:
  Filtered<T> out_{};
  bool faulted_ = false;
};

}  // namespace detail

}  // namespace forcesense
