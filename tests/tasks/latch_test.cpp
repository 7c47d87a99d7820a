// The door task's latch policies (forcesense/tasks/latch.hpp) against the simulated cabinet's
// latches (forcesense_sim/cabinet.hpp) with the fixed fingertip moved rigidly by the policy: the
// release lifted straight up, the knob turned about its axis, the settings checked.
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <forcesense/core/units.hpp>
#include <forcesense/tasks/latch.hpp>

#include "forcesense_sim/cabinet.hpp"
#include "support/catch.hpp"

namespace fs = forcesense;
namespace sim = forcesense::sim;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double tip_r = 0.012;

struct Released {
  bool released = false;
  const char* failure = nullptr;
  int cycles = 0;
  fs::LatchTrack track;
  fs::Vector3 tip = fs::Vector3::Zero();
  std::array<fs::Vector3, 3> force{};
};

// Steps 3's release on `cab` with the fixed fingertip's centre at `tip`, touching the latch's
// underside and moved by the policy only (a rigid, perfectly following hand), 1.5 cm off the
// face. Runs until released, failed or 20 s.
template <class Latch>
Released release(const Latch& latch, sim::Cabinet& cab, fs::Vector3 tip) {
  Released r;
  const fs::Vector3 far(-5.0, 0.0, 0.0);
  fs::LatchSense s;
  s.into = cab.into_face();
  s.along = s.into.cross(fs::Vector3::UnitZ());
  r.track.met = tip + tip_r * fs::Vector3::UnitZ();
  fs::Isometry3 hand = fs::Isometry3::Identity();  // moves the tip: tip = hand * tip0
  const fs::Vector3 tip0 = tip;
  for (; r.cycles < 10000; ++r.cycles) {
    r.tip = hand * tip0;
    cab.step({far, far, r.tip}, tip_r, r.force);
    s.force = r.force[2];
    s.stamp = s.cycle_period * r.cycles;
    const fs::LatchAction a = latch.release(s, r.track);
    if (a.failure != nullptr) {
      r.failure = a.failure;
      return r;
    }
    hand = a.move * hand;
    if (a.released) {
      r.released = true;
      return r;
    }
  }
  return r;
}

// A knob cabinet whose knob's axis is `offset` from the lever's end, away from the hinge.
sim::CabinetParams knob_cabinet(double offset) {
  sim::CabinetParams p;
  p.knob = true;
  p.knob_offset = offset;
  p.latch_force = fs::units::from_lbf(1.5);
  p.knob_max_turn = fs::units::from_deg(20.0);  // no end stop in the way of the turn's check
  return p;
}

}  // namespace

TEST_CASE("lift release: the release is held up with the lifting force until released",
          "[tasks][latch]") {
  sim::CabinetParams p;
  p.latch_force = fs::units::from_lbf(2.0);
  sim::Cabinet cab(p);
  const fs::LiftRelease latch;
  const auto r =
      release(latch, cab, p.latch - 0.015 * cab.into_face() - tip_r * fs::Vector3::UnitZ());
  REQUIRE(r.released);
  CHECK(cab.released());
  CHECK_THAT(-r.force[2].z(), WithinAbs(latch.lift_force, latch.hold_tolerance));
  CHECK(r.track.turn == 0.0);
  CHECK(r.cycles * 0.002 >= latch.hold_time);
}

TEST_CASE("turn a knob: the hand turns about the knob's axis and the lever is held turned",
          "[tasks][latch][knob]") {
  // The finger met the lever at its end (`in` 0) or 2 cm in toward the axis; the policy takes
  // the axis at the lever's nominal offset from where the finger met it.
  const double offset = GENERATE(0.08, -0.08);
  const double in = GENERATE(0.0, 0.02);
  sim::Cabinet cab(knob_cabinet(offset));
  const fs::Vector3 t0 = cab.hinge_to_latch();
  const fs::Vector3 toward_axis = offset > 0.0 ? t0 : fs::Vector3(-t0);
  fs::TurnKnob knob;
  // The task's offset is to the robot's right, into x z; t0 is the robot's right for this
  // cabinet's hinge (left) side.
  const fs::Vector3 right = cab.into_face().cross(fs::Vector3::UnitZ());
  REQUIRE(std::abs(std::abs(right.dot(t0)) - 1.0) < 1e-12);
  knob.axis_offset = right.dot(t0) * offset;
  const fs::Vector3 start = cab.params().latch + in * toward_axis - 0.015 * cab.into_face() -
                            tip_r * fs::Vector3::UnitZ();
  const auto r = release(knob, cab, start);
  INFO("offset " << offset << ", in " << in << ", knob turn " << cab.turn() << ", policy's "
                 << r.track.turn);
  REQUIRE(r.failure == nullptr);
  REQUIRE(r.released);
  CHECK(cab.released());
  // The lever pushes the finger back with the lifting force along the finger's arc.
  CHECK_THAT(r.force[2].norm(), WithinAbs(knob.lift_force, knob.hold_tolerance));
  // The finger turned about the taken axis: about the knob's turn times (finger to true axis) /
  // (finger to taken axis), the same when it met the lever at its end (0.795 against 0.75 for
  // 2 cm in: the finger's arc is not the lever's).
  const double reach = std::abs(offset) - in;
  CHECK_THAT(r.track.turn,
             WithinRel(cab.turn() * reach / std::abs(offset), in == 0.0 ? 0.03 : 0.08));
  // It stays on the lever where it met it: along the lever, less than 1 mm from there.
  const fs::Vector3 axis = cab.params().latch + offset * t0;
  const fs::Vector3 lever =
      std::cos(cab.turn()) * (-toward_axis) + std::sin(cab.turn()) * fs::Vector3::UnitZ();
  CHECK_THAT((r.tip - axis).dot(lever), WithinAbs(reach, 1e-3));
  CHECK(cab.hooked());
}

TEST_CASE("turn a knob fails safe when nothing holds the finger back", "[tasks][latch][knob]") {
  sim::CabinetParams p = knob_cabinet(0.08);
  sim::Cabinet cab(p);
  fs::TurnKnob knob;
  // No lever: the finger beside the door, the turn grows to max_turn and the policy stops.
  const auto r = release(knob, cab, p.latch + fs::Vector3(0.0, 0.0, 0.3));
  CHECK_FALSE(r.released);
  REQUIRE(r.failure != nullptr);
  CHECK(std::string(r.failure).find("max_turn") != std::string::npos);
  CHECK(r.track.turn > knob.max_turn);
}

TEST_CASE("latch policies refuse bad settings with a message", "[tasks][latch]") {
  fs::LiftRelease lift;
  CHECK(lift.check() == nullptr);
  lift.contact_force = lift.lift_force + 1.0;
  REQUIRE(lift.check() != nullptr);
  CHECK(std::string(lift.check()).find("contact force") != std::string::npos);
  lift = {};
  lift.ajar_force = std::numeric_limits<double>::quiet_NaN();  // the lift's own setting
  CHECK(lift.check() != nullptr);
  fs::TurnKnob knob;
  CHECK(knob.check() == nullptr);
  for (const double bad : {0.0, 0.005, -0.001, std::numeric_limits<double>::quiet_NaN()}) {
    knob = {};
    knob.axis_offset = bad;
    REQUIRE(knob.check() != nullptr);
    CHECK(std::string(knob.check()).find("axis_offset") != std::string::npos);
  }
  knob = {};
  knob.max_turn = std::numbers::pi / 2;
  CHECK(knob.check() != nullptr);
  knob = {};
  knob.hold_time = -1.0;  // a shared setting
  CHECK(knob.check() != nullptr);
  static_assert(fs::DoorLatch<fs::LiftRelease> && fs::DoorLatch<fs::TurnKnob>);
}
