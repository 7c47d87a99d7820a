// Real-time rules for the control layer and the differential IK: a whole control cycle on the
// LWA3 (state update, isolation, threshold monitor, task measurement, hybrid force law with its
// stiffness estimate, wrench nulling, admittance, tool increment, IK in position and pose mode)
// allocates nothing (counted global allocator and Eigen's malloc guard), the fail-safe paths
// (NaN joints, a saturated sample, a latched limit) included.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include <forcesense/chain/ik.hpp>
#include <forcesense/control/admittance.hpp>
#include <forcesense/control/force_to_position.hpp>
#include <forcesense/control/task.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/threshold.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

TEST_CASE("the control layer and the IK allocate nothing per cycle", "[realtime][control]") {
  // Setup (may allocate).
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  const fs::Payload payload{0.5, fs::Vector3(0.0, 0.0, 0.02)};
  const fs::Vector6 bias = fs::Vector6::Constant(0.1);
  fs::ThresholdProfile<fs::Vector6> profile;
  profile.force_lower = 5.0;
  profile.force_upper = 40.0;
  auto monitor = fs::ThresholdMonitor<ft::Lwa3Wrist>::make(wrist, {profile});
  REQUIRE(monitor.has_value());
  fs::IkOptions io;
  io.centring_gain = 0.05;
  auto ik = fs::DifferentialIk<ft::Lwa3>::make(io);
  REQUIRE(ik.has_value());
  fs::HybridConfig hc;
  hc.axes[0] = fs::position_axis(1e-3);
  hc.axes[1] = fs::position_axis(1e-3);
  hc.axes[2] = fs::force_axis(1e-5, 1e-3);
  hc.axes[2].integral_gain = 1e-4;
  hc.axes[2].integral_limit = 1e-4;
  auto hybrid = fs::HybridForceController::make(hc);
  REQUIRE(hybrid.has_value());
  REQUIRE(hybrid->set_force_target({fs::Vector3(0.0, 0.0, -3.0), fs::Vector3::Zero()}));
  auto nulling = fs::WrenchNulling::make({});
  REQUIRE(nulling.has_value());
  auto adm = fs::Admittance::make({});
  REQUIRE(adm.has_value());
  fs::Decision<8> free_guard;
  free_guard.verdict = fs::Verdict::ok;
  REQUIRE(adm->start(0.0, 0.0, free_guard).ok());
  ft::Lwa3::JointVector q;
  q << 0.3, 0.7, -0.2, 1.1, 0.4, 0.6, -0.3;
  ft::Lwa3Wrist::Sample smp;
  double sink = 0.0;
  unsigned bad = 0;
  unsigned good = 0;
  constexpr int cycles = 1000;

  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  for (int k = 0; k < cycles; ++k) {
    const double t = 0.01 * static_cast<double>(k);
    ft::Lwa3::JointVector qk = q + ft::Lwa3::JointVector::Constant(0.2 * std::sin(t));
    if (k % 100 == 99) {
      qk(2) = std::nan("");  // the fail-safe paths run too
    }
    (void)state.update(qk);
    smp.value = wrist.internal(state, payload) + bias;
    smp.value(2) += 6.0 * std::sin(3.0 * t) + (k % 250 == 200 ? 60.0 : 0.0);  // contact, a trip
    smp.stamp = t;
    smp.sequence = static_cast<std::uint32_t>(k);
    smp.status = {};
    if (k % 50 == 7) {
      smp.status.set(fs::HealthFlag::saturated, 2);
    }
    const auto ext = fs::isolate(wrist, state, smp, payload, bias);
    const auto d = monitor->update(ext, t);
    if (monitor->latched()) {
      (void)monitor->acknowledge();
    }
    const fs::Isometry3 T_base_task = state.T_base_body(ft::Lwa3::tool);
    const auto m = fs::task_measurement(wrist, state, ext, T_base_task);
    fs::Isometry3 ref = fs::Isometry3::Identity();
    ref.translation() = fs::Vector3(0.001 * std::sin(t), 0.0, 0.0);
    (void)hybrid->set_reference(ref);
    const auto a = hybrid->update(m, d);
    const auto b = nulling->update(m, d);
    const auto c = adm->update(m, d);
    const fs::Vector6 dx =
        fs::tool_increment(a.increment + b.increment, T_base_task, T_base_task.translation());
    const auto s1 = ik->solve(state, dx, fs::IkMode::pose);
    const auto s2 = ik->solve(state, dx, fs::IkMode::position);
    const auto s3 = ik->toward(state, T_base_task, fs::IkMode::pose);
    for (const bool ok : {a.ok(), b.ok(), s1.ok(), s2.ok(), s3.ok()}) {
      bad += ok ? 0U : 1U;
      good += ok ? 1U : 0U;
    }
    sink += a.increment.sum() + b.increment.sum() + c.increment.sum() + s1.dq.sum() + s2.dq.sum() +
            s3.dq.sum() + hybrid->stiffness_in_use(2) +
            std::min(hybrid->gain_bound(2), 1.0);  // Inf while the stiffness is unknown
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(bad > 0);              // the NaN, saturated and tripped cycles held
  CHECK(good > 4U * 900U);     // and the others did not
  CHECK(std::isfinite(sink));  // a failed command is a zero increment, never NaN
}
