// contact_forces(): the Barrett hand's three fingertip forces from one wrist wrench (eq. 5-27),
// against synthetic ground truth (exact and with noise), the solvability check on contacts that
// cannot be told apart, the two-fingertip torque balance of eq. 6-11, and the fault paths.
// The sensor frame is taken as the palm frame W here (an assumption of these tests: the hand's
// mounting offset only moves the points).
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/isolation/multi_contact.hpp>
#include <forcesense/robots/barrett_bh8.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

using forcesense::test::deg;
using forcesense::test::kNaN;

/// Fingertip positions in the palm frame for a spread and one flexure for all fingers.
std::array<fs::Vector3, 3> fingertips(double spread, double inner) {
  using F1 = fs::Chain<fs::robots::BarrettBh8Finger<1>>;
  using F2 = fs::Chain<fs::robots::BarrettBh8Finger<2>>;
  using F3 = fs::Chain<fs::robots::BarrettBh8Finger<3>>;
  fs::ChainState<F1> s1;
  fs::ChainState<F2> s2;
  fs::ChainState<F3> s3;
  const double outer = inner / 3.0;  // the outer joint follows a third of the inner one
  REQUIRE(s1.update(F1::JointVector(spread, inner, outer)));
  REQUIRE(s2.update(F2::JointVector(spread, inner, outer)));
  REQUIRE(s3.update(F3::JointVector(inner, outer)));
  return {s1.T_base_body(F1::flange).translation(), s2.T_base_body(F2::flange).translation(),
          s3.T_base_body(F3::flange).translation()};
}

/// Three fingertips pushing on a face in front of the palm: the tool feels -z at each.
fs::ContactSet<3> pushing_on_face(const std::array<fs::Vector3, 3>& tips) {
  fs::ContactSet<3> c;
  for (std::size_t k = 0; k < 3; ++k) {
    c.point[k] = tips[k];
    c.direction[k] = -fs::Vector3::UnitZ();
  }
  return c;
}

/// The wrist wrench of forces f_k along u_k at r_k, from first principles (sum of r x f).
template <int Count>
fs::Wrench wrench_of(const fs::ContactSet<Count>& c, const Eigen::Matrix<double, Count, 1>& f) {
  fs::Wrench w{fs::Vector3::Zero(), fs::Vector3::Zero()};
  for (int k = 0; k < Count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const fs::Vector3 fk = f(k) * c.direction[i];
    w.force += fk;
    w.torque += c.point[i].cross(fk);
  }
  return w;
}

const fs::Vector6 kSd = (fs::Vector6() << 0.1, 0.1, 0.2, 0.005, 0.005, 0.005).finished();

}  // namespace

TEST_CASE("contact_forces recovers the three Barrett fingertip forces exactly",
          "[isolation][multi_contact]") {
  for (const double spread : {30.0 * deg, 60.0 * deg, 90.0 * deg}) {
    const auto c = pushing_on_face(fingertips(spread, 40.0 * deg));
    const Eigen::Vector3d f(2.0, 3.5, 1.25);
    const auto r = fs::contact_forces(wrench_of(c, f), c, kSd);
    REQUIRE(r.ok());
    CHECK(r.trusted());
    CHECK(r.rank == 3);
    CHECK(r.condition >= 1.0);
    CHECK((r.magnitude - f).norm() <= 1e-9 * f.norm());
    CHECK(r.unexplained.norm() <= 1e-12);
    CHECK(r.chi_square <= 1e-12);
  }
}

TEST_CASE("contact_forces' covariance is honest under noise (Monte Carlo coverage)",
          "[isolation][multi_contact]") {
  const auto c = pushing_on_face(fingertips(60.0 * deg, 40.0 * deg));
  const Eigen::Vector3d f(2.0, 3.5, 1.25);
  const fs::Vector6 clean = wrench_of(c, f).to_vector_fn();
  std::mt19937 rng(41);
  constexpr int trials = 4000;
  int inside = 0;
  double chi_mean = 0.0;
  for (int t = 0; t < trials; ++t) {
    fs::Vector6 v = clean;
    for (int i = 0; i < 6; ++i) {
      v(i) += std::normal_distribution<double>(0.0, kSd(i))(rng);
    }
    const auto r = fs::contact_forces(fs::Wrench::from_vector_fn(v), c, kSd);
    REQUIRE(r.trusted());
    const Eigen::Vector3d e = r.magnitude - f;
    inside += e.dot(r.covariance.ldlt().solve(e)) <= 7.8147 ? 1 : 0;  // chi-square 3 dof, 95 %
    chi_mean += r.chi_square / trials;
  }
  const double cover = static_cast<double>(inside) / trials;
  CHECK(cover >= 0.935);
  CHECK(cover <= 0.965);
  // The unexplained part is chi-square with 6 - 3 degrees of freedom: mean 3.
  CHECK_THAT(chi_mean, WithinAbs(3.0, 0.25));
}

TEST_CASE("contact_forces flags contacts whose forces cannot be told apart",
          "[isolation][multi_contact]") {
  // Two contacts on one line of action: only their sum is seen.
  fs::ContactSet<2> line;
  line.point = {fs::Vector3(0.02, 0.01, 0.10), fs::Vector3(0.02, 0.01, 0.15)};
  line.direction = {-fs::Vector3::UnitZ(), -fs::Vector3::UnitZ()};
  const auto r = fs::contact_forces(wrench_of(line, Eigen::Vector2d(1.0, 2.0)), line, kSd);
  REQUIRE(r.ok());
  CHECK(r.near_singular);
  CHECK_FALSE(r.trusted());
  CHECK(r.rank == 1);
  CHECK(std::isinf(r.condition));
  CHECK(r.magnitude.allFinite());
  CHECK_THAT(r.magnitude.sum(), WithinRel(3.0, 1e-3));  // the sum is still right

  // Three fingertips on one line (collinear in the face's plane): three unknowns, rank 2.
  fs::ContactSet<3> collinear;
  collinear.point = {fs::Vector3(-0.05, 0.02, 0.1), fs::Vector3(0.0, 0.02, 0.1),
                     fs::Vector3(0.05, 0.02, 0.1)};
  collinear.direction = {-fs::Vector3::UnitZ(), -fs::Vector3::UnitZ(), -fs::Vector3::UnitZ()};
  const auto rc =
      fs::contact_forces(wrench_of(collinear, Eigen::Vector3d(1.0, 2.0, 3.0)), collinear, kSd);
  REQUIRE(rc.ok());
  CHECK(rc.near_singular);
  CHECK(rc.rank == 2);
  CHECK(rc.magnitude.allFinite());
  CHECK(rc.covariance.allFinite());

  // Nearly collinear: full rank but ill conditioned, above the caller's limit.
  collinear.point[1].y() += 1e-4;
  fs::WrenchEstimateOptions strict;
  strict.max_condition = 1e4;
  const auto rn = fs::contact_forces(wrench_of(collinear, Eigen::Vector3d(1.0, 2.0, 3.0)),
                                     collinear, kSd, strict);
  REQUIRE(rn.ok());
  CHECK(rn.rank == 3);
  CHECK(rn.condition > 1e4);
  CHECK(std::isfinite(rn.condition));
  CHECK(rn.near_singular);
}

TEST_CASE("the two-fingertip torque balance of eq. 6-11 is the wrist's moment about y",
          "[isolation][multi_contact]") {
  // Fingertip 3 centred (x = 0), fingertips 1 and 2 symmetric about the y-z plane.
  const auto tips = fingertips(60.0 * deg, 40.0 * deg);
  REQUIRE_THAT(tips[2].x(), WithinAbs(0.0, 1e-15));
  REQUIRE_THAT(tips[0].x(), WithinAbs(-tips[1].x(), 1e-15));
  const auto c = pushing_on_face(tips);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  for (int t = 0; t < 20; ++t) {
    // Forces the fingertips apply to the face, along +z; the tool feels their opposite.
    Eigen::Vector3d push;
    for (int k = 0; k < 3; ++k) {
      push(k) = u(rng);
    }
    const fs::Wrench w = wrench_of(c, push);
    const double r1x = tips[0].x();
    CHECK_THAT(w.torque.y(), WithinAbs(fs::two_fingertip_moment(r1x, push(0), push(1)), 1e-12));
    const auto d = fs::fingertip_force_difference(w, r1x);
    REQUIRE(d.ok());
    CHECK_THAT(d.value(0), WithinAbs(push(0) - push(1), 1e-9));
    // Square to the face (equal forces): no signal.
    CHECK_THAT(wrench_of(c, Eigen::Vector3d(push(0), push(0), push(2))).torque.y(),
               WithinAbs(0.0, 1e-12));
    // The three-contact solution agrees with the two-fingertip reading.
    const auto r = fs::contact_forces(w, c, kSd);
    REQUIRE(r.trusted());
    CHECK_THAT(r.magnitude(0) - r.magnitude(1), WithinAbs(d.value(0), 1e-9));
  }
}

TEST_CASE("contact_forces and fingertip_force_difference fail with NaN outputs on invalid input",
          "[isolation][multi_contact]") {
  const auto c = pushing_on_face(fingertips(60.0 * deg, 40.0 * deg));
  const fs::Wrench w = wrench_of(c, Eigen::Vector3d(1.0, 1.0, 1.0));
  const auto all_nan = [](const fs::ContactForces<3>& r) {
    return !r.ok() && !r.trusted() && r.magnitude.array().isNaN().all() &&
           r.covariance.array().isNaN().all() && r.unexplained.array().isNaN().all() &&
           std::isnan(r.chi_square) && std::isnan(r.condition) && r.rank == 0;
  };
  REQUIRE(fs::contact_forces(w, c, kSd).ok());
  fs::Wrench bad = w;
  bad.torque.x() = kNaN;
  auto r = fs::contact_forces(bad, c, kSd);
  CHECK(all_nan(r));
  CHECK(r.health.has(fs::HealthFlag::not_finite));
  auto cb = c;
  cb.point[1].z() = kNaN;
  CHECK(all_nan(fs::contact_forces(w, cb, kSd)));
  cb = c;
  cb.direction[2] = fs::Vector3(0.0, 0.0, -2.0);  // not a unit vector
  r = fs::contact_forces(w, cb, kSd);
  CHECK(all_nan(r));
  CHECK(r.health.has(fs::HealthFlag::invalid_input));
  for (const double sd : {0.0, -1.0, kNaN, std::numeric_limits<double>::infinity(), 1e-200}) {
    fs::Vector6 s = kSd;
    s(4) = sd;
    CHECK(all_nan(fs::contact_forces(w, c, s)));
  }
  fs::WrenchEstimateOptions o;
  o.damping = -1.0;
  CHECK(all_nan(fs::contact_forces(w, c, kSd, o)));

  for (const double r1x : {0.0, 1e-6, kNaN}) {
    const auto d = fs::fingertip_force_difference(w, r1x);
    CHECK_FALSE(d.ok());
    CHECK(std::isnan(d.value(0)));
    CHECK(d.health.has(fs::HealthFlag::invalid_input));
  }
  const auto d = fs::fingertip_force_difference(bad, 0.05);
  CHECK_FALSE(d.ok());
  CHECK(d.health.has(fs::HealthFlag::not_finite));
}
