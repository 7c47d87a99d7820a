// TaxelSkin: the contact map gives the pressing force on the covering taxel (nearest within
// its radius) and zero elsewhere, checked against a brute-force search and normals moved by
// point_position; overlap, boundary and body rules; saturation; setup refusals.
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/contact_skin.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

namespace {

using forcesense::test::inf;
namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Arm = fs::Chain<fs::robots::RrcK1207i>;
using State = fs::ChainState<Arm>;
constexpr int taxel_count = 16;
using Skin = fs::TaxelSkin<Arm, taxel_count>;

fs::Vector3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  fs::Vector3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

std::array<fs::Taxel, taxel_count> random_taxels(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::uniform_real_distribution<double> area(1e-4, 4e-4);  // 1 to 4 cm^2
  const std::array<int, 4> bodies{3, 5, Arm::dof, Arm::tool};
  std::array<fs::Taxel, taxel_count> t{};
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i].body = bodies[i % bodies.size()];
    t[i].position = fs::Vector3(u(rng), u(rng), u(rng));
    t[i].normal = 2.5 * random_unit(rng);  // not unit: make() normalises
    t[i].area = area(rng);
  }
  return t;
}

// Reference: the nearest taxel on the body whose centre is within sqrt(area / pi) of the point.
int brute_force_cover(const std::array<fs::Taxel, taxel_count>& taxels,
                      int body,
                      const fs::Vector3& p) {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < taxel_count; ++i) {
    const fs::Taxel& t = taxels[static_cast<std::size_t>(i)];
    const double d = (p - t.position).norm();
    if (t.body == body && d <= std::sqrt(t.area / std::numbers::pi) && d < best_d) {
      best = i;
      best_d = d;
    }
  }
  return best;
}

}  // namespace

TEST_CASE("skin contact map gives the pressing force on the covering taxel and zero elsewhere",
          "[sensors][contact_skin][property]") {
  std::mt19937 rng(Catch::rngSeed());
  const auto taxels = random_taxels(rng);
  auto skin = Skin::make(taxels, 100.0);
  REQUIRE(skin.has_value());
  std::uniform_real_distribution<double> qd(-std::numbers::pi, std::numbers::pi);
  std::uniform_int_distribution<int> pick(0, taxel_count - 1);
  std::uniform_real_distribution<double> frac(0.0, 3.0);
  std::normal_distribution<double> force(0.0, 20.0);
  int covered = 0;
  int uncovered = 0;
  for (int trial = 0; trial < 400; ++trial) {
    State s;
    Arm::JointVector q;
    for (Eigen::Index i = 0; i < Arm::dof; ++i) {
      q(i) = qd(rng);
    }
    REQUIRE(s.update(q));
    const fs::Taxel& near = taxels[static_cast<std::size_t>(pick(rng))];
    const double r = std::sqrt(near.area / std::numbers::pi);
    const fs::Vector3 p = near.position + frac(rng) * r * random_unit(rng);
    const int body = trial % 5 == 0 ? 4 : near.body;  // sometimes a body without taxels
    const fs::Vector3 f(force(rng), force(rng), force(rng));
    const Skin::Measurement reading = skin->contact_map(s, body, p) * f;
    const int i = brute_force_cover(taxels, body, p);
    CHECK(skin->covering_taxel(body, p) == i);
    Skin::Measurement expected = Skin::Measurement::Zero();
    if (i >= 0) {
      ++covered;
      const fs::Taxel& t = taxels[static_cast<std::size_t>(i)];
      // Outward normal in base axes, independently: the difference of two body points.
      const fs::Vector3 n_base = fs::point_position(s, t.body, t.position + t.normal.normalized()) -
                                 fs::point_position(s, t.body, t.position);
      expected(i) = -n_base.dot(f);
    } else {
      ++uncovered;
    }
    CHECK_THAT((reading - expected).norm(), WithinAbs(0.0, 1e-12 * (1.0 + f.norm())));
  }
  CHECK(covered > 50);
  CHECK(uncovered > 50);
}

TEST_CASE("a force pushing into a taxel reads positive, one pulling reads negative",
          "[sensors][contact_skin]") {
  std::array<fs::Taxel, 1> one{};
  one[0] = {Arm::tool, fs::Vector3(0.0, 0.0, 0.05), fs::Vector3(0.0, 0.0, 1.0), 1e-4};
  auto skin = fs::TaxelSkin<Arm, 1>::make(one);
  REQUIRE(skin.has_value());
  State s;
  REQUIRE(s.update(Arm::JointVector::Zero()));
  const fs::Vector3 n_base = s.T_base_body(Arm::tool).linear() * fs::Vector3::UnitZ();
  const auto map = skin->contact_map(s, Arm::tool, fs::Vector3(0.001, 0.0, 0.05));
  CHECK_THAT((map * (-5.0 * n_base))(0), WithinAbs(5.0, 1e-12));
  CHECK_THAT((map * (2.0 * n_base))(0), WithinAbs(-2.0, 1e-12));
  // A tangential force presses nothing.
  CHECK_THAT((map * n_base.unitOrthogonal())(0), WithinAbs(0.0, 1e-12));
}

TEST_CASE(
    "covering rule: radius boundary, nearest of overlapping taxels, ties to the lower "
    "index, other bodies never",
    "[sensors][contact_skin]") {
  // Two 1 cm^2 taxels on link 5, 5 mm apart along x (radius sqrt(1e-4 / pi) = 5.64 mm: they
  // overlap), and a third on link 6 at the same place as the first.
  const double area = 1e-4;
  const double r = std::sqrt(area / std::numbers::pi);
  std::array<fs::Taxel, 3> t{};
  t[0] = {5, fs::Vector3(0.0, 0.0, 0.0), fs::Vector3::UnitX(), area};
  t[1] = {5, fs::Vector3(0.005, 0.0, 0.0), fs::Vector3::UnitX(), area};
  t[2] = {6, fs::Vector3(0.0, 0.0, 0.0), fs::Vector3::UnitY(), area};
  auto skin = fs::TaxelSkin<Arm, 3>::make(t);
  REQUIRE(skin.has_value());
  CHECK_THAT(skin->radius(0), WithinAbs(r, 1e-15));
  CHECK(skin->covering_taxel(5, fs::Vector3(0.001, 0.0, 0.0)) == 0);
  CHECK(skin->covering_taxel(5, fs::Vector3(0.004, 0.0, 0.0)) == 1);
  CHECK(skin->covering_taxel(5, fs::Vector3(0.0025, 0.0, 0.0)) == 0);  // tie: lower index
  CHECK(skin->covering_taxel(5, fs::Vector3(0.0, 0.999999 * r, 0.0)) == 0);
  CHECK(skin->covering_taxel(5, fs::Vector3(0.0, 0.0, -1.000001 * r)) == -1);
  CHECK(skin->covering_taxel(6, fs::Vector3(0.001, 0.0, 0.0)) == 2);
  CHECK(skin->covering_taxel(7, fs::Vector3(0.001, 0.0, 0.0)) == -1);
  CHECK(skin->covering_taxel(5, fs::Vector3(std::nan(""), 0.0, 0.0)) == -1);
}

TEST_CASE("skin internal() is zero, and NaN for an invalid state", "[sensors][contact_skin]") {
  std::mt19937 rng(Catch::rngSeed());
  auto skin = Skin::make(random_taxels(rng));
  REQUIRE(skin.has_value());
  State s;
  REQUIRE(s.update(Arm::JointVector::Constant(0.3)));
  CHECK(skin->internal(s, fs::Payload{2.0, fs::Vector3(0.0, 0.0, 0.1)}).isZero(0.0));
  Arm::JointVector q = Arm::JointVector::Zero();
  q(6) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(s.update(q));
  CHECK(skin->internal(s, fs::Payload{}).array().isNaN().all());
  CHECK(skin->contact_map(s, 3, fs::Vector3::Zero()).array().isNaN().all());
}

TEST_CASE("a NaN/Inf payload or contact point makes skin predictions NaN, not a zero map",
          "[sensors][contact_skin]") {
  std::mt19937 rng(Catch::rngSeed());
  auto skin = Skin::make(random_taxels(rng));
  REQUIRE(skin.has_value());
  State s;
  REQUIRE(s.update(Arm::JointVector::Constant(0.3)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(skin->internal(s, fs::Payload{nan, fs::Vector3::Zero()}).array().isNaN().all());
  CHECK(skin->internal(s, fs::Payload{1.0, fs::Vector3(inf, 0.0, 0.0)}).array().isNaN().all());
  CHECK(skin->contact_map(s, 3, fs::Vector3(nan, 0.0, 0.0)).array().isNaN().all());
  CHECK(skin->contact_map(s, 3, fs::Vector3(0.0, 0.0, -inf)).array().isNaN().all());
}

TEST_CASE("skin check() flags saturated and non-finite taxels", "[sensors][contact_skin]") {
  std::mt19937 rng(Catch::rngSeed());
  auto skin = Skin::make(random_taxels(rng), 20.0);
  REQUIRE(skin.has_value());
  Skin::Sample sample;
  sample.stamp = 3.0;
  sample.value.setConstant(19.9);
  CHECK(skin->check(sample).ok());
  sample.value(11) = 20.0;
  CHECK(skin->check(sample).has(fs::HealthFlag::saturated));
  CHECK(skin->check(sample).component == 11);
  sample.value(11) = 1.0;
  sample.value(2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(skin->check(sample).has(fs::HealthFlag::not_finite));
  CHECK(skin->check(sample).component == 2);
}

TEST_CASE("skin make() normalises normals and refuses bad taxels with their index",
          "[sensors][contact_skin]") {
  std::mt19937 rng(Catch::rngSeed());
  auto taxels = random_taxels(rng);
  auto skin = Skin::make(taxels);
  REQUIRE(skin.has_value());
  for (int i = 0; i < taxel_count; ++i) {
    CHECK_THAT(skin->taxel(i).normal.norm(), WithinAbs(1.0, 1e-15));
  }
  SECTION("zero normal") {
    taxels[4].normal.setZero();
    auto bad = Skin::make(taxels);
    REQUIRE_FALSE(bad.has_value());
    CHECK(bad.error().message.find("taxel 4") != std::string::npos);
  }
  SECTION("zero area") {
    taxels[7].area = 0.0;
    CHECK(Skin::make(taxels).code() == fs::Errc::invalid_argument);
  }
  SECTION("body off the chain") {
    taxels[0].body = Arm::tool + 1;
    CHECK(Skin::make(taxels).code() == fs::Errc::invalid_argument);
  }
  SECTION("NaN position") {
    taxels[9].position.y() = std::numeric_limits<double>::quiet_NaN();
    CHECK(Skin::make(taxels).code() == fs::Errc::not_finite);
  }
  SECTION("zero range") {
    CHECK(Skin::make(taxels, 0.0).code() == fs::Errc::invalid_argument);
  }
}
