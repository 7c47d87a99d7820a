// Fits of world/fitting.hpp against synthetic ground truth: exact recovery on noise-free data,
// recovery within the reported covariance on noisy data (coverage of the chi-square ellipsoid at
// a stated rate), hand calculations, independent reference algorithms (normal-equation Kåsa, a
// moment-matrix eigen-solution of the Pratt/Taubin/Hyper problems, the geometric cost's gradient,
// finite-difference Jacobians), weights, and every documented degenerate case.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <forcesense/world/fitting.hpp>

#include "support/catch.hpp"
#include "support/checks.hpp"
#include "support/numbers.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using Eigen::Vector2d;
using Eigen::Vector3d;
using forcesense::CircleFitOptions;
using forcesense::CircleMethod;
using forcesense::CirclePrior;
using forcesense::Errc;
using forcesense::FitOptions;
using forcesense::HingeSide;
using forcesense::OrderCriterion;
using forcesense::OrderReason;
using forcesense::PolynomialOptions;

namespace {

using forcesense::test::kNaN;

// Chi-square quantiles (Abramowitz and Stegun table 26.8): P(chi2_k <= q) = 0.95.
constexpr double kChi2_2dof_95 = 5.991;
constexpr double kChi2_95_3 = 7.815;
constexpr double kChi2_95_4 = 9.488;

// Coverage of a 95 % region over 1000 trials: binomial sd = sqrt(0.95 * 0.05 / 1000) = 0.0069;
// [0.92, 0.98] is more than 4 sd either side, so a correct covariance fails with p < 1e-4.
// With sigma estimated from the residuals the statistic is k·F(k, dof) rather than chi-square;
// with 60 points (dof >= 57) its 95 % chi-square region still holds >= 94 %, inside the band,
// whereas with ~20 points it would hold only ~91 %. Each coverage test checks sigma known and
// sigma estimated on the same data.
constexpr int kFitTrials = 1000;
constexpr double kCoverLow = 0.92;
constexpr double kCoverHigh = 0.98;

// Checks the coverage counts of (sigma known, sigma estimated) against the band.
void check_coverage(const std::array<int, 2>& inside) {
  const double known = inside[0] / static_cast<double>(kFitTrials);
  const double estimated = inside[1] / static_cast<double>(kFitTrials);
  INFO("coverage with sigma known " << known << ", estimated " << estimated);
  CHECK(known >= kCoverLow);
  CHECK(known <= kCoverHigh);
  CHECK(estimated >= kCoverLow);
  CHECK(estimated <= kCoverHigh);
}

using forcesense::test::check_contains;

Vector2d gauss2(std::mt19937& rng, double sd) {
  std::normal_distribution<double> n(0.0, sd);
  const double x = n(rng);
  return {x, n(rng)};
}

Vector3d gauss3(std::mt19937& rng, double sd) {
  std::normal_distribution<double> n(0.0, sd);
  const double x = n(rng);
  const double y = n(rng);
  return {x, y, n(rng)};
}

Vector3d random_unit(std::mt19937& rng) {
  return gauss3(rng, 1.0).normalized();
}

// Points on a circle: `n` equally spaced over `arc` [rad] from angle `a0`.
std::vector<Vector2d> arc_points(const Vector2d& c, double r, double a0, double arc, int n) {
  std::vector<Vector2d> p;
  for (int k = 0; k < n; ++k) {
    const double a = a0 + arc * static_cast<double>(k) / static_cast<double>(n - 1);
    p.emplace_back(c + r * Vector2d(std::cos(a), std::sin(a)));
  }
  return p;
}

double geometric_cost(const std::vector<Vector2d>& p, const Vector2d& c, double r) {
  double s = 0.0;
  for (const auto& q : p) {
    const double d = (q - c).norm() - r;
    s += d * d;
  }
  return s;
}

// Reference for the algebraic circle fits, independent of the library's centred, scaled SVD
// path: raw moment matrix M = (1/n) Σ [z x y 1]ᵀ[z x y 1] and the constraint matrix N of each
// method in raw (uncentred) coordinates (Al-Sharadqah and Chernov 2009, eq. 19-25); the answer is
// the eigenvector of M⁻¹N whose eigenvalue 1/η is the largest positive one (smallest positive η).
Eigen::Vector3d reference_algebraic(const std::vector<Vector2d>& p, CircleMethod method) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  double xm = 0.0;
  double ym = 0.0;
  double zm = 0.0;
  for (const auto& q : p) {
    const Eigen::Vector4d row(q.squaredNorm(), q.x(), q.y(), 1.0);
    M += row * row.transpose();
    xm += q.x();
    ym += q.y();
    zm += q.squaredNorm();
  }
  const double n = static_cast<double>(p.size());
  M /= n;
  xm /= n;
  ym /= n;
  zm /= n;
  Eigen::Matrix4d Np;  // Pratt: B² + C² - 4AD
  Np << 0, 0, 0, -2, 0, 1, 0, 0, 0, 0, 1, 0, -2, 0, 0, 0;
  Eigen::Matrix4d Nt;  // Taubin: mean squared gradient of the algebraic distance
  Nt << 4 * zm, 2 * xm, 2 * ym, 0, 2 * xm, 1, 0, 0, 2 * ym, 0, 1, 0, 0, 0, 0, 0;
  const Eigen::Matrix4d N = method == CircleMethod::pratt    ? Np
                            : method == CircleMethod::taubin ? Nt
                                                             : Eigen::Matrix4d(2.0 * Nt - Np);
  const Eigen::EigenSolver<Eigen::Matrix4d> es(M.inverse() * N);
  Eigen::Index best = -1;
  for (Eigen::Index k = 0; k < 4; ++k) {
    const auto mu = es.eigenvalues()(k);
    if (std::abs(mu.imag()) < 1e-9 * std::abs(mu.real()) && mu.real() > 0.0 &&
        (best < 0 || mu.real() > es.eigenvalues()(best).real())) {
      best = k;
    }
  }
  REQUIRE(best >= 0);
  const Eigen::Vector4d a = es.eigenvectors().col(best).real();
  const Vector2d c = -a.segment<2>(1) / (2.0 * a(0));
  const double r =
      std::sqrt(a(1) * a(1) + a(2) * a(2) - 4.0 * a(0) * a(3)) / (2.0 * std::abs(a(0)));
  return {c.x(), c.y(), r};
}

// Kåsa reference: normal equations of Σ (x² + y² + Bx + Cy + D)² in raw coordinates.
Eigen::Vector3d reference_kasa(const std::vector<Vector2d>& p) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& q : p) {
    const Eigen::Vector3d row(q.x(), q.y(), 1.0);
    A += row * row.transpose();
    b -= row * q.squaredNorm();
  }
  const Eigen::Vector3d s = A.lu().solve(b);
  const Vector2d c = -0.5 * s.head<2>();
  return {c.x(), c.y(), std::sqrt(c.squaredNorm() - s(2))};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Lines
// ---------------------------------------------------------------------------------------------

TEST_CASE("a 2-D line fit recovers noise-free lines exactly", "[world][fitting][line]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector2d p0(u(rng), u(rng));
    const Vector2d d = Vector2d(u(rng), u(rng)).normalized();
    std::vector<Vector2d> pts;
    for (int k = 0; k < 10; ++k) {
      pts.emplace_back(p0 + (0.3 * k - 1.0) * d);
    }
    const auto fit = forcesense::fit_line(pts);
    REQUIRE(fit);
    CHECK_THAT(std::abs(fit->direction.x() * d.y() - fit->direction.y() * d.x()),
               WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->signed_distance(p0), WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->rms, WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->r_squared, WithinAbs(1.0, 1e-12));
    CHECK_THAT(fit->direction.norm(), WithinAbs(1.0, 1e-14));
    CHECK_THAT(fit->normal.dot(fit->direction), WithinAbs(0.0, 1e-14));
    CHECK(fit->count == 10);
  }
}

TEST_CASE("a 2-D line fit matches a hand calculation of R², RMS and covariance",
          "[world][fitting][line]") {
  // Corners of a 2 x 2a rectangle: scatter diag(4, 4a²), so direction x, RMS a,
  // R² = 1 - a²/(1 + a²); with a known sd: var(offset) = sd²/4,
  // var(angle) = sd² λ1/(λ1 - λ2)² = sd² 4/(4 - 4a²)².
  const double a = 0.1;
  const std::vector<Vector2d> pts{{-1, -a}, {-1, a}, {1, -a}, {1, a}};
  FitOptions options;
  options.point_sd = 0.01;
  const auto fit = forcesense::fit_line(pts, {}, options);
  REQUIRE(fit);
  CHECK_THAT(std::abs(fit->direction.x()), WithinAbs(1.0, 1e-14));
  CHECK_THAT(fit->rms, WithinRel(a, 1e-12));
  CHECK_THAT(fit->r_squared, WithinRel(1.0 - a * a / (1.0 + a * a), 1e-12));
  CHECK_THAT(fit->covariance(0, 0), WithinRel(1e-4 / 4.0, 1e-12));
  CHECK_THAT(fit->covariance(1, 1), WithinRel(1e-4 * 4.0 / std::pow(4.0 - 4.0 * a * a, 2), 1e-12));
  CHECK_THAT(fit->sigma, WithinRel(0.01, 1e-14));
  // Without a known sd: sigma² = RSS/(n - 2) = 4a²/2.
  const auto est = forcesense::fit_line(pts);
  REQUIRE(est);
  CHECK_THAT(est->sigma, WithinRel(std::sqrt(2.0) * a, 1e-12));
}

TEST_CASE("a noisy 2-D line lies inside its reported 95 % ellipse at the stated rate",
          "[world][fitting][line]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::array<int, 2> inside{};
  FitOptions known;
  known.point_sd = 0.01;
  for (int trial = 0; trial < kFitTrials; ++trial) {
    const Vector2d p0(u(rng), u(rng));
    const double theta = std::numbers::pi * u(rng);
    const Vector2d d(std::cos(theta), std::sin(theta));
    std::vector<Vector2d> pts;
    for (int k = 0; k < 60; ++k) {
      pts.emplace_back(p0 + (0.02 * k - 0.5) * d + gauss2(rng, 0.01));
    }
    for (std::size_t v = 0; v < 2; ++v) {
      const auto fit = forcesense::fit_line(pts, {}, v == 0 ? known : FitOptions{});
      REQUIRE(fit);
      // Errors in the result's parameterisation: the fitted minus the true line's offset along
      // the fitted normal at the fitted centroid, and the angle from true to fitted direction.
      const Vector2d n_true(-d.y(), d.x());
      const double off = n_true.dot(fit->point - p0) / n_true.dot(fit->normal);
      double dang = std::atan2(d.x() * fit->direction.y() - d.y() * fit->direction.x(),
                               d.dot(fit->direction));
      dang = std::remainder(dang, std::numbers::pi);
      const Vector2d e(off, dang);
      if (e.dot(fit->covariance.inverse() * e) <= kChi2_2dof_95) {
        ++inside[v];
      }
    }
  }
  check_coverage(inside);
}

TEST_CASE("a 3-D line fit recovers lines and lies inside its 95 % ellipsoid at the stated rate",
          "[world][fitting][line]") {
  std::mt19937 rng(Catch::rngSeed());
  SECTION("noise-free") {
    const Vector3d p0(0.2, -0.3, 0.5);
    const Vector3d d = Vector3d(1.0, 2.0, -0.5).normalized();
    std::vector<Vector3d> pts;
    for (int k = 0; k < 7; ++k) {
      pts.emplace_back(p0 + 0.1 * k * d);
    }
    const auto fit = forcesense::fit_line(pts);
    REQUIRE(fit);
    CHECK_THAT(fit->direction.cross(d).norm(), WithinAbs(0.0, 1e-12));
    CHECK_THAT((fit->point - p0).cross(d).norm(), WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->rms, WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->r_squared, WithinAbs(1.0, 1e-12));
    CHECK_THAT((fit->basis.transpose() * fit->direction).norm(), WithinAbs(0.0, 1e-14));
    CHECK_THAT((fit->basis.transpose() * fit->basis - Eigen::Matrix2d::Identity()).norm(),
               WithinAbs(0.0, 1e-14));
  }
  SECTION("noisy coverage") {
    std::array<int, 2> inside{};
    FitOptions known;
    known.point_sd = 0.005;
    for (int trial = 0; trial < kFitTrials; ++trial) {
      const Vector3d p0 = gauss3(rng, 0.5);
      const Vector3d d = random_unit(rng);
      std::vector<Vector3d> pts;
      for (int k = 0; k < 60; ++k) {
        pts.emplace_back(p0 + (0.01 * k - 0.3) * d + gauss3(rng, 0.005));
      }
      for (std::size_t v = 0; v < 2; ++v) {
        const auto fit = forcesense::fit_line(pts, {}, v == 0 ? known : FitOptions{});
        REQUIRE(fit);
        const Vector3d dt = d.dot(fit->direction) > 0.0 ? d : Vector3d(-d);
        const Vector3d on_true = p0 + dt * dt.dot(fit->point - p0);  // true line at the centroid
        Eigen::Vector4d e;
        e.head<2>() = fit->basis.transpose() * (fit->point - on_true);
        e.tail<2>() = -fit->basis.transpose() * dt;  // fitted minus true direction, across
        if (e.dot(fit->covariance.inverse() * e) <= kChi2_95_4) {
          ++inside[v];
        }
      }
    }
    check_coverage(inside);
  }
}

TEST_CASE("weighted line fits equal unweighted ones with equal weights and ignore zero weights",
          "[world][fitting][line][weights]") {
  std::mt19937 rng(Catch::rngSeed());
  std::vector<Vector2d> pts;
  std::vector<Vector3d> pts3;
  for (int k = 0; k < 12; ++k) {
    pts.emplace_back(Vector2d(0.1 * k, 0.5 - 0.03 * k) + gauss2(rng, 0.002));
    pts3.emplace_back(Vector3d(0.1 * k, 0.5 - 0.03 * k, 0.02 * k) + gauss3(rng, 0.002));
  }
  const std::vector<double> equal(pts.size(), 3.7);
  const auto plain = forcesense::fit_line(pts);
  const auto weighted = forcesense::fit_line(pts, equal);
  REQUIRE(plain);
  REQUIRE(weighted);
  CHECK_THAT((plain->point - weighted->point).norm(), WithinAbs(0.0, 1e-13));
  CHECK_THAT(std::abs(plain->direction.dot(weighted->direction)), WithinAbs(1.0, 1e-13));
  CHECK_THAT(weighted->rms, WithinRel(plain->rms, 1e-10));
  CHECK_THAT(weighted->covariance(1, 1), WithinRel(plain->covariance(1, 1), 1e-10));
  // Weights are relative inverse variances: scaling them all leaves the covariance unchanged and
  // scales sigma (the sd at unit weight) by 1/sqrt(w).
  CHECK_THAT(weighted->covariance(0, 0), WithinRel(plain->covariance(0, 0), 1e-10));
  CHECK_THAT(weighted->sigma, WithinRel(plain->sigma * std::sqrt(3.7), 1e-10));

  auto with_outliers = pts;
  std::vector<double> w(pts.size(), 1.0);
  with_outliers.emplace_back(5.0, -7.0);
  with_outliers.emplace_back(-3.0, 9.0);
  w.push_back(0.0);
  w.push_back(0.0);
  const auto masked = forcesense::fit_line(with_outliers, w);
  REQUIRE(masked);
  CHECK(masked->count == pts.size());
  CHECK_THAT((masked->point - plain->point).norm(), WithinAbs(0.0, 1e-13));
  CHECK_THAT(masked->covariance(1, 1), WithinRel(plain->covariance(1, 1), 1e-10));

  const std::vector<double> equal3(pts3.size(), 0.25);
  const auto plain3 = forcesense::fit_line(pts3);
  const auto weighted3 = forcesense::fit_line(pts3, equal3);
  REQUIRE(plain3);
  REQUIRE(weighted3);
  CHECK_THAT((plain3->point - weighted3->point).norm(), WithinAbs(0.0, 1e-13));
  CHECK_THAT(std::abs(plain3->direction.dot(weighted3->direction)), WithinAbs(1.0, 1e-13));
  CHECK_THAT(weighted3->covariance(2, 2), WithinRel(plain3->covariance(2, 2), 1e-10));
}

TEST_CASE("degenerate line input yields the documented errors with their measure",
          "[world][fitting][line][degenerate]") {
  const std::vector<Vector2d> one{{1.0, 2.0}};
  CHECK(forcesense::fit_line(one).code() == Errc::too_few_samples);
  const std::vector<Vector2d> two{{0.0, 0.0}, {1.0, 1.0}};
  const auto two_fit = forcesense::fit_line(two);
  REQUIRE(two_fit.code() == Errc::too_few_samples);
  check_contains(two_fit.error().message, "point_sd");
  FitOptions known;
  known.point_sd = 1e-3;
  CHECK(forcesense::fit_line(two, {}, known).has_value());

  const std::vector<Vector2d> same{{0.5, 0.5}, {0.5, 0.5}, {0.5, 0.5}};
  const auto coincide = forcesense::fit_line(same);
  REQUIRE(coincide.code() == Errc::degenerate);
  check_contains(coincide.error().message, "coincident_tolerance");

  const std::vector<Vector2d> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const auto iso = forcesense::fit_line(square);
  REQUIRE(iso.code() == Errc::degenerate);
  check_contains(iso.error().message, "(s1 - s2)/s1");
  check_contains(iso.error().message, "singular_ratio_threshold");

  const std::vector<Vector2d> bad{{0, 0}, {1, kNaN}, {2, 0}};
  const auto nan = forcesense::fit_line(bad);
  REQUIRE(nan.code() == Errc::not_finite);
  check_contains(nan.error().message, "point 1");

  const std::vector<Vector2d> ok{{0, 0}, {1, 0.1}, {2, 0}};
  CHECK(forcesense::fit_line(ok, std::vector<double>{1, -1, 1}).code() == Errc::invalid_argument);
  CHECK(forcesense::fit_line(ok, std::vector<double>{1, kNaN, 1}).code() == Errc::not_finite);
  CHECK(forcesense::fit_line(ok, std::vector<double>{1, 1}).code() == Errc::invalid_argument);
  CHECK(forcesense::fit_line(ok, std::vector<double>{0, 0, 1}).code() == Errc::too_few_samples);
  FitOptions bad_options;
  bad_options.point_sd = -1.0;
  CHECK(forcesense::fit_line(ok, {}, bad_options).code() == Errc::invalid_argument);

  const std::vector<Vector3d> cube{{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                   {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  const auto iso3 = forcesense::fit_line(cube);
  REQUIRE(iso3.code() == Errc::degenerate);
  check_contains(iso3.error().message, "(s1 - s2)/s1");
  const std::vector<Vector3d> bad3{{0, 0, 0}, {1, 0, std::numeric_limits<double>::infinity()}};
  CHECK(forcesense::fit_line(bad3, {}, known).code() == Errc::not_finite);
}

// ---------------------------------------------------------------------------------------------
// Plane
// ---------------------------------------------------------------------------------------------

TEST_CASE("a plane fit recovers noise-free planes exactly with a right-handed basis",
          "[world][fitting][plane]") {
  std::mt19937 rng(Catch::rngSeed());
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3d n = random_unit(rng);
    const Vector3d p0 = gauss3(rng, 1.0);
    const Vector3d a = n.unitOrthogonal();
    const Vector3d b = n.cross(a);
    std::vector<Vector3d> pts;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 3; ++j) {
        pts.emplace_back(p0 + 0.1 * i * a + 0.07 * j * b);
      }
    }
    const auto fit = forcesense::fit_plane(pts);
    REQUIRE(fit);
    CHECK_THAT(std::abs(fit->normal.dot(n)), WithinAbs(1.0, 1e-12));
    CHECK_THAT(fit->signed_distance(p0), WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->rms, WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->r_squared, WithinAbs(1.0, 1e-12));
    CHECK_THAT(fit->basis.col(0).cross(fit->basis.col(1)).dot(fit->normal), WithinAbs(1.0, 1e-12));
  }
}

TEST_CASE("a noisy plane lies inside its reported 95 % ellipsoid at the stated rate",
          "[world][fitting][plane]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::array<int, 2> inside{};
  FitOptions known;
  known.point_sd = 0.002;
  for (int trial = 0; trial < kFitTrials; ++trial) {
    const Vector3d n = random_unit(rng);
    const Vector3d p0 = gauss3(rng, 1.0);
    const Vector3d a = n.unitOrthogonal();
    const Vector3d b = n.cross(a);
    std::vector<Vector3d> pts;
    for (int k = 0; k < 60; ++k) {
      pts.emplace_back(p0 + u(rng) * a + 0.5 * u(rng) * b + gauss3(rng, 0.002));
    }
    for (std::size_t v = 0; v < 2; ++v) {
      const auto fit = forcesense::fit_plane(pts, {}, v == 0 ? known : FitOptions{});
      REQUIRE(fit);
      const Vector3d nt = n.dot(fit->normal) > 0.0 ? n : Vector3d(-n);
      Eigen::Vector3d e;
      e(0) = nt.dot(fit->point - p0);              // fitted minus true plane at the centroid
      e.tail<2>() = -fit->basis.transpose() * nt;  // fitted minus true normal, within the plane
      if (e.dot(fit->covariance.inverse() * e) <= kChi2_95_3) {
        ++inside[v];
      }
    }
  }
  check_coverage(inside);
}

TEST_CASE("weighted plane fits equal unweighted ones and ignore zero-weight outliers",
          "[world][fitting][plane][weights]") {
  std::mt19937 rng(Catch::rngSeed());
  std::vector<Vector3d> pts;
  for (int k = 0; k < 15; ++k) {
    pts.emplace_back(Vector3d(0.05 * (k % 5), 0.07 * (k / 5), 0.3) + gauss3(rng, 0.001));
  }
  const auto plain = forcesense::fit_plane(pts);
  const auto weighted = forcesense::fit_plane(pts, std::vector<double>(pts.size(), 9.0));
  REQUIRE(plain);
  REQUIRE(weighted);
  CHECK_THAT((plain->point - weighted->point).norm(), WithinAbs(0.0, 1e-13));
  CHECK_THAT(std::abs(plain->normal.dot(weighted->normal)), WithinAbs(1.0, 1e-13));
  CHECK_THAT(weighted->covariance(1, 1), WithinRel(plain->covariance(1, 1), 1e-10));
  auto more = pts;
  std::vector<double> w(pts.size(), 1.0);
  more.emplace_back(3.0, 3.0, -4.0);
  w.push_back(0.0);
  const auto masked = forcesense::fit_plane(more, w);
  REQUIRE(masked);
  CHECK_THAT((masked->point - plain->point).norm(), WithinAbs(0.0, 1e-13));
  CHECK_THAT(std::abs(masked->normal.dot(plain->normal)), WithinAbs(1.0, 1e-13));
  CHECK_THAT(masked->rms, WithinRel(plain->rms, 1e-10));
}

TEST_CASE("degenerate plane input yields the documented errors",
          "[world][fitting][plane][degenerate]") {
  const std::vector<Vector3d> line{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  const auto collinear = forcesense::fit_plane(line);
  REQUIRE(collinear.code() == Errc::degenerate);
  check_contains(collinear.error().message, "s2/s1");
  check_contains(collinear.error().message, "collinear");
  const std::vector<Vector3d> three{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  CHECK(forcesense::fit_plane(three).code() == Errc::too_few_samples);
  FitOptions known;
  known.point_sd = 1e-3;
  const auto three_fit = forcesense::fit_plane(three, {}, known);
  REQUIRE(three_fit);
  CHECK_THAT(std::abs(three_fit->normal.z()), WithinAbs(1.0, 1e-14));
  CHECK(forcesense::fit_plane(std::vector<Vector3d>{{0, 0, 0}, {1, 0, 0}}, {}, known).code() ==
        Errc::too_few_samples);
  const std::vector<Vector3d> same(5, Vector3d(1, 2, 3));
  CHECK(forcesense::fit_plane(same).code() == Errc::degenerate);
  const std::vector<Vector3d> bad{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {kNaN, 0, 0}};
  CHECK(forcesense::fit_plane(bad).code() == Errc::not_finite);
}

// ---------------------------------------------------------------------------------------------
// Circles
// ---------------------------------------------------------------------------------------------

TEST_CASE("every circle method recovers a noise-free circle exactly", "[world][fitting][circle]") {
  const Vector2d c(0.31, -0.72);
  const double r = 0.45;
  for (const double arc : {2.0 * std::numbers::pi * 49.0 / 50.0, 0.7, 0.1}) {
    const auto pts = arc_points(c, r, 0.4, arc, 30);
    for (const auto m : {CircleMethod::kasa, CircleMethod::pratt, CircleMethod::taubin,
                         CircleMethod::hyper, CircleMethod::geometric}) {
      INFO("method " << forcesense::to_string(m) << ", arc " << arc);
      const auto fit = forcesense::fit_circle(pts, m);
      REQUIRE(fit);
      CHECK_THAT((fit->centre - c).norm(), WithinAbs(0.0, 1e-8));
      CHECK_THAT(fit->radius, WithinAbs(r, 1e-8));
      CHECK_THAT(fit->rms, WithinAbs(0.0, 1e-9));
      CHECK(fit->method == m);
      CHECK(fit->count == 30);
    }
  }
}

TEST_CASE("three points give the circumcircle", "[world][fitting][circle]") {
  // Circumcentre by hand: points (0,0), (2,0), (0,2) -> centre (1,1), radius sqrt(2).
  const std::vector<Vector2d> pts{{0, 0}, {2, 0}, {0, 2}};
  CircleFitOptions options;
  options.point_sd = 1e-3;
  for (const auto m : {CircleMethod::kasa, CircleMethod::pratt, CircleMethod::taubin,
                       CircleMethod::hyper, CircleMethod::geometric}) {
    const auto fit = forcesense::fit_circle(pts, m, options);
    REQUIRE(fit);
    CHECK_THAT((fit->centre - Vector2d(1, 1)).norm(), WithinAbs(0.0, 1e-12));
    CHECK_THAT(fit->radius, WithinRel(std::sqrt(2.0), 1e-12));
  }
  CHECK(forcesense::fit_circle(pts).code() == Errc::too_few_samples);
}

TEST_CASE("the algebraic circle fits agree with independent references on noisy arcs",
          "[world][fitting][circle]") {
  std::mt19937 rng(Catch::rngSeed());
  for (int trial = 0; trial < 50; ++trial) {
    auto pts = arc_points(Vector2d(0.2, 0.1), 0.45, 0.3 * trial, 0.6, 40);
    for (auto& p : pts) {
      p += gauss2(rng, 0.002);
    }
    const auto kasa = forcesense::fit_circle(pts, CircleMethod::kasa);
    REQUIRE(kasa);
    const Eigen::Vector3d kref = reference_kasa(pts);
    CHECK_THAT((kasa->centre - kref.head<2>()).norm(), WithinAbs(0.0, 1e-9));
    CHECK_THAT(kasa->radius, WithinAbs(kref(2), 1e-9));
    for (const auto m : {CircleMethod::pratt, CircleMethod::taubin, CircleMethod::hyper}) {
      INFO("method " << forcesense::to_string(m));
      const auto fit = forcesense::fit_circle(pts, m);
      REQUIRE(fit);
      const Eigen::Vector3d ref = reference_algebraic(pts, m);
      CHECK_THAT((fit->centre - ref.head<2>()).norm(), WithinAbs(0.0, 1e-7));
      CHECK_THAT(fit->radius, WithinAbs(ref(2), 1e-7));
    }
  }
}

TEST_CASE("the geometric circle fit is a minimum of the orthogonal-distance cost",
          "[world][fitting][circle]") {
  std::mt19937 rng(Catch::rngSeed());
  for (int trial = 0; trial < 50; ++trial) {
    auto pts = arc_points(Vector2d(-0.1, 0.3), 0.45, 0.2 * trial, 0.5, 40);
    for (auto& p : pts) {
      p += gauss2(rng, 0.001);
    }
    const auto fit = forcesense::fit_circle(pts, CircleMethod::geometric);
    const auto hyper = forcesense::fit_circle(pts, CircleMethod::hyper);
    REQUIRE(fit);
    REQUIRE(hyper);
    // Gradient of Σ (|p - c| - r)² vanishes: it is 2 Jᵀd with |J| |d| ~ 6 x 6e-3, and LM stops
    // when a step gains < 1e-15 of the cost (~4e-5), which leaves |g| <= sqrt(4 λmax 1e-15 cost)
    // ~ 4e-9 (λmax of JᵀJ <= 2n); the Hyper start has |g| ~ 1e-6.
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const auto& p : pts) {
      const Vector2d v = p - fit->centre;
      const double d = v.norm() - fit->radius;
      g += 2.0 * d * Eigen::Vector3d(-v.x() / v.norm(), -v.y() / v.norm(), -1.0);
    }
    CHECK_THAT(g.norm(), WithinAbs(0.0, 1e-8));
    const double cost = geometric_cost(pts, fit->centre, fit->radius);
    CHECK(cost <= geometric_cost(pts, hyper->centre, hyper->radius));
    for (int k = 0; k < 6; ++k) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp(k / 2) = (k % 2 == 0 ? 1e-5 : -1e-5);
      CHECK(cost <= geometric_cost(pts, fit->centre + dp.head<2>(), fit->radius + dp(2)));
    }
    CHECK(fit->iterations >= 1);
    CHECK_THAT(fit->rms, WithinRel(std::sqrt(cost / 40.0), 1e-12));
  }
}

TEST_CASE("a noisy circle lies inside the geometric fit's 95 % ellipsoid at the stated rate",
          "[world][fitting][circle]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  int inside = 0;
  int inside_known = 0;
  for (int trial = 0; trial < kFitTrials; ++trial) {
    const Vector2d c = gauss2(rng, 1.0);
    auto pts = arc_points(c, 0.3, u(rng), 2.0, 60);
    for (auto& p : pts) {
      p += gauss2(rng, 0.002);
    }
    const auto fit = forcesense::fit_circle(pts);
    CircleFitOptions known;
    known.point_sd = 0.002;
    const auto fit_known = forcesense::fit_circle(pts, CircleMethod::geometric, known);
    REQUIRE(fit);
    REQUIRE(fit_known);
    const Eigen::Vector3d e(fit->centre.x() - c.x(), fit->centre.y() - c.y(), fit->radius - 0.3);
    if (e.dot(fit->covariance.inverse() * e) <= kChi2_95_3) {
      ++inside;
    }
    if (e.dot(fit_known->covariance.inverse() * e) <= kChi2_95_3) {
      ++inside_known;
    }
  }
  check_coverage({inside_known, inside});
}

TEST_CASE("degenerate circle input yields the documented errors with their measure",
          "[world][fitting][circle][degenerate]") {
  const std::vector<Vector2d> line{{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  for (const auto m : {CircleMethod::kasa, CircleMethod::pratt, CircleMethod::taubin,
                       CircleMethod::hyper, CircleMethod::geometric}) {
    const auto fit = forcesense::fit_circle(line, m);
    REQUIRE(fit.code() == Errc::degenerate);
    check_contains(fit.error().message, "s2/s1");
    check_contains(fit.error().message, "collinear_ratio");
  }
  // An arc of radius 1e4 m over 1 m: not collinear at 1e-6 but beyond a 1e3 radius ratio.
  const auto flat = arc_points(Vector2d(0.0, 1e4), 1e4, -std::numbers::pi / 2.0 - 5e-5, 1e-4, 20);
  CircleFitOptions strict;
  strict.max_radius_ratio = 1e3;
  const auto straight = forcesense::fit_circle(flat, CircleMethod::geometric, strict);
  REQUIRE(straight.code() == Errc::degenerate);
  check_contains(straight.error().message, "max_radius_ratio");
  CHECK(forcesense::fit_circle(flat).has_value());  // within the default ratio of 1e6

  const std::vector<Vector2d> same(6, Vector2d(0.3, 0.3));
  const auto coincide = forcesense::fit_circle(same);
  REQUIRE(coincide.code() == Errc::degenerate);
  check_contains(coincide.error().message, "coincident_tolerance");
  CHECK(forcesense::fit_circle(std::vector<Vector2d>{{0, 0}, {1, 0}}).code() ==
        Errc::too_few_samples);
  auto bad = arc_points(Vector2d::Zero(), 1.0, 0.0, 1.0, 10);
  bad[4].y() = kNaN;
  const auto nan = forcesense::fit_circle(bad);
  REQUIRE(nan.code() == Errc::not_finite);
  check_contains(nan.error().message, "point 4");
  CircleFitOptions bad_options;
  bad_options.max_iterations = 0;
  CHECK(forcesense::fit_circle(arc_points(Vector2d::Zero(), 1.0, 0.0, 1.0, 10),
                               CircleMethod::geometric, bad_options)
            .code() == Errc::invalid_argument);
  CircleFitOptions one_step;
  one_step.max_iterations = 1;
  auto noisy = arc_points(Vector2d::Zero(), 1.0, 0.0, 0.3, 20);
  std::mt19937 rng(Catch::rngSeed());
  for (auto& p : noisy) {
    p += gauss2(rng, 0.01);
  }
  const auto stopped = forcesense::fit_circle(noisy, CircleMethod::geometric, one_step);
  REQUIRE(stopped.code() == Errc::not_converged);
  check_contains(stopped.error().message, "1 iterations");
}

TEST_CASE("a 3-D circle fit recovers a tilted circle and its uncertainty covers the truth",
          "[world][fitting][circle3]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  SECTION("noise-free") {
    const Vector3d n = Vector3d(0.2, -0.4, 1.0).normalized();
    const Vector3d a = n.unitOrthogonal();
    const Vector3d b = n.cross(a);
    const Vector3d c(0.5, 0.2, 0.9);
    std::vector<Vector3d> pts;
    for (int k = 0; k < 25; ++k) {
      const double t = 0.05 * k;
      pts.emplace_back(c + 0.45 * (std::cos(t) * a + std::sin(t) * b));
    }
    const auto fit = forcesense::fit_circle(pts);
    REQUIRE(fit);
    CHECK_THAT((fit->centre - c).norm(), WithinAbs(0.0, 1e-9));
    CHECK_THAT(fit->radius, WithinAbs(0.45, 1e-9));
    CHECK_THAT(std::abs(fit->normal.dot(n)), WithinAbs(1.0, 1e-12));
    CHECK_THAT(fit->rms, WithinAbs(0.0, 1e-9));
  }
  SECTION("noisy coverage of the centre") {
    std::array<int, 2> inside{};
    CircleFitOptions known;
    known.point_sd = 0.002;
    for (int trial = 0; trial < kFitTrials; ++trial) {
      const Vector3d n = random_unit(rng);
      const Vector3d a = n.unitOrthogonal();
      const Vector3d b = n.cross(a);
      const Vector3d c = gauss3(rng, 1.0);
      const double t0 = u(rng);
      std::vector<Vector3d> pts;
      for (int k = 0; k < 60; ++k) {
        const double t = t0 + 0.04 * k;
        pts.emplace_back(c + 0.3 * (std::cos(t) * a + std::sin(t) * b) + gauss3(rng, 0.002));
      }
      for (std::size_t v = 0; v < 2; ++v) {
        const auto fit = forcesense::fit_circle(pts, CircleMethod::geometric,
                                                v == 0 ? known : CircleFitOptions{});
        REQUIRE(fit);
        const Vector3d e = fit->centre - c;
        if (e.dot(fit->centre_covariance.inverse() * e) <= kChi2_95_3) {
          ++inside[v];
        }
      }
    }
    check_coverage(inside);
  }
  SECTION("degenerate") {
    const std::vector<Vector3d> line{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}};
    const auto fit = forcesense::fit_circle(line);
    REQUIRE(fit.code() == Errc::degenerate);
    check_contains(fit.error().message, "3-D circle fit");
    check_contains(fit.error().message, "s2/s1");
  }
}

// ---------------------------------------------------------------------------------------------
// Circle with a prior (the door)
// ---------------------------------------------------------------------------------------------

TEST_CASE("the prior circle fit's residual Jacobian matches finite differences",
          "[world][fitting][prior]") {
  std::mt19937 rng(Catch::rngSeed());
  auto pts = arc_points(Vector2d(0.4, 0.0), 0.45, std::numbers::pi, 0.3, 12);
  for (auto& p : pts) {
    p += gauss2(rng, 0.001);
  }
  CirclePrior prior;
  prior.point = Vector2d(-0.05, 0.001);
  prior.point_sd = 0.001;
  prior.direction = Vector2d(1.0, 0.02);
  prior.direction_sd = 0.01;
  for (const double kappa : {2.2, -1.5, 1e-6}) {
    forcesense::detail::PriorState x;
    x.kappa = kappa;
    x.phi = 0.05;
    x.delta = Vector2d(3e-4, -2e-4);
    Eigen::VectorXd e;
    Eigen::MatrixXd J;
    forcesense::detail::prior_residuals(pts, prior, 0.02, 0.001, x, true, e, J);
    const double h[4] = {1e-6, 1e-7, 1e-8, 1e-8};
    for (int k = 0; k < 4; ++k) {
      auto xp = x;
      auto xm = x;
      if (k == 0) {
        xp.kappa += h[k];
        xm.kappa -= h[k];
      } else if (k == 1) {
        xp.phi += h[k];
        xm.phi -= h[k];
      } else {
        xp.delta(k - 2) += h[k];
        xm.delta(k - 2) -= h[k];
      }
      Eigen::VectorXd ep;
      Eigen::VectorXd em;
      Eigen::MatrixXd unused;
      forcesense::detail::prior_residuals(pts, prior, 0.02, 0.001, xp, true, ep, unused);
      forcesense::detail::prior_residuals(pts, prior, 0.02, 0.001, xm, true, em, unused);
      const Eigen::VectorXd fd = (ep - em) / (2.0 * h[k]);
      INFO("kappa " << kappa << ", parameter " << k);
      CHECK_THAT((fd - J.col(k)).norm(), WithinAbs(0.0, 1e-5 * (1.0 + J.col(k).norm())));
    }
    // The residual is the signed distance to the circle (sign: outside when κ > 0).
    const Vector2d p0 = prior.point + x.delta;
    const Vector2d centre = p0 + Vector2d(std::cos(x.phi), std::sin(x.phi)) / kappa;
    const double d0 = ((pts[3] - centre).norm() - 1.0 / std::abs(kappa)) * (kappa > 0 ? 1 : -1);
    CHECK_THAT(e(3) * 0.001, WithinAbs(d0, 1e-9 * (1.0 + std::abs(d0))));
  }
}

TEST_CASE("the prior circle fit recovers a noise-free door and names the hinge side",
          "[world][fitting][prior]") {
  // Latch at the origin; the hinge 0.45 m away along +x (right of an observer facing +y) or -x.
  for (const double sign : {1.0, -1.0}) {
    const Vector2d hinge(sign * 0.45, 0.0);
    const double a0 = sign > 0 ? std::numbers::pi : 0.0;
    // The door opens toward the observer (-y): the latch moves to -y.
    const auto pts = arc_points(hinge, 0.45, a0, sign * 0.1, 20);
    CirclePrior prior;
    prior.point = pts.front();
    prior.direction = Vector2d(1.0, 0.0);  // up to sign: the fit finds the side
    prior.direction_sd = 0.01;
    prior.facing = Vector2d(0.0, 1.0);
    CircleFitOptions options;
    options.point_sd = 1e-4;
    const std::vector<Vector2d> rest(pts.begin() + 1, pts.end());
    const auto fit = forcesense::fit_circle_with_prior(rest, prior, options);
    REQUIRE(fit);
    CHECK_THAT((fit->circle.centre - hinge).norm(), WithinAbs(0.0, 1e-9));
    CHECK_THAT(fit->circle.radius, WithinAbs(0.45, 1e-9));
    CHECK_THAT(fit->signed_radius, WithinAbs(sign * 0.45, 1e-9));
    CHECK(fit->side == (sign > 0 ? HingeSide::right : HingeSide::left));
    CHECK(fit->side_sigmas > 10.0);
    CHECK_THAT(fit->prior_residual, WithinAbs(0.0, 1e-6));
    CHECK_THAT(fit->circle.rms, WithinAbs(0.0, 1e-10));
    // The same with the prior direction reversed: the direction is an axis.
    prior.direction = Vector2d(-2.0, 0.0);
    const auto flipped = forcesense::fit_circle_with_prior(rest, prior, options);
    REQUIRE(flipped);
    CHECK_THAT((flipped->circle.centre - hinge).norm(), WithinAbs(0.0, 1e-9));
    CHECK(flipped->side == fit->side);
    CHECK_THAT(flipped->signed_radius, WithinAbs(-fit->signed_radius, 1e-9));
  }
}

TEST_CASE("the prior circle fit finds the side and covers the truth on short noisy arcs",
          "[world][fitting][prior]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  std::normal_distribution<double> prior_noise(0.0, 0.01);
  int right_side = 0;
  int inside = 0;
  constexpr int trials = 500;
  for (int trial = 0; trial < trials; ++trial) {
    const double a0 = u(rng);
    const double sign = trial % 2 == 0 ? 1.0 : -1.0;
    const Vector2d c = gauss2(rng, 1.0);
    auto pts = arc_points(c, 0.45, a0, sign * 0.35, 30);  // 20 degrees either way
    const Vector2d p0_true = pts.front();
    for (auto& p : pts) {
      p += gauss2(rng, 5e-4);
    }
    const Vector2d to_c = c - p0_true;
    const double phi = std::atan2(to_c.y(), to_c.x()) + prior_noise(rng);
    CirclePrior prior;
    prior.point = pts.front();
    prior.point_sd = 5e-4;
    prior.direction = Vector2d(std::cos(phi), std::sin(phi));
    prior.direction_sd = 0.01;
    prior.facing = Vector2d(-to_c.y(), to_c.x());  // then the centre is to the right
    const std::vector<Vector2d> rest(pts.begin() + 1, pts.end());
    const auto fit = forcesense::fit_circle_with_prior(rest, prior);
    REQUIRE(fit);
    if (fit->side == HingeSide::right) {
      ++right_side;
    }
    const Vector2d e = fit->circle.centre - c;
    if (e.dot(fit->circle.centre_covariance().inverse() * e) <= kChi2_2dof_95) {
      ++inside;
    }
  }
  CHECK(right_side == trials);
  // 500 trials: binomial sd 0.0097; [0.91, 0.99] is > 4 sd below and 4 sd above 0.95.
  const double rate = inside / static_cast<double>(trials);
  INFO("coverage " << rate);
  CHECK(rate >= 0.91);
  CHECK(rate <= 0.99);
}

TEST_CASE("a strong direction prior holds the angle and a straight path is refused",
          "[world][fitting][prior][degenerate]") {
  std::mt19937 rng(Catch::rngSeed());
  auto pts = arc_points(Vector2d(0.45, 0.0), 0.45, std::numbers::pi, -0.1, 20);
  for (auto& p : pts) {
    p += gauss2(rng, 5e-4);
  }
  CirclePrior prior;
  prior.point = pts.front();
  prior.direction = Vector2d(1.0, 0.0);
  prior.direction_sd = 1e-9;
  const std::vector<Vector2d> rest(pts.begin() + 1, pts.end());
  const auto fit = forcesense::fit_circle_with_prior(rest, prior);
  REQUIRE(fit);
  CHECK_THAT(std::remainder(fit->angle, std::numbers::pi), WithinAbs(0.0, 1e-8));
  CHECK_THAT(fit->circle.centre.y(), WithinAbs(prior.point.y(), 1e-8));

  std::vector<Vector2d> straight;
  for (int k = 1; k < 10; ++k) {
    straight.emplace_back(0.0, -0.01 * k);  // moving along the tangent: no curvature
  }
  prior.point = Vector2d::Zero();
  prior.direction_sd = 0.01;
  CircleFitOptions known;
  known.point_sd = 1e-4;
  const auto flat = forcesense::fit_circle_with_prior(straight, prior, known);
  REQUIRE(flat.code() == Errc::degenerate);
  check_contains(flat.error().message, "max_radius_ratio");

  const std::vector<Vector2d> at_latch(5, Vector2d::Zero());
  const auto coincide = forcesense::fit_circle_with_prior(at_latch, prior, known);
  REQUIRE(coincide.code() == Errc::degenerate);
  check_contains(coincide.error().message, "coincident_tolerance");

  CirclePrior bad = prior;
  bad.direction = Vector2d::Zero();
  CHECK(forcesense::fit_circle_with_prior(rest, bad).code() == Errc::invalid_argument);
  bad = prior;
  bad.direction_sd = 0.0;
  CHECK(forcesense::fit_circle_with_prior(rest, bad).code() == Errc::invalid_argument);
  bad = prior;
  bad.facing = Vector2d::Zero();
  CHECK(forcesense::fit_circle_with_prior(rest, bad).code() == Errc::invalid_argument);
  bad = prior;
  bad.point.x() = kNaN;
  CHECK(forcesense::fit_circle_with_prior(rest, bad).code() == Errc::not_finite);
  auto nan_pts = rest;
  nan_pts[2].x() = kNaN;
  CHECK(forcesense::fit_circle_with_prior(nan_pts, prior).code() == Errc::not_finite);
  CHECK(
      forcesense::fit_circle_with_prior(std::vector<Vector2d>{{0.0, -0.01}, {0.001, -0.02}}, prior)
          .code() == Errc::too_few_samples);
}

// ---------------------------------------------------------------------------------------------
// Polynomials
// ---------------------------------------------------------------------------------------------

TEST_CASE("a polynomial fit matches a hand calculation", "[world][fitting][polynomial]") {
  // x = 0..3, y = 0, 1, 1, 3: slope Sxy/Sxx = 4.5/5 = 0.9, intercept 1.25 - 0.9 * 1.5 = -0.1,
  // RSS = 0.70, TSS = 4.75, sigma² = 0.35, var(slope) = sigma²/Sxx = 0.07.
  const std::vector<double> x{0, 1, 2, 3};
  const std::vector<double> y{0, 1, 1, 3};
  const auto fit = forcesense::fit_polynomial(x, y, 1);
  REQUIRE(fit);
  const Eigen::VectorXd a = fit->power_coefficients();
  CHECK_THAT(a(0), WithinAbs(-0.1, 1e-12));
  CHECK_THAT(a(1), WithinAbs(0.9, 1e-12));
  CHECK_THAT(fit->r_squared, WithinRel(1.0 - 0.70 / 4.75, 1e-12));
  CHECK_THAT(fit->adjusted_r_squared, WithinRel(1.0 - (0.70 / 4.75) * 3.0 / 2.0, 1e-12));
  CHECK_THAT(fit->rms, WithinRel(std::sqrt(0.70 / 4.0), 1e-12));
  CHECK_THAT(fit->sigma, WithinRel(std::sqrt(0.35), 1e-12));
  CHECK_THAT(fit->bic, WithinRel(4.0 * std::log(0.70 / 4.0) + 2.0 * std::log(4.0), 1e-12));
  CHECK_THAT((*fit)(2.0), WithinAbs(1.7, 1e-12));
  // Slope variance from the scaled coefficient: t = (x - 1.5)/1.5, so slope = c1/1.5.
  CHECK_THAT(fit->covariance(1, 1) / (1.5 * 1.5), WithinRel(0.07, 1e-12));
  CHECK_THAT(fit->standard_error(1.5), WithinRel(std::sqrt(0.35 / 4.0), 1e-12));
  CHECK(fit->reason == OrderReason::fixed);
}

TEST_CASE("polynomial escalation recovers a noise-free cubic exactly at order 3",
          "[world][fitting][polynomial]") {
  std::vector<double> x;
  std::vector<double> y;
  for (int k = 0; k < 30; ++k) {
    const double t = 0.1 * k + 2.0;
    x.push_back(t);
    y.push_back(1.5 - 2.0 * t + 0.25 * t * t - 0.125 * t * t * t);
  }
  // The default threshold 0.999 is met by a quadratic over this range already; ask for more.
  PolynomialOptions options;
  options.r_squared_threshold = 1.0 - 1e-12;
  const auto fit = forcesense::fit_polynomial_escalating(x, y, options);
  REQUIRE(fit);
  CHECK(fit->order == 3);
  CHECK(fit->reason == OrderReason::threshold_reached);
  const Eigen::VectorXd a = fit->power_coefficients();
  REQUIRE(a.size() == 4);
  CHECK_THAT(a(0), WithinAbs(1.5, 1e-8));
  CHECK_THAT(a(1), WithinAbs(-2.0, 1e-8));
  CHECK_THAT(a(2), WithinAbs(0.25, 1e-8));
  CHECK_THAT(a(3), WithinAbs(-0.125, 1e-9));
  CHECK_THAT(fit->r_squared, WithinAbs(1.0, 1e-12));
  check_contains(fit->explanation, "threshold");
}

TEST_CASE("polynomial escalation stops at the true order on noisy data instead of fitting noise",
          "[world][fitting][polynomial]") {
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> noise(0.0, 0.05);
  int exact = 0;
  int below = 0;
  int covered = 0;
  constexpr int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> x;
    std::vector<double> y;
    for (int k = 0; k < 40; ++k) {
      const double t = -1.0 + 0.05 * k;
      x.push_back(t);
      y.push_back(0.3 + 0.5 * t - 0.8 * t * t + noise(rng));
    }
    PolynomialOptions options;
    options.r_squared_threshold = 0.9999;  // out of reach with this noise: the penalty decides
    const auto fit = forcesense::fit_polynomial_escalating(x, y, options);
    REQUIRE(fit);
    CHECK(fit->reason != OrderReason::threshold_reached);
    if (fit->order == 2) {
      ++exact;
      CHECK(fit->reason == OrderReason::penalty_stopped);
      // The curve at x = 0.5 (true 0.3 + 0.25 - 0.2 = 0.35) within 3 reported sd.
      if (std::abs((*fit)(0.5) - 0.35) <= 3.0 * fit->standard_error(0.5)) {
        ++covered;
      }
    }
    if (fit->order < 2) {
      ++below;
    }
  }
  INFO("order 2 chosen in " << exact << " of " << trials << "; 3-sigma cover " << covered);
  CHECK(below == 0);  // the quadratic term is 16 noise sd: never missed
  // BIC's false-inclusion rate for one extra term at n = 40 is ~5 %, at most two tries: >= 85 %.
  CHECK(exact >= 255);
  // Gaussian 3-sigma: 99.7 %; allow 98.5 % of the accepted fits.
  CHECK(covered >= static_cast<int>(0.985 * exact));
}

TEST_CASE("polynomial escalation reports why it stopped", "[world][fitting][polynomial]") {
  std::vector<double> x;
  std::vector<double> y;
  for (int k = 0; k < 20; ++k) {
    x.push_back(0.1 * k);
    y.push_back(std::exp(3.0 * 0.1 * k));
  }
  PolynomialOptions options;
  options.max_order = 3;
  options.r_squared_threshold = 1.0;
  const auto capped = forcesense::fit_polynomial_escalating(x, y, options);
  REQUIRE(capped);
  CHECK(capped->order == 3);
  CHECK(capped->reason == OrderReason::max_order_reached);

  const std::vector<double> x5{0, 1, 2, 3, 4};
  const std::vector<double> y5{0, 0.84, 0.91, 0.14, -0.76};
  PolynomialOptions wide;
  wide.r_squared_threshold = 1.0;
  wide.criterion = OrderCriterion::adjusted_r_squared;
  const auto limited = forcesense::fit_polynomial_escalating(x5, y5, wide);
  REQUIRE(limited);
  CHECK(limited->reason == OrderReason::data_limited);
  CHECK(limited->order <= 3);

  std::vector<double> lx;
  std::vector<double> ly;
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> noise(0.0, 0.001);
  for (int k = 0; k < 30; ++k) {
    lx.push_back(0.1 * k);
    ly.push_back(2.0 - 0.7 * 0.1 * k + noise(rng));
  }
  PolynomialOptions loose;
  loose.r_squared_threshold = 0.99;
  loose.criterion = OrderCriterion::aicc;
  const auto line = forcesense::fit_polynomial_escalating(lx, ly, loose);
  REQUIRE(line);
  CHECK(line->order == 1);
  CHECK(line->reason == OrderReason::threshold_reached);
}

TEST_CASE("degenerate polynomial input yields the documented errors",
          "[world][fitting][polynomial][degenerate]") {
  const std::vector<double> same_x{1, 1, 1, 1, 1};
  const std::vector<double> y{1, 2, 3, 4, 5};
  const auto flat = forcesense::fit_polynomial(same_x, y, 1);
  REQUIRE(flat.code() == Errc::degenerate);
  check_contains(flat.error().message, "distinct x");
  CHECK(forcesense::fit_polynomial(same_x, y, 0).has_value());
  const std::vector<double> three{0, 1, 2};
  CHECK(forcesense::fit_polynomial(three, three, 2).code() == Errc::too_few_samples);
  CHECK(forcesense::fit_polynomial(three, y, 1).code() == Errc::invalid_argument);
  CHECK(forcesense::fit_polynomial(three, three, -1).code() == Errc::invalid_argument);
  const std::vector<double> nan_y{0, kNaN, 2};
  CHECK(forcesense::fit_polynomial(three, nan_y, 0).code() == Errc::not_finite);
  PolynomialOptions bad;
  bad.max_order = 0;
  CHECK(forcesense::fit_polynomial_escalating(y, y, bad).code() == Errc::invalid_argument);
  bad = PolynomialOptions{};
  bad.r_squared_threshold = 0.0;
  CHECK(forcesense::fit_polynomial_escalating(y, y, bad).code() == Errc::invalid_argument);
  CHECK(forcesense::fit_polynomial_escalating(same_x, y).code() == Errc::degenerate);
}

TEST_CASE("line and plane fits with weights of 1e300 give the unit-weight covariances",
          "[world][fitting][line][plane]") {
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> n(0.0, 1e-3);
  std::vector<Vector3d> line;
  std::vector<Vector3d> plane;
  std::vector<Vector2d> line2;
  for (int i = 0; i < 12; ++i) {
    line.emplace_back(0.1 * i + n(rng), 0.2 + n(rng), -0.1 + n(rng));
    plane.emplace_back(0.1 * (i % 4) + n(rng), 0.1 * (i / 4) + n(rng), 0.5 + n(rng));
    line2.emplace_back(0.1 * i + n(rng), 0.05 * i + n(rng));
  }
  const std::vector<double> huge(12, 1e300);
  const std::vector<double> ones(12, 1.0);
  {
    const auto a = forcesense::fit_line(std::span<const Vector3d>(line), ones);
    const auto b = forcesense::fit_line(std::span<const Vector3d>(line), huge);
    REQUIRE(a);
    REQUIRE(b);
    CHECK(b->covariance.allFinite());
    CHECK_THAT((b->covariance - a->covariance).norm(), WithinAbs(0.0, 1e-9 * a->covariance.norm()));
    CHECK_THAT(b->sigma, WithinRel(a->sigma * 1e150, 1e-9));  // sigma at unit weight
  }
  {
    const auto a = forcesense::fit_plane(plane, ones);
    const auto b = forcesense::fit_plane(plane, huge);
    REQUIRE(a);
    REQUIRE(b);
    CHECK(b->covariance.allFinite());
    CHECK_THAT((b->covariance - a->covariance).norm(), WithinAbs(0.0, 1e-9 * a->covariance.norm()));
  }
  {
    const auto a = forcesense::fit_line(std::span<const Vector2d>(line2), ones);
    const auto b = forcesense::fit_line(std::span<const Vector2d>(line2), huge);
    REQUIRE(a);
    REQUIRE(b);
    CHECK(b->covariance.allFinite());
    CHECK_THAT((b->covariance - a->covariance).norm(), WithinAbs(0.0, 1e-9 * a->covariance.norm()));
  }
  SECTION("a known noise at weight 1e300 means sd 1e-150 per point") {
    FitOptions known;
    known.point_sd = 1e-3;
    const auto b = forcesense::fit_plane(plane, huge, known);
    REQUIRE(b);
    CHECK(b->covariance.allFinite());
    CHECK_THAT(b->covariance(0, 0), WithinRel(1e-6 / 1.2e301, 1e-9));
  }
}

TEST_CASE("a circle fit of points at 1e200 is refused as an overflow", "[world][fitting][circle]") {
  std::vector<Vector2d> pts;
  for (int i = 0; i < 8; ++i) {
    const double a = 0.3 * i;
    pts.emplace_back(1e200 * std::cos(a), 1e200 * std::sin(a));
  }
  const auto fit = forcesense::fit_circle(std::span<const Vector2d>(pts));
  REQUIRE_FALSE(fit);
  CHECK(fit.code() == Errc::out_of_range);
  check_contains(fit.error().message, "overflow");
  CHECK(fit.error().message.find("nan") == std::string::npos);
}

TEST_CASE("polynomial escalation by default finds a 6-sigma cubic term under a dominant line",
          "[world][fitting][polynomial]") {
  // y = 10x + 0.3x³, x in [-1, 1], 50 points, noise sd 0.05: the cubic coefficient's standard
  // error is ~0.05 (6 sigma), but R² is already 0.9999 at order 1.
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> noise(0.0, 0.05);
  int cubic = 0;
  int adjusted_high = 0;
  constexpr int trials = 100;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> x;
    std::vector<double> y;
    for (int k = 0; k < 50; ++k) {
      const double t = -1.0 + 2.0 * k / 49.0;
      x.push_back(t);
      y.push_back(10.0 * t + 0.3 * t * t * t + noise(rng));
    }
    const auto fit = forcesense::fit_polynomial_escalating(x, y);
    REQUIRE(fit);
    if (trial == 0) {
      INFO(fit->explanation);
      CHECK(fit->explanation.find("R² = 1 (") == std::string::npos);
      check_contains(fit->explanation, "R² = 1 - ");
    }
    cubic += fit->order == 3 ? 1 : 0;
    PolynomialOptions adjusted;
    adjusted.criterion = OrderCriterion::adjusted_r_squared;
    const auto alt = forcesense::fit_polynomial_escalating(x, y, adjusted);
    REQUIRE(alt);
    adjusted_high += alt->order >= 5 ? 1 : 0;
  }
  INFO("BIC chose order 3 in " << cubic << " of 100; adjusted R² chose >= 5 in " << adjusted_high);
  CHECK(cubic >= 85);
  CHECK(adjusted_high > 100 - cubic);  // the default is the better criterion here
}

TEST_CASE("95 % intervals of a polynomial fitted to 6 points cover the truth 95 % of the time",
          "[world][fitting][polynomial]") {
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> noise(0.0, 0.1);
  int t_cover = 0;
  int z_cover = 0;
  constexpr int trials = 4000;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> x;
    std::vector<double> y;
    for (int k = 0; k < 6; ++k) {
      x.push_back(0.2 * k);
      y.push_back(1.0 - 0.5 * x.back() + noise(rng));
    }
    const auto fit = forcesense::fit_polynomial(x, y, 1);
    REQUIRE(fit);
    CHECK(fit->dof == 4.0);
    const double err = std::abs((*fit)(0.9) - (1.0 - 0.45));
    t_cover += err <= fit->confidence_half_width(0.9, 0.95) ? 1 : 0;
    z_cover += err <= 1.959964 * fit->standard_error(0.9) ? 1 : 0;
  }
  INFO("Student t: " << t_cover << " of 4000; normal 1.96: " << z_cover);
  // Binomial sd of the rate at 95 %, 4000 trials: 0.34 %; allow 4 sd.
  CHECK(std::abs(t_cover / 4000.0 - 0.95) < 0.014);
  CHECK(z_cover / 4000.0 < 0.92);  // the normal quantile is optimistic with 4 dof
}
