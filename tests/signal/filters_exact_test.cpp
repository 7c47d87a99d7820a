// RunningAverage and BlockAverage are within a few ulp of the exact window mean for every finite
// input, including samples of wildly different magnitudes that cancel.
//
// Reference: the exact window sum S as a nonoverlapping floating-point expansion (Shewchuk's
// grow-expansion, independent of the superaccumulator in the header). For an output y the error
// N * y - S is itself computed exactly (N * y = p + e with an FMA, then subtracted from the
// expansion), so the check does not depend on any rounding of the reference.
//
// The bound tested: |y - S / N| <= 4 ulp(S / N), relative to the exact mean itself, whatever
// magnitudes cancelled inside the window (the window [1e300, 1, -1e300] must give 1/3 to 4 ulp).
// The filter's own error budget is about one ulp: at most half an ulp of the sum before it
// re-sums, half an ulp rounding hi + lo, and the roundings of 1/N and of the product.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include <forcesense/core/spatial.hpp>
#include <forcesense/signal/filters.hpp>

#include "support/catch.hpp"

using forcesense::BlockAverage;
using forcesense::Filtered;
using forcesense::Health;
using forcesense::RunningAverage;
using forcesense::Vector6;

namespace {

using Expansion = std::vector<double>;  // nonoverlapping, increasing magnitude, no zeros

// Shewchuk, "Adaptive precision floating-point arithmetic", grow-expansion with zero elimination.
Expansion grow(const Expansion& e, double b) {
  Expansion h;
  double q = b;
  for (const double ei : e) {
    const double s = q + ei;
    const double bv = s - q;
    const double av = s - bv;
    const double err = (q - av) + (ei - bv);
    if (err != 0.0) {
      h.push_back(err);
    }
    q = s;
  }
  if (q != 0.0 || h.empty()) {
    h.push_back(q);
  }
  return h;
}

double approximate(const Expansion& e) {
  double s = 0.0;
  for (const double c : e) {
    s += c;
  }
  return s;
}

double ulp(double x) {
  const double a = std::fabs(x);
  return std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
}

// |y - S/N| in units of ulp(S/N), S given as the samples; exact up to the final division.
double error_in_ulp(double y, const std::deque<double>& window) {
  const auto n = static_cast<double>(window.size());
  double scale = 1.0;
  if (!std::isfinite(n * y)) {
    scale = 0x1p-16;  // N * y beyond the double range: compare S / 2^16 with N * y / 2^16
  }
  Expansion s;
  for (const double x : window) {
    s = grow(s, x * scale);  // exact for the magnitudes that can make N * y overflow
  }
  const double ys = y * scale;
  const double p = n * ys;
  const double e = std::fma(n, ys, -p);
  const Expansion d = grow(grow(s, -p), -e);
  const double mean = approximate(s) / n;
  return std::fabs(approximate(d)) / n / ulp(mean);
}

// One sample: half of them unit-size noise, half of random magnitude 10^[-300, 308] and sign.
double mixed_sample(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> kind(0, 1);
  std::uniform_real_distribution<double> exponent(-300.0, 308.0);
  std::uniform_real_distribution<double> mantissa(1.0, 1.797);
  std::normal_distribution<double> noise(0.0, 1.0);
  if (kind(rng) == 0) {
    return noise(rng);
  }
  const double m = mantissa(rng) * std::pow(10.0, std::floor(exponent(rng)));
  return kind(rng) == 0 ? m : -m;
}

// Pushes `samples` into RunningAverage<double, N> and returns the worst error in ulp over the
// ok outputs; a fault is accepted only when the exact window sum is beyond the double range.
template <std::size_t N>
double worst_running_error(const std::vector<double>& samples, std::size_t& ok_count) {
  RunningAverage<double, N> avg;
  std::deque<double> window;
  double worst = 0.0;
  for (const double x : samples) {
    window.push_back(x);
    if (window.size() > N) {
      window.pop_front();
    }
    const Filtered<double> out = avg.push(x);
    if (window.size() < N) {
      REQUIRE(out.status != Health::ok);
      continue;
    }
    Expansion s;
    for (const double w : window) {
      s = grow(s, w);
    }
    if (!std::isfinite(approximate(s))) {
      REQUIRE(out.status == Health::fault);  // the filter emptied its window
      window.clear();
      continue;
    }
    REQUIRE(out.status == Health::ok);
    worst = std::max(worst, error_in_ulp(out.value, window));
    ++ok_count;
  }
  return worst;
}

}  // namespace

TEST_CASE("RunningAverage stays exact after 1e40 then 1e20 pass through its window",
          "[signal][filters][running_average][exact]") {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> samples{1e40, 1e20};
  for (int k = 0; k < 10'000; ++k) {
    samples.push_back(noise(rng));
  }
  std::size_t ok = 0;
  CHECK(worst_running_error<10>(samples, ok) <= 4.0);
  CHECK(ok > 9'000);
}

TEST_CASE("RunningAverage stays exact after -1e308 then -1e300 pass through its window",
          "[signal][filters][running_average][exact]") {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<double> samples{-1e308, -1e300};
  for (int k = 0; k < 100'000; ++k) {
    samples.push_back(u(rng));
  }
  std::size_t ok = 0;
  CHECK(worst_running_error<10>(samples, ok) <= 4.0);
  CHECK(ok > 99'000);
}

TEST_CASE("RunningAverage gives the exact mean of a window whose huge samples cancel",
          "[signal][filters][running_average][exact]") {
  // [1e40, 1e20, 1, -1e40, -1e20]: the sum is 1, which a double-double loses (it keeps 1e40 and
  // 1e20 and drops the 1 when the 1 arrives).
  RunningAverage<double, 5> avg;
  for (const double x : {1e40, 1e20, 1.0, -1e40}) {
    avg.push(x);
  }
  const Filtered<double> out = avg.push(-1e20);
  CHECK(out.status == Health::ok);
  CHECK(out.value == 0.2);
  // And 1e300, 1, -1e300 gives 1/3 to the last bit, the sum being exactly 1.
  RunningAverage<double, 3> third;
  third.push(1e300);
  third.push(1.0);
  const Filtered<double> t = third.push(-1e300);
  CHECK(t.status == Health::ok);
  CHECK(t.value == 1.0 / 3.0);
}

TEST_CASE("RunningAverage recovers when a partial sum overflows but the window sum does not",
          "[signal][filters][running_average][exact]") {
  // Window 3: [-1.5e308, 1.5e308, 1.5e308] (sum 1.5e308), then -1.5e308 arrives: removing the
  // oldest first makes the running sum 3e308 (overflow), yet [1.5e308, 1.5e308, -1.5e308] sums
  // to 1.5e308 and its mean, 5e307, is returned.
  RunningAverage<double, 3> avg;
  avg.push(-1.5e308);
  avg.push(1.5e308);
  CHECK(avg.push(1.5e308).status == Health::ok);
  const Filtered<double> out = avg.push(-1.5e308);
  CHECK(out.status == Health::ok);
  CHECK(out.value == 1.5e308 / 3.0);
  // A window whose own sum overflows is a fault.
  RunningAverage<double, 2> big;
  big.push(1.5e308);
  CHECK(big.push(1.5e308).status == Health::fault);
}

TEST_CASE("RunningAverage is within 4 ulp of the exact mean on random mixed magnitudes",
          "[signal][filters][running_average][exact][fuzz]") {
  // Property test: 2e4 samples per window size, half unit noise and half of random magnitude
  // from 1e-300 to 1.8e308 and random sign, so windows mix and cancel magnitudes that differ by
  // up to 600 decades; every ok output is compared with the exact mean.
  std::mt19937_64 rng(20261215);
  std::vector<double> samples(20'000);
  for (double& x : samples) {
    x = mixed_sample(rng);
  }
  std::size_t ok = 0;
  CHECK(worst_running_error<1>(samples, ok) <= 4.0);
  CHECK(worst_running_error<2>(samples, ok) <= 4.0);
  CHECK(worst_running_error<3>(samples, ok) <= 4.0);
  CHECK(worst_running_error<7>(samples, ok) <= 4.0);
  CHECK(worst_running_error<10>(samples, ok) <= 4.0);
  CHECK(worst_running_error<16>(samples, ok) <= 4.0);
  CHECK(ok > 100'000);  // most outputs were ok and checked
}

TEST_CASE("RunningAverage of Vector6 stays exact per component after huge samples leave",
          "[signal][filters][running_average][exact]") {
  // Component k sees 1e40 then 1e20 scaled by (k + 1), with the sign alternating, then noise.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  RunningAverage<Vector6, 10> avg;
  std::array<std::deque<double>, 6> windows;
  const auto push = [&](const Vector6& x) {
    for (Eigen::Index k = 0; k < 6; ++k) {
      auto& w = windows[static_cast<std::size_t>(k)];
      w.push_back(x(k));
      if (w.size() > 10) {
        w.pop_front();
      }
    }
    return avg.push(x);
  };
  Vector6 c;
  c << 1.0, -2.0, 3.0, -4.0, 5.0, -6.0;
  push(1e40 * c);
  push(1e20 * c);
  double worst = 0.0;
  for (int i = 0; i < 1'000; ++i) {
    Vector6 x;
    for (Eigen::Index k = 0; k < 6; ++k) {
      x(k) = noise(rng);
    }
    const Filtered<Vector6> out = push(x);
    if (i < 7) {
      continue;
    }
    REQUIRE(out.status == Health::ok);
    for (Eigen::Index k = 0; k < 6; ++k) {
      worst = std::max(worst, error_in_ulp(out.value(k), windows[static_cast<std::size_t>(k)]));
    }
  }
  CHECK(worst <= 4.0);
}

TEST_CASE("BlockAverage gives the exact mean of a block whose huge samples cancel",
          "[signal][filters][block_average][exact]") {
  BlockAverage<double, 5> avg;
  for (const double x : {1e40, 1e20, 1.0, -1e40}) {
    CHECK_FALSE(avg.push(x).has_value());
  }
  const auto out = avg.push(-1e20);
  REQUIRE(out.has_value());
  CHECK(out->status == Health::ok);
  CHECK(out->value == 0.2);
  // Random mixed-magnitude blocks of 7.
  std::mt19937_64 rng(4);
  BlockAverage<double, 7> block;
  std::deque<double> current;
  double worst = 0.0;
  int checked = 0;
  for (int i = 0; i < 20'000; ++i) {
    const double x = mixed_sample(rng);
    current.push_back(x);
    const auto b = block.push(x);
    if (!b.has_value()) {
      continue;
    }
    Expansion s;
    for (const double w : current) {
      s = grow(s, w);
    }
    if (std::isfinite(approximate(s))) {
      REQUIRE(b->status == Health::ok);
      worst = std::max(worst, error_in_ulp(b->value, current));
      ++checked;
    }
    current.clear();
  }
  CHECK(worst <= 4.0);
  CHECK(checked > 2'500);
}
