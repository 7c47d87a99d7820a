// Real-time rules for the chain: every per-cycle function is noexcept and allocates nothing
// (global allocation counter plus Eigen's malloc guard), on every robot.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Core>

#include <forcesense/chain.hpp>
#include <forcesense/robots.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

#if FORCESENSE_HAVE_URDF_ROBOTS
#include <urdf_franka_panda.hpp>
#include <urdf_schunk_lwa3.hpp>
#include <urdf_synthetic.hpp>
#endif

namespace fs = forcesense;

namespace {

template <class ChainT>
void check_cycle_allocates_nothing() {
  using Vec = typename ChainT::JointVector;
  // Setup (may allocate): state, inputs and outputs.
  ChainT chain;
  chain.T_flange_tool.translation() = fs::Vector3(0.0, 0.0, 0.1);
  fs::ChainState<ChainT> s(chain);
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec q;
  Vec qd;
  Vec qdd;
  for (int i = 0; i < ChainT::dof; ++i) {
    q[i] = u(rng);
    qd[i] = u(rng);
    qdd[i] = u(rng);
  }
  typename ChainT::Jacobian J;
  Vec tau;
  const fs::Vector3 p(0.01, 0.02, 0.03);
  const fs::Vector3 f(1.0, -2.0, 3.0);
  const fs::Wrench w{f, fs::Vector3(0.1, 0.2, -0.3)};
  const fs::Payload payload{1.2, fs::Vector3(0.0, 0.0, 0.05)};
  const fs::Vector3 g(0.0, 0.0, -9.81);

  static_assert(noexcept(s.update(q)));
  static_assert(noexcept(s.T_base_body(0)));
  static_assert(noexcept(s.T_world_body(0)));
  static_assert(noexcept(s.set_tool(chain.T_flange_tool)));
  static_assert(noexcept(fs::forward_kinematics(s, 0)));
  static_assert(noexcept(fs::point_position(s, 0, p)));
  static_assert(noexcept(fs::jacobian(s, 0, p, J)));
  static_assert(noexcept(fs::jacobian(s, 0, p, J, fs::Frame::world)));
  static_assert(noexcept(fs::gravity_torques(s, tau)));
  static_assert(noexcept(fs::gravity_torques(s, g, payload, tau)));
  static_assert(noexcept(fs::joint_torques_from_force(s, 0, p, f, tau)));
  static_assert(noexcept(fs::joint_torques_from_wrench(s, 0, p, w, tau)));
  static_assert(noexcept(fs::inverse_dynamics(s, qd, qdd, g, payload, tau)));

  double sink = 0.0;
  bool all_ok = true;
  Eigen::internal::set_is_malloc_allowed(false);
  const forcesense::test::AllocationCounter counter;
  for (int cycle = 0; cycle < 100; ++cycle) {
    q[0] += 1e-3;
    all_ok = s.update(q) && all_ok;
    sink += s.T_world_body(ChainT::tool).translation().x();
    sink += fs::point_position(s, ChainT::flange, p, fs::Frame::world).y();
    all_ok = fs::jacobian(s, ChainT::tool, p, J) && all_ok;
    all_ok = fs::jacobian(s, ChainT::dof, p, J, fs::Frame::world) && all_ok;
    sink += J.sum();
    all_ok = fs::gravity_torques(s, tau) && all_ok;
    all_ok = fs::gravity_torques(s, g, payload, tau) && all_ok;
    sink += tau.sum();
    all_ok = fs::joint_torques_from_force(s, ChainT::tool, p, f, tau) && all_ok;
    all_ok = fs::joint_torques_from_wrench(s, ChainT::flange, p, w, tau) && all_ok;
    sink += tau.sum();
    all_ok = fs::inverse_dynamics(s, qd, qdd, g, payload, tau) && all_ok;
    sink += tau.sum();
    s.set_tool(chain.T_flange_tool);
  }
  // The fail-safe path (NaN joint vector, then NaN fills) allocates nothing either.
  bool any_ok = false;
  typename ChainT::JointVector q_bad = q;
  q_bad[0] = std::numeric_limits<double>::quiet_NaN();
  for (int cycle = 0; cycle < 10; ++cycle) {
    any_ok = s.update(q_bad) || any_ok;
    any_ok = fs::jacobian(s, ChainT::tool, p, J) || any_ok;
    any_ok = fs::gravity_torques(s, g, payload, tau) || any_ok;
    any_ok = fs::joint_torques_from_force(s, ChainT::tool, p, f, tau) || any_ok;
    any_ok = fs::joint_torques_from_wrench(s, ChainT::flange, p, w, tau) || any_ok;
    any_ok = fs::inverse_dynamics(s, qd, qdd, g, payload, tau) || any_ok;
  }
  const std::size_t allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  INFO(ChainT::RobotType::name);
  CHECK(allocations == 0);
  CHECK(all_ok);
  CHECK(std::isfinite(sink));
  CHECK_FALSE(any_ok);
  CHECK(tau.array().isNaN().all());
}

}  // namespace

TEST_CASE("chain update, Jacobian, gravity, J^T f, J^T wrench and RNEA allocate nothing",
          "[realtime][chain]") {
  check_cycle_allocates_nothing<fs::Chain<fs::robots::RrcK1207i>>();
  check_cycle_allocates_nothing<fs::Chain<fs::robots::SchunkLwa3>>();
  check_cycle_allocates_nothing<fs::Chain<fs::robots::FrankaPanda>>();
  check_cycle_allocates_nothing<fs::Chain<fs::robots::BarrettBh8Finger<1>>>();
  check_cycle_allocates_nothing<fs::Chain<fs::robots::BarrettBh8Finger<2>>>();
  check_cycle_allocates_nothing<fs::Chain<fs::robots::BarrettBh8Finger<3>>>();
}

#if FORCESENSE_HAVE_URDF_ROBOTS
TEST_CASE("every chain kernel on robots generated from URDF allocates nothing",
          "[realtime][chain][urdf]") {
  check_cycle_allocates_nothing<fs::Chain<fs::urdf_test::FrankaPandaUrdf>>();
  check_cycle_allocates_nothing<fs::Chain<fs::urdf_test::SchunkLwa3Urdf>>();
  check_cycle_allocates_nothing<fs::Chain<fs::urdf_test::SyntheticArm>>();
}
#endif
