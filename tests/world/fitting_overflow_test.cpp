// Fits of finite data so large that their sums overflow: refused with an error, never a result
// with Inf or NaN figures reported as success (found by the fitting fuzz target).
#include <cmath>
#include <vector>

#include <forcesense/world/fitting.hpp>

#include "support/catch.hpp"

TEST_CASE("a polynomial fit whose residual sums overflow is refused, not returned with Inf",
          "[world][fitting][polynomial]") {
  // |y| near 1e300: the residuals' squares overflow, so RMS and sigma would be +Inf.
  const std::vector<double> x{0, 1, 2, 3, 4};
  const std::vector<double> y{1e300, -1e300, 1e300, -1e300, 1e300};
  for (int order = 0; order <= 2; ++order) {
    const auto fit = forcesense::fit_polynomial(x, y, order);
    INFO("order " << order);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == forcesense::Errc::out_of_range);
  }
  forcesense::PolynomialOptions options;
  options.max_order = 2;
  CHECK_FALSE(forcesense::fit_polynomial_escalating(x, y, options).has_value());
  // The same shape at an ordinary scale fits.
  std::vector<double> small;
  for (double v : y) {
    small.push_back(v * 1e-300);
  }
  const auto ok = forcesense::fit_polynomial(x, small, 2);
  REQUIRE(ok.has_value());
  CHECK(std::isfinite(ok->rms));
}
