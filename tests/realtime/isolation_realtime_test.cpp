// Real-time rules for isolation: isolate() for the wrist sensor, the joint torque sensors and the
// skin (with a plain and a blended bias), the in-motion isolate() for the wrist and the joints
// (with and without friction), the tare accumulator, the bias' blend, age and tilt,
// the drift monitor and the contact points allocate nothing per cycle (counted global allocator and
// Eigen's malloc guard), the fail-safe paths included.
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/contact.hpp>
#include <forcesense/isolation/drift.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/isolation/multi_contact.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

TEST_CASE("isolation allocates nothing per cycle", "[realtime][isolation]") {
  // Setup (may allocate).
  const auto wrist = ft::lwa3_wrist();
  const auto joints = ft::k1207i_joints();
  const auto skin = ft::k1207i_skin();
  ft::Lwa3State ws(ft::lwa3_arm());
  ft::K1207iState js;
  fs::Payload payload{0.5, fs::Vector3(0.0, 0.0, 0.02)};
  payload.inertia_cog = fs::Matrix3::Identity() * 1e-3;
  fs::TareAccumulator<ft::Lwa3Wrist> acc(64);
  fs::BiasState<fs::Vector6> tared;
  tared.bias = fs::Vector6::Constant(0.1);
  tared.noise = fs::Vector6::Constant(0.01);
  tared.gravity_reference = fs::Vector3(0.0, 0.0, -1.0);
  tared.stamp = 0.0;
  tared.samples = 64;
  fs::Bias<fs::Vector6> bias(0.05);
  auto monitor = fs::DriftMonitor<fs::Vector6>::make(fs::Vector6::Constant(0.5), 50);
  REQUIRE(monitor.has_value());
  const ft::K1207i::JointVector joint_bias = ft::K1207i::JointVector::Constant(0.2);
  const ft::K1207iSkin::Measurement skin_bias = ft::K1207iSkin::Measurement::Zero();
  ft::Lwa3Wrist::Sample wsmp;
  ft::K1207iJoints::Sample jsmp;
  ft::K1207iSkin::Sample ssmp;
  fs::JointFriction<7> friction;
  friction.coulomb = ft::K1207i::JointVector::Constant(1.5);
  friction.viscous = ft::K1207i::JointVector::Constant(0.4);
  fs::Motion<7> jm;
  fs::Motion<ft::Lwa3::dof> wm;
  double sink = 0.0;
  unsigned bad = 0;
  unsigned good = 0;
  constexpr int cycles = 1000;

  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  for (int k = 0; k < cycles; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    ft::Lwa3::JointVector q = ft::Lwa3::JointVector::Constant(std::sin(t));
    ft::K1207i::JointVector qk = ft::K1207i::JointVector::Constant(std::cos(t));
    if (k % 100 == 99) {
      q(1) = std::nan("");  // the fail-safe paths run too
      qk(4) = std::nan("");
    }
    (void)ws.update(q);
    (void)js.update(qk);
    wsmp.value = wrist.internal(ws, payload) + fs::Vector6::Constant(0.1);
    wsmp.stamp = t;
    wsmp.sequence = static_cast<std::uint32_t>(k);
    wsmp.status = fs::netft_status_flags(k % 50 == 0 ? 0x00020000U : 0U);
    if (k == 10 || k == 500) {
      (void)bias.set(tared, t);  // a re-tare blends in
    }
    const auto we = fs::isolate(wrist, ws, wsmp, payload, bias);
    const auto we_plain = fs::isolate(wrist, ws, wsmp, payload, tared.bias);
    (void)acc.add(wrist, ws, wsmp, payload);
    const auto report = monitor->update(we);
    sink += report.tare_needed ? 1.0 : 0.0;
    const fs::Wrench ew = wrist.to_wrench(we_plain.value);
    const auto cp = fs::contact_point(ew, fs::SphereSurface{fs::Vector3(0, 0, 0.1), 0.01}, 0.5);
    const auto cq = fs::contact_point(ew, fs::PlaneSurface{}, 0.5);
    const auto cc = fs::contact_point(
        ew, fs::CylinderSurface{fs::Vector3::Zero(), fs::Vector3::UnitZ(), 0.01}, 0.5);
    sink += (cp.ok() ? 1.0 : 0.0) + cq.force + cc.force + fs::line_of_action(ew, 0.5).force;
    sink += bias.tilt(wrist, ws) + bias.age(t) + fs::gravity_direction(wrist, ws).x();

    jsmp.value = joints.internal(js, payload) + joint_bias;
    jsmp.stamp = t;
    const auto je = fs::isolate(joints, js, jsmp, payload, joint_bias);

    // The wrench at a tool point from the joint torques and from the wrist, and three fingertip
    // forces from the wrist wrench (the damped, near-singular path runs too: q = cos(t) passes
    // close to singular configurations, and the NaN cycles take the fault path).
    const ft::K1207i::JointVector joint_sd = ft::K1207i::JointVector::Constant(0.1);
    const auto jw =
        fs::estimate_wrench(joints, js, je, ft::K1207i::tool, fs::Vector3(0, 0, 0.1), joint_sd);
    const auto jf = fs::estimate_wrench(joints, js, je, 3, fs::Vector3(0.05, 0, 0), joint_sd);
    const auto ww = fs::estimate_wrench(wrist, ws, we_plain, ft::Lwa3::tool, fs::Vector3(0, 0, 0.1),
                                        fs::Vector6::Constant(0.05));
    fs::ContactSet<3> tips;
    tips.point = {fs::Vector3(-0.05, -0.1, 0.2), fs::Vector3(0.05, -0.1, 0.2),
                  fs::Vector3(0.0, 0.1, 0.2)};
    tips.direction = {-fs::Vector3::UnitZ(), -fs::Vector3::UnitZ(), -fs::Vector3::UnitZ()};
    const auto cf = fs::contact_forces(ew, tips, fs::Vector6::Constant(0.05));
    const auto fd = fs::fingertip_force_difference(ew, 0.05);
    sink += jw.wrench.force.sum() + jf.condition + ww.covariance.sum() + cf.magnitude.sum() +
            fd.value(0) + (jf.near_singular ? 1.0 : 0.0);

    ssmp.value = skin.internal(js, payload);
    ssmp.stamp = t;
    const auto se = fs::isolate(skin, js, ssmp, payload, skin_bias);

    // In motion: the inverse dynamics and the friction model (joints), the downstream bodies'
    // inertial wrench (wrist).
    jm.qd = ft::K1207i::JointVector::Constant(std::cos(3.0 * t));
    jm.qdd = ft::K1207i::JointVector::Constant(std::sin(5.0 * t));
    wm.qd = ft::Lwa3::JointVector::Constant(std::sin(2.0 * t));
    wm.qdd = ft::Lwa3::JointVector::Constant(std::cos(7.0 * t));
    if (k % 100 == 49) {
      jm.qd(2) = std::nan("");  // the motion's fail-safe path
    }
    jsmp.value = joints.internal(js, jm, payload) + friction.torque(jm.qd) + joint_bias;
    const auto jme = fs::isolate(joints, js, jm, jsmp, payload, joint_bias, friction);
    const auto jmr = fs::isolate(joints, js, jm, jsmp, payload, joint_bias);
    wsmp.value = wrist.internal(ws, wm, payload) + tared.bias;
    wsmp.status = {};
    const auto wme = fs::isolate(wrist, ws, wm, wsmp, payload, tared.bias);

    for (const bool ok : {we.ok(), we_plain.ok(), je.ok(), se.ok(), jme.ok(), jmr.ok(), wme.ok()}) {
      bad += ok ? 0U : 1U;
      good += ok ? 1U : 0U;
    }
    sink += we_plain.value.sum() + je.value.sum() + se.value.sum() + jme.value.sum() +
            jmr.value.sum() + wme.value.sum();
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(bad > 0);             // the NaN, saturated and un-tared cycles faulted
  CHECK(good > 6U * cycles);  // and the others did not
  CHECK(acc.full());
  CHECK(std::isnan(sink));  // the faults' NaN outputs propagated
}
