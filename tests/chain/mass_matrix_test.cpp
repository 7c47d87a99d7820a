// The mass matrix (composite-rigid-body algorithm) and C^T qd against independent references:
// the columns of recursive Newton-Euler (qdd = e_k, qd = 0, g = 0), the kinetic energy of every
// link from finite differences of the reference forward kinematics, orocos KDL's
// ChainDynParam::JntToMass when KDL is found, and dM/dt qd - C qd with dM/dt from central
// differences of M along qd and C qd from inverse dynamics.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include <forcesense/chain.hpp>
#include <forcesense/chain/mass_matrix.hpp>
#include <forcesense/robots.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"
#include "support/definiteness.hpp"
#include "support/dynamics_reference.hpp"
#if FORCESENSE_HAVE_KDL
#include "support/kdl_reference.hpp"
#endif

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

template <class ChainT>
using Vec = typename ChainT::JointVector;

template <class ChainT>
using Mat = fs::MassMatrix<ChainT>;

template <class ChainT>
Mat<ChainT> mass_matrix_of(const fs::ChainState<ChainT>& s, const fs::Payload& payload) {
  Mat<ChainT> M;
  REQUIRE(fs::mass_matrix(s, payload, M));
  return M;
}

// Kinetic energy of every link and of the payload, from the reference forward kinematics
// (support/chain_reference.hpp, no forcesense kernel): CoG velocities and angular velocities by
// central differences of the poses along qd, T = sum m v^2 / 2 + w . (R I R^T) w / 2.
template <class ChainT>
double link_kinetic_energy(const Vec<ChainT>& q,
                           const Vec<ChainT>& qd,
                           const fs::Isometry3& T_flange_tool,
                           const fs::Payload& payload) {
  using Robot = typename ChainT::RobotType;
  constexpr double h = 1e-6;
  const auto Tp = ft::reference_poses<ChainT>(Vec<ChainT>(q + h * qd), T_flange_tool);
  const auto Tm = ft::reference_poses<ChainT>(Vec<ChainT>(q - h * qd), T_flange_tool);
  double T = 0.0;
  for (std::size_t j = 0; j < Robot::masses.size(); ++j) {
    const auto& m = Robot::masses[j];
    const fs::Vector3 c(m.cog[0], m.cog[1], m.cog[2]);
    const fs::Vector3 v = (ft::apply(Tp[j + 1], c) - ft::apply(Tm[j + 1], c)) / (2.0 * h);
    const fs::Vector3 w = ft::rotation_rate(Tp[j + 1], Tm[j + 1], h);
    T += 0.5 * m.mass * v.squaredNorm();
    if (m.has_inertia) {
      Eigen::Matrix3d I;
      I << m.inertia[0], m.inertia[3], m.inertia[4], m.inertia[3], m.inertia[1], m.inertia[5],
          m.inertia[4], m.inertia[5], m.inertia[2];
      const auto Tc = ft::reference_poses<ChainT>(q, T_flange_tool);
      const Eigen::Matrix3d R = Tc[j + 1].template topLeftCorner<3, 3>();
      T += 0.5 * w.dot(R * I * R.transpose() * w);
    }
  }
  const auto tool = static_cast<std::size_t>(ChainT::tool);
  const fs::Vector3 vp =
      (ft::apply(Tp[tool], payload.cog_tool) - ft::apply(Tm[tool], payload.cog_tool)) / (2.0 * h);
  T += 0.5 * payload.mass * vp.squaredNorm();
  return T;
}

template <class ChainT>
ChainT random_chain(std::mt19937& rng) {
  ChainT chain;
  chain.T_world_base = ft::random_pose(rng, 1.0);
  chain.T_flange_tool = ft::random_pose(rng, 0.2);
  return chain;
}

/// True when every link of the robot has a full inertia tensor with positive diagonal entries.
template <class ChainT>
constexpr bool full_inertias() {
  for (const auto& m : ChainT::RobotType::masses) {
    if (!m.has_inertia || !(m.inertia[0] > 0.0 && m.inertia[1] > 0.0 && m.inertia[2] > 0.0)) {
      return false;
    }
  }
  return true;
}

template <class ChainT>
void check_against_rnea(std::mt19937& rng) {
  const ChainT chain = random_chain<ChainT>(rng);
  fs::ChainState<ChainT> s(chain);
  double worst = 0.0;
  double worst_asymmetry = 0.0;
  bool all_positive = true;
  for (int trial = 0; trial < 200; ++trial) {
    REQUIRE(s.update(ft::random_q<ChainT>(rng)));
    const fs::Payload payload = trial % 4 == 0 ? fs::Payload{} : ft::random_dynamics_payload(rng);
    const Mat<ChainT> M = mass_matrix_of(s, payload);
    const Mat<ChainT> M_ref = ft::mass_matrix_from_rnea(s, payload);
    worst = std::max(worst, (M - M_ref).norm() / std::max(M_ref.norm(), 1e-12));
    worst_asymmetry = std::max(worst_asymmetry, (M - M.transpose()).cwiseAbs().maxCoeff());
    // Point-mass links on their own joint axis, massless links (the LWA3 and BH8 descriptions
    // carry no masses: only the payload moves) leave M singular, positive semi-definite only.
    all_positive =
        all_positive &&
        ft::eigenvalues_above(M, full_inertias<ChainT>() ? 0.0 : -1e-12 * M.norm() - 1e-300);
  }
  INFO("worst relative difference to the RNEA columns " << worst);
  CHECK(worst < 1e-12);
  CHECK(worst_asymmetry == 0.0);
  CHECK(all_positive);
  if constexpr (std::is_same_v<ChainT, fs::Chain<fs::robots::FrankaPanda>>) {
    STATIC_REQUIRE(full_inertias<ChainT>());  // the Panda is tested for strict definiteness
  }
}

template <class ChainT>
void check_kinetic_energy(std::mt19937& rng) {
  const ChainT chain = random_chain<ChainT>(rng);
  fs::ChainState<ChainT> s(chain);
  double worst = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    const Vec<ChainT> q = ft::random_q<ChainT>(rng);
    const Vec<ChainT> qd = ft::random_vector<ChainT>(rng, 2.0);
    const fs::Payload payload = trial % 3 == 0 ? fs::Payload{} : ft::random_dynamics_payload(rng);
    REQUIRE(s.update(q));
    const double T = 0.5 * qd.dot(mass_matrix_of(s, payload) * qd);
    const double T_ref = link_kinetic_energy<ChainT>(q, qd, chain.T_flange_tool, payload);
    worst = std::max(worst, std::abs(T - T_ref) / std::max(T_ref, 1e-3));
  }
  INFO("worst relative kinetic-energy difference " << worst);
  CHECK(worst < 1e-7);
}

// C^T qd = dM/dt qd - C qd (Christoffel C: dM/dt = C + C^T), dM/dt = (M(q + e qd) - M(q - e qd))
// / 2e, C qd = inverse_dynamics(q, qd, 0, g = 0).
template <class ChainT>
void check_coriolis_transpose(std::mt19937& rng) {
  const ChainT chain = random_chain<ChainT>(rng);
  fs::ChainState<ChainT> s(chain);
  fs::ChainState<ChainT> sp(chain);
  fs::ChainState<ChainT> sm(chain);
  constexpr double e = 1e-6;
  double worst = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const Vec<ChainT> q = ft::random_q<ChainT>(rng);
    const Vec<ChainT> qd = ft::random_vector<ChainT>(rng, 2.0);
    const fs::Payload payload = trial % 3 == 0 ? fs::Payload{} : ft::random_dynamics_payload(rng);
    REQUIRE(s.update(q));
    REQUIRE(sp.update(Vec<ChainT>(q + e * qd)));
    REQUIRE(sm.update(Vec<ChainT>(q - e * qd)));
    const Mat<ChainT> Mdot =
        (mass_matrix_of(sp, payload) - mass_matrix_of(sm, payload)) / (2.0 * e);
    Vec<ChainT> Cqd;
    REQUIRE(fs::inverse_dynamics(s, qd, Vec<ChainT>::Zero(), fs::Vector3::Zero(), payload, Cqd));
    const Vec<ChainT> ref = Mdot * qd - Cqd;
    Vec<ChainT> CTqd;
    REQUIRE(fs::coriolis_transpose_times_qd(s, qd, payload, CTqd));
    const double scale = std::max({ref.norm(), Cqd.norm(), 1e-3});
    worst = std::max(worst, (CTqd - ref).norm() / scale);
  }
  INFO("worst relative difference to dM/dt qd - C qd " << worst);
  CHECK(worst < 1e-6);
}

}  // namespace

#define FORCESENSE_MASS_MATRIX_ROBOTS                                                \
  fs::Chain<fs::robots::FrankaPanda>, fs::Chain<fs::robots::RrcK1207i>,              \
      fs::Chain<fs::robots::SchunkLwa3>, fs::Chain<fs::robots::BarrettBh8Finger<2>>, \
      fs::Chain<ft::MixedChain>, fs::Chain<ft::Planar2>

TEMPLATE_TEST_CASE(
    "the mass matrix equals the inverse-dynamics columns and is symmetric positive "
    "definite",
    "[chain][mass_matrix]",
    FORCESENSE_MASS_MATRIX_ROBOTS) {
  std::mt19937 rng(Catch::rngSeed());
  check_against_rnea<TestType>(rng);
}

TEMPLATE_TEST_CASE("half qd^T M qd equals the kinetic energy of the links from finite differences",
                   "[chain][mass_matrix]",
                   FORCESENSE_MASS_MATRIX_ROBOTS) {
  std::mt19937 rng(Catch::rngSeed() + 1U);
  check_kinetic_energy<TestType>(rng);
}

TEMPLATE_TEST_CASE("C^T qd equals dM/dt qd minus C qd with dM/dt from central differences",
                   "[chain][mass_matrix][coriolis]",
                   FORCESENSE_MASS_MATRIX_ROBOTS) {
  std::mt19937 rng(Catch::rngSeed() + 2U);
  check_coriolis_transpose<TestType>(rng);
}

TEST_CASE("the planar 2R mass matrix and C^T qd match the closed form", "[chain][mass_matrix]") {
  using Arm = fs::Chain<ft::Planar2>;
  using P = ft::Planar2;
  fs::ChainState<Arm> s;
  const Arm::JointVector q(0.3, -0.8);
  const Arm::JointVector qd(1.1, -0.4);
  REQUIRE(s.update(q));
  Mat<Arm> M;
  REQUIRE(fs::mass_matrix(s, M));
  // Spong, Hutchinson and Vidyasagar, Robot Modeling and Control, section 7.4.
  const double c2 = std::cos(q(1));
  const double s2 = std::sin(q(1));
  const double m11 = P::m1 * P::lc1 * P::lc1 +
                     P::m2 * (P::l1 * P::l1 + P::lc2 * P::lc2 + 2.0 * P::l1 * P::lc2 * c2) + P::i1 +
                     P::i2;
  const double m12 = P::m2 * (P::lc2 * P::lc2 + P::l1 * P::lc2 * c2) + P::i2;
  const double m22 = P::m2 * P::lc2 * P::lc2 + P::i2;
  CHECK_THAT(M(0, 0), WithinAbs(m11, 1e-14));
  CHECK_THAT(M(0, 1), WithinAbs(m12, 1e-14));
  CHECK_THAT(M(1, 0), WithinAbs(m12, 1e-14));
  CHECK_THAT(M(1, 1), WithinAbs(m22, 1e-14));
  // C = hh [[-qd2, -(qd1 + qd2)], [qd1, 0]], hh = -m2 l1 lc2 sin q2 (Christoffel form).
  const double hh = -P::m2 * P::l1 * P::lc2 * s2;
  Eigen::Matrix2d C;
  C << hh * qd(1), hh * (qd(0) + qd(1)), -hh * qd(0), 0.0;
  const Eigen::Vector2d expected = C.transpose() * qd;
  Arm::JointVector CTqd;
  REQUIRE(fs::coriolis_transpose_times_qd(s, qd, fs::Payload{}, CTqd));
  CHECK_THAT(CTqd(0), WithinAbs(expected(0), 1e-14));
  CHECK_THAT(CTqd(1), WithinAbs(expected(1), 1e-14));
}

TEST_CASE("the mass matrix and C^T qd fill NaN and return false on invalid input",
          "[chain][mass_matrix][failsafe]") {
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  fs::ChainState<Arm> s;
  Mat<Arm> M = Mat<Arm>::Zero();
  Arm::JointVector out = Arm::JointVector::Zero();
  const Arm::JointVector qd = Arm::JointVector::Constant(0.5);
  CHECK_FALSE(fs::mass_matrix(s, M));  // never updated
  CHECK(M.array().isNaN().all());
  CHECK_FALSE(fs::coriolis_transpose_times_qd(s, qd, fs::Payload{}, out));
  CHECK(out.array().isNaN().all());
  REQUIRE(s.update(Arm::JointVector::Constant(0.2)));
  REQUIRE(fs::mass_matrix(s, M));
  CHECK(M.allFinite());
  CHECK_FALSE(fs::mass_matrix(s, fs::Payload{std::nan(""), fs::Vector3::Zero()}, M));
  CHECK(M.array().isNaN().all());
  CHECK_FALSE(fs::mass_matrix(
      s, fs::Payload{1.0, fs::Vector3(0.0, std::numeric_limits<double>::infinity(), 0.0)}, M));
  CHECK(M.array().isNaN().all());
  Arm::JointVector bad = qd;
  bad(3) = std::nan("");
  out.setZero();
  CHECK_FALSE(fs::coriolis_transpose_times_qd(s, bad, fs::Payload{}, out));
  CHECK(out.array().isNaN().all());
  CHECK_FALSE(fs::coriolis_transpose_times_qd(s, qd, fs::Payload{std::nan(""), {}}, out));
  CHECK(out.array().isNaN().all());
  Arm::JointVector q_bad = Arm::JointVector::Zero();
  q_bad(0) = std::numeric_limits<double>::infinity();
  CHECK_FALSE(s.update(q_bad));
  CHECK_FALSE(fs::mass_matrix(s, M));
  CHECK(M.array().isNaN().all());
}

#if FORCESENSE_HAVE_KDL
TEMPLATE_TEST_CASE("the mass matrix agrees with KDL's ChainDynParam::JntToMass",
                   "[chain][mass_matrix][kdl]",
                   fs::robots::FrankaPanda,
                   fs::robots::RrcK1207i,
                   fs::robots::SchunkLwa3,
                   fs::robots::BarrettBh8Finger<1>,
                   fs::robots::BarrettBh8Finger<3>) {
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed() + 3U);
  const Arm chain = random_chain<Arm>(rng);
  const fs::Payload payload = ft::random_dynamics_payload(rng);
  ft::KdlReference<Arm> ref(chain, Arm::gravity_base(), payload);
  KDL::ChainDynParam dyn(ref.model().chain, ft::to_kdl(Arm::gravity_base()));
  fs::ChainState<Arm> s(chain);
  KDL::JntArray q_kdl(static_cast<unsigned int>(Arm::dof));
  KDL::JntSpaceInertiaMatrix M_kdl(static_cast<unsigned int>(Arm::dof));
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const typename Arm::JointVector q = ft::random_q<Arm>(rng);
    REQUIRE(s.update(q));
    q_kdl.data = q;
    REQUIRE(dyn.JntToMass(q_kdl, M_kdl) == 0);
    const Mat<Arm> M_ref = M_kdl.data;
    worst = std::max(worst, (mass_matrix_of(s, payload) - M_ref).norm() / M_ref.norm());
  }
  INFO("worst relative difference to KDL " << worst);
  CHECK(worst < 1e-9);
}
#endif
