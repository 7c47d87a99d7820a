// Uses the umbrella header, a few core types and one setup function (a plane fit: header-only,
// or from forcesense::setup when the consumer links it); exits non-zero if anything is off.
#include <array>
#include <cmath>
#include <cstdio>

#include <forcesense/forcesense.hpp>

// Linking forcesense::setup must switch the headers to its compiled instantiations; then the
// plane fit below links only if the library holds the one it declares extern.
#if defined(FORCESENSE_CONSUMER_COMPILED) == FORCESENSE_SETUP_HEADER_ONLY
#error "FORCESENSE_SETUP_HEADER_ONLY does not match how the consumer links forcesense"
#endif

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
  const std::array<Eigen::Vector3d, 4> touches{
      Eigen::Vector3d(0.0, 0.0, 0.5), Eigen::Vector3d(0.1, 0.0, 0.5),
      Eigen::Vector3d(0.0, 0.1, 0.5), Eigen::Vector3d(0.1, 0.1, 0.5)};
  const auto plane = fs::fit_plane(touches);
  if (!plane || std::abs(std::abs(plane->normal.z()) - 1.0) > 1e-12 ||
      std::abs(plane->point.z() - 0.5) > 1e-12) {
    std::printf("consumer: plane fit failed\n");
    return 1;
  }
  std::printf("consumer: forcesense works (moment %.6f N m)\n", w_a.torque.y());
  return 0;
}
