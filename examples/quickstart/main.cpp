// The README's usage example: a guarded contact check with forcesense's core types.
// A wrist sensor reads a wrench in its own frame; we move it to the fingertip, convert the
// thesis' 4 lbf safety limit once at the edge, and decide.
#include <cstdio>

#include <forcesense/forcesense.hpp>

int main() {
  namespace fs = forcesense;
  using namespace fs::units::literals;

  // Fingertip 76 mm beyond the sensor along its z axis (the Barrett palm height).
  fs::Isometry3 T_tip_sensor = fs::Isometry3::Identity();
  T_tip_sensor.translation() = fs::Vector3(0.0, 0.0, -76.0_mm);

  const fs::Wrench w_sensor{fs::Vector3(0.0, 2.0_lbf, 5.0_lbf), fs::Vector3::Zero()};
  if (!w_sensor.all_finite()) {
    std::puts("sensor fault: stop");
    return 1;
  }
  const fs::Wrench w_tip = fs::transform_wrench(T_tip_sensor, w_sensor);
  const double limit = 4.0_lbf;  // thesis: stop when a contact force passes 4 lbf
  const bool stop = w_tip.force.norm() > limit;
  std::printf("contact force %.2f N (limit %.2f N), moment at tip %.3f N m: %s\n",
              w_tip.force.norm(), limit, w_tip.torque.norm(), stop ? "stop" : "ok");
  return stop ? 0 : 1;  // this sample is over the limit: the check must say stop
}
