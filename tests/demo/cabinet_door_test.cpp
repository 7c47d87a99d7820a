// The cabinet-door demo's done-when figures (examples/cabinet_door) on fewer trials with a fixed
// seed: the success rate, a force over the limit stopping in its cycle, a reason for every stop,
// the hinge fits, and the same results for the same seed.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <forcesense/core/units.hpp>

// tests/demo also sees the collision demo's demo.hpp: name this one by its path.
#include "../../examples/cabinet_door/demo.hpp"
#include "support/budget.hpp"
#include "support/catch.hpp"

namespace {

// 20 trials take about 4 s optimised; slow builds run 8 (Debug: 560 s for the 20; the sanitized
// build compiles cabinet_door_core at -O2, but not the test file and the headers it instantiates).
constexpr int trials = forcesense::test::trials(20, 8);

const door_demo::MonteCarlo& result() {
  static const door_demo::MonteCarlo mc =
      door_demo::run_monte_carlo(101, trials, door_demo::TrialOptions{}, nullptr);
  return mc;
}

using Catch::Matchers::WithinAbs;

// Runs `n` trials of `o` from `seed`: every cabinet has the latch and swing `o` asks for, and
// every stop names its reason. Every door that opened stands within `open_tolerance_deg` of
// 90 deg, with the hinge side right, the hinge within 5 mm and every true force under 4 lbf, and
// passes `check`. Returns the number opened.
template <class Check>
int opened_doors(const door_demo::TrialOptions& o,
                 std::uint64_t seed,
                 int n,
                 double open_tolerance_deg,
                 const Check& check) {
  const auto mc = door_demo::run_monte_carlo(seed, n, o, nullptr);
  REQUIRE(mc.trials == n);
  int opened = 0;
  for (const auto& r : mc.results) {
    INFO("seed " << r.seed << ": " << r.stop_step << ", " << r.reason);
    REQUIRE(r.cabinet.opens_away == o.push_doors);
    REQUIRE(r.cabinet.knob == o.knob_latches);
    if (!r.success) {
      CHECK_FALSE(r.reason.empty());
      continue;
    }
    ++opened;
    CHECK_THAT(r.door_angle, WithinAbs(forcesense::units::from_deg(90.0),
                                       forcesense::units::from_deg(open_tolerance_deg)));
    CHECK(r.side_correct);
    CHECK(r.hinge_error < 0.005);
    CHECK(r.max_true_force < forcesense::units::from_lbf(4.0));
    check(r);
  }
  return opened;
}

}  // namespace

// One Monte Carlo, four checks, in one test case: CTest runs every test case in a process of its
// own, so four test cases ran the trials four times (116 s each in a GCC Debug build).
TEST_CASE("the door demo over randomised cabinets: success, force stops, hinge fits, open doors",
          "[demo][cabinet]") {
  // The task's goal is 95 %; 200 trials from seed 1 open 97.5 % (the rest stop safely, most with
  // the arm not following the arc past 84 deg). The bound pins that figure: with the palm facing
  // the door all through step 5 it was 89 %; with the placement blind to the start pose, the
  // null-space step slowing the task, the lift dropped on an early hinge fit, the handle pushing
  // the finger off the face and the command jumping on a refit it was 64 % (and that was counting
  // doors at 85 deg as open).
  SECTION("the door opens to 90 deg in most randomised cabinets") {
    const auto& mc = result();
    REQUIRE(mc.trials == trials);
    std::string failures;
    for (const auto& f : mc.failures) {
      failures += "seed " + std::to_string(f.seed) + ", step " + f.step + ": " + f.reason + "\n";
    }
    INFO(failures);
    // Two binomial standard deviations below the 200-trial rate: 8 trials need 7, 20 need 19.
    const double p = 0.975;
    const double n = static_cast<double>(trials);
    CHECK(static_cast<double>(mc.successes) >= n * p - 2.0 * std::sqrt(n * p * (1.0 - p)));
  }
  SECTION("a force over a step's limit stops the task in that cycle, with its reason") {
    const auto& mc = result();
    const double limit = forcesense::units::from_lbf(4.0);
    for (const auto& r : mc.results) {
      INFO("seed " << r.seed << ": " << r.stop_step << ", " << r.reason);
      if (!r.success) {
        CHECK_FALSE(r.reason.empty());
      }
      for (std::size_t k = 0; k < forcesense::door_step_count; ++k) {
        if (r.status.max_force[k] > limit) {
          // Only the cycle that stopped may be over the limit: the stop is that step's.
          CHECK(r.stop_step == forcesense::to_string(static_cast<forcesense::DoorStep>(k)));
          CHECK(r.reason == "force limit of the step exceeded");
        }
      }
    }
  }
  SECTION("the hinge prior fit is within a few millimetres and beats the free Hyper fit") {
    const auto& mc = result();
    CHECK(mc.hinge_median < 0.005);
    CHECK(mc.hinge_p95 < 0.01);
    CHECK(mc.hinge_median <= mc.hyper_median);
    CHECK(mc.side_correct_rate >= 0.85);  // a trial stopped before step 4 counts as wrong
  }
  SECTION("step 5 turns the palm by the plan's fraction of the door's turn, fingers 1, 2 clear") {
    const auto& mc = result();
    int turned_less = 0;
    for (const auto& r : mc.results) {
      if (r.success) {
        INFO("seed " << r.seed << ", palm turn " << r.palm_turn);
        CHECK_THAT(r.open_palm_turn,
                   WithinAbs(r.palm_turn * r.open_door_turn, forcesense::units::from_deg(3.0)));
        CHECK(r.open_door_turn > forcesense::units::from_deg(45.0));
        // Once curled (the task holds still until then), fingers 1 and 2 never touch the door.
        if (r.palm_turn < 1.0) {
          CHECK(r.open_pair_force == 0.0);
          ++turned_less;
        }
      }
    }
    CHECK(turned_less > 0);
  }
  SECTION("a door the task reports open is open to 90 deg") {
    // The task measured the angle from the face direction, and the grasp point sits in front of
    // the face: the doors it reported open stood at 84-86 deg.
    const auto& mc = result();
    for (const auto& r : mc.results) {
      if (r.success) {
        INFO("seed " << r.seed);
        CHECK_THAT(r.door_angle,
                   WithinAbs(forcesense::units::from_deg(90.0), forcesense::units::from_deg(1.0)));
      }
    }
  }
}

TEST_CASE("doors that swing away from the robot open to 90 deg with the push policy",
          "[demo][cabinet]") {
  door_demo::TrialOptions o;
  o.push_doors = true;
  const int n = forcesense::test::trials(10, 4);
  // The task's angle is the hand's turn about the fitted hinge; the pushed doors stand at
  // 90.1-91.0 deg when it reads 90 (seeds 301-320).
  const int opened = opened_doors(o, 301, n, 1.5, [](const door_demo::TrialResult&) {});
  CHECK(opened == n);  // seeds 301-320: all 20 open
}

TEST_CASE("knobs turned by a lever open to 90 deg with the turn-a-knob policy",
          "[demo][cabinet][knob]") {
  door_demo::TrialOptions o;
  o.knob_latches = true;
  const int n = forcesense::test::trials(10, 4);
  const int opened = opened_doors(o, 11, n, 1.0, [](const door_demo::TrialResult& r) {
    // The knob was turned past its release, and the task's turn reads it within the ratio that
    // the finger's landing off the lever's end gives (2 cm on the 8 cm lever: 0.75-1.33).
    CHECK(r.true_latch_turn >= r.cabinet.knob_release);
    CHECK(r.status.findings.latch_turn > 0.7 * r.true_latch_turn);
    CHECK(r.status.findings.latch_turn < 1.4 * r.true_latch_turn);
  });
  CHECK(opened == n);  // seeds 11-20: all 10 open
}

TEST_CASE("the same seed gives the same trial", "[demo][cabinet]") {
  door_demo::TrialOptions o;
  o.seed = 103;
  const auto a = door_demo::run_trial(o);
  const auto b = door_demo::run_trial(o);
  CHECK(a.success == b.success);
  CHECK(a.reason == b.reason);
  CHECK(a.sim_time == b.sim_time);
  CHECK(a.hinge_error == b.hinge_error);
  CHECK(a.cabinet.latch == b.cabinet.latch);
}

TEST_CASE("a stiff latch is kept lifted until the hinge fit can tell the door is past the catch",
          "[demo][cabinet]") {
  // Seed 7: a 10 N latch under the 13.3 N lift. An early fit of the first millimetres of arc
  // read the door as 3 deg open at 0.8 deg; the lift dropped to 1 lbf, the catch took the door
  // back and the pull ran into the 4 lbf limit.
  door_demo::TrialOptions o;
  o.seed = 7;
  const auto r = door_demo::run_trial(o);
  INFO(r.stop_step << ": " << r.reason);
  REQUIRE(r.cabinet.latch_force > forcesense::units::from_lbf(2.2));
  CHECK(r.success);
  CHECK(r.status.max_force[static_cast<std::size_t>(forcesense::DoorStep::pull_ajar)] <
        forcesense::units::from_lbf(4.0));
}

TEST_CASE("an early hinge fit on a millimetre arc does not end the pull", "[demo][cabinet]") {
  // Seed 146 (68, 141 and 157 alike): the first fit of 9 arc points (9 mm of pull) put the hinge
  // 3 cm from the hand, 35 cm from the truth, and the angle about it read the 30 deg that ended
  // the pull; step 5 then turned the hand about that point and the arm could not follow. The
  // distance pulled now guards that exit too. (Seed 68 reaches its start pose on the second
  // parking in GCC builds and on none in Clang's: a test seed must not sit at that edge.)
  door_demo::TrialOptions o;
  o.seed = 146;
  const auto r = door_demo::run_trial(o);
  INFO(r.stop_step << ": " << r.reason);
  REQUIRE(r.steps_reached == 5);
  REQUIRE(r.pull_points >= 2);
  REQUIRE(r.arc.size() >= r.pull_points);
  const double pulled = (r.arc[r.pull_points - 1] - r.arc.front()).norm();
  CHECK(pulled >= forcesense::DoorConfig{}.min_pull_distance);
  CHECK(r.hinge_error_pull < 0.02);
  CHECK(r.door_angle > forcesense::units::from_deg(80.0));
}

TEST_CASE("a hinge refit while the door opens moves the path's centre, not the command",
          "[demo][cabinet]") {
  // Seeds 141, 146, 157: the pull ended on its angle with a 5-9 mm hinge error, a refit in step 5
  // moved the centre by that much in one cycle and the command with it; the hand pulled across
  // the door and the force ran into the 4 lbf limit at about 28 deg.
  for (const std::uint64_t seed : {141U, 157U}) {
    door_demo::TrialOptions o;
    o.seed = seed;
    const auto r = door_demo::run_trial(o);
    INFO("seed " << seed << ", " << r.stop_step << ": " << r.reason);
    REQUIRE(r.steps_reached == 5);
    CHECK(r.status.max_force[static_cast<std::size_t>(forcesense::DoorStep::open)] <
          forcesense::units::from_lbf(4.0));
    CHECK(r.door_angle > forcesense::units::from_deg(80.0));
  }
}
