/// \file
/// \brief The averaging filters: `BlockAverage<T, N>` (one output per N samples, the thesis'
/// 10-sample averaging) and `RunningAverage<T, N>` (the mean of the last N, one output per
/// sample), both within a few ulp of the exact mean.
///
/// The rules every filter follows are stated in signal/filters.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>

#include <forcesense/core/health.hpp>
#include <forcesense/detail/signal/compensated_sum.hpp>
#include <forcesense/detail/signal/filter_state.hpp>
#include <forcesense/detail/signal/sample_traits.hpp>
#include <forcesense/signal/filtered.hpp>

namespace forcesense {

/// \brief Mean of each block of N samples: one output per N inputs (the thesis' 10-sample
/// averaging, shared/data/thesis/rrc_collision_demo.md; averaging filter of section 5.2.4).
///
/// Accuracy: every `ok` block mean is within 4 ulp of the exact mean of its N samples, for every
/// finite input. Samples are summed with the compensated (double-double) sum of `RunningAverage`
/// and kept in the block; when that sum's own error bound says it may be off by more than half an
/// ulp (samples of very different magnitudes in one block), the block is re-summed exactly
/// (O(N), no allocation) before the mean is taken.
///
/// Failure behaviour: a block that received a NaN/Inf sample or a `push_fault()` completes with
/// status `fault` and the previous ok value; the bad sample is not summed. The next block starts
/// clean, so it is `ok` if all its samples are valid. A block whose exact sum exceeds the double
/// range is `fault` too.
///
/// Invariant: `filled_ < N` samples of the current block have been pushed; the first `valid_`
/// slots of `block_` hold the valid ones among them and `sum_` is their compensated sum;
/// `block_bad_` is true when at least one of them was bad; `out_` holds the output of the last
/// completed block (`warming_up` before the first).
/// \tparam T sample type (`FilterSample`)
/// \tparam N block length [samples], at least 1 and below 2^31
template <FilterSample T, std::size_t N>
class BlockAverage {
  static_assert(N >= 1 && N < (std::size_t{1} << 31),
                "BlockAverage needs a block of 1 to 2^31 - 1 samples");

 public:
  /// \brief Block length [samples].
  static constexpr std::size_t block_size = N;

  /// \brief Adds one sample.
  /// \param[in] x sample, any unit and frame (kept as is)
  /// \return the block mean when `x` completes a block (every N-th call), else `std::nullopt`
  /// \note Real-time: noexcept, no allocation.
  std::optional<Filtered<T>> push(const T& x) noexcept {
    if (detail::SampleTraits<T>::all_finite(x)) {
      block_[valid_++] = x;
      sum_.add(x);
    } else {
      block_bad_ = true;
    }
    return end_of_sample();
  }

  /// \brief Counts one sample that a guard rejected (stale, saturated): its block is `fault`.
  /// \return as `push`
  /// \note Real-time: noexcept, no allocation.
  std::optional<Filtered<T>> push_fault() noexcept {
    block_bad_ = true;
    return end_of_sample();
  }

  /// \brief The output of the last completed block (`warming_up` before the first).
  [[nodiscard]] const Filtered<T>& output() const noexcept { return out_.get(); }

  /// \brief Samples pushed into the current, incomplete block, in [0, N).
  [[nodiscard]] std::size_t filled() const noexcept { return filled_; }

  /// \brief Back to the state after construction.
  void reset() noexcept {
    restart_block();
    out_.reset();
  }

 private:
  std::optional<Filtered<T>> end_of_sample() noexcept {
    if (++filled_ < N) {
      return std::nullopt;
    }
    if (!block_bad_ && !sum_.trusted()) {
      sum_.assign_exact(std::span<const T>(block_.data(), valid_));
    }
    const T mean = detail::SampleTraits<T>::scale(sum_.value(), inv_n);
    const bool bad = block_bad_ || !detail::SampleTraits<T>::all_finite(mean);
    restart_block();
    return bad ? out_.fault() : out_.publish(mean);
  }

  void restart_block() noexcept {
    sum_.clear();
    filled_ = 0;
    valid_ = 0;
    block_bad_ = false;
  }

  static constexpr double inv_n = 1.0 / static_cast<double>(N);
  std::array<T, N> block_{};
  detail::CompensatedSum<T> sum_{};
  std::size_t filled_ = 0;
  std::size_t valid_ = 0;
  bool block_bad_ = false;
  detail::OutputLatch<T> out_{};
};

/// \brief Mean of the last N samples, one output per input, in O(1) per sample (the thesis'
/// running sum; averaging filter of section 5.2.4).
///
/// Accuracy: every `ok` output is within 4 ulp of the exact mean of the N samples in the window,
/// for every finite input (samples of any magnitudes and signs, cancelling or not), for ever.
///
/// How: the running sum adds the new sample and removes the oldest with Knuth's TwoSum and folds
/// the rounding errors back into a double-double pair (hi + lo) after every operation (branch-free,
/// so it is element-wise plain vector arithmetic). Each operation rounds once, and the pair keeps
/// a bound on what those roundings may have lost (detail::CompensatedSum). For samples of similar
/// magnitude that bound stays near `eps^2 * |sum|` per operation, far below an ulp of the mean,
/// and the cost per sample is constant. When samples of very different magnitudes pass through
/// the window (1e40 then 1e20, then unit-size data), a double-double cannot hold their residue and
/// the bound exceeds half an ulp of the sum; the output step then re-sums the N stored samples
/// exactly (detail::ExactSum, a fixed-size superaccumulator: O(N) per component, no allocation)
/// and continues from that exact sum. Normal data never takes that path; an input built to make
/// every sample take it costs O(N) per sample, still bounded and allocation-free.
///
/// Failure behaviour: a NaN/Inf sample or `push_fault()` empties the window and makes the output
/// `fault` (value NaN) until N valid samples have been pushed since the bad one; the bad sample
/// never enters the sum. A window whose exact sum exceeds the double range (for example ten
/// samples of 1e308, although their mean is representable) is treated the same way; a partial sum
/// that overflows while the window's own sum is in range is recovered by the exact re-sum.
///
/// Invariant: `window_` holds the valid samples pushed since the last bad sample or reset (at
/// most the last N); `sum_` is their compensated sum; the output is `ok` exactly when the window
/// is full, and then it is `sum_ / N` with `sum_` trusted (re-summed first when it was not).
/// \tparam T sample type (`FilterSample`)
/// \tparam N window length [samples], at least 1 and below 2^31
template <FilterSample T, std::size_t N>
class RunningAverage {
  static_assert(N >= 1 && N < (std::size_t{1} << 31),
                "RunningAverage needs a window of 1 to 2^31 - 1 samples");

 public:
  /// \brief Window length [samples].
  static constexpr std::size_t window_size = N;

  /// \brief Adds one sample and returns the mean of the last N.
  /// \param[in] x sample, any unit and frame (kept as is)
  /// \return the mean (`ok`), or NaN with `warming_up` (fewer than N samples since
  /// construction or reset) or `fault` (fewer than N valid samples since a bad one)
  /// \note Real-time: noexcept, no allocation; O(1), or O(N) on the samples that re-sum the
  /// window (see the class comment).
  Filtered<T> push(const T& x) noexcept {
    if (!detail::SampleTraits<T>::all_finite(x)) {
      return push_fault();
    }
    if (window_.full()) {
      sum_.remove(window_.oldest());
    }
    window_.push(x);
    sum_.add(x);
    if (!window_.full()) {
      return out_.pending();
    }
    if (!sum_.trusted()) {
      sum_.assign_exact(window_.slots());
    }
    const T mean = detail::SampleTraits<T>::scale(sum_.value(), inv_n);
    if (!detail::SampleTraits<T>::all_finite(mean)) {
      return push_fault();
    }
    return out_.publish(mean);
  }

  /// \brief Counts one sample that a guard rejected (stale, saturated), as a NaN sample would be.
  /// \return NaN with status `fault`
  /// \note Real-time: noexcept, no allocation.
  Filtered<T> push_fault() noexcept {
    window_.clear();
    sum_.clear();
    return out_.fault();
  }

  /// \brief The output of the last push.
  [[nodiscard]] const Filtered<T>& output() const noexcept { return out_.get(); }

  /// \brief Back to the state after construction.
  void reset() noexcept {
    window_.clear();
    sum_.clear();
    out_.reset();
  }

 private:
  static constexpr double inv_n = 1.0 / static_cast<double>(N);
  detail::ValidWindow<T, N> window_{};
  detail::CompensatedSum<T> sum_{};
  detail::OutputLatch<T> out_{};
};

}  // namespace forcesense
