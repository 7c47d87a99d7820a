// Detection metrics (safety/metrics.hpp) on hand-made logs: detections with their latencies, a
// miss with its force and reason, false alarms and their rate per contact-free minute, the window
// edges, overlapping events, empty logs, and every kind of bad input refused.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <forcesense/safety/metrics.hpp>

#include "support/catch.hpp"

namespace fs = forcesense;

namespace {

fs::TruthEvent event(double start, double end, int body, double fx) {
  fs::TruthEvent e;
  e.start_s = start;
  e.end_s = end;
  e.body = body;
  e.point = fs::Vector3(0.0, 0.0, 0.1);
  e.force_n = fs::Vector3(fx, 0.0, 0.0);
  return e;
}

}  // namespace

TEST_CASE("a hand-made log gives the hand-counted detections, misses, false alarms and latencies",
          "[safety][metrics]") {
  const std::vector<fs::TruthEvent> truth{event(10.0, 12.0, 5, 30.0), event(20.0, 21.0, 6, 12.0),
                                          event(30.0, 30.5, 7, 4.0), event(40.0, 45.0, 3, 50.0),
                                          event(44.0, 46.0, 4, 20.0)};
  // 5.0: false. 10.3: event 0 (0.3 s). 12.4: event 0 again, inside its grace. 20.9: event 1
  // (0.9 s). 21.6: after event 1's grace (21.5): false. 33.0: false (event 2 is missed).
  // 44.5: events 3 (4.5 s) and 4 (0.5 s), which overlap.
  const std::vector<double> alarms{5.0, 10.3, 12.4, 20.9, 21.6, 33.0, 44.5};
  const auto m = fs::evaluate_detections(truth, alarms, 0.0, 100.0, 0.5);
  REQUIRE(m.has_value());
  CHECK(m->injected == 5U);
  CHECK(m->detected == 4U);
  REQUIRE(m->missed.size() == 1U);
  CHECK(m->missed[0].event == 2U);
  CHECK(m->missed[0].body == 7);
  CHECK(m->missed[0].force_n == 4.0);
  INFO(m->missed[0].reason);
  CHECK(m->missed[0].reason.find("no alarm in [30, 31] s") != std::string::npos);
  CHECK(m->missed[0].reason.find("next alarm 2 s after") != std::string::npos);
  CHECK(m->false_alarms == 3U);
  // Latencies 0.3, 0.9, 4.5, 0.5: median (0.5 + 0.9) / 2, max 4.5.
  CHECK_THAT(m->latency_median_s, Catch::Matchers::WithinAbs(0.7, 1e-12));
  CHECK_THAT(m->latency_max_s, Catch::Matchers::WithinAbs(4.5, 1e-12));
  // Windows cover 2.5 + 1.5 + 1 + 6.5 = 11.5 s: 3 false alarms in 88.5 s.
  CHECK_THAT(m->false_alarms_per_minute, Catch::Matchers::WithinRel(3.0 / (88.5 / 60.0), 1e-12));
}

TEST_CASE("an alarm exactly at an event's start or at its end plus grace detects it",
          "[safety][metrics]") {
  const std::vector<fs::TruthEvent> truth{event(10.0, 11.0, 5, 1.0), event(20.0, 21.0, 5, 1.0)};
  const auto m = fs::evaluate_detections(truth, {10.0, 21.25}, 0.0, 60.0, 0.25);
  REQUIRE(m.has_value());
  CHECK(m->detected == 2U);
  CHECK(m->false_alarms == 0U);
  CHECK(m->latency_max_s == 1.25);
  CHECK(m->latency_median_s == 0.625);
  // Just outside: before the start, and after end + grace.
  const auto late = fs::evaluate_detections(truth, {9.999, 21.2500001}, 0.0, 60.0, 0.25);
  REQUIRE(late.has_value());
  CHECK(late->detected == 0U);
  CHECK(late->false_alarms == 2U);
  CHECK(late->missed.size() == 2U);
  CHECK(std::isnan(late->latency_median_s));
  CHECK(std::isnan(late->latency_max_s));
}

TEST_CASE("logs without events or without alarms", "[safety][metrics]") {
  const auto quiet = fs::evaluate_detections({}, {1.0, 2.0, 3.0}, 0.0, 120.0, 0.5);
  REQUIRE(quiet.has_value());
  CHECK(quiet->injected == 0U);
  CHECK(quiet->false_alarms == 3U);
  CHECK_THAT(quiet->false_alarms_per_minute, Catch::Matchers::WithinRel(1.5, 1e-12));
  const auto deaf = fs::evaluate_detections({event(1.0, 2.0, 3, 9.0)}, {}, 0.0, 60.0, 0.5);
  REQUIRE(deaf.has_value());
  CHECK(deaf->detected == 0U);
  REQUIRE(deaf->missed.size() == 1U);
  CHECK(deaf->missed[0].reason.find("no alarm at all") != std::string::npos);
  CHECK(deaf->false_alarms == 0U);
  CHECK(deaf->false_alarms_per_minute == 0.0);
  // An event window covering the whole log leaves no contact-free time: the rate is NaN.
  const auto full = fs::evaluate_detections({event(0.0, 10.0, 3, 9.0)}, {5.0}, 0.0, 10.0, 0.5);
  REQUIRE(full.has_value());
  CHECK(full->detected == 1U);
  CHECK(std::isnan(full->false_alarms_per_minute));
}

TEST_CASE("unsorted, NaN and out-of-log input is refused with the entry named",
          "[safety][metrics]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<fs::TruthEvent> truth{event(10.0, 11.0, 5, 1.0), event(20.0, 21.0, 5, 1.0)};
  const auto unsorted_alarms = fs::evaluate_detections(truth, {3.0, 2.0}, 0.0, 60.0, 0.5);
  CHECK(unsorted_alarms.code() == fs::Errc::invalid_argument);
  CHECK(unsorted_alarms.error().message.find("alarm 1") != std::string::npos);
  const auto nan_alarm = fs::evaluate_detections(truth, {1.0, nan}, 0.0, 60.0, 0.5);
  CHECK(nan_alarm.code() == fs::Errc::not_finite);
  CHECK(nan_alarm.error().message.find("alarm 1") != std::string::npos);
  const std::vector<fs::TruthEvent> backwards{truth[1], truth[0]};
  const auto unsorted_truth = fs::evaluate_detections(backwards, {}, 0.0, 60.0, 0.5);
  CHECK(unsorted_truth.code() == fs::Errc::invalid_argument);
  CHECK(unsorted_truth.error().message.find("truth event 1") != std::string::npos);
  auto bad = truth;
  bad[0].end_s = 9.0;
  CHECK(fs::evaluate_detections(bad, {}, 0.0, 60.0, 0.5).code() == fs::Errc::invalid_argument);
  bad = truth;
  bad[1].force_n.y() = nan;
  CHECK(fs::evaluate_detections(bad, {}, 0.0, 60.0, 0.5).code() == fs::Errc::not_finite);
  bad = truth;
  bad[0].start_s = nan;
  CHECK(fs::evaluate_detections(bad, {}, 0.0, 60.0, 0.5).code() == fs::Errc::not_finite);
  CHECK(fs::evaluate_detections(truth, {61.0}, 0.0, 60.0, 0.5).code() ==
        fs::Errc::invalid_argument);
  CHECK(fs::evaluate_detections(truth, {}, 0.0, 15.0, 0.5).code() == fs::Errc::invalid_argument);
  CHECK(fs::evaluate_detections(truth, {}, 0.0, 60.0, -0.1).code() == fs::Errc::invalid_argument);
  CHECK(fs::evaluate_detections(truth, {}, 60.0, 0.0, 0.5).code() == fs::Errc::invalid_argument);
  CHECK(fs::evaluate_detections(truth, {}, 0.0, nan, 0.5).code() == fs::Errc::not_finite);
}
