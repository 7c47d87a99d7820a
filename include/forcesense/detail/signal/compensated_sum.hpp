/// \file
/// \brief A running sum kept as an unevaluated pair `hi + lo` (double-double), so that adding
/// and removing samples for ever does not drift. Branch-free, element-wise on every sample type.
#pragma once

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

/// \brief Sum of a changing set of samples, compensated.
///
/// Invariant: after every `add`/`remove`, `hi_ == fl(hi_ + lo_)` (so `|lo_| <= ulp(hi_)/2`
/// per component) and `hi_ + lo_` equals the exact sum of the samples added minus those
/// removed, up to one rounding of `lo_` per operation, which is of order `eps^2 * |hi_|`.
/// A plain running sum instead makes an error of order `eps * |hi_|` per operation, which
/// random-walks without bound.
template <FilterSample T>
class CompensatedSum {
 public:
  /// Empty sum.
  void clear() noexcept {
    hi_ = SampleTraits<T>::zero();
    lo_ = SampleTraits<T>::zero();
  }

  /// Adds `x` to the set.
  void add(const T& x) noexcept { accumulate(x); }

  /// Removes `x` (added before) from the set; `-x` is exact, so this is as exact as `add`.
  void remove(const T& x) noexcept { accumulate(SampleTraits<T>::sub(SampleTraits<T>::zero(), x)); }

  /// The sum, rounded to the sample type.
  [[nodiscard]] T value() const noexcept { return SampleTraits<T>::add(hi_, lo_); }

 private:
  void accumulate(const T& x) noexcept {
    const TwoSum<T> first = two_sum(hi_, x);
    // Fold the old low part and the new error into the high part again: keeps the invariant.
    const TwoSum<T> folded = two_sum(first.sum, SampleTraits<T>::add(lo_, first.error));
    hi_ = folded.sum;
    lo_ = folded.error;
  }

  T hi_ = SampleTraits<T>::zero();
  T lo_ = SampleTraits<T>::zero();
};

}  // namespace forcesense::detail
