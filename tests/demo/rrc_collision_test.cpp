// The main demo's done-when figures (examples/rrc_collision) on a smaller scenario with a fixed
// seed: calibration within tolerance, no false alarm on free motion with the tuned thresholds,
// every promised collision detected, every fault stopped, the same numbers for the same seed.
#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include <forcesense/core/units.hpp>

#include "demo.hpp"
#include "report.hpp"
#include "support/catch.hpp"

namespace {

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

// A smaller scenario than the program's (CTest also runs this in the sanitizer build): the
// calibration and the threshold-tuning free motion keep their length (the tolerances need it:
// joint 5 sees only ~3.5 counts of the known load, and thresholds from a short free motion miss
// the larger errors of other moves), the check, collision and fault runs are shorter.
rrc_demo::Options small(std::uint64_t seed) {
  rrc_demo::Options o;
  o.seed = seed;
  o.check_moves = 12;
  o.collision_moves = 20;
  o.fault_moves = 5;
  return o;
}

const rrc_demo::Result& result() {
  static const rrc_demo::Result r = rrc_demo::run(small(20261215));
  return r;
}

}  // namespace

// One run of the demo, eight checks, in one test case: CTest runs every test case in a process of
// its own, so eight test cases ran the demo eight times.
TEST_CASE("the collision demo: calibration, model, thresholds, collisions, faults, detectability",
          "[demo][calibration][model][thresholds][collisions][faults][detectability]") {
  SECTION("calibration recovers every trusted gain within 1 % and offset within 0.5 N m") {
    const auto& r = result();
    REQUIRE(r.calibration.size() == 7);
    int trusted = 0;
    for (const auto& c : r.calibration) {
      if (c.joint == 7) {
        continue;  // not calibrated, as in the thesis
      }
      INFO("joint " << c.joint << ": gain " << c.gain_est << " vs " << c.gain_true << ", offset "
                    << c.offset_est << " vs " << c.offset_true << "; " << c.message);
      if (c.trusted()) {
        ++trusted;
        CHECK_THAT(c.gain_est, WithinRel(c.gain_true, 0.01));
        CHECK_THAT(c.offset_est, WithinAbs(c.offset_true, 0.5));
      }
      if (c.ls_trusted) {
        CHECK_THAT(c.ls_gain, WithinRel(c.gain_true, 0.01));
        CHECK_THAT(c.ls_offset, WithinAbs(c.offset_true, 0.5));
      }
    }
    CHECK(trusted == 6);  // the simulated procedure is good enough to trust every joint
    // The two sweep directions differ by twice the friction: joint 1's is the largest.
    CHECK(r.calibration[0].friction_est > r.calibration[4].friction_est);
  }
  SECTION("the gravity model matches the calibrated readings at rest in both configurations") {
    const auto& r = result();
    REQUIRE(r.model_check.size() == 2);
    for (const auto& m : r.model_check) {
      for (int i = 0; i < 6; ++i) {
        CHECK_THAT(m.measured(i), WithinAbs(m.model(i), 0.1));
      }
    }
    // Joint 1 carries the arm's weight in the first configuration (about 215 N m).
    CHECK(std::abs(r.model_check[0].model(0)) > 100.0);
    // Free motion: the quasi-static model's error is far larger moving than at rest.
    for (int i = 0; i < 6; ++i) {
      CHECK(r.free_motion.accelerating(i) > 1.5 * r.free_motion.rest(i));
    }
  }
  SECTION("the tuned thresholds give no false alarm on an independent free motion") {
    const auto& r = result();
    REQUIRE(r.tuning.error.empty());
    REQUIRE(r.tuning.check_duration_s > 30.0);
    CHECK(r.tuning.check_false_alarms_thesis == 0);
    CHECK(r.tuning.check_false_alarms_best == 0);
    for (int i = 0; i < 6; ++i) {
      CHECK(r.thresholds(i) > 0.0);
      CHECK(std::isfinite(r.thresholds(i)));
    }
    CHECK(std::isinf(r.thresholds(6)));
  }
  SECTION("every promised collision is detected and the collision run has no false alarm") {
    const auto& r = result();
    REQUIRE(r.detectors.size() == 2);
    for (const auto& d : r.detectors) {
      INFO(d.name << ": " << d.eligible_detected << " of " << d.eligible << " promised detected");
      CHECK(d.injected == static_cast<int>(r.collisions.size()));
      CHECK(d.eligible > 0);
      CHECK(d.eligible_detected == d.eligible);
      CHECK(d.detected + static_cast<int>(d.missed.size()) == d.injected);
      CHECK(d.false_alarms == 0);
    }
  }
  SECTION("every injected fault stops the arm") {
    const auto& r = result();
    REQUIRE(r.faults.size() >= 7);
    std::set<int> kinds;
    for (const auto& f : r.faults) {
      INFO(forcesense::sim::to_string(f.fault.kind) << " at " << f.fault.start_s << " s");
      CHECK(f.stopped);
      // A drift stops when it crosses the band: within the first half of its window here.
      CHECK(f.latency_s < (f.fault.kind == forcesense::sim::FaultKind::bias_drift
                               ? 0.5 * (f.fault.end_s - f.fault.start_s) + 0.25
                               : 0.5));
      kinds.insert(static_cast<int>(f.fault.kind));
    }
    CHECK(kinds.size() == static_cast<std::size_t>(forcesense::sim::fault_kind_count));
  }
  SECTION("no collision during or shortly after a fault is lost") {
    const auto& r = result();
    REQUIRE(r.faults.size() >= 7);
    REQUIRE(r.fault_collisions.size() == 2 * r.faults.size());
    int lost = 0;
    for (const auto& f : r.faults) {
      INFO(forcesense::sim::to_string(f.fault.kind) << " at " << f.fault.start_s << " s");
      REQUIRE(f.during >= 0);
      REQUIRE(f.after >= 0);
      const auto& during = r.fault_collisions[static_cast<std::size_t>(f.during)];
      const auto& after = r.fault_collisions[static_cast<std::size_t>(f.after)];
      // The ground truth is where it says: one onset inside the window, one after it.
      CHECK(during.start_s >= f.fault.start_s);
      CHECK(during.start_s < f.fault.end_s);
      CHECK(after.start_s >= f.fault.end_s);
      CHECK(after.start_s < f.fault.end_s + 2.0);
      // During: a stop verdict (the fault's or the collision's) while it pushes, never only ok.
      CHECK(f.during_stopped);
      CHECK(f.during_latency_s <= during.end_s - during.start_s + 0.25);
      // After: the recovered detector sees it as a collision.
      CHECK(f.after_detected);
      lost += f.lost();
    }
    CHECK(lost == 0);
    int summary_lost = 0;
    int injected = 0;
    for (const auto& k : rrc_demo::summarise(r.faults)) {
      summary_lost += k.lost;
      injected += k.injected;
      CHECK(k.injected >= 1);
      CHECK(k.stopped == k.injected);
      CHECK(k.during_stopped == k.during);
      CHECK(k.after_detected == k.after);
    }
    CHECK(summary_lost == 0);
    CHECK(injected == static_cast<int>(r.faults.size()));
  }
  SECTION("no ok verdict is computed from faulty samples once a fault is detectable") {
    const auto& r = result();
    REQUIRE(!r.faults.empty());
    using forcesense::sim::FaultKind;
    for (const auto& f : r.faults) {
      INFO(forcesense::sim::to_string(f.fault.kind)
           << " at " << f.fault.start_s << " s: " << f.ok_on_faulty << " ok from faulty data, "
           << f.ok_after_stop << " after the stop");
      // After the fault's first stop, never an ok on its samples.
      CHECK(f.ok_after_stop == 0);
      switch (f.fault.kind) {
        case FaultKind::stuck:
          // A stuck channel looks like a quiet one for 20 samples (two data points).
          CHECK(f.ok_on_faulty <= 2);
          break;
        case FaultKind::bias_drift:
          // A drift inside the band cannot be told from model error.
          CHECK(f.ok_on_faulty <= 10);
          break;
        default:
          // Lost, late, NaN, saturated samples are flagged one by one; a spike fires at once.
          CHECK(f.ok_on_faulty == 0);
          CHECK(f.during_ok_on_faulty == 0);
          break;
      }
    }
  }
  SECTION("the largest undetected force at the flange is finite along x, y and z") {
    const auto& r = result();
    const auto& d = r.detectability;
    CHECK(d.x > 0.0);
    CHECK(d.y > 0.0);
    CHECK(d.z > 0.0);
    CHECK(std::isfinite(d.worst));
    CHECK(d.worst >= std::max({d.x, d.y, d.z}));
    CHECK(!d.map.empty());
  }
}

// Seeds of the small scenario where re-arming the detector at once, right after a collision
// verdict, gave an ok on a drifting channel after that drift had stopped the arm (model error
// pulled the residual back under the band for one data point).
TEST_CASE("a fault that stopped the arm reads ok on none of its samples, whatever the seed",
          "[demo][faults]") {
#if defined(FORCESENSE_SANITIZED)
  const std::uint64_t seeds[] = {32};
#else
  const std::uint64_t seeds[] = {32, 36, 37};
#endif
  for (const std::uint64_t seed : seeds) {
    const auto r = rrc_demo::run(small(seed));
    REQUIRE(r.faults.size() >= 7);
    for (const auto& f : r.faults) {
      INFO("seed " << seed << ": " << forcesense::sim::to_string(f.fault.kind) << " at "
                   << f.fault.start_s << " s, " << f.ok_after_stop << " ok after its stop");
      CHECK(f.stopped);
      CHECK(f.ok_after_stop == 0);
      CHECK(f.lost() == 0);
    }
  }
}

TEST_CASE("the same seed gives the same JSON and another seed different numbers",
          "[demo][determinism]") {
  rrc_demo::Options o = small(3);
  o.free_moves = 10;
  o.check_moves = 3;
  o.collision_moves = 4;
  o.fault_moves = 3;
  o.rest_samples = 3000;
  o.sweep_speed = 0.8;
  const std::string a = rrc_demo::json_report(rrc_demo::run(o));
  const std::string b = rrc_demo::json_report(rrc_demo::run(o));
  o.seed = 4;
  const std::string c = rrc_demo::json_report(rrc_demo::run(o));
  CHECK(a == b);
  CHECK(a != c);
  CHECK(a.front() == '{');
  CHECK(a.back() == '}');
}
