// The cabinet-door task (forcesense/tasks/door_opening.hpp): settings checked at setup, the safe
// stop with its reason (sensor fault, force limit, the arm not following, the face not found),
// the tare hand-shake, and the pull's hinge fit on a synthetic arc.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <forcesense/tasks/door_opening.hpp>

#include "forcesense_sim/door_rig.hpp"
#include "support/catch.hpp"

namespace fs = forcesense;
namespace sim = forcesense::sim;
using Catch::Matchers::WithinAbs;
using Task = fs::DoorOpening<sim::DoorArm>;

namespace {

fs::Isometry3 facing_pose(const fs::Vector3& p) {
  fs::Isometry3 T = fs::Isometry3::Identity();
  T.linear().col(2) = fs::Vector3::UnitX();
  T.linear().col(0) = fs::Vector3::UnitZ();
  T.linear().col(1) = fs::Vector3::UnitX().cross(fs::Vector3::UnitZ());
  T.translation() = p;
  return T;
}

struct Fixture {
  sim::DoorRig rig =
      *sim::DoorRig::make(sim::DoorRigConfig{}, facing_pose(fs::Vector3(0.75, 0.43, 0.62)), 5);
  fs::DoorConfig config = [this] {
    fs::DoorConfig c;
    c.tips = rig.tips_ee();
    return c;
  }();
  fs::DoorVision vision = [] {
    fs::DoorVision v;
    v.latch = fs::Vector3(1.0, 0.43, 0.68);
    v.into_face = fs::Vector3::UnitX();
    return v;
  }();
  fs::ChainState<sim::DoorArm> state{rig.chain()};
  fs::Isometry3 command = rig.T_world_ee();
  double t = 0.0;

  // Cycles without contact until the task asks for the tare (or stops, or 20000 cycles pass).
  fs::DoorOutput run_to_tare(Task& task) {
    fs::DoorOutput out;
    int cycles = 0;
    do {
      out = cycle(task, fs::Vector6::Zero());
    } while (!out.status.tare_request && !out.status.stopped && ++cycles < 20000);
    return out;
  }

  // Runs to the tare request and confirms the tare: the next cycle starts the approach.
  fs::DoorOutput tared(Task& task) {
    const fs::DoorOutput out = run_to_tare(task);
    REQUIRE(out.status.tare_request);
    task.tare_done();
    return out;
  }

  // One cycle with the given external wrench (sensor frame); the arm follows the last command.
  fs::DoorOutput cycle(Task& task, const fs::Vector6& wrench) {
    rig.follow(command);
    (void)state.update(rig.q());
    fs::Isolated<fs::Vector6> iso;
    iso.value = wrench;
    const auto out = task.step(iso, state, t);
    command = out.T_world_ee;
    t += config.cycle_period;
    return out;
  }

  // One cycle without contact with the arm held where it is (it does not follow the command).
  fs::DoorOutput held_cycle(Task& task) {
    fs::Isolated<fs::Vector6> iso;
    iso.value.setZero();
    const auto out = task.step(iso, state, t);
    t += config.cycle_period;
    return out;
  }
};

}  // namespace

TEST_CASE("door opening refuses bad settings with a message naming them", "[tasks][door]") {
  Fixture fx;
  auto c = fx.config;
  c.force_gain = -1.0;
  auto t = Task::make(fx.rig.wrist(), c, fx.vision);
  REQUIRE_FALSE(t.has_value());
  CHECK(t.error().message.find("finite and > 0") != std::string::npos);
  c = fx.config;
  c.max_pull_angle = fs::units::from_deg(100.0);
  t = Task::make(fx.rig.wrist(), c, fx.vision);
  REQUIRE_FALSE(t.has_value());
  CHECK(t.error().message.find("max_pull_angle") != std::string::npos);
  for (const double turn : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    c = fx.config;
    c.open_turn = turn;
    t = Task::make(fx.rig.wrist(), c, fx.vision);
    REQUIRE_FALSE(t.has_value());
    CHECK(t.error().message.find("open_turn") != std::string::npos);
  }
  c = fx.config;
  c.swing = static_cast<fs::DoorSwing>(7);  // neither policy
  t = Task::make(fx.rig.wrist(), c, fx.vision);
  REQUIRE_FALSE(t.has_value());
  CHECK(t.error().message.find("swing") != std::string::npos);
  c = fx.config;
  c.curl_time = std::numeric_limits<double>::infinity();
  CHECK_FALSE(Task::make(fx.rig.wrist(), c, fx.vision).has_value());
  c.curl_time = 0.0;  // a hand that needs no time
  c.open_turn = 0.0;  // the palm keeps its direction
  CHECK(Task::make(fx.rig.wrist(), c, fx.vision).has_value());
  auto v = fx.vision;
  v.into_face = fs::Vector3::UnitZ();  // not horizontal
  CHECK_FALSE(Task::make(fx.rig.wrist(), fx.config, v).has_value());
  fs::LiftRelease latch;
  latch.contact_force = latch.lift_force + 1.0;
  CHECK_FALSE(Task::make(fx.rig.wrist(), fx.config, fx.vision, latch).has_value());
  CHECK(Task::make(fx.rig.wrist(), fx.config, fx.vision).has_value());
}

TEST_CASE("door opening moves to the pose in front of the latch, then asks for a tare",
          "[tasks][door]") {
  Fixture fx;
  auto task = *Task::make(fx.rig.wrist(), fx.config, fx.vision);
  fs::DoorOutput out = fx.run_to_tare(task);
  REQUIRE_FALSE(out.status.stopped);
  CHECK(out.status.step == fs::DoorStep::touch);
  // Fixed fingertip 50 mm (plus its radius) back from the estimated face, below the latch by
  // 10 mm plus the vision bound.
  const fs::Vector3 tip3 = out.T_world_ee * fx.config.tips[2];
  CHECK_THAT(tip3.x(), WithinAbs(fx.vision.latch.x() - 0.05 - fx.config.tip_radius, 1e-6));
  CHECK_THAT(tip3.z(), WithinAbs(fx.vision.latch.z() - 0.01 - fx.vision.position_error, 1e-6));
  // It holds still until the tare is confirmed.
  const fs::Isometry3 held = out.T_world_ee;
  for (int i = 0; i < 50; ++i) {
    out = fx.cycle(task, fs::Vector6::Zero());
  }
  CHECK(out.status.tare_request);
  CHECK((out.T_world_ee.translation() - held.translation()).norm() == 0.0);
  task.tare_done();
  out = fx.cycle(task, fs::Vector6::Zero());
  out = fx.cycle(task, fs::Vector6::Zero());
  CHECK_FALSE(out.status.tare_request);
  CHECK(out.T_world_ee.translation().x() > held.translation().x());  // approaching
}

TEST_CASE("door opening stops with its reason when the face is not found", "[tasks][door]") {
  Fixture fx;
  auto task = *Task::make(fx.rig.wrist(), fx.config, fx.vision);
  fs::DoorOutput out;
  for (int i = 0; i < 100000 && !out.status.stopped; ++i) {
    out = fx.cycle(task, fs::Vector6::Zero());
    if (out.status.tare_request) {
      task.tare_done();
    }
  }
  REQUIRE(out.status.stopped);
  CHECK(out.status.step == fs::DoorStep::touch);
  CHECK(std::string(out.status.reason).find("face was not found") != std::string::npos);
  // A stop is final: the command holds.
  const auto again = fx.cycle(task, fs::Vector6::Zero());
  CHECK(again.status.stopped);
  CHECK((again.T_world_ee.translation() - out.T_world_ee.translation()).norm() == 0.0);
}

TEST_CASE("door opening stops on a force above the step's limit and on a NaN wrench",
          "[tasks][door]") {
  Fixture fx;
  auto task = *Task::make(fx.rig.wrist(), fx.config, fx.vision);
  fs::Vector6 w = fs::Vector6::Zero();
  auto out = fx.cycle(task, w);
  REQUIRE_FALSE(out.status.stopped);
  w(0) = fs::units::from_lbf(4.0) * 1.01;
  out = fx.cycle(task, w);
  CHECK(out.status.stopped);
  CHECK(out.status.verdict == fs::Verdict::collision);
  CHECK(std::string(out.status.reason).find("force limit") != std::string::npos);
  CHECK_THAT(out.status.max_force[0], WithinAbs(fs::units::from_lbf(4.0) * 1.01, 1e-9));

  Fixture fy;
  auto task2 = *Task::make(fy.rig.wrist(), fy.config, fy.vision);
  (void)fy.cycle(task2, fs::Vector6::Zero());
  fs::Vector6 bad = fs::Vector6::Zero();
  bad(4) = std::numeric_limits<double>::quiet_NaN();
  out = fy.cycle(task2, bad);
  CHECK(out.status.stopped);
  CHECK(out.status.verdict == fs::Verdict::sensor_fault);
  CHECK(std::string(out.status.reason).find("sensor fault") != std::string::npos);
}

TEST_CASE("door opening stops when the arm does not follow the command", "[tasks][door]") {
  Fixture fx;
  auto task = *Task::make(fx.rig.wrist(), fx.config, fx.vision);
  (void)fx.cycle(task, fs::Vector6::Zero());
  fs::DoorOutput out;
  // The arm is frozen (no follow) while the task moves the command away.
  for (int i = 0; i < 5000 && !out.status.stopped; ++i) {
    out = fx.held_cycle(task);
  }
  REQUIRE(out.status.stopped);
  CHECK(std::string(out.status.reason).find("does not follow") != std::string::npos);
  CHECK(out.status.step == fs::DoorStep::vision);
}

TEST_CASE("the approach waits for an arm that falls behind its command", "[tasks][door]") {
  Fixture fx;
  auto task = *Task::make(fx.rig.wrist(), fx.config, fx.vision);
  fs::DoorOutput out = fx.tared(task);
  for (int i = 0; i < 100; ++i) {
    out = fx.cycle(task, fs::Vector6::Zero());
  }
  REQUIRE_FALSE(out.status.stopped);
  REQUIRE(out.status.step == fs::DoorStep::touch);
  // The arm is held where it is for 2 s: 40 mm of approach at 10 mm/s if the command ran on.
  const fs::Vector3 held = fx.rig.T_world_ee().translation();
  double lead = 0.0;
  for (int i = 0; i < 1000 && !out.status.stopped; ++i) {
    out = fx.held_cycle(task);
    lead = std::max(lead, (out.T_world_ee.translation() - held).norm());
  }
  CHECK_FALSE(out.status.stopped);
  CHECK(lead <= fx.config.approach_lead + fx.config.approach_speed * fx.config.cycle_period);
  // Released, the arm catches up and the approach goes on.
  fx.command = out.T_world_ee;
  for (int i = 0; i < 200; ++i) {
    out = fx.cycle(task, fs::Vector6::Zero());
  }
  CHECK_FALSE(out.status.stopped);
  CHECK((out.T_world_ee.translation() - held).norm() > 0.002);
}

TEST_CASE("the alignment turns the hand no faster than the free turn rate", "[tasks][door]") {
  Fixture fx;
  auto task = *Task::make(fx.rig.wrist(), fx.config, fx.vision);
  fs::DoorOutput out = fx.tared(task);
  // The face is felt (3 N back along the palm normal, the sensor's z) with a 2 N m moment about
  // the vertical (the sensor's y): the gain alone would turn 15 mrad in one cycle.
  fs::Vector6 w = fs::Vector6::Zero();
  w(2) = -3.0;
  w(4) = 2.0;
  REQUIRE(fx.config.align_gain * 2.0 > 10.0 * fx.config.free_turn_rate * fx.config.cycle_period);
  out = fx.cycle(task, fs::Vector6::Zero());
  double largest = 0.0;
  for (int i = 0; i < 50 && !out.status.stopped; ++i) {
    const fs::Matrix3 before = out.T_world_ee.linear();
    out = fx.cycle(task, w);
    largest =
        std::max(largest, Eigen::AngleAxisd(out.T_world_ee.linear() * before.transpose()).angle());
  }
  CHECK_FALSE(out.status.stopped);
  CHECK(largest > 0.0);
  CHECK(largest <= fx.config.free_turn_rate * fx.config.cycle_period * (1.0 + 1e-9));
}
