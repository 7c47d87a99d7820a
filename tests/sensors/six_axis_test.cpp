// SixAxisWrist: contact map and internal prediction against independent computations with
// transform_wrench, saturation and status flags, ATI presets, setup refusals.
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Geometry>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/six_axis.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

namespace {

using forcesense::test::inf;
namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Arm = fs::Chain<fs::robots::RrcK1207i>;
using State = fs::ChainState<Arm>;
using Wrist = fs::SixAxisWrist<Arm>;

fs::Isometry3 random_pose(std::mt19937& rng, double reach) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  fs::Isometry3 T = fs::Isometry3::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = reach * fs::Vector3(u(rng), u(rng), u(rng));
  return T;
}

Arm::JointVector random_joints(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  Arm::JointVector q;
  for (Eigen::Index i = 0; i < Arm::dof; ++i) {
    q(i) = u(rng);
  }
  return q;
}

fs::Vector3 random_offset(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

// The wrench a force f_base at point p_base exerts, seen at the sensor: a pure force at a frame
// placed at the point (base axes), moved into the sensor frame by transform_wrench.
fs::Wrench force_at_point_in_sensor(const fs::Isometry3& T_base_sensor,
                                    const fs::Vector3& p_base,
                                    const fs::Vector3& f_base) {
  fs::Isometry3 T_base_point = fs::Isometry3::Identity();
  T_base_point.translation() = p_base;
  const fs::Isometry3 T_sensor_point = T_base_sensor.inverse() * T_base_point;
  return fs::transform_wrench(T_sensor_point, fs::Wrench{f_base, fs::Vector3::Zero()});
}

void check_near(const fs::Vector6& a, const fs::Vector6& b, double tol) {
  CHECK_THAT((a - b).norm(), WithinAbs(0.0, tol));
}

}  // namespace

TEST_CASE(
    "wrist contact map equals the force moved to the sensor origin downstream, zero "
    "upstream",
    "[sensors][six_axis][property]") {
  std::mt19937 rng(Catch::rngSeed());
  int downstream = 0;
  int upstream = 0;
  for (const int mount : {Arm::flange, 5, 0}) {
    for (int trial = 0; trial < 100; ++trial) {
      Arm arm;
      arm.T_flange_tool = random_pose(rng, 0.2);
      State state(arm);
      REQUIRE(state.update(random_joints(rng)));
      auto wrist = Wrist::make(mount, random_pose(rng, 0.1), fs::ati_gamma_si_130_10);
      REQUIRE(wrist.has_value());
      std::uniform_int_distribution<int> pick(0, Arm::tool);
      const int body = pick(rng);
      const fs::Vector3 p_body = random_offset(rng, 0.3);
      const fs::Vector3 f = random_offset(rng, 50.0);
      const fs::Vector6 predicted = wrist->contact_map(state, body, p_body) * f;
      // Independent pose of the sensor: forward kinematics of the mount times its transform.
      const fs::Isometry3 T_base_sensor =
          fs::forward_kinematics(state, mount) * wrist->T_body_sensor();
      if (body > mount) {
        ++downstream;
        const fs::Vector3 p_base = fs::point_position(state, body, p_body);
        check_near(predicted, force_at_point_in_sensor(T_base_sensor, p_base, f).to_vector_fn(),
                   1e-10 * (1.0 + f.norm()));
      } else {
        ++upstream;
        CHECK(predicted.isZero(0.0));
      }
      CHECK_THAT((wrist->T_base_sensor(state).matrix() - T_base_sensor.matrix()).norm(),
                 WithinAbs(0.0, 1e-12));
    }
  }
  CHECK(downstream > 50);
  CHECK(upstream > 50);
}

TEST_CASE(
    "wrist internal() equals the tool, payload and downstream link weights moved into the "
    "sensor frame",
    "[sensors][six_axis][property]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> mass(0.0, 5.0);
  for (const int mount : {Arm::flange, Arm::dof, 4}) {
    for (int trial = 0; trial < 50; ++trial) {
      Arm arm;
      arm.T_flange_tool = random_pose(rng, 0.15);
      State state(arm);
      REQUIRE(state.update(random_joints(rng)));
      const fs::ToolLoad tool{mass(rng), random_offset(rng, 0.1)};
      auto wrist = Wrist::make(mount, random_pose(rng, 0.05), fs::ati_gamma_us_30_100, tool);
      REQUIRE(wrist.has_value());
      const fs::Payload payload{mass(rng), random_offset(rng, 0.1)};
      const fs::Vector3 g = Arm::gravity_base();
      const fs::Isometry3 T_base_sensor =
          fs::forward_kinematics(state, mount) * wrist->T_body_sensor();
      // Tool weight: its CoG is given in the sensor frame.
      fs::Wrench expected =
          force_at_point_in_sensor(T_base_sensor, T_base_sensor * tool.cog_sensor, tool.mass * g);
      expected += force_at_point_in_sensor(
          T_base_sensor, fs::point_position(state, Arm::tool, payload.cog_tool), payload.mass * g);
      for (int link = mount + 1; link <= Arm::dof; ++link) {
        const auto& lm = fs::robots::RrcK1207i::masses[static_cast<std::size_t>(link - 1)];
        const fs::Vector3 cog(lm.cog[0], lm.cog[1], lm.cog[2]);
        expected += force_at_point_in_sensor(T_base_sensor, fs::point_position(state, link, cog),
                                             lm.mass * g);
      }
      const fs::Vector6 internal = wrist->internal(state, payload);
      check_near(internal, expected.to_vector_fn(), 1e-10);
      // Gravity is a force at the CoG: the same through the contact map (payload on the tool).
      const fs::Vector6 via_map =
          wrist->contact_map(state, Arm::tool, payload.cog_tool) * (payload.mass * g);
      const fs::Vector6 without_payload = wrist->internal(state, fs::Payload{});
      check_near(internal - without_payload, via_map, 1e-10);
    }
  }
}

TEST_CASE("a 1 kg tool straight below the sensor on the flange reads its weight as a pure force",
          "[sensors][six_axis]") {
  // Hand calculation: sensor axes equal to base axes, tool CoG 0.1 m along the sensor's -x
  // (the direction of gravity, -x0 for the RRC mounting): force (-9.80665, 0, 0) N, moment
  // r x f = (-0.1, 0, 0) x (-9.80665, 0, 0) = 0.
  State state;
  REQUIRE(state.update(Arm::JointVector::Zero()));
  const fs::Isometry3 T_flange_sensor = fs::forward_kinematics(state, Arm::flange).inverse();
  auto wrist = Wrist::make(Arm::flange, T_flange_sensor, fs::ati_gamma_si_130_10,
                           {1.0, fs::Vector3(-0.1, 0.0, 0.0)});
  REQUIRE(wrist.has_value());
  const fs::Vector6 m = wrist->internal(state, fs::Payload{});
  fs::Vector6 expected;
  expected << -fs::units::standard_gravity, 0.0, 0.0, 0.0, 0.0, 0.0;
  check_near(m, expected, 1e-12);
  // Move the CoG 0.2 m along +y: moment (0, 0.2, 0) x (-9.80665, 0, 0) = (0, 0, 1.96133) N m.
  auto offset = Wrist::make(Arm::flange, T_flange_sensor, fs::ati_gamma_si_130_10,
                            {1.0, fs::Vector3(0.0, 0.2, 0.0)});
  REQUIRE(offset.has_value());
  const fs::Wrench w = offset->to_wrench(offset->internal(state, fs::Payload{}));
  CHECK_THAT(w.torque.z(), WithinAbs(0.2 * fs::units::standard_gravity, 1e-12));
  CHECK_THAT(w.torque.head<2>().norm(), WithinAbs(0.0, 1e-12));
}

TEST_CASE("ATI Gamma presets hold the data-sheet ranges in SI", "[sensors][six_axis]") {
  // ati_gamma.csv: SI-130-10 is 130/130/400 N and 10 N m; US-30-100 is 30/30/100 lbf and
  // 100 in lbf. By hand: 1 lbf = 4.4482216152605 N, 1 in lbf = 0.112984829027617 N m.
  CHECK(fs::ati_gamma_si_130_10.limit_fn == std::array<double, 6>{130, 130, 400, 10, 10, 10});
  CHECK_THAT(fs::ati_gamma_us_30_100.limit_fn[0], WithinAbs(30 * 4.4482216152605, 1e-9));
  CHECK_THAT(fs::ati_gamma_us_30_100.limit_fn[2], WithinAbs(100 * 4.4482216152605, 1e-9));
  CHECK_THAT(fs::ati_gamma_us_30_100.limit_fn[3], WithinAbs(100 * 0.112984829027617, 1e-9));
  CHECK_THAT(fs::ati_gamma_us_30_100.limit_fn[5], WithinAbs(100 * 0.112984829027617, 1e-9));
}

TEST_CASE("wrist check() flags saturation per axis, NaN values and stamps, and keeps device flags",
          "[sensors][six_axis]") {
  auto wrist = Wrist::make(Arm::flange, fs::Isometry3::Identity(), fs::ati_gamma_si_130_10);
  REQUIRE(wrist.has_value());
  Wrist::Sample sample;
  sample.stamp = 1.0;
  sample.value << 100.0, -100.0, 390.0, 9.0, -9.0, 9.9;
  CHECK(wrist->check(sample).ok());
  for (Eigen::Index axis = 0; axis < 6; ++axis) {
    Wrist::Sample s = sample;
    s.value(axis) = (axis % 2 == 0 ? 1.0 : -1.0) * wrist->range()(axis);  // exactly at range
    const fs::HealthFlags st = wrist->check(s);
    CHECK_FALSE(st.ok());
    CHECK(st.has(fs::HealthFlag::saturated));
    CHECK(st.component == static_cast<int>(axis));
  }
  Wrist::Sample nan = sample;
  nan.value(4) = std::numeric_limits<double>::quiet_NaN();
  const fs::HealthFlags st_nan = wrist->check(nan);
  CHECK(st_nan.has(fs::HealthFlag::not_finite));
  CHECK_FALSE(st_nan.has(fs::HealthFlag::saturated));
  CHECK(st_nan.component == 4);
  Wrist::Sample inf_stamp = sample;
  inf_stamp.stamp = std::numeric_limits<double>::infinity();
  CHECK(wrist->check(inf_stamp).has(fs::HealthFlag::not_finite));
  Wrist::Sample device = sample;
  device.status = fs::netft_status_flags(0x80000000U);
  CHECK(wrist->check(device).has(fs::HealthFlag::device_fault));
  CHECK_FALSE(wrist->check(device).ok());
  // The default sensor has no range: nothing saturates.
  Wrist::Sample big = sample;
  big.value.setConstant(1e12);
  CHECK(Wrist{}.check(big).ok());
}

TEST_CASE("Net F/T status words map to flags: a latched monitor alone is not a fault",
          "[sensors][six_axis]") {
  CHECK(fs::netft_status_flags(0U).ok());
  CHECK(fs::netft_status_flags(0U).bits == 0U);
  const fs::HealthFlags latched = fs::netft_status_flags(0x00010000U);
  CHECK(latched.ok());
  CHECK(latched.has(fs::HealthFlag::monitor_latched));
  const fs::HealthFlags sat = fs::netft_status_flags(0x80020000U);
  CHECK(sat.has(fs::HealthFlag::saturated));
  CHECK(sat.has(fs::HealthFlag::device_fault));
  for (const std::uint32_t word : {0x80000000U, 0x00100000U, 0x00004000U, 0x00000001U}) {
    CHECK_FALSE(fs::netft_status_flags(word).ok());
    CHECK(fs::netft_status_flags(word).has(fs::HealthFlag::device_fault));
  }
  CHECK_FALSE(fs::netft_status_flags(0x00010001U).ok());
}

TEST_CASE("an invalid chain state makes wrist predictions NaN, never plausible numbers",
          "[sensors][six_axis]") {
  State state;
  Arm::JointVector q = Arm::JointVector::Zero();
  q(2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(state.update(q));
  const Wrist wrist;
  CHECK(wrist.internal(state, fs::Payload{}).array().isNaN().all());
  CHECK(wrist.contact_map(state, Arm::tool, fs::Vector3::Zero()).array().isNaN().all());
  CHECK(wrist.T_base_sensor(state).matrix().array().isNaN().all());
}

TEST_CASE("a NaN/Inf payload or contact point makes wrist predictions NaN, for every body",
          "[sensors][six_axis]") {
  State state;
  REQUIRE(state.update(Arm::JointVector::Constant(0.4)));
  const Wrist wrist;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(wrist.internal(state, fs::Payload{1.0, fs::Vector3(0.0, 0.0, 0.1)}).allFinite());
  CHECK(wrist.internal(state, fs::Payload{nan, fs::Vector3::Zero()}).array().isNaN().all());
  CHECK(wrist.internal(state, fs::Payload{1.0, fs::Vector3(0.0, inf, 0.0)}).array().isNaN().all());
  CHECK(wrist.contact_map(state, Arm::tool, fs::Vector3(nan, 0.0, 0.0)).array().isNaN().all());
  // A body the sensor does not see would give a zero map: a NaN point must not.
  REQUIRE_FALSE(wrist.sees(2));
  CHECK(wrist.contact_map(state, 2, fs::Vector3(0.0, 0.0, inf)).array().isNaN().all());
}

TEST_CASE("wrist make() refuses bad descriptions with a message", "[sensors][six_axis]") {
  const fs::Isometry3 I = fs::Isometry3::Identity();
  SECTION("mount beyond the flange") {
    auto w = Wrist::make(Arm::tool, I, fs::ati_gamma_si_130_10);
    REQUIRE_FALSE(w.has_value());
    CHECK(w.code() == fs::Errc::invalid_argument);
    CHECK(w.error().message.find("mount_body") != std::string::npos);
  }
  SECTION("negative mount") {
    CHECK(Wrist::make(-1, I, fs::ati_gamma_si_130_10).code() == fs::Errc::invalid_argument);
  }
  SECTION("a scaled rotation") {
    fs::Isometry3 T = I;
    T.linear() *= 1.01;
    auto w = Wrist::make(Arm::flange, T, fs::ati_gamma_si_130_10);
    REQUIRE_FALSE(w.has_value());
    CHECK(w.error().message.find("orthonormal") != std::string::npos);
  }
  SECTION("a reflection") {
    fs::Isometry3 T = I;
    T.linear() = -fs::Matrix3::Identity();
    CHECK(Wrist::make(Arm::flange, T, fs::ati_gamma_si_130_10).code() ==
          fs::Errc::invalid_argument);
  }
  SECTION("NaN transform") {
    fs::Isometry3 T = I;
    T.translation().x() = std::numeric_limits<double>::quiet_NaN();
    CHECK(Wrist::make(Arm::flange, T, fs::ati_gamma_si_130_10).code() == fs::Errc::not_finite);
  }
  SECTION("zero range") {
    fs::SixAxisRange r = fs::ati_gamma_si_130_10;
    r.limit_fn[3] = 0.0;
    auto w = Wrist::make(Arm::flange, I, r);
    REQUIRE_FALSE(w.has_value());
    CHECK(w.error().message.find("axis 3") != std::string::npos);
  }
  SECTION("negative tool mass") {
    CHECK(
        Wrist::make(Arm::flange, I, fs::ati_gamma_si_130_10, {-1.0, fs::Vector3::Zero()}).code() ==
        fs::Errc::invalid_argument);
  }
}
