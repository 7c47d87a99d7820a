// Geometric Jacobian: closed form for a planar arm, and central finite differences of the
// reference forward kinematics (plain 4x4 products) for the position and orientation of points on
// every body of every robot, in base and world coordinates.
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

// Central differences with step h have truncation error ~h^2/6 |d^3 p/dq^3| (< 1e-12 for
// lengths ~1 m) and rounding error ~1e-16/h ~ 1e-10; 1e-8 leaves a margin of 100.
constexpr double fd_step = 1e-6;
constexpr double fd_tol = 1e-8;

template <class ChainT>
typename ChainT::Jacobian finite_difference_jacobian(const typename ChainT::JointVector& q,
                                                     int body,
                                                     const fs::Vector3& p_body,
                                                     const fs::Isometry3& T_flange_tool) {
  typename ChainT::Jacobian J;
  for (int i = 0; i < ChainT::dof; ++i) {
    auto qp = q;
    auto qm = q;
    qp[i] += fd_step;
    qm[i] -= fd_step;
    const auto Tp = ft::reference_poses<ChainT>(qp, T_flange_tool)[static_cast<std::size_t>(body)];
    const auto Tm = ft::reference_poses<ChainT>(qm, T_flange_tool)[static_cast<std::size_t>(body)];
    J.col(i).template head<3>() = (ft::apply(Tp, p_body) - ft::apply(Tm, p_body)) / (2.0 * fd_step);
    // Angular velocity from R(q+h) R(q-h)^T = exp(2h [w]x).
    J.col(i).template tail<3>() = ft::rotation_rate(Tp, Tm, fd_step);
  }
  return J;
}

template <class ChainT>
void check_jacobian_against_finite_differences(std::mt19937& rng) {
  ChainT chain;
  chain.T_world_base = ft::random_pose(rng, 1.0);
  chain.T_flange_tool = ft::random_pose(rng, 0.2);
  fs::ChainState<ChainT> s(chain);
  for (int trial = 0; trial < 10; ++trial) {
    const auto q = ft::random_q<ChainT>(rng);
    REQUIRE(s.update(q));
    for (int body = 0; body < ChainT::body_count; ++body) {
      for (int point = 0; point < 3; ++point) {
        const fs::Vector3 p_body = point == 0 ? fs::Vector3::Zero() : ft::random_vec3(rng, 0.3);
        typename ChainT::Jacobian J;
        REQUIRE(fs::jacobian(s, body, p_body, J));
        const auto J_fd = finite_difference_jacobian<ChainT>(q, body, p_body, chain.T_flange_tool);
        INFO(ChainT::RobotType::name << " body " << body << "\nJ\n" << J << "\nJ_fd\n" << J_fd);
        CHECK((J - J_fd).cwiseAbs().maxCoeff() < fd_tol);
        // Columns of joints beyond the body are exactly zero.
        for (int i = body; i < ChainT::dof; ++i) {
          CHECK(J.col(i).isZero(0.0));
        }
        // World coordinates: both blocks rotated by the mount.
        typename ChainT::Jacobian J_world;
        REQUIRE(fs::jacobian(s, body, p_body, J_world, fs::Frame::world));
        const Eigen::Matrix3d R = chain.T_world_base.linear();
        CHECK(
            (J_world.template topRows<3>() - R * J_fd.template topRows<3>()).cwiseAbs().maxCoeff() <
            fd_tol);
        CHECK((J_world.template bottomRows<3>() - R * J_fd.template bottomRows<3>())
                  .cwiseAbs()
                  .maxCoeff() < fd_tol);
      }
    }
  }
}

}  // namespace

TEST_CASE("the planar 2-link Jacobian matches its closed form", "[chain][kinematics][planar]") {
  using Planar = fs::Chain<ft::Planar2>;
  fs::ChainState<Planar> s;
  const double q1 = GENERATE(-2.0, 0.0, 0.7);
  const double q2 = GENERATE(-1.1, 0.0, 1.9);
  REQUIRE(s.update(Planar::JointVector(q1, q2)));
  const double l1 = ft::Planar2::l1;
  const double l2 = ft::Planar2::l2;
  const double s1 = std::sin(q1);
  const double c1 = std::cos(q1);
  const double s12 = std::sin(q1 + q2);
  const double c12 = std::cos(q1 + q2);
  Planar::Jacobian J_ref = Planar::Jacobian::Zero();
  // Tip (flange origin): the textbook 2R Jacobian (Craig example 5.3 in base coordinates).
  J_ref(0, 0) = -l1 * s1 - l2 * s12;
  J_ref(0, 1) = -l2 * s12;
  J_ref(1, 0) = l1 * c1 + l2 * c12;
  J_ref(1, 1) = l2 * c12;
  J_ref(5, 0) = 1.0;
  J_ref(5, 1) = 1.0;
  Planar::Jacobian J;
  REQUIRE(fs::jacobian(s, Planar::flange, fs::Vector3::Zero(), J));
  CHECK((J - J_ref).cwiseAbs().maxCoeff() < 1e-14);
  // A point 0.1 m along link 1's x axis: only joint 1 moves it.
  REQUIRE(fs::jacobian(s, 1, fs::Vector3(0.1, 0.0, 0.0), J));
  Planar::Jacobian J1 = Planar::Jacobian::Zero();
  J1(0, 0) = -0.1 * s1;
  J1(1, 0) = 0.1 * c1;
  J1(5, 0) = 1.0;
  CHECK((J - J1).cwiseAbs().maxCoeff() < 1e-14);
}

TEST_CASE("the Jacobian equals central finite differences of forward kinematics on every robot",
          "[chain][kinematics][property]") {
  std::mt19937 rng(Catch::rngSeed());
  check_jacobian_against_finite_differences<fs::Chain<fs::robots::RrcK1207i>>(rng);
  check_jacobian_against_finite_differences<fs::Chain<fs::robots::SchunkLwa3>>(rng);
  check_jacobian_against_finite_differences<fs::Chain<fs::robots::FrankaPanda>>(rng);
  check_jacobian_against_finite_differences<fs::Chain<fs::robots::BarrettBh8Finger<1>>>(rng);
  check_jacobian_against_finite_differences<fs::Chain<fs::robots::BarrettBh8Finger<2>>>(rng);
  check_jacobian_against_finite_differences<fs::Chain<fs::robots::BarrettBh8Finger<3>>>(rng);
  check_jacobian_against_finite_differences<fs::Chain<ft::MixedChain>>(rng);
}

TEST_CASE("point_position maps body points to base and world coordinates", "[chain][kinematics]") {
  std::mt19937 rng(Catch::rngSeed());
  using Arm = fs::Chain<fs::robots::RrcK1207i>;
  Arm arm;
  arm.T_world_base = ft::random_pose(rng, 1.0);
  fs::ChainState<Arm> s(arm);
  const auto q = ft::random_q<Arm>(rng);
  REQUIRE(s.update(q));
  const auto ref = ft::reference_poses<Arm>(q);
  const fs::Vector3 p = ft::random_vec3(rng, 0.2);
  for (int b = 0; b < Arm::body_count; ++b) {
    const fs::Vector3 expected = ft::apply(ref[static_cast<std::size_t>(b)], p);
    CHECK((fs::point_position(s, b, p) - expected).norm() < 1e-12);
    CHECK((fs::point_position(s, b, p, fs::Frame::world) - arm.T_world_base * expected).norm() <
          1e-12);
    CHECK(fs::forward_kinematics(s, b).isApprox(s.T_base_body(b)));
  }
}

TEST_CASE("an invalid state or a non-finite point gives NaN poses, points and Jacobians and false",
          "[chain][kinematics][failsafe]") {
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  const auto all_nan = [](const auto& m) { return m.array().isNaN().all(); };
  Arm arm;
  arm.T_world_base.translation() = fs::Vector3(0.1, 0.2, 0.3);
  fs::ChainState<Arm> s(arm);
  Arm::Jacobian J = Arm::Jacobian::Ones();
  SECTION("a new state") {
    CHECK_FALSE(fs::jacobian(s, Arm::flange, fs::Vector3::Zero(), J));
    CHECK(all_nan(J));
    J.setOnes();
    CHECK_FALSE(fs::jacobian(s, 2, fs::Vector3::Zero(), J, fs::Frame::world));
    CHECK(all_nan(J));  // columns beyond the body too: nothing reads as "no motion"
    CHECK(all_nan(fs::point_position(s, Arm::flange, fs::Vector3::Zero())));
    CHECK(all_nan(fs::point_position(s, Arm::flange, fs::Vector3::Zero(), fs::Frame::world)));
    CHECK(all_nan(fs::forward_kinematics(s, Arm::tool).translation()));
    CHECK(all_nan(fs::forward_kinematics(s, Arm::base).linear()));
  }
  SECTION("a non-finite point on a valid state") {
    REQUIRE(s.update(Arm::JointVector::Constant(0.2)));
    const double bad =
        GENERATE(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity());
    const fs::Vector3 bad_point(0.0, bad, 0.0);
    CHECK_FALSE(fs::jacobian(s, Arm::flange, bad_point, J, fs::Frame::world));
    CHECK(all_nan(J));
    J.setOnes();
    CHECK_FALSE(fs::jacobian(s, Arm::flange, bad_point, J));
    CHECK(all_nan(J));
    CHECK(all_nan(fs::point_position(s, Arm::flange, bad_point)));
    CHECK(all_nan(fs::point_position(s, Arm::flange, bad_point, fs::Frame::world)));
  }
  SECTION("a failed update after a good one") {
    REQUIRE(s.update(Arm::JointVector::Constant(0.2)));
    Arm::JointVector q = Arm::JointVector::Zero();
    q[2] = std::numeric_limits<double>::quiet_NaN();
    CHECK_FALSE(s.update(q));
    CHECK_FALSE(fs::jacobian(s, Arm::tool, fs::Vector3(0.1, 0.0, 0.0), J));
    CHECK(all_nan(J));
    CHECK(all_nan(fs::point_position(s, 3, fs::Vector3(0.1, 0.0, 0.0))));
    CHECK(all_nan(fs::forward_kinematics(s, Arm::flange).translation()));
  }
}
