// Franka Panda description: the csv values, the well-known zero pose, and physical consistency of
// the identified inertias.
#include <array>
#include <numbers>

#include <Eigen/Eigenvalues>

#include <forcesense/chain.hpp>
#include <forcesense/robots/franka_panda.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Panda = fs::robots::FrankaPanda;
using Arm = fs::Chain<Panda>;

using forcesense::test::deg;

TEST_CASE("the Panda description holds the csv values in SI", "[robots][franka_panda]") {
  const double a_mm[] = {0, 0, 0, 82.5, -82.5, 0, 88};
  const double alpha_deg[] = {0, -90, 90, 90, -90, 90, 90};
  const double d_mm[] = {333, 0, 316, 0, 384, 0, 0};
  const double mass[] = {4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522};
  const double lower[] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double upper[] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  for (std::size_t i = 0; i < 7; ++i) {
    INFO("joint " << i + 1);
    CHECK_THAT(Panda::links[i].a_prev, WithinAbs(a_mm[i] / 1000.0, 1e-15));
    CHECK_THAT(Panda::links[i].alpha_prev, WithinAbs(alpha_deg[i] * deg, 1e-15));
    CHECK_THAT(Panda::links[i].d, WithinAbs(d_mm[i] / 1000.0, 1e-15));
    CHECK(Panda::masses[i].mass == mass[i]);
    CHECK(Panda::masses[i].has_inertia);
    CHECK(Panda::limits[i].lower == lower[i]);
    CHECK(Panda::limits[i].upper == upper[i]);
  }
  CHECK(Panda::masses[3].cog[1] == 1.04419e-01);
  CHECK(Panda::masses[6].inertia[5] == -7.4100e-04);
  CHECK_THAT(Panda::flange.d, WithinAbs(0.107, 1e-15));
  CHECK(Arm::gravity_base() == fs::Vector3(0.0, 0.0, -9.80665));
}

TEST_CASE("the Panda flange at q = 0 is at (88, 0, 926) mm pointing down",
          "[robots][franka_panda]") {
  // Zero pose: joints 1-3 stack 333 + 316 mm up, the elbow offsets 82.5 mm out and back, the
  // forearm adds 384 mm, the wrist offsets 88 mm along x and the flange points down 107 mm.
  fs::ChainState<Arm> s;
  REQUIRE(s.update(Arm::JointVector::Zero()));
  const fs::Isometry3& T = s.T_base_body(Arm::flange);
  CHECK((T.translation() - fs::Vector3(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107)).norm() < 1e-14);
  CHECK(T.linear().isApprox(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-14));
}

TEST_CASE("every identified Panda inertia tensor is physically feasible",
          "[robots][franka_panda]") {
  for (const auto& m : Panda::masses) {
    Eigen::Matrix3d I;
    I << m.inertia[0], m.inertia[3], m.inertia[4], m.inertia[3], m.inertia[1], m.inertia[5],
        m.inertia[4], m.inertia[5], m.inertia[2];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
    const Eigen::Vector3d l = eig.eigenvalues();
    CHECK(l.minCoeff() > 0.0);
    // Triangle inequalities of the principal moments.
    CHECK(l[0] + l[1] >= l[2]);
    CHECK(l[1] + l[2] >= l[0]);
    CHECK(l[0] + l[2] >= l[1]);
  }
}
