// estimate_wrench(): the wrench at a known point from joint torques (RRC K1207i, Franka Panda)
// and from a wrist sensor (Schunk LWA3), against readings built from the chain alone
// (joint_torques_from_wrench, transform_wrench), with noise (covariance coverage), at a
// singularity and on every fault path; and the wrench_map of both policies.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>
#include <forcesense/robots/franka_panda.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

using Panda = fs::Chain<fs::robots::FrankaPanda>;
using PandaState = fs::ChainState<Panda>;
using PandaJoints = fs::JointTorqueSensors<Panda>;

static_assert(fs::MapsWrenches<ft::K1207iJoints, ft::K1207iState>);
static_assert(fs::MapsWrenches<PandaJoints, PandaState>);
static_assert(fs::MapsWrenches<ft::Lwa3Wrist, ft::Lwa3State>);
static_assert(!fs::MapsWrenches<ft::K1207iSkin, ft::K1207iState>);  // normal-force taxels only

using forcesense::test::kNaN;

fs::Wrench random_wrench(std::mt19937& rng, double f, double n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  fs::Vector6 v;
  for (int i = 0; i < 6; ++i) {
    v(i) = u(rng);  // in order: the same wrenches with every compiler
  }
  return {v.head<3>() * f, v.tail<3>() * n};
}

/// Smallest over largest singular value of the 6 x dof Jacobian of the point.
template <class ChainT>
double jacobian_sv_ratio(const fs::ChainState<ChainT>& s, int body, const fs::Vector3& p) {
  typename ChainT::Jacobian J;
  REQUIRE(fs::jacobian(s, body, p, J));
  const Eigen::JacobiSVD<typename ChainT::Jacobian> svd(J);
  const auto& sv = svd.singularValues();
  return sv(sv.size() - 1) / sv(0);
}

/// Joint-torque reading at rest with a wrench at the point: g(q) - J^T w (+ noise).
template <class Sensors, class State>
typename Sensors::Sample joint_sample(
    const Sensors& sensors, const State& s, int body, const fs::Vector3& p, const fs::Wrench& w) {
  typename Sensors::Measurement tau;
  REQUIRE(fs::joint_torques_from_wrench(s, body, p, w, tau));
  typename Sensors::Sample smp;
  smp.value = sensors.internal(s, fs::Payload{}) - tau;
  return smp;
}

template <class ChainT>
void check_exact_recovery(const ChainT& chain, std::uint32_t seed) {
  const fs::JointTorqueSensors<ChainT> sensors;
  fs::ChainState<ChainT> s(chain);
  std::mt19937 rng(seed);
  const fs::Vector3 p(0.01, -0.02, 0.05);
  const typename ChainT::JointVector sd = ChainT::JointVector::Constant(0.1);
  int checked = 0;
  for (int k = 0; k < 200 && checked < 50; ++k) {
    REQUIRE(s.update(ft::random_joint_positions<ChainT>(rng)));
    if (jacobian_sv_ratio(s, ChainT::tool, p) < 0.05) {
      continue;  // near a singularity: checked in its own test
    }
    ++checked;
    const fs::Wrench w = random_wrench(rng, 40.0, 5.0);
    const auto r = fs::isolate(sensors, s, joint_sample(sensors, s, ChainT::tool, p, w),
                               fs::Payload{}, ChainT::JointVector::Zero());
    REQUIRE(r.ok());
    const fs::WrenchEstimate e = fs::estimate_wrench(sensors, s, r, ChainT::tool, p, sd);
    REQUIRE(e.ok());
    CHECK(e.trusted());
    CHECK(e.estimated == fs::WrenchPart::wrench);
    CHECK(e.rank == 6);
    CHECK(e.body == ChainT::tool);
    CHECK(e.p_body == p);
    CHECK(e.frame == fs::Frame::base);
    CHECK(e.condition >= 1.0);
    CHECK((e.wrench.to_vector_fn() - w.to_vector_fn()).norm() <= 1e-9 * w.to_vector_fn().norm());
  }
  CHECK(checked >= 20);
}

}  // namespace

TEST_CASE(
    "wrench_map of the joint torque sensors is minus J transposed with contact_map as its "
    "force columns",
    "[isolation][wrench_estimate]") {
  const auto sensors = ft::k1207i_joints();
  ft::K1207iState s;
  std::mt19937 rng(11);
  REQUIRE(s.update(ft::random_joint_positions<ft::K1207i>(rng)));
  const fs::Vector3 p(0.02, 0.01, -0.03);
  for (int body = 0; body <= ft::K1207i::tool; ++body) {
    const auto M = sensors.wrench_map(s, body, p);
    ft::K1207i::Jacobian J;
    REQUIRE(fs::jacobian(s, body, p, J));
    CHECK((M + J.transpose()).norm() <= 1e-12);
    CHECK((M.leftCols<3>() - sensors.contact_map(s, body, p)).norm() <= 1e-12);
  }
  CHECK(sensors.wrench_map(s, ft::K1207i::tool + 1, p).isZero());
  CHECK(sensors.wrench_map(s, 3, fs::Vector3(kNaN, 0, 0)).array().isNaN().all());
  ft::K1207iState bad;
  (void)bad.update(ft::K1207i::JointVector::Constant(kNaN));
  CHECK(sensors.wrench_map(bad, 3, p).array().isNaN().all());
}

TEST_CASE("wrench_map of the wrist sensor reads a wrench as transform_wrench does",
          "[isolation][wrench_estimate]") {
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State s(ft::lwa3_arm());
  std::mt19937 rng(12);
  REQUIRE(s.update(ft::random_joint_positions<ft::Lwa3>(rng)));
  const fs::Vector3 p(0.03, -0.01, 0.12);
  const fs::Wrench w = random_wrench(rng, 20.0, 2.0);
  // The wrench at p (base axes) seen in the sensor frame: re-express it in a frame at p with
  // base axes, then move it to the sensor.
  fs::Isometry3 T_base_p = fs::Isometry3::Identity();
  T_base_p.translation() = s.T_base_body(ft::Lwa3::tool) * p;
  const fs::Isometry3 T_sensor_p = wrist.T_base_sensor(s).inverse(Eigen::Isometry) * T_base_p;
  const fs::Vector6 ref = fs::transform_wrench(T_sensor_p, w).to_vector_fn();
  const auto M = wrist.wrench_map(s, ft::Lwa3::tool, p);
  CHECK((M * w.to_vector_fn() - ref).norm() <= 1e-12 * ref.norm());
  CHECK((M.leftCols<3>() - wrist.contact_map(s, ft::Lwa3::tool, p)).norm() <= 1e-12);
  CHECK(wrist.wrench_map(s, ft::Lwa3::dof, p).isZero());  // upstream of the sensor
}

TEST_CASE(
    "estimate_wrench recovers a wrench at a tool point exactly from the K1207i's joint "
    "torques",
    "[isolation][wrench_estimate]") {
  check_exact_recovery(ft::K1207i{}, 21);
}

TEST_CASE(
    "estimate_wrench recovers a wrench at a tool point exactly from the Panda's joint "
    "torques",
    "[isolation][wrench_estimate]") {
  check_exact_recovery(Panda{}, 22);
}

TEST_CASE("estimate_wrench recovers a wrench at a tool point exactly from a wrist sensor",
          "[isolation][wrench_estimate]") {
  const auto wrist = ft::lwa3_wrist(0.0);
  ft::Lwa3State s(ft::lwa3_arm());
  std::mt19937 rng(23);
  const fs::Vector3 p(0.0, 0.02, 0.15);
  for (int k = 0; k < 20; ++k) {
    REQUIRE(s.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    const fs::Wrench w = random_wrench(rng, 10.0, 1.0);  // within the ATI Gamma's range
    fs::Isometry3 T_base_p = fs::Isometry3::Identity();
    T_base_p.translation() = s.T_base_body(ft::Lwa3::tool) * p;
    ft::Lwa3Wrist::Sample smp;
    smp.value = wrist.internal(s, fs::Payload{}) +
                fs::transform_wrench(wrist.T_base_sensor(s).inverse(Eigen::Isometry) * T_base_p, w)
                    .to_vector_fn();
    const auto r = fs::isolate(wrist, s, smp, fs::Payload{}, fs::Vector6::Zero());
    REQUIRE(r.ok());
    fs::Vector6 sd;
    sd << 0.2, 0.2, 0.2, 0.01, 0.01, 0.01;
    const auto e = fs::estimate_wrench(wrist, s, r, ft::Lwa3::tool, p, sd);
    REQUIRE(e.trusted());
    CHECK(e.rank == 6);
    CHECK((e.wrench.to_vector_fn() - w.to_vector_fn()).norm() <= 1e-9 * w.to_vector_fn().norm());
  }
}

TEST_CASE("estimate_wrench's covariance is honest under noise on the Panda (Monte Carlo coverage)",
          "[isolation][wrench_estimate]") {
  const PandaJoints sensors;
  PandaState s;
  std::mt19937 rng(31);
  const fs::Vector3 p(0.0, 0.0, 0.1);
  Panda::JointVector q;
  q << 0.3, -0.4, 0.2, -2.0, 0.1, 1.7, 0.6;
  REQUIRE(s.update(q));
  REQUIRE(jacobian_sv_ratio(s, Panda::tool, p) > 0.05);
  Panda::JointVector sd;
  sd << 0.3, 0.3, 0.2, 0.2, 0.1, 0.1, 0.05;  // the budget, N m
  const fs::Wrench w{fs::Vector3(5.0, -10.0, 15.0), fs::Vector3(0.5, 1.0, -0.5)};
  const auto clean = joint_sample(sensors, s, Panda::tool, p, w);
  constexpr int trials = 4000;
  int inside95 = 0;
  int inside_3sd = 0;
  fs::Vector6 mean_err = fs::Vector6::Zero();
  double max_sd = 0.0;
  for (int t = 0; t < trials; ++t) {
    auto smp = clean;
    for (int i = 0; i < Panda::dof; ++i) {
      smp.value(i) += std::normal_distribution<double>(0.0, sd(i))(rng);
    }
    const auto r = fs::isolate(sensors, s, smp, fs::Payload{}, Panda::JointVector::Zero());
    const auto e = fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd);
    REQUIRE(e.trusted());
    const fs::Vector6 err = e.wrench.to_vector_fn() - w.to_vector_fn();
    mean_err += err / trials;
    const double d2 = err.dot(e.covariance.ldlt().solve(err));
    inside95 += d2 <= 12.5916 ? 1 : 0;  // chi-square, 6 dof, 95 %
    bool all3 = true;
    for (int i = 0; i < 6; ++i) {
      const double sdi = std::sqrt(e.covariance(i, i));
      max_sd = std::max(max_sd, sdi);
      all3 = all3 && std::abs(err(i)) <= 3.0 * sdi;
    }
    inside_3sd += all3 ? 1 : 0;
  }
  const double cover = static_cast<double>(inside95) / trials;
  CHECK(cover >= 0.935);
  CHECK(cover <= 0.965);
  // Stated bound: every component within 3 standard deviations in >= 98 % of the cycles
  // (Gaussian: 0.9973^6 = 0.984).
  CHECK(static_cast<double>(inside_3sd) / trials >= 0.975);
  CHECK(max_sd > 0.0);
  // Unbiased: the mean error is well inside its own standard error times 4.
  const auto e0 = fs::estimate_wrench(
      sensors, s, fs::isolate(sensors, s, clean, fs::Payload{}, Panda::JointVector::Zero()),
      Panda::tool, p, sd);
  for (int i = 0; i < 6; ++i) {
    CHECK(std::abs(mean_err(i)) <= 4.0 * std::sqrt(e0.covariance(i, i) / trials));
  }
}

TEST_CASE("estimate_wrench gives the force alone where the moment is unobservable",
          "[isolation][wrench_estimate]") {
  // A contact on link 3 of the K1207i: three joint torques see it, so rank 3 at most.
  const auto sensors = ft::k1207i_joints();
  ft::K1207iState s;
  ft::K1207i::JointVector q;
  q << 0.4, 0.7, -0.3, 1.0, 0.2, -0.5, 0.3;
  REQUIRE(s.update(q));
  const fs::Vector3 p(0.05, 0.03, 0.02);
  const fs::Wrench w{fs::Vector3(12.0, -7.0, 4.0), fs::Vector3::Zero()};
  const auto r = fs::isolate(sensors, s, joint_sample(sensors, s, 3, p, w), fs::Payload{},
                             ft::K1207i::JointVector::Zero());
  const ft::K1207i::JointVector sd = ft::K1207i::JointVector::Constant(0.1);
  const auto e = fs::estimate_wrench(sensors, s, r, 3, p, sd);
  REQUIRE(e.ok());
  CHECK(e.estimated == fs::WrenchPart::force);
  CHECK(e.rank == 3);
  CHECK(e.trusted());
  CHECK((e.wrench.force - w.force).norm() <= 1e-9 * w.force.norm());
  CHECK(e.wrench.torque.isZero());
  CHECK(e.covariance.bottomRows<3>().isZero());
  // Asking for the full wrench there is flagged and damped, never NaN.
  fs::WrenchEstimateOptions full;
  full.part = fs::WrenchPart::wrench;
  const auto ew = fs::estimate_wrench(sensors, s, r, 3, p, sd, full);
  REQUIRE(ew.ok());
  CHECK(ew.near_singular);
  CHECK_FALSE(ew.trusted());
  CHECK(ew.rank == 3);
  CHECK(std::isinf(ew.condition));
  CHECK(ew.wrench.all_finite());
  CHECK(ew.covariance.allFinite());
  // A body no joint sees (the base): rank 0, flagged, a zero estimate.
  const auto e0 = fs::estimate_wrench(sensors, s, r, 0, p, sd);
  REQUIRE(e0.ok());
  CHECK(e0.near_singular);
  CHECK(e0.rank == 0);
  CHECK(e0.wrench.force.isZero());
}

TEST_CASE("estimate_wrench flags a wrist-singular Panda configuration and stays finite",
          "[isolation][wrench_estimate]") {
  const PandaJoints sensors;
  PandaState s;
  Panda::JointVector q;
  // Arm stretched (q2 = q4 = q6 = 0): axes 1, 3, 5 and 7 collinear, a kinematic singularity of
  // the chain (q4 = 0 is 0.07 rad beyond the Panda's joint-4 limit; inside the limits the 7-dof
  // arm only comes near it).
  q << 0.2, 0.0, 0.3, 0.0, -0.4, 0.0, 0.5;
  REQUIRE(s.update(q));
  const fs::Vector3 p(0.0, 0.0, 0.0);
  REQUIRE(jacobian_sv_ratio(s, Panda::tool, p) < 1e-9);
  const fs::Wrench w{fs::Vector3(3.0, -4.0, 2.0), fs::Vector3(0.2, -0.1, 0.3)};
  const auto r = fs::isolate(sensors, s, joint_sample(sensors, s, Panda::tool, p, w), fs::Payload{},
                             Panda::JointVector::Zero());
  const Panda::JointVector sd = Panda::JointVector::Constant(0.1);
  fs::WrenchEstimateOptions full;
  full.part = fs::WrenchPart::wrench;
  const auto e = fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd, full);
  REQUIRE(e.ok());
  CHECK(e.near_singular);
  CHECK_FALSE(e.trusted());
  CHECK(e.rank < 6);
  CHECK(e.wrench.all_finite());
  CHECK(e.covariance.allFinite());
  CHECK_FALSE(std::isnan(e.condition));
  // The damped estimate still explains the reading.
  const fs::Vector6 v = e.wrench.to_vector_fn();
  CHECK((sensors.wrench_map(s, Panda::tool, p) * v - r.value).norm() <= 1e-3 * r.value.norm());
  // Automatic mode: the force alone, with a flag if that is singular too.
  const auto ea = fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd);
  REQUIRE(ea.ok());
  CHECK(ea.wrench.all_finite());
  CHECK((ea.estimated == fs::WrenchPart::force || ea.near_singular));
}

TEST_CASE("estimate_wrench fails with NaN outputs on invalid input",
          "[isolation][wrench_estimate]") {
  const PandaJoints sensors;
  PandaState s;
  Panda::JointVector q;
  q << 0.3, -0.4, 0.2, -2.0, 0.1, 1.7, 0.6;
  REQUIRE(s.update(q));
  const fs::Vector3 p(0.0, 0.0, 0.1);
  const Panda::JointVector sd = Panda::JointVector::Constant(0.1);
  fs::Isolated<Panda::JointVector> r;
  r.value = Panda::JointVector::Constant(0.5);
  const auto all_nan = [](const fs::WrenchEstimate& e) {
    return !e.ok() && !e.trusted() && e.wrench.force.array().isNaN().all() &&
           e.wrench.torque.array().isNaN().all() && e.covariance.array().isNaN().all() &&
           std::isnan(e.condition) && e.rank == 0;
  };
  REQUIRE(fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd).ok());

  fs::Isolated<Panda::JointVector> faulted;  // e.g. a saturated sample
  faulted.health.set(fs::HealthFlag::saturated, 2);
  auto e = fs::estimate_wrench(sensors, s, faulted, Panda::tool, p, sd);
  CHECK(all_nan(e));
  CHECK(e.health.has(fs::HealthFlag::saturated));

  PandaState bad;
  (void)bad.update(Panda::JointVector::Constant(kNaN));
  e = fs::estimate_wrench(sensors, bad, r, Panda::tool, p, sd);
  CHECK(all_nan(e));
  CHECK(e.health.has(fs::HealthFlag::invalid_state));

  for (const int body : {-1, Panda::tool + 1}) {
    e = fs::estimate_wrench(sensors, s, r, body, p, sd);
    CHECK(all_nan(e));
    CHECK(e.health.has(fs::HealthFlag::invalid_input));
  }
  e = fs::estimate_wrench(sensors, s, r, Panda::tool, fs::Vector3(0, kNaN, 0), sd);
  CHECK(all_nan(e));

  for (const double bad_sd : {0.0, -0.1, kNaN, std::numeric_limits<double>::infinity(), 1e-200}) {
    Panda::JointVector sdb = sd;
    sdb(3) = bad_sd;
    e = fs::estimate_wrench(sensors, s, r, Panda::tool, p, sdb);
    CHECK(all_nan(e));
    CHECK(e.health.has(fs::HealthFlag::invalid_input));
  }
  fs::WrenchEstimateOptions o;
  o.damping = 0.0;
  CHECK(all_nan(fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd, o)));
  o = {};
  o.max_condition = kNaN;
  CHECK(all_nan(fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd, o)));
  o = {};
  o.rank_tolerance = 1.0;
  CHECK(all_nan(fs::estimate_wrench(sensors, s, r, Panda::tool, p, sd, o)));

  // The general form: a non-finite residual or map.
  const auto M = sensors.wrench_map(s, Panda::tool, p);
  Panda::JointVector rv = r.value;
  rv(0) = kNaN;
  e = fs::estimate_wrench<Panda::dof>(M, rv, sd);
  CHECK(all_nan(e));
  CHECK(e.health.has(fs::HealthFlag::not_finite));
  auto Mb = M;
  Mb(4, 4) = std::numeric_limits<double>::infinity();
  CHECK(all_nan(fs::estimate_wrench<Panda::dof>(Mb, r.value, sd)));
  // Extreme but finite entries overflow the normal matrix: a fault, not NaN passed as ok.
  CHECK_FALSE(fs::estimate_wrench<Panda::dof>(M * 1e200, r.value, sd).ok());
}
