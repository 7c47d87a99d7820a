// ChainState: closed-form forward kinematics of a planar arm, CoGs, mount and tool, and the
// documented fail-safe for non-finite joint vectors.
#include <cmath>
#include <limits>
#include <random>

#include <forcesense/chain.hpp>
#include <forcesense/robots.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

using Planar = fs::Chain<ft::Planar2>;

template <class M>
bool all_nan(const Eigen::MatrixBase<M>& m) {
  return m.array().isNaN().all();
}

// The fail-safe of an invalid state: everything downstream reads NaN, never the identity.
template <class ChainT>
void check_fail_safe(const fs::ChainState<ChainT>& s) {
  CHECK_FALSE(s.valid());
  CHECK(all_nan(s.q()));
  for (int b = 0; b < ChainT::body_count; ++b) {
    CHECK(all_nan(s.T_base_body(b).linear()));
    CHECK(all_nan(s.T_base_body(b).translation()));
    CHECK(s.T_base_body(b).matrix().row(3) == Eigen::RowVector4d(0, 0, 0, 1));
    CHECK(all_nan(s.T_world_body(b).linear()));
    CHECK(all_nan(s.T_world_body(b).translation()));
  }
  for (int i = 1; i <= ChainT::dof; ++i) {
    CHECK(all_nan(s.axis_base(i)));
    CHECK(all_nan(s.origin_base(i)));
    CHECK(all_nan(s.cog_base(i)));
  }
}

}  // namespace

TEST_CASE("the planar 2-link arm matches its closed-form forward kinematics",
          "[chain][state][planar]") {
  fs::ChainState<Planar> s;
  const double q1 = GENERATE(-2.5, -0.4, 0.0, 0.9, 2.2);
  const double q2 = GENERATE(-1.7, 0.0, 0.6, 2.9);
  REQUIRE(s.update(Planar::JointVector(q1, q2)));
  const double l1 = ft::Planar2::l1;
  const double l2 = ft::Planar2::l2;
  // elbow = l1 (c1, s1); tip = elbow + l2 (c12, s12); link 2 frame turned by q1 + q2.
  const fs::Vector3 elbow(l1 * std::cos(q1), l1 * std::sin(q1), 0.0);
  const fs::Vector3 tip = elbow + l2 * fs::Vector3(std::cos(q1 + q2), std::sin(q1 + q2), 0.0);
  CHECK(s.origin_base(1).isZero(1e-15));
  CHECK(s.origin_base(2).isApprox(elbow, 1e-14));
  CHECK((s.T_base_body(Planar::flange).translation() - tip).norm() < 1e-14);
  CHECK_THAT(s.T_base_body(2).linear()(0, 0), WithinAbs(std::cos(q1 + q2), 1e-14));
  CHECK_THAT(s.T_base_body(2).linear()(1, 0), WithinAbs(std::sin(q1 + q2), 1e-14));
  CHECK(s.axis_base(1).isApprox(fs::Vector3::UnitZ()));
  CHECK(s.axis_base(2).isApprox(fs::Vector3::UnitZ()));
  const fs::Vector3 c1(ft::Planar2::lc1 * std::cos(q1), ft::Planar2::lc1 * std::sin(q1), 0.0);
  const fs::Vector3 c2 =
      elbow + ft::Planar2::lc2 * fs::Vector3(std::cos(q1 + q2), std::sin(q1 + q2), 0.0);
  CHECK((s.cog_base(1) - c1).norm() < 1e-14);
  CHECK((s.cog_base(2) - c2).norm() < 1e-14);
}

TEST_CASE("the tool and the mount compose with the flange as rigid transforms", "[chain][state]") {
  std::mt19937 rng(Catch::rngSeed());
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  Arm arm;
  arm.T_world_base = ft::random_pose(rng, 1.0);
  arm.T_flange_tool = ft::random_pose(rng, 0.2);
  fs::ChainState<Arm> s(arm);
  const auto q = ft::random_q<Arm>(rng);
  REQUIRE(s.update(q));
  const fs::Isometry3 expected_tool = s.T_base_body(Arm::flange) * arm.T_flange_tool;
  CHECK(s.T_base_body(Arm::tool).isApprox(expected_tool, 1e-14));
  const fs::Isometry3 expected_world = arm.T_world_base * s.T_base_body(Arm::tool);
  CHECK(s.T_world_body(Arm::tool).isApprox(expected_world, 1e-14));
  CHECK(s.T_world_body(Arm::tool).matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)));

  const fs::Isometry3 new_tool = ft::random_pose(rng, 0.2);
  s.set_tool(new_tool);
  CHECK(s.T_base_body(Arm::tool).isApprox(s.T_base_body(Arm::flange) * new_tool, 1e-14));
  const fs::Isometry3 new_mount = ft::random_pose(rng, 1.0);
  s.set_mount(new_mount);
  CHECK(s.T_world_body(3).isApprox(new_mount * s.T_base_body(3), 1e-14));
  CHECK(s.chain().T_world_base.isApprox(new_mount));
}

TEST_CASE("a new state is invalid and reads as NaN until updated", "[chain][state][failsafe]") {
  const fs::ChainState<fs::Chain<fs::robots::RrcK1207i>> s;
  check_fail_safe(s);
}

TEST_CASE("a NaN or Inf joint vector makes update return false and every pose, axis and CoG NaN",
          "[chain][state][failsafe]") {
  using Arm = fs::Chain<fs::robots::SchunkLwa3>;
  fs::ChainState<Arm> s;
  Arm::JointVector q = Arm::JointVector::Constant(0.4);
  REQUIRE(s.update(q));
  REQUIRE(s.valid());
  const int bad_joint = GENERATE(0, 3, 6);
  const double bad =
      GENERATE(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
               -std::numeric_limits<double>::infinity());
  q[bad_joint] = bad;
  CHECK_FALSE(s.update(q));
  check_fail_safe(s);
  // A finite vector afterwards brings the state back, exactly as a fresh state would read it.
  q[bad_joint] = 0.1;
  CHECK(s.update(q));
  CHECK(s.valid());
  CHECK(s.q() == q);
  fs::ChainState<Arm> fresh;
  REQUIRE(fresh.update(q));
  CHECK(s.T_base_body(0).matrix() == Eigen::Matrix4d::Identity());
  for (int b = 0; b < Arm::body_count; ++b) {
    CHECK(s.T_base_body(b).matrix() == fresh.T_base_body(b).matrix());
  }
  for (int i = 1; i <= Arm::dof; ++i) {
    CHECK(s.cog_base(i) == fresh.cog_base(i));
  }
}

TEST_CASE("a state with a fixed base row recovers its poses after a failed update",
          "[chain][state][failsafe]") {
  using Finger = fs::Chain<fs::robots::BarrettBh8Finger<3>>;
  fs::ChainState<Finger> s;
  const Finger::JointVector q(0.4, 0.2);
  Finger::JointVector bad = q;
  bad[1] = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(s.update(bad));
  check_fail_safe(s);
  REQUIRE(s.update(q));
  fs::ChainState<Finger> fresh;
  REQUIRE(fresh.update(q));
  for (int b = 0; b < Finger::body_count; ++b) {
    CHECK(s.T_base_body(b).matrix() == fresh.T_base_body(b).matrix());
    CHECK(s.T_base_body(b).matrix().allFinite());
  }
}

TEST_CASE("prismatic joints move their frame origins along their axes by q",
          "[chain][state][prismatic]") {
  using Mixed = fs::Chain<ft::MixedChain>;
  std::mt19937 rng(Catch::rngSeed());
  fs::ChainState<Mixed> s;
  const auto q = ft::random_q<Mixed>(rng);
  REQUIRE(s.update(q));
  const fs::Vector3 o2 = s.origin_base(2);
  const fs::Vector3 z2 = s.axis_base(2);
  Mixed::JointVector q_moved = q;
  q_moved[1] += 0.05;
  REQUIRE(s.update(q_moved));
  CHECK((s.origin_base(2) - (o2 + 0.05 * z2)).norm() < 1e-14);
  CHECK(s.axis_base(2).isApprox(z2, 1e-14));
}
