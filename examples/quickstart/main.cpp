// The README's usage example: the thesis' collision check on the RRC K1207i, one cycle.
// isolate() subtracts the gravity model from the measured joint torques; the collision detector
// compares each joint's residual with its threshold (thesis Table 6-4) and names the joints that
// fired. A bad sample is a fault: stop, never "ok".
#include <cstdio>
#include <limits>

#include <forcesense/forcesense.hpp>

namespace fs = forcesense;
using Arm = fs::Chain<fs::robots::RrcK1207i>;

int main() {
  const fs::JointTorqueSensors<Arm> sensors;  // one torque sensor per joint
  fs::ChainState<Arm> state{Arm{}};           // per-cycle workspace, preallocated
  const fs::Payload payload{};                // no tool on the last link
  const Arm::JointVector bias = Arm::JointVector::Zero();
  const Arm::JointVector still = Arm::JointVector::Zero();  // commanded q̇, q̈

  // Thresholds, thesis Table 6-4 [in·lbf]; joint 7 was not used (+Inf: not monitored).
  fs::CollisionConfig<Arm::JointVector> config;
  config.threshold << 200, 100, 60, 90, 10, 10, std::numeric_limits<double>::infinity();
  config.threshold = config.threshold.unaryExpr([](double t) { return fs::units::from_inlbf(t); });
  auto detector = fs::CollisionDetector<fs::JointTorqueSensors<Arm>>::make(config);
  if (!detector) {
    std::puts(detector.error().what().c_str());
    return 1;
  }

  Arm::JointVector q;  // the thesis' calibration pose for joints 2, 4, 6 [deg]
  q << 0, 90, 0, -90, 0, 0, 0;
  q = q.unaryExpr([](double a) { return fs::units::from_deg(a); });
  (void)state.update(q);  // a non-finite q makes the verdict sensor_fault

  // Stand-in for the sensors: gravity plus a 30 N push on link 5, 0.1 m out along its z axis.
  fs::SensorSample<Arm::JointVector> sample;
  sample.value = sensors.internal(state, payload) +
                 sensors.contact_map(state, 5, fs::Vector3(0.0, 0.0, 0.1)) * fs::Vector3(0, 30, 0);

  // The cycle: isolate the external torques, then the band test.
  const auto external = fs::isolate(sensors, state, sample, payload, bias);
  const auto d = detector->update(sensors, state, external, sample.stamp, payload, still, still);
  std::printf("verdict %s; worst joint %d at %.2f x its threshold\n",
              fs::to_string(d.verdict).data(), d.worst + 1, d.ratio);
  return d.verdict == fs::Verdict::collision ? 0 : 1;  // this push must be detected
}
