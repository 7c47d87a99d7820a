/// \file
/// \brief Per-sample filters and guards for force/torque data: block average, running average,
/// exponential low-pass, median-of-N spike guard and stale-sample guard.
///
/// Source: the thesis applies an averaging filter to every F/T sample (section 5.2.4, used in the
/// cabinet-door demonstration) and, for collision detection on the RRC arm, averages every 10
/// samples into one data point (shared/data/thesis/rrc_collision_demo.md). `BlockAverage<T, 10>`
/// is that 10-sample averaging; `RunningAverage<T, N>` is the running-sum form of the averaging
/// filter, one output per input.
///
/// Every filter is templated on the sample type `T`: `double`, a fixed-size
/// `Eigen::Matrix<double, R, C>` (for example `Vector6` or a vector of joint torques) or `Wrench`;
/// operations are element-wise. Every filter follows the same rules:
/// - `push(x)` is noexcept and allocation-free and returns a `Filtered<T>` (see
///   signal/filtered.hpp): `ok`, `warming_up` or `fault`, with an all-NaN value whenever the
///   status is not ok (the per-cycle failure rule of core/health.hpp).
/// - A sample with any NaN or Inf component never enters the filter's state. It, or a call to
///   `push_fault()` (for a sample a guard rejected: stale, saturated), makes the output `fault`
///   until the window holds only valid samples again; the exact rule is documented per filter.
/// - `reset()` returns the filter to its state after construction.
///
/// \code
/// namespace fs = forcesense;
/// fs::StaleGuard guard = *fs::StaleGuard::make({.max_lost = 0, .max_time_gap = 0.03});
/// fs::BlockAverage<fs::Wrench, 10> average;
/// // per sample:
/// const bool fresh = guard.check(packet.rdt_sequence, t_now).ok();
/// if (const auto point = fresh ? average.push(w_s) : average.push_fault()) {
///   if (!point->ok()) { stop_arm(); }        // fault: treat as sensor_fault
///   else { use(point->value); }              // one data point per 10 samples
/// }
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <forcesense/core/status.hpp>
#include <forcesense/detail/signal/compensated_sum.hpp>
#include <forcesense/detail/signal/filter_state.hpp>
#include <forcesense/detail/signal/sample_traits.hpp>
#include <forcesense/signal/filtered.hpp>

namespace forcesense {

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

/// `v` for a message: at most 6 significant digits ("1e+303", not 304 digits), "nan", "inf".
inline std::string readable(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.6g", v);
  return buf.data();
}

}  // namespace detail

/// \brief A sample type the filters accept: `double`, a fixed-size `Eigen::Matrix<double, R, C>`
/// or `Wrench`. Dynamic-size Eigen types are rejected (they would allocate per sample).
template <class T>
concept FilterSample = detail::FilterSample<T>;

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

/// \brief Exponential low-pass (first-order lag): `y_k = y_{k-1} + alpha (x_k - y_{k-1})`.
///
/// Closed form: with `alpha = 1 - exp(-dt / tau)` this is the exact sampling of the continuous
/// lag `tau dy/dt + y = x` for an input held constant over each sample period, so the response to
/// a unit step from rest is `y_k = 1 - (1 - alpha)^k = 1 - exp(-k dt / tau)`. A cutoff frequency
/// f_c gives `tau = 1 / (2 pi f_c)`.
///
/// Start and recovery: the first valid sample initialises `y` (no step from zero). The output is
/// `ok` once `settle_samples()` valid samples have been filtered since initialisation, where
/// `settle_samples() = ceil(tau / dt)` (at least 1): one time constant, after which the weight
/// of the initialising sample has decayed to at most 1/e. Before that the status is `warming_up`.
///
/// Failure behaviour: a NaN/Inf sample or `push_fault()` never enters `y`: the output is NaN
/// with `fault`, and the filter re-initialises from the next valid sample; the status stays
/// `fault` until `settle_samples()` valid samples have been filtered again.
///
/// Invariant: `0 < alpha_ <= 1`; `settle_ >= 1`; when `initialised_`, `y_` is finite and is the
/// filter state after `settled_` valid samples (`settled_ <= settle_`, saturating).
/// \tparam T sample type (`FilterSample`)
template <FilterSample T>
class LowPass {
 public:
  /// \brief A low-pass of time constant `tau` sampled every `dt`.
  /// \param[in] tau time constant [s], finite, > 0
  /// \param[in] dt sample period [s], finite, > 0
  /// \return the filter, or `Errc::invalid_argument` for a non-positive or non-finite argument,
  /// or a time constant of more than 1e9 samples
  static Expected<LowPass> from_time_constant(double tau, double dt) {
    if (!(std::isfinite(tau) && tau > 0.0) || !(std::isfinite(dt) && dt > 0.0)) {
      return make_error(Errc::invalid_argument,
                        "LowPass: time constant tau and sample period dt must be finite and > 0; "
                        "got tau = " +
                            detail::readable(tau) + " s, dt = " + detail::readable(dt) + " s");
    }
    return make(-std::expm1(-dt / tau), tau / dt);
  }

  /// \brief A low-pass of cutoff (-3 dB) frequency `f_c` sampled every `dt`: `tau = 1/(2 pi f_c)`.
  /// \param[in] f_c cutoff frequency [Hz], finite, > 0
  /// \param[in] dt sample period [s], finite, > 0
  /// \return as `from_time_constant`
  static Expected<LowPass> from_cutoff(double f_c, double dt) {
    if (!(std::isfinite(f_c) && f_c > 0.0)) {
      return make_error(
          Errc::invalid_argument,
          "LowPass: cutoff frequency must be finite and > 0; got " + detail::readable(f_c) + " Hz");
    }
    return from_time_constant(1.0 / (2.0 * std::numbers::pi * f_c), dt);
  }

  /// \brief A low-pass with a given smoothing factor.
  /// \param[in] alpha weight of the new sample, in (0, 1]; 1 passes samples through
  /// \return the filter (`settle_samples() = ceil(-1 / ln(1 - alpha))`), or
  /// `Errc::invalid_argument` outside (0, 1] or for a time constant of more than 1e9 samples
  static Expected<LowPass> from_alpha(double alpha) {
    if (!(alpha > 0.0 && alpha <= 1.0)) {
      return make_error(Errc::invalid_argument,
                        "LowPass: alpha must be in (0, 1]; got " + detail::readable(alpha));
    }
    return make(alpha, -1.0 / std::log1p(-alpha));
  }

  /// \brief Filters one sample.
  /// \param[in] x sample, any unit and frame (kept as is)
  /// \return `y` (`ok`), or NaN with `warming_up` / `fault` (see the class comment)
  /// \note Real-time: noexcept, no allocation.
  Filtered<T> push(const T& x) noexcept {
    using Tr = detail::SampleTraits<T>;
    if (!Tr::all_finite(x)) {
      return push_fault();
    }
    y_ = initialised_ ? Tr::add(y_, Tr::scale(Tr::sub(x, y_), alpha_)) : x;
    initialised_ = true;
    if (!Tr::all_finite(y_)) {
      return push_fault();
    }
    if (settled_ < settle_) {
      ++settled_;
    }
    return settled_ < settle_ ? out_.pending() : out_.publish(y_);
  }

  /// \brief Counts one sample that a guard rejected (stale, saturated), as a NaN sample would be.
  /// \return NaN with status `fault`
  /// \note Real-time: noexcept, no allocation.
  Filtered<T> push_fault() noexcept {
    initialised_ = false;
    settled_ = 0;
    return out_.fault();
  }

  /// \brief Starts from a known state, already settled: the next push filters from `y0`.
  /// Use `reset_to(zero)` for a response from rest. A non-finite `y0` acts as a bad sample.
  /// \param[in] y0 initial output, in the unit and frame of the samples
  /// \return the output: `y0` with status `ok`, or `fault` for a non-finite `y0`
  /// \note Real-time: noexcept, no allocation.
  Filtered<T> reset_to(const T& y0) noexcept {
    if (!detail::SampleTraits<T>::all_finite(y0)) {
      return push_fault();
    }
    y_ = y0;
    initialised_ = true;
    settled_ = settle_;
    return out_.publish(y0);
  }

  /// \brief Back to the state after construction: uninitialised, warming up.
  void reset() noexcept {
    initialised_ = false;
    settled_ = 0;
    out_.reset();
  }

  /// \brief The output of the last push.
  [[nodiscard]] const Filtered<T>& output() const noexcept { return out_.get(); }

  /// \brief Weight of the new sample, in (0, 1].
  [[nodiscard]] double alpha() const noexcept { return alpha_; }

  /// \brief Valid samples needed after (re)initialisation before the output is ok, >= 1.
  [[nodiscard]] std::size_t settle_samples() const noexcept { return settle_; }

 private:
  LowPass(double alpha, std::size_t settle) noexcept : alpha_(alpha), settle_(settle) {}

  // `samples_per_tau` is tau / dt, the number of samples in one time constant.
  static Expected<LowPass> make(double alpha, double samples_per_tau) {
    if (!(samples_per_tau <= 1e9) || !(alpha > 0.0)) {
      return make_error(Errc::invalid_argument,
                        "LowPass: time constant of " + detail::readable(samples_per_tau) +
                            " samples (tau / dt; valid: at most 1e9): the filter would never "
                            "settle; use a shorter time constant (alpha >= about 1e-9) or a "
                            "longer sample period");
    }
    const double settle = std::max(1.0, std::ceil(samples_per_tau));
    return LowPass(alpha, static_cast<std::size_t>(settle));
  }

  double alpha_;
  std::size_t settle_;
  T y_ = detail::SampleTraits<T>::zero();
  bool initialised_ = false;
  std::size_t settled_ = 0;
  detail::OutputLatch<T> out_{};
};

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

/// \brief Why `StaleGuard::check` flagged a sample.
enum class StaleReason : std::uint8_t {
  none,             ///< not flagged
  out_of_order,     ///< `int32(seq - last) < 1`: a repeated or older sequence number
  sequence_gap,     ///< more than `max_lost` sequence numbers were skipped
  time_gap,         ///< more than `max_time_gap` since the last accepted sample
  time_backwards,   ///< the time stamp is earlier than the last accepted one
  time_not_finite,  ///< the time stamp is NaN or Inf
};

/// \brief Short name of a reason, for messages and logs.
/// \note Real-time: noexcept, no allocation.
constexpr std::string_view to_string(StaleReason reason) noexcept {
  switch (reason) {
    case StaleReason::none:
      return "none";
    case StaleReason::out_of_order:
      return "out_of_order";
    case StaleReason::sequence_gap:
      return "sequence_gap";
    case StaleReason::time_gap:
      return "time_gap";
    case StaleReason::time_backwards:
      return "time_backwards";
    case StaleReason::time_not_finite:
      return "time_not_finite";
  }
  return "unknown";
}

/// \brief Verdict of `StaleGuard::check` on one sample.
struct StaleCheck {
  Health status = Health::ok;              ///< `ok` or `fault` (never `warming_up`)
  StaleReason reason = StaleReason::none;  ///< why it is `fault`; `none` when `ok`
  std::uint32_t lost = 0;  ///< sequence numbers skipped before this sample [samples]

  /// \brief True when the sample may be used.
  [[nodiscard]] bool ok() const noexcept { return status == Health::ok; }
};

/// \brief Limits of a `StaleGuard`.
struct StaleGuardConfig {
  /// Sequence numbers that may be skipped between two accepted samples before the later one is
  /// flagged [samples]; 0 flags any loss.
  std::uint32_t max_lost = 0;
  /// Largest time between two accepted samples [s], > 0; +Inf disables the time check.
  double max_time_gap = std::numeric_limits<double>::infinity();
};

/// \brief Flags samples that are out of order, follow lost samples, or arrive late.
///
/// Sequence numbers are uint32 and wrap around; as in the ATI Net F/T RDT drivers
/// (shared/data/sensors/ati_netft_rdt.md), `d = int32(seq - last)` decides: `d < 1` is out of
/// order (a repeat or an older packet) and `d - 1` samples were lost. The wrap from 0xFFFFFFFF
/// to 0 is therefore d = 1, in order.
///
/// Failure behaviour, per sample:
/// - time stamp NaN/Inf: `fault` (`time_not_finite`), the sample is not accepted;
/// - `d < 1`: `fault` (`out_of_order`), not accepted (the reference stays the newest sample);
/// - otherwise the sample is accepted as the new reference and is `fault` when its time stamp is
///   earlier than the previous one (`time_backwards`), when more than `max_time_gap` passed
///   (`time_gap`), or when more than `max_lost` samples were lost (`sequence_gap`); else `ok`.
///   Equal time stamps are allowed (packets read in one poll).
/// The first sample after construction or `reset()` is accepted and `ok` if its time is finite.
/// A sensor that restarts its sequence from 0 looks out of order: call `reset()` when it
/// reconnects. Feed a flagged sample to a filter as `push_fault()`.
///
/// Invariant: when `has_last_`, `last_seq_` and `last_time_` (finite) are those of the newest
/// accepted sample; `lost_total_` and `rejected_total_` count lost sequence numbers and samples
/// not accepted since construction or `reset()`.
class StaleGuard {
 public:
  /// \brief A guard with the given limits.
  /// \param[in] config limits; `max_time_gap` must be > 0 (NaN rejected, +Inf allowed)
  /// \return the guard, or `Errc::invalid_argument` with a message
  static Expected<StaleGuard> make(const StaleGuardConfig& config) {
    if (!(config.max_time_gap > 0.0)) {
      return make_error(Errc::invalid_argument,
                        "StaleGuard: max_time_gap must be > 0 s (use +Inf to disable the time "
                        "check); got " +
                            detail::readable(config.max_time_gap) + " s");
    }
    return StaleGuard(config);
  }

  /// \brief Checks one sample's sequence number and time stamp, and accepts it when in order.
  /// \param[in] seq sequence number of the sample (for ATI RDT: `rdt_sequence`)
  /// \param[in] time time stamp of the sample [s], any epoch, the same clock for every sample
  /// \return `ok`, or `fault` with the reason (see the class comment)
  /// \note Real-time: noexcept, no allocation.
  StaleCheck check(std::uint32_t seq, double time) noexcept {
    if (!std::isfinite(time)) {
      ++rejected_total_;
      return {Health::fault, StaleReason::time_not_finite, 0};
    }
    if (!has_last_) {
      accept(seq, time);
      return {};
    }
    const auto d = static_cast<std::int32_t>(seq - last_seq_);
    if (d < 1) {
      ++rejected_total_;
      return {Health::fault, StaleReason::out_of_order, 0};
    }
    const auto lost = static_cast<std::uint32_t>(d - 1);
    const double gap = time - last_time_;
    accept(seq, time);
    lost_total_ += lost;
    StaleReason reason = StaleReason::none;
    if (gap < 0.0) {
      reason = StaleReason::time_backwards;
    } else if (gap > config_.max_time_gap) {
      reason = StaleReason::time_gap;
    } else if (lost > config_.max_lost) {
      reason = StaleReason::sequence_gap;
    }
    return {reason == StaleReason::none ? Health::ok : Health::fault, reason, lost};
  }

  /// \brief Watchdog: true when no sample has been accepted, when `now` is not finite (NaN or
  /// +-Inf: a broken clock proves nothing fresh), or when the newest accepted sample is more than
  /// `max_time_gap` older than `now`. Call it when no sample arrived.
  /// \param[in] now current time on the samples' clock [s]
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool is_stale(double now) const noexcept {
    return !has_last_ || !std::isfinite(now) || !(now - last_time_ <= config_.max_time_gap);
  }

  /// \brief Sequence numbers lost since construction or `reset()` [samples].
  [[nodiscard]] std::uint64_t lost_total() const noexcept { return lost_total_; }

  /// \brief Samples not accepted (out of order, bad time stamp) since construction or `reset()`.
  [[nodiscard]] std::uint64_t rejected_total() const noexcept { return rejected_total_; }

  /// \brief The limits.
  [[nodiscard]] const StaleGuardConfig& config() const noexcept { return config_; }

  /// \brief Forgets the last sample and the counters, as after construction (use on reconnect).
  void reset() noexcept {
    has_last_ = false;
    last_seq_ = 0;
    last_time_ = 0.0;
    lost_total_ = 0;
    rejected_total_ = 0;
  }

 private:
  explicit StaleGuard(const StaleGuardConfig& config) noexcept : config_(config) {}

  void accept(std::uint32_t seq, double time) noexcept {
    has_last_ = true;
    last_seq_ = seq;
    last_time_ = time;
  }

  StaleGuardConfig config_;
  bool has_last_ = false;
  std::uint32_t last_seq_ = 0;
  double last_time_ = 0.0;
  std::uint64_t lost_total_ = 0;
  std::uint64_t rejected_total_ = 0;
};

}  // namespace forcesense
