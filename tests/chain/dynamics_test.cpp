// Gravity torques, J^T f, J^T wrench and recursive Newton-Euler against independent references:
// closed-form planar 2R dynamics, finite differences of potential energy and of the reference
// forward kinematics (virtual work), a mass matrix and kinetic energy assembled from link
// Jacobians (sum of m J_v^T J_v + J_w^T I J_w), and the power balance dT/dt = qd . (tau - g).
#include <cmath>
#include <limits>
#include <random>

#include <forcesense/chain.hpp>
#include <forcesense/robots.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"
#include "support/definiteness.hpp"
#include "support/dynamics_reference.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

using forcesense::test::inf;

template <class ChainT>
using Vec = typename ChainT::JointVector;

template <class ChainT>
using Mat = Eigen::Matrix<double, ChainT::dof, ChainT::dof>;

// Potential energy V = -sum m_j g . c_j (links and payload), from the reference kinematics.
template <class ChainT>
double potential_energy(const Vec<ChainT>& q,
                        const fs::Isometry3& T_flange_tool,
                        const fs::Vector3& g,
                        const fs::Payload& payload) {
  using Robot = typename ChainT::RobotType;
  const auto T = ft::reference_poses<ChainT>(q, T_flange_tool);
  double V = 0.0;
  for (std::size_t j = 0; j < Robot::masses.size(); ++j) {
    const auto& m = Robot::masses[j];
    const fs::Vector3 c_local(m.cog[0], m.cog[1], m.cog[2]);
    V -= m.mass * g.dot(ft::apply(T[j + 1], c_local));
  }
  V -= payload.mass * g.dot(ft::apply(T[static_cast<std::size_t>(ChainT::tool)], payload.cog_tool));
  return V;
}

template <class ChainT>
Eigen::Matrix3d inertia_base(const fs::ChainState<ChainT>& s, int link) {
  const auto& m = ChainT::RobotType::masses[static_cast<std::size_t>(link - 1)];
  if (!m.has_inertia) {
    return Eigen::Matrix3d::Zero();
  }
  Eigen::Matrix3d I;
  I << m.inertia[0], m.inertia[3], m.inertia[4], m.inertia[3], m.inertia[1], m.inertia[5],
      m.inertia[4], m.inertia[5], m.inertia[2];
  const Eigen::Matrix3d R = s.T_base_body(link).linear();
  return R * I * R.transpose();
}

// M(q) = sum_j m_j J_vj^T J_vj + J_wj^T I_j J_wj (+ payload point mass), from link Jacobians.
template <class ChainT>
Mat<ChainT> mass_matrix_from_jacobians(const fs::ChainState<ChainT>& s,
                                       const fs::Payload& payload) {
  using Robot = typename ChainT::RobotType;
  Mat<ChainT> M = Mat<ChainT>::Zero();
  typename ChainT::Jacobian J;
  for (int j = 1; j <= ChainT::dof; ++j) {
    const auto& m = Robot::masses[static_cast<std::size_t>(j - 1)];
    REQUIRE(fs::jacobian(s, j, fs::Vector3(m.cog[0], m.cog[1], m.cog[2]), J));
    M += m.mass * J.template topRows<3>().transpose() * J.template topRows<3>();
    M += J.template bottomRows<3>().transpose() * inertia_base(s, j) * J.template bottomRows<3>();
  }
  REQUIRE(fs::jacobian(s, ChainT::tool, payload.cog_tool, J));
  M += payload.mass * J.template topRows<3>().transpose() * J.template topRows<3>();
  return M;
}

template <class ChainT>
double kinetic_energy(const fs::ChainState<ChainT>& s,
                      const Vec<ChainT>& qd,
                      const fs::Payload& payload) {
  return 0.5 * qd.dot(mass_matrix_from_jacobians(s, payload) * qd);
}

template <class ChainT>
void check_gravity_against_potential(std::mt19937& rng) {
  ChainT chain;
  chain.T_flange_tool = ft::random_pose(rng, 0.2);
  fs::ChainState<ChainT> s(chain);
  for (int trial = 0; trial < 20; ++trial) {
    const auto q = ft::random_q<ChainT>(rng);
    const fs::Vector3 g = trial == 0 ? ChainT::gravity_base() : ft::random_vec3(rng, 10.0);
    const fs::Payload payload = trial % 3 == 0 ? fs::Payload{} : ft::random_dynamics_payload(rng);
    REQUIRE(s.update(q));
    Vec<ChainT> tau;
    REQUIRE(fs::gravity_torques(s, g, payload, tau));
    // Central difference of V, h = 1e-6: error ~1e-16 * |V| / h + h^2 |V'''| < 1e-9 N m here.
    constexpr double h = 1e-6;
    for (int i = 0; i < ChainT::dof; ++i) {
      auto qp = q;
      auto qm = q;
      qp[i] += h;
      qm[i] -= h;
      const double dV = (potential_energy<ChainT>(qp, chain.T_flange_tool, g, payload) -
                         potential_energy<ChainT>(qm, chain.T_flange_tool, g, payload)) /
                        (2.0 * h);
      INFO(ChainT::RobotType::name << " joint " << i + 1);
      CHECK_THAT(tau[i], WithinAbs(dV, 1e-7));
    }
  }
}

template <class ChainT>
void check_virtual_work(std::mt19937& rng) {
  ChainT chain;
  chain.T_flange_tool = ft::random_pose(rng, 0.2);
  fs::ChainState<ChainT> s(chain);
  constexpr double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const auto q = ft::random_q<ChainT>(rng);
    const auto dq = ft::random_vector<ChainT>(rng, 1.0);
    REQUIRE(s.update(q));
    const auto Tp = ft::reference_poses<ChainT>(q + h * dq, chain.T_flange_tool);
    const auto Tm = ft::reference_poses<ChainT>(q - h * dq, chain.T_flange_tool);
    for (int body = 0; body < ChainT::body_count; ++body) {
      const auto b = static_cast<std::size_t>(body);
      const fs::Vector3 p = ft::random_vec3(rng, 0.3);
      const fs::Vector3 f = ft::random_vec3(rng, 20.0);
      const fs::Vector3 n = ft::random_vec3(rng, 5.0);
      // Displacement of the point and rotation of the body per unit of the joint motion dq.
      const fs::Vector3 dp = (ft::apply(Tp[b], p) - ft::apply(Tm[b], p)) / (2.0 * h);
      const fs::Vector3 dtheta = ft::rotation_rate(Tp[b], Tm[b], h);
      Vec<ChainT> tau;
      REQUIRE(fs::joint_torques_from_force(s, body, p, f, tau));
      INFO(ChainT::RobotType::name << " body " << body);
      CHECK_THAT(tau.dot(dq), WithinAbs(f.dot(dp), 1e-6));
      REQUIRE(fs::joint_torques_from_wrench(s, body, p, fs::Wrench{f, n}, tau));
      CHECK_THAT(tau.dot(dq), WithinAbs(f.dot(dp) + n.dot(dtheta), 1e-6));
      // J^T f equals the transpose of the explicit Jacobian's linear rows.
      typename ChainT::Jacobian J;
      REQUIRE(fs::jacobian(s, body, p, J));
      Vec<ChainT> tau_j;
      REQUIRE(fs::joint_torques_from_force(s, body, p, f, tau_j));
      CHECK((tau_j - J.template topRows<3>().transpose() * f).cwiseAbs().maxCoeff() < 1e-12);
    }
  }
}

template <class ChainT>
void check_rnea(std::mt19937& rng, bool expect_positive_definite) {
  ChainT chain;
  chain.T_flange_tool = ft::random_pose(rng, 0.2);
  fs::ChainState<ChainT> s(chain);
  for (int trial = 0; trial < 10; ++trial) {
    const auto q = ft::random_q<ChainT>(rng);
    const auto qd = ft::random_vector<ChainT>(rng, 1.5);
    const auto qdd = ft::random_vector<ChainT>(rng, 3.0);
    const fs::Vector3 g = ft::random_vec3(rng, 10.0);
    const fs::Payload payload = trial % 2 == 0 ? fs::Payload{} : ft::random_dynamics_payload(rng);
    REQUIRE(s.update(q));
    INFO(ChainT::RobotType::name << " trial " << trial);

    // At rest, RNEA is the quasi-static gravity model.
    Vec<ChainT> tau_static;
    Vec<ChainT> tau_gravity;
    REQUIRE(
        fs::inverse_dynamics(s, Vec<ChainT>::Zero(), Vec<ChainT>::Zero(), g, payload, tau_static));
    REQUIRE(fs::gravity_torques(s, g, payload, tau_gravity));
    CHECK((tau_static - tau_gravity).cwiseAbs().maxCoeff() < 1e-10);

    // M from RNEA columns equals M from link Jacobians, and is symmetric (semi)definite.
    const Mat<ChainT> M = ft::mass_matrix_from_rnea(s, payload);
    const Mat<ChainT> M_ref = mass_matrix_from_jacobians(s, payload);
    CHECK((M - M_ref).cwiseAbs().maxCoeff() < 1e-10);
    CHECK((M - M.transpose()).cwiseAbs().maxCoeff() < 1e-10);
    CHECK(fs::test::eigenvalues_above(M, expect_positive_definite ? 1e-6 : -1e-10));

    // tau(q, qd, qdd) - tau(q, qd, 0) = M qdd.
    Vec<ChainT> tau_full;
    Vec<ChainT> tau_no_acc;
    REQUIRE(fs::inverse_dynamics(s, qd, qdd, g, payload, tau_full));
    REQUIRE(fs::inverse_dynamics(s, qd, Vec<ChainT>::Zero(), g, payload, tau_no_acc));
    CHECK((tau_full - tau_no_acc - M * qdd).cwiseAbs().maxCoeff() < 1e-9);

    // Power balance along q(t) = q + qd t + qdd t^2 / 2: dT/dt = qd . (tau - g(q)), with T from
    // link Jacobians (central difference in t, step 1e-5: relative error ~1e-9).
    constexpr double dt = 1e-5;
    fs::ChainState<ChainT> sp(chain);
    fs::ChainState<ChainT> sm(chain);
    REQUIRE(sp.update(q + qd * dt + 0.5 * qdd * dt * dt));
    REQUIRE(sm.update(q - qd * dt + 0.5 * qdd * dt * dt));
    const double dT = (kinetic_energy(sp, Vec<ChainT>(qd + qdd * dt), payload) -
                       kinetic_energy(sm, Vec<ChainT>(qd - qdd * dt), payload)) /
                      (2.0 * dt);
    const double power = qd.dot(tau_full - tau_gravity);
    CHECK_THAT(power, WithinAbs(dT, 1e-6 * (1.0 + std::abs(dT))));
  }
}

}  // namespace

TEST_CASE("the planar 2-link arm matches its closed-form gravity torques and dynamics",
          "[chain][dynamics][planar]") {
  using Planar = fs::Chain<ft::Planar2>;
  using P = ft::Planar2;
  fs::ChainState<Planar> s;
  std::mt19937 rng(Catch::rngSeed());
  for (int trial = 0; trial < 20; ++trial) {
    const auto q = ft::random_q<Planar>(rng);
    const auto qd = ft::random_vector<Planar>(rng, 2.0);
    const auto qdd = ft::random_vector<Planar>(rng, 4.0);
    REQUIRE(s.update(q));
    const double g0 = 9.81;  // Planar2::gravity = (0, -g0, 0): y is up
    const double c1 = std::cos(q[0]);
    const double c12 = std::cos(q[0] + q[1]);
    const double c2 = std::cos(q[1]);
    const double s2 = std::sin(q[1]);
    // Textbook 2R dynamics (e.g. Spong, Hutchinson, Vidyasagar section 7.4 with I about CoGs).
    const double g1 = (P::m1 * P::lc1 + P::m2 * P::l1) * g0 * c1 + P::m2 * P::lc2 * g0 * c12;
    const double g2 = P::m2 * P::lc2 * g0 * c12;
    Planar::JointVector tau;
    REQUIRE(fs::gravity_torques(s, tau));
    CHECK_THAT(tau[0], WithinAbs(g1, 1e-12));
    CHECK_THAT(tau[1], WithinAbs(g2, 1e-12));

    const double m11 = P::m1 * P::lc1 * P::lc1 + P::i1 +
                       P::m2 * (P::l1 * P::l1 + P::lc2 * P::lc2 + 2.0 * P::l1 * P::lc2 * c2) +
                       P::i2;
    const double m12 = P::m2 * (P::lc2 * P::lc2 + P::l1 * P::lc2 * c2) + P::i2;
    const double m22 = P::m2 * P::lc2 * P::lc2 + P::i2;
    const double hc = -P::m2 * P::l1 * P::lc2 * s2;
    const double tau1 =
        m11 * qdd[0] + m12 * qdd[1] + hc * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) + g1;
    const double tau2 = m12 * qdd[0] + m22 * qdd[1] - hc * qd[0] * qd[0] + g2;
    REQUIRE(fs::inverse_dynamics(s, qd, qdd, Planar::gravity_base(), fs::Payload{}, tau));
    CHECK_THAT(tau[0], WithinAbs(tau1, 1e-12));
    CHECK_THAT(tau[1], WithinAbs(tau2, 1e-12));

    // A payload at the tip adds m_p g l-arm terms: tau_p = m_p g0 (l1 c1 + l2 c12, l2 c12).
    const double mp = 1.3;
    REQUIRE(
        fs::gravity_torques(s, Planar::gravity_base(), fs::Payload{mp, fs::Vector3::Zero()}, tau));
    CHECK_THAT(tau[0], WithinAbs(g1 + mp * g0 * (P::l1 * c1 + P::l2 * c12), 1e-12));
    CHECK_THAT(tau[1], WithinAbs(g2 + mp * g0 * P::l2 * c12, 1e-12));
  }
}

TEST_CASE("gravity torques equal finite differences of the potential energy",
          "[chain][dynamics][gravity][property]") {
  std::mt19937 rng(Catch::rngSeed());
  check_gravity_against_potential<fs::Chain<fs::robots::RrcK1207i>>(rng);
  check_gravity_against_potential<fs::Chain<fs::robots::SchunkLwa3>>(rng);
  check_gravity_against_potential<fs::Chain<fs::robots::FrankaPanda>>(rng);
  check_gravity_against_potential<fs::Chain<fs::robots::BarrettBh8Finger<1>>>(rng);
  check_gravity_against_potential<fs::Chain<fs::robots::BarrettBh8Finger<3>>>(rng);
  check_gravity_against_potential<fs::Chain<ft::MixedChain>>(rng);
}

TEST_CASE("J^T f and J^T wrench equal the virtual work of a small joint motion",
          "[chain][dynamics][jtf][property]") {
  std::mt19937 rng(Catch::rngSeed());
  check_virtual_work<fs::Chain<fs::robots::RrcK1207i>>(rng);
  check_virtual_work<fs::Chain<fs::robots::SchunkLwa3>>(rng);
  check_virtual_work<fs::Chain<fs::robots::FrankaPanda>>(rng);
  check_virtual_work<fs::Chain<fs::robots::BarrettBh8Finger<2>>>(rng);
  check_virtual_work<fs::Chain<fs::robots::BarrettBh8Finger<3>>>(rng);
  check_virtual_work<fs::Chain<ft::MixedChain>>(rng);
}

TEST_CASE("RNEA is consistent with gravity, the Jacobian mass matrix and the power balance",
          "[chain][dynamics][rnea][property]") {
  std::mt19937 rng(Catch::rngSeed());
  check_rnea<fs::Chain<ft::Planar2>>(rng, true);
  check_rnea<fs::Chain<ft::MixedChain>>(rng, true);
  check_rnea<fs::Chain<fs::robots::FrankaPanda>>(rng, true);
  // Point masses on the roll axes (RRC joint 7) or no masses (LWA3, Barrett): M is only
  // semidefinite.
  check_rnea<fs::Chain<fs::robots::RrcK1207i>>(rng, false);
  check_rnea<fs::Chain<fs::robots::SchunkLwa3>>(rng, false);
  check_rnea<fs::Chain<fs::robots::BarrettBh8Finger<1>>>(rng, false);
}

TEST_CASE("dynamics functions fill NaN and return false on invalid state or non-finite input",
          "[chain][dynamics][failsafe]") {
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  const auto all_nan = [](const auto& m) { return m.array().isNaN().all(); };
  fs::ChainState<Arm> s;
  Arm::JointVector tau = Arm::JointVector::Ones();
  const Arm::JointVector zero = Arm::JointVector::Zero();
  const fs::Vector3 g = Arm::gravity_base();
  const fs::Payload payload{1.5, fs::Vector3(0.0, 0.0, 0.05)};
  const fs::Wrench wrench{fs::Vector3::UnitX(), fs::Vector3::UnitY()};

  const auto check_all_fail = [&](const fs::ChainState<Arm>& state) {
    // Every kernel, including loads on the base (no joint moves it) and on the first link.
    for (const int body : {static_cast<int>(Arm::base), 1, static_cast<int>(Arm::flange)}) {
      tau.setOnes();
      CHECK_FALSE(fs::gravity_torques(state, tau));
      CHECK(all_nan(tau));
      tau.setOnes();
      CHECK_FALSE(fs::gravity_torques(state, g, payload, tau));
      CHECK(all_nan(tau));
      tau.setOnes();
      CHECK_FALSE(fs::joint_torques_from_force(state, body, fs::Vector3::Zero(),
                                               fs::Vector3::UnitX(), tau));
      CHECK(all_nan(tau));
      tau.setOnes();
      CHECK_FALSE(fs::joint_torques_from_wrench(state, body, fs::Vector3::Zero(), wrench, tau));
      CHECK(all_nan(tau));
      tau.setOnes();
      CHECK_FALSE(fs::inverse_dynamics(state, zero, zero, g, payload, tau));
      CHECK(all_nan(tau));
    }
  };

  SECTION("a new state") {
    check_all_fail(s);
  }
  SECTION("a state whose last update failed") {
    REQUIRE(s.update(Arm::JointVector::Constant(0.3)));
    Arm::JointVector bad = Arm::JointVector::Constant(0.3);
    bad[4] = inf;
    CHECK_FALSE(s.update(bad));
    check_all_fail(s);
  }
  SECTION("non-finite inputs on a valid state") {
    REQUIRE(s.update(Arm::JointVector::Constant(0.3)));
    const double bad_value =
        GENERATE(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                 -std::numeric_limits<double>::infinity());
    const fs::Vector3 bad3(0.0, bad_value, 0.0);
    Arm::JointVector bad = zero;
    bad[5] = bad_value;

    CHECK_FALSE(fs::gravity_torques(s, bad3, fs::Payload{}, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::gravity_torques(s, g, fs::Payload{bad_value, fs::Vector3::Zero()}, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::gravity_torques(s, g, fs::Payload{1.0, bad3}, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::joint_torques_from_force(s, 4, fs::Vector3::Zero(), bad3, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::joint_torques_from_force(s, 4, bad3, fs::Vector3::UnitX(), tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::joint_torques_from_wrench(s, 4, fs::Vector3::Zero(),
                                              fs::Wrench{fs::Vector3::Zero(), bad3}, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::joint_torques_from_wrench(s, 4, fs::Vector3::Zero(),
                                              fs::Wrench{bad3, fs::Vector3::Zero()}, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::joint_torques_from_wrench(s, 4, bad3, wrench, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::inverse_dynamics(s, bad, zero, g, payload, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::inverse_dynamics(s, zero, bad, g, payload, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::inverse_dynamics(s, zero, zero, bad3, payload, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(
        fs::inverse_dynamics(s, zero, zero, g, fs::Payload{bad_value, fs::Vector3::Zero()}, tau));
    CHECK(all_nan(tau));
    tau.setOnes();
    CHECK_FALSE(fs::inverse_dynamics(s, zero, zero, g, fs::Payload{1.0, bad3}, tau));
    CHECK(all_nan(tau));
  }
}
