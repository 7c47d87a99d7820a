// Barrett Hand fingers against the manual's D-H table (BH8-262 manual section 9.5, Table 9),
// evaluated here as plain 4x4 products with the manual's own theta_1 = r_k Th_k1 - (pi/2) j_k,
// so the rewritten finger-1 spread row is checked against the original.
#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include <forcesense/chain.hpp>
#include <forcesense/robots/barrett_bh8.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

using forcesense::test::deg;
// robots/barrett_bh8.md [m]
constexpr double aw = 0.025;
constexpr double a1 = 0.050;
constexpr double a2 = 0.070;
constexpr double a3 = 0.050;
constexpr double d3 = 0.0095;
constexpr double dw = 0.076;
constexpr double phi3 = 42.0 * deg;

// Manual frames W->1, W->2, W->3, W->tip for finger k at spread th1, inner th2, outer th3.
std::array<ft::Matrix4, 4> manual_frames(int k, double th1, double th2, double th3) {
  const double r = k == 1 ? -1.0 : (k == 2 ? 1.0 : 0.0);
  const double j = k == 3 ? -1.0 : 1.0;
  const double pi = std::numbers::pi;
  std::array<ft::Matrix4, 4> T;
  T[0] = ft::trans_x(r * aw) * ft::rot_z(r * th1 - pi / 2 * j) * ft::trans_z(dw);
  T[1] = T[0] * ft::rot_x(pi / 2) * ft::trans_x(a1) * ft::rot_z(th2);
  T[2] = T[1] * ft::trans_x(a2) * ft::rot_z(th3 + phi3);
  T[3] = T[2] * ft::rot_x(-pi / 2) * ft::trans_x(a3) * ft::trans_z(d3);
  return T;
}

double diff(const fs::Isometry3& a, const ft::Matrix4& b) {
  return (a.matrix() - b).cwiseAbs().maxCoeff();
}

}  // namespace

TEST_CASE("fingers 1 and 2 reproduce the manual's frames for any spread and flexure",
          "[robots][barrett_bh8]") {
  std::mt19937 rng(Catch::rngSeed());
  using F1 = fs::Chain<fs::robots::BarrettBh8Finger<1>>;
  using F2 = fs::Chain<fs::robots::BarrettBh8Finger<2>>;
  fs::ChainState<F1> s1;
  fs::ChainState<F2> s2;
  for (int trial = 0; trial < 50; ++trial) {
    const auto q = ft::random_q<F1>(rng);
    REQUIRE(s1.update(q));
    REQUIRE(s2.update(q));
    const auto m1 = manual_frames(1, q[0], q[1], q[2]);
    const auto m2 = manual_frames(2, q[0], q[1], q[2]);
    // Finger 1's frame 1 is the manual's turned by pi about x1 (documented); the rest are equal.
    CHECK(diff(s1.T_base_body(1), m1[0] * ft::rot_x(std::numbers::pi)) < 1e-14);
    CHECK(diff(s1.T_base_body(2), m1[1]) < 1e-14);
    CHECK(diff(s1.T_base_body(3), m1[2]) < 1e-14);
    CHECK(diff(s1.T_base_body(F1::flange), m1[3]) < 1e-14);
    for (int b = 1; b <= 3; ++b) {
      CHECK(diff(s2.T_base_body(b), m2[static_cast<std::size_t>(b - 1)]) < 1e-14);
    }
    CHECK(diff(s2.T_base_body(F2::flange), m2[3]) < 1e-14);
    // F1 and F2 spread opposite each other: their tips mirror in the palm's y-z plane.
    const fs::Vector3 t1 = s1.T_base_body(F1::flange).translation();
    const fs::Vector3 t2 = s2.T_base_body(F2::flange).translation();
    CHECK_THAT(t1.x(), WithinAbs(-t2.x(), 1e-14));
    CHECK_THAT(t1.y(), WithinAbs(t2.y(), 1e-14));
    CHECK_THAT(t1.z(), WithinAbs(t2.z(), 1e-14));
  }
}

TEST_CASE("finger 3 has no spread joint and reproduces the manual's frames",
          "[robots][barrett_bh8]") {
  std::mt19937 rng(Catch::rngSeed());
  using F3 = fs::Chain<fs::robots::BarrettBh8Finger<3>>;
  static_assert(F3::dof == 2);
  fs::ChainState<F3> s;
  for (int trial = 0; trial < 50; ++trial) {
    const auto q = ft::random_q<F3>(rng);
    REQUIRE(s.update(q));
    const auto m = manual_frames(3, 0.0, q[0], q[1]);
    CHECK(diff(s.T_base_body(1), m[1]) < 1e-14);
    CHECK(diff(s.T_base_body(2), m[2]) < 1e-14);
    CHECK(diff(s.T_base_body(F3::flange), m[3]) < 1e-14);
  }
  // Straight finger (inner 0, outer 0) points along +y of the palm, opposite fingers 1 and 2 at
  // zero spread (which point along -y): knuckle at (0, a1, dw), the finger then bends by Phi3.
  REQUIRE(s.update(F3::JointVector::Zero()));
  CHECK((s.origin_base(1) - fs::Vector3(0.0, a1, dw)).norm() < 1e-15);
  CHECK_THAT((s.origin_base(2) - s.origin_base(1)).norm(), WithinAbs(a2, 1e-15));
}

TEST_CASE("Barrett limits follow manual Table 10", "[robots][barrett_bh8]") {
  using fs::robots::BarrettBh8Finger;
  for (const auto& lim :
       {BarrettBh8Finger<1>::limits[0], BarrettBh8Finger<2>::limits[0]}) {  // spread
    CHECK(lim.lower == 0.0);
    CHECK_THAT(lim.upper, WithinAbs(std::numbers::pi, 1e-15));
  }
  CHECK_THAT(BarrettBh8Finger<1>::limits[1].upper, WithinAbs(140.0 * deg, 1e-15));
  CHECK_THAT(BarrettBh8Finger<2>::limits[2].upper, WithinAbs(46.7 * deg, 1e-15));
  CHECK_THAT(BarrettBh8Finger<3>::limits[0].upper, WithinAbs(140.0 * deg, 1e-15));
  CHECK_THAT(BarrettBh8Finger<3>::limits[1].upper, WithinAbs(46.7 * deg, 1e-15));
}
