// Random inputs for the reliability property tests: ordinary values, finite values of any size
// (huge, tiny, subnormal: arithmetic on them overflows or underflows) and non-finite ones (NaN,
// +-Inf), and the number of cases each property runs.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

#include "support/budget.hpp"
#include "support/catch.hpp"

namespace forcesense::test {

/// Cases per property: FORCESENSE_RELIABILITY_CASES from the environment when set; else one
/// million in an optimised build without sanitizers (a few seconds per property), and 20 000 in
/// a debug or sanitizer build (ASan at -O0 is about 30 times slower; the full count runs in the
/// Release test suite).
inline long reliability_cases() {
  if (const char* env = std::getenv("FORCESENSE_RELIABILITY_CASES")) {
    const long n = std::strtol(env, nullptr, 10);
    if (n > 0) {
      return n;
    }
  }
  return trials(1000000L, 20000L);
}

/// How the values of one case are drawn.
enum class Draw {
  ordinary,  ///< every value in [-scale, scale]
  extreme,   ///< finite, but some components huge (up to DBL_MAX), tiny or zero
  any,       ///< some components NaN or +-Inf as well
};

/// Random values for one run of a property, from Catch's seed (--rng-seed).
class RandomInputs {
 public:
  RandomInputs() : rng_(Catch::rngSeed()) {}

  /// The kind of the next case: ordinary 40 %, extreme 30 %, any 30 %.
  Draw draw() {
    const auto u = rng_() % 10;
    return u < 4 ? Draw::ordinary : (u < 7 ? Draw::extreme : Draw::any);
  }

  /// One value of kind `d` on the scale `scale` (a quarter of the components of non-ordinary
  /// cases are special).
  double value(Draw d, double scale) {
    const auto u = rng_() % 16;
    if (d == Draw::ordinary || u >= 4) {
      return scale * (2.0 * unit() - 1.0);
    }
    if (d == Draw::any && u < 2) {
      constexpr double inf = std::numeric_limits<double>::infinity();
      const double specials[3] = {std::numeric_limits<double>::quiet_NaN(), inf, -inf};
      return specials[rng_() % 3];
    }
    switch (rng_() % 4) {
      case 0:  // huge: 1e300 .. DBL_MAX, either sign
        return (rng_() % 2 ? 1.0 : -1.0) * std::numeric_limits<double>::max() *
               std::pow(10.0, -8.0 * unit());
      case 1:
        return (rng_() % 2 ? 1.0 : -1.0) * std::numeric_limits<double>::denorm_min() *
               static_cast<double>(rng_() % 1000);
      case 2:
        return 0.0;
      default:  // any exponent
        return (2.0 * unit() - 1.0) * std::pow(10.0, 600.0 * unit() - 300.0);
    }
  }

  template <class V>
  V vector(Draw d, double scale) {
    V v;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      v(i) = value(d, scale);
    }
    return v;
  }

  double unit() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }

  std::uint64_t bits() { return rng_(); }

 private:
  std::mt19937_64 rng_;
};

/// The first violation of a property, for the report; counting instead of asserting per case
/// keeps a million cases fast.
struct Violations {
  long count = 0;
  std::string first;

  void check(bool ok, long k, const char* what) {
    if (!ok) {
      if (count++ == 0) {
        first = "case " + std::to_string(k) + ": " + what;
      }
    }
  }
};

}  // namespace forcesense::test
