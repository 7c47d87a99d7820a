// Force to position (control/force_to_position.hpp, control/stiffness.hpp): closed-loop
// simulations against spring contacts of 1e3 to 1e5 N/m with sensor noise and a position
// interface one cycle late (settling, no overshoot within the bound, oscillation past it and its
// refusal), the online stiffness estimate, hybrid control on a wall, torque nulling with two
// fingertips, the guard and the per-axis limits.
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include <forcesense/control/force_to_position.hpp>
#include <forcesense/control/stiffness.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/safety/threshold.hpp>

#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double dt = 0.01;                         // 100 Hz control
const double set_point = fs::units::from_lbf(0.7);  // the latch step's normal force [N]

fs::Decision<8> ok_guard() {
  fs::Decision<8> d;
  d.verdict = fs::Verdict::ok;
  return d;
}

fs::TaskMeasurement measure(const fs::Wrench& w, const fs::Vector3& p) {
  fs::TaskMeasurement m;
  m.wrench = w;
  m.T_task_tool = fs::Isometry3::Identity();
  m.T_task_tool.translation() = p;
  m.health = {};
  return m;
}

struct Run {
  std::vector<double> force;  // true contact force magnitude per cycle [N]
  bool refused = false;
  bool gain_limited = false;
};

// A tool pressing along +z on a spring wall at z = 0: the wall pushes back with -k z (the
// environment's force on the tool). The commanded increment is applied one cycle late.
Run press(double k, double loop_gain, bool override_bound, bool prior, unsigned seed) {
  fs::HybridConfig cfg;
  cfg.cycle_period = dt;
  cfg.interface_delay = 1;
  cfg.axes[2] = fs::force_axis(loop_gain / k, 1e-3);
  cfg.axes[2].expected_stiffness = prior ? k : 0.0;
  cfg.allow_gain_past_bound = override_bound;
  Run run;
  auto ctl = fs::HybridForceController::make(cfg);
  if (!ctl) {
    run.refused = true;
    return run;
  }
  REQUIRE(ctl->set_force_target({fs::Vector3(0.0, 0.0, -set_point), fs::Vector3::Zero()}));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.02);  // 0.6 % of the set-point
  double z = 0.0;
  double pending = 0.0;
  for (int n = 0; n < 500; ++n) {
    const double f = -k * std::max(z, 0.0);
    run.force.push_back(-f);
    const auto cmd = ctl->update(
        measure({fs::Vector3(0.0, 0.0, f + noise(rng)), fs::Vector3::Zero()}, fs::Vector3(0, 0, z)),
        ok_guard());
    REQUIRE(cmd.ok());
    run.gain_limited = run.gain_limited || (cmd.gain_limited & 4U) != 0U;
    z += pending;  // the interface applies last cycle's command
    pending = cmd.increment(2);
  }
  return run;
}

double mean_last_second(const std::vector<double>& v) {
  double s = 0.0;
  const int n = static_cast<int>(1.0 / dt);
  for (std::size_t i = v.size() - static_cast<std::size_t>(n); i < v.size(); ++i) {
    s += v[i];
  }
  return s / static_cast<double>(n);
}

double peak(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) {
    m = std::max(m, x);
  }
  return m;
}

int crossings(const std::vector<double>& v, double level) {
  int c = 0;
  for (std::size_t i = 1; i < v.size(); ++i) {
    if ((v[i - 1] - level) * (v[i] - level) < 0.0) {
      ++c;
    }
  }
  return c;
}

}  // namespace

TEST_CASE("the no-overshoot loop-gain bound is d^d over (d+1)^(d+1)", "[control][stiffness]") {
  CHECK_THAT(fs::monotone_loop_gain(0), WithinAbs(1.0, 1e-15));
  CHECK_THAT(fs::monotone_loop_gain(1), WithinAbs(0.25, 1e-15));
  CHECK_THAT(fs::monotone_loop_gain(2), WithinAbs(4.0 / 27.0, 1e-15));
  CHECK(std::isnan(fs::monotone_loop_gain(-1)));
}

TEST_CASE("the stiffness estimate is robust to noise and outliers and ignores a still tool",
          "[control][stiffness]") {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (const double k : {1e3, 1e4, 1e5}) {
    fs::StiffnessEstimator<16> est(1e-6);
    const double step = 4.0 / k / 16.0;  // 4 N over the window
    for (int i = 0; i < 16; ++i) {
      const double x = step * static_cast<double>(i);
      double f = -k * x + noise(rng);
      if (i == 5 || i == 11) {
        f += 3.0;  // two spikes
      }
      est.add(x, f);
    }
    REQUIRE(est.valid());
    CHECK_THAT(est.stiffness(), WithinRel(k, 0.1));
    // A still tool adds nothing: the estimate is unchanged by a thousand noisy readings.
    const double before = est.stiffness();
    for (int i = 0; i < 1000; ++i) {
      CHECK_FALSE(est.add(15.0 * step + 1e-8 * noise(rng), 10.0 * noise(rng)));
    }
    CHECK(est.stiffness() == before);
  }
  fs::StiffnessEstimator<16> none(1e-6);
  CHECK_FALSE(none.valid());
  CHECK(std::isnan(none.stiffness()));
}

TEST_CASE("pairs whose slope overflows do not count: a valid stiffness is finite",
          "[control][stiffness]") {
  // Eight samples at +1.5e308 N, then eight at -1.5e308 N: the 64 pairs across the step have a
  // force difference that overflows (slope +Inf), the 56 within a half have slope 0. Before the
  // fix the median was +Inf and the estimate read as valid.
  fs::StiffnessEstimator<16> est(1e-6, 6);
  for (int i = 0; i < 16; ++i) {
    est.add(1e-3 * static_cast<double>(i), (i < 8 ? 1.5 : -1.5) * 1e308);
  }
  CHECK_FALSE(est.valid());
  CHECK(std::isnan(est.stiffness()));
  // Ordinary samples push them out of the window and the estimate comes back: k = 2000 N/m.
  for (int i = 16; i < 32; ++i) {
    est.add(1e-3 * static_cast<double>(i), -2000.0 * 1e-3 * static_cast<double>(i));
  }
  REQUIRE(est.valid());
  CHECK_THAT(est.stiffness(), WithinRel(2000.0, 1e-9));
}

TEST_CASE(
    "force settles to the set-point within 2 % with no overshoot when the gain respects "
    "the bound",
    "[control][force]") {
  // Loop gain K k = 0.1, half the bound 0.8 * 1/4 for an interface one cycle late.
  for (const double k : {1e3, 1e4, 1e5}) {
    CAPTURE(k);
    const Run run = press(k, 0.1, false, true, 17);
    REQUIRE_FALSE(run.refused);
    CHECK_THAT(mean_last_second(run.force), WithinRel(set_point, 0.02));
    CHECK(peak(run.force) < set_point * 1.02);  // no overshoot beyond the noise band
  }
}

TEST_CASE("a gain past the bound oscillates in the same simulation and is refused by the API",
          "[control][force]") {
  for (const double k : {1e3, 1e4, 1e5}) {
    CAPTURE(k);
    // K k = 0.8 with the interface one cycle late: complex poles of modulus 0.89.
    const Run refused = press(k, 0.8, false, true, 17);
    CHECK(refused.refused);
    const Run run = press(k, 0.8, true, true, 17);
    REQUIRE_FALSE(run.refused);
    CHECK(peak(run.force) > set_point * 1.2);
    CHECK(crossings(run.force, set_point) >= 6);
  }
  fs::HybridConfig cfg;
  cfg.axes[2] = fs::force_axis(0.8 / 1e4, 1e-3);
  cfg.axes[2].expected_stiffness = 1e4;
  const auto r = fs::HybridForceController::make(cfg);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.code() == fs::Errc::out_of_range);
  CHECK(r.error().message.find("override") != std::string::npos);
}

TEST_CASE(
    "with no prior the online stiffness estimate bounds the gain and set_gain refuses "
    "past it",
    "[control][force]") {
  const double k = 1e4;
  fs::HybridConfig cfg;
  cfg.cycle_period = dt;
  cfg.axes[2] = fs::force_axis(0.8 / k, 1e-3);  // past the bound, unknown stiffness: accepted
  auto ctl = fs::HybridForceController::make(cfg);
  REQUIRE(ctl.has_value());
  REQUIRE(ctl->set_force_target({fs::Vector3(0.0, 0.0, -set_point), fs::Vector3::Zero()}));
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  double z = 0.0;
  double pending = 0.0;
  bool limited = false;
  for (int n = 0; n < 300; ++n) {
    const auto cmd = ctl->update(
        measure({fs::Vector3(0.0, 0.0, -k * std::max(z, 0.0) + noise(rng)), fs::Vector3::Zero()},
                fs::Vector3(0, 0, z)),
        ok_guard());
    REQUIRE(cmd.ok());
    limited = limited || (cmd.gain_limited & 4U) != 0U;
    z += pending;
    pending = cmd.increment(2);
  }
  REQUIRE(ctl->estimator(2).valid());
  CHECK_THAT(ctl->stiffness_in_use(2), WithinRel(k, 0.25));
  CHECK(limited);
  const double bound = ctl->gain_bound(2);
  CHECK_THAT(bound * ctl->stiffness_in_use(2), WithinRel(0.8 * 0.25, 1e-12));
  const fs::Status s = ctl->set_gain(2, 2.0 * bound);
  CHECK_FALSE(s.ok());
  CHECK(s.code() == fs::Errc::out_of_range);
  CHECK(ctl->set_gain(2, 2.0 * bound, true).ok());  // an explicit override is kept
  CHECK(ctl->set_gain(2, 0.5 * bound).ok());
  CHECK_THAT(k * std::max(z, 0.0), WithinRel(set_point, 0.05));
}

TEST_CASE(
    "hybrid control on a wall: position axes track within 1 mm while the normal force "
    "holds",
    "[control][hybrid]") {
  // The latch step: slide up the face (task y) at 10 mm/s keeping 0.7 lbf normal (task z), with
  // Coulomb friction 0.4 on the face; x held in position, rotations free.
  const double k = 1e4;
  fs::HybridConfig cfg;
  cfg.cycle_period = dt;
  cfg.axes[0] = fs::position_axis(2e-3);
  cfg.axes[1] = fs::position_axis(2e-3);
  cfg.axes[2] = fs::force_axis(0.1 / k, 1e-3);
  cfg.axes[2].expected_stiffness = k;
  auto ctl = fs::HybridForceController::make(cfg);
  REQUIRE(ctl.has_value());
  REQUIRE(ctl->set_force_target({fs::Vector3(0.0, 0.0, -set_point), fs::Vector3::Zero()}));
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.02);
  fs::Vector3 p = fs::Vector3::Zero();
  fs::Vector6 pending = fs::Vector6::Zero();
  double worst_tracking = 0.0;
  std::vector<double> normal;
  for (int n = 0; n < 500; ++n) {
    fs::Isometry3 ref = fs::Isometry3::Identity();
    ref.translation() = fs::Vector3(0.0, 0.01 * dt * static_cast<double>(n), 0.0);
    REQUIRE(ctl->set_reference(ref));
    const double fn = k * std::max(p.z(), 0.0);
    const double vy = pending(1);
    fs::Vector3 f(0.0, vy > 0.0 ? -0.4 * fn : (vy < 0.0 ? 0.4 * fn : 0.0), -fn);
    f += fs::Vector3(noise(rng), noise(rng), noise(rng));
    const auto cmd = ctl->update(measure({f, fs::Vector3::Zero()}, p), ok_guard());
    REQUIRE(cmd.ok());
    CHECK(cmd.increment.tail<3>().isZero(0.0));  // free axes
    p += pending.head<3>();
    pending = cmd.increment;
    normal.push_back(fn);
    if (n > 10) {
      worst_tracking = std::max(worst_tracking, (p - ref.translation()).head<2>().norm());
    }
  }
  CHECK(worst_tracking <= 1e-3);
  CHECK_THAT(mean_last_second(normal), WithinRel(set_point, 0.02));
  CHECK(p.y() > 0.045);  // it slid up
}

TEST_CASE("torque nulling aligns two fingertips to a flat face from 5 degrees to within 0.2",
          "[control][nulling]") {
  // The face is z = 0 (pushing back along -z); fingertips at +-r along the tool's x axis; the
  // task frame sits at the palm centre with world axes. Each fingertip is a 2e3 N/m spring.
  const double k = 2e3;
  const double r = 0.04;
  fs::HybridConfig hc;
  hc.cycle_period = dt;
  hc.axes[2] = fs::force_axis(0.1 / k, 1e-3);
  hc.axes[2].expected_stiffness = 2.0 * k;
  auto normal = fs::HybridForceController::make(hc);
  REQUIRE(normal.has_value());
  REQUIRE(normal->set_force_target({fs::Vector3(0.0, 0.0, -set_point), fs::Vector3::Zero()}));
  fs::NullingConfig nc;
  nc.terms[0].component = 4;  // n_y
  nc.terms[0].axis = fs::Vector3::UnitY();
  nc.terms[0].gain = fs::thesis_torque_nulling_gain;
  nc.terms[0].expected_stiffness = 2.0 * k * r * r;
  auto nulling = fs::WrenchNulling::make(nc);
  REQUIRE(nulling.has_value());
  CHECK_THAT(fs::thesis_torque_nulling_gain, WithinRel(7.72373e-3, 1e-5));  // 0.05 deg/(in lbf)

  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 0.005);
  double phi = fs::units::from_deg(5.0);
  double cz = -r * std::sin(phi);  // the lower fingertip just touches
  fs::Vector6 pending = fs::Vector6::Zero();
  for (int n = 0; n < 1500; ++n) {
    fs::Wrench w;
    for (const double s : {1.0, -1.0}) {
      const fs::Vector3 arm = s * r * fs::Vector3(std::cos(phi), 0.0, -std::sin(phi));
      const double pen = std::max(cz + arm.z(), 0.0);
      const fs::Vector3 f(0.0, 0.0, -k * pen);
      w.force += f;
      w.torque += arm.cross(f);
    }
    w.force += fs::Vector3(noise(rng), noise(rng), noise(rng));
    w.torque += fs::Vector3(noise(rng), noise(rng), noise(rng)) * 0.01;
    fs::TaskMeasurement m;
    m.wrench = w;
    m.T_task_tool = fs::Isometry3(Eigen::AngleAxisd(phi, fs::Vector3::UnitY()));
    const auto a = normal->update(m, ok_guard());
    const auto b = nulling->update(m, ok_guard());
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    cz += pending(2);
    phi += pending(4);  // a rotation about the task y axis through the palm centre
    pending = a.increment + b.increment;
  }
  CHECK(std::abs(fs::units::to_deg(phi)) < 0.2);
}

TEST_CASE(
    "a sensor fault, a latched limit or a bad measurement gives a zero increment and the "
    "reason",
    "[control][guard]") {
  fs::HybridConfig cfg;
  cfg.axes[2] = fs::force_axis(1e-5, 1e-3);
  cfg.axes[0] = fs::position_axis(1e-3);
  auto ctl = fs::HybridForceController::make(cfg);
  REQUIRE(ctl.has_value());
  REQUIRE(ctl->set_force_target({fs::Vector3(0.0, 0.0, -3.0), fs::Vector3::Zero()}));
  fs::Isometry3 ref = fs::Isometry3::Identity();
  ref.translation().x() = 0.5;
  REQUIRE(ctl->set_reference(ref));
  const auto m = measure({fs::Vector3(0.0, 0.0, -1.0), fs::Vector3::Zero()}, fs::Vector3::Zero());

  const auto good = ctl->update(m, ok_guard());
  REQUIRE(good.ok());
  CHECK(good.increment(2) > 0.0);  // less push-back than wanted: move into the surface (+z)
  CHECK(good.increment(0) > 0.0);

  SECTION("the monitor's verdict is handed over; a latched limit stops every axis") {
    const auto wrist = ft::lwa3_wrist();
    fs::ThresholdProfile<fs::Vector6> step;
    step.force_lower = fs::units::from_lbf(1.0);
    step.force_upper = fs::units::from_lbf(4.0);
    auto monitor = fs::ThresholdMonitor<ft::Lwa3Wrist>::make(wrist, {step});
    REQUIRE(monitor.has_value());
    fs::Isolated<fs::Vector6> ext;
    ext.value = fs::Vector6::Zero();
    ext.value(2) = -fs::units::from_lbf(5.0);
    const auto tripped = monitor->update(ext, 0.0);
    REQUIRE(tripped.verdict == fs::Verdict::collision);
    const auto c = ctl->update(m, tripped);
    CHECK_FALSE(c.ok());
    CHECK(c.verdict == fs::Verdict::collision);
    CHECK(c.increment.isZero(0.0));
    ext.value(2) = -0.5;  // the force is gone but the limit stays latched
    const auto still = monitor->update(ext, 0.01);
    const auto c2 = ctl->update(m, still);
    CHECK(c2.verdict == fs::Verdict::collision);
    CHECK(c2.increment.isZero(0.0));
    REQUIRE(monitor->acknowledge());
    const auto clear = monitor->update(ext, 0.02);
    CHECK(ctl->update(m, clear).ok());
  }
  SECTION("sensor_fault") {
    const fs::Decision<8> fault;  // default: sensor_fault
    const auto c = ctl->update(m, fault);
    CHECK_FALSE(c.ok());
    CHECK(c.verdict == fs::Verdict::sensor_fault);
    CHECK_FALSE(c.health.ok());
    CHECK(c.increment.isZero(0.0));
  }
  SECTION("a measurement that is not ok") {
    auto bad = m;
    bad.health.set(fs::HealthFlag::saturated, 2);
    const auto c = ctl->update(bad, ok_guard());
    CHECK_FALSE(c.ok());
    CHECK(c.health.has(fs::HealthFlag::saturated));
    CHECK(c.increment.isZero(0.0));
    auto nan = m;
    nan.wrench.force.z() = std::numeric_limits<double>::quiet_NaN();
    const auto c2 = ctl->update(nan, ok_guard());
    CHECK_FALSE(c2.ok());
    CHECK(c2.increment.isZero(0.0));
  }
}

TEST_CASE("deadband, step limit and integral anti-windup per axis", "[control][force]") {
  fs::HybridConfig cfg;
  cfg.axes[2] = fs::force_axis(1e-4, 2e-4);
  cfg.axes[2].deadband = 0.5;
  cfg.axes[2].integral_gain = 1e-3;
  cfg.axes[2].integral_limit = 5e-5;
  auto ctl = fs::HybridForceController::make(cfg);
  REQUIRE(ctl.has_value());
  REQUIRE(ctl->set_force_target({fs::Vector3(0.0, 0.0, -3.0), fs::Vector3::Zero()}));
  // Inside the deadband: nothing.
  auto c = ctl->update(
      measure({fs::Vector3(0.0, 0.0, -3.3), fs::Vector3::Zero()}, fs::Vector3::Zero()), ok_guard());
  CHECK(c.increment(2) == 0.0);
  // A large error: the step is limited and the integral does not wind up.
  for (int n = 0; n < 200; ++n) {
    c = ctl->update(
        measure({fs::Vector3(0.0, 0.0, 0.0), fs::Vector3::Zero()}, fs::Vector3(0, 0, 1e-6 * n)),
        ok_guard());
    CHECK_THAT(c.increment(2), WithinAbs(2e-4, 1e-15));
    CHECK(c.step_limited == 4U);
  }
  CHECK(ctl->integral()(2) == 0.0);
  // A small steady error: the integral grows to its limit and no further.
  for (int n = 0; n < 5000; ++n) {
    c = ctl->update(
        measure({fs::Vector3(0.0, 0.0, -2.0), fs::Vector3::Zero()}, fs::Vector3(0, 0, 1e-3)),
        ok_guard());
  }
  CHECK_THAT(ctl->integral()(2), WithinAbs(5e-5, 1e-15));
  CHECK_THAT(c.increment(2), WithinAbs(1e-4 * 0.5 + 5e-5, 1e-12));
}

TEST_CASE("the hybrid controller refuses bad setups with a message", "[control][force]") {
  fs::HybridConfig cfg;
  cfg.axes[2] = fs::force_axis(0.0, 1e-3);
  auto r = fs::HybridForceController::make(cfg);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.error().message.find("axis 2") != std::string::npos);
  cfg.axes[2] = fs::force_axis(1e-5, 0.0);
  CHECK_FALSE(fs::HybridForceController::make(cfg).has_value());
  cfg.axes[2] = fs::force_axis(1e-5, 1e-3);
  cfg.axes[2].integral_gain = 1.0;  // without a limit
  CHECK_FALSE(fs::HybridForceController::make(cfg).has_value());
  cfg.axes[2].integral_gain = 0.0;
  cfg.gain_margin = 1.5;
  CHECK_FALSE(fs::HybridForceController::make(cfg).has_value());
  fs::NullingConfig nc;
  nc.terms[0].axis = fs::Vector3::Zero();
  CHECK_FALSE(fs::WrenchNulling::make(nc).has_value());
  nc.terms[0].axis = fs::Vector3::UnitY();
  nc.terms[0].expected_stiffness = 1e3;  // the thesis gain is past the bound for 1e3 N m/rad
  const auto refused = fs::WrenchNulling::make(nc);
  REQUIRE_FALSE(refused.has_value());
  CHECK(refused.code() == fs::Errc::out_of_range);
  nc.allow_gain_past_bound = true;
  CHECK(fs::WrenchNulling::make(nc).has_value());
}
