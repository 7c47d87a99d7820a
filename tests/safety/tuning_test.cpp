// Threshold tuning (safety/tuning.hpp): synthetic Gaussian and heavy-tailed (Student t, 2 degrees
// of freedom) residuals whose quantiles are known in closed form, the held-back false-alarm rate
// against the target within binomial tolerance, the largest-error method by hand, a band that
// grows with speed, and the errors: short logs, dead channels, NaN, mixed +Inf.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/safety/tuning.hpp>

#include "support/catch.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
using V3 = Eigen::Matrix<double, 3, 1>;
using V2 = Eigen::Matrix<double, 2, 1>;

namespace {

using forcesense::test::inf;

// Two-sided Gaussian quantile: the t with P(|Z| > t) = a, by bisection on erfc (independent of
// the header, which never assumes a distribution).
double gaussian_two_sided(double a) {
  double lo = 0.0;
  double hi = 40.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > a ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Student t with 2 degrees of freedom: P(|T| > t) = 1 - t / sqrt(2 + t^2), so with b = 1 - a,
// t = b sqrt(2 / (1 - b^2)).
double student2_two_sided(double a) {
  const double b = 1.0 - a;
  return b * std::sqrt(2.0 / (1.0 - b * b));
}

// Binomial tolerance: 4 standard deviations of a rate p measured on n points.
double binomial_tolerance(double p, std::size_t n) {
  return 4.0 * std::sqrt(p * (1.0 - p) / static_cast<double>(n));
}

}  // namespace

TEST_CASE("the largest-error method takes the fit part's largest error times the margin",
          "[safety][tuning]") {
  // 10 data points, 3 held back (data points 7, 8, 9).
  std::vector<V2> r;
  for (int k = 0; k < 10; ++k) {
    r.push_back(V2(0.1 * k - 0.35, k % 2 == 0 ? 1.0 : -2.0));
  }
  r[2](1) = -3.0;  // the fit part's largest |component 1|
  r[8](0) = 5.0;   // a held-back point beyond component 0's threshold
  const auto t = fs::tune_max_error(r, 1.5);
  REQUIRE(t.has_value());
  // Component 0: fit part 0..6, largest |0.1 k - 0.35| is 0.35 (k = 0), times 1.5.
  CHECK_THAT(t->threshold(0), Catch::Matchers::WithinAbs(1.5 * 0.35, 1e-15));
  CHECK_THAT(t->threshold(1), Catch::Matchers::WithinAbs(4.5, 1e-15));
  CHECK(t->velocity_gain.isZero(0.0));
  CHECK(t->acceleration_gain.isZero(0.0));
  CHECK(t->fit_points == 7U);
  CHECK(t->held_back_points == 3U);
  CHECK(t->false_alarm_rate_fit == 0.0);
  // Held back: 0.35 at k = 7 and 0.55 at k = 9 pass 0.525? 0.35 no, 0.55 yes; k = 8 (5.0) yes.
  CHECK_THAT(t->false_alarm_rate_held_back, Catch::Matchers::WithinAbs(2.0 / 3.0, 1e-15));
  INFO(t->held_back);
  CHECK(t->held_back.find("last 30 %") != std::string::npos);
  CHECK(t->held_back.find("time order") != std::string::npos);
  // A margin below 1 gives alarms on the fit part too: the two largest of component 1 pass.
  const auto tight = fs::tune_max_error(r, 0.6, 0.0);
  REQUIRE(tight.has_value());
  CHECK(tight->false_alarm_rate_fit > 0.0);
  CHECK(std::isnan(tight->false_alarm_rate_held_back));
  CHECK(tight->held_back.find("nothing") != std::string::npos);
  CHECK_FALSE(fs::tune_max_error(r, 0.0).has_value());
}

TEST_CASE(
    "Gaussian residuals: the quantile thresholds match the closed-form quantile and the "
    "held-back rate meets the target",
    "[safety][tuning]") {
  std::mt19937_64 rng(11);
  const V3 sigma(0.5, 2.0, 7.0);
  constexpr std::size_t n = 200000;
  std::vector<V3> r(n);
  std::normal_distribution<double> z(0.0, 1.0);
  for (auto& v : r) {
    v = V3(sigma(0) * z(rng), sigma(1) * z(rng), sigma(2) * z(rng));
  }
  const double rate = 0.01;
  const auto t = fs::tune_quantile(r, rate);
  REQUIRE(t.has_value());
  const double q = gaussian_two_sided(rate / 3.0);
  for (int i = 0; i < 3; ++i) {
    INFO("component " << i << ": threshold " << t->threshold(i) << ", quantile " << q * sigma(i));
    // An upper confidence bound: at or above the quantile, by a few per cent at this length.
    CHECK(t->threshold(i) >= 0.99 * q * sigma(i));
    CHECK(t->threshold(i) <= 1.06 * q * sigma(i));
  }
  INFO("fit rate " << t->false_alarm_rate_fit << ", held-back rate "
                   << t->false_alarm_rate_held_back);
  CHECK(t->held_back_points == 60000U);
  CHECK(t->false_alarm_rate_held_back <= rate + binomial_tolerance(rate, t->held_back_points));
  CHECK(t->false_alarm_rate_held_back >=
        0.8 * rate - binomial_tolerance(rate, t->held_back_points));
  CHECK(t->false_alarm_rate_fit <= rate);
  CHECK(t->false_alarm_rate_fit >= 0.8 * rate);
}

TEST_CASE(
    "heavy-tailed residuals: Student t quantiles, and the largest-error method is far above "
    "them",
    "[safety][tuning]") {
  std::mt19937_64 rng(12);
  std::student_t_distribution<double> st(2.0);
  constexpr std::size_t n = 100000;
  std::vector<V2> r(n);
  for (auto& v : r) {
    v = V2(st(rng), 3.0 * st(rng));
  }
  const double rate = 0.02;
  const auto t = fs::tune_quantile(r, rate, 0.3, 0.9);
  REQUIRE(t.has_value());
  const double q = student2_two_sided(rate / 2.0);
  CHECK(t->threshold(0) >= 0.98 * q);
  CHECK(t->threshold(0) <= 1.10 * q);
  CHECK(t->threshold(1) >= 0.98 * 3.0 * q);
  CHECK(t->threshold(1) <= 1.10 * 3.0 * q);
  CHECK(std::abs(t->false_alarm_rate_held_back - rate) <=
        0.15 * rate + binomial_tolerance(rate, t->held_back_points));
  // Heavy tails: the largest error of 70000 points is many times the 1 % quantile.
  const auto m = fs::tune_max_error(r);
  REQUIRE(m.has_value());
  CHECK(m->threshold(0) > 5.0 * t->threshold(0));
}

TEST_CASE("an unmonitored component passes through as +Inf and the rate is split over the others",
          "[safety][tuning]") {
  std::mt19937_64 rng(13);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<V3> r(50000);
  for (auto& v : r) {
    v = V3(z(rng), inf, z(rng));
  }
  const auto t = fs::tune_quantile(r, 0.01);
  REQUIRE(t.has_value());
  CHECK(t->threshold(1) == inf);
  const double q = gaussian_two_sided(0.005);  // two monitored components
  CHECK(t->threshold(0) >= 0.98 * q);
  CHECK(t->threshold(0) <= 1.08 * q);
  const auto m = fs::tune_max_error(r);
  REQUIRE(m.has_value());
  CHECK(m->threshold(1) == inf);
}

TEST_CASE("a band fitted on residuals that grow with speed recovers the growth and meets the rate",
          "[safety][tuning]") {
  std::mt19937_64 rng(14);
  std::normal_distribution<double> z(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  constexpr std::size_t n = 100000;
  std::vector<V2> r(n);
  std::vector<double> speed(n);
  std::vector<double> accel(n);
  for (std::size_t k = 0; k < n; ++k) {
    speed[k] = u(rng);        // [rad/s]
    accel[k] = 2.0 * u(rng);  // [rad/s^2]
    // Component 0 grows with speed: sigma = 1 + 4 |qd|; component 1 does not grow at all.
    r[k] = V2((1.0 + 4.0 * speed[k]) * z(rng), 0.5 * z(rng));
  }
  const double rate = 0.01;
  const auto t = fs::tune_motion_band(r, speed, accel, rate);
  REQUIRE(t.has_value());
  const double q = gaussian_two_sided(rate / 2.0);
  INFO("threshold " << t->threshold.transpose() << ", velocity gain "
                    << t->velocity_gain.transpose() << ", acceleration gain "
                    << t->acceleration_gain.transpose());
  CHECK((t->velocity_gain.array() >= 0.0).all());
  CHECK((t->acceleration_gain.array() >= 0.0).all());
  CHECK_THAT(t->threshold(0), Catch::Matchers::WithinRel(q, 0.1));
  CHECK_THAT(t->velocity_gain(0), Catch::Matchers::WithinRel(4.0 * q, 0.1));
  CHECK(t->acceleration_gain(0) <= 0.05 * t->velocity_gain(0));
  CHECK_THAT(t->threshold(1) + t->velocity_gain(1) + 2.0 * t->acceleration_gain(1),
             Catch::Matchers::WithinRel(0.5 * q, 0.1));
  CHECK(t->false_alarm_rate_held_back <= rate + binomial_tolerance(rate, t->held_back_points));
  CHECK(t->false_alarm_rate_held_back >= 0.7 * rate);
  // A flat threshold for the same rate alarms far more often at speed... and the plain quantile
  // method cannot do better than the band on the held-back part at the same target.
  const auto flat = fs::tune_quantile(r, rate);
  REQUIRE(flat.has_value());
  CHECK(flat->threshold(0) > t->threshold(0));
  // Residuals that shrink with speed give a zero velocity gain, never a negative one.
  for (std::size_t k = 0; k < n; ++k) {
    r[k](0) = (5.0 - 4.0 * speed[k]) * z(rng);
  }
  const auto shrink = fs::tune_motion_band(r, speed, accel, rate);
  REQUIRE(shrink.has_value());
  CHECK(shrink->velocity_gain(0) == 0.0);
  // Bad motion data.
  auto bad = speed;
  bad[3] = -1.0;
  CHECK(fs::tune_motion_band(r, bad, accel, rate).code() == fs::Errc::invalid_argument);
  bad = speed;
  bad[4] = std::nan("");
  CHECK(fs::tune_motion_band(r, bad, accel, rate).code() == fs::Errc::invalid_argument);
  bad.pop_back();
  CHECK(fs::tune_motion_band(r, bad, accel, rate).code() == fs::Errc::invalid_argument);
}

TEST_CASE("short logs, dead channels, NaN and mixed +Inf are refused with the component named",
          "[safety][tuning]") {
  std::mt19937_64 rng(15);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<V3> r(1000);
  for (auto& v : r) {
    v = V3(z(rng), z(rng), z(rng));
  }
  SECTION("a log too short for the rate asked") {
    const auto t = fs::tune_quantile(r, 1e-4);
    REQUIRE(t.code() == fs::Errc::too_few_samples);
    INFO(t.error().message);
    // 3 components at 1e-4: the maximum of n points bounds the 1 - 1e-4/3 quantile with 95 %
    // confidence once (1 - 1e-4/3)^n <= 0.05, n >= ln(0.05) / ln(1 - 1e-4/3).
    const double need = std::ceil(std::log(0.05) / std::log1p(-1e-4 / 3.0));
    CHECK(need == 89871.0);
    CHECK(t.error().message.find("at least 89871 ") != std::string::npos);
    CHECK(t.error().message.find("has 700 data points") != std::string::npos);
    // 1e-2 needs ceil(ln(0.05) / ln(1 - 1e-2/3)) = 898 fit points: 1000 with nothing held back
    // is enough, 700 is not.
    CHECK(fs::tune_quantile(r, 1e-2, 0.0).has_value());
    CHECK(fs::tune_quantile(r, 1e-2).code() == fs::Errc::too_few_samples);
    CHECK(fs::tune_max_error(std::vector<V3>(r.begin(), r.begin() + 1)).code() ==
          fs::Errc::too_few_samples);
  }
  SECTION("a dead channel") {
    for (auto& v : r) {
      v(2) = 0.25;
    }
    for (const auto& t : {fs::tune_quantile(r, 0.05), fs::tune_max_error(r)}) {
      REQUIRE(t.code() == fs::Errc::degenerate);
      CHECK(t.error().message.find("component 2") != std::string::npos);
      CHECK(t.error().message.find("dead channel") != std::string::npos);
    }
  }
  SECTION("NaN and -Inf") {
    r[417](1) = std::nan("");
    const auto t = fs::tune_quantile(r, 0.05);
    REQUIRE(t.code() == fs::Errc::not_finite);
    CHECK(t.error().message.find("component 1") != std::string::npos);
    CHECK(t.error().message.find("data point 417") != std::string::npos);
    r[417](1) = -inf;
    CHECK(fs::tune_max_error(r).code() == fs::Errc::not_finite);
  }
  SECTION("+Inf in some data points only") {
    r[5](0) = inf;
    const auto t = fs::tune_max_error(r);
    REQUIRE(t.code() == fs::Errc::not_finite);
    CHECK(t.error().message.find("component 0") != std::string::npos);
  }
  SECTION("bad rates and fractions") {
    CHECK(fs::tune_quantile(r, 0.0).code() == fs::Errc::invalid_argument);
    CHECK(fs::tune_quantile(r, std::nan("")).code() == fs::Errc::invalid_argument);
    CHECK(fs::tune_quantile(r, 0.01, 0.95).code() == fs::Errc::invalid_argument);
    CHECK(fs::tune_quantile(r, 0.01, 0.3, 1.0).code() == fs::Errc::invalid_argument);
    CHECK(fs::tune_max_error(std::vector<V3>{}).code() == fs::Errc::too_few_samples);
  }
}
