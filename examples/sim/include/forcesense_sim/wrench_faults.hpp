/// \file
/// \brief The six-axis F/T samples on their way from the simulated sensor to the controller,
/// cycle by cycle: true contact pushes on the hand (ground truth), the injected faults of
/// faults.hpp (the same injector as the joint torque stream), and on arrival the checks a
/// controller makes before it trusts a sample, each naming what it found: the watchdog and the
/// sequence check (`StaleGuard`), the sample's age, a non-finite or saturated axis, and a stuck
/// axis (a reading repeated to the last bit: the sensor's noise never does that).
///
/// A push adds its force (sensor axes) to the reading: the rig's arm is kinematic, so a push
/// changes the wrench the sensor sees and nothing else. Lost samples never arrive; late ones
/// arrive `delay` after their time, and the controller takes every sample that has arrived by its
/// cycle (the newest last).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/sensors/concepts.hpp>
#include <forcesense/signal/filters.hpp>

#include "forcesense_sim/faults.hpp"

namespace forcesense::sim {

/// \brief A true contact push on the hand over [start, end) (ground truth).
struct Push {
  double start_s = 0.0;                    ///< onset [s]
  double end_s = 0.0;                      ///< release [s]
  Vector3 force_sensor = Vector3::Zero();  ///< force, sensor axes [N]
};

/// \brief Limits of the controller's checks on arrival.
struct WrenchLinkConfig {
  double max_gap = 0.005;  ///< watchdog: longest time without a new sample [s] (2.5 cycles)
  double max_age = 0.001;  ///< a sample taken longer ago than this at its cycle is late [s]
  int stuck_after = 3;     ///< samples with one axis repeated to the bit: stuck
};

/// \brief See the file comment.
class WrenchLink {
 public:
  using Sample = SensorSample<Vector6>;  ///< what the sensor and the controller exchange

  /// \brief A link with these faults and pushes.
  /// \param[in] faults the faults (axis 1..6 = fx, fy, fz, nx, ny, nz)
  /// \param[in] pushes the pushes
  /// \param[in] range  the sensor's per-axis range [N, N m]: the rails
  /// \param[in] config the checks' limits
  WrenchLink(std::vector<Fault> faults,
             std::vector<Push> pushes,
             const Vector6& range,
             const WrenchLinkConfig& config = {})
      : injector_(std::move(faults), range),
        pushes_(std::move(pushes)),
        range_(range),
        config_(config),
        guard_(*StaleGuard::make({0, config.max_gap})) {}

  /// \brief One cycle: the sample the sensor took now goes in; what the controller gets comes
  /// out.
  /// \param[in] taken the sensor's sample of this cycle (its stamp: the time it was taken)
  /// \param[in] now   the controller's cycle time [s]
  /// \return the newest sample that arrived by `now`, with the checks' flags (a watchdog stop: a
  ///         NaN sample flagged `stale`), or nothing when none arrived and the watchdog has not
  ///         yet run out (the controller holds its command)
  std::optional<Sample> receive(Sample taken, double now) {
    for (const Push& p : pushes_) {
      if (taken.stamp >= p.start_s && taken.stamp < p.end_s) {
        taken.value.head<3>() += p.force_sensor;
      }
    }
    const FaultEffect e = injector_.apply(taken.stamp, taken.value);
    if (!e.drop) {
      queue_.push_back({taken, taken.stamp + e.delay, e.fault});
    }
    cause_.clear();
    fault_ = -1;
    std::optional<Sample> out;
    HealthFlags flags;
    for (std::size_t k = 0; k < queue_.size();) {
      if (queue_[k].arrival > now) {
        ++k;
        continue;
      }
      Sample s = queue_[k].sample;
      fault_ = queue_[k].fault >= 0 ? queue_[k].fault : fault_;
      queue_.erase(queue_.begin() + static_cast<long>(k));
      check(s, now);
      flags.merge(s.status);
      out = s;
    }
    if (out) {
      out->status = flags;
      last_arrival_ = now;
      return out;
    }
    if (guard_.is_stale(now)) {
      Sample s;
      s.value.setConstant(std::numeric_limits<double>::quiet_NaN());
      s.stamp = now;
      s.status.set(HealthFlag::stale);
      name("stale: no sample for %.0f ms (watchdog)", 1e3 * (now - last_arrival_));
      return s;
    }
    return std::nullopt;
  }

  /// \brief What the checks found in this cycle's sample ("" when nothing).
  [[nodiscard]] const std::string& cause() const noexcept { return cause_; }

  /// \brief Index of the fault that altered a sample delivered this cycle, or -1.
  [[nodiscard]] int fault() const noexcept { return fault_; }

 private:
  struct InFlight {
    Sample sample;
    double arrival = 0.0;
    int fault = -1;
  };

  template <class... A>
  void name(const char* format, A... args) {
    if (cause_.empty()) {
      char buf[96];
      std::snprintf(buf, sizeof buf, format, args...);
      cause_ = buf;
    }
  }

  void check(Sample& s, double now) {
    const StaleCheck c = guard_.check(s.sequence, s.stamp);
    if (!c.ok()) {
      s.status.set(HealthFlag::stale);
      if (c.reason == StaleReason::sequence_gap) {
        name("stale: %u samples lost", c.lost);
      } else {
        name("stale: %s", std::string(forcesense::to_string(c.reason)).c_str());
      }
    }
    if (now - s.stamp > config_.max_age) {
      s.status.set(HealthFlag::stale);
      name("stale: a sample %.1f ms late", 1e3 * (now - s.stamp));
    }
    for (int i = 0; i < 6; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (!std::isfinite(s.value(i))) {
        s.status.set(HealthFlag::not_finite, i);
        name("not finite: axis %d reads NaN or Inf", i + 1);
      } else if (std::abs(s.value(i)) >= range_(i)) {
        s.status.set(HealthFlag::saturated, i);
        name("saturated: axis %d at its range", i + 1);
      }
      same_[u] = s.value(i) == last_(i) ? same_[u] + 1 : 1;
      if (same_[u] >= config_.stuck_after) {
        s.status.set(HealthFlag::device_fault, i);
        name("stuck: axis %d repeated %d samples", i + 1, same_[u]);
      }
    }
    last_ = s.value;
  }

  FaultInjector<Vector6> injector_;
  std::vector<Push> pushes_;
  Vector6 range_;
  WrenchLinkConfig config_;
  StaleGuard guard_;
  std::vector<InFlight> queue_;
  Vector6 last_ = Vector6::Constant(std::numeric_limits<double>::quiet_NaN());
  std::array<int, 6> same_{};
  double last_arrival_ = 0.0;
  std::string cause_;
  int fault_ = -1;
};

}  // namespace forcesense::sim
