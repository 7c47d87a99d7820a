// Monte-Carlo comparison of the circle fits on the short arcs a door makes when it is pulled
// ajar (issue 5; thesis 6.2.2.5, cabinet demonstration step 4): arcs of 5, 10, 20 and 40 degrees
// of a 0.45 m radius, 50 points with 0.5 mm noise per coordinate. For every method it reports the
// radius bias (mean and median of r̂ - r), the median and 90th percentile of the centre error
// (RMS is not meaningful on the shortest arcs: the free fits have heavy tails there) and how
// often the true centre lies inside the reported 95 % ellipse; then it checks the figures the
// issue asks for. A fit that returns an error counts as an infinite centre error and as a miss
// of the ellipse.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include <Eigen/Cholesky>

#include <forcesense/core/units.hpp>
#include <forcesense/world/fitting.hpp>

#include "support/budget.hpp"
#include "support/catch.hpp"

using Eigen::Vector2d;
using forcesense::CircleFit;
using forcesense::CircleFitOptions;
using forcesense::CircleMethod;
using forcesense::CirclePrior;
using forcesense::Expected;

namespace {

constexpr double kRadius = 0.45;                               // door radius [m]
constexpr double kNoise = forcesense::units::from_mm(0.5);     // per coordinate [m]
constexpr double kPriorSd = forcesense::units::from_deg(0.3);  // direction prior [rad]
constexpr int kPoints = 50;
constexpr double kChi2_95_2 = 5.991;  // P(chi2_2 <= 5.991) = 0.95

// 2000 trials per arc: the sample median's relative standard error is then ~1.5 % and the ratio
// of two medians from the same data ~1 %, small against the margins checked below (the 20 degree
// prior ratio sits close to its limit, see the linearised bound printed with the table). About
// 1 s at -O2. Slow builds (sanitizers, Debug) run ~10x slower, so they use 500 trials: enough
// for the large effects, and they exist to catch memory and UB errors, not to refine statistics.
constexpr int kTrials = forcesense::test::trials(2000, 500);

// Fixed seed, independent of Catch's --rng-seed, so the table in docs/fitting.md is reproducible.
constexpr unsigned kSeed = 20261212U;

constexpr std::array<CircleMethod, 5> kFree{CircleMethod::kasa, CircleMethod::pratt,
                                            CircleMethod::taubin, CircleMethod::hyper,
                                            CircleMethod::geometric};
constexpr int kMethods = 6;  // the five free fits, then the prior fit
constexpr int kPrior = 5;
constexpr const char* kNames[kMethods] = {"Kasa", "Pratt", "Taubin", "Hyper", "geometric", "prior"};

struct Stats {
  double mean_bias = 0.0;    // mean of r̂ - r over the successful fits [m]
  double median_bias = 0.0;  // median of r̂ - r [m]
  double median = 0.0;       // median centre error [m]
  double p90 = 0.0;          // 90th percentile of the centre error [m]
  double cover = 0.0;        // share of trials with the truth inside the 95 % ellipse
  int failures = 0;
};

double quantile(std::vector<double> v, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Median of |e| for e ~ N(0, S), by sampling: the error an efficient estimator would have in the
// linear (small-noise) limit.
double gaussian_median_norm(const Eigen::Matrix2d& S, std::mt19937& rng) {
  const Eigen::Matrix2d L = Eigen::LLT<Eigen::Matrix2d>(S).matrixL();
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> v(100000);
  for (auto& x : v) {
    const double a = n(rng);
    x = (L * Vector2d(a, n(rng))).norm();
  }
  return quantile(std::move(v), 0.5);
}

struct ArcResult {
  double arc_deg = 0.0;
  std::array<Stats, kMethods> stats{};
  double bound_geometric = 0.0;  // linearised median centre error, free geometric fit [m]
  double bound_prior = 0.0;      // the same for the prior fit [m]
};

ArcResult run_arc(double arc_deg, std::mt19937& rng) {
  const double arc = forcesense::units::from_deg(arc_deg);
  std::normal_distribution<double> noise(0.0, kNoise);
  std::normal_distribution<double> prior_noise(0.0, kPriorSd);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> place(-1.0, 1.0);
  std::array<std::vector<double>, kMethods> err;
  std::array<std::vector<double>, kMethods> bias;
  std::array<int, kMethods> inside{};
  ArcResult out;
  out.arc_deg = arc_deg;
  std::vector<Vector2d> pts(kPoints);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vector2d centre(place(rng), place(rng));
    const double a0 = angle(rng);
    const double turn = trial % 2 == 0 ? 1.0 : -1.0;  // doors open both ways
    for (int k = 0; k < kPoints; ++k) {
      const double a = a0 + turn * arc * k / (kPoints - 1.0);
      const double nx = noise(rng);
      pts[static_cast<std::size_t>(k)] =
          centre + kRadius * Vector2d(std::cos(a), std::sin(a)) + Vector2d(nx, noise(rng));
    }
    // The prior: p0 is the first point as measured (with its noise); the direction is the true
    // direction from the true latch point to the hinge plus noise of the stated sd.
    const Vector2d p0_true = centre + kRadius * Vector2d(std::cos(a0), std::sin(a0));
    const Vector2d to_hinge = centre - p0_true;
    const double phi = std::atan2(to_hinge.y(), to_hinge.x()) + prior_noise(rng);
    CirclePrior prior;
    prior.point = pts.front();
    prior.point_sd = kNoise;
    prior.direction = Vector2d(std::cos(phi), std::sin(phi));
    prior.direction_sd = kPriorSd;
    prior.facing = Vector2d(-to_hinge.y(), to_hinge.x());

    for (int m = 0; m < kMethods; ++m) {
      Expected<CircleFit> fit = forcesense::make_error(forcesense::Errc::degenerate, "unset");
      if (m < kPrior) {
        fit = forcesense::fit_circle(pts, kFree[static_cast<std::size_t>(m)]);
      } else {
        const auto p =
            forcesense::fit_circle_with_prior(std::span<const Vector2d>(pts).subspan(1), prior);
        if (p) {
          fit = p->circle;
        } else {
          fit = p.error();
        }
      }
      auto& e = err[static_cast<std::size_t>(m)];
      if (!fit) {
        ++out.stats[static_cast<std::size_t>(m)].failures;
        e.push_back(std::numeric_limits<double>::infinity());
        continue;
      }
      const Vector2d d = fit->centre - centre;
      e.push_back(d.norm());
      bias[static_cast<std::size_t>(m)].push_back(fit->radius - kRadius);
      if (d.dot(fit->centre_covariance().ldlt().solve(d)) <= kChi2_95_2) {
        ++inside[static_cast<std::size_t>(m)];
      }
    }
  }
  for (std::size_t m = 0; m < kMethods; ++m) {
    Stats& s = out.stats[m];
    double sum = 0.0;
    for (const double b : bias[m]) {
      sum += b;
    }
    s.mean_bias = bias[m].empty() ? 0.0 : sum / static_cast<double>(bias[m].size());
    s.median_bias = bias[m].empty() ? 0.0 : quantile(bias[m], 0.5);
    s.median = quantile(err[m], 0.5);
    s.p90 = quantile(err[m], 0.9);
    s.cover = inside[m] / static_cast<double>(kTrials);
  }
  // Linearised limit from the reported covariances on the noise-free arc with the noise known.
  std::vector<Vector2d> exact(kPoints);
  for (int k = 0; k < kPoints; ++k) {
    const double a = arc * k / (kPoints - 1.0);
    exact[static_cast<std::size_t>(k)] = kRadius * Vector2d(std::cos(a), std::sin(a));
  }
  CircleFitOptions known;
  known.point_sd = kNoise;
  const auto geo = forcesense::fit_circle(exact, CircleMethod::geometric, known);
  CirclePrior exact_prior;
  exact_prior.point = exact.front();
  exact_prior.point_sd = kNoise;
  exact_prior.direction = Vector2d(-1.0, 0.0);
  exact_prior.direction_sd = kPriorSd;
  const auto pri = forcesense::fit_circle_with_prior(std::span<const Vector2d>(exact).subspan(1),
                                                     exact_prior, known);
  REQUIRE(geo);
  REQUIRE(pri);
  out.bound_geometric = gaussian_median_norm(geo->centre_covariance(), rng);
  out.bound_prior = gaussian_median_norm(pri->circle.centre_covariance(), rng);
  return out;
}

void print(const ArcResult& r) {
  std::printf(
      "arc %4.0f deg (%d trials)  mean bias  median bias   median err   p90 err   in 95%%"
      "   failed\n",
      r.arc_deg, kTrials);
  for (std::size_t m = 0; m < kMethods; ++m) {
    const Stats& s = r.stats[m];
    std::printf("  %-10s          %8.2f mm  %8.2f mm  %8.2f mm %8.1f mm  %5.1f %%  %4d\n",
                kNames[m], 1e3 * s.mean_bias, 1e3 * s.median_bias, 1e3 * s.median, 1e3 * s.p90,
                100.0 * s.cover, s.failures);
  }
  std::printf("  linearised median centre error: geometric %.2f mm, prior %.2f mm (ratio %.3f)\n",
              1e3 * r.bound_geometric, 1e3 * r.bound_prior, r.bound_prior / r.bound_geometric);
  std::printf("  prior / Hyper median centre error: %.3f\n",
              r.stats[kPrior].median / r.stats[3].median);
  std::fflush(stdout);
}

}  // namespace

TEST_CASE(
    "on short door arcs Hyper and the geometric fit beat Kasa and a direction prior beats "
    "free fits",
    "[world][fitting][montecarlo]") {
  std::mt19937 rng(kSeed);
  std::array<ArcResult, 4> results;
  const std::array<double, 4> arcs{5.0, 10.0, 20.0, 40.0};
  for (std::size_t i = 0; i < arcs.size(); ++i) {
    results[i] = run_arc(arcs[i], rng);
    print(results[i]);
  }
  constexpr std::size_t kasa = 0;
  constexpr std::size_t hyper = 3;
  constexpr std::size_t geometric = 4;
  constexpr std::size_t prior = kPrior;
  for (std::size_t i = 1; i < arcs.size(); ++i) {  // 10, 20 and 40 degrees
    const auto& s = results[i].stats;
    INFO("arc " << arcs[i] << " deg");
    CHECK(std::abs(s[hyper].mean_bias) < std::abs(s[kasa].mean_bias));
    CHECK(std::abs(s[geometric].mean_bias) < std::abs(s[kasa].mean_bias));
    CHECK(s[hyper].median < s[kasa].median);
    CHECK(s[geometric].median < s[kasa].median);
  }
  {
    INFO("arc 5 deg: prior median " << results[0].stats[prior].median << " m, Hyper "
                                    << results[0].stats[hyper].median << " m");
    CHECK(results[0].stats[prior].median <= 0.5 * results[0].stats[hyper].median);
  }
  for (std::size_t i = 1; i <= 2; ++i) {  // 10 and 20 degrees
    INFO("arc " << arcs[i] << " deg: prior median " << results[i].stats[prior].median
                << " m, Hyper " << results[i].stats[hyper].median << " m");
    CHECK(results[i].stats[prior].median <= 0.7 * results[i].stats[hyper].median);
  }
  for (std::size_t i = 2; i <= 3; ++i) {  // 20 and 40 degrees
    INFO("arc " << arcs[i] << " deg: 95 % ellipse coverage geometric "
                << results[i].stats[geometric].cover << ", prior "
                << results[i].stats[prior].cover);
    CHECK(results[i].stats[geometric].cover >= 0.90);
    CHECK(results[i].stats[geometric].cover <= 0.99);
    CHECK(results[i].stats[prior].cover >= 0.90);
    CHECK(results[i].stats[prior].cover <= 0.99);
    // Both estimators are efficient where the arc is long enough for the linear theory: their
    // median centre error is near the linearised limit. The sample median's spread, measured over
    // 20 seeds, is ~6 % of it at 500 trials (~3 % at 2000), so allow 4 of those: 1 + 5.4/sqrt(N).
    const double slack = 1.0 + 5.4 / std::sqrt(static_cast<double>(kTrials));
    CHECK(results[i].stats[geometric].median <= slack * results[i].bound_geometric);
    CHECK(results[i].stats[prior].median <= slack * results[i].bound_prior);
  }
}
