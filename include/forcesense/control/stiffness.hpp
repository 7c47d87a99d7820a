/// \file
/// \brief Contact stiffness from the last steps (a windowed Theil-Sen slope of force against
/// position) and the largest proportional force gain that a position interface keeps stable
/// and free of overshoot.
///
/// Why the bound: a proportional force loop through a position interface, against a contact of
/// stiffness k, is f_{n+1} = f_n - k K (f_{n-d} - f_desired) for an interface that applies a
/// command d cycles late, so the error e_n obeys e_{n+1} = e_n - K k e_{n-d}. With no delay this
/// is e_{n+1} = (1 - K k) e_n: monotone for 0 < K k <= 1, oscillating for 1 < K k < 2, unstable
/// beyond. With delay d the roots of z^{d+1} - z^d + K k = 0 stay real and positive (a monotone,
/// overshoot-free response) exactly while K k <= d^d / (d+1)^(d+1), the maximum of
/// z^d (1 - z) on (0, 1): 1 for d = 0, 1/4 for d = 1, 4/27 for d = 2 (`monotone_loop_gain`).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include <forcesense/config.hpp>

namespace forcesense {

/// \brief The largest loop gain K k for which a proportional force loop through a position
/// interface that applies commands `delay_cycles` late responds without overshoot:
/// d^d / (d+1)^(d+1).
/// \param[in] delay_cycles d >= 0, the interface's delay [cycles]
/// \return the bound on K k [unitless]; NaN when d < 0
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline double monotone_loop_gain(int delay_cycles) noexcept {
  if (delay_cycles < 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double d = static_cast<double>(delay_cycles);
  return std::pow(d, d) / std::pow(d + 1.0, d + 1.0);  // pow(0, 0) is 1
}

/// \brief Online contact stiffness along one axis: k = -df/dx (positive when the environment
/// pushes back as the tool moves into it), from the last `Window` informative samples.
///
/// A sample (x, f) enters the window only when x has moved at least `min_motion` from the last
/// sample that entered (a still tool says nothing about stiffness, and its noise would dominate
/// the slope). The estimate is the Theil-Sen slope: the median of the pairwise slopes of pairs
/// at least `min_motion` apart, robust to up to ~29 % outliers; it is `valid()` once
/// `min_pairs` such pairs exist and the median is positive. A pair whose slope overflows the
/// double range (finite but huge samples) does not count, so a valid estimate is finite.
///
/// Invariants: `min_motion > 0`; the window holds at most `Window` samples.
/// \tparam Window samples kept (>= 3)
template <int Window = 16>
class StiffnessEstimator {
  static_assert(Window >= 3, "a stiffness window needs at least three samples");
  static constexpr std::size_t pair_capacity =
      static_cast<std::size_t>(Window) * static_cast<std::size_t>(Window - 1) / 2;

 public:
  /// \brief An estimator with a 1 um (or 1 urad) motion threshold and six pairs.
  StiffnessEstimator() noexcept = default;

  /// \brief An estimator with the given motion threshold and pair count.
  /// \param[in] min_motion smallest position change that makes a sample informative [m or rad],
  ///                       > 0 (clamped up to 1e-12)
  /// \param[in] min_pairs  informative pairs needed before the estimate is valid (>= 1)
  explicit StiffnessEstimator(double min_motion, int min_pairs = 6) noexcept
      : min_motion_(std::max(min_motion, 1e-12)), min_pairs_(std::max(min_pairs, 1)) {}

  /// \brief Offers one sample; it is kept only when informative.
  /// \param[in] x position along the axis [m or rad]
  /// \param[in] f wrench component along the axis (environment on tool) [N or N·m]
  /// \return true when the sample entered the window (the estimate was recomputed)
  /// \note Real-time: noexcept, no allocation.
  bool add(double x, double f) noexcept {
    if (!std::isfinite(x) || !std::isfinite(f)) {
      return false;
    }
    if (count_ > 0 && std::abs(x - last_x_) < min_motion_) {
      return false;
    }
    last_x_ = x;
    xs_[static_cast<std::size_t>(head_)] = x;
    fs_[static_cast<std::size_t>(head_)] = f;
    head_ = (head_ + 1) % Window;
    count_ = std::min(count_ + 1, Window);
    recompute();
    return true;
  }

  /// \brief Forgets every sample (a new contact).
  /// \note Real-time: noexcept, no allocation.
  void reset() noexcept {
    count_ = 0;
    head_ = 0;
    k_ = std::numeric_limits<double>::quiet_NaN();
    pairs_ = 0;
  }

  /// \brief True when the estimate rests on enough informative pairs and is positive.
  [[nodiscard]] bool valid() const noexcept { return pairs_ >= min_pairs_ && k_ > 0.0; }

  /// \brief The estimate k = -df/dx [N/m or N·m/rad]; NaN until `valid()`.
  [[nodiscard]] double stiffness() const noexcept {
    return valid() ? k_ : std::numeric_limits<double>::quiet_NaN();
  }

  /// \brief Informative pairs behind the estimate.
  [[nodiscard]] int pairs() const noexcept { return pairs_; }

 private:
  void recompute() noexcept {
    std::size_t n = 0;
    for (int i = 0; i < count_; ++i) {
      for (int j = i + 1; j < count_; ++j) {
        const double dx = xs_[static_cast<std::size_t>(j)] - xs_[static_cast<std::size_t>(i)];
        if (!std::isfinite(dx) || std::abs(dx) < min_motion_) {
          continue;
        }
        const double slope =
            -(fs_[static_cast<std::size_t>(j)] - fs_[static_cast<std::size_t>(i)]) / dx;
        if (std::isfinite(slope)) {
          slopes_[n++] = slope;
        }
      }
    }
    pairs_ = static_cast<int>(n);
    if (n == 0) {
      k_ = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    const auto mid = static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(slopes_.begin(), slopes_.begin() + mid,
                     slopes_.begin() + static_cast<std::ptrdiff_t>(n));
    double med = slopes_[static_cast<std::size_t>(mid)];
    if (n % 2 == 0) {
      const double lower =
          *std::max_element(slopes_.begin(), slopes_.begin() + mid);  // the other middle value
      med = 0.5 * med + 0.5 * lower;  // no overflow for huge slopes of one sign
    }
    k_ = med;
  }

  std::array<double, static_cast<std::size_t>(Window)> xs_{};
  std::array<double, static_cast<std::size_t>(Window)> fs_{};
  std::array<double, pair_capacity> slopes_{};
  double min_motion_ = 1e-6;
  double last_x_ = 0.0;
  double k_ = std::numeric_limits<double>::quiet_NaN();
  int min_pairs_ = 6;
  int count_ = 0;
  int head_ = 0;
  int pairs_ = 0;
};

namespace detail {

/// The largest gain the loop bound allows for stiffness k (Inf when k is 0: unknown).
inline double gain_bound(double k, double margin, int delay) noexcept {
  if (!(k > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return margin * monotone_loop_gain(delay) / k;
}

}  // namespace detail

}  // namespace forcesense
