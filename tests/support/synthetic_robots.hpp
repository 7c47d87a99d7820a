// Synthetic robot descriptions of any length for scaling benchmarks and tests (test/bench support
// only; not robot data): N revolute links with D-H rows, masses, CoGs and inertia tensors drawn
// at compile time from a fixed-seed splitmix64 generator, so every build gets the same robot.
//
// Rows: alpha_{i-1} is 0, +90 or -90 degrees for about half of the links (as in real arms, which
// the chain folds at compile time) and uniform in (-180, 180) degrees otherwise; a_{i-1} in
// [0, 0.12] m, d_i in [-0.05, 0.15] m, theta offsets uniform in (-180, 180) degrees. Links:
// 0.3 to 3 kg, CoG within 5 cm of the frame origin, inertia tensors with diagonal entries in
// [0.002, 0.02] kg m^2 and off-diagonal entries below a tenth of the smallest diagonal one
// (diagonally dominant: positive definite). Joint limits +-180 degrees, 2 rad/s, 100 N m; a
// 0.1 m flange; gravity (0, 0, -9.80665) m/s^2.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string_view>

#include <forcesense/chain/dh.hpp>

namespace forcesense::test {

namespace synthetic {

/// splitmix64 (Steele, Lea and Flood 2014): one step of the state, one output.
constexpr std::uint64_t next(std::uint64_t& state) {
  state += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

/// Uniform in [lo, hi).
constexpr double uniform(std::uint64_t& state, double lo, double hi) {
  const double u = static_cast<double>(next(state) >> 11U) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

template <std::size_t N>
struct Rows {
  std::array<DhLink, N> links{};
  std::array<LinkMass, N> masses{};
};

template <std::size_t N>
constexpr Rows<N> make_rows(std::uint64_t seed) {
  constexpr double pi = std::numbers::pi;
  Rows<N> rows;
  std::uint64_t s = seed;
  for (std::size_t i = 0; i < N; ++i) {
    DhLink& l = rows.links[i];
    const double pick = uniform(s, 0.0, 1.0);
    if (pick < 0.16) {
      l.alpha_prev = 0.0;
    } else if (pick < 0.33) {
      l.alpha_prev = 0.5 * pi;
    } else if (pick < 0.5) {
      l.alpha_prev = -0.5 * pi;
    } else {
      l.alpha_prev = uniform(s, -pi, pi);
    }
    l.a_prev = uniform(s, 0.0, 0.12);
    l.d = uniform(s, -0.05, 0.15);
    l.theta_offset = uniform(s, -pi, pi);
    l.type = JointType::revolute;
    LinkMass& m = rows.masses[i];
    m.mass = uniform(s, 0.3, 3.0);
    for (double& c : m.cog) {
      c = uniform(s, -0.05, 0.05);
    }
    double smallest = 1.0;
    for (std::size_t k = 0; k < 3; ++k) {
      m.inertia[k] = uniform(s, 0.002, 0.02);
      smallest = m.inertia[k] < smallest ? m.inertia[k] : smallest;
    }
    for (std::size_t k = 3; k < 6; ++k) {
      m.inertia[k] = uniform(s, -0.1, 0.1) * smallest;
    }
    m.has_inertia = true;
  }
  return rows;
}

/// "synthetic<N>" as characters, and its length.
template <std::size_t N>
struct Name {
  static constexpr std::size_t digits = [] {
    std::size_t d = 0;
    std::size_t v = N;
    do {
      ++d;
      v /= 10;
    } while (v != 0);
    return d;
  }();
  static constexpr std::array<char, 9 + digits> chars = [] {
    std::array<char, 9 + digits> c{'s', 'y', 'n', 't', 'h', 'e', 't', 'i', 'c'};
    std::size_t v = N;
    for (std::size_t k = 0; k < digits; ++k) {
      c[9 + digits - 1 - k] = static_cast<char>('0' + static_cast<int>(v % 10));
      v /= 10;
    }
    return c;
  }();
  static constexpr std::string_view value{chars.data(), chars.size()};
};

}  // namespace synthetic

/// A synthetic N-link revolute robot description (see the file comment), named "synthetic<N>".
template <std::size_t N>
struct SyntheticRobot {
  static constexpr synthetic::Rows<N> rows = synthetic::make_rows<N>(0x5EEDULL + N);
  static constexpr std::string_view name = synthetic::Name<N>::value;  ///< "synthetic<N>"
  static constexpr std::array<DhLink, N> links = rows.links;
  static constexpr std::array<LinkMass, N> masses = rows.masses;
  static constexpr std::array<JointLimits, N> limits = [] {
    std::array<JointLimits, N> l{};
    for (auto& j : l) {
      j = JointLimits{-std::numbers::pi, std::numbers::pi, 2.0, 100.0};
    }
    return l;
  }();
  static constexpr DhLink flange{0.0, 0.0, 0.1, 0.0, JointType::revolute};
  static constexpr std::array<double, 3> gravity{0.0, 0.0, -9.80665};
};

}  // namespace forcesense::test
