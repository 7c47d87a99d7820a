// The simulated cabinet and the cabinet demo's robot (forcesense_sim/cabinet.hpp, door_rig.hpp):
// contact forces, friction, the latch, the hinge friction, the BH8 fingertips, the mounting, the
// sensor model and the vision error bound.
#include "forcesense_sim/cabinet.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <forcesense/core/units.hpp>
#include <forcesense/isolation/external.hpp>

#include "forcesense_sim/door_rig.hpp"
#include "support/catch.hpp"

namespace fs = forcesense;
namespace sim = forcesense::sim;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double tip_r = 0.012;

// Three fingertip centres: tips 1 and 2 far away, tip 3 at `p`.
std::array<fs::Vector3, 3> only_tip3(const fs::Vector3& p) {
  return {fs::Vector3(-5.0, 0.0, 0.0), fs::Vector3(-5.0, 1.0, 0.0), p};
}

}  // namespace

TEST_CASE("a fingertip pressed into the face gets the stiffness times the penetration",
          "[sim][cabinet]") {
  sim::CabinetParams p;
  sim::Cabinet cab(p);
  // 2 mm into the face, 0.1 m below the latch (clear of the release).
  const fs::Vector3 tip = p.latch - (tip_r - 0.002) * cab.into_face() - 0.1 * fs::Vector3::UnitZ();
  std::array<fs::Vector3, 3> f;
  cab.step(only_tip3(tip), tip_r, f);
  CHECK_THAT(f[2].norm(), WithinRel(p.face_stiffness * 0.002, 1e-9));
  CHECK_THAT(f[2].dot(-cab.into_face()), WithinRel(p.face_stiffness * 0.002, 1e-9));
  CHECK(cab.angle() == 0.0);
}

TEST_CASE("fingertip friction on the face is capped at mu times the normal force",
          "[sim][cabinet]") {
  sim::CabinetParams p;
  sim::Cabinet cab(p);
  fs::Vector3 tip = p.latch - (tip_r - 0.002) * cab.into_face() - 0.1 * fs::Vector3::UnitZ();
  std::array<fs::Vector3, 3> f;
  cab.step(only_tip3(tip), tip_r, f);
  const double normal = p.face_stiffness * 0.002;
  // A small slide sticks: the spring force; a large one slides at the cap.
  tip.z() += 0.0001;
  cab.step(only_tip3(tip), tip_r, f);
  CHECK_THAT(-f[2].z(), WithinRel(p.face_stiffness * 0.0001, 1e-6));
  tip.z() += 0.01;
  cab.step(only_tip3(tip), tip_r, f);
  CHECK_THAT(-f[2].z(), WithinRel(p.tip_friction * normal, 1e-9));
}

TEST_CASE("the door stays latched until the release is lifted by its force, then opens",
          "[sim][cabinet]") {
  sim::CabinetParams p;
  p.latch_force = fs::units::from_lbf(2.0);
  sim::Cabinet cab(p);
  const fs::Vector3 into = cab.into_face();
  // Fixed fingertip under the release, touching it, just off the face.
  fs::Vector3 tip = p.latch - 0.01 * into - tip_r * fs::Vector3::UnitZ();
  std::array<fs::Vector3, 3> f;
  cab.step(only_tip3(tip), tip_r, f);
  REQUIRE(cab.hooked());
  // Pull 5 mm away from the face: latched, the door does not move.
  tip -= 0.005 * into;
  for (int i = 0; i < 20; ++i) {
    cab.step(only_tip3(tip), tip_r, f);
  }
  CHECK(cab.angle() == 0.0);
  CHECK_THAT(f[2].dot(into), WithinRel(p.grip_stiffness * 0.005, 1e-6));  // holds the tip back
  // Press up with less than the latch force: no lift.
  tip.z() += 0.5 * p.latch_force / p.tab_stiffness;
  cab.step(only_tip3(tip), tip_r, f);
  CHECK(cab.lift() == 0.0);
  CHECK_FALSE(cab.released());
  // Press up far enough: the release rises by more than its travel and the door turns.
  tip.z() += 0.006;
  for (int i = 0; i < 50; ++i) {
    cab.step(only_tip3(tip), tip_r, f);
  }
  CHECK(cab.lift() >= p.latch_travel);
  CHECK(cab.released());
  CHECK(cab.angle() > 0.0);
  // The door stops where the hook's pull balances the hinge friction: 5 mm less the door's turn.
  const double pull = f[2].dot(into) * p.radius;
  CHECK(pull <= p.hinge_friction * 1.05);
}

TEST_CASE(
    "a knob turns when its lever's end is pushed past the breakaway torque, then frees the door",
    "[sim][cabinet][knob]") {
  sim::CabinetParams p;
  p.knob = true;
  p.knob_offset = GENERATE(0.08, -0.08);  // the axis away from the hinge, or toward it
  p.latch_force = fs::units::from_lbf(1.5);
  sim::Cabinet cab(p);
  const fs::Vector3 into = cab.into_face();
  const fs::Vector3 t0 = cab.hinge_to_latch();
  const fs::Vector3 up = fs::Vector3::UnitZ();
  const fs::Vector3 axis = p.latch + p.knob_offset * t0;  // the underside line passes through it
  const fs::Vector3 toward_axis = p.knob_offset > 0.0 ? t0 : fs::Vector3(-t0);
  // Fixed fingertip 2 cm in from the lever's end, touching its underside, 1.5 cm off the face.
  fs::Vector3 tip = p.latch + 0.02 * toward_axis - 0.015 * into - tip_r * up;
  std::array<fs::Vector3, 3> f;
  cab.step(only_tip3(tip), tip_r, f);
  REQUIRE(cab.hooked());
  const double arm = std::abs(p.knob_offset) - 0.02;  // the push's lever arm at rest [m]
  const double breakaway = p.latch_force * std::abs(p.knob_offset);  // [N·m]
  // Below the breakaway torque the knob stays and the lever pushes straight down.
  const double dz = 0.5 * breakaway / arm / p.tab_stiffness;
  tip.z() += dz;
  cab.step(only_tip3(tip), tip_r, f);
  CHECK(cab.turn() == 0.0);
  CHECK_THAT(-f[2].z(), WithinRel(p.tab_stiffness * dz, 1e-9));
  CHECK_THAT(f[2].dot(t0), WithinAbs(0.0, 1e-12));
  // Beyond it the knob turns to where the push's torque about the axis is the breakaway torque
  // plus the spring's, and the push is along the lever's normal, tilted from vertical by the turn.
  tip.z() += 0.002;
  cab.step(only_tip3(tip), tip_r, f);
  const double turn = cab.turn();
  REQUIRE(turn > 0.0);
  REQUIRE(turn < p.knob_max_turn);
  const fs::Vector3 lever = std::cos(turn) * (-toward_axis) + std::sin(turn) * up;  // axis to end
  const double reach = (tip - axis).dot(lever);
  // The hook's lip holds the tip where it met the lever: its spring acts along the lever and
  // puts no torque on the knob; the rest is the lever's push.
  CHECK(std::abs(f[2].dot(lever)) < p.grip_stiffness * 0.001);
  const fs::Vector3 push = f[2] - f[2].dot(lever) * lever;
  CHECK_THAT(push.norm() * reach, WithinRel(breakaway + p.knob_spring * turn, 1e-6));
  CHECK_THAT(std::atan2(std::abs(push.dot(t0)), -push.z()), WithinAbs(turn, 1e-9));
  CHECK(push.dot(toward_axis) < 0.0);  // away from the axis: the lever's end rises on its arc
  CHECK_FALSE(cab.released());
  // Pull 5 mm away and push the lever past its release turn: the door turns; the end stop holds.
  tip -= 0.005 * into;
  tip.z() += 0.004;
  for (int i = 0; i < 50; ++i) {
    cab.step(only_tip3(tip), tip_r, f);
  }
  CHECK(cab.turn() >= p.knob_release);
  CHECK(cab.released());
  CHECK(cab.angle() > 0.0);
  tip.z() += 0.005;  // the end rises about 10 mm at the stop; the tip is 11.5 mm up now
  cab.step(only_tip3(tip), tip_r, f);
  CHECK(cab.turn() == p.knob_max_turn);
}

TEST_CASE("a push on the face opens a push door away from the robot and holds a pull door shut",
          "[sim][cabinet]") {
  for (const bool away : {true, false}) {
    INFO((away ? "push door" : "pull door"));
    sim::CabinetParams p;
    p.opens_away = away;
    sim::Cabinet cab(p);
    const fs::Vector3 into = cab.into_face();
    // The fixed fingertip under the release, lifted past its travel, pressed 2 mm into the face.
    const fs::Vector3 tip = p.latch - (tip_r - 0.002) * into - tip_r * fs::Vector3::UnitZ() +
                            0.006 * fs::Vector3::UnitZ();
    std::array<fs::Vector3, 3> f;
    for (int i = 0; i < 50; ++i) {
      cab.step(only_tip3(tip), tip_r, f);
    }
    REQUIRE(cab.released());
    if (away) {
      // The door turns away from the pushing tip until the push no longer beats the friction.
      CHECK(cab.angle() > 0.0);
      CHECK((cab.latch_now() - p.latch).dot(into) > 0.0);
      CHECK(f[2].dot(into) < 0.0);  // the face pushes back on the tip
    } else {
      CHECK(cab.angle() == 0.0);
    }
  }
}

TEST_CASE("the handle's lip holds the fixed finger back but never pushes it off the face",
          "[sim][cabinet]") {
  sim::CabinetParams p;
  sim::Cabinet cab(p);
  const fs::Vector3 into = cab.into_face();
  // Hooked under the release 25 mm off the face (the tab is 30 mm deep), then moved 10 mm in:
  // still off the face (tip radius 12 mm), and the lip adds no force.
  fs::Vector3 tip = p.latch - 0.025 * into - tip_r * fs::Vector3::UnitZ();
  std::array<fs::Vector3, 3> f;
  cab.step(only_tip3(tip), tip_r, f);
  REQUIRE(cab.hooked());
  tip += 0.01 * into;
  cab.step(only_tip3(tip), tip_r, f);
  REQUIRE(cab.hooked());
  CHECK(f[2].dot(into) == 0.0);
  // Pulled 4 mm back out from where it went in: the lip holds it with the grip spring.
  tip -= 0.004 * into;
  cab.step(only_tip3(tip), tip_r, f);
  REQUIRE(cab.hooked());
  CHECK_THAT(f[2].dot(into), WithinRel(p.grip_stiffness * 0.004, 1e-6));
  CHECK(cab.angle() == 0.0);  // latched
}

TEST_CASE("the door stays where it is put: a torque below the hinge friction does not turn it",
          "[sim][cabinet]") {
  sim::CabinetParams p;
  p.hinge_friction = 1.0;
  sim::Cabinet cab(p);
  const fs::Vector3 into = cab.into_face();
  fs::Vector3 tip =
      p.latch - 0.01 * into - tip_r * fs::Vector3::UnitZ() + 0.006 * fs::Vector3::UnitZ();
  std::array<fs::Vector3, 3> f;
  cab.step(only_tip3(tip), tip_r, f);  // hooked and lifted
  REQUIRE(cab.released());
  // A pull whose torque is half the friction: no motion.
  tip -= 0.5 * p.hinge_friction / (p.radius * p.grip_stiffness) * into;
  for (int i = 0; i < 20; ++i) {
    cab.step(only_tip3(tip), tip_r, f);
  }
  CHECK(cab.angle() == 0.0);
}

TEST_CASE("random cabinets stay in the stated ranges", "[sim][cabinet]") {
  sim::Random rng(7);
  bool left = false;
  bool right = false;
  for (int i = 0; i < 200; ++i) {
    const auto c = sim::random_cabinet(rng);
    CHECK(c.radius >= 0.3);
    CHECK(c.radius <= 0.6);
    CHECK(c.latch_force <= fs::units::from_lbf(2.5));
    CHECK(c.face_stiffness >= 2000.0);
    CHECK(c.face_stiffness <= 8000.0);
    left = left || c.hinge_left;
    right = right || !c.hinge_left;
  }
  CHECK(left);
  CHECK(right);
}

TEST_CASE("the vision estimate's error stays within its bounds", "[sim][rig]") {
  sim::Random rng(3);
  sim::Cabinet cab(sim::CabinetParams{});
  for (int i = 0; i < 200; ++i) {
    const auto v = sim::estimate_latch(cab, rng, 0.02, fs::units::from_deg(5.0));
    CHECK((v.latch - cab.params().latch).norm() <= 0.02 + 1e-12);
    CHECK(std::acos(std::min(1.0, v.into_face.dot(cab.into_face()))) <=
          fs::units::from_deg(5.0) + 1e-9);
  }
}

TEST_CASE("the BH8 fingertips spread 120 degrees apart about the palm normal, ahead of the palm",
          "[sim][rig]") {
  const auto tips = sim::bh8_fingertips(fs::units::from_deg(60.0), fs::units::from_deg(40.0), tip_r,
                                        fs::units::from_deg(40.0));
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = i + 1; j < 3; ++j) {
      const Eigen::Vector2d a(tips[i].x(), tips[i].y());
      const Eigen::Vector2d b(tips[j].x(), tips[j].y());
      const double ang = std::acos(a.normalized().dot(b.normalized()));
      CHECK_THAT(fs::units::to_deg(ang), WithinAbs(120.0, 15.0));
    }
    CHECK(tips[i].z() > 0.1);
    CHECK_THAT(tips[i].z(), WithinAbs(tips[0].z(), 1e-9));
  }
}

TEST_CASE("curled fingers 1 and 2 stay off a face the palm is turned to by up to 45 degrees",
          "[sim][rig]") {
  const sim::DoorRigConfig config;
  // Distance of fingertip i's sphere from the plane touching fingertip 3's sphere, the plane's
  // normal turned by `turn` about the palm's x axis (the vertical in the door task) [m].
  const auto clearance = [&](const std::array<fs::Vector3, 3>& tips, std::size_t i, double turn) {
    const fs::Vector3 n(0.0, std::sin(turn), std::cos(turn));
    return (tips[2] - tips[i]).dot(n);
  };
  const auto open = sim::DoorRig::fingertips_for(config);
  const auto curled = sim::DoorRig::fingertips_for(config, config.curled_inner);
  CHECK(curled[2] == open[2]);  // the fixed finger stays
  for (double deg = -45.0; deg <= 45.0; deg += 5.0) {
    INFO(deg << " deg");
    for (const std::size_t i : {std::size_t{0}, std::size_t{1}}) {
      CHECK(clearance(curled, i, fs::units::from_deg(deg)) > 0.04);
    }
  }
  // Open, one of them meets the face once the palm is turned by 20 degrees either way.
  CHECK(std::min(clearance(open, 0, fs::units::from_deg(20.0)),
                 clearance(open, 1, fs::units::from_deg(20.0))) < 0.0);
  CHECK(std::min(clearance(open, 0, fs::units::from_deg(-20.0)),
                 clearance(open, 1, fs::units::from_deg(-20.0))) < 0.0);

  // The rig moves them at the finger rate, then holds them there.
  fs::Isometry3 start = fs::Isometry3::Identity();
  start.linear() = sim::palm_facing(fs::Vector3::UnitX());
  start.translation() = fs::Vector3(0.75, 0.43, 0.65);
  auto rig = sim::DoorRig::make(config, start, 11);
  REQUIRE(rig.has_value());
  rig->curl_pair(true);
  rig->follow(start);
  CHECK_THAT(rig->pair_inner(),
             WithinAbs(config.inner + config.finger_rate * config.cycle_period, 1e-12));
  for (int k = 0; k < 1000; ++k) {
    rig->follow(start);
  }
  CHECK(rig->pair_inner() == config.curled_inner);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK((rig->tips_ee()[i] - curled[i]).norm() < 1e-12);
  }
  rig->curl_pair(false);
  for (int k = 0; k < 1000; ++k) {
    rig->follow(start);
  }
  CHECK(rig->pair_inner() == config.inner);
  CHECK((rig->tips_ee()[0] - open[0]).norm() < 1e-12);
}

TEST_CASE("the rig's mounting puts gravity along -z and the arm follows a commanded pose",
          "[sim][rig]") {
  sim::DoorArm chain;
  chain.T_world_base = sim::SchunkLwa3Forward::T_global_base();
  CHECK_THAT((chain.gravity_world() - fs::Vector3(0.0, 0.0, -fs::units::standard_gravity)).norm(),
             WithinAbs(0.0, 1e-12));
  fs::Isometry3 start = fs::Isometry3::Identity();
  start.linear().col(2) = fs::Vector3::UnitX();
  start.linear().col(0) = fs::Vector3::UnitZ();
  start.linear().col(1) = fs::Vector3::UnitX().cross(fs::Vector3::UnitZ());
  start.translation() = fs::Vector3(0.75, 0.43, 0.65);
  auto rig = sim::DoorRig::make(sim::DoorRigConfig{}, start, 11);
  REQUIRE(rig.has_value());
  CHECK((rig->T_world_ee().translation() - start.translation()).norm() < 1e-4);
  fs::Isometry3 goal = start;
  goal.translation().x() += 0.01;
  for (int i = 0; i < 100; ++i) {
    rig->follow(goal);
  }
  CHECK((rig->T_world_ee().translation() - goal.translation()).norm() < 1e-4);
  // At rest and free, the true hand weight is all the sensor sees apart from bias and noise:
  // two readings differ by noise only.
  sim::CabinetParams far;
  far.latch = fs::Vector3(3.0, 3.0, 0.6);  // out of reach
  sim::Cabinet far_cab(far);
  const auto a = rig->touch_and_sense(far_cab, 0.0);
  const auto b = rig->touch_and_sense(far_cab, 0.002);
  CHECK((a.value - b.value).head<3>().norm() < 0.5);
  CHECK(rig->contact().force.norm() == 0.0);
  fs::ChainState<sim::DoorArm> s(rig->chain());
  REQUIRE(s.update(rig->q()));
  const fs::Vector6 weight = rig->wrist().internal(s, fs::Payload{});
  CHECK_THAT(weight.head<3>().norm(), WithinRel(1.2 * fs::units::standard_gravity, 1e-9));
}

TEST_CASE("the placement search puts doors the fixed placement cannot open where the arm follows",
          "[sim][rig][placement]") {
  sim::DoorRigConfig config;
  config.centring_gain = 0.02;  // as the demo's rig
  const sim::DoorPath path;     // to 90 deg, the palm facing the door
  int followed = 0;
  for (const double radius : {0.3, 0.6}) {
    for (const bool left : {true, false}) {
      sim::CabinetParams c;
      c.radius = radius;
      c.hinge_left = left;
      INFO("radius " << radius << ", hinge " << (left ? "left" : "right"));
      // The former fixed placement (latch 1 m ahead, 0.43 m left): the wide door leaves the reach.
      if (radius == 0.6) {
        c.latch = fs::Vector3(1.0, 0.43, 0.68);
        CHECK_FALSE(sim::follows_door_path(config, c, path));
      }
      c.latch.z() = 0.68;
      const sim::Placement p = sim::dexterous_latch(config, c, path);
      CHECK(p.margin > 0.0);
      CHECK(p.clearance >= 0.05);
      CHECK_THAT(p.latch.z(), WithinAbs(0.68, 1e-12));
      c.latch = p.latch;
      const bool ok = sim::follows_door_path(config, c, path);
      CHECK(ok == p.followed);
      followed += ok ? 1 : 0;
    }
  }
  // Three of the four: the wide left-hinged door at this height finds no candidate the rig
  // follows within the 30 tried (the search then returns the shell's best), as some demo trials.
  CHECK(followed >= 3);
}

TEST_CASE("a palm that turns less than the door lets the arm follow doors it could not",
          "[sim][rig][placement]") {
  sim::DoorRigConfig config;
  config.centring_gain = 0.02;  // as the demo's rig
  sim::DoorPath path;
  path.ajar_angle = fs::units::from_deg(25.0);  // as the demo
  const std::array<double, 3> turns{0.5, 0.75, 1.0};
  int facing = 0;
  int planned = 0;
  // The doors of demo trials (the first draw of each seed's stream) that ended in "no
  // followable placement" while the palm kept facing the door (0.32-0.37 m).
  const std::array<std::uint64_t, 5> seeds{23, 40, 55, 80, 101};
  for (const std::uint64_t seed : seeds) {
    sim::Random rng(seed);
    sim::CabinetParams c = sim::random_cabinet(rng);
    facing += sim::dexterous_latch(config, c, path).followed ? 1 : 0;  // palm_turn 1
    const sim::DoorPlan plan = sim::plan_door(config, c, path, turns);
    sim::DoorPath chosen = path;
    chosen.palm_turn = plan.palm_turn;
    c.latch = plan.placement.latch;
    INFO("seed " << seed << ": radius " << c.radius << ", palm turn " << plan.palm_turn);
    // An independent run of the rig along the chosen path agrees with the plan.
    CHECK(sim::follows_door_path(config, c, chosen) == plan.placement.followed);
    CHECK((plan.placement.followed || plan.palm_turn == turns[0]));
    planned += plan.placement.followed && plan.palm_turn < 1.0 ? 1 : 0;
  }
  CHECK(facing == 0);
  CHECK(planned == static_cast<int>(seeds.size()));
}
