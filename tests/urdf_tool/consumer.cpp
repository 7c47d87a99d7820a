// A controller's view of a robot generated from its URDF at build time (forcesense_add_robot):
// include the header, make the chain, compute; exits non-zero if anything is off.
#include <cmath>
#include <cstdio>
#include <my_arm.hpp>

#include <forcesense/chain.hpp>

int main() {
  using Arm = forcesense::Chain<urdf_robots::SyntheticArm>;
  static_assert(Arm::dof == 5);
  static_assert(Arm::joint_type(3) == forcesense::JointType::prismatic);
  forcesense::ChainState<Arm> state;
  Arm::JointVector q;
  q << 0.1, -0.2, 0.05, 0.4, -0.3;
  Arm::JointVector tau;
  if (!state.update(q) || !forcesense::gravity_torques(state, tau)) {
    std::puts("consumer: the chain refused a finite joint vector");
    return 1;
  }
  const forcesense::Vector3 tip = state.T_base_body(Arm::flange).translation();
  std::printf("consumer: %s flange at (%.4f, %.4f, %.4f) m, tau1 %.4f N m\n",
              urdf_robots::SyntheticArm::name.data(), tip.x(), tip.y(), tip.z(), tau[0]);
  return tau.allFinite() && tip.allFinite() && tau.norm() > 0.0 ? 0 : 1;
}
