/// \file
/// \brief Compile-time helpers for the chain: unrolled loops, constexpr sine/cosine of constant
/// D-H angles, and classification of angles that fold to exact 0, +-1 factors.
#pragma once

#include <cstddef>
#include <numbers>
#include <type_traits>
#include <utility>

#include <forcesense/config.hpp>

namespace forcesense::detail {

/// Calls `f(std::integral_constant<std::size_t, I>{})` for I = 0 .. N-1, in order.
template <std::size_t N, class F>
FORCESENSE_DETAIL_INLINE constexpr void static_for(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) FORCESENSE_DETAIL_INLINE {
    (f(std::integral_constant<std::size_t, I>{}), ...);
  }
  (std::make_index_sequence<N>{});
}

/// Calls `f(std::integral_constant<std::size_t, I>{})` for I = N-1 .. 0, in order.
template <std::size_t N, class F>
FORCESENSE_DETAIL_INLINE constexpr void static_for_reverse(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) FORCESENSE_DETAIL_INLINE {
    (f(std::integral_constant<std::size_t, N - 1 - I>{}), ...);
  }
  (std::make_index_sequence<N>{});
}

/// The joints of an N-joint chain that move body `body` (body indices of chain.hpp) are joints
/// 1 .. min(body, N), i.e. 0-based indices k < min(body, N). Calls `moving(k)` for those and
/// `still(k)` for the others, as `std::integral_constant<std::size_t, k>`, for k = 0 .. N-1.
template <std::size_t N, class Moving, class Still>
FORCESENSE_DETAIL_INLINE constexpr void for_each_joint(int body, Moving&& moving, Still&& still) {
  const int count = body < static_cast<int>(N) ? body : static_cast<int>(N);
  static_for<N>([&](auto i) FORCESENSE_DETAIL_INLINE {
    if (static_cast<int>(decltype(i)::value) < count) {
      moving(i);
    } else {
      still(i);
    }
  });
}

/// Angles that make the rotation entries exact zeros and ones.
enum class AngleKind { zero, plus_half_pi, minus_half_pi, pi, general };

/// Angle reduced to (-pi, pi].
constexpr double wrap_angle(double x) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  while (x > std::numbers::pi) {
    x -= two_pi;
  }
  while (x <= -std::numbers::pi) {
    x += two_pi;
  }
  return x;
}

constexpr bool near_angle(double a, double b) {
  const double e = a - b;
  return e < 1e-12 && e > -1e-12;
}

/// Which of the foldable angles `x` is (to 1e-12 rad, so that from_deg(90.0) counts as pi/2).
constexpr AngleKind classify_angle(double x) {
  const double w = wrap_angle(x);
  if (near_angle(w, 0.0)) {
    return AngleKind::zero;
  }
  if (near_angle(w, 0.5 * std::numbers::pi)) {
    return AngleKind::plus_half_pi;
  }
  if (near_angle(w, -0.5 * std::numbers::pi)) {
    return AngleKind::minus_half_pi;
  }
  if (near_angle(w, std::numbers::pi) || near_angle(w, -std::numbers::pi)) {
    return AngleKind::pi;
  }
  return AngleKind::general;
}

/// sin of a compile-time angle, by Taylor series after reduction to [-pi/2, pi/2] (error below
/// 1e-15; only used for constant D-H angles that are not multiples of 90 degrees).
constexpr double constexpr_sin(double x) {
  double w = wrap_angle(x);
  if (w > 0.5 * std::numbers::pi) {
    w = std::numbers::pi - w;
  } else if (w < -0.5 * std::numbers::pi) {
    w = -std::numbers::pi - w;
  }
  double term = w;
  double sum = w;
  const double w2 = w * w;
  for (int k = 1; k < 30; ++k) {
    const double n = 2.0 * static_cast<double>(k);
    term *= -w2 / (n * (n + 1.0));
    sum += term;
  }
  return sum;
}

/// cos of a compile-time angle: sin(x + pi/2).
constexpr double constexpr_cos(double x) {
  return constexpr_sin(x + 0.5 * std::numbers::pi);
}

/// Cosine with the foldable angles exact.
constexpr double exact_cos(double x) {
  switch (classify_angle(x)) {
    case AngleKind::zero:
      return 1.0;
    case AngleKind::plus_half_pi:
    case AngleKind::minus_half_pi:
      return 0.0;
    case AngleKind::pi:
      return -1.0;
    case AngleKind::general:
      break;
  }
  return constexpr_cos(x);
}

/// Sine with the foldable angles exact.
constexpr double exact_sin(double x) {
  switch (classify_angle(x)) {
    case AngleKind::zero:
    case AngleKind::pi:
      return 0.0;
    case AngleKind::plus_half_pi:
      return 1.0;
    case AngleKind::minus_half_pi:
      return -1.0;
    case AngleKind::general:
      break;
  }
  return constexpr_sin(x);
}

}  // namespace forcesense::detail
