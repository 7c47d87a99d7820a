// The running average does not drift: 1e8 samples through RunningAverage<double, 10>, each output
// compared with the exact window mean computed independently in integer arithmetic.
//
// Samples are random doubles with full 53-bit significands, |x| in [1, 8), so each is an integer
// multiple of 2^-52 below 2^55 in magnitude and the window sum is exact in int64. The reference
// mean `double(sum) / 10 * 2^-52` is that exact mean rounded twice (<= 1 ulp). The filter's output
// is the compensated sum rounded, times 1/10 (<= 1.5 ulp), plus a compensation error of about
// eps^2 * |sum| per sample (< 1e-22 in all over 1e8 samples). So |y - ref| <= 4 eps |ref| + 1e-20
// must hold at every step; a plain running sum random-walks to errors of order
// sqrt(k) * eps * |sum| and breaks that bound, which the test also shows (so it can fail).
//
// Sample count: 1e8 in optimised builds (about a second or two at -O2). Sanitizer builds
// (FORCESENSE_SANITIZED) run 2e7 and unoptimised builds 1e7, so the test stays well under a
// minute there; the bound is the same.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

#include <forcesense/signal/filters.hpp>

#include "support/catch.hpp"

namespace {
#if defined(FORCESENSE_SANITIZED)
constexpr std::int64_t sample_count = 20'000'000;
#elif !defined(__OPTIMIZE__)
constexpr std::int64_t sample_count = 10'000'000;
#else
constexpr std::int64_t sample_count = 100'000'000;
#endif
}  // namespace

TEST_CASE("RunningAverage of 10 does not drift over 1e8 samples",
          "[signal][filters][running_average][drift][slow]") {
  constexpr std::size_t n = 10;
  constexpr double eps = std::numeric_limits<double>::epsilon();
  constexpr double bound = 4.0;        // in units of eps * |ref| (see the file comment)
  constexpr double abs_floor = 1e-20;  // absolute slack for a window mean near zero
  constexpr std::uint64_t low52 = (std::uint64_t{1} << 52) - 1;

  std::mt19937_64 rng(Catch::rngSeed());
  forcesense::RunningAverage<double, n> avg;
  std::array<std::int64_t, n> exact_ring{};  // samples in units of 2^-52
  std::int64_t exact_sum = 0;                // exact window sum in units of 2^-52
  std::array<double, n> naive_ring{};
  double naive_sum = 0.0;  // what a plain running sum would hold

  double worst = 0.0;        // max |y - ref| / (eps |ref| + floor), filter
  double worst_naive = 0.0;  // the same for the plain running sum
  double max_abs_error = 0.0;
  std::int64_t not_ok = 0;

  for (std::int64_t k = 0; k < sample_count; ++k) {
    const std::uint64_t r = rng();
    const auto significand = static_cast<std::int64_t>((std::uint64_t{1} << 52) | (r & low52));
    const auto shift = static_cast<int>((r >> 52) % 3);  // |x| in [1, 2), [2, 4) or [4, 8)
    const std::int64_t q = (r >> 63) != 0 ? -(significand << shift) : significand << shift;
    const double x = std::ldexp(static_cast<double>(q), -52);  // exact: 53 significant bits

    const auto slot = static_cast<std::size_t>(k % static_cast<std::int64_t>(n));
    exact_sum += q - exact_ring[slot];
    exact_ring[slot] = q;
    naive_sum += x - naive_ring[slot];
    naive_ring[slot] = x;

    const forcesense::Filtered<double> out = avg.push(x);
    if (k + 1 < static_cast<std::int64_t>(n)) {
      continue;
    }
    not_ok += out.ok() ? 0 : 1;
    const double ref = std::ldexp(static_cast<double>(exact_sum) / 10.0, -52);
    const double scale = eps * std::abs(ref) + abs_floor;
    const double err = std::abs(out.value - ref);
    worst = std::max(worst, err / scale);
    max_abs_error = std::max(max_abs_error, err);
    worst_naive = std::max(worst_naive, std::abs(naive_sum / 10.0 - ref) / scale);
  }

  INFO("samples: " << sample_count << ", max |y - ref|: " << max_abs_error
                   << ", worst error in eps*|ref|: " << worst
                   << ", plain running sum: " << worst_naive);
  CHECK(not_ok == 0);
  CHECK(worst <= bound);
  // The bound discriminates: a plain running sum breaks it by far.
  CHECK(worst_naive > 4.0 * bound);
}
