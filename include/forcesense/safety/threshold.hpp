/// \file
/// \brief `ThresholdMonitor<S>`: two-level limits (contact, limit exceeded) per component and on
/// the force and moment norms, at the sensor or moved to a known contact point, with limit
/// profiles switched per task step.
///
/// The two levels are the lower and upper collision thresholds users of commercial arms know
/// (libfranka): between the lower and the upper limit the verdict is `contact` (reported; it
/// clears when every value drops below its lower limit minus the hysteresis); above an upper limit
/// it is `collision` ("limit exceeded"), latched until `acknowledge()`, which refuses while any
/// value is still above its lower limit. Nothing re-arms or clears by itself.
///
/// \code
///   forcesense::ThresholdProfile<forcesense::Vector6> step;   // the cabinet demo: 4 lbf
///   step.force_lower = forcesense::units::from_lbf(1.0);
///   step.force_upper = forcesense::units::from_lbf(4.0);
///   auto monitor = forcesense::ThresholdMonitor<Wrist>::make(wrist, {{step}});   // setup
///   const auto d = monitor->update(forcesense::isolate(wrist, state, sample, payload, bias),
///                                  sample.stamp);                              // per cycle
///   if (d.stop()) { stop_arm(); }
/// \endcode
/// Source: thesis sections 5.3 and 6.3.4 (the cabinet demo stops above 4 lbf in every step,
/// shared/data/thesis/cabinet_demo.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/verdict.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief The limits of one task step.
///
/// A component (or norm) with both limits +Inf is not monitored; otherwise
/// `0 < lower < upper < Inf`. The norms are used for six-component measurements only
/// ([fx fy fz nx ny nz]: force norm of the first three, moment norm of the last three).
/// \tparam M the policy's `Measurement` type
template <class M>
struct ThresholdProfile {
  M lower = M::Constant(std::numeric_limits<double>::infinity());  ///< contact level per
                                                                   ///< component [policy units]
  M upper = M::Constant(std::numeric_limits<double>::infinity());  ///< limit per component
  double force_lower = std::numeric_limits<double>::infinity();    ///< contact level, |f| [N]
  double force_upper = std::numeric_limits<double>::infinity();    ///< limit, |f| [N]
  double moment_lower = std::numeric_limits<double>::infinity();   ///< contact level, |n| [N·m]
  double moment_upper = std::numeric_limits<double>::infinity();   ///< limit, |n| [N·m]
  /// Contact clears below `lower * (1 - hysteresis)`; in (0, 1).
  double hysteresis = 0.1;
  /// Point the wrench is moved to before the limits apply, in the sensor frame [m] (the moment
  /// becomes the moment about that point: `n - p x f`); six-component measurements only.
  Vector3 point = Vector3::Zero();
};

/// \brief Ratings a profile must stay within (beyond the sensor's own range, which `make()`
/// reads from the policy).
/// \tparam M the policy's `Measurement` type
template <class M>
struct ThresholdRatings {
  M component = M::Constant(std::numeric_limits<double>::infinity());  ///< largest allowed upper
                                                                       ///< limit per component
  double force = std::numeric_limits<double>::infinity();   ///< largest allowed force limit [N]
  double moment = std::numeric_limits<double>::infinity();  ///< largest allowed moment limit
};

namespace detail {

/// Empty when `lower`/`upper` are a valid pair (both +Inf, or 0 < lower < upper < Inf).
inline std::string check_limit_pair(double lower,
                                    double upper,
                                    double rating,
                                    const std::string& what) {
  const double inf = std::numeric_limits<double>::infinity();
  if (lower == inf && upper == inf) {
    return {};
  }
  if (!std::isfinite(lower) || !std::isfinite(upper)) {
    return what + ": lower and upper limits must both be finite (or both +Inf: not monitored)";
  }
  if (!(lower > 0.0) || !(lower < upper)) {
    return what + ": need 0 < lower < upper (lower " + std::to_string(lower) + ", upper " +
           std::to_string(upper) + "); with lower == upper a contact is never reported";
  }
  if (!(upper <= rating)) {
    return what + ": upper limit " + std::to_string(upper) + " is beyond the rating " +
           std::to_string(rating) + " (sensor range or robot rating)";
  }
  return {};
}

}  // namespace detail

/// \brief Two-level threshold monitor over the isolated measurement of sensor policy `S`.
///
/// Invariants: every profile passed `make()`'s checks; `step()` indexes a profile; a latched
/// limit stays latched until `acknowledge()` succeeds.
/// \tparam S the sensor policy (`ForceSensor`)
template <class S>
class ThresholdMonitor {
 public:
  using Measurement = typename S::Measurement;  ///< the policy's measurement
  static constexpr int size = S::size;          ///< its length
  static constexpr bool wrench = size == 6;     ///< norms and contact point apply
  /// Components that can fire: the measurement, then the force norm and the moment norm.
  static constexpr int channels = size + 2;
  using Result = Decision<channels>;  ///< the per-cycle result

  /// \brief Builds a monitor from one profile per task step, checking each.
  /// \param[in] sensor   the policy (its `range()` bounds the upper limits)
  /// \param[in] profiles one per task step, at least one; step 0 is active at first
  /// \param[in] ratings  robot ratings the upper limits must stay within
  /// \return the monitor, or an error naming the step, the component and the numbers
  static Expected<ThresholdMonitor> make(const S& sensor,
                                         std::vector<ThresholdProfile<Measurement>> profiles,
                                         const ThresholdRatings<Measurement>& ratings = {}) {
    if (profiles.empty()) {
      return make_error(Errc::invalid_argument, "threshold monitor: give at least one profile");
    }
    Measurement range = Measurement::Constant(std::numeric_limits<double>::infinity());
    if constexpr (requires {
                    { sensor.range() } -> std::convertible_to<double>;
                  }) {
      range.setConstant(sensor.range());
    } else if constexpr (requires { sensor.range(); }) {
      range = sensor.range();
    }
    if (ratings.component.hasNaN() || std::isnan(ratings.force) || std::isnan(ratings.moment)) {
      return make_error(Errc::not_finite, "threshold monitor: a rating is NaN");
    }
    for (std::size_t k = 0; k < profiles.size(); ++k) {
      const auto& p = profiles[k];
      const std::string step = "threshold monitor, step " + std::to_string(k);
      if (!(p.hysteresis > 0.0) || !(p.hysteresis < 1.0)) {
        return make_error(Errc::invalid_argument,
                          step + ": hysteresis must be in (0, 1) (a fraction of the lower limit)");
      }
      if (!p.point.allFinite() || (!wrench && !p.point.isZero(0.0))) {
        return make_error(Errc::invalid_argument,
                          step +
                              ": contact point must be finite, and zero unless the measurement "
                              "is a six-axis wrench");
      }
      bool any = false;
      for (Eigen::Index i = 0; i < size; ++i) {
        const double rating = std::min(range(i), ratings.component(i));
        auto msg = detail::check_limit_pair(p.lower(i), p.upper(i), rating,
                                            step + ", component " + std::to_string(i));
        if (!msg.empty()) {
          return make_error(Errc::invalid_argument, std::move(msg));
        }
        any = any || std::isfinite(p.upper(i));
      }
      if constexpr (wrench) {
        const double f_range = std::min({range(0), range(1), range(2), ratings.force});
        const double n_range = std::min({range(3), range(4), range(5), ratings.moment});
        auto msg =
            detail::check_limit_pair(p.force_lower, p.force_upper, f_range, step + ", force norm");
        if (msg.empty()) {
          msg = detail::check_limit_pair(p.moment_lower, p.moment_upper, n_range,
                                         step + ", moment norm");
        }
        if (!msg.empty()) {
          return make_error(Errc::invalid_argument, std::move(msg));
        }
        any = any || std::isfinite(p.force_upper) || std::isfinite(p.moment_upper);
      } else if (std::isfinite(p.force_upper) || std::isfinite(p.moment_upper) ||
                 std::isfinite(p.force_lower) || std::isfinite(p.moment_lower)) {
        return make_error(Errc::invalid_argument,
                          step + ": force and moment norms apply to six-axis wrenches only");
      }
      if (!any) {
        return make_error(Errc::invalid_argument, step + ": no limit is set");
      }
    }
    ThresholdMonitor m;
    m.profiles_ = std::move(profiles);
    return m;
  }

  /// \brief Switches to the limits of task step `step`; a latched limit stays latched.
  /// \param[in] step index of the profile given to `make()`
  /// \return true; false (nothing changed) when `step` is out of range
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool select(std::size_t step) noexcept {
    if (step >= profiles_.size()) {
      return false;
    }
    step_ = step;
    return true;
  }

  /// \brief The active step.
  [[nodiscard]] std::size_t step() const noexcept { return step_; }

  /// \brief True while a limit is latched.
  [[nodiscard]] bool latched() const noexcept { return latched_; }

  /// \brief Checks one isolated reading against the active profile.
  ///
  /// `sensor_fault` (every figure NaN, the latch and the contact state unchanged) when the
  /// reading is not ok or `stamp` is not finite, or when a channel overflows the double range
  /// (`not_finite`: the moment moved to the contact point or a norm of a finite but huge reading).
  /// Otherwise `collision` while a limit is latched (latched when any value passes its upper
  /// limit), else `contact` while in contact (entered when a value passes its lower limit, left
  /// when every value is below its lower limit times `1 - hysteresis`), else `ok`. `fired` marks
  /// the channels above their lower limit; `ratio` is the largest |value| / upper limit. \param[in]
  /// external this cycle's `isolate()` result [policy units, sensor frame] \param[in] stamp    the
  /// sample's time stamp [s] \return the decision \note Real-time: noexcept, no allocation.
  [[nodiscard]] Result update(const Isolated<Measurement>& external, double stamp) noexcept {
    Result r;
    r.health = external.health;
    r.stamp = stamp;
    r.latest = stamp;
    r.fresh = true;
    if (!std::isfinite(stamp)) {
      r.health.set(HealthFlag::not_finite);
    }
    if (!r.health.ok() || !external.value.allFinite()) {
      r.health.set(HealthFlag::invalid_input);
      last_valid_ = false;
      return r;
    }
    const auto& p = profiles_[step_];
    Eigen::Matrix<double, channels, 1> v;
    Eigen::Matrix<double, channels, 1> lower;
    Eigen::Matrix<double, channels, 1> upper;
    Measurement m = external.value;
    if constexpr (wrench) {
      const Vector3 f = m.template head<3>();
      m.template tail<3>() -= p.point.cross(f);
    }
    v.template head<size>() = m.cwiseAbs();
    lower.template head<size>() = p.lower;
    upper.template head<size>() = p.upper;
    if constexpr (wrench) {
      v(size) = m.template head<3>().norm();
      v(size + 1) = m.template tail<3>().norm();
    } else {
      v(size) = 0.0;
      v(size + 1) = 0.0;
    }
    if (!v.allFinite()) {
      // Finite but huge readings can overflow the moved moment or a norm (n - p x f, |f|): a
      // channel that cannot be computed is a fault, never a NaN that passes every limit.
      r.health.set(HealthFlag::not_finite);
      last_valid_ = false;
      return r;
    }
    lower(size) = p.force_lower;
    upper(size) = p.force_upper;
    lower(size + 1) = p.moment_lower;
    upper(size + 1) = p.moment_upper;
    bool above_upper = false;
    bool above_lower = false;
    bool all_clear = true;
    bool all_below_lower = true;
    r.ratio = 0.0;
    for (int i = 0; i < channels; ++i) {
      const double ratio = v(i) / upper(i);
      if (ratio > r.ratio || r.worst < 0) {
        r.ratio = ratio;
        r.worst = i;
      }
      above_upper = above_upper || v(i) > upper(i);
      if (v(i) > lower(i)) {
        above_lower = true;
        r.fired.set(static_cast<std::size_t>(i));
      }
      all_below_lower = all_below_lower && !(v(i) > lower(i));
      all_clear = all_clear && v(i) < lower(i) * (1.0 - p.hysteresis);
    }
    latched_ = latched_ || above_upper;
    if (above_lower) {
      contact_ = true;
    } else if (all_clear) {
      contact_ = false;
    }
    last_valid_ = true;
    last_below_lower_ = all_below_lower;
    r.verdict = latched_ ? Verdict::collision : (contact_ ? Verdict::contact : Verdict::ok);
    return r;
  }

  /// \brief Acknowledges a latched limit: clears it only if the last reading was valid and every
  /// value was at or below its lower limit.
  /// \return true when no limit is latched afterwards; false while it stays latched (the force
  ///         is still above the lower limit, or the last reading was a fault)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool acknowledge() noexcept {
    if (latched_ && last_valid_ && last_below_lower_) {
      latched_ = false;
    }
    return !latched_;
  }

 private:
  ThresholdMonitor() = default;

  std::vector<ThresholdProfile<Measurement>> profiles_;
  std::size_t step_ = 0;
  bool latched_ = false;
  bool contact_ = false;
  bool last_valid_ = false;
  bool last_below_lower_ = false;
};

}  // namespace forcesense
