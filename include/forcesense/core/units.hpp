/// \file
/// \brief SI inside, named conversions at the edges: pounds-force, inches, inch-pounds, degrees.
///
/// Every non-SI number in forcesense (the thesis' tables, robot data sheets) passes through one of
/// these functions once, where it is defined. The factors are the exact definitions:
/// 1 in = 0.0254 m, 1 lb = 0.45359237 kg, standard gravity 9.80665 m/s², so
/// 1 lbf = 0.45359237 · 9.80665 N = 4.4482216152605 N and 1 in·lbf = 0.0254 · 4.4482216152605 N·m.
#pragma once

#include <numbers>

#include <forcesense/config.hpp>

namespace forcesense::units {

/// Standard acceleration of gravity [m/s²] (CGPM 1901, exact).
inline constexpr double standard_gravity = 9.80665;
/// One international inch [m] (exact).
inline constexpr double inch = 0.0254;
/// One millimetre [m].
inline constexpr double millimetre = 1e-3;
/// One avoirdupois pound of mass [kg] (exact).
inline constexpr double pound_mass = 0.45359237;
/// One pound-force [N] (exact: pound mass times standard gravity).
inline constexpr double pound_force = pound_mass * standard_gravity;
/// One inch-pound (inch times pound-force) [N·m] (exact).
inline constexpr double inch_pound_force = inch * pound_force;
/// One degree [rad].
inline constexpr double degree = std::numbers::pi / 180.0;

/// \brief Pounds-force to newtons.
constexpr double from_lbf(double force_lbf) noexcept {
  return force_lbf * pound_force;
}

/// \brief Newtons to pounds-force.
constexpr double to_lbf(double force) noexcept {
  return force / pound_force;
}

/// \brief Inch-pounds (torque or moment) to newton-metres.
constexpr double from_inlbf(double moment_inlbf) noexcept {
  return moment_inlbf * inch_pound_force;
}

/// \brief Newton-metres to inch-pounds.
constexpr double to_inlbf(double moment) noexcept {
  return moment / inch_pound_force;
}

/// \brief Inches to metres.
constexpr double from_in(double length_in) noexcept {
  return length_in * inch;
}

/// \brief Metres to inches.
constexpr double to_in(double length) noexcept {
  return length / inch;
}

/// \brief Millimetres to metres.
constexpr double from_mm(double length_mm) noexcept {
  return length_mm * millimetre;
}

/// \brief Metres to millimetres.
constexpr double to_mm(double length) noexcept {
  return length / millimetre;
}

/// \brief Pounds (mass) to kilograms.
constexpr double from_lb(double mass_lb) noexcept {
  return mass_lb * pound_mass;
}

/// \brief Kilograms to pounds (mass).
constexpr double to_lb(double mass) noexcept {
  return mass / pound_mass;
}

/// \brief Degrees to radians.
constexpr double from_deg(double angle_deg) noexcept {
  return angle_deg * degree;
}

/// \brief Radians to degrees.
constexpr double to_deg(double angle) noexcept {
  return angle / degree;
}

/// \brief User-defined literals for tests and examples: `12.0_lbf`, `90.0_deg`, `4.8_in`.
/// Opt in with `using namespace forcesense::units::literals;` inside a function.
namespace literals {
constexpr double operator""_lbf(long double v) noexcept {
  return from_lbf(static_cast<double>(v));
}

constexpr double operator""_inlbf(long double v) noexcept {
  return from_inlbf(static_cast<double>(v));
}

constexpr double operator""_in(long double v) noexcept {
  return from_in(static_cast<double>(v));
}

constexpr double operator""_mm(long double v) noexcept {
  return from_mm(static_cast<double>(v));
}

constexpr double operator""_deg(long double v) noexcept {
  return from_deg(static_cast<double>(v));
}
}  // namespace literals

}  // namespace forcesense::units
