#include <forcesense/core/units.hpp>

#include "support/catch.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
namespace units = forcesense::units;

TEST_CASE("pound-force and inch-pound match their exact definitions", "[core][units]") {
  // 1 lbf = 0.45359237 kg * 9.80665 m/s^2 = 4.4482216152605 N exactly.
  CHECK_THAT(units::from_lbf(1.0), WithinRel(4.4482216152605, 1e-15));
  CHECK_THAT(units::from_in(1.0), WithinRel(0.0254, 1e-15));
  // 1 in*lbf = 0.0254 * 4.4482216152605 = 0.112984829027617 N m.
  CHECK_THAT(units::from_inlbf(1.0), WithinRel(0.112984829027617, 1e-14));
  CHECK_THAT(units::from_lb(1.0), WithinRel(0.45359237, 1e-15));
  CHECK_THAT(units::from_mm(546.1), WithinRel(0.5461, 1e-15));
}

TEST_CASE("every conversion round-trips", "[core][units]") {
  const double x = GENERATE(-1234.5, -1.0, 0.0, 0.7, 3.0, 35.0, 213.2);
  CHECK_THAT(units::to_lbf(units::from_lbf(x)), WithinAbs(x, 1e-12));
  CHECK_THAT(units::to_inlbf(units::from_inlbf(x)), WithinAbs(x, 1e-12));
  CHECK_THAT(units::to_in(units::from_in(x)), WithinAbs(x, 1e-12));
  CHECK_THAT(units::to_mm(units::from_mm(x)), WithinAbs(x, 1e-12));
  CHECK_THAT(units::to_deg(units::from_deg(x)), WithinAbs(x, 1e-12));
  CHECK_THAT(units::to_lb(units::from_lb(x)), WithinAbs(x, 1e-12));
}

TEST_CASE("degree conversions hit the landmarks", "[core][units]") {
  CHECK_THAT(units::from_deg(180.0), WithinRel(3.14159265358979323846, 1e-15));
  CHECK_THAT(units::from_deg(90.0), WithinRel(1.57079632679489661923, 1e-15));
  CHECK_THAT(units::to_deg(1.0), WithinRel(57.295779513082320876, 1e-15));
}

TEST_CASE("literals equal the named conversions and are constexpr", "[core][units]") {
  using namespace forcesense::units::literals;
  static_assert(4.0_lbf > 17.79 && 4.0_lbf < 17.80);
  static_assert(90.0_deg == units::from_deg(90.0));
  CHECK(0.7_lbf == units::from_lbf(0.7));
  CHECK(4.8_in == units::from_in(4.8));
  CHECK(200.0_inlbf == units::from_inlbf(200.0));
  CHECK(76.0_mm == units::from_mm(76.0));
}
