// Schunk LWA3 description: the csv values, the intersecting-axes geometry, and the cabinet-demo
// gravity derived independently from the documented mounting.
#include <cmath>
#include <numbers>
#include <random>

#include <forcesense/chain.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Lwa3 = fs::robots::SchunkLwa3;
using Lwa3Arm = fs::Chain<Lwa3>;

using forcesense::test::deg;

TEST_CASE("the LWA3 description holds the csv values in SI", "[robots][schunk_lwa3]") {
  const double alpha_deg[] = {0, 90, -90, 90, -90, 90, -90};
  const double d_mm[] = {0, 0, -408, 0, -316.5, 0, -192.7};
  const double limit_deg[] = {180, 112.9, 180, 112.9, 180, 112.9, 180};
  const double effort[] = {370, 370, 176, 176, 41.6, 20.1, 9.6};
  for (std::size_t i = 0; i < 7; ++i) {
    INFO("joint " << i + 1);
    CHECK(Lwa3::links[i].a_prev == 0.0);
    CHECK_THAT(Lwa3::links[i].alpha_prev, WithinAbs(alpha_deg[i] * deg, 1e-15));
    CHECK_THAT(Lwa3::links[i].d, WithinAbs(d_mm[i] / 1000.0, 1e-15));
    CHECK_THAT(Lwa3::limits[i].lower, WithinAbs(-limit_deg[i] * deg, 1e-15));
    CHECK_THAT(Lwa3::limits[i].upper, WithinAbs(limit_deg[i] * deg, 1e-15));
    CHECK_THAT(Lwa3::limits[i].velocity, WithinAbs(114.6 * deg, 1e-15));
    CHECK(Lwa3::limits[i].effort == effort[i]);
    CHECK(Lwa3::masses[i].mass == 0.0);  // none published
  }
}

TEST_CASE("LWA3 shoulder, elbow and wrist axes intersect at fixed distances in any pose",
          "[robots][schunk_lwa3]") {
  std::mt19937 rng(Catch::rngSeed());
  fs::ChainState<Lwa3Arm> s;
  for (int trial = 0; trial < 20; ++trial) {
    REQUIRE(s.update(ft::random_q<Lwa3Arm>(rng)));
    CHECK(s.origin_base(1).norm() < 1e-15);
    CHECK(s.origin_base(2).norm() < 1e-15);
    CHECK((s.origin_base(3) - s.origin_base(4)).norm() < 1e-15);
    CHECK((s.origin_base(5) - s.origin_base(6)).norm() < 1e-15);
    CHECK_THAT((s.origin_base(3) - s.origin_base(1)).norm(), WithinAbs(0.408, 1e-14));
    CHECK_THAT((s.origin_base(5) - s.origin_base(3)).norm(), WithinAbs(0.3165, 1e-14));
    CHECK_THAT((s.origin_base(7) - s.origin_base(5)).norm(), WithinAbs(0.1927, 1e-14));
  }
  // q = 0: the arm hangs along -z0.
  REQUIRE(s.update(Lwa3Arm::JointVector::Zero()));
  CHECK(s.T_base_body(Lwa3Arm::flange).translation().isApprox(fs::Vector3(0, 0, -0.9172), 1e-14));
}

TEST_CASE("LWA3 gravity in frame 0 follows from the cabinet-demo mounting",
          "[robots][schunk_lwa3][thesis]") {
  // Independent construction: Global -> mounting flange is RotY(+45 deg) (base z at +45 deg to
  // Global z about Global y); flange -> D-H frame 0 is RotZ(180 deg) (URDF). Written out by hand.
  const double c = std::cos(std::numbers::pi / 4);
  const double s = std::sin(std::numbers::pi / 4);
  Eigen::Matrix3d R_G_M;
  R_G_M << c, 0, s, 0, 1, 0, -s, 0, c;
  const Eigen::Matrix3d R_M_0 = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  const fs::Vector3 g_global(0.0, 0.0, -9.80665);
  const fs::Vector3 g_0 = (R_G_M * R_M_0).transpose() * g_global;
  CHECK((Lwa3Arm::gravity_base() - g_0).norm() < 1e-14);
  CHECK_THAT(Lwa3Arm::gravity_base().norm(), WithinAbs(9.80665, 1e-14));
  // The mount helpers agree with the same construction and put frame 0 250 mm below the flange.
  const fs::Isometry3 T_G_0 = Lwa3::T_global_base_cabinet_demo();
  CHECK(T_G_0.linear().isApprox(R_G_M * R_M_0, 1e-15));
  CHECK((T_G_0.translation() - (fs::Vector3(0.47, 0.0, 0.42) + R_G_M * fs::Vector3(0, 0, -0.25)))
            .norm() < 1e-15);
  Lwa3Arm arm;
  arm.T_world_base = T_G_0;
  CHECK((arm.gravity_world() - g_global).norm() < 1e-14);
}
