// WorldModel fed by the fits: fit results converted to features (plane_feature, line_feature,
// circle_feature, hinge_axis, curve_feature) and fused, on synthetic cabinet scenes with known
// truth. Consistency criteria as in model_test.cpp: over 1000 trials every error component lies
// within 3 reported sd in >= 99% of trials and the mean squared Mahalanobis error is within 15%
// of the number of components checked. Noise figures are synthetic (depth camera 2 mm, touches
// 0.2 mm, hand positions 0.5 mm per coordinate).
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <forcesense/world/fit_features.hpp>
#include <forcesense/world/fitting.hpp>
#include <forcesense/world/model.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using forcesense::CircleFeature;
using forcesense::LineFeature;
using forcesense::PlaneFeature;
using forcesense::Source;
using forcesense::tangent_basis;
using forcesense::Vector3;
using forcesense::WorldModel;

namespace {

using forcesense::test::deg;

Vector3 gaussian_vector(std::mt19937& rng, double sd) {
  std::normal_distribution<double> n(0.0, sd);
  return {n(rng), n(rng), n(rng)};
}

Eigen::Vector2d tilts_of(const Vector3& n, Vector3 v) {
  if (n.dot(v) < 0.0) {
    v = -v;
  }
  return tangent_basis(n).transpose() * v / n.dot(v);
}

template <int N>
struct Coverage {
  int trials = 0;
  Eigen::Matrix<int, N, 1> inside = Eigen::Matrix<int, N, 1>::Zero();
  double nees_sum = 0.0;

  void add(const Eigen::Matrix<double, N, 1>& e, const Eigen::Matrix<double, N, N>& P) {
    ++trials;
    for (int i = 0; i < N; ++i) {
      inside(i) += std::abs(e(i)) <= 3.0 * std::sqrt(P(i, i)) ? 1 : 0;
    }
    nees_sum += e.dot(Eigen::LLT<Eigen::Matrix<double, N, N>>(P).solve(e));
  }

  void check() const {
    REQUIRE(trials == 1000);
    for (int i = 0; i < N; ++i) {
      INFO("component " << i << ": " << inside(i) << " of 1000 within 3 sd");
      CHECK(inside(i) >= 990);
    }
    INFO("mean NEES " << nees_sum / trials << ", k = " << N);
    CHECK_THAT(nees_sum / trials, WithinRel(static_cast<double>(N), 0.15));
  }
};

}  // namespace

// The consistency trials check the fusion itself, so they fuse past the gate (which refuses
// ~0.3 % of right measurements); the gate has its own tests in model_test.cpp.
static forcesense::FuseOptions forced() {
  forcesense::FuseOptions o;
  o.force = true;
  return o;
}

TEST_CASE("a door face seen by the camera and touched four times fuses consistently",
          "[world][model][fits][plane]") {
  // Door face about 0.9 m ahead, yawed; 30 cloud points on a 0.3 m square (2 mm) and 4 touches
  // on a 0.1 m square (0.2 mm), both fitted with fit_plane at the known noise.
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Coverage<3> fused_cov;
  Coverage<3> touch_cov;
  for (int trial = 0; trial < 1000; ++trial) {
    const double yaw = 0.3 * u(rng);
    const Vector3 n_true(std::cos(yaw), std::sin(yaw), 0.0);
    const Vector3 centre(0.9, -0.1 + 0.05 * u(rng), 0.75);
    const Eigen::Matrix<double, 3, 2> face = tangent_basis(n_true);
    std::vector<Vector3> cloud;
    for (int i = 0; i < 30; ++i) {
      cloud.push_back(centre + face * Eigen::Vector2d(0.15 * u(rng), 0.15 * u(rng)) +
                      gaussian_vector(rng, 2e-3));
    }
    std::vector<Vector3> touches;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d corner((i & 1) ? 0.05 : -0.05, (i & 2) ? 0.05 : -0.05);
      touches.push_back(centre + face * corner + gaussian_vector(rng, 0.2e-3));
    }
    forcesense::FitOptions cam;
    cam.point_sd = 2e-3;
    forcesense::FitOptions hand;
    hand.point_sd = 0.2e-3;
    auto seen = forcesense::fit_plane(cloud, {}, cam);
    auto felt = forcesense::fit_plane(touches, {}, hand);
    REQUIRE(seen.has_value());
    REQUIRE(felt.has_value());
    WorldModel model;
    REQUIRE(model.add("door_face", forcesense::plane_feature(*seen), Source::vision, 0.0).ok());
    const PlaneFeature touch = forcesense::plane_feature(*felt);
    REQUIRE(model.fuse("door_face", touch, Source::touch, 1.0, forced()).ok());
    const PlaneFeature& f = *model.find<PlaneFeature>("door_face");
    const double d_true = n_true.dot(centre);
    auto error = [&](const PlaneFeature& p) {
      const double s = p.normal.dot(n_true) < 0.0 ? -1.0 : 1.0;
      Eigen::Vector3d e;
      e << tilts_of(p.normal, n_true), s * d_true - p.offset;
      return e;
    };
    fused_cov.add(error(f), f.covariance);
    touch_cov.add(error(touch), touch.covariance);
  }
  fused_cov.check();
  touch_cov.check();
}

TEST_CASE("a door edge seen and touched fuses consistently as a line",
          "[world][model][fits][line]") {
  // A vertical door edge: 20 cloud points over 0.5 m (2 mm), 5 touches over 0.3 m (0.2 mm).
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Coverage<4> stats;
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3 u_true = Vector3(0.02 * u(rng), 0.02 * u(rng), 1.0).normalized();
    const Vector3 p_true(0.9, 0.35 + 0.05 * u(rng), 0.75);
    std::vector<Vector3> cloud;
    for (int i = 0; i < 20; ++i) {
      cloud.push_back(p_true + u_true * (-0.25 + 0.5 * i / 19.0) + gaussian_vector(rng, 2e-3));
    }
    std::vector<Vector3> touches;
    for (int i = 0; i < 5; ++i) {
      touches.push_back(p_true + u_true * (0.1 + 0.075 * i) + gaussian_vector(rng, 0.2e-3));
    }
    forcesense::FitOptions cam;
    cam.point_sd = 2e-3;
    forcesense::FitOptions hand;
    hand.point_sd = 0.2e-3;
    auto seen = forcesense::fit_line(cloud, {}, cam);
    auto felt = forcesense::fit_line(touches, {}, hand);
    REQUIRE(seen.has_value());
    REQUIRE(felt.has_value());
    WorldModel model;
    REQUIRE(model.add("door_edge", forcesense::line_feature(*seen), Source::vision, 0.0).ok());
    REQUIRE(model.fuse("door_edge", forcesense::line_feature(*felt), Source::touch, 1.0, forced())
                .ok());
    const LineFeature& f = *model.find<LineFeature>("door_edge");
    const Vector3 q =
        p_true + u_true * (f.direction.dot(f.point - p_true) / f.direction.dot(u_true));
    Eigen::Vector4d e;
    e << tilts_of(f.direction, u_true), tangent_basis(f.direction).transpose() * (q - f.point);
    stats.add(e, f.covariance);
  }
  stats.check();
}

TEST_CASE("the hinge from an operator's prior and the door's 90-degree arc is consistent",
          "[world][model][fits][circle][cabinet]") {
  // Cabinet step 5: the hand follows the door's arc to 90 degrees; 50 Global x, y positions
  // (0.5 mm) fitted with the geometric circle fit. The prior (operator: hinge about 0.45 m from
  // the latch along the face, 3 cm, radius 2 cm) is drawn around the truth. The hinge is
  // vertical and the arc's height known, so the check is on (centre x, centre y, radius).
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Coverage<3> stats;
  const double r_true = 0.45;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector2d c_true(0.9 + 0.05 * u(rng), 0.35 + 0.05 * u(rng));
    const double start = -std::numbers::pi / 2.0 + 0.2 * u(rng);
    std::vector<Eigen::Vector2d> arc;
    for (int i = 0; i < 50; ++i) {
      const double a = start + (90.0 * deg) * i / 49.0;
      arc.push_back(c_true + r_true * Eigen::Vector2d(std::cos(a), std::sin(a)) +
                    0.5e-3 * Eigen::Vector2d(g(rng), g(rng)));
    }
    forcesense::CircleFitOptions opt;
    opt.point_sd = 0.5e-3;
    auto fit = forcesense::fit_circle(arc, forcesense::CircleMethod::geometric, opt);
    REQUIRE(fit.has_value());
    CircleFeature prior;
    prior.centre = Vector3(c_true.x() + 0.03 * g(rng), c_true.y() + 0.03 * g(rng), 0.75);
    prior.radius = r_true + 0.02 * g(rng);
    prior.covariance = (Eigen::Matrix<double, 6, 1>() << 9e-4, 9e-4, 1e-6, 4e-4, 3e-4, 3e-4)
                           .finished()
                           .asDiagonal();
    WorldModel model;
    REQUIRE(model.add("door_arc", prior, Source::operator_input, 0.0).ok());
    const CircleFeature touch = forcesense::circle_feature(*fit, 0.75, 1e-3, 1.0 * deg);
    REQUIRE(model.fuse("door_arc", touch, Source::touch, 1.0).ok());
    const CircleFeature& f = *model.find<CircleFeature>("door_arc");
    Eigen::Vector3d e(c_true.x() - f.centre.x(), c_true.y() - f.centre.y(), r_true - f.radius);
    Eigen::Matrix3d P;
    const int idx[3] = {0, 1, 3};
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        P(i, j) = f.covariance(idx[i], idx[j]);
      }
    }
    stats.add(e, P);
    if (trial == 0) {
      // The hinge axis through the fused centre: vertical, with the centre's x-y uncertainty.
      const LineFeature hinge = forcesense::hinge_axis(f);
      CHECK_THAT((hinge.point - f.centre).norm(), WithinAbs(0.0, 0.0));
      CHECK_THAT(std::abs(hinge.direction.z()), WithinAbs(1.0, 1e-6));
      const auto B = tangent_basis(hinge.direction);
      const Eigen::Matrix2d across = B.transpose() * f.covariance.topLeftCorner<3, 3>() * B;
      CHECK_THAT((hinge.covariance.bottomRightCorner<2, 2>() - across).norm(),
                 WithinAbs(0.0, 1e-18));
      CHECK_THAT(
          (hinge.covariance.topLeftCorner<2, 2>() - f.covariance.bottomRightCorner<2, 2>()).norm(),
          WithinAbs(0.0, 1e-18));
    }
  }
  stats.check();
}

TEST_CASE("hinge_axis carries the circle's covariance to the line's chart",
          "[world][model][fits][line]") {
  // Monte Carlo: perturb a tilted circle in its chart, take the line through the centre along
  // the axis, and read its chart coordinates from the documented formulas; the sample
  // covariance must match hinge_axis's (2e5 samples: ~0.3% sampling error per entry).
  CircleFeature c;
  c.centre = Vector3(0.9, 0.35, 0.75);
  c.axis = Vector3(0.1, -0.05, 1.0).normalized();
  c.radius = 0.45;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Identity();
  A(0, 4) = 0.5;
  A(2, 5) = -0.3;
  A(1, 2) = 0.4;
  const Eigen::Matrix<double, 6, 1> sd =
      (Eigen::Matrix<double, 6, 1>() << 2e-3, 3e-3, 1e-3, 1e-3, 1e-3, 2e-3).finished();
  c.covariance = sd.asDiagonal() * A * A.transpose() * sd.asDiagonal();
  const LineFeature h = forcesense::hinge_axis(c);
  const Eigen::Matrix<double, 6, 6> L =
      Eigen::LLT<Eigen::Matrix<double, 6, 6>>(c.covariance).matrixL();
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  const int count = 200000;
  const auto B = tangent_basis(c.axis);
  for (int i = 0; i < count; ++i) {
    Eigen::Matrix<double, 6, 1> w;
    for (int k = 0; k < 6; ++k) {
      w(k) = g(rng);
    }
    w = L * w;
    const Vector3 centre = c.centre + w.head<3>();
    const Vector3 axis = (c.axis + B * w.tail<2>()).normalized();
    const Vector3 q = centre + axis * (c.axis.dot(c.centre - centre) / c.axis.dot(axis));
    Eigen::Vector4d e;
    e << tilts_of(c.axis, axis), B.transpose() * (q - c.centre);
    S += e * e.transpose();
  }
  S /= count;
  for (int i = 0; i < 4; ++i) {
    INFO("row " << i);
    CHECK_THAT(S(i, i), WithinRel(h.covariance(i, i), 0.02));
  }
  CHECK_THAT((S - h.covariance).norm(), WithinAbs(0.0, 0.02 * h.covariance.norm()));
}

TEST_CASE("curve_feature keeps a polynomial fit's values and standard errors in a new scaling",
          "[world][model][fits][curve]") {
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> g(0.0, 1e-3);
  std::vector<double> x;
  std::vector<double> y;
  for (int i = 0; i < 40; ++i) {
    const double xi = 0.2 + 0.01 * i;
    x.push_back(xi);
    y.push_back(0.1 - 0.3 * xi + 0.5 * xi * xi + g(rng));
  }
  auto fit = forcesense::fit_polynomial(x, y, 2);
  REQUIRE(fit.has_value());
  auto same = forcesense::curve_feature(*fit);
  auto rescaled = forcesense::curve_feature(*fit, 0.0, 1.0);
  REQUIRE(same.has_value());
  REQUIRE(rescaled.has_value());
  CHECK(rescaled->order() == 2);
  for (double xi : {0.0, 0.25, 0.4, 0.7}) {
    CHECK_THAT((*same)(xi), WithinAbs((*fit)(xi), 1e-12));
    CHECK_THAT((*rescaled)(xi), WithinAbs((*fit)(xi), 1e-12));
    const Eigen::Vector3d v(1.0, xi, xi * xi);  // powers of t' = x
    const double se = std::sqrt(v.dot(Eigen::Matrix3d(rescaled->covariance) * v));
    CHECK_THAT(se, WithinRel(fit->standard_error(xi), 1e-9));
  }
  // In powers of x the coefficients are the fit's power_coefficients().
  CHECK_THAT((Eigen::VectorXd(rescaled->coefficients) - fit->power_coefficients()).norm(),
             WithinAbs(0.0, 1e-12));
  SECTION("curves in different scalings do not fuse; in one scaling they do") {
    WorldModel model;
    REQUIRE(model.add("profile", *same, Source::vision, 0.0).ok());
    CHECK(model.fuse("profile", *rescaled, Source::touch, 1.0).status ==
          forcesense::FuseStatus::incompatible);
    // The same fit again is the same evidence: refused.
    auto again = forcesense::curve_feature(*fit, same->x_offset, same->x_scale);
    REQUIRE(again.has_value());
    CHECK(model.fuse("profile", *again, Source::touch, 1.0).status ==
          forcesense::FuseStatus::rejected_duplicate);
    // A fit to new samples of the same curve, in the prior's scaling, fuses.
    std::vector<double> y2;
    for (const double xi : x) {
      y2.push_back(0.1 - 0.3 * xi + 0.5 * xi * xi + g(rng));
    }
    auto fit2 = forcesense::fit_polynomial(x, y2, 2);
    REQUIRE(fit2.has_value());
    auto independent = forcesense::curve_feature(*fit2, same->x_offset, same->x_scale);
    REQUIRE(independent.has_value());
    CHECK(model.fuse("profile", *independent, Source::touch, 2.0).ok());
  }
  SECTION("bad scalings are refused") {
    CHECK(forcesense::curve_feature(*fit, 0.0, 0.0).code() == forcesense::Errc::invalid_argument);
    CHECK(forcesense::curve_feature(*fit, std::nan(""), 1.0).code() ==
          forcesense::Errc::not_finite);
  }
}
