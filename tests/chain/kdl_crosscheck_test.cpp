// forcesense's chains against orocos KDL, the independent reference (issue 3): for every robot
// at 1000 random configurations inside the joint limits, the pose of every body, Jacobians at
// random points on every link, J^T w, gravity torques and recursive Newton-Euler torques.
//
// Agreement criterion, used by every comparison below (`agree`):
//   || x - x_ref || <= 1e-9 * max(|| x_ref ||, 1e-6)
// with ||.|| the Euclidean norm over all entries (the Frobenius norm for matrices), x_ref KDL's
// value and x forcesense's, both in SI units. Rotations and translations of a pose are compared
// separately (they have different units). The 1e-6 floor only matters where the reference is
// zero in exact arithmetic (the base pose, a frame origin on the base's origin, torques of a
// massless chain); there it asks for agreement to 1e-15 absolute.
//
// Sign conventions, checked here on KDL alone (last test case): ChainDynParam::JntToGravity gives
// the holding torques tau = dV/dq (V the potential energy), and ChainIdSolver_RNE the torques that
// produce the motion (tau . qdd > 0 from rest without gravity). forcesense's gravity_torques and
// inverse_dynamics use the same actuator convention, M qdd + C qd + g = tau, so the torques are
// compared with no sign change.
#include "support/catch.hpp"

#if FORCESENSE_HAVE_KDL

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>
#include <utility>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/barrett_bh8.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>

#include "support/chain_samples.hpp"
#include "support/kdl_reference.hpp"

namespace {

namespace fs = forcesense;
namespace ft = forcesense::test;

constexpr int configurations = 1000;
constexpr double relative_tolerance = 1e-9;
constexpr double norm_floor = 1e-6;

std::string format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// Keeps the worst comparison of one quantity over many configurations, so that a failure
/// reports the configuration and both values instead of a thousand lines.
class Agreement {
 public:
  explicit Agreement(std::string quantity) : quantity_(std::move(quantity)) {}

  template <class A, class B>
  void add(const A& x, const B& x_ref, int config, int body = -1) {
    const double err = (x - x_ref).norm();
    const double ratio = err / (relative_tolerance * std::max(x_ref.norm(), norm_floor));
    ++count_;
    if (ratio > worst_) {
      worst_ = ratio;
      std::string where = "configuration " + std::to_string(config);
      if (body >= 0) {
        where += ", body " + std::to_string(body);
      }
      detail_ = where + ": |x - x_ref| = " + format(err) + ", |x_ref| = " + format(x_ref.norm());
    }
  }

  /// Worst error as a fraction of the allowed error (<= 1 passes).
  [[nodiscard]] double worst() const { return worst_; }

  [[nodiscard]] int count() const { return count_; }

  [[nodiscard]] std::string report() const {
    return quantity_ + ": worst error " + format(worst_) + " of the allowed, at " + detail_;
  }

 private:
  std::string quantity_;
  std::string detail_ = "-";
  double worst_ = 0.0;
  int count_ = 0;
};

#define FORCESENSE_CHECK_AGREEMENT(a) \
  do {                                \
    INFO((a).report());               \
    CHECK((a).count() > 0);           \
    CHECK((a).worst() <= 1.0);        \
  } while (false)

/// A chain with a non-trivial mount and tool, so that both enter every comparison.
template <class Robot, class Rng>
fs::Chain<Robot> make_chain(Rng& rng) {
  fs::Chain<Robot> chain;
  chain.T_world_base = ft::random_isometry(rng, 1.0);
  chain.T_flange_tool = ft::random_isometry(rng, 0.15);
  return chain;
}

}  // namespace

#define FORCESENSE_KDL_ROBOTS                                             \
  fs::robots::RrcK1207i, fs::robots::SchunkLwa3, fs::robots::FrankaPanda, \
      fs::robots::BarrettBh8Finger<1>, fs::robots::BarrettBh8Finger<2>,   \
      fs::robots::BarrettBh8Finger<3>

TEMPLATE_TEST_CASE("the KDL reference's D-H rows equal KDL's own DH_Craig1989 and dh_transform",
                   "[chain][kdl]",
                   FORCESENSE_KDL_ROBOTS) {
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed());
  Agreement kdl_rot("row rotation vs DH_Craig1989");
  Agreement kdl_pos("row translation vs DH_Craig1989");
  Agreement fs_rot("row rotation vs dh_transform");
  Agreement fs_pos("row translation vs dh_transform");
  for (int c = 0; c < configurations; ++c) {
    const typename Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    for (int i = 0; i < Arm::dof; ++i) {
      const fs::DhLink& link = TestType::links[static_cast<std::size_t>(i)];
      const bool revolute = link.type == fs::JointType::revolute;
      const double theta = revolute ? q(i) + link.theta_offset : link.theta_offset;
      const double d = revolute ? link.d : q(i) + link.d;
      const fs::Isometry3 ours = ft::to_eigen(ft::dh_row(link, q(i)));
      const fs::Isometry3 craig =
          ft::to_eigen(KDL::Frame::DH_Craig1989(link.a_prev, link.alpha_prev, d, theta));
      const fs::Isometry3 lib = fs::dh_transform(link, q(i));
      kdl_rot.add(ours.linear(), craig.linear(), c, i + 1);
      kdl_pos.add(ours.translation(), craig.translation(), c, i + 1);
      fs_rot.add(lib.linear(), craig.linear(), c, i + 1);
      fs_pos.add(lib.translation(), craig.translation(), c, i + 1);
    }
  }
  FORCESENSE_CHECK_AGREEMENT(kdl_rot);
  FORCESENSE_CHECK_AGREEMENT(kdl_pos);
  FORCESENSE_CHECK_AGREEMENT(fs_rot);
  FORCESENSE_CHECK_AGREEMENT(fs_pos);
}

TEMPLATE_TEST_CASE("the pose of every body agrees with KDL's ChainFkSolverPos_recursive",
                   "[chain][kdl]",
                   FORCESENSE_KDL_ROBOTS) {
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed());
  const Arm chain = make_chain<TestType>(rng);
  fs::ChainState<Arm> state(chain);
  ft::KdlReference<Arm> split(chain, chain.gravity_base(), {}, ft::KdlLayout::split);
  ft::KdlReference<Arm> compact(chain, chain.gravity_base(), {}, ft::KdlLayout::compact);
  Agreement rot("rotation (split layout)");
  Agreement pos("translation (split layout)");
  Agreement rot_compact("rotation (compact layout)");
  Agreement pos_compact("translation (compact layout)");
  Agreement world("world pose translation");
  for (int c = 0; c < configurations; ++c) {
    const typename Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    REQUIRE(state.update(q));
    for (int b = 0; b < Arm::body_count; ++b) {
      const fs::Isometry3 T = fs::forward_kinematics(state, b);
      const fs::Isometry3 T_ref = split.pose(q, b);
      const fs::Isometry3 T_ref_compact = compact.pose(q, b);
      rot.add(T.linear(), T_ref.linear(), c, b);
      pos.add(T.translation(), T_ref.translation(), c, b);
      rot_compact.add(T.linear(), T_ref_compact.linear(), c, b);
      pos_compact.add(T.translation(), T_ref_compact.translation(), c, b);
      const fs::Isometry3 T_world_ref = chain.T_world_base * T_ref;
      world.add(state.T_world_body(b).translation(), T_world_ref.translation(), c, b);
    }
  }
  FORCESENSE_CHECK_AGREEMENT(rot);
  FORCESENSE_CHECK_AGREEMENT(pos);
  FORCESENSE_CHECK_AGREEMENT(rot_compact);
  FORCESENSE_CHECK_AGREEMENT(pos_compact);
  FORCESENSE_CHECK_AGREEMENT(world);
}

TEMPLATE_TEST_CASE(
    "Jacobians at points on every link and J^T w agree with KDL's ChainJntToJacSolver",
    "[chain][kdl]",
    FORCESENSE_KDL_ROBOTS) {
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed());
  const Arm chain = make_chain<TestType>(rng);
  fs::ChainState<Arm> state(chain);
  ft::KdlReference<Arm> split(chain, chain.gravity_base(), {}, ft::KdlLayout::split);
  ft::KdlReference<Arm> compact(chain, chain.gravity_base(), {}, ft::KdlLayout::compact);
  Agreement base("Jacobian, base frame (split layout)");
  Agreement base_compact("Jacobian, base frame (compact layout)");
  Agreement world("Jacobian, world frame (KDL changeBase)");
  Agreement jtw("J^T w");
  Agreement jtf("J_p^T f");
  typename Arm::Jacobian J;
  typename Arm::JointVector tau;
  for (int c = 0; c < configurations; ++c) {
    const typename Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    REQUIRE(state.update(q));
    for (int b = 1; b < Arm::body_count; ++b) {
      const fs::Vector3 p = ft::random_point(rng, 0.3);  // on body b, in its frame [m]
      const typename Arm::Jacobian J_ref = split.jacobian(q, b, p);
      REQUIRE(fs::jacobian(state, b, p, J, fs::Frame::base));
      base.add(J, J_ref, c, b);
      base_compact.add(J, compact.jacobian(q, b, p), c, b);
      REQUIRE(fs::jacobian(state, b, p, J, fs::Frame::world));
      world.add(J, split.jacobian_in(chain.T_world_base.linear(), q, b, p), c, b);

      const fs::Wrench w{ft::random_point(rng, 50.0), ft::random_point(rng, 5.0)};  // N, N m
      REQUIRE(fs::joint_torques_from_wrench(state, b, p, w, tau));
      jtw.add(tau, (J_ref.transpose() * w.to_vector_fn()).eval(), c, b);
      REQUIRE(fs::joint_torques_from_force(state, b, p, w.force, tau));
      jtf.add(tau, (J_ref.template topRows<3>().transpose() * w.force).eval(), c, b);
    }
  }
  FORCESENSE_CHECK_AGREEMENT(base);
  FORCESENSE_CHECK_AGREEMENT(base_compact);
  FORCESENSE_CHECK_AGREEMENT(world);
  FORCESENSE_CHECK_AGREEMENT(jtw);
  FORCESENSE_CHECK_AGREEMENT(jtf);
}

TEMPLATE_TEST_CASE("gravity torques agree with KDL's ChainDynParam::JntToGravity",
                   "[chain][kdl]",
                   FORCESENSE_KDL_ROBOTS) {
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed());
  const Arm chain = make_chain<TestType>(rng);
  fs::ChainState<Arm> state(chain);
  Agreement documented("gravity torques, documented gravity, no payload");
  Agreement loaded("gravity torques, random gravity and payload (split layout)");
  Agreement loaded_compact("gravity torques, random gravity and payload (compact layout)");
  typename Arm::JointVector tau;
  ft::KdlReference<Arm> plain(chain, chain.gravity_base());
  for (int c = 0; c < configurations; ++c) {
    const typename Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    REQUIRE(state.update(q));
    REQUIRE(fs::gravity_torques(state, chain.gravity_base(), fs::Payload{}, tau));
    documented.add(tau, plain.gravity_torques(q), c);

    const fs::Vector3 g = fs::units::standard_gravity * ft::random_unit_vector(rng);
    const fs::Payload payload = ft::random_payload(rng);
    ft::KdlReference<Arm> split(chain, g, payload, ft::KdlLayout::split);
    ft::KdlReference<Arm> compact(chain, g, payload, ft::KdlLayout::compact);
    REQUIRE(fs::gravity_torques(state, g, payload, tau));
    loaded.add(tau, split.gravity_torques(q), c);
    loaded_compact.add(tau, compact.gravity_torques(q), c);
  }
  FORCESENSE_CHECK_AGREEMENT(documented);
  FORCESENSE_CHECK_AGREEMENT(loaded);
  FORCESENSE_CHECK_AGREEMENT(loaded_compact);
}

TEMPLATE_TEST_CASE("inverse dynamics agrees with KDL's ChainIdSolver_RNE",
                   "[chain][kdl]",
                   FORCESENSE_KDL_ROBOTS) {
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed());
  const Arm chain = make_chain<TestType>(rng);
  fs::ChainState<Arm> state(chain);
  Agreement split_agreement("RNEA torques (split layout)");
  Agreement compact_agreement("RNEA torques (compact layout)");
  typename Arm::JointVector tau;
  for (int c = 0; c < configurations; ++c) {
    const typename Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    const typename Arm::JointVector qd = ft::random_joint_vector<Arm>(rng, 2.0);    // rad/s
    const typename Arm::JointVector qdd = ft::random_joint_vector<Arm>(rng, 10.0);  // rad/s^2
    const fs::Vector3 g = fs::units::standard_gravity * ft::random_unit_vector(rng);
    const fs::Payload payload = ft::random_payload(rng);
    REQUIRE(state.update(q));
    REQUIRE(fs::inverse_dynamics(state, qd, qdd, g, payload, tau));
    ft::KdlReference<Arm> split(chain, g, payload, ft::KdlLayout::split);
    ft::KdlReference<Arm> compact(chain, g, payload, ft::KdlLayout::compact);
    split_agreement.add(tau, split.inverse_dynamics(q, qd, qdd), c);
    compact_agreement.add(tau, compact.inverse_dynamics(q, qd, qdd), c);
  }
  FORCESENSE_CHECK_AGREEMENT(split_agreement);
  FORCESENSE_CHECK_AGREEMENT(compact_agreement);
}

TEMPLATE_TEST_CASE(
    "KDL's gravity torques are holding torques dV/dq and its RNEA torques produce the motion",
    "[chain][kdl]",
    FORCESENSE_KDL_ROBOTS) {
  // KDL alone: the potential energy V(q) = -sum_i m_i g . c_i(q) is evaluated from KDL's own
  // link frames (link masses plus the payload), differentiated by central differences
  // (h = 1e-6 rad: truncation ~h^2, round-off ~1e-16 |V| / h, both far below the 1e-6 tolerance).
  using Arm = fs::Chain<TestType>;
  std::mt19937 rng(Catch::rngSeed());
  const Arm chain = make_chain<TestType>(rng);
  const fs::Payload payload{1.5, fs::Vector3(0.02, -0.01, 0.05)};
  for (int c = 0; c < 50; ++c) {
    const fs::Vector3 g = fs::units::standard_gravity * ft::random_unit_vector(rng);
    ft::KdlReference<Arm> ref(chain, g, payload);
    const auto potential = [&](const typename Arm::JointVector& q) {
      double V = -payload.mass * g.dot(ref.pose(q, Arm::tool) * payload.cog_tool);
      for (int i = 1; i <= Arm::dof; ++i) {
        const fs::LinkMass& m = TestType::masses[static_cast<std::size_t>(i - 1)];
        const fs::Vector3 cog(m.cog[0], m.cog[1], m.cog[2]);
        V -= m.mass * g.dot(ref.pose(q, i) * cog);
      }
      return V;
    };
    const typename Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    typename Arm::JointVector dV;
    const double h = 1e-6;
    for (int i = 0; i < Arm::dof; ++i) {
      typename Arm::JointVector dq = Arm::JointVector::Zero();
      dq(i) = h;
      dV(i) = (potential(q + dq) - potential(q - dq)) / (2.0 * h);
    }
    const typename Arm::JointVector tau = ref.gravity_torques(q);
    INFO("configuration " << c << ": KDL gravity " << tau.transpose() << ", dV/dq "
                          << dV.transpose());
    CHECK((tau - dV).norm() <= 1e-6 * std::max(dV.norm(), 1.0));

    ft::KdlReference<Arm> weightless(chain, fs::Vector3::Zero(), payload);
    const typename Arm::JointVector qdd = ft::random_joint_vector<Arm>(rng, 10.0);
    const typename Arm::JointVector tau_rne =
        weightless.inverse_dynamics(q, Arm::JointVector::Zero(), qdd);
    CHECK(tau_rne.dot(qdd) > 0.0);  // qdd^T M qdd > 0: KDL's torques drive the acceleration
  }
}

#else

TEST_CASE("KDL cross-checks of the chains", "[chain][kdl]") {
  WARN("KDL not found: skipped (install liborocos-kdl-dev to run the KDL cross-checks)");
  SUCCEED();
}

#endif
