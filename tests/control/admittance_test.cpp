// Admittance (control/admittance.hpp) and the sign convention (control/task.hpp): a person's push
// on the LWA3's tool moves it along the push through the whole chain (wrist reading, isolation,
// task frame, law, differential IK), for the admittance and the force law; setup checks of the
// discretisation; start refused on a stale bias or a contact; blended parameter changes; hold
// and re-anchor on failure.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include <forcesense/chain/ik.hpp>
#include <forcesense/control/admittance.hpp>
#include <forcesense/control/force_to_position.hpp>
#include <forcesense/control/task.hpp>
#include <forcesense/isolation/external.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

fs::Decision<8> guard(fs::Verdict v) {
  fs::Decision<8> d;
  d.verdict = v;
  return d;
}

fs::TaskMeasurement measure(const fs::Wrench& w) {
  fs::TaskMeasurement m;
  m.wrench = w;
  return m;
}

// A person pushes the LWA3's tool with `push` [N, base axes] for 30 cycles; the law's command
// goes through the task frame (the tool's pose at the start, so its axes are not the base's) and
// the differential IK. Returns the tool's displacement [m, base axes].
template <class Law>
fs::Vector3 push_the_tool(Law& law, const fs::Vector3& push) {
  const auto wrist = ft::lwa3_wrist();
  const ft::Lwa3 arm = ft::lwa3_arm();
  fs::IkOptions options;
  options.cycle_period = 0.01;
  auto ik = fs::DifferentialIk<ft::Lwa3>::make(options);
  REQUIRE(ik.has_value());
  ft::Lwa3State state(arm);
  ft::Lwa3::JointVector q;
  q << 0.3, 0.7, -0.2, 1.1, 0.4, 0.6, -0.3;
  REQUIRE(state.update(q));
  const fs::Isometry3 T_base_task = state.T_base_body(ft::Lwa3::tool);
  const fs::Vector3 start = T_base_task.translation();
  const fs::Payload payload{};
  const fs::Vector6 bias = fs::Vector6::Constant(0.2);
  for (int n = 0; n < 30; ++n) {
    REQUIRE(state.update(q));
    ft::Lwa3Wrist::Sample s;
    s.value = wrist.internal(state, payload) + bias +
              wrist.contact_map(state, ft::Lwa3::tool, fs::Vector3::Zero()) * push;
    s.stamp = 0.01 * n;
    s.sequence = static_cast<std::uint32_t>(n);
    const auto ext = fs::isolate(wrist, state, s, payload, bias);
    REQUIRE(ext.ok());
    const auto m = fs::task_measurement(wrist, state, ext, T_base_task);
    REQUIRE(m.ok());
    const auto cmd = law.update(m, guard(fs::Verdict::contact));
    REQUIRE(cmd.ok());
    const fs::Vector6 dx = fs::tool_increment(cmd.increment, T_base_task,
                                              state.T_base_body(ft::Lwa3::tool).translation());
    const auto step = ik->solve(state, dx, fs::IkMode::pose);
    REQUIRE(step.ok());
    q += step.dq;
  }
  REQUIRE(state.update(q));
  return state.T_base_body(ft::Lwa3::tool).translation() - start;
}

}  // namespace

TEST_CASE("a push moves the arm along the push, as the person pushing it expects",
          "[control][convention]") {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 4; ++trial) {
    const fs::Vector3 dir = trial == 0 ? fs::Vector3::UnitX() : ft::random_unit_vector(rng);
    CAPTURE(dir.transpose());
    SECTION("admittance") {
      fs::AdmittanceConfig cfg;
      auto adm = fs::Admittance::make(cfg);
      REQUIRE(adm.has_value());
      REQUIRE(adm->start(0.0, 0.0, guard(fs::Verdict::ok)).ok());
      const fs::Vector3 moved = push_the_tool(*adm, 5.0 * dir);
      CHECK(moved.norm() > 1e-3);
      CHECK(moved.normalized().dot(dir) > 0.99);
    }
    SECTION("force law with a zero target (the tool gives way)") {
      fs::HybridConfig cfg;
      for (int a = 0; a < 3; ++a) {
        cfg.axes[static_cast<std::size_t>(a)] = fs::force_axis(1e-4, 2e-3);
      }
      auto ctl = fs::HybridForceController::make(cfg);
      REQUIRE(ctl.has_value());
      const fs::Vector3 moved = push_the_tool(*ctl, 5.0 * dir);
      CHECK(moved.norm() > 1e-3);
      CHECK(moved.normalized().dot(dir) > 0.99);
    }
  }
}

TEST_CASE("admittance refuses a zero or negative mass and an unstable discretisation",
          "[control][admittance]") {
  fs::AdmittanceConfig cfg;
  cfg.axes[1].mass = 0.0;
  auto r = fs::Admittance::make(cfg);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.error().message.find("axis 1") != std::string::npos);
  cfg.axes[1].mass = -2.0;
  CHECK_FALSE(fs::Admittance::make(cfg).has_value());
  cfg = {};
  cfg.axes[0].damping = 400.0;  // h D / M = 2: the velocity flips sign each cycle
  r = fs::Admittance::make(cfg);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.error().message.find("h D / M") != std::string::npos);
  cfg = {};
  cfg.axes[0].stiffness = 1e5;  // h^2 K / M = 5
  r = fs::Admittance::make(cfg);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.error().message.find("h^2 K / M") != std::string::npos);
  cfg.cycle_period = 1e-3;  // the same spring is fine at 1 kHz
  CHECK(fs::Admittance::make(cfg).has_value());
  cfg = {};
  cfg.axes[3].active = false;
  cfg.axes[3].mass = 0.0;  // an inactive axis is not checked
  CHECK(fs::Admittance::make(cfg).has_value());
}

TEST_CASE("the stability check matches the simulated response", "[control][admittance]") {
  // Just inside and just outside Jury's bound 2 h D + h^2 K < 4 M: free decay of x from 1 mm.
  for (const double margin : {0.98, 1.02}) {
    CAPTURE(margin);
    const double h = 0.01;
    const double M = 1.0;
    const double D = 10.0;
    const double K = margin * (4.0 * M - 2.0 * h * D) / (h * h);
    fs::AdmittanceConfig cfg;
    cfg.cycle_period = h;
    cfg.axes[0].mass = M;
    cfg.axes[0].damping = D;
    cfg.axes[0].stiffness = K;
    cfg.axes[0].max_step = 1.0;
    const bool accepted = fs::Admittance::make(cfg).has_value();
    double x = 1e-3;
    double v = 0.0;
    for (int n = 0; n < 2000; ++n) {
      v += h * (-D * v - K * x) / M;
      x += h * v;
    }
    CHECK(accepted == (std::abs(x) < 1e-3));
  }
}

TEST_CASE("admittance refuses to start on a stale bias or a contact", "[control][admittance]") {
  fs::AdmittanceConfig cfg;
  cfg.max_bias_age = 30.0;
  auto adm = fs::Admittance::make(cfg);
  REQUIRE(adm.has_value());
  const auto push = measure({fs::Vector3(5.0, 0.0, 0.0), fs::Vector3::Zero()});
  // Not started: holds.
  auto c = adm->update(push, guard(fs::Verdict::ok));
  CHECK_FALSE(c.ok());
  CHECK(c.increment.isZero(0.0));
  const fs::Status old = adm->start(31.0, 0.0, guard(fs::Verdict::ok));
  CHECK_FALSE(old.ok());
  CHECK(old.error().message.find("tare again") != std::string::npos);
  CHECK_FALSE(adm->start(1.0, fs::units::from_deg(5.0), guard(fs::Verdict::ok)).ok());
  CHECK_FALSE(
      adm->start(std::numeric_limits<double>::quiet_NaN(), 0.0, guard(fs::Verdict::ok)).ok());
  const fs::Status touching = adm->start(1.0, 0.0, guard(fs::Verdict::contact));
  CHECK_FALSE(touching.ok());
  CHECK(touching.error().message.find("contact") != std::string::npos);
  CHECK_FALSE(adm->start(1.0, 0.0, guard(fs::Verdict::sensor_fault)).ok());
  CHECK_FALSE(adm->running());
  REQUIRE(adm->start(1.0, 0.0, guard(fs::Verdict::ok)).ok());
  CHECK(adm->running());
  c = adm->update(push, guard(fs::Verdict::contact));  // contact while running is the point
  CHECK(c.ok());
  CHECK(c.increment(0) > 0.0);
}

TEST_CASE("on any failure admittance holds, and a restart re-anchors instead of replaying",
          "[control][admittance]") {
  fs::AdmittanceConfig cfg;
  cfg.axes[0].stiffness = 200.0;  // springs back toward the anchor
  auto adm = fs::Admittance::make(cfg);
  REQUIRE(adm.has_value());
  REQUIRE(adm->start(0.0, 0.0, guard(fs::Verdict::ok)).ok());
  const auto push = measure({fs::Vector3(5.0, 0.0, 0.0), fs::Vector3::Zero()});
  const auto none = measure({fs::Vector3::Zero(), fs::Vector3::Zero()});
  for (int n = 0; n < 100; ++n) {
    REQUIRE(adm->update(push, guard(fs::Verdict::contact)).ok());
  }
  REQUIRE(adm->displacement()(0) > 0.01);
  SECTION("sensor fault") {
    const auto c = adm->update(push, guard(fs::Verdict::sensor_fault));
    CHECK_FALSE(c.ok());
    CHECK(c.increment.isZero(0.0));
  }
  SECTION("latched limit") {
    const auto c = adm->update(push, guard(fs::Verdict::collision));
    CHECK(c.verdict == fs::Verdict::collision);
    CHECK(c.increment.isZero(0.0));
  }
  SECTION("NaN reading") {
    auto bad = push;
    bad.wrench.torque.y() = std::numeric_limits<double>::infinity();
    const auto c = adm->update(bad, guard(fs::Verdict::ok));
    CHECK_FALSE(c.ok());
    CHECK(c.increment.isZero(0.0));
  }
  CHECK_FALSE(adm->running());
  CHECK(adm->velocity().isZero(0.0));
  // Good data again: still holding until restarted.
  CHECK(adm->update(none, guard(fs::Verdict::ok)).increment.isZero(0.0));
  REQUIRE(adm->start(0.0, 0.0, guard(fs::Verdict::ok)).ok());
  CHECK(adm->displacement().isZero(0.0));
  // With no force the spring has nothing to pull back to: the old anchor is not replayed.
  const auto c = adm->update(none, guard(fs::Verdict::ok));
  REQUIRE(c.ok());
  CHECK(c.increment.isZero(0.0));
}

TEST_CASE("admittance parameter changes at run time are blended, with no jump",
          "[control][admittance]") {
  fs::AdmittanceConfig cfg;
  cfg.blend_time = 0.5;
  auto adm = fs::Admittance::make(cfg);
  REQUIRE(adm.has_value());
  REQUIRE(adm->start(0.0, 0.0, guard(fs::Verdict::ok)).ok());
  const auto push = measure({fs::Vector3(4.0, 0.0, 0.0), fs::Vector3::Zero()});
  double last = 0.0;
  for (int n = 0; n < 100; ++n) {
    last = adm->update(push, guard(fs::Verdict::contact)).increment(0);
  }
  CHECK_THAT(last, WithinRel(4.0 / 40.0 * cfg.cycle_period, 1e-3));  // F / D per cycle
  auto stiffer = cfg.axes;
  for (auto& a : stiffer) {
    a.damping = 160.0;
    a.mass = 8.0;
  }
  REQUIRE(adm->set_parameters(stiffer).ok());
  CHECK(adm->blending());
  double biggest_change = 0.0;
  double prev = last;
  for (int n = 0; n < 100; ++n) {
    const auto p = adm->current();
    CHECK(p[0].damping >= 40.0 - 1e-12);
    CHECK(p[0].damping <= 160.0 + 1e-12);
    if (n == 1) {
      // One cycle in: 1/50 of the way.
      CHECK_THAT(p[0].damping, WithinRel(40.0 + 120.0 * 0.01 / 0.5, 1e-9));
    }
    const double inc = adm->update(push, guard(fs::Verdict::contact)).increment(0);
    biggest_change = std::max(biggest_change, std::abs(inc - prev));
    prev = inc;
  }
  CHECK_FALSE(adm->blending());
  CHECK_THAT(prev, WithinRel(4.0 / 160.0 * cfg.cycle_period, 1e-2));
  // The step changes smoothly: each cycle by far less than the whole change of 7.5e-4 m.
  CHECK(biggest_change < 0.05 * (last - 4.0 / 160.0 * cfg.cycle_period));
  // An unstable target is refused and nothing changes.
  auto bad = stiffer;
  bad[2].stiffness = 1e6;
  const fs::Status s = adm->set_parameters(bad);
  CHECK_FALSE(s.ok());
  CHECK(adm->current()[2].stiffness == 0.0);
}
