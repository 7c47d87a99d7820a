/// \file
/// \brief State shared by the filters of signal/filters.hpp: the window of valid samples.
#pragma once

#include <array>
#include <cstddef>

#include <forcesense/detail/signal/sample_traits.hpp>

namespace forcesense::detail {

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
