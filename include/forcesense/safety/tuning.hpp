/// \file
/// \brief Collision thresholds from free-motion residual logs: the thesis' largest-error method,
/// a quantile method for a target false-alarm rate with a distribution-free confidence bound, and
/// a band that grows with the commanded speed and acceleration (setup code: allocates, returns
/// `Expected`).
///
/// Input: one residual per data point, `measured - modelled` after the detector's averaging
/// (what `CollisionDetector` compares with its band), logged while the arm moves freely. Part of
/// the log, the last `held_back_fraction` in time order, is held back: thresholds are fitted on
/// the rest, and the false-alarm rate is measured on both parts, so a threshold that only fits
/// its own data shows. A false alarm is a data point on which any monitored component passes its
/// band, the detector's rule.
///
/// Components: a component whose every entry is +Inf is not monitored and gets a +Inf threshold
/// (the K1207i's joint 7). Any other NaN/Inf, or a monitored component that never varies over
/// the fit part (a dead channel), is an error naming the component.
///
/// \code
///   auto tuned = forcesense::tune_quantile(residuals, 1e-3);    // 1 false alarm per 1000 points
///   if (!tuned) { std::puts(tuned.error().message.c_str()); return; }
///   config.threshold = tuned->threshold;
///   std::printf("held back: %s, false-alarm rate %.2g\n", tuned->held_back.c_str(),
///               tuned->false_alarm_rate_held_back);
/// \endcode
/// Source: thesis section 6.3.3.2 and Table 6-4 (thresholds near the largest free-motion error,
/// shared/data/thesis/rrc_collision_demo.md); order-statistic confidence bounds: the binomial
/// argument of distribution-free tolerance limits (Wilks, 1941).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>

#include <forcesense/config.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>

namespace forcesense {

/// \brief Thresholds tuned from a residual log, with the false-alarm rates they give.
///
/// The band of component i at a data point is `threshold_i + velocity_gain_i * |q̇| +
/// acceleration_gain_i * |q̈|` (`CollisionConfig`'s), with |q̇|, |q̈| the largest commanded joint
/// speed and acceleration of that data point. Gains are zero except from `tune_motion_band`.
/// \tparam N number of measurement components
template <int N>
struct TunedThresholds {
  Eigen::Matrix<double, N, 1> threshold;          ///< band at rest [policy units], > 0; +Inf: not
                                                  ///< monitored
  Eigen::Matrix<double, N, 1> velocity_gain;      ///< [policy units / (rad/s)], >= 0
  Eigen::Matrix<double, N, 1> acceleration_gain;  ///< [policy units / (rad/s²)], >= 0
  double false_alarm_rate_fit = std::numeric_limits<double>::quiet_NaN();  ///< share of the fit
                                                                           ///< part's data points
                                                                           ///< that would alarm
  double false_alarm_rate_held_back = std::numeric_limits<double>::quiet_NaN();  ///< the same on
                                                                                 ///< the held-back
                                                                                 ///< part; NaN when
                                                                                 ///< nothing held
  std::string held_back;             ///< which part was held back, in words
  std::size_t fit_points = 0;        ///< data points the thresholds were fitted on
  std::size_t held_back_points = 0;  ///< data points held back
};

namespace detail {

/// Split of a log and its monitored components, after the common checks.
template <int N>
struct TuningLog {
  std::size_t fit = 0;
  std::size_t held = 0;
  std::array<bool, static_cast<std::size_t>(N)> monitored{};
  int monitored_count = 0;
};

template <int N>
Expected<TuningLog<N>> tuning_check(const char* name,
                                    const std::vector<Eigen::Matrix<double, N, 1>>& residuals,
                                    double held_back_fraction) {
  const std::string who = name;
  if (!std::isfinite(held_back_fraction) || held_back_fraction < 0.0 || held_back_fraction > 0.9) {
    return make_error(Errc::invalid_argument,
                      who +
                          ": held_back_fraction must be in [0, 0.9] (0.3: the last 30 % of the "
                          "log is held back)");
  }
  TuningLog<N> log;
  const std::size_t n = residuals.size();
  log.held = static_cast<std::size_t>(std::floor(held_back_fraction * static_cast<double>(n)));
  log.fit = n - log.held;
  if (log.fit < 2) {
    return make_error(Errc::too_few_samples, who + ": the log has " + std::to_string(n) +
                                                 " data points; the fit part needs at least 2");
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < N; ++i) {
    const std::string comp = who + ": component " + std::to_string(i);
    const bool unmonitored = residuals[0](i) == inf;
    double lo = inf;
    double hi = -inf;
    for (std::size_t k = 0; k < n; ++k) {
      const double v = residuals[k](i);
      if (unmonitored != (v == inf)) {
        return make_error(Errc::not_finite,
                          comp + " mixes +Inf (not monitored) and other values (data point " +
                              std::to_string(k) + "); give +Inf in every data point or none");
      }
      if (!unmonitored && !std::isfinite(v)) {
        return make_error(Errc::not_finite, comp + " is NaN or -Inf at data point " +
                                                std::to_string(k) + "; drop or repair it");
      }
      if (!unmonitored && k < log.fit) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    if (!unmonitored && !(hi > lo)) {
      return make_error(Errc::degenerate,
                        comp + " never varies over the fit part (" + std::to_string(log.fit) +
                            " data points at " + format_number<6>(hi) +
                            "): a dead channel? Repair it or give +Inf (not monitored)");
    }
    log.monitored[static_cast<std::size_t>(i)] = !unmonitored;
    log.monitored_count += unmonitored ? 0 : 1;
  }
  if (log.monitored_count == 0) {
    return make_error(Errc::invalid_argument,
                      who + ": every component is +Inf; nothing would be monitored");
  }
  return log;
}

/// Share of data points in [begin, end) where a monitored component passes its band.
template <int N>
double tuning_alarm_rate(const std::vector<Eigen::Matrix<double, N, 1>>& residuals,
                         std::size_t begin,
                         std::size_t end,
                         const TunedThresholds<N>& t,
                         const std::vector<double>* speed,
                         const std::vector<double>* accel) {
  if (end <= begin) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::size_t alarms = 0;
  for (std::size_t k = begin; k < end; ++k) {
    const double s = speed != nullptr ? (*speed)[k] : 0.0;
    const double a = accel != nullptr ? (*accel)[k] : 0.0;
    bool any = false;
    for (int i = 0; i < N && !any; ++i) {
      const double band = t.threshold(i) + t.velocity_gain(i) * s + t.acceleration_gain(i) * a;
      any = std::isfinite(band) && std::abs(residuals[k](i)) > band;
    }
    alarms += any ? 1U : 0U;
  }
  return static_cast<double>(alarms) / static_cast<double>(end - begin);
}

template <int N>
void tuning_finish(const std::vector<Eigen::Matrix<double, N, 1>>& residuals,
                   const TuningLog<N>& log,
                   double held_back_fraction,
                   TunedThresholds<N>& t,
                   const std::vector<double>* speed,
                   const std::vector<double>* accel) {
  t.fit_points = log.fit;
  t.held_back_points = log.held;
  t.false_alarm_rate_fit = tuning_alarm_rate(residuals, 0, log.fit, t, speed, accel);
  t.false_alarm_rate_held_back =
      tuning_alarm_rate(residuals, log.fit, log.fit + log.held, t, speed, accel);
  if (log.held == 0) {
    t.held_back = "nothing (held_back_fraction 0): no held-back rate";
  } else {
    t.held_back = "the last " + format_number<6>(100.0 * held_back_fraction) +
                  " % of the log, in time order (data points " + std::to_string(log.fit) + " to " +
                  std::to_string(log.fit + log.held - 1) + " of " +
                  std::to_string(log.fit + log.held) + ")";
  }
}

/// Number j of the n sorted values to leave above the threshold so that, with probability at
/// least `confidence`, the value below them is at least the (1 - p) quantile: the largest j with
/// P(Bin(n, p) <= j) <= 1 - confidence. -1 when even j = 0 (the maximum) is not enough.
inline long tuning_exceedances(std::size_t n, double p, double confidence) {
  const double nn = static_cast<double>(n);
  const double lp = std::log(p);
  const double lq = std::log1p(-p);
  const double lg = std::lgamma(nn + 1.0);
  double cdf = 0.0;
  long j = -1;
  for (std::size_t e = 0; e <= n; ++e) {
    const double ee = static_cast<double>(e);
    cdf += std::exp(lg - std::lgamma(ee + 1.0) - std::lgamma(nn - ee + 1.0) + ee * lp +
                    (nn - ee) * lq);
    if (!(cdf <= 1.0 - confidence)) {
      break;
    }
    j = static_cast<long>(e);
  }
  return j;
}

/// The fit-part value with `j` values above it (an upper confidence bound on the quantile), or
/// an error when the fit part is too short.
inline Expected<double> tuning_upper_quantile(std::vector<double> values,
                                              double p,
                                              double confidence,
                                              const std::string& who,
                                              double rate,
                                              int components,
                                              double held_back_fraction) {
  const long j = tuning_exceedances(values.size(), p, confidence);
  if (j < 0) {
    const double need = std::ceil(std::log1p(-confidence) / std::log1p(-p));
    const double total = std::ceil(need / (1.0 - held_back_fraction));
    return make_error(Errc::too_few_samples,
                      who + ": the fit part has " + std::to_string(values.size()) +
                          " data points; a false-alarm rate of " + format_number<6>(rate) +
                          " per data point over " + std::to_string(components) +
                          " monitored components at " + format_number<6>(100.0 * confidence) +
                          " % confidence needs at least " + format_number<6>(need) +
                          " (a log of at least " + format_number<6>(total) +
                          " with the held-back part); log longer or ask for a higher rate");
  }
  const auto kth = values.begin() +
                   static_cast<std::ptrdiff_t>(values.size() - 1U - static_cast<std::size_t>(j));
  std::nth_element(values.begin(), kth, values.end());
  return *kth;
}

inline Expected<int> tuning_rate_check(const std::string& who, double rate, double confidence) {
  if (!std::isfinite(rate) || !(rate > 0.0) || !(rate < 1.0)) {
    return make_error(Errc::invalid_argument,
                      who + ": false_alarm_rate must be in (0, 1) (false alarms per data point)");
  }
  if (!std::isfinite(confidence) || !(confidence > 0.0) || !(confidence < 1.0)) {
    return make_error(Errc::invalid_argument, who + ": confidence must be in (0, 1), e.g. 0.95");
  }
  return 0;
}

}  // namespace detail

/// \brief The thesis' Table 6-4 method: per component, the largest |residual| of the fit part
/// times `margin`.
///
/// The fit part has no false alarm by construction (its rate is 0 for margin >= 1); the held-back
/// rate shows how well that carries over. The thesis chose thresholds near the largest error
/// (some below it: margin < 1 is allowed, and gives false alarms on the fit part).
/// \tparam N number of measurement components
/// \param[in] residuals          measured - modelled per data point [policy units], in time order
/// \param[in] margin             factor on the largest error, finite, > 0 (default 1)
/// \param[in] held_back_fraction share of the log, at its end, held back, in [0, 0.9]
/// \return the thresholds (gains zero) and rates; an error naming the component for NaN/Inf,
///         mixed +Inf, a dead channel, or a log with fewer than 2 fit data points
template <int N>
[[nodiscard]] Expected<TunedThresholds<N>> tune_max_error(
    const std::vector<Eigen::Matrix<double, N, 1>>& residuals,
    double margin = 1.0,
    double held_back_fraction = 0.3) {
  if (!std::isfinite(margin) || !(margin > 0.0)) {
    return make_error(Errc::invalid_argument, "tune_max_error: margin must be finite and > 0");
  }
  auto log = detail::tuning_check<N>("tune_max_error", residuals, held_back_fraction);
  if (!log) {
    return log.error();
  }
  TunedThresholds<N> t;
  t.velocity_gain.setZero();
  t.acceleration_gain.setZero();
  for (int i = 0; i < N; ++i) {
    if (!log->monitored[static_cast<std::size_t>(i)]) {
      t.threshold(i) = std::numeric_limits<double>::infinity();
      continue;
    }
    double m = 0.0;
    for (std::size_t k = 0; k < log->fit; ++k) {
      m = std::max(m, std::abs(residuals[k](i)));
    }
    t.threshold(i) = margin * m;
  }
  detail::tuning_finish(residuals, *log, held_back_fraction, t, nullptr, nullptr);
  return t;
}

/// \brief Thresholds for a target false-alarm rate per data point, from order statistics.
///
/// The rate is split evenly over the K monitored components (`false_alarm_rate / K` each; by the
/// union bound the rate per data point is then at most `false_alarm_rate`, whatever the
/// correlation between components). Each threshold is the order statistic of the fit part's
/// |residual| that is, with probability at least `confidence`, at or above the component's
/// `1 - false_alarm_rate / K` quantile: distribution-free, it assumes only that the data points
/// are exchangeable (independent, identically distributed), which averaging makes more nearly
/// true but a log with slow drift is not. So the expected rate is at most the target (slightly
/// below it, by the confidence margin).
/// \tparam N number of measurement components
/// \param[in] residuals          measured - modelled per data point [policy units], in time order
/// \param[in] false_alarm_rate   target false alarms per data point over all components, (0, 1)
/// \param[in] held_back_fraction share of the log, at its end, held back, in [0, 0.9]
/// \param[in] confidence         probability that each threshold is at or above its quantile,
///                               (0, 1) (default 0.95)
/// \return the thresholds (gains zero) and rates; `too_few_samples` with the length needed when
///         the fit part is too short for the rate asked (it needs about
///         `K * ln(1 / (1 - confidence)) / false_alarm_rate` data points), else as
///         `tune_max_error`
template <int N>
[[nodiscard]] Expected<TunedThresholds<N>> tune_quantile(
    const std::vector<Eigen::Matrix<double, N, 1>>& residuals,
    double false_alarm_rate,
    double held_back_fraction = 0.3,
    double confidence = 0.95) {
  const std::string who = "tune_quantile";
  if (auto ok = detail::tuning_rate_check(who, false_alarm_rate, confidence); !ok) {
    return ok.error();
  }
  auto log = detail::tuning_check<N>("tune_quantile", residuals, held_back_fraction);
  if (!log) {
    return log.error();
  }
  const double per = false_alarm_rate / static_cast<double>(log->monitored_count);
  TunedThresholds<N> t;
  t.velocity_gain.setZero();
  t.acceleration_gain.setZero();
  std::vector<double> a(log->fit);
  for (int i = 0; i < N; ++i) {
    if (!log->monitored[static_cast<std::size_t>(i)]) {
      t.threshold(i) = std::numeric_limits<double>::infinity();
      continue;
    }
    for (std::size_t k = 0; k < log->fit; ++k) {
      a[k] = std::abs(residuals[k](i));
    }
    auto q = detail::tuning_upper_quantile(a, per, confidence, who, false_alarm_rate,
                                           log->monitored_count, held_back_fraction);
    if (!q) {
      return q.error();
    }
    if (!(*q > 0.0)) {
      return make_error(Errc::degenerate, who + ": component " + std::to_string(i) +
                                              " is exactly 0 in most data points; its quantile "
                                              "is 0, which no detector accepts");
    }
    t.threshold(i) = *q;
  }
  detail::tuning_finish(residuals, *log, held_back_fraction, t, nullptr, nullptr);
  return t;
}

/// \brief A band that grows with the commanded speed and acceleration, for a target false-alarm
/// rate: `threshold + velocity_gain * |q̇| + acceleration_gain * |q̈|` per component.
///
/// Fit, per monitored component, on the fit part:
///   1. the shape: least squares of |r| on `c0 + c1 |q̇| + c2 |q̈|` with `c1, c2 >= 0` and
///      `c0 > 0` (every subset of the two gains is solved, the feasible one with the smallest
///      residual sum of squares is kept; a regressor that never varies is left out). This is the
///      mean |residual| as the motion grows, the model the thesis' observation suggests (its
///      largest errors came while the arm accelerated);
///   2. the scale: the residuals divided by the shape are treated as exchangeable, and the
///      scale is their order-statistic upper bound on the `1 - false_alarm_rate / K` quantile
///      (as `tune_quantile`); the band is the shape times that scale.
/// So the gains are >= 0 and the band keeps the shape's proportions.
/// \tparam N number of measurement components
/// \param[in] residuals          measured - modelled per data point [policy units], in time order
/// \param[in] speed              per data point, the largest commanded |q̇| [rad/s], finite, >= 0
/// \param[in] accel              per data point, the largest commanded |q̈| [rad/s²], finite,
///                               >= 0
/// \param[in] false_alarm_rate   target false alarms per data point over all components, (0, 1)
/// \param[in] held_back_fraction share of the log, at its end, held back, in [0, 0.9]
/// \param[in] confidence         as `tune_quantile` (default 0.95)
/// \return the thresholds, gains and rates; errors as `tune_quantile`, and `invalid_argument`
///         when `speed` or `accel` has the wrong length or a NaN/negative entry
template <int N>
[[nodiscard]] Expected<TunedThresholds<N>> tune_motion_band(
    const std::vector<Eigen::Matrix<double, N, 1>>& residuals,
    const std::vector<double>& speed,
    const std::vector<double>& accel,
    double false_alarm_rate,
    double held_back_fraction = 0.3,
    double confidence = 0.95) {
  const std::string who = "tune_motion_band";
  if (auto ok = detail::tuning_rate_check(who, false_alarm_rate, confidence); !ok) {
    return ok.error();
  }
  if (speed.size() != residuals.size() || accel.size() != residuals.size()) {
    return make_error(Errc::invalid_argument,
                      who + ": give one speed and one acceleration per data point (" +
                          std::to_string(residuals.size()) + " residuals, " +
                          std::to_string(speed.size()) + " speeds, " +
                          std::to_string(accel.size()) + " accelerations)");
  }
  for (std::size_t k = 0; k < speed.size(); ++k) {
    if (!std::isfinite(speed[k]) || speed[k] < 0.0 || !std::isfinite(accel[k]) || accel[k] < 0.0) {
      return make_error(Errc::invalid_argument,
                        who + ": speed and acceleration at data point " + std::to_string(k) +
                            " must be finite and >= 0 (the largest commanded |qd|, |qdd|)");
    }
  }
  auto log = detail::tuning_check<N>("tune_motion_band", residuals, held_back_fraction);
  if (!log) {
    return log.error();
  }
  const std::size_t n = log->fit;
  const double per = false_alarm_rate / static_cast<double>(log->monitored_count);
  // Regressors scaled to unit largest value, so that the normal equations are well balanced.
  double smax = 0.0;
  double amax = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    smax = std::max(smax, speed[k]);
    amax = std::max(amax, accel[k]);
  }
  TunedThresholds<N> t;
  std::vector<double> z(n);
  for (int i = 0; i < N; ++i) {
    if (!log->monitored[static_cast<std::size_t>(i)]) {
      t.threshold(i) = std::numeric_limits<double>::infinity();
      t.velocity_gain(i) = 0.0;
      t.acceleration_gain(i) = 0.0;
      continue;
    }
    // Normal equations of |r| on [1, s/smax, a/amax].
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    double yy = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d x(1.0, smax > 0.0 ? speed[k] / smax : 0.0,
                              amax > 0.0 ? accel[k] / amax : 0.0);
      const double y = std::abs(residuals[k](i));
      G += x * x.transpose();
      h += y * x;
      yy += y * y;
    }
    Eigen::Vector3d best(h(0) / G(0, 0), 0.0, 0.0);
    double best_sse = yy - best.dot(h);
    for (int mask = 1; mask < 4; ++mask) {
      const bool use_s = (mask & 1) != 0 && smax > 0.0;
      const bool use_a = (mask & 2) != 0 && amax > 0.0;
      if ((((mask & 1) != 0) && !use_s) || (((mask & 2) != 0) && !use_a)) {
        continue;
      }
      int idx[3] = {0, 0, 0};
      int m = 0;
      idx[m++] = 0;
      if (use_s) {
        idx[m++] = 1;
      }
      if (use_a) {
        idx[m++] = 2;
      }
      Eigen::Matrix3d Gs = Eigen::Matrix3d::Identity();
      Eigen::Vector3d hs = Eigen::Vector3d::Zero();
      for (int r = 0; r < m; ++r) {
        hs(r) = h(idx[r]);
        for (int c = 0; c < m; ++c) {
          Gs(r, c) = G(idx[r], idx[c]);
        }
      }
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(Gs);
      if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) {
        continue;  // a regressor that is (nearly) constant or collinear with another
      }
      const Eigen::Vector3d cs = ldlt.solve(hs);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int r = 0; r < m; ++r) {
        c(idx[r]) = cs(r);
      }
      if (!(c(0) > 0.0) || c(1) < 0.0 || c(2) < 0.0 || !c.allFinite()) {
        continue;
      }
      const double sse = yy - 2.0 * c.dot(h) + c.dot(G * c);
      if (sse < best_sse) {
        best_sse = sse;
        best = c;
      }
    }
    const double c0 = best(0);
    const double c1 = smax > 0.0 ? best(1) / smax : 0.0;
    const double c2 = amax > 0.0 ? best(2) / amax : 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      z[k] = std::abs(residuals[k](i)) / (c0 + c1 * speed[k] + c2 * accel[k]);
    }
    auto q = detail::tuning_upper_quantile(z, per, confidence, who, false_alarm_rate,
                                           log->monitored_count, held_back_fraction);
    if (!q) {
      return q.error();
    }
    if (!(*q > 0.0)) {
      return make_error(Errc::degenerate, who + ": component " + std::to_string(i) +
                                              " is exactly 0 in most data points; its band "
                                              "would be 0, which no detector accepts");
    }
    t.threshold(i) = *q * c0;
    t.velocity_gain(i) = *q * c1;
    t.acceleration_gain(i) = *q * c2;
  }
  detail::tuning_finish(residuals, *log, held_back_fraction, t, &speed, &accel);
  return t;
}

}  // namespace forcesense
