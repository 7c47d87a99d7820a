// Real-time rules for the safety layer: the threshold monitor (update, select, acknowledge), the
// collision detector (both update overloads, averaging, debounce, payload mismatch, acknowledge,
// reset) and the sensitivity functions (along a direction, worst case, the limit check) allocate
// nothing per cycle (counted global allocator and Eigen's malloc guard), the fail-safe paths
// included.
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/force_limits.hpp>
#include <forcesense/safety/sensitivity.hpp>
#include <forcesense/safety/threshold.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

TEST_CASE("the safety layer allocates nothing per cycle", "[realtime][safety]") {
  // Setup (may allocate).
  const auto wrist = ft::lwa3_wrist();
  const auto joints = ft::k1207i_joints();
  ft::Lwa3State ws(ft::lwa3_arm());
  ft::K1207iState js;
  const fs::Payload payload{0.5, fs::Vector3(0.0, 0.0, 0.02)};
  const fs::Payload other{1.5, fs::Vector3(0.0, 0.0, 0.02)};
  fs::ThresholdProfile<fs::Vector6> p0;
  p0.force_lower = 2.0;
  p0.force_upper = 5.0;
  auto p1 = p0;
  p1.moment_lower = 0.2;
  p1.moment_upper = 0.5;
  p1.point = fs::Vector3(0.0, 0.0, 0.1);
  auto monitor = fs::ThresholdMonitor<ft::Lwa3Wrist>::make(wrist, {p0, p1});
  REQUIRE(monitor.has_value());
  fs::CollisionConfig<ft::K1207i::JointVector> jc;
  jc.threshold = ft::K1207i::JointVector::Constant(5.0);
  jc.velocity_gain = ft::K1207i::JointVector::Constant(1.0);
  jc.average = 10;
  jc.debounce_m = 2;
  jc.debounce_n = 3;
  auto jdet = fs::CollisionDetector<ft::K1207iJoints>::make(jc);
  REQUIRE(jdet.has_value());
  fs::CollisionConfig<fs::Vector6> wc;
  wc.threshold = fs::Vector6::Constant(3.0);
  auto wdet = fs::CollisionDetector<ft::Lwa3Wrist>::make(wc);
  REQUIRE(wdet.has_value());
  fs::BiasState<ft::K1207i::JointVector> tared;
  tared.bias = ft::K1207i::JointVector::Constant(0.1);
  tared.noise = ft::K1207i::JointVector::Constant(0.01);
  tared.gravity_reference = fs::Vector3(1.0, 0.0, 0.0);
  tared.stamp = 0.0;
  tared.samples = 64;
  fs::Bias<ft::K1207i::JointVector> bias(0.0);
  REQUIRE(bias.set(tared, 0.0).ok());
  const fs::Vector6 wbias = fs::Vector6::Zero();
  ft::Lwa3Wrist::Sample wsmp;
  ft::K1207iJoints::Sample jsmp;
  double sink = 0.0;
  unsigned faults = 0;
  unsigned fired = 0;
  constexpr int cycles = 1000;

  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  for (int k = 0; k < cycles; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    ft::Lwa3::JointVector q = ft::Lwa3::JointVector::Constant(std::sin(t));
    ft::K1207i::JointVector qk = ft::K1207i::JointVector::Constant(std::cos(t));
    const ft::K1207i::JointVector qd = ft::K1207i::JointVector::Constant(0.1 * std::sin(t));
    if (k % 100 == 99) {
      q(1) = std::nan("");  // the fail-safe paths run too
      qk(4) = std::nan("");
    }
    (void)ws.update(q);
    (void)js.update(qk);
    const fs::Payload& used = k < 500 ? payload : other;  // a payload change at run time
    wsmp.value = wrist.internal(ws, payload) + fs::Vector6::Constant(k % 200 < 20 ? 4.0 : 0.0);
    wsmp.stamp = t;
    wsmp.status = fs::netft_status_flags(k % 50 == 0 ? 0x00020000U : 0U);
    const auto we = fs::isolate(wrist, ws, wsmp, payload, wbias);
    const auto md = monitor->update(we, t);
    if (k % 250 == 0) {
      (void)monitor->select(static_cast<std::size_t>(k / 250) % 2U);
      sink += monitor->acknowledge() ? 1.0 : 0.0;
    }
    const auto wd = wdet->update(wrist, ws, we, t, payload, qd.head<7>(), qd.head<7>());

    jsmp.value = joints.internal(js, payload) + tared.bias;
    jsmp.value(2) += k % 300 > 250 ? 40.0 : 0.0;
    jsmp.stamp = t;
    const auto jd = jdet->update(joints, js, jsmp, used, bias, qd, qd);
    if (k % 400 == 399) {
      jdet->reset();
      wdet->reset();
    } else if (k % 50 == 49) {
      sink += jdet->acknowledge() ? 1.0 : 0.0;
      sink += wdet->acknowledge() ? 1.0 : 0.0;
    }
    for (const fs::Verdict v : {md.verdict, wd.verdict, jd.verdict}) {
      faults += v == fs::Verdict::sensor_fault ? 1U : 0U;
      fired += v == fs::Verdict::collision ? 1U : 0U;
    }
    sink += md.ratio + wd.ratio + jd.ratio;
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(faults > 0);  // the NaN and saturated cycles faulted
  CHECK(fired > 0);   // and the pushes were seen
  CHECK(std::isnan(sink));
}

TEST_CASE("the sensitivity functions allocate nothing per cycle", "[realtime][safety]") {
  const auto wrist = ft::lwa3_wrist();
  const auto joints = ft::k1207i_joints();
  ft::Lwa3State ws(ft::lwa3_arm());
  ft::K1207iState js;
  const ft::K1207i::JointVector jt = ft::K1207i::JointVector::Constant(5.0);
  const fs::Vector6 wt = fs::Vector6::Constant(2.0);
  const auto* chest = fs::find_body_region("chest");
  REQUIRE(chest != nullptr);
  double sink = 0.0;
  unsigned nan_results = 0;
  unsigned detectable = 0;
  constexpr int cycles = 500;

  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  for (int k = 0; k < cycles; ++k) {
    const double t = 0.01 * static_cast<double>(k);
    ft::Lwa3::JointVector q = ft::Lwa3::JointVector::Constant(std::sin(t));
    ft::K1207i::JointVector qk = ft::K1207i::JointVector::Constant(std::cos(t));
    if (k % 100 == 99) {
      q(2) = std::nan("");  // the fail-safe paths run too
      qk(1) = std::nan("");
    }
    (void)ws.update(q);
    (void)js.update(qk);
    const fs::Vector3 u(std::cos(t), std::sin(t), 0.3);
    const auto a =
        fs::undetected_force_along(joints, js, ft::K1207i::flange, fs::Vector3::Zero(), jt, u);
    const auto w = fs::worst_undetected_force(joints, js, 5, fs::Vector3(0.0, 0.0, 0.1), jt);
    const auto ww = fs::worst_undetected_force(wrist, ws, ft::Lwa3::tool, fs::Vector3::Zero(), wt);
    const auto wa =
        fs::undetected_force_along(wrist, ws, ft::Lwa3::tool, fs::Vector3::Zero(), wt, u, 1.0);
    const auto m = fs::worst_undetected_force<7>(
        joints.contact_map(js, ft::K1207i::flange, fs::Vector3::Zero()), jt);
    const auto c = fs::check_force_limit(w, *chest, k % 2 == 0);
    for (const auto* r : {&a, &w, &ww, &wa, &m}) {
      nan_results += std::isnan(r->force_n) ? 1U : 0U;
      detectable += r->detectable ? 1U : 0U;
      sink += r->detectable ? r->force_n : 0.0;
    }
    sink += c.within ? 1.0 : 0.0;
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(nan_results > 0);  // the NaN configurations were reported as not a number
  CHECK(detectable > 0);
  CHECK(std::isfinite(sink));
}
