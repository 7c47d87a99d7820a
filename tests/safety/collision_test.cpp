// CollisionDetector (safety/collision.hpp): hand-computed band cases, a synthetic RRC K1207i run
// (the library's gravity model, noise, an injected push on link 5: detected, which joint fired,
// latency = averaging + debounce), the latch, every bad input giving sensor_fault, a payload
// mismatch reported as such, and a payload change at run time without a false alarm.
#include <cmath>
#include <limits>
#include <random>

#include <forcesense/core/units.hpp>
#include <forcesense/safety/collision.hpp>

#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Joints = ft::K1207iJoints;
using JV = ft::K1207i::JointVector;
using Detector = fs::CollisionDetector<Joints>;

namespace {

using forcesense::test::inf;

// Thesis Table 6-4 (shared/data/thesis/rrc_k1207i_thresholds.csv) [in lbf]; joint 7 unused.
JV rrc_thresholds() {
  JV t;
  t << 200, 100, 60, 90, 10, 10, inf;
  return t.unaryExpr([](double v) { return fs::units::from_inlbf(v); });
}

fs::Isolated<JV> residual(const JV& r) {
  fs::Isolated<JV> e;
  e.value = r;
  return e;
}

// The thesis' calibration pose for joints 2, 4, 6 [deg].
JV pose_deg(double a, double b, double c, double d, double e, double f, double g) {
  JV q;
  q << a, b, c, d, e, f, g;
  return q.unaryExpr([](double v) { return fs::units::from_deg(v); });
}

}  // namespace

TEST_CASE("the collision configuration is checked when it is built", "[safety][collision]") {
  fs::CollisionConfig<JV> c;
  c.threshold = rrc_thresholds();
  REQUIRE(Detector::make(c).has_value());
  auto bad = c;
  bad.threshold(2) = std::nan("");
  CHECK(Detector::make(bad).code() == fs::Errc::invalid_argument);
  bad = c;
  bad.threshold(0) = 0.0;
  CHECK_FALSE(Detector::make(bad).has_value());
  bad = c;
  bad.threshold.setConstant(inf);
  CHECK_FALSE(Detector::make(bad).has_value());
  bad = c;
  bad.velocity_gain(1) = -1.0;
  CHECK_FALSE(Detector::make(bad).has_value());
  bad = c;
  bad.acceleration_gain(1) = std::nan("");
  CHECK_FALSE(Detector::make(bad).has_value());
  bad = c;
  bad.average = 0;
  CHECK_FALSE(Detector::make(bad).has_value());
  bad = c;
  bad.debounce_m = 3;
  bad.debounce_n = 2;
  CHECK_FALSE(Detector::make(bad).has_value());
  bad = c;
  bad.mismatch_alignment = std::nan("");
  CHECK_FALSE(Detector::make(bad).has_value());
  for (const double f : {0.0, -0.5, 1.5, std::nan("")}) {
    bad = c;
    bad.rearm_fraction = f;
    CHECK(Detector::make(bad).code() == fs::Errc::invalid_argument);
  }
}

TEST_CASE("the band grows with the commanded speed and acceleration, hand-computed cases",
          "[safety][collision]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(JV::Zero()));
  fs::CollisionConfig<JV> c;
  c.threshold = JV::Constant(1.0);
  c.velocity_gain = JV::Constant(0.5);
  c.acceleration_gain = JV::Constant(0.25);
  const fs::Payload none{};
  JV r = JV::Zero();
  r(3) = 1.4;
  JV qd = JV::Zero();
  JV qdd = JV::Zero();
  SECTION("at rest the band is the threshold: 1.4 > 1 fires joint 4") {
    auto d = *Detector::make(c);
    const auto v = d.update(joints, state, residual(r), 0.0, none, qd, qdd);
    CHECK(v.verdict == fs::Verdict::collision);
    CHECK(v.fired.count() == 1);
    CHECK(v.fired.test(3));
    CHECK_THAT(v.ratio, Catch::Matchers::WithinRel(1.4, 1e-12));
  }
  SECTION("at |qd| = 1 rad/s (joint 6) the band is 1.5: 1.4 does not fire") {
    auto d = *Detector::make(c);
    qd(5) = -1.0;
    const auto v = d.update(joints, state, residual(r), 0.0, none, qd, qdd);
    CHECK(v.verdict == fs::Verdict::ok);
    CHECK(v.fired.none());
    CHECK_THAT(v.ratio, Catch::Matchers::WithinRel(1.4 / 1.5, 1e-12));
  }
  SECTION("at |qdd| = 2 rad/s^2 the band is 1.5, with both 2.0") {
    auto d = *Detector::make(c);
    qdd(0) = 2.0;
    CHECK(d.update(joints, state, residual(r), 0.0, none, qd, qdd).ok());
    qd(0) = 1.0;
    r(3) = 1.9;  // band 2.0
    CHECK(d.update(joints, state, residual(r), 0.01, none, qd, qdd).ok());
    r(3) = -2.1;
    CHECK(d.update(joints, state, residual(r), 0.02, none, qd, qdd).verdict ==
          fs::Verdict::collision);
  }
}

TEST_CASE(
    "debounce needs m of the last n data points and the collision stays latched until "
    "reset",
    "[safety][collision]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(JV::Zero()));
  fs::CollisionConfig<JV> c;
  c.threshold = JV::Constant(1.0);
  c.debounce_m = 2;
  c.debounce_n = 3;
  auto d = *Detector::make(c);
  JV hi = JV::Zero();
  hi(1) = 2.0;
  const JV lo = JV::Zero();
  const JV z = JV::Zero();
  const fs::Payload none{};
  CHECK(d.update(joints, state, residual(lo), 0.0, none, z, z).ok());
  CHECK(d.update(joints, state, residual(hi), 0.1, none, z, z).ok());  // 1 of 3
  CHECK(d.update(joints, state, residual(lo), 0.2, none, z, z).ok());
  CHECK(d.update(joints, state, residual(lo), 0.3, none, z, z).ok());
  CHECK(d.update(joints, state, residual(hi), 0.4, none, z, z).ok());  // 1 of 3 again
  CHECK(d.update(joints, state, residual(lo), 0.5, none, z, z).ok());
  const auto hit = d.update(joints, state, residual(hi), 0.6, none, z, z);  // 2 of 3
  CHECK(hit.verdict == fs::Verdict::collision);
  CHECK(d.latched_fired().test(1));
  for (int k = 0; k < 50; ++k) {
    CHECK(d.update(joints, state, residual(lo), 0.7 + 0.1 * k, none, z, z).verdict ==
          fs::Verdict::collision);
  }
  d.reset();
  CHECK_FALSE(d.latched());
  CHECK(d.update(joints, state, residual(lo), 10.0, none, z, z).ok());
}

TEST_CASE(
    "acknowledge re-arms only once the residual is back within rearm_fraction of the band, "
    "keeping the payload state",
    "[safety][collision]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(JV::Zero()));
  fs::CollisionConfig<JV> c;
  c.threshold = JV::Constant(1.0);
  c.threshold(6) = inf;
  c.rearm_fraction = 0.7;
  auto d = *Detector::make(c);
  const JV z = JV::Zero();
  const fs::Payload none{};
  const auto at = [](int joint, double v) {
    JV r = JV::Zero();
    r(joint) = v;
    return r;
  };
  CHECK(d.acknowledge());  // nothing latched: nothing to do
  CHECK(d.update(joints, state, residual(at(1, 0.2)), 0.0, none, z, z).ok());
  CHECK(d.update(joints, state, residual(at(1, 1.5)), 0.1, none, z, z).verdict ==
        fs::Verdict::collision);
  CHECK_FALSE(d.acknowledge());  // 1.5 of the band
  CHECK(d.update(joints, state, residual(at(1, 0.9)), 0.2, none, z, z).verdict ==
        fs::Verdict::collision);
  CHECK_FALSE(d.acknowledge());  // under the band but not within 0.7 of it
  CHECK(d.latched());
  CHECK(d.update(joints, state, residual(at(3, 0.75)), 0.3, none, z, z).verdict ==
        fs::Verdict::collision);
  CHECK_FALSE(d.acknowledge());  // every component counts
  // A fault after a quiet data point: no good data, no re-arm.
  CHECK(d.update(joints, state, residual(at(1, 0.1)), 0.4, none, z, z).verdict ==
        fs::Verdict::collision);
  JV bad = JV::Zero();
  bad(2) = std::nan("");
  CHECK(d.update(joints, state, residual(bad), 0.5, none, z, z).verdict ==
        fs::Verdict::sensor_fault);
  CHECK_FALSE(d.acknowledge());
  CHECK(d.latched());
  CHECK(d.update(joints, state, residual(at(1, 0.69)), 0.6, none, z, z).verdict ==
        fs::Verdict::collision);
  CHECK(d.acknowledge());
  CHECK_FALSE(d.latched());
  CHECK(d.latched_fired().none());
  CHECK(d.update(joints, state, residual(at(1, 0.69)), 0.7, none, z, z).ok());
  CHECK(d.update(joints, state, residual(at(1, 1.2)), 0.8, none, z, z).verdict ==
        fs::Verdict::collision);

  // After a reset the first data point is checked for a payload mismatch; after acknowledge it
  // is not: a push still going on reads as a collision, not as a tool the model does not know.
  const fs::Payload tool{1.0, fs::Vector3(0.0, 0.0, 0.1)};
  ft::K1207iState bent;
  REQUIRE(bent.update(pose_deg(0, 60, 0, -60, 0, 30, 0)));
  const JV shape = joints.contact_map(bent, ft::K1207iState::body_count - 1, tool.cog_tool) *
                   bent.chain().gravity_base();
  REQUIRE(shape.head<6>().cwiseAbs().maxCoeff() > 0.0);
  const JV push = 1.3 * shape / shape.head<6>().cwiseAbs().maxCoeff();  // 1.3 of the band
  for (const bool acknowledged : {false, true}) {
    auto e = *Detector::make(c);
    CHECK(e.update(joints, bent, residual(z), 0.0, tool, z, z).ok());
    CHECK(e.update(joints, bent, residual(at(1, 1.5)), 0.1, tool, z, z).verdict ==
          fs::Verdict::collision);
    CHECK(e.update(joints, bent, residual(z), 0.2, tool, z, z).verdict == fs::Verdict::collision);
    if (acknowledged) {
      REQUIRE(e.acknowledge());
    } else {
      e.reset();
    }
    const auto next = e.update(joints, bent, residual(push), 0.3, tool, z, z);
    INFO((acknowledged ? "acknowledged" : "reset"));
    CHECK(next.verdict == (acknowledged ? fs::Verdict::collision : fs::Verdict::contact));
    CHECK(next.payload_mismatch == !acknowledged);
  }
}

TEST_CASE(
    "a push on link 5 of a moving RRC arm is detected on the right joints with the "
    "predicted latency",
    "[safety][collision]") {
  // 50 Hz, blocks of 10 samples (the thesis), 2 of 3 data points; noise 0.2 N m per sample.
  constexpr double dt = 0.02;
  constexpr int k = 10;
  constexpr int m = 2;
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  fs::CollisionConfig<JV> c;
  c.threshold = rrc_thresholds();
  c.average = k;
  c.debounce_m = m;
  c.debounce_n = 3;
  auto det = *Detector::make(c);
  fs::Bias<JV> bias(0.0);
  fs::BiasState<JV> tared;
  tared.bias = JV::Constant(0.3);
  tared.noise = JV::Constant(0.2);
  tared.gravity_reference = fs::Vector3(1.0, 0.0, 0.0);
  tared.stamp = 0.0;
  tared.samples = 100;
  REQUIRE(bias.set(tared, 0.0).ok());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  const JV q0 = pose_deg(-90, 90, 0, -90, 0, -90, 0);
  const fs::Vector3 push(0.0, 30.0, 20.0);  // base axes [N]
  const fs::Vector3 at(0.0, 0.0, 0.1);      // on link 5 [m]
  constexpr int push_start = 300;           // a block boundary
  const fs::Payload none{};
  int detected = -1;
  std::bitset<7> expected_fired;
  for (int n = 0; n < 600 && detected < 0; ++n) {
    const double t = dt * n;
    const JV q = q0 + JV::Constant(0.3 * std::sin(0.5 * t));
    const JV qd = JV::Constant(0.15 * std::cos(0.5 * t));
    REQUIRE(state.update(q));
    Joints::Sample s;
    s.value = joints.internal(state, none) + tared.bias;
    for (int i = 0; i < 7; ++i) {
      s.value(i) += noise(rng);
    }
    if (n >= push_start) {
      const JV tau = joints.contact_map(state, 5, at) * push;
      s.value += tau;
      if (n == push_start) {
        for (int i = 0; i < 7; ++i) {
          expected_fired[static_cast<std::size_t>(i)] = std::abs(tau(i)) > c.threshold(i);
        }
      }
    }
    s.stamp = t;
    s.sequence = static_cast<std::uint32_t>(n);
    const auto v = det.update(joints, state, s, none, bias, qd, JV::Zero());
    CHECK(v.fresh == ((n + 1) % k == 0));
    if (n < k - 1) {
      CHECK(v.verdict == fs::Verdict::sensor_fault);  // no data point yet: never ok
      CHECK(v.health.has(fs::HealthFlag::warming_up));
    } else if (n < push_start) {
      REQUIRE(v.ok());  // no false alarm in free motion
    }
    if (v.verdict == fs::Verdict::collision) {
      detected = n;
      CHECK_THAT(v.latest - v.stamp, Catch::Matchers::WithinAbs((k - 1) * dt / 2.0, 1e-9));
      CHECK(v.fired == expected_fired);
    }
  }
  REQUIRE(expected_fired.any());
  CHECK_FALSE(expected_fired.test(5));  // joints beyond link 5 do not see the push
  CHECK_FALSE(expected_fired.test(6));
  REQUIRE(detected >= 0);
  CHECK(detected - push_start == m * k - 1);  // latency (m k - 1) sample periods
}

TEST_CASE("every bad input gives sensor_fault, never ok", "[safety][collision]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  const JV q = pose_deg(0, 90, 0, -90, 0, 0, 0);
  REQUIRE(state.update(q));
  fs::CollisionConfig<JV> c;
  c.threshold = rrc_thresholds();
  auto det = *Detector::make(c);
  const fs::Payload none{};
  const JV z = JV::Zero();
  Joints::Sample good;
  good.value = joints.internal(state, none);
  good.stamp = 1.0;
  const JV no_bias = JV::Zero();
  const auto run = [&](const Joints::Sample& s, const ft::K1207iState& st, const fs::Payload& p,
                       const JV& qd) {
    return det.update(joints, st, fs::isolate(joints, st, s, p, no_bias), s.stamp, p, qd, z);
  };
  REQUIRE(run(good, state, none, z).ok());
  auto s = good;
  s.value(2) = std::nan("");
  CHECK(run(s, state, none, z).verdict == fs::Verdict::sensor_fault);
  s = good;
  s.value(0) = -inf;
  CHECK(run(s, state, none, z).verdict == fs::Verdict::sensor_fault);
  s = good;
  s.value(1) = 600.0;  // the range
  const auto sat = run(s, state, none, z);
  CHECK(sat.verdict == fs::Verdict::sensor_fault);
  CHECK(sat.health.has(fs::HealthFlag::saturated));
  s = good;
  s.status.set(fs::HealthFlag::stale);
  CHECK(run(s, state, none, z).verdict == fs::Verdict::sensor_fault);
  s = good;
  s.stamp = std::nan("");
  CHECK(run(s, state, none, z).verdict == fs::Verdict::sensor_fault);
  ft::K1207iState bad;
  JV qn = q;
  qn(3) = std::nan("");
  (void)bad.update(qn);
  const auto inv = run(good, bad, none, z);
  CHECK(inv.verdict == fs::Verdict::sensor_fault);
  CHECK(inv.health.has(fs::HealthFlag::invalid_state));
  JV qd = z;
  qd(0) = std::nan("");
  CHECK(run(good, state, none, qd).verdict == fs::Verdict::sensor_fault);
  const fs::Payload nan_payload{std::nan(""), fs::Vector3::Zero()};
  CHECK(run(good, state, nan_payload, z).verdict == fs::Verdict::sensor_fault);
  // A faulty sample in the middle of a block discards it: with blocks of 3 the next verdict
  // needs 3 good samples.
  auto c3 = c;
  c3.average = 3;
  auto det3 = *Detector::make(c3);
  const auto feed = [&](const Joints::Sample& x) {
    return det3.update(joints, state, fs::isolate(joints, state, x, none, no_bias), x.stamp, none,
                       z, z);
  };
  (void)feed(good);
  (void)feed(good);
  REQUIRE(feed(good).ok());
  (void)feed(good);
  s = good;
  s.value(0) = std::nan("");
  CHECK(feed(s).verdict == fs::Verdict::sensor_fault);
  CHECK(feed(good).verdict == fs::Verdict::sensor_fault);
  CHECK(feed(good).verdict == fs::Verdict::sensor_fault);
  CHECK(feed(good).ok());
}

TEST_CASE(
    "an unknown tool mass is reported as a payload mismatch, not a collision, and a "
    "collision on top of it is still detected",
    "[safety][collision]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  fs::CollisionConfig<JV> c;
  c.threshold = rrc_thresholds();
  auto det = *Detector::make(c);
  // What the controller believes and what the tool carries: 2 kg at the tool frame's origin (the
  // mismatch is estimated as a mass at the modelled CoG).
  const fs::Payload model{};
  const fs::Payload truth{2.0, fs::Vector3::Zero()};
  const JV z = JV::Zero();
  const JV no_bias = JV::Zero();
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  bool above_band = false;
  for (int n = 0; n < 200; ++n) {
    const JV q = pose_deg(-90, 90, 0, -90, 0, -90, 0) + JV::Constant(0.5 * std::sin(0.02 * n));
    REQUIRE(state.update(q));
    Joints::Sample s;
    s.value = joints.internal(state, truth);
    for (int i = 0; i < 7; ++i) {
      s.value(i) += noise(rng);
    }
    s.stamp = 0.02 * n;
    const auto e = fs::isolate(joints, state, s, model, no_bias);
    above_band = above_band || (e.value.cwiseAbs().array() > c.threshold.array()).any();
    const auto v = det.update(joints, state, e, s.stamp, model, z, z);
    REQUIRE(v.verdict == fs::Verdict::contact);
    CHECK(v.payload_mismatch);
    CHECK_THAT(v.payload_error, Catch::Matchers::WithinAbs(2.0, 0.1));
  }
  CHECK(above_band);  // without the mismatch check this would have been a collision
  // A push on link 4 on top of the mismatch.
  Joints::Sample s;
  s.value = joints.internal(state, truth) +
            joints.contact_map(state, 4, fs::Vector3(0.0, 0.0, 0.05)) * fs::Vector3(0, 0, 60.0);
  s.stamp = 5.0;
  const auto v = det.update(joints, state, fs::isolate(joints, state, s, model, no_bias), s.stamp,
                            model, z, z);
  CHECK(v.verdict == fs::Verdict::collision);
}

TEST_CASE(
    "a payload change at run time gives no false alarm, a new residual later is a "
    "collision",
    "[safety][collision]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  fs::CollisionConfig<JV> c;
  c.threshold = rrc_thresholds();
  c.average = 5;
  auto det = *Detector::make(c);
  const fs::Payload empty{};
  const fs::Payload grasped{2.0, fs::Vector3(0.0, 0.0, 0.05)};
  const JV z = JV::Zero();
  const JV no_bias = JV::Zero();
  REQUIRE(state.update(pose_deg(-90, 90, 0, -90, 0, -90, 0)));
  // The tool holds the object from sample 100 on, lifting it over 20 samples; the controller
  // switches its payload model at sample 95 (at the grasp, before the lift).
  bool mismatch_seen = false;
  for (int n = 0; n < 300; ++n) {
    const double lifted = std::clamp((n - 100) / 20.0, 0.0, 1.0);
    const fs::Payload truth{grasped.mass * lifted, grasped.cog_tool};
    const fs::Payload model = n >= 95 ? grasped : empty;
    Joints::Sample s;
    s.value = joints.internal(state, truth);
    s.stamp = 0.02 * n;
    const auto v = det.update(joints, state, fs::isolate(joints, state, s, model, no_bias), s.stamp,
                              model, z, z);
    REQUIRE(v.verdict != fs::Verdict::collision);
    if (n >= 4) {
      REQUIRE(v.verdict != fs::Verdict::sensor_fault);
    }
    mismatch_seen = mismatch_seen || v.payload_mismatch;
    if (n > 150) {
      CHECK(v.ok());
    }
  }
  CHECK(mismatch_seen);  // reported while the model ran ahead of the lift
  // The same mass appearing without a payload change is a collision (a push on the tool).
  const fs::Payload heavier{4.0, grasped.cog_tool};
  for (int n = 300; n < 305; ++n) {
    Joints::Sample s;
    s.value = joints.internal(state, heavier);
    s.stamp = 0.02 * n;
    (void)det.update(joints, state, fs::isolate(joints, state, s, grasped, no_bias), s.stamp,
                     grasped, z, z);
  }
  CHECK(det.latched());
}

TEST_CASE("finite inputs that overflow a block sum or a band give sensor_fault and never ok",
          "[safety][collision][failsafe]") {
  const Joints joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(pose_deg(0, 90, 0, -90, 0, 0, 0)));
  fs::CollisionConfig<JV> c;
  c.threshold = rrc_thresholds();
  c.velocity_gain = JV::Constant(2.0);
  c.average = 2;
  c.debounce_m = 2;
  c.debounce_n = 3;
  const JV z = JV::Zero();
  const double big = std::numeric_limits<double>::max();
  SECTION("a residual whose block sum overflows") {
    auto det = *Detector::make(c);
    JV r = JV::Zero();
    r(1) = big;
    (void)det.update(joints, state, residual(r), 1.0, fs::Payload{}, z, z);
    const auto d = det.update(joints, state, residual(r), 1.01, fs::Payload{}, z, z);
    CHECK(d.fresh);
    CHECK(d.verdict == fs::Verdict::sensor_fault);
    CHECK(d.health.has(fs::HealthFlag::not_finite));
  }
  SECTION("a commanded speed that makes a band infinite, with a residual far beyond the band") {
    auto det = *Detector::make(c);
    JV qd = JV::Zero();
    qd(0) = big;
    JV r = JV::Zero();
    r(0) = 1e6;  // N m: 40 000 times the band at rest
    (void)det.update(joints, state, residual(r), 1.0, fs::Payload{}, qd, z);
    const auto d = det.update(joints, state, residual(r), 1.01, fs::Payload{}, qd, z);
    CHECK(d.fresh);
    CHECK_FALSE(d.ok());
    CHECK(d.verdict == fs::Verdict::sensor_fault);
  }
  SECTION("stamps whose mean overflows") {
    auto det = *Detector::make(c);
    (void)det.update(joints, state, residual(z), big, fs::Payload{}, z, z);
    const auto d = det.update(joints, state, residual(z), big, fs::Payload{}, z, z);
    CHECK(d.fresh);
    CHECK(d.verdict == fs::Verdict::sensor_fault);
  }
}
