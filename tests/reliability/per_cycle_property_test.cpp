// Property tests of the per-cycle APIs over a million random cases each (fewer in debug and
// sanitizer builds: see reliability_cases()): ordinary, extreme (finite but huge or tiny) and
// non-finite inputs, for isolate(), isolate_collision(), the contact point and wrench estimates,
// ThresholdMonitor, CollisionDetector, MomentumObserver, the control laws (HybridForceController,
// WrenchNulling, Admittance, StiffnessEstimator) and the filters. Each checks the fail-safe rule
// (never ok on a non-finite or not-ok input, outputs NaN or zero as documented when not ok, finite
// figures when ok) and the invariants the API documents (latching, acknowledge, hysteresis,
// reset).
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include <forcesense/chain/chain.hpp>
#include <forcesense/control/admittance.hpp>
#include <forcesense/control/force_to_position.hpp>
#include <forcesense/control/stiffness.hpp>
#include <forcesense/isolation/collision.hpp>
#include <forcesense/isolation/contact.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/observer.hpp>
#include <forcesense/safety/threshold.hpp>
#include <forcesense/signal/filters.hpp>

#include "random_inputs.hpp"
#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

#define PROPERTY(cond) v.check((cond), k, #cond)

namespace {

using forcesense::test::inf;
using JV = ft::K1207i::JointVector;

bool all_nan(const auto& m) {
  return m.array().isNaN().all();
}

void report(const ft::Violations& v, long cases) {
  INFO(cases << " cases; first violation: " << v.first);
  CHECK(v.count == 0);
}

}  // namespace

TEST_CASE("isolate is ok only on finite, healthy inputs and is all NaN otherwise",
          "[reliability][isolation]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  const auto joints = ft::k1207i_joints();
  const auto wrist = ft::lwa3_wrist();
  ft::K1207iState js;
  ft::Lwa3State ws(ft::lwa3_arm());
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    fs::Payload payload;
    payload.mass = in.value(d, 5.0);
    payload.cog_tool = in.vector<fs::Vector3>(d, 0.2);
    const bool payload_ok =
        std::isfinite(payload.mass) && payload.mass >= 0.0 && payload.cog_tool.allFinite();
    if (k % 2 == 0) {
      const JV q = in.vector<JV>(d, 3.2);
      PROPERTY(js.update(q) == q.allFinite());
      fs::SensorSample<JV> s;
      s.value = in.vector<JV>(d, 600.0);
      s.stamp = in.value(d, 100.0);
      s.status.bits = in.bits() % 8 == 0 ? static_cast<std::uint32_t>(in.bits() % 512) : 0U;
      const JV bias = in.vector<JV>(d, 10.0);
      const auto e = fs::isolate(joints, js, s, payload, bias);
      const bool inputs_ok = q.allFinite() && s.value.allFinite() && std::isfinite(s.stamp) &&
                             bias.allFinite() && payload_ok && s.status.ok();
      PROPERTY(!e.ok() || inputs_ok);
      PROPERTY(e.ok() ? e.value.allFinite() : all_nan(e.value));
    } else {
      const ft::Lwa3::JointVector q = in.vector<ft::Lwa3::JointVector>(d, 3.2);
      PROPERTY(ws.update(q) == q.allFinite());
      fs::SensorSample<fs::Vector6> s;
      s.value = in.vector<fs::Vector6>(d, 100.0);
      s.stamp = in.value(d, 100.0);
      const fs::Vector6 bias = in.vector<fs::Vector6>(d, 10.0);
      const auto e = fs::isolate(wrist, ws, s, payload, bias);
      const bool inputs_ok = q.allFinite() && s.value.allFinite() && std::isfinite(s.stamp) &&
                             bias.allFinite() && payload_ok;
      PROPERTY(!e.ok() || inputs_ok);
      PROPERTY(e.ok() ? e.value.allFinite() : all_nan(e.value));
    }
  }
  report(v, cases);
}

TEST_CASE(
    "a contact line or point is finite, unit and pushing into its surface when ok, NaN "
    "otherwise",
    "[reliability][isolation]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    const fs::Wrench w{in.vector<fs::Vector3>(d, 50.0), in.vector<fs::Vector3>(d, 5.0)};
    const double threshold = in.bits() % 16 == 0 ? in.value(d, 10.0) : 1.0;
    const auto line = fs::line_of_action(w, threshold);
    PROPERTY(!line.ok() ||
             (w.all_finite() && std::isfinite(line.force) && line.force >= threshold &&
              line.point.allFinite() && std::abs(line.direction.norm() - 1.0) < 1e-12 &&
              std::isfinite(line.moment_residual)));
    PROPERTY(line.ok() || (all_nan(line.point) && all_nan(line.direction)));
    fs::ContactPoint c;
    switch (in.bits() % 3) {
      case 0: {
        fs::PlaneSurface plane;
        plane.point = in.vector<fs::Vector3>(d, 0.1);
        plane.normal = in.vector<fs::Vector3>(d, 1.0);
        c = fs::contact_point(w, plane, threshold);
        break;
      }
      case 1: {
        fs::SphereSurface sphere;
        sphere.centre = in.vector<fs::Vector3>(d, 0.1);
        sphere.radius = std::abs(in.value(d, 0.05));
        c = fs::contact_point(w, sphere, threshold);
        break;
      }
      default: {
        fs::CylinderSurface cyl;
        cyl.point = in.vector<fs::Vector3>(d, 0.1);
        cyl.axis = in.vector<fs::Vector3>(d, 1.0);
        cyl.radius = std::abs(in.value(d, 0.05));
        cyl.half_length = in.bits() % 2 ? std::abs(in.value(d, 0.1)) : inf;
        c = fs::contact_point(w, cyl, threshold);
        break;
      }
    }
    PROPERTY(!c.ok() ||
             (line.ok() && c.point.allFinite() && std::abs(c.normal.norm() - 1.0) < 1e-9 &&
              line.direction.dot(c.normal) < 0.0));
    PROPERTY(c.ok() || (all_nan(c.point) && all_nan(c.normal)));
  }
  report(v, cases);
}

TEST_CASE(
    "isolate_collision is confident only on a finite, detected, explained and unambiguous fit, "
    "and all NaN on bad input",
    "[reliability][isolation]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  const ft::K1207iJoints joints = ft::k1207i_joints();
  std::array<fs::ContactCandidate, 8> candidates;
  for (int c = 0; c < 8; ++c) {
    auto& cand = candidates[static_cast<std::size_t>(c)];
    cand.body = 3 + c % 5;
    cand.p_body = fs::Vector3(0.05 * (c % 3), 0.04, 0.02 * c);
    cand.n_body = fs::Vector3(0.3, 1.0, 0.2 * (c % 2)).normalized();
  }
  fs::CollisionOptions<7> options;
  options.noise_sigma = JV::Constant(0.5);
  ft::K1207iState state;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    const bool state_ok = state.update(in.vector<JV>(d, 3.0));
    const JV r = in.vector<JV>(d, in.bits() % 2 ? 40.0 : 2.0);
    fs::CollisionOptions<7> o = options;
    if (in.bits() % 16 == 0) {
      o.noise_sigma(static_cast<Eigen::Index>(in.bits() % 7)) = in.value(d, 1.0);
    }
    const auto e = fs::isolate_collision(joints, state, r, std::span(candidates), o);
    PROPERTY(!e.ok() || (state_ok && r.allFinite()));
    PROPERTY(e.ok() || (!e.confident && e.body == -1 && all_nan(e.point_base) && all_nan(e.force) &&
                        std::isnan(e.chi2)));
    PROPERTY(!e.ok() || (std::isfinite(e.chi2_null) && e.chi2_null >= 0.0 && !(e.chi2 < 0.0) &&
                         !(e.likelihood_ratio < 0.0) && !(e.likelihood_ratio > 1.0)));
    PROPERTY(!e.confident ||
             (e.detected && e.fit_ok && !e.ambiguous && e.point_base.allFinite() &&
              e.point_body.allFinite() && e.force.allFinite() && std::isfinite(e.chi2) &&
              e.body >= 3 && std::string_view(e.reason).empty()));
  }
  report(v, cases);
}

TEST_CASE("a wrench estimate is finite when ok, well conditioned when trusted, all NaN otherwise",
          "[reliability][isolation]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  using Map = Eigen::Matrix<double, 7, 6>;
  using Vec = Eigen::Matrix<double, 7, 1>;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    Map map = in.vector<Eigen::Matrix<double, 42, 1>>(d, 1.0).reshaped(7, 6);
    if (in.bits() % 8 == 0) {
      map.col(static_cast<Eigen::Index>(in.bits() % 6)).setZero();  // an unobservable direction
    }
    const Vec r = in.vector<Vec>(d, 20.0);
    Vec sd = in.vector<Vec>(d, 1.0).cwiseAbs();
    if (in.bits() % 4 != 0) {
      sd = sd.cwiseMax(1e-3);
    }
    fs::WrenchEstimateOptions o;
    o.part = static_cast<fs::WrenchPart>(in.bits() % 3);
    const auto e = fs::estimate_wrench<7>(map, r, sd, o);
    const bool valid =
        map.allFinite() && r.allFinite() && sd.allFinite() && (sd.array() > 0.0).all();
    PROPERTY(!e.health.ok() || valid);
    // The condition number is +Inf when the rank is short (documented), never NaN when ok.
    PROPERTY(!e.ok() || (e.wrench.all_finite() && e.covariance.allFinite() && e.condition >= 1.0 &&
                         e.rank >= 0 && e.rank <= 6));
    PROPERTY(!e.ok() || std::isfinite(e.condition) || e.near_singular);
    PROPERTY(!e.trusted() || e.condition <= o.max_condition);
    PROPERTY(e.health.ok() || (all_nan(e.wrench.force) && all_nan(e.wrench.torque) &&
                               all_nan(e.covariance) && e.rank == 0));
  }
  report(v, cases);
}

TEST_CASE(
    "the threshold monitor is fail-safe, latches until acknowledged and keeps its "
    "hysteresis",
    "[reliability][threshold]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  using Wrist = ft::Lwa3Wrist;
  const Wrist wrist = ft::lwa3_wrist();
  // Moment norm about a point 2 m out (forces not limited): the moment there is n - p x f.
  fs::ThresholdProfile<fs::Vector6> p;
  p.moment_lower = 1.0;
  p.moment_upper = 4.0;
  p.lower(2) = 20.0;
  p.upper(2) = 80.0;
  p.hysteresis = 0.2;
  p.point = fs::Vector3(2.0, -1.5, 1.0);
  auto monitor = fs::ThresholdMonitor<Wrist>::make(wrist, {p});
  REQUIRE(monitor.has_value());
  fs::Verdict previous = fs::Verdict::ok;
  bool previous_valid = false;
  bool previous_below_lower = false;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    // Mostly small readings around the limits, so that contact, latch and clear all happen.
    fs::Isolated<fs::Vector6> e;
    e.value = in.vector<fs::Vector6>(d, in.bits() % 4 == 0 ? 40.0 : 2.0);
    if (in.bits() % 16 == 0) {
      e.health.set(fs::HealthFlag::stale);
    }
    const double stamp = in.value(d, 100.0);
    const bool was_latched = monitor->latched();
    if (in.bits() % 8 == 0) {
      const bool cleared = monitor->acknowledge();
      PROPERTY(cleared == !monitor->latched());
      PROPERTY(!was_latched || !cleared || (previous_valid && previous_below_lower));
    }
    const bool latched_before = monitor->latched();
    const auto r = monitor->update(e, stamp);
    const bool valid = e.ok() && e.value.allFinite() && std::isfinite(stamp);
    // Reference channels: |f_z|, and the moment norm about the point.
    const fs::Vector3 f = e.value.head<3>();
    const fs::Vector3 n = e.value.tail<3>() - p.point.cross(f);
    const double fz = std::abs(e.value(2));
    const double mn = n.norm();
    PROPERTY(!r.ok() || valid);
    PROPERTY(valid || (r.verdict == fs::Verdict::sensor_fault && std::isnan(r.ratio)));
    PROPERTY(valid || monitor->latched() == latched_before);
    PROPERTY(!latched_before || monitor->latched());
    PROPERTY(!r.ok() || (std::isfinite(r.ratio) && r.ratio <= 1.0 && r.health.ok()));
    PROPERTY(!r.ok() || (fz <= p.lower(2) && mn <= p.moment_lower));
    if (valid && std::isfinite(mn)) {
      PROPERTY((fz > p.upper(2) || mn > p.moment_upper) <= monitor->latched());
      PROPERTY(!monitor->latched() || r.verdict == fs::Verdict::collision);
      // Hysteresis: a contact stays until every channel is below lower * (1 - hysteresis).
      const bool clear =
          fz < p.lower(2) * (1.0 - p.hysteresis) && mn < p.moment_lower * (1.0 - p.hysteresis);
      if (previous == fs::Verdict::contact && !clear) {
        PROPERTY(r.verdict != fs::Verdict::ok);
      }
      previous_below_lower = fz <= p.lower(2) && mn <= p.moment_lower;
    }
    previous_valid = valid && r.verdict != fs::Verdict::sensor_fault;
    if (r.verdict != fs::Verdict::sensor_fault) {
      previous = r.verdict;
    }
  }
  report(v, cases);
}

TEST_CASE(
    "the collision detector is never ok on bad input, latches until reset and bands "
    "every monitored joint",
    "[reliability][collision]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  using Joints = ft::K1207iJoints;
  const Joints joints = ft::k1207i_joints();
  fs::CollisionConfig<JV> config;
  config.threshold = JV::Constant(25.0);
  config.threshold(6) = inf;
  config.velocity_gain = JV::Constant(2.0);
  config.acceleration_gain = JV::Constant(0.5);
  config.average = 2;
  config.debounce_m = 2;
  config.debounce_n = 3;
  auto detector = fs::CollisionDetector<Joints>::make(config);
  REQUIRE(detector.has_value());
  ft::K1207iState state;
  REQUIRE(state.update(JV::Constant(0.3)));
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    if (in.bits() % 64 == 0) {
      detector->reset();
      PROPERTY(!detector->latched());
    }
    fs::Isolated<JV> e;
    e.value = in.vector<JV>(d, in.bits() % 4 == 0 ? 60.0 : 10.0);
    const JV qd = in.vector<JV>(d, 2.0);
    const JV qdd = in.vector<JV>(d, 10.0);
    const double stamp = in.value(d, 100.0);
    const bool latched_before = detector->latched();
    const auto r = detector->update(joints, state, e, stamp, fs::Payload{}, qd, qdd);
    const bool valid =
        e.value.allFinite() && qd.allFinite() && qdd.allFinite() && std::isfinite(stamp);
    PROPERTY(!r.ok() || valid);
    PROPERTY(valid || r.verdict == fs::Verdict::sensor_fault);
    PROPERTY(!latched_before || detector->latched());
    PROPERTY(!r.fresh || !detector->latched() || r.verdict == fs::Verdict::collision ||
             r.verdict == fs::Verdict::sensor_fault);
    PROPERTY(!(r.ok() && r.fresh) || (std::isfinite(r.ratio) && std::isfinite(r.stamp)));
    if (in.bits() % 8 == 0) {
      // acknowledge() re-arms only after a good data point within rearm_fraction of the band.
      const bool was = detector->latched();
      const bool ack = detector->acknowledge();
      PROPERTY(ack == !detector->latched());
      PROPERTY(!was || !ack || r.verdict != fs::Verdict::sensor_fault);
      PROPERTY(!was || !ack || !r.fresh || r.ratio < config.rearm_fraction);
    }
  }
  report(v, cases);
}

TEST_CASE("the momentum observer is never ok on bad input and its residual is finite when ok",
          "[reliability][observer]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  using Vec = Arm::JointVector;
  fs::ObserverConfig<Arm> config;
  config.gain = Vec::Constant(50.0);
  config.threshold = Vec::Constant(10.0);
  config.max_period = 0.01;
  auto observer = fs::MomentumObserver<Arm>::make(Arm{}, config);
  REQUIRE(observer.has_value());
  double stamp = 0.0;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    if (in.bits() % 64 == 0) {
      observer->reset();
      PROPERTY(!observer->latched());
    }
    const Vec q = in.vector<Vec>(d, 3.0);
    const Vec qd = in.vector<Vec>(d, 2.0);
    const Vec tau = in.vector<Vec>(d, 50.0);
    const auto u = in.bits() % 32;
    stamp = u == 0 ? in.value(d, 1e3) : stamp + (u == 1 ? 0.0 : 0.001);
    const bool latched_before = observer->latched();
    const auto r = observer->update(q, qd, tau, stamp);
    const bool valid = q.allFinite() && qd.allFinite() && tau.allFinite() && std::isfinite(stamp);
    PROPERTY(!r.ok() || valid);
    PROPERTY(!r.ok() ||
             (r.health.ok() && std::isfinite(r.ratio) && observer->residual().allFinite()));
    PROPERTY(r.ok() || r.verdict == fs::Verdict::collision ||
             r.verdict == fs::Verdict::sensor_fault);
    PROPERTY(!latched_before || observer->latched());
    PROPERTY(!observer->latched() || r.verdict != fs::Verdict::ok);
    if (!std::isfinite(stamp)) {
      stamp = 0.0;
    }
  }
  report(v, cases);
}

namespace {

fs::TaskMeasurement random_measurement(ft::RandomInputs& in, ft::Draw d) {
  fs::TaskMeasurement m;
  m.wrench = fs::Wrench{in.vector<fs::Vector3>(d, 50.0), in.vector<fs::Vector3>(d, 5.0)};
  m.T_task_tool = fs::Isometry3::Identity();
  m.T_task_tool.translation() = in.vector<fs::Vector3>(d, 0.5);
  m.T_task_tool.rotate(Eigen::AngleAxisd(in.value(d, 3.0), fs::Vector3::UnitZ()));
  if (in.bits() % 16 == 0) {
    m.health.set(fs::HealthFlag::stale);
  }
  return m;
}

}  // namespace

TEST_CASE(
    "the hybrid force controller commands a finite, bounded step only when ok and holds "
    "otherwise",
    "[reliability][control]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  fs::HybridConfig cfg;
  cfg.axes[0] = fs::position_axis(1e-3);
  cfg.axes[2] = fs::force_axis(1e-5, 1e-3);
  cfg.axes[2].integral_gain = 1e-4;
  cfg.axes[2].integral_limit = 1e-4;
  cfg.axes[5] = fs::force_axis(1e-3, 1e-2);
  auto ctl = fs::HybridForceController::make(cfg);
  REQUIRE(ctl.has_value());
  REQUIRE(ctl->set_force_target({fs::Vector3(0.0, 0.0, -5.0), fs::Vector3::Zero()}));
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    const fs::TaskMeasurement m = random_measurement(in, d);
    fs::Decision<6> guard;
    guard.verdict = static_cast<fs::Verdict>(in.bits() % 4);
    const auto c = ctl->update(m, guard);
    const bool valid = m.wrench.all_finite() && m.T_task_tool.matrix().allFinite() &&
                       m.health.ok() && !fs::must_stop(guard.verdict);
    PROPERTY(!c.ok() || valid);
    PROPERTY(c.ok() || c.increment.isZero(0.0));
    PROPERTY(c.verdict == guard.verdict);
    PROPERTY(!c.ok() || (c.increment.allFinite() && std::abs(c.increment(0)) <= 1e-3 &&
                         std::abs(c.increment(2)) <= 1e-3 && std::abs(c.increment(5)) <= 1e-2));
  }
  report(v, cases);
}

TEST_CASE("wrench nulling commands a finite rotation within its step limit only when ok",
          "[reliability][control]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  fs::NullingConfig cfg;
  cfg.count = 2;
  cfg.terms[1].component = 0;
  cfg.terms[1].axis = fs::Vector3(1.0, 1.0, 0.0);
  cfg.terms[1].gain = 1e-3;
  cfg.deadband = 0.1;
  auto law = fs::WrenchNulling::make(cfg);
  REQUIRE(law.has_value());
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    const fs::TaskMeasurement m = random_measurement(in, d);
    fs::Decision<6> guard;
    guard.verdict = static_cast<fs::Verdict>(in.bits() % 4);
    const auto c = law->update(m, guard);
    PROPERTY(!c.ok() || (m.ok() && !fs::must_stop(guard.verdict)));
    PROPERTY(c.ok() || c.increment.isZero(0.0));
    PROPERTY(c.verdict == guard.verdict);
    PROPERTY(c.increment.head<3>().isZero(0.0));
    PROPERTY(!c.ok() || (c.increment.allFinite() &&
                         c.increment.tail<3>().norm() <= cfg.max_step * (1.0 + 1e-12)));
  }
  report(v, cases);
}

TEST_CASE(
    "the admittance law steps finitely within its limits only when ok, and a fault stops it "
    "until a new start",
    "[reliability][control]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  fs::AdmittanceConfig cfg;
  cfg.axes[1].stiffness = 200.0;
  cfg.axes[4].active = false;
  auto law = fs::Admittance::make(cfg);
  REQUIRE(law.has_value());
  fs::Decision<6> free_guard;
  free_guard.verdict = fs::Verdict::ok;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    if (!law->running() && in.bits() % 4 == 0) {
      PROPERTY(law->start(0.0, 0.0, free_guard).ok());
    }
    const fs::TaskMeasurement m = random_measurement(in, d);
    fs::Decision<6> guard;
    guard.verdict = in.bits() % 8 == 0 ? static_cast<fs::Verdict>(in.bits() % 4) : fs::Verdict::ok;
    const fs::Wrench desired = in.bits() % 8 == 0 ? fs::Wrench{in.vector<fs::Vector3>(d, 10.0),
                                                               in.vector<fs::Vector3>(d, 1.0)}
                                                  : fs::Wrench::Zero();
    const bool was_running = law->running();
    const auto c = law->update(m, guard, desired);
    const bool valid = m.ok() && !fs::must_stop(guard.verdict) && desired.all_finite();
    PROPERTY(!c.ok() || (valid && was_running));
    PROPERTY(c.ok() || c.increment.isZero(0.0));
    PROPERTY(valid || !law->running());
    PROPERTY(!law->running() || (law->displacement().allFinite() && law->velocity().allFinite()));
    PROPERTY(!c.ok() || c.increment(4) == 0.0);
    bool within = c.increment.allFinite();
    for (int i = 0; i < 6; ++i) {
      within = within && std::abs(c.increment(i)) <=
                             cfg.axes[static_cast<std::size_t>(i)].max_step * (1.0 + 1e-12);
    }
    PROPERTY(!c.ok() || within);
  }
  report(v, cases);
}

TEST_CASE("the stiffness estimate is finite and positive whenever valid, NaN otherwise",
          "[reliability][control]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  fs::StiffnessEstimator<16> est(1e-6, 6);
  double x = 0.0;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    if (in.bits() % 256 == 0) {
      est.reset();
      PROPERTY(!est.valid());
    }
    // Mostly a contact (f = -k x + noise) with random jumps, sometimes any value at all.
    const auto u = in.bits() % 8;
    x = u == 0 ? in.value(d, 1.0) : x + 1e-4 * (in.unit() - 0.3);
    const double f =
        u == 1 ? in.value(d, 1e3) : -500.0 * x + 0.01 * in.value(ft::Draw::ordinary, 1.0);
    (void)est.add(x, f);
    PROPERTY(!est.valid() || (std::isfinite(est.stiffness()) && est.stiffness() > 0.0));
    PROPERTY(est.valid() || std::isnan(est.stiffness()));
    PROPERTY(est.pairs() >= 0 && est.pairs() <= 16 * 15 / 2);
    if (!std::isfinite(x)) {
      x = 0.0;
    }
  }
  report(v, cases);
}

TEST_CASE("the filters are ok only on finite samples and NaN otherwise", "[reliability][filters]") {
  ft::RandomInputs in;
  ft::Violations v;
  const long cases = ft::reliability_cases();
  fs::BlockAverage<double, 4> block;
  fs::RunningAverage<double, 5> running;
  auto low = fs::LowPass<double>::from_alpha(0.2);
  REQUIRE(low.has_value());
  fs::SpikeGuard<double, 3> spike;
  long bad_block = -1;  // last sample index of the block holding a bad sample
  long since_bad = 5;   // valid samples since the last bad one
  bool low_ok_since_bad = false;
  for (long k = 0; k < cases; ++k) {
    const ft::Draw d = in.draw();
    const double x = in.value(d, 100.0);
    const bool good = std::isfinite(x);
    since_bad = good ? since_bad + 1 : 0;
    if (!good) {
      bad_block = k - k % 4 + 3;
    }
    const auto b = block.push(x);
    PROPERTY(b.has_value() == (k % 4 == 3));
    if (b) {
      PROPERTY(b->ok() ? std::isfinite(b->value) : true);
      PROPERTY(!b->ok() || bad_block != k);
    }
    const auto r = running.push(x);
    PROPERTY(r.ok() ? std::isfinite(r.value) : std::isnan(r.value));
    PROPERTY(!r.ok() || since_bad >= 5);
    const auto l = low->push(x);
    PROPERTY(l.ok() ? std::isfinite(l.value) : std::isnan(l.value));
    PROPERTY(good || !l.ok());
    low_ok_since_bad = good && (low_ok_since_bad || l.ok());
    const auto s = spike.push(x);
    PROPERTY(s.ok() ? std::isfinite(s.value) : std::isnan(s.value));
    PROPERTY(!s.ok() || since_bad >= 3);
  }
  report(v, cases);
}
