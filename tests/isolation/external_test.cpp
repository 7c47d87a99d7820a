// isolate(): external = measured - bias - internal for the wrist sensor, the joint torque sensors
// and the skin, checked against references built from the chain alone (transform_wrench of the
// weights and the contact, gravity_torques and J^T f), and every fault path.
#include <cmath>
#include <limits>
#include <random>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/isolation/external.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"
#include "support/sensor_archetypes.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

using forcesense::test::kNaN;

template <class M>
bool all_nan(const M& m) {
  return m.array().isNaN().all();
}

// Reading of the wrist sensor from first principles: every downstream weight and the contact
// force moved to the sensor origin with transform_wrench.
fs::Vector6 wrist_reference(const ft::Lwa3Wrist& wrist,
                            const ft::Lwa3State& state,
                            const fs::Payload& payload,
                            const fs::Vector3& p_tool,
                            const fs::Vector3& f_base) {
  const fs::Isometry3 T_s_b = wrist.T_base_sensor(state).inverse();
  const fs::Vector3 g = state.chain().gravity_base();
  const auto at = [&](const fs::Vector3& p_base, const fs::Vector3& f) {
    fs::Isometry3 T_s_p = fs::Isometry3::Identity();
    T_s_p.translation() = T_s_b * p_base;
    return fs::transform_wrench(T_s_p, fs::Wrench{T_s_b.linear() * f, fs::Vector3::Zero()});
  };
  const fs::Isometry3& T_tool = state.T_base_body(ft::Lwa3::tool);
  fs::Wrench w = at(T_tool * payload.cog_tool, payload.mass * g);
  w += at(wrist.T_base_sensor(state) * wrist.tool().cog_sensor, wrist.tool().mass * g);
  w += at(T_tool * p_tool, f_base);
  return w.to_vector_fn();
}

}  // namespace

TEST_CASE("isolate gives the contact wrench at the wrist in random poses",
          "[isolation][external]") {
  std::mt19937 rng(7);
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  for (int trial = 0; trial < 50; ++trial) {
    REQUIRE(state.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    const fs::Payload payload{1.3, ft::random_point(rng, 0.05)};
    const fs::Vector3 p_tool = ft::random_point(rng, 0.05);
    const fs::Vector3 f = 20.0 * ft::random_unit_vector(rng);
    fs::Vector6 bias;
    bias << 1.5, -2.0, 0.7, 0.05, -0.03, 0.02;
    ft::Lwa3Wrist::Sample s;
    s.value = wrist_reference(wrist, state, payload, p_tool, f) + bias;
    const auto ext = fs::isolate(wrist, state, s, payload, bias);
    REQUIRE(ext.ok());
    const fs::Vector6 expected =
        wrist_reference(wrist, state, fs::Payload{}, p_tool, f) -
        wrist_reference(wrist, state, fs::Payload{}, p_tool, fs::Vector3::Zero());
    CHECK((ext.value - expected).norm() < 1e-12);
  }
}

TEST_CASE("isolate gives minus J^T f for the joint torque sensors", "[isolation][external]") {
  std::mt19937 rng(8);
  const auto joints = ft::k1207i_joints();
  ft::K1207iState state;
  for (int trial = 0; trial < 50; ++trial) {
    REQUIRE(state.update(ft::random_joint_positions<ft::K1207i>(rng)));
    const fs::Payload payload = ft::random_payload(rng);
    const int body = 1 + trial % (ft::K1207i::tool);
    const fs::Vector3 p = ft::random_point(rng, 0.1);
    const fs::Vector3 f = 30.0 * ft::random_unit_vector(rng);
    ft::K1207i::JointVector g;
    ft::K1207i::JointVector jtf;
    REQUIRE(fs::gravity_torques(state, ft::K1207i::gravity_base(), payload, g));
    REQUIRE(fs::joint_torques_from_force(state, body, p, f, jtf));
    ft::K1207i::JointVector bias = ft::K1207i::JointVector::LinSpaced(-1.0, 1.0);
    ft::K1207iJoints::Sample s;
    s.value = g - jtf + bias;  // holding torques push back against the contact
    const auto ext = fs::isolate(joints, state, s, payload, bias);
    REQUIRE(ext.ok());
    CHECK((ext.value + jtf).norm() < 1e-9);
  }
}

TEST_CASE("isolate gives the taxel pressing forces of the skin", "[isolation][external]") {
  const auto skin = ft::k1207i_skin();
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Constant(0.3)));
  const fs::Taxel& t = skin.taxel(42);
  // A force pushing 12 N into taxel 42 along its inward normal.
  const fs::Vector3 f = -12.0 * (state.T_base_body(t.body).linear() * t.normal);
  ft::K1207iSkin::Sample s;
  s.value = skin.contact_map(state, t.body, t.position) * f;
  s.value(42) += 0.25;
  ft::K1207iSkin::Measurement bias = ft::K1207iSkin::Measurement::Zero();
  bias(42) = 0.25;
  const auto ext = fs::isolate(skin, state, s, fs::Payload{2.0, fs::Vector3::Zero()}, bias);
  REQUIRE(ext.ok());
  CHECK_THAT(ext.value(42), WithinAbs(12.0, 1e-12));
  CHECK(ext.value.cwiseAbs().sum() - std::abs(ext.value(42)) < 1e-12);
}

TEST_CASE("isolate works for any ForceSensor policy (archetype)", "[isolation][external]") {
  const ft::ForceSensorArchetype<3> sensor;
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Zero()));
  ft::ForceSensorArchetype<3>::Sample s;
  s.value << 1.0, 2.0, 3.0;
  const auto ext = fs::isolate(sensor, state, s, fs::Payload{}, Eigen::Vector3d(1.0, 1.0, 1.0));
  REQUIRE(ext.ok());
  CHECK(ext.value == Eigen::Vector3d(0.0, 1.0, 2.0));
}

TEST_CASE("isolate faults with all NaN on a bad sample, state, bias or payload",
          "[isolation][external]") {
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  REQUIRE(state.update(ft::Lwa3::JointVector::Constant(0.2)));
  const fs::Vector6 zero = fs::Vector6::Zero();
  ft::Lwa3Wrist::Sample good;
  good.value = wrist.internal(state, fs::Payload{});
  REQUIRE(fs::isolate(wrist, state, good, fs::Payload{}, zero).ok());

  SECTION("NaN component") {
    auto s = good;
    s.value(4) = kNaN;
    const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, zero);
    CHECK(ext.health.health() == fs::Health::fault);
    CHECK(ext.health.has(fs::HealthFlag::not_finite));
    CHECK(ext.health.component == 4);
    CHECK(all_nan(ext.value));
  }
  SECTION("NaN time stamp") {
    auto s = good;
    s.stamp = kNaN;
    const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, zero);
    CHECK(ext.health.has(fs::HealthFlag::not_finite));
    CHECK(all_nan(ext.value));
  }
  SECTION("saturated axis") {
    auto s = good;
    s.value(2) = 400.0;
    const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, zero);
    CHECK(ext.health.has(fs::HealthFlag::saturated));
    CHECK(ext.health.component == 2);
    CHECK(all_nan(ext.value));
  }
  SECTION("stale and device faults set by the transport") {
    auto s = good;
    s.status.set(fs::HealthFlag::stale);
    CHECK(fs::isolate(wrist, state, s, fs::Payload{}, zero).health.has(fs::HealthFlag::stale));
    s.status = fs::netft_status_flags(0x00040000U);
    const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, zero);
    CHECK(ext.health.has(fs::HealthFlag::device_fault));
    CHECK(all_nan(ext.value));
  }
  SECTION("a latched monitor alone keeps the result") {
    auto s = good;
    s.status = fs::netft_status_flags(0x00010000U);
    const auto ext = fs::isolate(wrist, state, s, fs::Payload{}, zero);
    CHECK(ext.ok());
    CHECK(ext.health.has(fs::HealthFlag::monitor_latched));
    CHECK(ext.value.norm() < 1e-12);
  }
  SECTION("invalid state") {
    ft::Lwa3State bad(ft::lwa3_arm());
    REQUIRE_FALSE(bad.update(ft::Lwa3::JointVector::Constant(kNaN)));
    const auto ext = fs::isolate(wrist, bad, good, fs::Payload{}, zero);
    CHECK(ext.health.has(fs::HealthFlag::invalid_state));
    CHECK(all_nan(ext.value));
  }
  SECTION("non-finite bias, payload or negative mass") {
    fs::Vector6 b = zero;
    b(0) = std::numeric_limits<double>::infinity();
    CHECK(fs::isolate(wrist, state, good, fs::Payload{}, b)
              .health.has(fs::HealthFlag::invalid_input));
    CHECK(all_nan(
        fs::isolate(wrist, state, good, fs::Payload{kNaN, fs::Vector3::Zero()}, zero).value));
    const auto ext = fs::isolate(wrist, state, good, fs::Payload{-1.0, fs::Vector3::Zero()}, zero);
    CHECK(ext.health.has(fs::HealthFlag::invalid_input));
    CHECK(all_nan(ext.value));
  }
}

TEST_CASE("isolate faults when the result overflows to Inf", "[isolation][external]") {
  const ft::K1207iJoints joints;  // unbounded range: the check passes huge readings
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Zero()));
  ft::K1207iJoints::Sample s;
  s.value = ft::K1207i::JointVector::Zero();
  s.value(3) = 1.7e308;
  ft::K1207i::JointVector bias = ft::K1207i::JointVector::Zero();
  bias(3) = -1.7e308;
  const auto ext = fs::isolate(joints, state, s, fs::Payload{}, bias);
  CHECK(ext.health.health() == fs::Health::fault);
  CHECK(ext.health.has(fs::HealthFlag::not_finite));
  CHECK(ext.health.component == 3);
  CHECK(all_nan(ext.value));
}
