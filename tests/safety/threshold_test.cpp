// ThresholdMonitor (safety/threshold.hpp): configuration checks, the contact level with its
// hysteresis, the latched upper limit and its acknowledgement, limits moved to a contact point,
// per-step profiles, and every bad input giving sensor_fault. References are hand-computed.
#include <cmath>
#include <limits>
#include <vector>

#include <forcesense/core/units.hpp>
#include <forcesense/safety/threshold.hpp>

#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Wrist = ft::Lwa3Wrist;
using Joints = ft::K1207iJoints;
using Monitor = fs::ThresholdMonitor<Wrist>;

namespace {

using forcesense::test::inf;

// The cabinet demo's limit: 4 lbf on the contact force in every step
// (shared/data/thesis/cabinet_demo.md); 1 lbf as the contact level, 10 % hysteresis.
fs::ThresholdProfile<fs::Vector6> cabinet_step() {
  fs::ThresholdProfile<fs::Vector6> p;
  p.force_lower = fs::units::from_lbf(1.0);
  p.force_upper = fs::units::from_lbf(4.0);
  p.hysteresis = 0.1;
  return p;
}

fs::Isolated<fs::Vector6> wrench_of(double fx_lbf) {
  fs::Isolated<fs::Vector6> e;
  e.value = fs::Vector6::Zero();
  e.value(0) = fs::units::from_lbf(fx_lbf);
  return e;
}

}  // namespace

TEST_CASE("the threshold configuration is checked when it is built", "[safety][threshold]") {
  const Wrist wrist = ft::lwa3_wrist();
  REQUIRE(Monitor::make(wrist, {cabinet_step()}).has_value());
  SECTION("lower equal to upper is refused") {
    auto p = cabinet_step();
    p.force_lower = p.force_upper;
    CHECK(Monitor::make(wrist, {p}).code() == fs::Errc::invalid_argument);
  }
  SECTION("a NaN limit is refused") {
    auto p = cabinet_step();
    p.lower(2) = std::nan("");
    p.upper(2) = 10.0;
    CHECK_FALSE(Monitor::make(wrist, {p}).has_value());
    auto q = cabinet_step();
    q.force_upper = std::nan("");
    CHECK_FALSE(Monitor::make(wrist, {q}).has_value());
  }
  SECTION("a hysteresis outside (0, 1) is refused") {
    auto p = cabinet_step();
    p.hysteresis = 0.0;
    CHECK_FALSE(Monitor::make(wrist, {p}).has_value());
    p.hysteresis = std::nan("");
    CHECK_FALSE(Monitor::make(wrist, {p}).has_value());
  }
  SECTION("an upper limit beyond the sensor range or the robot rating is refused") {
    auto p = cabinet_step();
    p.lower(3) = 1.0;
    p.upper(3) = 11.0;  // the ATI Gamma SI-130-10 reads 10 N m about x
    CHECK_FALSE(Monitor::make(wrist, {p}).has_value());
    fs::ThresholdRatings<fs::Vector6> rating;
    rating.force = fs::units::from_lbf(3.0);
    CHECK_FALSE(Monitor::make(wrist, {cabinet_step()}, rating).has_value());
  }
  SECTION("a profile without any limit, or no profile at all, is refused") {
    CHECK_FALSE(Monitor::make(wrist, {fs::ThresholdProfile<fs::Vector6>{}}).has_value());
    CHECK_FALSE(Monitor::make(wrist, {}).has_value());
  }
  SECTION("norms on a measurement that is not a wrench are refused") {
    fs::ThresholdProfile<ft::K1207i::JointVector> p;
    p.force_lower = 1.0;
    p.force_upper = 2.0;
    CHECK_FALSE(fs::ThresholdMonitor<Joints>::make(ft::k1207i_joints(), {p}).has_value());
  }
}

TEST_CASE("contact clears only below the lower limit minus the hysteresis", "[safety][threshold]") {
  auto m = *Monitor::make(ft::lwa3_wrist(), {cabinet_step()});
  CHECK(m.update(wrench_of(0.0), 0.00).verdict == fs::Verdict::ok);
  const auto c = m.update(wrench_of(2.0), 0.01);
  CHECK(c.verdict == fs::Verdict::contact);
  CHECK(c.fired.test(Monitor::size));  // the force-norm channel
  CHECK(c.worst == Monitor::size);
  CHECK_THAT(c.ratio, Catch::Matchers::WithinRel(0.5, 1e-12));
  CHECK(m.update(wrench_of(0.95), 0.02).verdict == fs::Verdict::contact);  // above 0.9 lbf
  CHECK(m.update(wrench_of(0.89), 0.03).verdict == fs::Verdict::ok);
  CHECK(m.update(wrench_of(0.95), 0.04).verdict == fs::Verdict::ok);  // not above 1 lbf
  CHECK(m.update(wrench_of(-1.5), 0.05).verdict == fs::Verdict::contact);
}

TEST_CASE(
    "a limit stays latched until acknowledged, and acknowledge refuses above the lower "
    "limit",
    "[safety][threshold]") {
  auto m = *Monitor::make(ft::lwa3_wrist(), {cabinet_step()});
  CHECK(m.acknowledge());  // nothing latched
  const auto hit = m.update(wrench_of(4.5), 0.0);
  CHECK(hit.verdict == fs::Verdict::collision);
  CHECK(hit.stop());
  CHECK(hit.ratio > 1.0);
  for (int k = 1; k < 20; ++k) {  // nothing clears by itself
    CHECK(m.update(wrench_of(0.0), 0.01 * k).verdict == fs::Verdict::collision);
  }
  (void)m.update(wrench_of(1.2), 0.3);
  CHECK_FALSE(m.acknowledge());
  CHECK(m.latched());
  CHECK(m.update(wrench_of(0.99), 0.31).verdict == fs::Verdict::collision);
  CHECK(m.acknowledge());  // 0.99 lbf is below the lower limit
  CHECK_FALSE(m.latched());
  // The contact state is not cleared by the acknowledgement: 0.99 lbf is still above 0.9 lbf.
  CHECK(m.update(wrench_of(0.99), 0.32).verdict == fs::Verdict::contact);
  CHECK(m.update(wrench_of(0.0), 0.33).verdict == fs::Verdict::ok);
}

TEST_CASE("limits moved to a contact point see the moment about that point",
          "[safety][threshold]") {
  // A 5 N force along x at p = (0, 0, 0.1) m: about the sensor origin the moment is
  // p x f = (0, 0.5, 0) N m; about p it is zero.
  const fs::Vector3 p(0.0, 0.0, 0.1);
  const fs::Vector3 f(5.0, 0.0, 0.0);
  fs::Isolated<fs::Vector6> e;
  e.value << f, p.cross(f);
  fs::ThresholdProfile<fs::Vector6> at_sensor;
  at_sensor.moment_lower = 0.1;
  at_sensor.moment_upper = 0.4;
  auto at_point = at_sensor;
  at_point.point = p;
  auto m = *Monitor::make(ft::lwa3_wrist(), {at_sensor, at_point});
  const auto d0 = m.update(e, 0.0);
  CHECK(d0.verdict == fs::Verdict::collision);
  CHECK_THAT(d0.ratio, Catch::Matchers::WithinRel(0.5 / 0.4, 1e-12));
  auto m2 = *Monitor::make(ft::lwa3_wrist(), {at_sensor, at_point});
  REQUIRE(m2.select(1));
  const auto d1 = m2.update(e, 0.0);
  CHECK(d1.verdict == fs::Verdict::ok);
  CHECK_THAT(d1.ratio, Catch::Matchers::WithinAbs(0.0, 1e-12));
}

TEST_CASE("profiles switch per task step and keep a latched limit", "[safety][threshold]") {
  auto loose = cabinet_step();
  auto tight = cabinet_step();
  tight.force_lower = fs::units::from_lbf(0.3);
  tight.force_upper = fs::units::from_lbf(0.7);
  auto m = *Monitor::make(ft::lwa3_wrist(), {loose, tight});
  CHECK(m.update(wrench_of(0.8), 0.0).verdict == fs::Verdict::ok);
  CHECK_FALSE(m.select(2));
  CHECK(m.step() == 0);
  REQUIRE(m.select(1));
  CHECK(m.update(wrench_of(0.8), 0.01).verdict == fs::Verdict::collision);
  REQUIRE(m.select(0));
  CHECK(m.update(wrench_of(0.0), 0.02).verdict == fs::Verdict::collision);
}

TEST_CASE("the RRC thresholds of Table 6-4 fire per joint", "[safety][threshold]") {
  // shared/data/thesis/rrc_k1207i_thresholds.csv [in lbf]; joint 7 was not used.
  const double t[6] = {200, 100, 60, 90, 10, 10};
  fs::ThresholdProfile<ft::K1207i::JointVector> p;
  for (int i = 0; i < 6; ++i) {
    p.upper(i) = fs::units::from_inlbf(t[i]);
    p.lower(i) = 0.5 * p.upper(i);
  }
  auto m = *fs::ThresholdMonitor<Joints>::make(ft::k1207i_joints(), {p});
  fs::Isolated<ft::K1207i::JointVector> e;
  e.value = ft::K1207i::JointVector::Zero();
  e.value(4) = fs::units::from_inlbf(11.0);  // joint 5 beyond 10 in lbf
  e.value(6) = 1000.0;                       // joint 7 is not monitored
  const auto d = m.update(e, 0.0);
  CHECK(d.verdict == fs::Verdict::collision);
  CHECK(d.fired.count() == 1);
  CHECK(d.fired.test(4));
  CHECK(d.worst == 4);
  CHECK_THAT(d.ratio, Catch::Matchers::WithinRel(1.1, 1e-12));
}

TEST_CASE("every bad input gives sensor_fault and keeps the latch", "[safety][threshold]") {
  const Wrist wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Constant(0.3)));
  const fs::Payload payload{};
  const fs::Vector6 bias = fs::Vector6::Zero();
  auto m = *Monitor::make(wrist, {cabinet_step()});
  Wrist::Sample good;
  good.value = wrist.internal(state, payload);
  good.stamp = 1.0;
  REQUIRE(m.update(fs::isolate(wrist, state, good, payload, bias), good.stamp).ok());

  const auto expect_fault = [&](const Wrist::Sample& s, const ft::Lwa3State& st, double stamp) {
    const auto d = m.update(fs::isolate(wrist, st, s, payload, bias), stamp);
    CHECK(d.verdict == fs::Verdict::sensor_fault);
    CHECK(d.stop());
    CHECK(std::isnan(d.ratio));
    CHECK_FALSE(d.health.ok());
  };
  SECTION("NaN, Inf, saturated and stale samples") {
    auto s = good;
    s.value(1) = std::nan("");
    expect_fault(s, state, 1.0);
    s = good;
    s.value(5) = inf;
    expect_fault(s, state, 1.0);
    s = good;
    s.value(3) = 10.0;  // the SI-130-10's range about x
    expect_fault(s, state, 1.0);
    s = good;
    s.status.set(fs::HealthFlag::stale);
    expect_fault(s, state, 1.0);
  }
  SECTION("a NaN time stamp and invalid kinematics") {
    expect_fault(good, state, std::nan(""));
    ft::Lwa3State bad(ft::lwa3_arm());
    ft::Lwa3::JointVector q = ft::Lwa3::JointVector::Zero();
    q(2) = std::nan("");
    (void)bad.update(q);
    expect_fault(good, bad, 1.0);
  }
  SECTION("a fault neither clears a latch nor lets acknowledge clear it") {
    REQUIRE(m.update(wrench_of(5.0), 1.1).verdict == fs::Verdict::collision);
    auto s = good;
    s.value(0) = std::nan("");
    expect_fault(s, state, 1.2);
    CHECK_FALSE(m.acknowledge());
    CHECK(m.latched());
  }
}

TEST_CASE("a finite reading whose moved moment overflows gives sensor_fault and never ok",
          "[safety][threshold][failsafe]") {
  const Wrist wrist = ft::lwa3_wrist();
  // Only the moment norm about a point 2 m out is limited; the forces are not.
  fs::ThresholdProfile<fs::Vector6> p;
  p.moment_lower = 1.0;
  p.moment_upper = 4.0;
  p.point = fs::Vector3(2.0, 1.5, 1.0);
  auto monitor = Monitor::make(wrist, {p});
  REQUIRE(monitor.has_value());
  // n - p x f: its z component is px fy - py fx = Inf - Inf = NaN for these finite forces.
  const double big = std::numeric_limits<double>::max();
  fs::Isolated<fs::Vector6> e;
  e.value = fs::Vector6::Zero();
  e.value(0) = big;
  e.value(1) = big;
  const auto r = monitor->update(e, 1.0);
  CHECK_FALSE(r.ok());
  CHECK(r.verdict == fs::Verdict::sensor_fault);
  CHECK(r.health.has(fs::HealthFlag::not_finite));
  CHECK(std::isnan(r.ratio));
  CHECK(monitor->acknowledge());  // nothing was latched by the fault
  // The monitor still works on the next ordinary reading.
  e.value.setZero();
  e.value(5) = 5.0;
  CHECK(monitor->update(e, 1.01).verdict == fs::Verdict::collision);
}
