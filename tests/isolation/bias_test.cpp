// Tare, bias blending, staleness (isolation/bias.hpp) and the drift monitor (drift.hpp): closed
// forms (the error of an unknown tool's weight after a turn is 2 m g sin(tilt / 2)), synthetic
// ground truth with noise, and the refusals (contact seen, unsteady window, too few samples, never
// implicit).
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/drift.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

using forcesense::test::kNaN;

fs::Vector6 true_bias() {
  fs::Vector6 b;
  b << 2.0, -1.5, 4.0, 0.08, -0.05, 0.03;
  return b;
}

fs::Vector6 gamma_noise(std::mt19937& rng) {
  std::normal_distribution<double> nf(0.0, 0.05);
  std::normal_distribution<double> nt(0.0, 0.002);
  fs::Vector6 e;
  for (int i = 0; i < 3; ++i) {
    e(i) = nf(rng);
    e(i + 3) = nt(rng);
  }
  return e;
}

// Fills a tare window of `n` samples from `truth` (the sensor as it really is) in `state`, plus
// `extra` on every sample and `ramp` per sample.
void fill(fs::TareAccumulator<ft::Lwa3Wrist>& acc,
          const ft::Lwa3Wrist& model,
          const ft::Lwa3Wrist& truth,
          const ft::Lwa3State& state,
          std::mt19937& rng,
          int n,
          const fs::Vector6& extra = fs::Vector6::Zero(),
          const fs::Vector6& ramp = fs::Vector6::Zero(),
          double t0 = 0.0) {
  for (int k = 0; k < n; ++k) {
    ft::Lwa3Wrist::Sample s;
    s.value = truth.internal(state, fs::Payload{}) + true_bias() + extra +
              static_cast<double>(k) * ramp + gamma_noise(rng);
    s.stamp = t0 + 0.001 * k;
    REQUIRE(acc.add(model, state, s, fs::Payload{}).ok());
  }
}

}  // namespace

TEST_CASE("a tare with the right tool model gives the bias, valid in every pose",
          "[isolation][bias]") {
  std::mt19937 rng(11);
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Constant(0.4)));
  fs::TareAccumulator<ft::Lwa3Wrist> acc(200);
  fill(acc, wrist, wrist, state, rng, 200);
  REQUIRE(acc.full());
  const auto t = fs::tare(acc, fs::TareConfig<fs::Vector6>{});
  REQUIRE(t.has_value());
  CHECK(t->samples == 200);
  for (int i = 0; i < 6; ++i) {
    const double sigma = i < 3 ? 0.05 : 0.002;
    CHECK(std::abs(t->bias(i) - true_bias()(i)) < 4.0 * sigma / std::sqrt(200.0));
    CHECK_THAT(t->noise(i), WithinRel(sigma, 0.2));  // estimated from the window
  }
  fs::Bias<fs::Vector6> bias(0.0);
  REQUIRE(bias.set(*t, 0.2).ok());
  for (int k = 0; k < 20; ++k) {
    REQUIRE(state.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    ft::Lwa3Wrist::Sample s;
    s.value = wrist.internal(state, fs::Payload{}) + true_bias();
    s.stamp = 1.0;
    const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, bias);
    REQUIRE(ext.ok());
    CHECK(ext.value.head<3>().norm() < 0.05);
    CHECK(ext.value.tail<3>().norm() < 0.002);
  }
}

TEST_CASE(
    "with an unknown tool the bias holds only in the tare's orientation and tilt says how "
    "far the sensor turned",
    "[isolation][bias]") {
  std::mt19937 rng(12);
  const auto truth = ft::lwa3_wrist(0.9);
  const auto model = ft::lwa3_wrist(0.0);  // the user does not know the hand's weight
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Constant(0.1)));
  fs::TareAccumulator<ft::Lwa3Wrist> acc(100);
  fill(acc, model, truth, state, rng, 100);
  const auto t = fs::tare(acc, fs::TareConfig<fs::Vector6>{});
  REQUIRE(t.has_value());
  fs::Bias<fs::Vector6> bias(0.0);
  REQUIRE(bias.set(*t, 0.1).ok());
  CHECK(bias.tilt(model, state) < 1e-9);
  CHECK_THAT(bias.age(2.6), WithinAbs(2.6 - t->stamp, 1e-12));
  const double mg = 0.9 * ft::Lwa3::gravity_base().norm();
  for (int k = 0; k < 20; ++k) {
    REQUIRE(state.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    ft::Lwa3Wrist::Sample s;
    s.value = truth.internal(state, fs::Payload{}) + true_bias();
    const auto ext = fs::isolate(model, state, s, fs::Payload{}, bias);
    REQUIRE(ext.ok());
    const double tilt = bias.tilt(model, state);
    // The hand's weight, seen from the sensor, turned by `tilt`: |w(now) - w(tare)|; the
    // tolerance is 6 sigma of the norm of the tare mean's error (0.05 N / sqrt(100) per axis).
    CHECK_THAT(ext.value.head<3>().norm(), WithinAbs(2.0 * mg * std::sin(tilt / 2.0), 0.03));
  }
}

TEST_CASE("a re-tare that moves the bias more than drift and noise allow is refused as a contact",
          "[isolation][bias]") {
  std::mt19937 rng(13);
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Constant(-0.3)));
  fs::TareAccumulator<ft::Lwa3Wrist> acc(60);
  fill(acc, wrist, wrist, state, rng, 60);
  const auto first = fs::tare(acc, fs::TareConfig<fs::Vector6>{});
  REQUIRE(first.has_value());
  fs::TareConfig<fs::Vector6> cfg;
  cfg.max_change << 0.5, 0.5, 0.5, 0.02, 0.02, 0.02;

  SECTION("a small drift is accepted") {
    acc.reset();
    fs::Vector6 drift = fs::Vector6::Zero();
    drift(1) = 0.3;
    fill(acc, wrist, wrist, state, rng, 60, drift);
    const auto again = fs::tare(acc, cfg, *first);
    REQUIRE(again.has_value());
    CHECK_THAT(again->bias(1) - first->bias(1), WithinAbs(0.3, 0.05));
  }
  SECTION("a steady 3 N push is refused, naming the component") {
    acc.reset();
    fs::Vector6 push = fs::Vector6::Zero();
    push(2) = 3.0;
    fill(acc, wrist, wrist, state, rng, 60, push);
    const auto again = fs::tare(acc, cfg, *first);
    REQUIRE_FALSE(again.has_value());
    CHECK(again.code() == fs::Errc::out_of_range);
    CHECK(again.error().message.find("contact seen: component 2") != std::string::npos);
    // The user who knows nothing touches (a changed tool) can still tare explicitly.
    CHECK(fs::tare(acc, cfg).has_value());
  }
  SECTION("a bad configuration or previous bias is refused") {
    CHECK(fs::tare(acc, fs::TareConfig<fs::Vector6>{}, *first).code() ==
          fs::Errc::invalid_argument);
    CHECK(fs::tare(acc, cfg, fs::BiasState<fs::Vector6>{}).code() == fs::Errc::invalid_argument);
  }
}

TEST_CASE("an unsteady tare window is refused and bad samples are not averaged",
          "[isolation][bias]") {
  std::mt19937 rng(14);
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Constant(0.7)));

  SECTION("a contact growing during the window") {
    fs::TareAccumulator<ft::Lwa3Wrist> acc(100);
    fs::Vector6 ramp = fs::Vector6::Zero();
    ramp(0) = 0.01;  // 1 N over the window, 20 sigma of the half-means' difference
    fill(acc, wrist, wrist, state, rng, 100, fs::Vector6::Zero(), ramp);
    const auto t = fs::tare(acc, fs::TareConfig<fs::Vector6>{});
    REQUIRE_FALSE(t.has_value());
    CHECK(t.code() == fs::Errc::degenerate);
    CHECK(t.error().message.find("not steady: component 0") != std::string::npos);
  }
  SECTION("NaN, saturated and stale samples are refused and counted") {
    fs::TareAccumulator<ft::Lwa3Wrist> acc(40);
    ft::Lwa3Wrist::Sample s;
    s.value = wrist.internal(state, fs::Payload{}) + true_bias();
    auto bad = s;
    bad.value(3) = kNaN;
    CHECK(acc.add(wrist, state, bad, fs::Payload{}).has(fs::HealthFlag::not_finite));
    bad = s;
    bad.value(2) = 1e3;
    CHECK(acc.add(wrist, state, bad, fs::Payload{}).has(fs::HealthFlag::saturated));
    bad = s;
    bad.status.set(fs::HealthFlag::stale);
    CHECK(acc.add(wrist, state, bad, fs::Payload{}).has(fs::HealthFlag::stale));
    ft::Lwa3State invalid(ft::lwa3_arm());
    CHECK(acc.add(wrist, invalid, s, fs::Payload{}).has(fs::HealthFlag::invalid_state));
    CHECK(acc.rejected() == 4);
    CHECK(acc.used() == 0);
    CHECK(fs::tare(acc, fs::TareConfig<fs::Vector6>{}).code() == fs::Errc::too_few_samples);
    for (int k = 0; k < 40; ++k) {
      REQUIRE(acc.add(wrist, state, s, fs::Payload{}).ok());
    }
    const auto t = fs::tare(acc, fs::TareConfig<fs::Vector6>{});
    REQUIRE(t.has_value());
    CHECK(t->rejected == 4);
    CHECK((t->bias - true_bias()).norm() < 1e-12);
  }
}

TEST_CASE("nothing biases implicitly: an un-tared bias makes isolate fault", "[isolation][bias]") {
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Zero()));
  const fs::Bias<fs::Vector6> bias;
  ft::Lwa3Wrist::Sample s;
  s.value = wrist.internal(state, fs::Payload{});
  const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, bias);
  CHECK(ext.health.has(fs::HealthFlag::invalid_input));
  CHECK(ext.value.array().isNaN().all());
  CHECK(std::isnan(bias.age(1.0)));
  CHECK(std::isnan(bias.tilt(wrist, state)));
}

TEST_CASE("a re-tare blends in without a jump and a saved state restores the bias",
          "[isolation][bias]") {
  fs::BiasState<fs::Vector6> a;
  a.bias = true_bias();
  a.noise = fs::Vector6::Constant(0.01);
  a.gravity_reference = fs::Vector3(0.0, 0.0, -1.0);
  a.stamp = 0.0;
  a.samples = 50;
  fs::BiasState<fs::Vector6> b = a;
  b.bias = a.bias + fs::Vector6::Constant(1.0);
  b.stamp = 1.0;
  fs::Bias<fs::Vector6> bias(0.2);
  REQUIRE(bias.set(a, 0.0).ok());
  CHECK((bias.at(0.0) - a.bias).norm() == 0.0);  // the first tare applies at once
  REQUIRE(bias.set(b, 1.0).ok());
  const double dt = 0.001;
  double max_step = 0.0;
  fs::Vector6 prev = bias.at(1.0 - dt);
  for (int k = 0; k <= 400; ++k) {
    const double t = 1.0 + dt * k;
    const fs::Vector6 now = bias.at(t);
    max_step = std::max(max_step, (now - prev).cwiseAbs().maxCoeff());
    prev = now;
  }
  CHECK(max_step <= 1.0 * dt / 0.2 + 1e-12);  // the 1.0 change spread over 0.2 s
  CHECK((bias.at(1.0) - a.bias).norm() < 1e-12);
  CHECK((bias.at(1.2) - b.bias).norm() < 1e-12);
  CHECK(bias.blending(1.1));
  CHECK_FALSE(bias.blending(1.3));
  // Re-tare in the middle of a blend: continuous from where the blend was.
  REQUIRE(bias.set(a, 1.1).ok());
  CHECK((bias.at(1.1) - (a.bias + fs::Vector6::Constant(0.5))).norm() < 1e-12);

  fs::Bias<fs::Vector6> restored(0.2);
  REQUIRE(restored.set(bias.state(), 5.0).ok());
  CHECK((restored.at(5.0) - a.bias).norm() == 0.0);
  CHECK(restored.state().samples == 50);

  fs::BiasState<fs::Vector6> broken = a;
  broken.noise(2) = -1.0;
  CHECK(restored.set(broken, 6.0).has(fs::HealthFlag::invalid_input));
  CHECK(restored.set(a, kNaN).has(fs::HealthFlag::invalid_input));
  CHECK((restored.at(6.0) - a.bias).norm() == 0.0);  // unchanged
}

TEST_CASE("the drift monitor says tare needed when the free residual leaves its tolerance",
          "[isolation][bias]") {
  std::mt19937 rng(15);
  fs::Vector6 tol;
  tol << 0.5, 0.5, 0.5, 0.02, 0.02, 0.02;
  auto monitor = fs::DriftMonitor<fs::Vector6>::make(tol, 200);
  REQUIRE(monitor.has_value());
  fs::Isolated<fs::Vector6> in;
  in.health = {};

  // Zero-mean noise: warming up, then ok and never "tare needed".
  int alarms = 0;
  for (int k = 0; k < 5000; ++k) {
    in.value = gamma_noise(rng);
    const auto r = monitor->update(in);
    if (k < 199) {
      REQUIRE(r.health.health() == fs::Health::warming_up);
      REQUIRE(r.mean.array().isNaN().all());
    } else {
      REQUIRE(r.ok());
      alarms += r.tare_needed ? 1 : 0;
    }
  }
  CHECK(alarms == 0);

  // A fault does not enter the statistics.
  fs::Isolated<fs::Vector6> bad;
  bad.health.set(fs::HealthFlag::not_finite);
  const auto rf = monitor->update(bad);
  CHECK(rf.health.health() == fs::Health::fault);
  CHECK_FALSE(rf.tare_needed);

  // fy drifts by 1 mN per sample: tare needed once the mean passes 0.5 N (+ noise), not before
  // the drift reaches 0.4 N.
  int first_alarm = -1;
  for (int k = 0; k < 2000 && first_alarm < 0; ++k) {
    in.value = gamma_noise(rng);
    in.value(1) += 0.001 * k;
    const auto r = monitor->update(in);
    REQUIRE(r.ok());
    if (r.tare_needed) {
      first_alarm = k;
      CHECK(r.component == 1);
    }
  }
  // The smoothed mean lags the ramp by about `window` samples (0.2 N).
  CHECK(first_alarm > 400);
  CHECK(first_alarm < 900);

  CHECK(fs::DriftMonitor<fs::Vector6>::make(fs::Vector6::Zero()).code() ==
        fs::Errc::invalid_argument);
  CHECK(fs::DriftMonitor<fs::Vector6>::make(tol, 1).code() == fs::Errc::invalid_argument);
}

TEST_CASE("after a posture change with an unknown tool the drift monitor asks for a tare",
          "[isolation][bias]") {
  std::mt19937 rng(16);
  const auto truth = ft::lwa3_wrist(0.9);
  const auto model = ft::lwa3_wrist(0.0);
  ft::Lwa3State state(ft::lwa3_arm());
  ft::Lwa3::JointVector q = ft::Lwa3::JointVector::Zero();
  REQUIRE(state.update(q));
  fs::TareAccumulator<ft::Lwa3Wrist> acc(50);
  fill(acc, model, truth, state, rng, 50);
  const auto t = fs::tare(acc, fs::TareConfig<fs::Vector6>{});
  REQUIRE(t.has_value());
  fs::Bias<fs::Vector6> bias;
  REQUIRE(bias.set(*t, 0.0).ok());
  fs::Vector6 tol;
  tol << 0.5, 0.5, 0.5, 0.05, 0.05, 0.05;
  auto monitor = fs::DriftMonitor<fs::Vector6>::make(tol, 50);
  REQUIRE(monitor.has_value());
  const auto run = [&](double t0) {
    bool needed = false;
    for (int k = 0; k < 200; ++k) {
      ft::Lwa3Wrist::Sample s;
      s.value = truth.internal(state, fs::Payload{}) + true_bias() + gamma_noise(rng);
      s.stamp = t0 + 0.001 * k;
      const auto r = monitor->update(fs::isolate(model, state, s, fs::Payload{}, bias));
      needed = r.ok() && r.tare_needed;
    }
    return needed;
  };
  CHECK_FALSE(run(1.0));  // same posture: the folded-in hand weight is right
  q(5) = 1.0;             // wrist joint turns the sensor by 1 rad relative to gravity
  REQUIRE(state.update(q));
  CHECK(bias.tilt(model, state) > 0.3);
  CHECK(run(2.0));
}
