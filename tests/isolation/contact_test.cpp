// Contact points from a wrist wrench: exact recovery on a plane, a sphere and a cylinder for
// random points and inward forces (the wrench built as f and r x f, an independent closed form),
// the entering root chosen, "no contact" below the threshold, faults, and the Monte-Carlo of a
// 10 N push on a 10 mm sphere with the ATI Gamma's noise (median error < 1 mm).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <forcesense/isolation/contact.hpp>

#include "support/budget.hpp"
#include "support/catch.hpp"
#include "support/chain_samples.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// A force of magnitude `mag` pushing into a surface of outward normal `n`, within 60 degrees
// of -n.
fs::Vector3 inward_force(std::mt19937& rng, const fs::Vector3& n, double mag) {
  fs::Vector3 t = ft::random_unit_vector(rng);
  t = (t - t.dot(n) * n).normalized();
  const double a = std::uniform_real_distribution<double>(0.0, std::numbers::pi / 3.0)(rng);
  return mag * (-std::cos(a) * n + std::sin(a) * t);
}

fs::Wrench wrench_at(const fs::Vector3& r, const fs::Vector3& f) {
  return {f, r.cross(f)};
}

}  // namespace

TEST_CASE("the line of action passes through the contact point, nearest point orthogonal",
          "[isolation][contact]") {
  std::mt19937 rng(41);
  for (int k = 0; k < 100; ++k) {
    const fs::Vector3 r = ft::random_point(rng, 0.2);
    const fs::Vector3 f = 5.0 * ft::random_unit_vector(rng);
    const auto line = fs::line_of_action(wrench_at(r, f), 0.5);
    REQUIRE(line.ok());
    CHECK(std::abs(line.point.dot(line.direction)) < 1e-12);
    CHECK((line.point - (r - r.dot(line.direction) * line.direction)).norm() < 1e-12);
    CHECK(std::abs(line.moment_residual) < 1e-12);
    CHECK(std::abs(line.force - 5.0) < 1e-12);
  }
}

TEST_CASE("contact points are exact without noise on a plane, a sphere and a cylinder",
          "[isolation][contact]") {
  std::mt19937 rng(42);
  for (int k = 0; k < 200; ++k) {
    const fs::Vector3 c = ft::random_point(rng, 0.1) + fs::Vector3(0.0, 0.0, 0.15);
    {
      const fs::SphereSurface sphere{c, 0.01};
      const fs::Vector3 n = ft::random_unit_vector(rng);
      const fs::Vector3 p = c + 0.01 * n;
      const auto cp = fs::contact_point(wrench_at(p, inward_force(rng, n, 10.0)), sphere, 0.5);
      REQUIRE(cp.ok());
      CHECK((cp.point - p).norm() < 1e-9);
      CHECK((cp.normal - n).norm() < 1e-9);
    }
    {
      const fs::Vector3 n = ft::random_unit_vector(rng);
      const fs::PlaneSurface plane{c, n};
      fs::Vector3 t = ft::random_unit_vector(rng);
      const fs::Vector3 p = c + 0.02 * (t - t.dot(n) * n);
      const auto cp = fs::contact_point(wrench_at(p, inward_force(rng, n, 10.0)), plane, 0.5);
      REQUIRE(cp.ok());
      CHECK((cp.point - p).norm() < 1e-9);
    }
    {
      const fs::Vector3 d = ft::random_unit_vector(rng);
      const fs::CylinderSurface cyl{c, d, 0.008, 0.05};
      fs::Vector3 radial = ft::random_unit_vector(rng);
      radial = (radial - radial.dot(d) * d).normalized();
      const double along = std::uniform_real_distribution<double>(-0.04, 0.04)(rng);
      const fs::Vector3 p = c + along * d + 0.008 * radial;
      const auto cp = fs::contact_point(wrench_at(p, inward_force(rng, radial, 10.0)), cyl, 0.5);
      REQUIRE(cp.ok());
      CHECK((cp.point - p).norm() < 1e-9);
      CHECK((cp.normal - radial).norm() < 1e-9);
    }
  }
}

TEST_CASE("the contact is the root where the force pushes into the surface",
          "[isolation][contact]") {
  // A push along -z at the top of a sphere: the line also leaves through the bottom, where the
  // same force would pull the surface outward.
  const fs::SphereSurface sphere{fs::Vector3(0.0, 0.0, 0.1), 0.01};
  const fs::Vector3 top(0.0, 0.0, 0.11);
  const auto cp = fs::contact_point(wrench_at(top, fs::Vector3(0.0, 0.0, -10.0)), sphere, 0.5);
  REQUIRE(cp.ok());
  CHECK((cp.point - top).norm() < 1e-12);
  // The reverse force (pulling up) enters at the bottom.
  const auto up = fs::contact_point(wrench_at(top, fs::Vector3(0.0, 0.0, 10.0)), sphere, 0.5);
  REQUIRE(up.ok());
  CHECK((up.point - fs::Vector3(0.0, 0.0, 0.09)).norm() < 1e-12);
  // A plane cannot be pulled: a force out of its face is not a contact on it.
  const fs::PlaneSurface face{fs::Vector3(0.0, 0.0, 0.1), fs::Vector3::UnitZ()};
  const auto pull = fs::contact_point(
      wrench_at(fs::Vector3(0.0, 0.0, 0.1), fs::Vector3(0.0, 0.0, 10.0)), face, 0.5);
  CHECK_FALSE(pull.ok());
  CHECK(pull.health.has(fs::HealthFlag::invalid_input));
  CHECK(pull.point.array().isNaN().all());
}

TEST_CASE("below the threshold there is no contact, and bad input faults", "[isolation][contact]") {
  const fs::SphereSurface sphere{fs::Vector3(0.0, 0.0, 0.1), 0.01};
  const auto none = fs::contact_point(
      wrench_at(fs::Vector3(0.0, 0.0, 0.11), fs::Vector3(0.0, 0.0, -0.2)), sphere, 0.5);
  CHECK(none.health.ok());
  CHECK_FALSE(none.contact);
  CHECK_FALSE(none.ok());
  CHECK(none.point.array().isNaN().all());
  fs::Wrench bad{fs::Vector3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0),
                 fs::Vector3::Zero()};
  const auto f = fs::contact_point(bad, sphere, 0.5);
  CHECK(f.health.has(fs::HealthFlag::not_finite));
  CHECK(f.point.array().isNaN().all());
  // A line that misses the fingertip: the reading is not one push on it.
  const auto miss = fs::contact_point(
      wrench_at(fs::Vector3(0.05, 0.0, 0.1), fs::Vector3(0.0, 0.0, -10.0)), sphere, 0.5);
  CHECK(miss.health.has(fs::HealthFlag::invalid_input));
  CHECK(miss.point.array().isNaN().all());
  // Beyond the cylinder's end.
  const fs::CylinderSurface cyl{fs::Vector3(0.0, 0.0, 0.1), fs::Vector3::UnitZ(), 0.01, 0.02};
  const auto off = fs::contact_point(
      wrench_at(fs::Vector3(0.01, 0.0, 0.15), fs::Vector3(-10.0, 0.0, 0.0)), cyl, 0.5);
  CHECK(off.health.has(fs::HealthFlag::invalid_input));
  CHECK(fs::line_of_action(bad, 0.5).health.has(fs::HealthFlag::not_finite));
  CHECK(fs::line_of_action(fs::Wrench{}, -1.0).health.has(fs::HealthFlag::invalid_input));
}

TEST_CASE("huge finite readings give the exact line, or a fault when it overflows the double range",
          "[isolation][contact]") {
  // Found by the million-case property (tests/reliability): |f|^2 overflowed to +Inf and the line
  // came out ok with a zero direction, and f x n overflowed and put the point at Inf, read as ok.
  // (The property also found crossings lost to rounding, with normals of length 3 to 88 reported
  // ok: contact_from now refuses a normal off unit length.) Reference: the closed form in long
  // double (x86's 80-bit format reaches 1e4932).
  using LV = Eigen::Matrix<long double, 3, 1>;
  const auto check_exact = [](const fs::Wrench& w) {
    const auto line = fs::line_of_action(w, 1.0);
    REQUIRE(line.ok());
    const LV f = w.force.cast<long double>();
    const LV n = w.torque.cast<long double>();
    const LV p = f.cross(n) / f.squaredNorm();
    const LV u = f / f.norm();
    for (int i = 0; i < 3; ++i) {
      CHECK(std::abs(static_cast<long double>(line.point(i)) - p(i)) <=
            1e-12L * p.cwiseAbs().maxCoeff());
      CHECK(std::abs(static_cast<long double>(line.direction(i)) - u(i)) <= 1e-12L);
    }
  };
  check_exact({fs::Vector3(2.7e300, 20.7, -17.3), fs::Vector3(0.2, -1.6, -2.4)});
  check_exact({fs::Vector3(10.6, -20.9, -10.3), fs::Vector3(7.2e307, -4.8, -1.9)});
  // |f| itself beyond the largest double: no line can be given.
  const fs::Wrench beyond{fs::Vector3(-4.7e307, -14.2, 1.79e308), fs::Vector3(4.0, -0.3, -2.3)};
  const auto z = fs::line_of_action(beyond, 1.0);
  CHECK_FALSE(z.ok());
  CHECK(z.health.has(fs::HealthFlag::not_finite));
  CHECK(z.direction.array().isNaN().all());
  CHECK(z.point.array().isNaN().all());
  // A point beyond the double range (f x n / |f|^2 with a tiny force): a fault as well.
  const fs::Wrench tiny{fs::Vector3(1e-300, 0.0, 0.0), fs::Vector3(0.0, 1e10, 0.0)};
  CHECK(fs::line_of_action(tiny, 0.0).health.has(fs::HealthFlag::not_finite));
}

TEST_CASE("a 10 N push on a 10 mm sphere is located within 1 mm (median) with Gamma noise",
          "[isolation][contact][montecarlo]") {
  std::mt19937 rng(20261215U);
  std::normal_distribution<double> nf(0.0, 0.05);
  std::normal_distribution<double> nt(0.0, 0.002);
  // Fingertip 120 mm beyond the sensor origin.
  const fs::SphereSurface sphere{fs::Vector3(0.0, 0.01, 0.12), 0.01};
  constexpr int trials = forcesense::test::trials(4000, 500);
  std::vector<double> err;
  int refused = 0;
  for (int k = 0; k < trials; ++k) {
    const fs::Vector3 n = ft::random_unit_vector(rng);
    const fs::Vector3 p = sphere.centre + sphere.radius * n;
    fs::Wrench w = wrench_at(p, inward_force(rng, n, 10.0));
    w.force += fs::Vector3(nf(rng), nf(rng), nf(rng));
    w.torque += fs::Vector3(nt(rng), nt(rng), nt(rng));
    const auto cp = fs::contact_point(w, sphere, 1.0);
    if (!cp.ok()) {
      ++refused;
      err.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    err.push_back((cp.point - p).norm());
  }
  std::nth_element(err.begin(), err.begin() + trials / 2, err.end());
  const double median = err[trials / 2];
  WARN("10 N on a 10 mm sphere, Gamma noise: median point error "
       << median * 1e3 << " mm over " << trials << " trials, " << refused << " refused");
  CHECK(median < 1e-3);
}
