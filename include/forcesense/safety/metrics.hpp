/// \file
/// \brief Evaluation of a collision detector against ground truth: injected (or hand-marked)
/// contact events and the detector's alarm times give detections, misses with their forces,
/// false alarms and their rate, and the detection latency (setup and offline code).
///
/// Matching rule: an alarm at time t detects event e when `start_e <= t <= end_e + grace`; the
/// first such alarm gives e's latency `t - start_e`. One alarm may detect several overlapping
/// events. An alarm that detects no event is a false alarm.
///
/// \code
///   const auto m = forcesense::evaluate_detections(events, alarms, 0.0, 600.0, 0.5);
///   if (!m) { std::puts(m.error().message.c_str()); return; }
///   std::printf("%zu of %zu detected, %.2f false alarms per minute\n", m->detected, m->injected,
///               m->false_alarms_per_minute);
/// \endcode
/// Source: the thesis' demonstration reports detections of hand-marked collisions ("6 of 8
/// detected, two missed while moving, small forces"; shared/data/thesis/rrc_collision_demo.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <forcesense/config.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>

namespace forcesense {

/// \brief One ground-truth contact: when, where and how hard.
struct TruthEvent {
  double start_s = 0.0;               ///< contact begins [s], same clock as the alarms
  double end_s = 0.0;                 ///< contact ends [s], >= start_s
  int body = 0;                       ///< body the contact is on (0 base .. dof+2 tool)
  Vector3 point = Vector3::Zero();    ///< contact point, in that body's frame [m]
  Vector3 force_n = Vector3::Zero();  ///< contact force (peak or nominal) [N, base axes]
};

/// \brief A ground-truth event that no alarm detected.
struct Missed {
  std::size_t event = 0;  ///< index into the truth list
  int body = 0;           ///< the event's body
  double force_n = 0.0;   ///< magnitude of its force [N]
  std::string reason;     ///< what the alarms did around it (the nearest alarms)
};

/// \brief Detection figures of one log.
///
/// Invariant: `detected + missed.size() == injected`.
struct DetectionMetrics {
  std::size_t injected = 0;      ///< ground-truth events
  std::size_t detected = 0;      ///< events with an alarm in [start, end + grace]
  std::vector<Missed> missed;    ///< the others, in truth order
  std::size_t false_alarms = 0;  ///< alarms that detect no event
  double false_alarms_per_minute =
      std::numeric_limits<double>::quiet_NaN();  ///< false alarms
                                                 ///< per minute of contact-free time (the log minus
                                                 ///< every [start, end + grace]); NaN when no
                                                 ///< contact-free time is left
  double latency_median_s = std::numeric_limits<double>::quiet_NaN();  ///< median over detected
                                                                       ///< events [s]; NaN if none
  double latency_max_s = std::numeric_limits<double>::quiet_NaN();     ///< largest [s]; NaN if none
};

namespace detail {}  // namespace detail

/// \brief Matches alarms to ground-truth events (see the file comment for the rule).
///
/// \param[in] truth        events sorted by `start_s`; each finite, `start_s <= end_s`, inside
///                         the log; finite point and force
/// \param[in] alarm_times_s alarm times [s], sorted ascending, finite, inside the log (a latched
///                         detector that is reset gives one alarm per latch)
/// \param[in] log_start_s  start of the log [s], finite
/// \param[in] log_end_s    end of the log [s], finite, > log_start_s
/// \param[in] grace_s      time after an event's end in which an alarm still counts for it [s]
///                         (the detector's averaging and debounce latency), finite, >= 0
/// \return the metrics; `invalid_argument` for unsorted input, an event or alarm outside the log
///         or a negative grace, `not_finite` for NaN/Inf, each naming the offending entry
[[nodiscard]] inline Expected<DetectionMetrics> evaluate_detections(
    const std::vector<TruthEvent>& truth,
    const std::vector<double>& alarm_times_s,
    double log_start_s,
    double log_end_s,
    double grace_s) {
  if (!std::isfinite(log_start_s) || !std::isfinite(log_end_s) || !std::isfinite(grace_s)) {
    return make_error(Errc::not_finite,
                      "evaluate_detections: log_start_s, log_end_s and grace_s must be finite");
  }
  if (!(log_end_s > log_start_s)) {
    return make_error(Errc::invalid_argument,
                      "evaluate_detections: log_end_s must be after log_start_s");
  }
  if (grace_s < 0.0) {
    return make_error(Errc::invalid_argument, "evaluate_detections: grace_s must be >= 0 [s]");
  }
  for (std::size_t e = 0; e < truth.size(); ++e) {
    const auto& ev = truth[e];
    const std::string which = "evaluate_detections: truth event " + std::to_string(e);
    if (!std::isfinite(ev.start_s) || !std::isfinite(ev.end_s) || !ev.point.allFinite() ||
        !ev.force_n.allFinite()) {
      return make_error(Errc::not_finite, which + " holds NaN or Inf (times, point or force)");
    }
    if (ev.end_s < ev.start_s) {
      return make_error(Errc::invalid_argument, which + " ends before it starts");
    }
    if (ev.start_s < log_start_s || ev.end_s > log_end_s) {
      return make_error(Errc::invalid_argument, which + " lies (partly) outside the log [" +
                                                    detail::format_number<10>(log_start_s) + ", " +
                                                    detail::format_number<10>(log_end_s) + "] s");
    }
    if (e > 0 && ev.start_s < truth[e - 1].start_s) {
      return make_error(
          Errc::invalid_argument,
          which + " starts before event " + std::to_string(e - 1) + ": sort the events by start_s");
    }
  }
  for (std::size_t a = 0; a < alarm_times_s.size(); ++a) {
    const double t = alarm_times_s[a];
    const std::string which = "evaluate_detections: alarm " + std::to_string(a);
    if (!std::isfinite(t)) {
      return make_error(Errc::not_finite, which + " is NaN or Inf");
    }
    if (t < log_start_s || t > log_end_s) {
      return make_error(Errc::invalid_argument,
                        which + " at " + detail::format_number<10>(t) + " s lies outside the log");
    }
    if (a > 0 && t < alarm_times_s[a - 1]) {
      return make_error(
          Errc::invalid_argument,
          which + " comes before alarm " + std::to_string(a - 1) + ": sort the alarm times");
    }
  }
  DetectionMetrics m;
  m.injected = truth.size();
  std::vector<bool> used(alarm_times_s.size(), false);
  std::vector<double> latency;
  latency.reserve(truth.size());
  for (std::size_t e = 0; e < truth.size(); ++e) {
    const auto& ev = truth[e];
    const double close = ev.end_s + grace_s;
    const auto first = std::lower_bound(alarm_times_s.begin(), alarm_times_s.end(), ev.start_s);
    const auto past = std::upper_bound(first, alarm_times_s.end(), close);
    for (auto it = first; it != past; ++it) {
      used[static_cast<std::size_t>(it - alarm_times_s.begin())] = true;
    }
    if (first != past) {
      ++m.detected;
      latency.push_back(*first - ev.start_s);
      continue;
    }
    Missed miss;
    miss.event = e;
    miss.body = ev.body;
    miss.force_n = ev.force_n.norm();
    miss.reason = "no alarm in [" + detail::format_number<10>(ev.start_s) + ", " +
                  detail::format_number<10>(close) + "] s";
    if (first != alarm_times_s.begin()) {
      miss.reason += "; last alarm before it " +
                     detail::format_number<10>(ev.start_s - *(first - 1)) + " s before its start";
    }
    if (past != alarm_times_s.end()) {
      miss.reason +=
          "; next alarm " + detail::format_number<10>(*past - close) + " s after the grace period";
    }
    if (alarm_times_s.empty()) {
      miss.reason += "; the log has no alarm at all";
    }
    m.missed.push_back(std::move(miss));
  }
  m.false_alarms = static_cast<std::size_t>(std::count(used.begin(), used.end(), false));
  // Contact-free time: the log minus the union of the event windows (clipped to the log).
  double covered = 0.0;
  double open_start = 0.0;
  double open_end = -std::numeric_limits<double>::infinity();
  for (const auto& ev : truth) {
    const double s = ev.start_s;
    const double e = std::min(ev.end_s + grace_s, log_end_s);
    if (s > open_end) {
      if (open_end > open_start) {
        covered += open_end - open_start;
      }
      open_start = s;
      open_end = e;
    } else {
      open_end = std::max(open_end, e);
    }
  }
  if (open_end > open_start) {
    covered += open_end - open_start;
  }
  const double free_s = (log_end_s - log_start_s) - covered;
  if (free_s > 0.0) {
    m.false_alarms_per_minute = static_cast<double>(m.false_alarms) / (free_s / 60.0);
  }
  if (!latency.empty()) {
    std::sort(latency.begin(), latency.end());
    const std::size_t n = latency.size();
    m.latency_median_s = n % 2 == 1 ? latency[n / 2] : 0.5 * (latency[n / 2 - 1] + latency[n / 2]);
    m.latency_max_s = latency.back();
  }
  return m;
}

}  // namespace forcesense
