/// \file
/// \brief `DriftMonitor`: watches the isolated output while no contact is expected and says when
/// a tare is needed (the bias drifted, or a posture change revealed a wrong tool model); the tare
/// itself is isolation/bias.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include <forcesense/core/health.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/isolation/external.hpp>

namespace forcesense {

/// \brief What `DriftMonitor::update` says about one cycle.
///
/// Invariant: when `health` is not ok, `mean` and `standard_error` are NaN and `tare_needed` is
/// false (warming up, or a faulty input: act on neither).
/// \tparam M the policy's `Measurement` type
template <class M>
struct [[nodiscard]] DriftReport {
  M mean =
      M::Constant(std::numeric_limits<double>::quiet_NaN());  ///< smoothed residual [policy units]
  M standard_error =
      M::Constant(std::numeric_limits<double>::quiet_NaN());  ///< its noise, from the data
  bool tare_needed = false;  ///< a component's mean is beyond the tolerance plus its noise
  int component = -1;        ///< the first such component, -1 if none
  HealthFlags health{};      ///< ok, warming_up or the input's fault

  /// \brief True when the report may be acted on.
  [[nodiscard]] bool ok() const noexcept { return health.ok(); }
};

/// \brief Watches the isolated output while no contact is expected (free motion, before a
/// grasp) and says "tare needed" when its smoothed mean leaves the tolerance: the bias drifted,
/// or a posture change revealed a wrong tool model (the bias drift and several newtons of error
/// after a posture change that users of UR, Franka and FZI controllers report).
///
/// An exponentially weighted mean and variance with time constant `window` samples; the
/// standard error of the mean is estimated from the data (`sd * sqrt(a / (2 - a))`, a =
/// 1/window, for white noise). `tare_needed` when `|mean_i| > tolerance_i + k_sigma * se_i`.
/// Warming up for the first `window` good samples. A faulty input (an `Isolated` that is not
/// ok) is reported as a fault and does not enter the statistics.
/// Invariant: `tolerance > 0`, `window >= 2`, `k_sigma > 0` (checked by `make()`).
/// \tparam M the policy's `Measurement` type
template <class M>
class DriftMonitor {
 public:
  /// \brief Builds a monitor.
  /// \param[in] tolerance error each component may carry before a tare is needed, > 0 [policy
  ///                      units]
  /// \param[in] window    time constant of the smoothing [samples], >= 2
  /// \param[in] k_sigma   standard errors beyond the tolerance that count, > 0
  /// \return the monitor, or `invalid_argument` naming the bad argument
  static Expected<DriftMonitor> make(const M& tolerance, int window = 100, double k_sigma = 4.0) {
    if (!tolerance.allFinite() || !(tolerance.array() > 0.0).all()) {
      return make_error(Errc::invalid_argument,
                        "drift monitor: tolerance must be finite and > 0 in every component");
    }
    if (window < 2) {
      return make_error(Errc::invalid_argument, "drift monitor: window must be >= 2 samples");
    }
    if (!(k_sigma > 0.0) || !std::isfinite(k_sigma)) {
      return make_error(Errc::invalid_argument, "drift monitor: k_sigma must be finite and > 0");
    }
    return DriftMonitor(tolerance, window, k_sigma);
  }

  /// \brief Forgets the statistics (after a tare).
  /// \note Real-time: noexcept, no allocation.
  void reset() noexcept {
    n_ = 0;
    mean_.setZero();
    var_.setZero();
  }

  /// \brief Feeds one isolated output (taken while no contact is expected).
  /// \param[in] external this cycle's `isolate()` result
  /// \return the report (see `DriftReport`)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] DriftReport<M> update(const Isolated<M>& external) noexcept {
    DriftReport<M> r;
    if (!external.ok()) {
      r.health = external.health;
      return r;
    }
    ++n_;
    // Until `window` samples, the plain mean (a = 1/n); then the fixed forgetting factor.
    const double a = 1.0 / static_cast<double>(std::min(n_, window_));
    const M d = external.value - mean_;
    mean_ += a * d;
    var_ = (1.0 - a) * (var_ + a * d.cwiseProduct(d));
    if (n_ < window_) {
      r.health.set(HealthFlag::warming_up);
      return r;
    }
    r.mean = mean_;
    r.standard_error = var_.cwiseSqrt() * std::sqrt(a / (2.0 - a));
    for (Eigen::Index i = 0; i < mean_.size(); ++i) {
      if (std::abs(mean_(i)) > tolerance_(i) + k_sigma_ * r.standard_error(i)) {
        r.tare_needed = true;
        r.component = static_cast<int>(i);
        break;
      }
    }
    return r;
  }

 private:
  DriftMonitor(const M& tolerance, int window, double k_sigma) noexcept
      : tolerance_(tolerance), window_(window), k_sigma_(k_sigma) {
    reset();
  }

  M tolerance_;
  int window_;
  double k_sigma_;
  int n_ = 0;
  M mean_;
  M var_;
};

}  // namespace forcesense
