// Quantiles of the normal, chi-square and Student's t distributions against printed tables
// (Abramowitz and Stegun, tables 26.1, 26.7 and 26.8; NIST/SEMATECH e-Handbook, 1.3.6.7).
#include <cmath>
#include <limits>

#include <forcesense/core/statistics.hpp>

#include "support/catch.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("chi-square quantiles match tables for the gate's dimensions", "[world][statistics]") {
  using forcesense::chi_square_quantile;
  CHECK_THAT(chi_square_quantile(0.99, 1), WithinAbs(6.6349, 5e-5));
  CHECK_THAT(chi_square_quantile(0.99, 3), WithinAbs(11.3449, 5e-5));
  CHECK_THAT(chi_square_quantile(0.99, 6), WithinAbs(16.8119, 5e-5));
  CHECK_THAT(chi_square_quantile(0.95, 2), WithinAbs(5.9915, 5e-5));
  CHECK_THAT(chi_square_quantile(0.975, 4), WithinAbs(11.1433, 5e-5));
  CHECK_THAT(chi_square_quantile(0.999, 10), WithinAbs(29.5883, 5e-5));
  CHECK_THAT(chi_square_quantile(0.05, 5), WithinAbs(1.1455, 5e-5));
  CHECK_THAT(chi_square_quantile(0.01, 1), WithinAbs(1.5709e-4, 5e-8));
  // Lower tail, as the known-load gain's noise bound uses it: chi2_nu(0.01) for nu = 2, 4, 10, 100.
  CHECK_THAT(chi_square_quantile(0.01, 2), WithinRel(0.0201007, 1e-4));
  CHECK_THAT(chi_square_quantile(0.01, 4), WithinRel(0.297109, 1e-4));
  CHECK_THAT(chi_square_quantile(0.01, 10), WithinRel(2.55821, 1e-4));
  CHECK_THAT(chi_square_quantile(0.01, 100), WithinRel(70.0649, 1e-4));
  // 0.997 is the 3-sigma rate of one dimension: chi2(0.997, 1) = 2.9677² = 8.8075.
  CHECK_THAT(chi_square_quantile(0.997, 1), WithinAbs(8.8075, 5e-4));
  for (int k = 1; k <= 10; ++k) {
    for (const double p : {0.9, 0.99, 0.997, 0.9999}) {
      INFO("k = " << k << ", p = " << p);
      CHECK_THAT(forcesense::chi_square_cdf(chi_square_quantile(p, k), k), WithinAbs(p, 1e-12));
    }
  }
  CHECK(std::isnan(chi_square_quantile(1.0, 3)));
  CHECK(std::isnan(chi_square_quantile(0.5, 0)));
}

TEST_CASE("Student t and normal quantiles match tables", "[world][statistics]") {
  using forcesense::student_t_quantile;
  CHECK_THAT(student_t_quantile(0.975, 5), WithinAbs(2.5706, 5e-5));
  CHECK_THAT(student_t_quantile(0.975, 1), WithinAbs(12.7062, 5e-5));
  CHECK_THAT(student_t_quantile(0.975, 2), WithinAbs(4.3027, 5e-5));
  CHECK_THAT(student_t_quantile(0.975, 4), WithinAbs(2.7764, 5e-5));
  CHECK_THAT(student_t_quantile(0.995, 3), WithinAbs(5.8409, 5e-5));
  CHECK_THAT(student_t_quantile(0.95, 30), WithinAbs(1.6973, 5e-5));
  CHECK_THAT(student_t_quantile(0.025, 5), WithinAbs(-2.5706, 5e-5));
  CHECK_THAT(student_t_quantile(0.975, std::numeric_limits<double>::infinity()),
             WithinAbs(1.95996, 5e-6));
  CHECK_THAT(forcesense::normal_quantile(0.975), WithinAbs(1.959964, 1e-6));
  CHECK_THAT(forcesense::normal_quantile(0.99865), WithinAbs(3.0000, 2e-4));
  CHECK_THAT(forcesense::interval_factor(0.95, 4), WithinAbs(2.7764, 5e-5));
  for (const double nu : {1.0, 2.5, 6.0, 100.0}) {
    INFO("nu = " << nu);
    CHECK_THAT(forcesense::student_t_cdf(student_t_quantile(0.9, nu), nu), WithinAbs(0.9, 1e-12));
  }
  CHECK(std::isnan(student_t_quantile(0.9, 0.0)));
}
