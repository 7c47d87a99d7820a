// The cabinet-door demo's fault mode (examples/cabinet_door/fault_trials.hpp): every fault kind
// injected on the F/T samples ends in a safe stop whose reason says what was found, and a true
// contact push during a fault never finds the task still running after it. Scored on the stop
// alone: the door need not open.
#include <set>
#include <string>

#include "fault_trials.hpp"
#include "support/catch.hpp"

namespace {

namespace sim = forcesense::sim;

const std::vector<door_demo::FaultTrial>& trials() {
  static const std::vector<door_demo::FaultTrial> t = door_demo::run_fault_trials(11);
  return t;
}

}  // namespace

// One run of the fault trials, two checks, in one test case (CTest runs every test case in a
// process of its own).
TEST_CASE("the door task stops on every fault on the wrench stream, with or without a contact push",
          "[demo][door][faults]") {
  SECTION("every fault kind on the wrench stream stops the door task with a reason naming it") {
    const auto& t = trials();
    REQUIRE(t.size() == 2 * static_cast<std::size_t>(sim::fault_kind_count));
    std::set<int> kinds;
    for (const auto& f : t) {
      INFO(sim::to_string(f.fault.kind)
           << (f.with_push ? " with a push" : "") << " at " << f.fault.start_s << " s: stopped "
           << f.stopped << " at " << f.stop_time << " s in " << f.stop_step << ": " << f.reason);
      CHECK(f.stopped);
      CHECK(f.stopped_in_window);
      CHECK(f.latency_s >= 0.0);
      if (!f.with_push) {
        // Alone, the stop is the fault's own, and its reason names it.
        CHECK(f.reason_names_fault);
        kinds.insert(static_cast<int>(f.fault.kind));
      }
    }
    CHECK(kinds.size() == static_cast<std::size_t>(sim::fault_kind_count));
  }
  SECTION("a contact push during a fault on the wrench stream never finds the task running on") {
    int pushes = 0;
    for (const auto& f : trials()) {
      if (!f.with_push) {
        continue;
      }
      ++pushes;
      INFO(sim::to_string(f.fault.kind)
           << " at " << f.fault.start_s << " s, push " << f.push.start_s << "-" << f.push.end_s
           << " s: stopped " << f.stopped << " at " << f.stop_time << " s: " << f.reason);
      CHECK(f.push.start_s >= f.fault.start_s);
      CHECK(f.push.end_s <= f.fault.end_s);
      CHECK(f.stopped_by_push_end);
    }
    CHECK(pushes == sim::fault_kind_count);
  }
}
