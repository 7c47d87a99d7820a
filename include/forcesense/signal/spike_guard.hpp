/// \file
/// \brief `SpikeGuard<T, N>`: the component-wise median of the last N samples.
///
/// The rules every filter follows are stated in signal/filters.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>

#include <forcesense/core/health.hpp>
#include <forcesense/detail/signal/filter_state.hpp>
#include <forcesense/detail/signal/sample_traits.hpp>
#include <forcesense/signal/filtered.hpp>

namespace forcesense {

/// \brief Median-of-N spike guard: the component-wise median of the last N samples.
///
/// A spike shorter than (N + 1) / 2 samples never reaches the output; a step passes with a delay
/// of (N - 1) / 2 samples. Each component (for a `Wrench`: force x, y, z, torque x, y, z) is the
/// median of that component over the window, so for vectors the output need not equal any one
/// sample. Fixed size, no allocation: the median is found on a `std::array` copy of one
/// component at a time (a branch-free sorting network up to N = 15, `std::nth_element` beyond).
///
/// Failure behaviour: a NaN/Inf sample or `push_fault()` empties the window and makes the output
/// `fault` (value NaN) until N valid samples have been pushed since the bad one.
///
/// Invariant: `window_` holds the valid samples pushed since the last bad sample or reset (at
/// most the last N); the output is `ok` exactly when it is full, and is then their median.
/// \tparam T sample type (`FilterSample`)
/// \tparam N window length [samples], odd, at least 1
template <FilterSample T, std::size_t N>
class SpikeGuard {
  static_assert(N % 2 == 1, "SpikeGuard needs an odd window so the median is one sample");

 public:
  /// \brief Window length [samples].
  static constexpr std::size_t window_size = N;

  /// \brief Adds one sample and returns the median of the last N.
  /// \param[in] x sample, any unit and frame (kept as is)
  /// \return the median (`ok`), or NaN with `warming_up` / `fault`
  /// \note Real-time: noexcept, no allocation; O(N) per component.
  Filtered<T> push(const T& x) noexcept {
    if (!detail::SampleTraits<T>::all_finite(x)) {
      return push_fault();
    }
    window_.push(x);
    return window_.full() ? out_.publish(median()) : out_.pending();
  }

  /// \brief Counts one sample that a guard rejected (stale, saturated), as a NaN sample would be.
  /// \return NaN with status `fault`
  /// \note Real-time: noexcept, no allocation.
  Filtered<T> push_fault() noexcept {
    window_.clear();
    return out_.fault();
  }

  /// \brief The output of the last push.
  [[nodiscard]] const Filtered<T>& output() const noexcept { return out_.get(); }

  /// \brief Back to the state after construction.
  void reset() noexcept {
    window_.clear();
    out_.reset();
  }

 private:
  [[nodiscard]] T median() const noexcept {
    using Tr = detail::SampleTraits<T>;
    T m = Tr::zero();
    std::array<double, N> column{};
    for (std::size_t k = 0; k < Tr::dim; ++k) {
      for (std::size_t j = 0; j < N; ++j) {
        column[j] = Tr::get(window_.slots()[j], k);
      }
      Tr::set(m, k, middle_of(column));
    }
    return m;
  }

  // The middle element of `v` once sorted. Small windows: odd-even transposition sort, N passes
  // of branch-free compare-exchanges (min/max), which random data cannot make mispredict;
  // larger ones: std::nth_element.
  static double middle_of(std::array<double, N>& v) noexcept {
    if constexpr (N <= 15) {
      for (std::size_t pass = 0; pass < N; ++pass) {
        for (std::size_t i = pass % 2; i + 1 < N; i += 2) {
          const double lo = std::min(v[i], v[i + 1]);
          v[i + 1] = std::max(v[i], v[i + 1]);
          v[i] = lo;
        }
      }
      return v[N / 2];
    } else {
      const auto mid = v.begin() + static_cast<std::ptrdiff_t>(N / 2);
      std::nth_element(v.begin(), mid, v.end());
      return *mid;
    }
  }

  detail::ValidWindow<T, N> window_{};
  detail::OutputLatch<T> out_{};
};

}  // namespace forcesense
