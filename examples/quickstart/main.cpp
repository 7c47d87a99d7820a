// The README's usage example: the thesis' collision check on the RRC K1207i, one cycle.
// Measured joint torques are compared with the gravity model; a joint whose residual passes its
// threshold (thesis Table 6-4) means a collision. A bad sample is a fault: stop, never "ok".
#include <cstdio>
#include <limits>

#include <forcesense/forcesense.hpp>

namespace fs = forcesense;
using Arm = fs::Chain<fs::robots::RrcK1207i>;

int main() {
  const fs::JointTorqueSensors<Arm> sensors;  // one torque sensor per joint
  fs::ChainState<Arm> state{Arm{}};           // per-cycle workspace, preallocated

  // Thresholds, thesis Table 6-4 [in·lbf]; joint 7 was not used.
  Arm::JointVector threshold;
  threshold << 200, 100, 60, 90, 10, 10, std::numeric_limits<double>::infinity();
  threshold = threshold.unaryExpr([](double t) { return fs::units::from_inlbf(t); });

  Arm::JointVector q;  // the thesis' calibration pose for joints 2, 4, 6 [deg]
  q << 0, 90, 0, -90, 0, 0, 0;
  q = q.unaryExpr([](double a) { return fs::units::from_deg(a); });

  // Stand-in for the sensors: gravity plus a 30 N push on link 5, 0.1 m out along its z axis.
  const fs::Vector3 push(0.0, 30.0, 0.0);  // base axes [N]
  if (!state.update(q)) {
    std::puts("joint angles not finite: stop");
    return 1;
  }
  fs::SensorSample<Arm::JointVector> sample;
  sample.value = sensors.internal(state, fs::Payload{}) +
                 sensors.contact_map(state, 5, fs::Vector3(0.0, 0.0, 0.1)) * push;

  // The cycle: check the sample, subtract the model, compare per joint.
  if (!sensors.check(sample).ok()) {
    std::puts("sensor fault: stop");
    return 1;
  }
  const Arm::JointVector residual = sample.value - sensors.internal(state, fs::Payload{});
  Eigen::Index joint = 0;
  const double worst = (residual.cwiseAbs().array() / threshold.array()).maxCoeff(&joint);
  std::printf("largest residual: joint %d, %.1f in·lbf = %.2f x its threshold: %s\n",
              static_cast<int>(joint) + 1, fs::units::to_inlbf(residual(joint)), worst,
              worst > 1.0 ? "collision, stop" : "ok");
  return worst > 1.0 ? 0 : 1;  // this push must be detected
}
