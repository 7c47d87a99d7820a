/// \file
/// \brief A seeded random source whose numbers are the same on every platform: the standard
/// engine `std::mt19937_64` (fully specified) with our own uniform and Gaussian transforms (the
/// standard distributions are implementation-defined).
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace forcesense::sim {

/// \brief Deterministic random numbers for one seed.
class Random {
 public:
  /// \brief A source for `seed`.
  /// \param[in] seed any value; the same seed gives the same sequence everywhere
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  /// \brief Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11U) * 0x1.0p-53; }

  /// \brief Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  /// \brief Integer uniform in [lo, hi].
  int integer(int lo, int hi) {
    return lo + static_cast<int>(uniform() * static_cast<double>(hi - lo + 1));
  }

  /// \brief Standard normal (Box-Muller, one value per call; the pair's second is kept).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = uniform();
    while (u <= 0.0) {
      u = uniform();
    }
    const double v = uniform();
    const double r = std::sqrt(-2.0 * std::log(u));
    spare_ = r * std::sin(2.0 * std::numbers::pi * v);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * v);
  }

  /// \brief A new independent seed drawn from this source (for sub-streams).
  std::uint64_t fork() { return engine_(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace forcesense::sim
