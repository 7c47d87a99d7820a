/// \file
/// \brief A running sum kept as an unevaluated pair `hi + lo` (double-double) with a running bound
/// on what the pair has lost, and an exact sum of doubles (a fixed-size superaccumulator) to
/// recompute the pair when that bound grows too large. Element-wise on every sample type.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include <forcesense/detail/signal/sample_traits.hpp>

namespace forcesense::detail {

/// \brief Knuth's TwoSum: `sum = fl(a + b)` and the exact rounding error, `a + b == sum + error`.
/// Needs only + and -, no comparison, so it works element-wise on vectors; exact under IEEE
/// round-to-nearest without reassociation (hence the -ffast-math refusal in sample_traits.hpp).
/// Source: Knuth, TAOCP vol. 2, 4.2.2, Theorem B.
template <FilterSample T>
struct TwoSum {
  T sum;    ///< fl(a + b)
  T error;  ///< a + b - sum, exactly
};

/// \copydoc TwoSum
template <FilterSample T>
TwoSum<T> two_sum(const T& a, const T& b) noexcept {
  using Tr = SampleTraits<T>;
  const T s = Tr::add(a, b);
  const T b_virtual = Tr::sub(s, a);
  const T a_virtual = Tr::sub(s, b_virtual);
  return {s, Tr::add(Tr::sub(a, a_virtual), Tr::sub(b, b_virtual))};
}

/// \brief The exact sum of up to 2^31 finite doubles, in fixed memory (no allocation).
///
/// Every finite double is an integer multiple of 2^-1074 below 2^1024, so the sum is a signed
/// integer of at most 2098 + 31 bits in units of 2^-1074. It is held in `limbs` 32-bit digits,
/// each stored in an int64 so that additions need no carry propagation until the end (each add
/// changes a digit by less than 2^32, so 2^31 adds cannot overflow it).
class ExactSum {
 public:
  /// Digits of 32 bits: 2^(32 * 68) covers 2^(1074 + 1024 + 31) with room to spare.
  static constexpr std::size_t limbs = 68;

  /// Adds `x` exactly. Precondition: `x` is finite.
  void add(double x) noexcept {
    const auto bits = std::bit_cast<std::uint64_t>(x);
    const std::uint64_t biased = (bits >> 52) & 0x7ffu;
    const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
    // x = mantissa * 2^(position - 1074), mantissa < 2^53.
    const std::uint64_t mantissa = biased == 0 ? fraction : (fraction | (std::uint64_t{1} << 52));
    const std::uint64_t position = biased == 0 ? 0 : biased - 1;
    const std::size_t digit = static_cast<std::size_t>(position / 32);
    const std::uint64_t shift = position % 32;
    constexpr std::uint64_t mask = 0xffffffffu;
    const std::uint64_t rest = mantissa >> (32 - shift);
    const std::array<std::int64_t, 3> chunks{static_cast<std::int64_t>((mantissa << shift) & mask),
                                             static_cast<std::int64_t>(rest & mask),
                                             static_cast<std::int64_t>(rest >> 32)};
    const bool negative = (bits >> 63) != 0;
    for (std::size_t j = 0; j < chunks.size(); ++j) {
      digits_[digit + j] += negative ? -chunks[j] : chunks[j];
    }
  }

  /// The sum as a double-double `hi + lo` and a bound `loss` such that the exact sum differs
  /// from `hi + lo` by at most `2^-53 * loss`, and `loss <= 68 * 2^-52 * |hi|` (one rounding
  /// of at most an ulp of `hi` per digit folded in). An exact sum beyond the double range gives a
  /// non-finite `hi`.
  void round(double& hi, double& lo, double& loss) const noexcept {
    std::array<std::int64_t, limbs> d = digits_;
    normalise(d);
    const bool negative = d[limbs - 1] < 0;
    if (negative) {
      for (std::int64_t& v : d) {
        v = -v;
      }
      normalise(d);
    }
    // Largest digit first; every term is exact (an integer of at most 32 bits times a power of
    // two that is a multiple of 2^-1074), and all are >= 0, so nothing cancels.
    double h = 0.0;
    double l = 0.0;
    double e = 0.0;
    for (std::size_t i = limbs; i-- > 0;) {
      if (d[i] != 0) {
        // Digit i weighs 2^(32 i - 1074); ldexp is exact here, or Inf beyond the double range.
        const double term = std::ldexp(static_cast<double>(d[i]), static_cast<int>(32 * i) - 1074);
        const TwoSum<double> first = two_sum(h, term);
        const double t = l + first.error;
        const TwoSum<double> folded = two_sum(first.sum, t);
        h = folded.sum;
        l = folded.error;
        e += std::fabs(t);
      }
    }
    hi = negative ? -h : h;
    lo = negative ? -l : l;
    loss = e;
  }

 private:
  // Makes every digit but the top one lie in [0, 2^32), keeping the value; the top digit then
  // carries the sign. C++20 defines >> of a negative int64 as floor division by 2^32.
  static void normalise(std::array<std::int64_t, limbs>& d) noexcept {
    for (std::size_t i = 0; i + 1 < limbs; ++i) {
      const std::int64_t carry = d[i] >> 32;
      d[i] &= std::int64_t{0xffffffff};
      d[i + 1] += carry;
    }
  }

  std::array<std::int64_t, limbs> digits_{};
};

/// \brief Sum of a changing set of samples, compensated, with a bound on its own error.
///
/// Invariant: after every `add`/`remove`, `hi_ == fl(hi_ + lo_)` (so `|lo_| <= ulp(hi_)/2`
/// per component), and `hi_ + lo_` differs from the exact sum of the samples added minus those
/// removed by at most `2^-53 * loss_` per component. Each operation rounds once, when it folds
/// the old low part and the new TwoSum error `t = fl(lo_ + error)`; that rounding loses at most
/// `2^-53 * |t|`, and `loss_` adds `|t|`. For samples of similar magnitude `|t|` is of order
/// `eps * |hi_|`, so the bound grows by `eps^2 * |hi_|` per operation; a huge sample that enters
/// and leaves the window leaves its `|t|` behind, and that is what `trusted()` detects.
template <FilterSample T>
class CompensatedSum {
 public:
  /// Empty sum.
  void clear() noexcept {
    hi_ = SampleTraits<T>::zero();
    lo_ = SampleTraits<T>::zero();
    loss_ = SampleTraits<T>::zero();
  }

  /// Adds `x` to the set.
  void add(const T& x) noexcept { accumulate(x); }

  /// Removes `x` (added before) from the set; `-x` is exact, so this is as exact as `add`.
  void remove(const T& x) noexcept { accumulate(SampleTraits<T>::sub(SampleTraits<T>::zero(), x)); }

  /// The sum, rounded to the sample type.
  [[nodiscard]] T value() const noexcept { return SampleTraits<T>::add(hi_, lo_); }

  /// True when, in every component, the error bound is finite and at most `2^-53 * |hi_|` (half
  /// an ulp of the sum or less), so that `value()` is within about one ulp of the exact sum.
  /// False too when a partial sum overflowed (the bound is then NaN, or Inf with `hi_` finite
  /// or NaN; `loss_ = Inf <= |hi_| = Inf` only when the sum itself is Inf, which the caller
  /// rejects as a non-finite mean).
  [[nodiscard]] bool trusted() const noexcept {
    return SampleTraits<T>::all_at_most(loss_, SampleTraits<T>::abs(hi_));
  }

  /// Replaces the pair by the exact sum of `samples`, rounded to a double-double: afterwards
  /// `trusted()` holds (for a finite sum). O(size * dim); no allocation. Precondition: every
  /// sample is finite and there are at most 2^31 of them.
  void assign_exact(std::span<const T> samples) noexcept {
    using Tr = SampleTraits<T>;
    for (std::size_t k = 0; k < Tr::dim; ++k) {
      ExactSum exact;
      for (const T& s : samples) {
        exact.add(Tr::get(s, k));
      }
      double hi = 0.0;
      double lo = 0.0;
      double loss = 0.0;
      exact.round(hi, lo, loss);
      Tr::set(hi_, k, hi);
      Tr::set(lo_, k, lo);
      Tr::set(loss_, k, loss);
    }
  }

 private:
  void accumulate(const T& x) noexcept {
    using Tr = SampleTraits<T>;
    const TwoSum<T> first = two_sum(hi_, x);
    // Fold the old low part and the new error into the high part again: keeps the invariant.
    const T t = Tr::add(lo_, first.error);
    const TwoSum<T> folded = two_sum(first.sum, t);
    hi_ = folded.sum;
    lo_ = folded.error;
    loss_ = Tr::add(loss_, Tr::abs(t));
  }

  T hi_ = SampleTraits<T>::zero();
  T lo_ = SampleTraits<T>::zero();
  T loss_ = SampleTraits<T>::zero();
};

}  // namespace forcesense::detail
