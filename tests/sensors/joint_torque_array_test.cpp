// JointTorqueSensors: the contact map is -J_p^T (J_p by finite differences of point_position),
// internal() is the chain's gravity torques and the derivative of the potential energy, and
// the sign convention is the static equilibrium tau = g(q) - J_p^T f; saturation and NaN flags.
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

namespace {

using forcesense::test::inf;
namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Arm = fs::Chain<fs::robots::RrcK1207i>;
using State = fs::ChainState<Arm>;
using JointVector = Arm::JointVector;
using Sensors = fs::JointTorqueSensors<Arm>;

JointVector random_q(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  JointVector q;
  for (Eigen::Index i = 0; i < Arm::dof; ++i) {
    q(i) = u(rng);
  }
  return q;
}

fs::Vector3 random_vector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

fs::Isometry3 random_tool(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  fs::Isometry3 T = fs::Isometry3::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = 0.2 * fs::Vector3(u(rng), u(rng), u(rng));
  return T;
}

// Central finite difference of a scalar function of q (h = 1e-6 rad: truncation ~h^2, rounding
// ~1e-16 * |value| / h).
template <class F>
JointVector gradient(const Arm& arm, const JointVector& q, F&& f) {
  const double h = 1e-6;
  JointVector g;
  for (Eigen::Index i = 0; i < Arm::dof; ++i) {
    JointVector qp = q;
    JointVector qm = q;
    qp(i) += h;
    qm(i) -= h;
    State sp(arm);
    State sm(arm);
    REQUIRE(sp.update(qp));
    REQUIRE(sm.update(qm));
    g(i) = (f(sp) - f(sm)) / (2.0 * h);
  }
  return g;
}

// Potential energy of the link weights and a payload at the tool [J].
double potential(const State& s, const fs::Payload& payload) {
  const fs::Vector3 g = Arm::gravity_base();
  double v = -payload.mass * g.dot(fs::point_position(s, Arm::tool, payload.cog_tool));
  for (int link = 1; link <= Arm::dof; ++link) {
    const auto& m = fs::robots::RrcK1207i::masses[static_cast<std::size_t>(link - 1)];
    v -= m.mass * g.dot(fs::point_position(s, link, fs::Vector3(m.cog[0], m.cog[1], m.cog[2])));
  }
  return v;
}

}  // namespace

TEST_CASE("joint contact map equals -J_p^T with J_p from finite differences of the point",
          "[sensors][joint_torque_array][property]") {
  std::mt19937 rng(Catch::rngSeed());
  const Sensors sensors;
  std::uniform_int_distribution<int> pick(0, Arm::tool);
  for (int trial = 0; trial < 200; ++trial) {
    Arm arm;
    arm.T_flange_tool = random_tool(rng);
    State s(arm);
    const JointVector q = random_q(rng);
    REQUIRE(s.update(q));
    const int body = pick(rng);
    const fs::Vector3 p = random_vector(rng, 0.3);
    const fs::Vector3 f = random_vector(rng, 50.0);
    const JointVector predicted = sensors.contact_map(s, body, p) * f;
    // Independent: -(dp/dq)^T f, i.e. the gradient of -f . p(q).
    const JointVector expected =
        -gradient(arm, q, [&](const State& x) { return f.dot(fs::point_position(x, body, p)); });
    CHECK_THAT((predicted - expected).norm(), WithinAbs(0.0, 1e-6));
    // And the chain's analytic Jacobian, tightly.
    Arm::Jacobian J;
    REQUIRE(fs::jacobian(s, body, p, J));
    CHECK_THAT((predicted + J.topRows<3>().transpose() * f).norm(), WithinAbs(0.0, 1e-10));
    // Joints beyond the contact body carry nothing.
    for (int j = body + 1; j <= Arm::dof; ++j) {
      CHECK(sensors.contact_map(s, body, p).row(j - 1).isZero(0.0));
    }
  }
}

TEST_CASE("a force on link 1 at q = 0 loads only joint 1, by hand",
          "[sensors][joint_torque_array]") {
  // At q = 0 frame 1 is frame 0 (a0 = d1 = 0). A force (0, 10, 0) N at (0.1, 0, 0) m on link 1:
  // holding torque about z1 = -(z1 x r) . f = -((0, 0.1, 0) . (0, 10, 0)) = -1 N m.
  State s;
  REQUIRE(s.update(JointVector::Zero()));
  const JointVector tau =
      Sensors{}.contact_map(s, 1, fs::Vector3(0.1, 0.0, 0.0)) * fs::Vector3(0.0, 10.0, 0.0);
  CHECK_THAT(tau(0), WithinAbs(-1.0, 1e-14));
  CHECK(tau.tail<6>().isZero(0.0));
}

TEST_CASE(
    "joint internal() is the chain's gravity torques and the gradient of the potential "
    "energy",
    "[sensors][joint_torque_array][property]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> mass(0.0, 10.0);
  const Sensors sensors;
  for (int trial = 0; trial < 100; ++trial) {
    Arm arm;
    arm.T_flange_tool = random_tool(rng);
    State s(arm);
    const JointVector q = random_q(rng);
    REQUIRE(s.update(q));
    const fs::Payload payload{mass(rng), random_vector(rng, 0.1)};
    const JointVector internal = sensors.internal(s, payload);
    JointVector tau;
    REQUIRE(fs::gravity_torques(s, Arm::gravity_base(), payload, tau));
    CHECK((internal - tau).norm() == 0.0);
    const JointVector dV = gradient(arm, q, [&](const State& x) { return potential(x, payload); });
    CHECK_THAT((internal - dV).norm(), WithinAbs(0.0, 1e-6));
    // Gravity is a force at the CoG: the payload's part through the contact map.
    const JointVector via_map =
        sensors.contact_map(s, Arm::tool, payload.cog_tool) * (payload.mass * Arm::gravity_base());
    CHECK_THAT((internal - sensors.internal(s, fs::Payload{}) - via_map).norm(),
               WithinAbs(0.0, 1e-10));
  }
}

TEST_CASE(
    "sign convention: at rest the sensors read g(q) - J_p^T f, the gradient of the total "
    "potential",
    "[sensors][joint_torque_array][property]") {
  // A constant contact force f on the robot has potential -f . p(q); at static equilibrium the
  // actuators hold tau = d/dq (V_gravity - f . p).
  std::mt19937 rng(Catch::rngSeed());
  const Sensors sensors;
  for (int trial = 0; trial < 50; ++trial) {
    const Arm arm;
    State s(arm);
    const JointVector q = random_q(rng);
    REQUIRE(s.update(q));
    const int body = 1 + trial % Arm::dof;
    const fs::Vector3 p = random_vector(rng, 0.2);
    const fs::Vector3 f = random_vector(rng, 30.0);
    const JointVector reading =
        sensors.internal(s, fs::Payload{}) + sensors.contact_map(s, body, p) * f;
    const JointVector expected = gradient(arm, q, [&](const State& x) {
      return potential(x, fs::Payload{}) - f.dot(fs::point_position(x, body, p));
    });
    CHECK_THAT((reading - expected).norm(), WithinAbs(0.0, 1e-6));
  }
}

TEST_CASE("joint check() flags saturation per joint and NaN; make() refuses a bad range",
          "[sensors][joint_torque_array]") {
  JointVector range;
  range << 300, 300, 150, 150, 50, 50, 20;
  auto sensors = Sensors::make(range);
  REQUIRE(sensors.has_value());
  Sensors::Sample sample;
  sample.stamp = 0.02;
  sample.value = 0.5 * range;
  CHECK(sensors->check(sample).ok());
  for (Eigen::Index j = 0; j < Arm::dof; ++j) {
    Sensors::Sample s = sample;
    s.value(j) = -range(j);
    const fs::HealthFlags st = sensors->check(s);
    CHECK(st.has(fs::HealthFlag::saturated));
    CHECK(st.component == static_cast<int>(j));
  }
  Sensors::Sample nan = sample;
  nan.value(3) = std::numeric_limits<double>::infinity();
  CHECK(sensors->check(nan).has(fs::HealthFlag::not_finite));
  CHECK(sensors->check(nan).component == 3);
  Sensors::Sample stale = sample;
  stale.status.set(fs::HealthFlag::stale);
  CHECK_FALSE(sensors->check(stale).ok());
  JointVector bad = range;
  bad(4) = std::numeric_limits<double>::quiet_NaN();
  auto refused = Sensors::make(bad);
  REQUIRE_FALSE(refused.has_value());
  CHECK(refused.error().message.find("joint 5") != std::string::npos);
  bad(4) = 0.0;
  CHECK(Sensors::make(bad).code() == fs::Errc::invalid_argument);
}

TEST_CASE("joint predictions are NaN for an invalid state and zero for a body off the chain",
          "[sensors][joint_torque_array]") {
  const Sensors sensors;
  State s;
  JointVector q = JointVector::Zero();
  q(0) = std::numeric_limits<double>::infinity();
  CHECK_FALSE(s.update(q));
  CHECK(sensors.internal(s, fs::Payload{}).array().isNaN().all());
  CHECK(sensors.contact_map(s, 3, fs::Vector3::Zero()).array().isNaN().all());
  REQUIRE(s.update(JointVector::Zero()));
  CHECK(sensors.contact_map(s, Arm::tool + 1, fs::Vector3::Zero()).isZero(0.0));
  CHECK(sensors.contact_map(s, -1, fs::Vector3::Zero()).isZero(0.0));
  CHECK(sensors.contact_map(s, Arm::base, fs::Vector3(1.0, 2.0, 3.0)).isZero(0.0));
}

TEST_CASE("joint predictions are NaN, never a plausible zero, for a NaN/Inf payload or point",
          "[sensors][joint_torque_array]") {
  const Sensors sensors;
  State s;
  REQUIRE(s.update(JointVector::Constant(0.4)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A valid payload gives finite torques (so the NaN below comes from the bad input).
  CHECK(sensors.internal(s, fs::Payload{1.0, fs::Vector3(0.0, 0.0, 0.1)}).allFinite());
  CHECK(sensors.internal(s, fs::Payload{nan, fs::Vector3::Zero()}).array().isNaN().all());
  CHECK(sensors.internal(s, fs::Payload{1.0, fs::Vector3(inf, 0.0, 0.0)}).array().isNaN().all());
  CHECK(sensors.internal(s, fs::Payload{inf, fs::Vector3::Zero()}).array().isNaN().all());
  CHECK(sensors.contact_map(s, 3, fs::Vector3(nan, 0.0, 0.0)).array().isNaN().all());
  CHECK(sensors.contact_map(s, 3, fs::Vector3(0.0, -inf, 0.0)).array().isNaN().all());
  // Even for a body whose map would be zero (off the chain): the point is garbage.
  CHECK(sensors.contact_map(s, 99, fs::Vector3(nan, 0.0, 0.0)).array().isNaN().all());
}
