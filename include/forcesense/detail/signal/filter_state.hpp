/// \file
/// \brief State shared by the filters of signal/filters.hpp: the output latch that implements the
/// `Filtered<T>` rule (hold the last ok value, flag the rest) and the window of valid samples.
#pragma once

#include <array>
#include <cstddef>

#include <forcesense/detail/signal/sample_traits.hpp>
#include <forcesense/signal/sample_status.hpp>

namespace forcesense::detail {

/// Latches a filter's output.
///
/// Invariant: `out_.value` is the last value passed to `publish` (zero before the first), so it
/// is finite; `faulted_` is true from a `fault()` until the next `publish`, and then `pending()`
/// reports `fault` rather than `warming_up`.
template <FilterSample T>
class OutputLatch {
 public:
  /// Back to the state after construction: zero, warming up, no fault seen.
  void reset() noexcept {
    out_ = Filtered<T>{};
    faulted_ = false;
  }

  /// A bad sample: keeps the value, flags a fault until the next `publish`.
  Filtered<T> fault() noexcept {
    faulted_ = true;
    out_.status = SampleStatus::fault;
    return out_;
  }

  /// Not enough valid samples yet: `fault` if a fault came since the last `publish`, else
  /// `warming_up`. Keeps the value.
  Filtered<T> pending() noexcept {
    out_.status = faulted_ ? SampleStatus::fault : SampleStatus::warming_up;
    return out_;
  }

  /// A fresh output. Precondition: `value` is finite (the callers check it).
  Filtered<T> publish(const T& value) noexcept {
    out_.value = value;
    out_.status = SampleStatus::ok;
    faulted_ = false;
    return out_;
  }

  /// The latched output.
  [[nodiscard]] const Filtered<T>& get() const noexcept { return out_; }

 private:
  Filtered<T> out_{};
  bool faulted_ = false;
};

/// The most recent valid samples since the last `clear()`, at most N, in a ring.
///
/// Invariant: `count_ <= N`; `head_ < N` is the slot the next sample goes to; the `count_` slots
/// before `head_` (cyclically) hold the samples pushed since `clear()`, newest last. When
/// `full()`, every slot is one of them and `oldest()` is the one the next push overwrites.
template <FilterSample T, std::size_t N>
class ValidWindow {
  static_assert(N >= 1, "a window holds at least one sample");

 public:
  ValidWindow() noexcept { slots_.fill(SampleTraits<T>::zero()); }

  /// Empties the window (the slots keep stale data that is never read).
  void clear() noexcept {
    head_ = 0;
    count_ = 0;
  }

  /// Stores `x`, overwriting `oldest()` when full.
  void push(const T& x) noexcept {
    slots_[head_] = x;
    head_ = head_ + 1 == N ? 0 : head_ + 1;
    if (count_ < N) {
      ++count_;
    }
  }

  /// True when N samples have been pushed since `clear()`.
  [[nodiscard]] bool full() const noexcept { return count_ == N; }

  /// The sample the next push overwrites. Precondition: `full()`.
  [[nodiscard]] const T& oldest() const noexcept { return slots_[head_]; }

  /// All slots, in ring order. Meaningful only when `full()`.
  [[nodiscard]] const std::array<T, N>& slots() const noexcept { return slots_; }

 private:
  std::array<T, N> slots_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

}  // namespace forcesense::detail
