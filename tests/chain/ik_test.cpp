// Differential IK (chain/ik.hpp): tracking of random reachable Cartesian paths on the LWA3, the
// RRC K1207i and the Panda (position and pose), joint limits, the singular flag and bounded step,
// the null-space projector, uniform velocity scaling, option checks and the fail-safe paths.
#include <cmath>
#include <limits>
#include <random>

#include <forcesense/chain/ik.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

using Lwa3 = fs::Chain<fs::robots::SchunkLwa3>;
using Rrc = fs::Chain<fs::robots::RrcK1207i>;
using Panda = fs::Chain<fs::robots::FrankaPanda>;

template <class ChainT>
typename ChainT::JointVector inner_random_q(std::mt19937& rng) {
  // Random joints 10 % inside each range, so a path nearby stays reachable.
  typename ChainT::JointVector q;
  for (int i = 0; i < ChainT::dof; ++i) {
    const auto& l = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
    const double m = 0.1 * (l.upper - l.lower);
    q(i) = std::uniform_real_distribution<double>(l.lower + m, l.upper - m)(rng);
  }
  return q;
}

template <class ChainT>
bool within_limits(const typename ChainT::JointVector& q) {
  for (int i = 0; i < ChainT::dof; ++i) {
    const auto& l = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
    if (!(q(i) >= l.lower && q(i) <= l.upper)) {
      return false;
    }
  }
  return true;
}

fs::IkOptions tracking_options() {
  fs::IkOptions o;
  o.cycle_period = 0.01;  // 10 ms steps: fewer iterations per waypoint
  o.unpublished_step_limit = 0.02;
  o.damping_max = 0.02;
  o.manipulability_threshold = 1e-4;
  o.limit_margin = 0.0;
  return o;
}

// Tracks a path of 20 waypoints that the arm reaches (forward kinematics of a smooth random
// joint path), iterating the step at each waypoint, and returns the worst final errors.
template <class ChainT>
void track_random_paths(fs::IkMode mode, double& worst_position, double& worst_rotation) {
  std::mt19937 rng(20261215);
  auto ik = fs::DifferentialIk<ChainT>::make(tracking_options());
  REQUIRE(ik.has_value());
  worst_position = 0.0;
  worst_rotation = 0.0;
  for (int path = 0; path < 5; ++path) {
    const auto q_start = inner_random_q<ChainT>(rng);
    const auto q_end = inner_random_q<ChainT>(rng);
    typename ChainT::JointVector q = q_start;
    fs::ChainState<ChainT> state;
    fs::ChainState<ChainT> ref;
    for (int k = 1; k <= 20; ++k) {
      // A nearby path: 20 % of the way from q_start toward q_end.
      const double t = 0.2 * static_cast<double>(k) / 20.0;
      REQUIRE(ref.update(q_start + t * (q_end - q_start)));
      const fs::Isometry3 target = ref.T_base_body(ChainT::tool);
      fs::Vector6 e = fs::Vector6::Constant(1.0);
      for (int it = 0; it < 400; ++it) {
        REQUIRE(state.update(q));
        e = ik->pose_error(state, target);
        const bool done = mode == fs::IkMode::position ? e.template head<3>().norm() < 1e-9
                                                       : e.template head<3>().norm() < 1e-9 &&
                                                             e.template tail<3>().norm() < 1e-9;
        if (done) {
          break;
        }
        const auto r = ik->solve(state, e, mode);
        REQUIRE(r.ok());
        q += r.dq;
        REQUIRE(within_limits<ChainT>(q));
      }
      REQUIRE(state.update(q));
      e = ik->pose_error(state, target);
      worst_position = std::max(worst_position, e.template head<3>().norm());
      if (mode == fs::IkMode::pose) {
        worst_rotation = std::max(worst_rotation, e.template tail<3>().norm());
      }
    }
  }
}

}  // namespace

TEST_CASE("IK tracks random reachable Cartesian paths within 1e-6 m on the three arms",
          "[chain][ik]") {
  double p = 1.0;
  double w = 1.0;
  SECTION("Schunk LWA3, position and pose") {
    track_random_paths<Lwa3>(fs::IkMode::position, p, w);
    CHECK(p < 1e-6);
    track_random_paths<Lwa3>(fs::IkMode::pose, p, w);
    CHECK(p < 1e-6);
    CHECK(w < 1e-6);
  }
  SECTION("RRC K1207i, position and pose") {
    track_random_paths<Rrc>(fs::IkMode::position, p, w);
    CHECK(p < 1e-6);
    track_random_paths<Rrc>(fs::IkMode::pose, p, w);
    CHECK(p < 1e-6);
    CHECK(w < 1e-6);
  }
  SECTION("Franka Panda, position and pose") {
    track_random_paths<Panda>(fs::IkMode::position, p, w);
    CHECK(p < 1e-6);
    track_random_paths<Panda>(fs::IkMode::pose, p, w);
    CHECK(p < 1e-6);
    CHECK(w < 1e-6);
  }
}

TEST_CASE("IK never leaves the joint limits when driven toward unreachable targets",
          "[chain][ik]") {
  std::mt19937 rng(7);
  fs::IkOptions o;
  o.cycle_period = 0.02;
  o.limit_margin = 0.05;
  auto ik = fs::DifferentialIk<Panda>::make(o);
  REQUIRE(ik.has_value());
  fs::ChainState<Panda> state;
  int clamped_steps = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Panda::JointVector q = ft::random_joint_positions<Panda>(rng);
    // A target 3 m away in a random direction: the arm stretches and runs into its limits.
    REQUIRE(state.update(q));
    fs::Isometry3 target = state.T_base_body(Panda::tool);
    target.translation() += 3.0 * ft::random_unit_vector(rng);
    target.linear() =
        Eigen::AngleAxisd(2.5, ft::random_unit_vector(rng)).toRotationMatrix() * target.linear();
    for (int it = 0; it < 300; ++it) {
      REQUIRE(state.update(q));
      const auto r = ik->toward(state, target, fs::IkMode::pose);
      REQUIRE(r.ok());
      clamped_steps += r.clamped != 0U ? 1 : 0;
      q += r.dq;
      REQUIRE(within_limits<Panda>(q));
    }
  }
  CHECK(clamped_steps > 0);  // the limits were actually reached
}

TEST_CASE("at a singularity the step is bounded and the flag names the singular direction",
          "[chain][ik]") {
  // LWA3 stretched out (all joints zero): the arm points along its base z axis; the tool cannot
  // move along that axis, which is the direction of the smallest singular value.
  fs::IkOptions o;
  o.cycle_period = 100.0;  // no velocity scaling: the bound must come from the damping
  o.limit_margin = 0.0;
  auto ik = fs::DifferentialIk<Lwa3>::make(o);
  REQUIRE(ik.has_value());
  fs::ChainState<Lwa3> state;
  REQUIRE(state.update(Lwa3::JointVector::Zero()));
  const fs::Vector3 along = state.T_base_body(Lwa3::tool).translation().normalized();
  fs::Vector6 dx = fs::Vector6::Zero();
  dx.head<3>() = 0.01 * along;
  const auto r = ik->solve(state, dx, fs::IkMode::position);
  REQUIRE(r.ok());
  CHECK(r.singular);
  CHECK(r.sigma_min < 1e-9);
  CHECK(r.damping > 0.9 * o.damping_max);
  CHECK_THAT(std::abs(r.singular_direction.head<3>().dot(along)), WithinAbs(1.0, 1e-9));
  // Damped: |dq_task| <= |dx| / (2 lambda) along every direction.
  CHECK(r.dq.norm() <= dx.norm() / (2.0 * r.damping) + 1e-12);
  CHECK(r.dq.allFinite());
  // Away from the singularity the flag is clear.
  Lwa3::JointVector q = Lwa3::JointVector::Zero();
  q(1) = 0.6;
  q(3) = 1.0;
  q(5) = 0.7;
  REQUIRE(state.update(q));
  const auto r2 = ik->solve(state, dx, fs::IkMode::position);
  REQUIRE(r2.ok());
  CHECK_FALSE(r2.singular);
  CHECK(r2.singular_direction.isZero(0.0));
}

TEST_CASE("the null-space term leaves the primary task unchanged", "[chain][ik]") {
  std::mt19937 rng(11);
  fs::IkOptions o;
  o.cycle_period = 100.0;
  // Heavy damping: a projector built from the damped inverse would leak ~lambda^2 / sigma^2 of
  // the null-space wish into the task (far above 1e-12); the rank-truncated one leaks nothing.
  o.damping_min = 0.01;
  o.centring_gain = 0.5;
  o.limit_margin = 0.5;
  o.limit_gain = 0.5;
  auto ik = fs::DifferentialIk<Lwa3>::make(o);
  REQUIRE(ik.has_value());
  fs::ChainState<Lwa3> state;
  int tested = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const auto q = inner_random_q<Lwa3>(rng);
    REQUIRE(state.update(q));
    Lwa3::Jacobian J;
    REQUIRE(fs::jacobian(state, Lwa3::tool, fs::Vector3::Zero(), J));
    for (const auto mode : {fs::IkMode::position, fs::IkMode::pose}) {
      const auto r = ik->solve(state, fs::Vector6::Zero(), mode);
      REQUIRE(r.ok());
      if (r.clamped != 0U || r.rank < (mode == fs::IkMode::pose ? 6 : 3)) {
        continue;
      }
      REQUIRE(r.dq_null.norm() > 1e-3);  // the term does something
      const int rows = mode == fs::IkMode::pose ? 6 : 3;
      CHECK((J.topRows(rows) * r.dq_null).norm() < 1e-12);
      ++tested;
    }
  }
  CHECK(tested > 50);
}

namespace {

// The LWA3 with shoulder, elbow and wrist bent, away from singularities and limits.
fs::ChainState<Lwa3> bent_lwa3() {
  Lwa3::JointVector q = Lwa3::JointVector::Zero();
  q(1) = 0.6;
  q(3) = 1.0;
  q(5) = 0.7;
  fs::ChainState<Lwa3> state;
  (void)state.update(q);
  return state;
}

}  // namespace

TEST_CASE("velocity limits scale the whole step and keep its Cartesian direction", "[chain][ik]") {
  fs::IkOptions fast;
  fast.cycle_period = 100.0;
  fast.limit_margin = 0.0;
  fs::IkOptions slow = fast;
  slow.cycle_period = 1e-3;  // the LWA3's 114.6 deg/s: 2 mrad per joint per step
  auto ik_fast = fs::DifferentialIk<Lwa3>::make(fast);
  auto ik_slow = fs::DifferentialIk<Lwa3>::make(slow);
  REQUIRE(ik_fast.has_value());
  REQUIRE(ik_slow.has_value());
  const fs::ChainState<Lwa3> state = bent_lwa3();
  REQUIRE(state.valid());
  fs::Vector6 dx;
  dx << 0.03, -0.02, 0.05, 0.1, 0.0, -0.2;
  const auto a = ik_fast->solve(state, dx, fs::IkMode::pose);
  const auto b = ik_slow->solve(state, dx, fs::IkMode::pose);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a.velocity_scale == 1.0);
  REQUIRE(b.velocity_scale < 0.2);
  const double limit = fs::robots::SchunkLwa3::limits[0].velocity * slow.cycle_period;
  CHECK(b.dq.cwiseAbs().maxCoeff() <= limit * (1.0 + 1e-12));
  CHECK((b.dq - b.velocity_scale * a.dq).norm() < 1e-12);
  Lwa3::Jacobian J;
  REQUIRE(fs::jacobian(state, Lwa3::tool, fs::Vector3::Zero(), J));
  const fs::Vector6 va = J * a.dq;
  const fs::Vector6 vb = J * b.dq;
  CHECK_THAT(va.normalized().dot(vb.normalized()), WithinAbs(1.0, 1e-12));
}

TEST_CASE("velocity limits cut the null-space step first and never slow the task down",
          "[chain][ik]") {
  // The LWA3's 114.6 deg/s at 1 ms: 2 mrad per joint per step. The centring wish (0.5 of each
  // joint's distance to mid-range, up to 0.5 rad) is far above it; the task steps are not.
  fs::IkOptions plain;
  plain.cycle_period = 1e-3;
  plain.limit_margin = 0.0;
  fs::IkOptions centred = plain;
  centred.centring_gain = 0.5;
  auto ik_plain = fs::DifferentialIk<Lwa3>::make(plain);
  auto ik_centred = fs::DifferentialIk<Lwa3>::make(centred);
  REQUIRE(ik_plain.has_value());
  REQUIRE(ik_centred.has_value());
  const fs::ChainState<Lwa3> state = bent_lwa3();
  REQUIRE(state.valid());
  Lwa3::Jacobian J;
  REQUIRE(fs::jacobian(state, Lwa3::tool, fs::Vector3::Zero(), J));
  const double limit = fs::robots::SchunkLwa3::limits[0].velocity * plain.cycle_period;
  fs::Vector6 dx;
  dx << 0.03, -0.02, 0.05, 0.1, 0.0, -0.2;
  for (const double size : {1e-4, 1e-3, 1.0}) {
    INFO("task step scaled by " << size);
    // Position mode: the 4-D null space takes a large part of the centring wish.
    const auto a = ik_plain->solve(state, size * dx, fs::IkMode::position);
    const auto b = ik_centred->solve(state, size * dx, fs::IkMode::position);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    REQUIRE(b.clamped == 0U);
    CHECK(b.dq.cwiseAbs().maxCoeff() <= limit * (1.0 + 1e-12));
    // The task part is the plain step, whole or scaled alike; the null-space part adds no
    // Cartesian motion.
    CHECK(b.velocity_scale == a.velocity_scale);
    CHECK((J.topRows<3>() * (b.dq - a.dq)).norm() < 1e-12);
    CHECK((b.dq - b.dq_null - a.dq).norm() < 1e-15);
    if (a.velocity_scale < 1.0) {
      // The task alone needs every bit of the limit: nothing is left for the null space.
      CHECK(b.null_scale == 0.0);
      CHECK(b.dq_null.isZero(0.0));
    } else {
      // The null-space step is cut to the largest fraction the limits allow: one joint is at
      // its limit.
      REQUIRE(b.null_scale > 0.0);
      REQUIRE(b.null_scale < 1.0);
      CHECK_THAT(b.dq.cwiseAbs().maxCoeff(), WithinRel(limit, 1e-12));
    }
  }
}

TEST_CASE("IK refuses bad options and gives a zero step on bad input", "[chain][ik]") {
  fs::IkOptions o;
  o.damping_min = 0.0;
  auto bad = fs::DifferentialIk<Lwa3>::make(o);
  REQUIRE_FALSE(bad.has_value());
  CHECK(bad.error().message.find("damping_min") != std::string::npos);
  o = {};
  o.velocity_scale = 1.5;
  CHECK_FALSE(fs::DifferentialIk<Lwa3>::make(o).has_value());
  o = {};
  o.body = 42;
  CHECK_FALSE(fs::DifferentialIk<Lwa3>::make(o).has_value());

  auto ik = fs::DifferentialIk<Lwa3>::make({});
  REQUIRE(ik.has_value());
  fs::ChainState<Lwa3> state;  // never updated: invalid
  const auto r = ik->solve(state, fs::Vector6::Constant(0.01), fs::IkMode::pose);
  CHECK_FALSE(r.ok());
  CHECK(r.health.has(fs::HealthFlag::invalid_state));
  CHECK(r.dq.isZero(0.0));
  REQUIRE(state.update(Lwa3::JointVector::Constant(0.3)));
  fs::Vector6 dx = fs::Vector6::Zero();
  dx(2) = std::numeric_limits<double>::quiet_NaN();
  const auto r2 = ik->solve(state, dx, fs::IkMode::position);
  CHECK_FALSE(r2.ok());
  CHECK(r2.health.has(fs::HealthFlag::invalid_input));
  CHECK(r2.dq.isZero(0.0));
}
