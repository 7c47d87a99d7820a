// WorldModel: fusion of a vision prior with a touch measurement on synthetic scenes with known
// truth (every feature kind, 1000 trials each), closed-form checks, queries by name, provenance.
//
// Consistency criteria, per feature kind over 1000 trials (truth, prior and measurement drawn
// afresh each trial, measurement signs flipped at random for the sign-free kinds):
//  - every component of the fused error lies within 3 reported standard deviations in >= 99% of
//    trials (the Gaussian rate is 99.73%; 1000 trials give a binomial sd of 0.16%);
//  - the squared Mahalanobis error (NEES) lies below the chi-square quantile of the same
//    probability, 99.73%, for k = dof, in >= 99% of trials;
//  - the mean NEES is within 15% of k, so the covariance is neither inflated nor optimistic
//    (sd of the mean for 1000 trials: sqrt(2k/1000), 2.6% of k for k = 3, 1.8% for k = 6);
//  - the reported innovation NIS has mean within 15% of k as well.
// The errors are computed here from the charts documented in model.hpp, not with the model's
// own local().
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <forcesense/world/model.hpp>

#include "support/catch.hpp"
#include "support/checks.hpp"
#include "support/definiteness.hpp"
#include "support/numbers.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using forcesense::CircleFeature;
using forcesense::CurveFeature;
using forcesense::Errc;
using forcesense::FrameFeature;
using forcesense::FuseStatus;
using forcesense::Isometry3;
using forcesense::LineFeature;
using forcesense::Matrix3;
using forcesense::PlaneFeature;
using forcesense::PointFeature;
using forcesense::Source;
using forcesense::tangent_basis;
using forcesense::Vector3;
using forcesense::WorldModel;

namespace {

using forcesense::test::check_contains;
using forcesense::test::deg;

// Chi-square CDF for integer k by the recurrence P(k+2, x) = P(k, x) - (x/2)^(k/2) e^(-x/2) /
// Γ(k/2 + 1), from P(1, x) = erf(sqrt(x/2)) and P(2, x) = 1 - e^(-x/2).
double chi2_cdf(int k, double x) {
  double p = (k % 2 == 1) ? std::erf(std::sqrt(x / 2.0)) : 1.0 - std::exp(-x / 2.0);
  for (int j = (k % 2 == 1) ? 1 : 2; j < k; j += 2) {
    const double h = j / 2.0;
    p -= std::pow(x / 2.0, h) * std::exp(-x / 2.0) / std::tgamma(h + 1.0);
  }
  return p;
}

double chi2_quantile(int k, double prob) {
  double lo = 0.0;
  double hi = 200.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi2_cdf(k, mid) < prob ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

const double three_sigma_probability = std::erf(3.0 / std::sqrt(2.0));  // 0.99730

// The consistency trials check the filter itself, so they fuse past the gate (which would refuse
// ~0.3 % of them); the gate has its own tests.
forcesense::FuseOptions forced_fuse() {
  forcesense::FuseOptions o;
  o.force = true;
  return o;
}

// A random covariance with the given standard deviations and random correlations up to ~0.5.
template <int N>
Eigen::Matrix<double, N, N> random_covariance(std::mt19937& rng,
                                              const Eigen::Matrix<double, N, 1>& sd) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix<double, N, N> A;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      A(i, j) = u(rng);
    }
  }
  Eigen::Matrix<double, N, N> C =
      0.5 * A * A.transpose() / N + Eigen::Matrix<double, N, N>::Identity();
  const Eigen::Matrix<double, N, 1> s = C.diagonal().cwiseSqrt().cwiseInverse();
  C = s.asDiagonal() * C * s.asDiagonal();
  return sd.asDiagonal() * C * sd.asDiagonal();
}

template <int N>
Eigen::Matrix<double, N, 1> draw(std::mt19937& rng, const Eigen::Matrix<double, N, N>& cov) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, N, 1> w;
  for (int i = 0; i < N; ++i) {
    w(i) = n(rng);
  }
  return Eigen::LLT<Eigen::Matrix<double, N, N>>(cov).matrixL() * w;
}

Vector3 tilt(const Vector3& n, const Eigen::Vector2d& t) {
  return (n + tangent_basis(n) * t).normalized();
}

// Tilts of v in the projective chart at n (sign of v made to agree with n).
Eigen::Vector2d tilts_about(const Vector3& n, Vector3 v) {
  if (n.dot(v) < 0.0) {
    v = -v;
  }
  return tangent_basis(n).transpose() * v / n.dot(v);
}

Matrix3 so3_exp(const Vector3& phi) {
  const double a = phi.norm();
  return a == 0.0 ? Matrix3::Identity() : Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

// Accumulates the consistency figures of one feature kind.
template <int N>
struct Consistency {
  int trials = 0;
  int inside_3sd_all = 0;
  Eigen::Matrix<int, N, 1> inside_3sd = Eigen::Matrix<int, N, 1>::Zero();
  int inside_ellipsoid = 0;
  double nees_sum = 0.0;
  double nis_sum = 0.0;

  void add(const Eigen::Matrix<double, N, 1>& e, const Eigen::Matrix<double, N, N>& P, double nis) {
    ++trials;
    bool all = true;
    for (int i = 0; i < N; ++i) {
      const bool in = std::abs(e(i)) <= 3.0 * std::sqrt(P(i, i));
      inside_3sd(i) += in ? 1 : 0;
      all = all && in;
    }
    inside_3sd_all += all ? 1 : 0;
    const double nees = e.dot(Eigen::LLT<Eigen::Matrix<double, N, N>>(P).solve(e));
    inside_ellipsoid += nees <= chi2_quantile(N, three_sigma_probability) ? 1 : 0;
    nees_sum += nees;
    nis_sum += nis;
  }

  void check() const {
    REQUIRE(trials == 1000);
    for (int i = 0; i < N; ++i) {
      INFO("component " << i << ": " << inside_3sd(i) << " of 1000 within 3 sd");
      CHECK(inside_3sd(i) >= 990);
    }
    INFO("all components within 3 sd in " << inside_3sd_all << " of 1000");
    INFO("inside the 99.73% ellipsoid in " << inside_ellipsoid << " of 1000");
    CHECK(inside_ellipsoid >= 990);
    INFO("mean NEES " << nees_sum / trials << ", mean NIS " << nis_sum / trials << ", k = " << N);
    CHECK_THAT(nees_sum / trials, WithinRel(static_cast<double>(N), 0.15));
    CHECK_THAT(nis_sum / trials, WithinRel(static_cast<double>(N), 0.15));
  }
};

// Re-expresses a covariance whose rows first..first+1 are tilts at direction m in the chart at
// direction f (within a few degrees, either sign): tilts map through s B(f)^T B(m), s = sign(f·m);
// `flip_row` (if >= 0) is a signed offset that changes sign with the direction (a plane's d).
template <int N>
Eigen::Matrix<double, N, N> tilts_to_chart(const Eigen::Matrix<double, N, N>& cov,
                                           const Vector3& m,
                                           const Vector3& f,
                                           int first,
                                           int flip_row = -1) {
  const double s = f.dot(m) < 0.0 ? -1.0 : 1.0;
  Eigen::Matrix<double, N, N> G = Eigen::Matrix<double, N, N>::Identity();
  G.template block<2, 2>(first, first) = s * tangent_basis(f).transpose() * tangent_basis(m);
  if (flip_row >= 0) {
    G(flip_row, flip_row) = s;
  }
  return G * cov * G.transpose();
}

}  // namespace

TEST_CASE("chi-square helper matches tabulated quantiles", "[world][model][self-test]") {
  // Tabulated 97.5% quantiles (Abramowitz and Stegun, table 26.8): k=3 9.348, k=4 11.143,
  // k=6 14.449.
  CHECK_THAT(chi2_quantile(3, 0.975), WithinAbs(9.348, 1e-3));
  CHECK_THAT(chi2_quantile(4, 0.975), WithinAbs(11.143, 1e-3));
  CHECK_THAT(chi2_quantile(6, 0.975), WithinAbs(14.449, 1e-3));
}

TEST_CASE("the tangent basis is orthonormal and right-handed with n", "[world][model]") {
  std::mt19937 rng(Catch::rngSeed());
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Vector3 n = Vector3(g(rng), g(rng), g(rng)).normalized();
    const auto B = tangent_basis(n);
    CHECK_THAT((B.transpose() * B - Eigen::Matrix2d::Identity()).norm(), WithinAbs(0.0, 1e-14));
    CHECK_THAT((B.transpose() * n).norm(), WithinAbs(0.0, 1e-14));
    CHECK_THAT((B.col(0).cross(B.col(1)) - n).norm(), WithinAbs(0.0, 1e-14));
  }
}

TEST_CASE("fusing two points equals the closed-form information-weighted mean",
          "[world][model][point]") {
  std::mt19937 rng(Catch::rngSeed());
  WorldModel model;
  PointFeature vision;
  vision.position = Vector3(0.9, -0.1, 0.75);
  vision.covariance = random_covariance<3>(rng, Vector3(10e-3, 10e-3, 5e-3));
  REQUIRE(model.add("latch", vision, Source::vision, 1.0).ok());
  PointFeature touch;
  touch.position = Vector3(0.905, -0.097, 0.752);
  touch.covariance = random_covariance<3>(rng, Vector3(1e-3, 2e-3, 1e-3));
  const auto r = model.fuse("latch", touch, Source::touch, 2.0);
  REQUIRE(r.ok());
  const Matrix3 Yv = vision.covariance.inverse();
  const Matrix3 Yt = touch.covariance.inverse();
  const Matrix3 P = (Yv + Yt).inverse();
  const Vector3 x = P * (Yv * vision.position + Yt * touch.position);
  const PointFeature* f = model.find<PointFeature>("latch");
  REQUIRE(f != nullptr);
  CHECK_THAT((f->position - x).norm(), WithinAbs(0.0, 1e-12));
  CHECK_THAT((f->covariance - P).norm(), WithinAbs(0.0, 1e-14));
  const Vector3 z = touch.position - vision.position;
  CHECK_THAT(r.nis, WithinRel(z.dot((vision.covariance + touch.covariance).inverse() * z), 1e-9));
  CHECK(forcesense::test::eigenvalues_above(vision.covariance - f->covariance, 0.0));
  CHECK(forcesense::test::eigenvalues_above(touch.covariance - f->covariance, 0.0));

  SECTION("n independent touches of equal covariance shrink it to (Yv + n Yt)^-1") {
    for (int i = 1; i < 10; ++i) {
      PointFeature next = touch;
      next.position.x() += 1e-5 * i;  // another touch: a different value
      REQUIRE(model.fuse("latch", next, Source::touch, 2.0 + i).ok());
    }
    const Matrix3 P10 = (Yv + 10.0 * Yt).inverse();
    CHECK_THAT((model.find<PointFeature>("latch")->covariance - P10).norm(), WithinAbs(0.0, 1e-14));
    CHECK(model.find_record("latch")->measurements == 11);
  }
}

TEST_CASE("point fusion is consistent: error within the reported 3 sigma in >= 99% of 1000 trials",
          "[world][model][point][fusion]") {
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Consistency<3> stats;
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3 truth(0.9 + 0.1 * u(rng), 0.1 * u(rng), 0.75 + 0.1 * u(rng));
    PointFeature vision;
    vision.covariance = random_covariance<3>(rng, Vector3(10e-3, 10e-3, 5e-3));
    vision.position = truth + draw<3>(rng, vision.covariance);
    PointFeature touch;
    touch.covariance = random_covariance<3>(rng, Vector3(1e-3, 3e-3, 1e-3));
    touch.position = truth + draw<3>(rng, touch.covariance);
    WorldModel model(4);
    REQUIRE(model.add("latch", vision, Source::vision, 0.0).ok());
    const auto r = model.fuse("latch", touch, Source::touch, 1.0, forced_fuse());
    REQUIRE(r.ok());
    const PointFeature& f = *model.find<PointFeature>("latch");
    stats.add(truth - f.position, f.covariance, r.nis);
  }
  stats.check();
}

TEST_CASE("plane fusion is consistent and shrinks the covariance",
          "[world][model][plane][fusion]") {
  // A door face seen by the camera (tilt sd 2 degrees, offset sd 10 mm) and then touched
  // (tilt sd 0.5 degrees, offset sd 0.5 mm); the touch's normal sign is random.
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Consistency<3> stats;
  for (int trial = 0; trial < 1000; ++trial) {
    const double yaw = std::numbers::pi * u(rng);
    const Vector3 n_true = Vector3(std::cos(yaw), std::sin(yaw), 0.05 * u(rng)).normalized();
    const double d_true = n_true.dot(Vector3(0.9, -0.1, 0.75));
    PlaneFeature vision;
    vision.covariance = random_covariance<3>(rng, Vector3(2 * deg, 2 * deg, 10e-3));
    Vector3 w = draw<3>(rng, vision.covariance);
    vision.normal = tilt(n_true, w.head<2>());
    vision.offset = d_true + w(2);
    PlaneFeature touch;
    touch.covariance = random_covariance<3>(rng, Vector3(0.5 * deg, 0.5 * deg, 0.5e-3));
    w = draw<3>(rng, touch.covariance);
    touch.normal = tilt(n_true, w.head<2>());
    touch.offset = d_true + w(2);
    if (u(rng) < 0.0) {
      // Same plane, other sign; the chart at -n has another basis, so carry the covariance.
      const Eigen::Matrix2d J =
          tangent_basis(-touch.normal).transpose() * -tangent_basis(touch.normal);
      Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
      G.topLeftCorner<2, 2>() = J;
      G(2, 2) = -1.0;
      touch.covariance = G * touch.covariance * G.transpose();
      touch.normal = -touch.normal;
      touch.offset = -touch.offset;
    }
    WorldModel model(4);
    REQUIRE(model.add("door_face", vision, Source::vision, 0.0).ok());
    const auto r = model.fuse("door_face", touch, Source::touch, 1.0, forced_fuse());
    REQUIRE(r.ok());
    const PlaneFeature& f = *model.find<PlaneFeature>("door_face");
    Eigen::Vector3d e;
    const double s = f.normal.dot(n_true) < 0.0 ? -1.0 : 1.0;
    e << tilts_about(f.normal, n_true), s * d_true - f.offset;
    stats.add(e, f.covariance, r.nis);
    if (trial < 50) {
      // Fused covariance smaller than either input, both expressed in the fused chart.
      const auto Pv = tilts_to_chart<3>(vision.covariance, vision.normal, f.normal, 0, 2);
      const auto Pt = tilts_to_chart<3>(touch.covariance, touch.normal, f.normal, 0, 2);
      CHECK(forcesense::test::eigenvalues_above(Pv - f.covariance, 0.0));
      CHECK(forcesense::test::eigenvalues_above(Pt - f.covariance, 0.0));
    }
  }
  stats.check();
}

TEST_CASE("line (hinge axis) fusion is consistent", "[world][model][line][fusion]") {
  // A near-vertical hinge axis: camera tilt sd 2 degrees, offsets 20 mm; from the door's arc
  // 0.5 degrees and 3 mm.
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Consistency<4> stats;
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3 u_true = Vector3(0.05 * u(rng), 0.05 * u(rng), 1.0).normalized();
    const Vector3 p_true(0.5 + 0.1 * u(rng), 0.4 + 0.1 * u(rng), 0.7);
    auto measure = [&](const Eigen::Vector4d& sd) {
      LineFeature m;
      m.covariance = random_covariance<4>(rng, sd);
      const Eigen::Vector4d w = draw<4>(rng, m.covariance);
      m.direction = tilt(u_true, w.head<2>());
      m.point = p_true + tangent_basis(u_true) * w.tail<2>();
      return m;
    };
    const LineFeature vision = measure(Eigen::Vector4d(2 * deg, 2 * deg, 20e-3, 20e-3));
    LineFeature touch = measure(Eigen::Vector4d(0.5 * deg, 0.5 * deg, 3e-3, 3e-3));
    if (u(rng) < 0.0) {
      // Same line, other sign: the chart at -u has its own basis.
      const Eigen::Matrix2d J =
          tangent_basis(-touch.direction).transpose() * tangent_basis(touch.direction);
      Eigen::Matrix4d G = Eigen::Matrix4d::Zero();
      G.topLeftCorner<2, 2>() = -J;
      G.bottomRightCorner<2, 2>() = J;
      touch.covariance = G * touch.covariance * G.transpose();
      touch.direction = -touch.direction;
    }
    WorldModel model(4);
    REQUIRE(model.add("hinge", vision, Source::vision, 0.0).ok());
    const auto r = model.fuse("hinge", touch, Source::touch, 1.0, forced_fuse());
    REQUIRE(r.ok());
    const LineFeature& f = *model.find<LineFeature>("hinge");
    // Where the true line crosses the plane through f.point perpendicular to f.direction.
    const Vector3 q =
        p_true + u_true * (f.direction.dot(f.point - p_true) / f.direction.dot(u_true));
    Eigen::Vector4d e;
    e << tilts_about(f.direction, u_true), tangent_basis(f.direction).transpose() * (q - f.point);
    stats.add(e, f.covariance, r.nis);
  }
  stats.check();
}

TEST_CASE("circle (door arc and hinge) fusion is consistent and shrinks the covariance",
          "[world][model][circle][fusion]") {
  // The latch's arc about the hinge: radius 0.45 m (cabinet door), axis near vertical.
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Consistency<6> stats;
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3 c_true(0.5 + 0.1 * u(rng), 0.4 + 0.1 * u(rng), 0.75);
    const double r_true = 0.45;
    const Vector3 a_true = Vector3(0.03 * u(rng), 0.03 * u(rng), 1.0).normalized();
    auto measure = [&](const Eigen::Matrix<double, 6, 1>& sd) {
      CircleFeature m;
      m.covariance = random_covariance<6>(rng, sd);
      const Eigen::Matrix<double, 6, 1> w = draw<6>(rng, m.covariance);
      m.centre = c_true + w.head<3>();
      m.radius = r_true + w(3);
      m.axis = tilt(a_true, w.tail<2>());
      return m;
    };
    Eigen::Matrix<double, 6, 1> sd_v;
    sd_v << 20e-3, 20e-3, 20e-3, 10e-3, 2 * deg, 2 * deg;
    Eigen::Matrix<double, 6, 1> sd_t;
    sd_t << 3e-3, 3e-3, 5e-3, 2e-3, 1 * deg, 1 * deg;
    const CircleFeature vision = measure(sd_v);
    CircleFeature touch = measure(sd_t);
    if (u(rng) < 0.0) {
      const Eigen::Matrix2d J = tangent_basis(-touch.axis).transpose() * -tangent_basis(touch.axis);
      Eigen::Matrix<double, 6, 6> G = Eigen::Matrix<double, 6, 6>::Identity();
      G.bottomRightCorner<2, 2>() = J;
      touch.covariance = G * touch.covariance * G.transpose();
      touch.axis = -touch.axis;
    }
    WorldModel model(4);
    REQUIRE(model.add("door_arc", vision, Source::vision, 0.0).ok());
    const auto r = model.fuse("door_arc", touch, Source::touch, 1.0, forced_fuse());
    REQUIRE(r.ok());
    const CircleFeature& f = *model.find<CircleFeature>("door_arc");
    Eigen::Matrix<double, 6, 1> e;
    e << c_true - f.centre, r_true - f.radius, tilts_about(f.axis, a_true);
    stats.add(e, f.covariance, r.nis);
    if (trial < 50) {
      const auto Pv = tilts_to_chart<6>(vision.covariance, vision.axis, f.axis, 4);
      const auto Pt = tilts_to_chart<6>(touch.covariance, touch.axis, f.axis, 4);
      CHECK(forcesense::test::eigenvalues_above(Pv - f.covariance, 0.0));
      CHECK(forcesense::test::eigenvalues_above(Pt - f.covariance, 0.0));
    }
  }
  stats.check();
}

TEST_CASE("frame fusion is consistent", "[world][model][frame][fusion]") {
  // A workpiece frame from vision (1 cm, 2 degrees) and from touches (1 mm, 0.3 degrees).
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Consistency<6> stats;
  for (int trial = 0; trial < 1000; ++trial) {
    Eigen::Quaterniond qt(u(rng), u(rng), u(rng), u(rng));
    qt.normalize();
    Isometry3 T_true = Isometry3::Identity();
    T_true.linear() = qt.toRotationMatrix();
    T_true.translation() = Vector3(0.9, -0.1, 0.75) + 0.1 * Vector3(u(rng), u(rng), u(rng));
    auto measure = [&](double sd_p, double sd_r) {
      FrameFeature m;
      Eigen::Matrix<double, 6, 1> sd;
      sd << sd_p, sd_p, sd_p, sd_r, sd_r, sd_r;
      m.covariance = random_covariance<6>(rng, sd);
      const Eigen::Matrix<double, 6, 1> w = draw<6>(rng, m.covariance);
      m.T_world_frame.translation() = T_true.translation() + w.head<3>();
      m.T_world_frame.linear() = so3_exp(w.tail<3>()) * T_true.linear();
      return m;
    };
    const FrameFeature vision = measure(10e-3, 2 * deg);
    const FrameFeature touch = measure(1e-3, 0.3 * deg);
    WorldModel model(4);
    REQUIRE(model.add("workpiece", vision, Source::vision, 0.0).ok());
    const auto r = model.fuse("workpiece", touch, Source::touch, 1.0, forced_fuse());
    REQUIRE(r.ok());
    const FrameFeature& f = *model.find<FrameFeature>("workpiece");
    const Eigen::AngleAxisd aa(T_true.linear() * f.T_world_frame.linear().transpose());
    Eigen::Matrix<double, 6, 1> e;
    e << T_true.translation() - f.T_world_frame.translation(), aa.angle() * aa.axis();
    stats.add(e, f.covariance, r.nis);
    if (trial < 50) {
      CHECK(forcesense::test::eigenvalues_above(vision.covariance - f.covariance, 0.0));
      CHECK(forcesense::test::eigenvalues_above(touch.covariance - f.covariance, 0.0));
    }
  }
  stats.check();
}

TEST_CASE("curve fusion is consistent and refuses another order", "[world][model][curve][fusion]") {
  std::mt19937 rng(Catch::rngSeed());
  Consistency<3> stats;
  const Eigen::Vector3d truth(0.1, -0.3, 0.05);
  for (int trial = 0; trial < 1000; ++trial) {
    CurveFeature vision;
    const Eigen::Matrix3d Pv = random_covariance<3>(rng, Eigen::Vector3d(0.01, 0.02, 0.01));
    vision.covariance = Pv;
    vision.coefficients = truth + draw<3>(rng, Pv);
    CurveFeature touch;
    const Eigen::Matrix3d Pt = random_covariance<3>(rng, Eigen::Vector3d(0.002, 0.005, 0.004));
    touch.covariance = Pt;
    touch.coefficients = truth + draw<3>(rng, Pt);
    WorldModel model(2);
    REQUIRE(model.add("profile", vision, Source::vision, 0.0).ok());
    const auto r = model.fuse("profile", touch, Source::touch, 1.0, forced_fuse());
    REQUIRE(r.ok());
    const CurveFeature& f = *model.find<CurveFeature>("profile");
    REQUIRE(f.order() == 2);
    const Eigen::Vector3d e = truth - Eigen::Vector3d(f.coefficients);
    stats.add(e, Eigen::Matrix3d(f.covariance), r.nis);
    if (trial == 0) {
      CurveFeature linear;
      linear.coefficients = Eigen::Vector2d(0.1, -0.3);
      linear.covariance = Eigen::Matrix2d::Identity() * 1e-4;
      CHECK(model.fuse("profile", linear, Source::touch, 2.0).status == FuseStatus::incompatible);
      CHECK_THAT(
          f(2.0),
          WithinAbs(f.coefficients(0) + 2.0 * f.coefficients(1) + 4.0 * f.coefficients(2), 1e-15));
    }
  }
  stats.check();
}

TEST_CASE("features are queried by name and a missing name or kind is a clear error",
          "[world][model][query]") {
  WorldModel model(3);
  PlaneFeature face;
  face.normal = Vector3(2, 0, 0);  // normalised on add
  face.offset = 1.8;
  face.covariance = Eigen::Vector3d(1e-4, 1e-4, 1e-6).asDiagonal();
  REQUIRE(model.add("door_face", face, Source::vision, 3.5).ok());
  PointFeature latch;
  latch.position = Vector3(0.9, 0.0, 0.75);
  latch.covariance = Matrix3::Identity() * 1e-6;
  REQUIRE(model.add("latch", latch, Source::operator_input, 4.0).ok());

  auto plane = model.get<PlaneFeature>("door_face");
  REQUIRE(plane.has_value());
  CHECK_THAT((plane->normal - Vector3::UnitX()).norm(), WithinAbs(0.0, 1e-15));
  CHECK_THAT(plane->offset, WithinAbs(0.9, 1e-15));
  CHECK(model.contains("latch"));
  CHECK_FALSE(model.contains("hinge"));
  CHECK(model.size() == 2);

  auto missing = model.get<PointFeature>("hinge");
  REQUIRE_FALSE(missing.has_value());
  CHECK(missing.code() == Errc::invalid_argument);
  check_contains(missing.error().message, "no feature named 'hinge'");
  check_contains(missing.error().message, "door_face, latch");
  CHECK(model.find<PointFeature>("hinge") == nullptr);

  auto wrong = model.get<PointFeature>("door_face");
  REQUIRE_FALSE(wrong.has_value());
  check_contains(wrong.error().message, "'door_face' is a plane, not a point");
  CHECK(model.find<PointFeature>("door_face") == nullptr);
  CHECK(model.record("door_face")->kind() == forcesense::FeatureKind::plane);

  SECTION("adding a duplicate, a bad name or past capacity is refused") {
    auto s = model.add("latch", latch, Source::touch, 5.0);
    CHECK(s.code() == Errc::invalid_argument);
    check_contains(s.error().message, "exists already");
    s = model.add("", latch, Source::touch, 5.0);
    CHECK(s.code() == Errc::invalid_argument);
    s = model.add(std::string(32, 'a'), latch, Source::touch, 5.0);
    check_contains(s.error().message, "32 characters");
    REQUIRE(model.add(std::string(31, 'a'), latch, Source::touch, 5.0).ok());
    s = model.add("one_more", latch, Source::touch, 5.0);
    CHECK(s.code() == Errc::out_of_range);
    check_contains(s.error().message, "capacity 3");
  }
  SECTION("adding invalid values or covariances is refused") {
    PointFeature bad = latch;
    bad.position.x() = std::numeric_limits<double>::quiet_NaN();
    CHECK(model.add("bad", bad, Source::touch, 5.0).code() == Errc::invalid_argument);
    bad = latch;
    bad.covariance(0, 0) = -1.0;
    CHECK(model.add("bad", bad, Source::touch, 5.0).code() == Errc::ill_conditioned);
    bad = latch;
    bad.covariance(0, 1) = 1e-7;  // not symmetric
    CHECK(model.add("bad", bad, Source::touch, 5.0).code() == Errc::ill_conditioned);
    CircleFeature c;
    c.radius = -0.4;
    CHECK(model.add("bad", c, Source::touch, 5.0).code() == Errc::invalid_argument);
    CHECK(model.size() == 2);
  }
}

TEST_CASE("provenance and time are recorded and a failed fusion changes nothing",
          "[world][model][provenance]") {
  WorldModel model;
  PlaneFeature vision;
  vision.normal = Vector3(1, 0.02, 0).normalized();
  vision.offset = 0.9;
  vision.covariance = Eigen::Vector3d(4e-4, 4e-4, 1e-4).asDiagonal();
  REQUIRE(model.add("door_face", vision, Source::vision, 10.0).ok());
  const auto* rec = model.find_record("door_face");
  REQUIRE(rec != nullptr);
  CHECK(rec->source == Source::vision);
  CHECK(rec->has_source(Source::vision));
  CHECK_FALSE(rec->has_source(Source::touch));
  CHECK(rec->time == 10.0);
  CHECK(rec->measurements == 1);

  PlaneFeature touch = vision;
  touch.normal = Vector3::UnitX();
  touch.offset = 0.91;
  touch.covariance = Eigen::Vector3d(1e-5, 1e-5, 1e-7).asDiagonal();
  REQUIRE(model.fuse("door_face", touch, Source::touch, 12.5).ok());
  CHECK(rec->source == Source::touch);
  CHECK(rec->has_source(Source::vision));
  CHECK(rec->has_source(Source::touch));
  CHECK_FALSE(rec->has_source(Source::operator_input));
  CHECK(rec->time == 12.5);
  CHECK(rec->measurements == 2);
  const PlaneFeature fused = *model.find<PlaneFeature>("door_face");
  // The touch is 100x more certain in the offset: the fused offset is close to it.
  CHECK_THAT(fused.offset, WithinAbs(0.91, 1e-4));

  SECTION("failures") {
    CHECK(model.fuse("door", touch, Source::touch, 13.0).status == FuseStatus::not_found);
    PointFeature p;
    CHECK(model.fuse("door_face", p, Source::touch, 13.0).status == FuseStatus::wrong_kind);
    PlaneFeature bad = touch;
    bad.normal = Vector3::Zero();
    CHECK(model.fuse("door_face", bad, Source::touch, 13.0).status == FuseStatus::invalid_value);
    bad = touch;
    bad.covariance(2, 2) = 0.0;
    CHECK(model.fuse("door_face", bad, Source::touch, 13.0).status == FuseStatus::bad_covariance);
    bad = touch;
    bad.normal = Vector3::UnitY();  // 89 degrees from the estimate
    CHECK(model.fuse("door_face", bad, Source::touch, 13.0).status == FuseStatus::incompatible);
    CHECK(model.fuse("door_face", touch, Source::touch, std::numeric_limits<double>::infinity())
              .status == FuseStatus::invalid_value);
    const PlaneFeature after = *model.find<PlaneFeature>("door_face");
    CHECK(after.normal == fused.normal);
    CHECK(after.offset == fused.offset);
    CHECK(after.covariance == fused.covariance);
    CHECK(rec->measurements == 2);
    CHECK(rec->time == 12.5);
  }
  SECTION("an operator's replacement overwrites the value and adds the source") {
    PlaneFeature op = touch;
    op.offset = 0.95;
    REQUIRE(model.replace("door_face", op, Source::operator_input, 20.0).ok());
    CHECK(model.find<PlaneFeature>("door_face")->offset == 0.95);
    CHECK(rec->has_source(Source::operator_input));
    CHECK(rec->has_source(Source::vision));
    CHECK(rec->source == Source::operator_input);
    CHECK(rec->time == 20.0);
  }
}

TEST_CASE("a measurement with the opposite sign fuses like the same plane",
          "[world][model][plane]") {
  WorldModel a;
  WorldModel b;
  PlaneFeature vision;
  vision.normal = Vector3(0.6, 0.8, 0.0);
  vision.offset = 0.5;
  vision.covariance = Eigen::Vector3d(4e-4, 4e-4, 1e-4).asDiagonal();
  REQUIRE(a.add("face", vision, Source::vision, 0.0).ok());
  REQUIRE(b.add("face", vision, Source::vision, 0.0).ok());
  PlaneFeature touch;
  touch.normal = Vector3(0.62, 0.78, 0.01).normalized();
  touch.offset = 0.51;
  touch.covariance = Eigen::Vector3d(1e-5, 2e-5, 1e-6).asDiagonal();
  PlaneFeature flipped = touch;
  flipped.normal = -touch.normal;
  flipped.offset = -touch.offset;
  // The same uncertainty in the chart at -n: tilts map through B(-n)^T (-B(n)), d through -1.
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  G.topLeftCorner<2, 2>() = tangent_basis(-touch.normal).transpose() * -tangent_basis(touch.normal);
  G(2, 2) = -1.0;
  flipped.covariance = G * touch.covariance * G.transpose();
  REQUIRE(a.fuse("face", touch, Source::touch, 1.0).ok());
  REQUIRE(b.fuse("face", flipped, Source::touch, 1.0).ok());
  const PlaneFeature& fa = *a.find<PlaneFeature>("face");
  const PlaneFeature& fb = *b.find<PlaneFeature>("face");
  CHECK_THAT((fa.normal - fb.normal).norm(), WithinAbs(0.0, 1e-9));
  CHECK_THAT(fa.offset - fb.offset, WithinAbs(0.0, 1e-9));
  CHECK_THAT((fa.covariance - fb.covariance).norm(), WithinAbs(0.0, 1e-12));
  CHECK(fa.normal.dot(vision.normal) > 0.99);
}

TEST_CASE("the consistency gate refuses points 10 and 1000 sigma apart unless the caller insists",
          "[world][model][gate]") {
  PointFeature prior;
  prior.position = Vector3(0.9, -0.1, 0.75);
  prior.covariance = Matrix3::Identity() * 1e-6;  // 1 mm
  for (const double sigmas : {10.0, 1000.0}) {
    INFO(sigmas << " sigma apart");
    WorldModel model;
    REQUIRE(model.add("latch", prior, Source::vision, 0.0).ok());
    PointFeature touch = prior;
    // Apart by `sigmas` standard deviations of the difference (sd sqrt(2) mm along x).
    touch.position.x() += sigmas * std::sqrt(2.0) * 1e-3;
    const auto r = model.fuse("latch", touch, Source::touch, 1.0);
    CHECK(r.status == FuseStatus::rejected_inconsistent);
    CHECK_FALSE(r.ok());
    CHECK_THAT(r.nis, WithinRel(sigmas * sigmas, 1e-9));
    CHECK_THAT(r.gate, WithinAbs(13.9314, 1e-3));  // chi2(0.997, 3)
    CHECK(model.find<PointFeature>("latch")->covariance == prior.covariance);
    CHECK(model.find_record("latch")->measurements == 1);
    forcesense::FuseOptions insist;
    insist.force = true;
    const auto f = model.fuse("latch", touch, Source::touch, 1.0, insist);
    CHECK(f.status == FuseStatus::fused);
    CHECK_THAT(f.nis, WithinRel(sigmas * sigmas, 1e-9));
    CHECK(model.find_record("latch")->measurements == 2);
  }
  SECTION("a 2-sigma measurement passes and the gate's probability is configurable") {
    WorldModel model;
    REQUIRE(model.add("latch", prior, Source::vision, 0.0).ok());
    PointFeature touch = prior;
    touch.position.x() += 2.0 * std::sqrt(2.0) * 1e-3;
    CHECK(model.gate_probability() == WorldModel::default_gate_probability);
    REQUIRE(model.set_gate_probability(0.5).ok());  // chi2(0.5, 3) = 2.366 < NIS 4
    CHECK(model.fuse("latch", touch, Source::touch, 1.0).status ==
          FuseStatus::rejected_inconsistent);
    REQUIRE(model.set_gate_probability(0.99).ok());
    CHECK_THAT(model.gate_threshold(3), WithinAbs(11.3449, 1e-3));
    CHECK(model.fuse("latch", touch, Source::touch, 1.0).ok());
    CHECK(model.set_gate_probability(0.0).code() == Errc::invalid_argument);
    CHECK(model.set_gate_probability(1.0).ok());
    CHECK(std::isinf(model.gate_threshold(6)));
  }
  SECTION("consistent measurements pass at about the gate's rate") {
    std::mt19937 rng(Catch::rngSeed());
    int rejected = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      WorldModel model(1);
      PointFeature vision;
      vision.covariance = random_covariance<3>(rng, Vector3(10e-3, 10e-3, 5e-3));
      vision.position = draw<3>(rng, vision.covariance);
      PointFeature touch;
      touch.covariance = random_covariance<3>(rng, Vector3(1e-3, 3e-3, 1e-3));
      touch.position = draw<3>(rng, touch.covariance);
      REQUIRE(model.add("p", vision, Source::vision, 0.0).ok());
      const auto r = model.fuse("p", touch, Source::touch, 1.0);
      rejected += r.status == FuseStatus::rejected_inconsistent ? 1 : 0;
    }
    INFO(rejected << " of 2000 consistent measurements rejected (expected 0.3 %: 6)");
    CHECK(rejected <= 20);
  }
}

TEST_CASE("a measurement fused twice or a prior fused into itself is refused as a duplicate",
          "[world][model][duplicate]") {
  WorldModel model;
  PointFeature prior;
  prior.position = Vector3(0.9, -0.1, 0.75);
  prior.covariance = Matrix3::Identity() * 1e-4;
  REQUIRE(model.add("latch", prior, Source::vision, 0.0).ok());
  PointFeature touch = prior;
  touch.position.x() += 1e-3;
  touch.covariance = Matrix3::Identity() * 1e-6;
  REQUIRE(model.fuse("latch", touch, Source::touch, 1.0).ok());
  const Matrix3 after_one = model.find<PointFeature>("latch")->covariance;
  // The same measurement again: same source and time, then the same values at other times.
  CHECK(model.fuse("latch", touch, Source::touch, 1.0).status == FuseStatus::rejected_duplicate);
  for (int i = 2; i < 5; ++i) {
    CHECK(model.fuse("latch", touch, Source::touch, static_cast<double>(i)).status ==
          FuseStatus::rejected_duplicate);
  }
  CHECK(model.find<PointFeature>("latch")->covariance == after_one);
  CHECK(model.find_record("latch")->measurements == 2);
  // The prior into itself: as added, and the current estimate as a "measurement".
  CHECK(model.fuse("latch", prior, Source::vision, 0.0).status == FuseStatus::rejected_duplicate);
  CHECK(model.fuse("latch", prior, Source::operator_input, 7.0).status ==
        FuseStatus::rejected_duplicate);
  const PointFeature estimate = *model.find<PointFeature>("latch");
  CHECK(model.fuse("latch", estimate, Source::touch, 8.0).status == FuseStatus::rejected_duplicate);
  // Forcing overrides the gate, not the duplicate check.
  forcesense::FuseOptions insist;
  insist.force = true;
  CHECK(model.fuse("latch", touch, Source::touch, 9.0, insist).status ==
        FuseStatus::rejected_duplicate);
  // Another touch at the same source and time is taken for the same one unless ids tell apart.
  PointFeature second = touch;
  second.position.y() += 1e-3;
  CHECK(model.fuse("latch", second, Source::touch, 1.0).status == FuseStatus::rejected_duplicate);
  forcesense::FuseOptions id;
  id.id = 42;
  CHECK(model.fuse("latch", second, Source::touch, 1.0, id).ok());
  PointFeature third = second;
  third.position.z() += 1e-3;
  CHECK(model.fuse("latch", third, Source::touch, 10.0, id).status ==
        FuseStatus::rejected_duplicate);
  id.id = 43;
  CHECK(model.fuse("latch", third, Source::touch, 10.0, id).ok());
  CHECK(model.find_record("latch")->measurements == 4);
  CHECK(to_string(FuseStatus::rejected_duplicate) == "rejected_duplicate");
  CHECK(to_string(FuseStatus::rejected_inconsistent) == "rejected_inconsistent");
  SECTION("planes and frames too") {
    PlaneFeature face;
    face.normal = Vector3(1, 0.02, 0).normalized();
    face.offset = 0.9;
    face.covariance = Eigen::Vector3d(4e-4, 4e-4, 1e-4).asDiagonal();
    REQUIRE(model.add("face", face, Source::vision, 0.0).ok());
    CHECK(model.fuse("face", face, Source::touch, 3.0).status == FuseStatus::rejected_duplicate);
    FrameFeature frame;
    frame.T_world_frame.linear() = so3_exp(Vector3(0.1, -0.2, 0.3));
    frame.covariance = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;
    REQUIRE(model.add("frame", frame, Source::vision, 0.0).ok());
    CHECK(model.fuse("frame", *model.find<FrameFeature>("frame"), Source::touch, 3.0).status ==
          FuseStatus::rejected_duplicate);
  }
}
