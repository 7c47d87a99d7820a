/// \file
/// \brief Quantiles of the normal, chi-square and Student's t distributions, for consistency
/// gates (`WorldModel::fuse`) and confidence intervals from fits whose noise is estimated from
/// few residuals.
///
/// Each quantile starts from a closed-form approximation (Acklam's rational approximation for the
/// normal, Wilson and Hilferty, 1931, for chi-square, the Cornish-Fisher expansion for t) and is
/// refined by safeguarded Newton steps on the exact distribution function: the regularized
/// incomplete gamma P(k/2, x/2) for chi-square and the regularized incomplete beta
/// I_{ν/(ν+t²)}(ν/2, 1/2) for t (series and continued fractions as in Press et al., Numerical
/// Recipes, 3rd ed., sections 6.2 and 6.4). The results agree with printed tables to their last
/// digit (about 1e-12 relative).
///
/// All functions are noexcept and allocate nothing; they return NaN for arguments outside their
/// domain.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <forcesense/config.hpp>

namespace forcesense {

namespace detail {

// Regularized lower incomplete gamma P(a, x), a > 0, x >= 0.
inline double gamma_p(double a, double x) noexcept {
  if (!(x > 0.0)) {
    return 0.0;
  }
  const double log_prefix = -x + a * std::log(x) - std::lgamma(a);
  constexpr double eps = 1e-16;
  if (x < a + 1.0) {
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < 1000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * eps) {
        break;
      }
    }
    return std::min(1.0, sum * std::exp(log_prefix));
  }
  // Continued fraction for Q(a, x) (modified Lentz).
  constexpr double tiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / tiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    d = std::abs(d) < tiny ? tiny : d;
    c = b + an / c;
    c = std::abs(c) < tiny ? tiny : c;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < eps) {
      break;
    }
  }
  return std::max(0.0, 1.0 - std::exp(log_prefix) * h);
}

// Continued fraction of the incomplete beta function (modified Lentz).
inline double beta_fraction(double a, double b, double x) noexcept {
  constexpr double tiny = 1e-300;
  constexpr double eps = 1e-16;
  const double qab = a + b;
  const double qap = a + 1.0;
  const double qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  d = std::abs(d) < tiny ? tiny : d;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m < 1000; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    d = std::abs(d) < tiny ? tiny : d;
    c = 1.0 + aa / c;
    c = std::abs(c) < tiny ? tiny : c;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    d = std::abs(d) < tiny ? tiny : d;
    c = 1.0 + aa / c;
    c = std::abs(c) < tiny ? tiny : c;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < eps) {
      break;
    }
  }
  return h;
}

// Regularized incomplete beta I_x(a, b), a, b > 0, 0 <= x <= 1.
inline double beta_i(double a, double b, double x) noexcept {
  if (!(x > 0.0)) {
    return 0.0;
  }
  if (!(x < 1.0)) {
    return 1.0;
  }
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) {
    return front * beta_fraction(a, b, x) / a;
  }
  return 1.0 - front * beta_fraction(b, a, 1.0 - x) / b;
}

// Solves cdf(x) = p for an increasing cdf with density pdf, from x0 inside [lo, hi] (hi may be
// expanded), by Newton steps that fall back to bisection when they leave the bracket.
template <class Cdf, class Pdf>
double solve_quantile(double p, double x0, double lo, double hi, Cdf cdf, Pdf pdf) noexcept {
  for (int i = 0; i < 200 && cdf(hi) < p; ++i) {
    lo = hi;
    hi *= 2.0;
  }
  double x = std::clamp(x0, lo, hi);
  for (int i = 0; i < 200; ++i) {
    const double f = cdf(x) - p;
    if (f == 0.0) {
      return x;
    }
    (f < 0.0 ? lo : hi) = x;
    const double g = pdf(x);
    double next = g > 0.0 ? x - f / g : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) {
      next = 0.5 * (lo + hi);
    }
    if (std::abs(next - x) <= 1e-14 * std::abs(x) || hi - lo <= 1e-15 * std::abs(hi)) {
      return next;
    }
    x = next;
  }
  return x;
}

}  // namespace detail

/// \brief The normal distribution function Φ(z).
/// \param[in] z standard score
/// \note Real-time: noexcept, no allocation.
inline double normal_cdf(double z) noexcept {
  return 0.5 * std::erfc(-z / std::numbers::sqrt2);
}

/// \brief The standard normal quantile Φ⁻¹(p): Acklam's approximation refined by one Halley step.
/// \param[in] p probability, 0 < p < 1
/// \return z with Φ(z) = p; NaN outside (0, 1)
/// \note Real-time: noexcept, no allocation.
inline double normal_quantile(double p) noexcept {
  if (!(p > 0.0 && p < 1.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                          1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                          6.680131188771972e+01, -1.328068155288572e+01};
  constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                          -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                          3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double z = 0.0;
  if (p < p_low || p > 1.0 - p_low) {
    const double q = std::sqrt(-2.0 * std::log(p < p_low ? p : 1.0 - p));
    z = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    z = p < p_low ? z : -z;
  } else {
    const double q = p - 0.5;
    const double r = q * q;
    z = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  const double e = normal_cdf(z) - p;
  const double u = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(0.5 * z * z);
  return z - u / (1.0 + 0.5 * z * u);
}

/// \brief The chi-square distribution function P(χ²_k ≤ x).
/// \param[in] x value, >= 0
/// \param[in] dof degrees of freedom k, >= 1
/// \return the probability; NaN for dof < 1 or NaN x
/// \note Real-time: noexcept, no allocation.
inline double chi_square_cdf(double x, int dof) noexcept {
  if (dof < 1 || std::isnan(x)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return detail::gamma_p(0.5 * dof, 0.5 * x);
}

/// \brief The chi-square quantile: x with P(χ²_k ≤ x) = p.
/// \param[in] p probability, 0 < p < 1
/// \param[in] dof degrees of freedom k, >= 1
/// \return the quantile; NaN for p outside (0, 1) or dof < 1
/// \note Real-time: noexcept, no allocation.
inline double chi_square_quantile(double p, int dof) noexcept {
  if (!(p > 0.0 && p < 1.0) || dof < 1) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double k = dof;
  const double h = 2.0 / (9.0 * k);
  const double w = 1.0 - h + normal_quantile(p) * std::sqrt(h);
  const double x0 = w > 0.0 ? k * w * w * w : 0.5 * k * p;
  const double log_norm = -0.5 * k * std::numbers::ln2 - std::lgamma(0.5 * k);
  auto cdf = [&](double x) { return detail::gamma_p(0.5 * k, 0.5 * x); };
  auto pdf = [&](double x) {
    return x > 0.0 ? std::exp(log_norm + (0.5 * k - 1.0) * std::log(x) - 0.5 * x) : 0.0;
  };
  return detail::solve_quantile(p, x0, 0.0, std::max(2.0 * x0, k + 10.0), cdf, pdf);
}

/// \brief Student's t distribution function P(T_ν ≤ t).
/// \param[in] t value
/// \param[in] dof degrees of freedom ν > 0 (infinity gives the normal distribution)
/// \return the probability; NaN for dof ≤ 0 or NaN t
/// \note Real-time: noexcept, no allocation.
inline double student_t_cdf(double t, double dof) noexcept {
  if (!(dof > 0.0) || std::isnan(t)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (std::isinf(dof)) {
    return normal_cdf(t);
  }
  const double tail = 0.5 * detail::beta_i(0.5 * dof, 0.5, dof / (dof + t * t));
  return t > 0.0 ? 1.0 - tail : tail;
}

/// \brief Student's t quantile: t with P(T_ν ≤ t) = p.
/// \param[in] p probability, 0 < p < 1
/// \param[in] dof degrees of freedom ν > 0 (infinity gives the normal quantile)
/// \return the quantile; NaN for p outside (0, 1) or dof ≤ 0
/// \note Real-time: noexcept, no allocation.
inline double student_t_quantile(double p, double dof) noexcept {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (std::isinf(dof)) {
    return normal_quantile(p);
  }
  if (p < 0.5) {
    return -student_t_quantile(1.0 - p, dof);
  }
  if (p == 0.5) {
    return 0.0;
  }
  const double z = normal_quantile(p);
  const double z3 = z * z * z;
  const double t0 =
      z + (z3 + z) / (4.0 * dof) + (5.0 * z3 * z * z + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof);
  const double log_norm = std::lgamma(0.5 * (dof + 1.0)) - std::lgamma(0.5 * dof) -
                          0.5 * std::log(dof * std::numbers::pi);
  auto cdf = [&](double t) { return student_t_cdf(t, dof); };
  auto pdf = [&](double t) {
    return std::exp(log_norm - 0.5 * (dof + 1.0) * std::log1p(t * t / dof));
  };
  return detail::solve_quantile(p, t0, 0.0, std::max(2.0 * t0, 4.0), cdf, pdf);
}

/// \brief Half-width multiplier of a two-sided confidence interval: an estimate ± this times its
/// standard error holds the truth with `probability` when the standard error comes from a noise
/// estimate with `dof` degrees of freedom (Student's t; infinity for a known noise: normal).
/// \param[in] probability coverage, 0 < probability < 1 (e.g. 0.95)
/// \param[in] dof degrees of freedom of the noise estimate, > 0, or infinity
/// \return t_{(1 + probability)/2, dof}; NaN outside the domain
/// \note Real-time: noexcept, no allocation.
inline double interval_factor(double probability, double dof) noexcept {
  return student_t_quantile(0.5 * (1.0 + probability), dof);
}

}  // namespace forcesense
