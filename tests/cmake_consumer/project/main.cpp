// Uses the umbrella header and a few core types; exits non-zero if anything is off.
#include <cmath>
#include <cstdio>

#include <forcesense/forcesense.hpp>

int main() {
  namespace fs = forcesense;
  const fs::Wrench w{fs::Vector3(0.0, 0.0, -fs::units::from_lbf(1.0)), fs::Vector3::Zero()};
  fs::Isometry3 T_a_b = fs::Isometry3::Identity();
  T_a_b.translation() = fs::Vector3(fs::units::from_in(1.0), 0.0, 0.0);
  const fs::Wrench w_a = fs::transform_wrench(T_a_b, w);
  // 1 lbf down at 1 in along x: a moment of +1 in·lbf about y.
  const double expected = fs::units::from_inlbf(1.0);
  if (std::abs(w_a.torque.y() - expected) > 1e-12) {
    std::printf("consumer: moment %.17g, expected %.17g\n", w_a.torque.y(), expected);
    return 1;
  }
  std::printf("consumer: forcesense works (moment %.6f N m)\n", w_a.torque.y());
  return 0;
}
