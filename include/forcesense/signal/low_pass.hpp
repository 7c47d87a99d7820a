/// \file
/// \brief `LowPass<T>`: the exponential (first-order lag) low-pass filter.
///
/// The rules every filter follows are stated in signal/filters.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>

#include <forcesense/core/health.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/detail/signal/sample_traits.hpp>
#include <forcesense/signal/filtered.hpp>

namespace forcesense {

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
                            detail::format_number<6>(tau) +
                            " s, dt = " + detail::format_number<6>(dt) + " s");
    }
    return make(-std::expm1(-dt / tau), tau / dt);
  }

  /// \brief A low-pass of cutoff (-3 dB) frequency `f_c` sampled every `dt`: `tau = 1/(2 pi f_c)`.
  /// \param[in] f_c cutoff frequency [Hz], finite, > 0
  /// \param[in] dt sample period [s], finite, > 0
  /// \return as `from_time_constant`
  static Expected<LowPass> from_cutoff(double f_c, double dt) {
    if (!(std::isfinite(f_c) && f_c > 0.0)) {
      return make_error(Errc::invalid_argument,
                        "LowPass: cutoff frequency must be finite and > 0; got " +
                            detail::format_number<6>(f_c) + " Hz");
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
                        "LowPass: alpha must be in (0, 1]; got " + detail::format_number<6>(alpha));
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
                        "LowPass: time constant of " + detail::format_number<6>(samples_per_tau) +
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

}  // namespace forcesense
