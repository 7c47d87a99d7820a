// dh_transform and the folded fast path of ChainState::update against the plain 4x4 product
// RotX(alpha) TransX(a) RotZ(theta) TransZ(d) (Craig eq. 3.6), built element by element in
// tests/support/chain_reference.hpp.
#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include <forcesense/chain.hpp>
#include <forcesense/robots.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

// Rounding of a dozen products of unit-norm matrices and lengths below 1.5 m: 1e-12 is a
// thousand times the double epsilon scale and far below any modelling error.
constexpr double tol = 1e-12;

double max_abs_diff(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

template <class ChainT>
void check_fast_path_matches_product(std::mt19937& rng) {
  ChainT chain;
  chain.T_flange_tool = ft::random_pose(rng, 0.2);
  fs::ChainState<ChainT> state(chain);
  for (int trial = 0; trial < 50; ++trial) {
    const auto q = ft::random_q<ChainT>(rng);
    REQUIRE(state.update(q));
    const auto ref = ft::reference_poses<ChainT>(q, chain.T_flange_tool);
    for (int b = 0; b < ChainT::body_count; ++b) {
      INFO(ChainT::RobotType::name << " body " << b);
      CHECK(max_abs_diff(state.T_base_body(b).matrix(), ref[static_cast<std::size_t>(b)]) < tol);
    }
  }
}

}  // namespace

TEST_CASE("dh_transform equals the plain product RotX TransX RotZ TransZ", "[chain][dh]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> angle(-4.0, 4.0);
  std::uniform_real_distribution<double> length(-0.5, 0.5);
  for (int trial = 0; trial < 200; ++trial) {
    const fs::JointType type = trial % 2 == 0 ? fs::JointType::revolute : fs::JointType::prismatic;
    const fs::DhLink link{angle(rng), length(rng), length(rng), angle(rng), type};
    const double q = type == fs::JointType::revolute ? angle(rng) : length(rng);
    CHECK(max_abs_diff(fs::dh_transform(link, q).matrix(), ft::reference_dh(link, q)) < tol);
  }
}

TEST_CASE("a revolute row at a quarter turn maps the axes as worked out by hand", "[chain][dh]") {
  // alpha = -90 deg, a = 0.1, d = 0.2, theta = 90 deg. By hand: RotZ(90) sends x->y, y->-x;
  // RotX(-90) sends y->-z, z->y, x->x. So x_i = -z, y_i = -x, z_i = y.
  const fs::DhLink link{-std::numbers::pi / 2, 0.1, 0.2, 0.0};
  const fs::Isometry3 T = fs::dh_transform(link, std::numbers::pi / 2);
  const fs::Vector3 x = T.linear().col(0);
  const fs::Vector3 y = T.linear().col(1);
  const fs::Vector3 z = T.linear().col(2);
  CHECK(x.isApprox(fs::Vector3(0, 0, -1), 1e-12));
  CHECK(y.isApprox(fs::Vector3(-1, 0, 0), 1e-12));
  CHECK(z.isApprox(fs::Vector3(0, 1, 0), 1e-12));
  // origin: a along x_{i-1}, then d along z_i = +y_{i-1}.
  CHECK(T.translation().isApprox(fs::Vector3(0.1, 0.2, 0.0), 1e-12));
}

TEST_CASE("a prismatic row moves its origin along z_i by q", "[chain][dh]") {
  const fs::DhLink link{0.3, 0.1, 0.05, 0.4, fs::JointType::prismatic};
  const fs::Isometry3 T0 = fs::dh_transform(link, 0.0);
  const fs::Isometry3 T1 = fs::dh_transform(link, 0.25);
  CHECK(T0.linear().isApprox(T1.linear(), 1e-15));
  const fs::Vector3 shift = T1.translation() - T0.translation();
  CHECK_THAT(shift.dot(T0.linear().col(2)), WithinAbs(0.25, 1e-14));
  CHECK_THAT(shift.norm(), WithinAbs(0.25, 1e-14));
}

TEST_CASE("the folded update equals the plain 4x4 product for every robot and body",
          "[chain][dh][state]") {
  std::mt19937 rng(Catch::rngSeed());
  check_fast_path_matches_product<fs::Chain<fs::robots::RrcK1207i>>(rng);
  check_fast_path_matches_product<fs::Chain<fs::robots::SchunkLwa3>>(rng);
  check_fast_path_matches_product<fs::Chain<fs::robots::FrankaPanda>>(rng);
  check_fast_path_matches_product<fs::Chain<fs::robots::BarrettBh8Finger<1>>>(rng);
  check_fast_path_matches_product<fs::Chain<fs::robots::BarrettBh8Finger<2>>>(rng);
  check_fast_path_matches_product<fs::Chain<fs::robots::BarrettBh8Finger<3>>>(rng);
  check_fast_path_matches_product<fs::Chain<ft::Planar2>>(rng);
  check_fast_path_matches_product<fs::Chain<ft::MixedChain>>(rng);
}

TEST_CASE("constant D-H angles fold to exact values and general ones match std::sin/cos",
          "[chain][dh][detail]") {
  using fs::detail::AngleKind;
  using fs::detail::classify_angle;
  constexpr double pi = std::numbers::pi;
  static_assert(classify_angle(0.0) == AngleKind::zero);
  static_assert(classify_angle(fs::units::from_deg(90.0)) == AngleKind::plus_half_pi);
  static_assert(classify_angle(fs::units::from_deg(-90.0)) == AngleKind::minus_half_pi);
  static_assert(classify_angle(fs::units::from_deg(270.0)) == AngleKind::minus_half_pi);
  static_assert(classify_angle(fs::units::from_deg(180.0)) == AngleKind::pi);
  static_assert(classify_angle(fs::units::from_deg(-180.0)) == AngleKind::pi);
  static_assert(classify_angle(fs::units::from_deg(42.0)) == AngleKind::general);
  static_assert(fs::detail::exact_cos(pi / 2) == 0.0 && fs::detail::exact_sin(pi / 2) == 1.0);
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double x = u(rng);
    CHECK_THAT(fs::detail::constexpr_sin(x), WithinAbs(std::sin(x), 1e-14));
    CHECK_THAT(fs::detail::constexpr_cos(x), WithinAbs(std::cos(x), 1e-14));
  }
}

TEST_CASE("the batched joint sine and cosine match std::sin and std::cos to two ulps",
          "[chain][dh][detail]") {
  // fdlibm kernels: within a few ulp; 4.5e-16 absolute is two ulps at magnitude 1.
  std::mt19937 rng(Catch::rngSeed());
  const double range = GENERATE(0.1, 3.5, 40.0, 1e5, 1e7);  // 1e7 takes the std:: fallback
  std::uniform_real_distribution<double> u(-range, range);
  for (int trial = 0; trial < 2000; ++trial) {
    std::array<double, 8> x;
    for (auto& v : x) {
      v = u(rng);
    }
    // Points next to multiples of pi/2, where the reduction cancels most digits.
    x[0] = std::nearbyint(x[0] / (std::numbers::pi / 2)) * (std::numbers::pi / 2) + 1e-9;
    x[1] = 0.0;
    std::array<double, 8> s;
    std::array<double, 8> c;
    fs::detail::sincos_array(x, s, c);
    for (std::size_t i = 0; i < x.size(); ++i) {
      INFO("x = " << x[i]);
      CHECK_THAT(s[i], WithinAbs(std::sin(x[i]), 4.5e-16));
      CHECK_THAT(c[i], WithinAbs(std::cos(x[i]), 4.5e-16));
    }
  }
}
