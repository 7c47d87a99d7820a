/// \file
/// \brief Polynomial curves y(x) of a fixed order or with order escalation by R² and an
/// information criterion (thesis future work 7.2.2.3.1): `fit_polynomial`,
/// `fit_polynomial_escalating`, `PolynomialFit`.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/QR>

#include <forcesense/config.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/fit/common.hpp>

namespace forcesense {

/// \brief Which information criterion penalises extra polynomial terms.
enum class OrderCriterion {
  bic,                 ///< Bayesian (Schwarz): n ln(RSS/n) + p ln n
  aicc,                ///< Akaike, small-sample corrected: n ln(RSS/n) + 2p + 2p(p+1)/(n-p-1)
  adjusted_r_squared,  ///< 1 - (1-R²)(n-1)/(n-p), larger is better
};

/// \brief Why the order escalation stopped where it did.
enum class OrderReason {
  threshold_reached,  ///< R² reached the threshold at an order the penalty accepted
  penalty_stopped,    ///< more terms no longer improved the criterion: they would fit noise
  max_order_reached,  ///< the order limit came first; returns the best order by the criterion
  data_limited,       ///< too few (distinct) points for a higher order
  fixed,              ///< the order was given (`fit_polynomial` with a fixed order)
};

/// \brief Short name of an order reason, for messages and logs.
constexpr const char* to_string(OrderReason reason) noexcept {
  switch (reason) {
    case OrderReason::threshold_reached:
      return "threshold_reached";
    case OrderReason::penalty_stopped:
      return "penalty_stopped";
    case OrderReason::max_order_reached:
      return "max_order_reached";
    case OrderReason::data_limited:
      return "data_limited";
    case OrderReason::fixed:
      return "fixed";
  }
  return "unknown";
}

/// \brief Settings of the polynomial order escalation (thesis future work 7.2.2.3.1).
struct PolynomialOptions {
  int min_order = 1;  ///< first order tried (>= 0)
  int max_order = 8;  ///< last order tried (>= min_order)
  /// Stop once R² reaches this (0 < threshold <= 1). The default 1 leaves the order to the
  /// criterion: a high R² says little when y is dominated by a low-order term (y = 10x + 0.3x³
  /// with a 6-sigma cubic term has R² = 0.9999 at order 1), so a lower threshold can stop
  /// before a significant term. Set one (e.g. 0.999) only to cap the order for a known purpose.
  double r_squared_threshold = 1.0;
  /// The penalty for extra terms. BIC is the default: on a noisy cubic (100 trials) it chose
  /// order 3 in 94, while adjusted R² chose order 5 or more in 23 (it penalises too little).
  OrderCriterion criterion = OrderCriterion::bic;
  /// Orders tried past the best one before giving up on improvement (>= 1); 2 lets an odd or
  /// even shape skip one order whose term is ~zero.
  int patience = 2;
};

/// \brief A polynomial y(x) = Σ c_k t^k with t = (x - x_offset) / x_scale (scaled for
/// conditioning).
struct PolynomialFit {
  Eigen::VectorXd coefficients;     ///< c_0 .. c_order in the scaled variable t [unit of y]
  double x_offset = 0.0;            ///< [unit of x]
  double x_scale = 1.0;             ///< [unit of x], > 0
  int order = 0;                    ///< chosen order
  double rms = 0.0;                 ///< RMS of the residuals [unit of y]
  double r_squared = 0.0;           ///< 1 - RSS/TSS (1 when y is constant and fitted exactly)
  double adjusted_r_squared = 0.0;  ///< 1 - (1 - R²)(n - 1)/(n - p)
  double bic = 0.0;                 ///< n ln(RSS/n) + p ln n (RSS floored to avoid -inf)
  double aicc = 0.0;                ///< n ln(RSS/n) + 2p + 2p(p+1)/(n-p-1)
  double sigma = 0.0;               ///< residual standard deviation sqrt(RSS/(n-p)) [unit of y]
  double dof = 0.0;                 ///< degrees of freedom of `sigma`, n - p
  Eigen::MatrixXd covariance;       ///< covariance of `coefficients`
  OrderReason reason = OrderReason::fixed;  ///< why this order
  std::string explanation;                  ///< the same, for a person, with the figures
  std::size_t count = 0;                    ///< number of points

  /// \brief y at `x`.
  [[nodiscard]] double operator()(double x) const noexcept;

  /// \brief Standard deviation of the fitted curve at `x` (from `covariance`) [unit of y].
  [[nodiscard]] double standard_error(double x) const;

  /// \brief Half-width of the two-sided confidence interval of the curve at `x`:
  /// `interval_factor(probability, dof) · standard_error(x)` (Student's t, since `sigma` is
  /// estimated from n - p residuals; with 6 points and a line, 95 % needs 2.78 standard errors,
  /// not 1.96) [unit of y].
  /// \param[in] x           where [unit of x]
  /// \param[in] probability coverage, 0 < probability < 1 (e.g. 0.95)
  [[nodiscard]] double confidence_half_width(double x, double probability) const;

  /// \brief The coefficients of powers of x itself, a_0 .. a_order (worse conditioned).
  [[nodiscard]] Eigen::VectorXd power_coefficients() const;
};

namespace detail {

/// One least-squares polynomial of order k in the scaled variable t; false when rank-deficient.
template <class DerivedT, class DerivedY>
bool polynomial_order(const Eigen::MatrixBase<DerivedT>& t,
                      const Eigen::MatrixBase<DerivedY>& y,
                      int order,
                      PolynomialFit& fit) {
  const Eigen::Index n = t.size();
  const Eigen::Index p = order + 1;
  Eigen::MatrixXd V(n, p);
  V.col(0).setOnes();
  for (Eigen::Index k = 1; k < p; ++k) {
    V.col(k) = V.col(k - 1).cwiseProduct(t);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(V);
  if (qr.rank() < p) {
    return false;
  }
  fit.coefficients = qr.solve(y);
  fit.order = order;
  const double rss = (V * fit.coefficients - y).squaredNorm();
  const double mean = y.mean();
  const double tss = (y.array() - mean).square().sum();
  const double nd = static_cast<double>(n);
  const double pd = static_cast<double>(p);
  fit.rms = std::sqrt(rss / nd);
  fit.r_squared = tss > 0.0 ? 1.0 - rss / tss : 1.0;
  fit.adjusted_r_squared = 1.0 - (1.0 - fit.r_squared) * (nd - 1.0) / (nd - pd);
  // Floor the RSS so a noise-free fit gives a very low, finite criterion rather than -inf.
  const double floor = std::max(tss, y.squaredNorm()) * 1e-28 + 1e-300;
  const double ll = nd * std::log(std::max(rss, floor) / nd);
  fit.bic = ll + pd * std::log(nd);
  fit.aicc = ll + 2.0 * pd +
             (nd - pd - 1.0 > 0.0 ? 2.0 * pd * (pd + 1.0) / (nd - pd - 1.0)
                                  : std::numeric_limits<double>::max());
  const double var = rss / (nd - pd);
  fit.sigma = std::sqrt(var);
  fit.dof = nd - pd;
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p);
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd cov_z = var * Rinv * Rinv.transpose();
  const auto& perm = qr.colsPermutation();
  fit.covariance = perm * cov_z * perm.transpose();
  return true;
}

/// R² for a message: "1 - 1.4e-04" near 1, where "%.3g" would print a misleading "1".
inline std::string r_squared_text(double r2) {
  if (r2 >= 0.999 && r2 < 1.0) {
    return "1 - " + format_number<3>(1.0 - r2);
  }
  return format_number<3>(r2);
}

/// Criterion value where smaller is better.
inline double order_score(const PolynomialFit& f, OrderCriterion c) {
  switch (c) {
    case OrderCriterion::bic:
      return f.bic;
    case OrderCriterion::aicc:
      return f.aicc;
    case OrderCriterion::adjusted_r_squared:
      return -f.adjusted_r_squared;
  }
  return f.bic;
}

/// Checks x and y and builds the scaled variable.
inline Status polynomial_data(std::span<const double> x,
                              std::span<const double> y,
                              Eigen::VectorXd& t,
                              Eigen::VectorXd& yv,
                              double& offset,
                              double& scale) {
  if (x.size() != y.size()) {
    return make_error(Errc::invalid_argument, "polynomial fit: " + std::to_string(x.size()) +
                                                  " x values but " + std::to_string(y.size()) +
                                                  " y values");
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      return make_error(Errc::not_finite,
                        "polynomial fit: sample " + std::to_string(i) + " holds NaN or Inf");
    }
  }
  const auto n = static_cast<Eigen::Index>(x.size());
  t.resize(n);
  yv.resize(n);
  double lo = std::numeric_limits<double>::max();
  double hi = std::numeric_limits<double>::lowest();
  for (std::size_t i = 0; i < x.size(); ++i) {
    lo = std::min(lo, x[i]);
    hi = std::max(hi, x[i]);
  }
  offset = n > 0 ? 0.5 * (lo + hi) : 0.0;
  scale = n > 0 && hi > lo ? 0.5 * (hi - lo) : 1.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    t(i) = (x[static_cast<std::size_t>(i)] - offset) / scale;
    yv(i) = y[static_cast<std::size_t>(i)];
  }
  return {};
}

}  // namespace detail

inline double PolynomialFit::operator()(double x) const noexcept {
  const double t = (x - x_offset) / x_scale;
  double v = 0.0;
  for (Eigen::Index k = coefficients.size() - 1; k >= 0; --k) {
    v = v * t + coefficients(k);
  }
  return v;
}

inline double PolynomialFit::standard_error(double x) const {
  const double t = (x - x_offset) / x_scale;
  Eigen::VectorXd v(coefficients.size());
  double tk = 1.0;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    v(k) = tk;
    tk *= t;
  }
  return std::sqrt(std::max(0.0, v.dot(covariance * v)));
}

inline double PolynomialFit::confidence_half_width(double x, double probability) const {
  return interval_factor(probability, dof) * standard_error(x);
}

inline Eigen::VectorXd PolynomialFit::power_coefficients() const {
  // Σ c_k ((x - o)/s)^k: expand each (x - o)^k binomially.
  const Eigen::Index p = coefficients.size();
  Eigen::VectorXd a = Eigen::VectorXd::Zero(p);
  for (Eigen::Index k = 0; k < p; ++k) {
    const double ck = coefficients(k) / std::pow(x_scale, static_cast<double>(k));
    double binom = 1.0;  // C(k, j)
    for (Eigen::Index j = 0; j <= k; ++j) {
      a(j) += ck * binom * std::pow(-x_offset, static_cast<double>(k - j));
      binom = binom * static_cast<double>(k - j) / static_cast<double>(j + 1);
    }
  }
  return a;
}

/// \brief Polynomial y(x) of a fixed order by least squares (QR of the Vandermonde matrix in the
/// scaled variable t = (x - x_offset)/x_scale, t in [-1, 1]).
/// \param[in] x abscissae [any unit]
/// \param[in] y ordinates [any unit], as many as `x`
/// \param[in] order the polynomial order, >= 0
/// \return the fit (`reason` = `fixed`), or an error: `invalid_argument` (sizes differ, order
///   < 0), `not_finite` (index given), `too_few_samples` (needs order + 2 samples so the noise
///   can be estimated), `degenerate` (fewer distinct x values than order + 1: QR rank),
///   `out_of_range` (finite data so large that the fit's sums overflow).
template <ContiguousRangeOf<double> X, ContiguousRangeOf<double> Y>
Expected<PolynomialFit> fit_polynomial(const X& x, const Y& y, int order) {
  if constexpr (!std::same_as<X, std::span<const double>> ||
                !std::same_as<Y, std::span<const double>>) {
    return fit_polynomial(std::span<const double>(x), std::span<const double>(y), order);
  } else {
    if (order < 0) {
      return make_error(Errc::invalid_argument,
                        "polynomial fit: order " + std::to_string(order) + " < 0");
    }
    Eigen::VectorXd t;
    Eigen::VectorXd yv;
    PolynomialFit fit;
    if (Status s = detail::polynomial_data(x, y, t, yv, fit.x_offset, fit.x_scale); !s) {
      return s.error();
    }
    const auto needed = static_cast<std::size_t>(order) + 2;
    if (x.size() < needed) {
      return make_error(Errc::too_few_samples, "polynomial fit: order " + std::to_string(order) +
                                                   " needs >= " + std::to_string(needed) +
                                                   " samples (one more than its coefficients, "
                                                   "to estimate the noise); got " +
                                                   std::to_string(x.size()));
    }
    if (!detail::polynomial_order(t, yv, order, fit)) {
      return make_error(Errc::degenerate,
                        "polynomial fit: order " + std::to_string(order) +
                            " needs >= " + std::to_string(order + 1) +
                            " distinct x values (the Vandermonde matrix is rank-deficient)");
    }
    if (!fit.coefficients.allFinite() || !std::isfinite(fit.rms) || !std::isfinite(fit.sigma) ||
        !fit.covariance.allFinite()) {
      return make_error(Errc::out_of_range,
                        "polynomial fit: order " + std::to_string(order) +
                            ": the residual sums or coefficients overflow the double range (values "
                            "near 1e154 or beyond); rescale x or y");
    }
    fit.count = x.size();
    fit.reason = OrderReason::fixed;
    fit.explanation =
        "order " + std::to_string(order) + " given; R² = " + detail::r_squared_text(fit.r_squared);
    return fit;
  }
}
FORCESENSE_SETUP_INSTANCE(
    Expected<PolynomialFit> fit_polynomial<std::span<const double>, std::span<const double>>(
        const std::span<const double>&, const std::span<const double>&, int))

/// \brief Polynomial y(x) with order escalation by R² and a penalty (thesis future work
/// 7.2.2.3.1): orders `min_order`, `min_order + 1`, ... are fitted in turn.
///
/// An order becomes the best when it improves the criterion on the best so far (BIC, AICc, or
/// adjusted R²); if its R² also reaches `r_squared_threshold` it is returned
/// (`threshold_reached`). An order that does not improve the criterion is not accepted even if its
/// R² passes the threshold (it would be fitting noise); after `patience` such orders in a row the
/// best is returned (`penalty_stopped`). Running past `max_order` gives `max_order_reached`,
/// running out of samples or distinct x values gives `data_limited`; both return the best.
/// With the default `r_squared_threshold` of 1 the criterion alone decides (R² reaches 1 only on
/// exact data). `explanation` states the figures (an R² near 1 as "1 - 1.4e-04").
/// \param[in] x abscissae [any unit]
/// \param[in] y ordinates [any unit], as many as `x`
/// \param[in] options orders, threshold, criterion and patience
/// \return the chosen fit, or an error: `invalid_argument` (sizes or options), `not_finite`,
///   `too_few_samples` / `degenerate` when not even `min_order` can be fitted.
template <ContiguousRangeOf<double> X, ContiguousRangeOf<double> Y>
Expected<PolynomialFit> fit_polynomial_escalating(const X& x,
                                                  const Y& y,
                                                  const PolynomialOptions& options = {}) {
  if constexpr (!std::same_as<X, std::span<const double>> ||
                !std::same_as<Y, std::span<const double>>) {
    return fit_polynomial_escalating(std::span<const double>(x), std::span<const double>(y),
                                     options);
  } else {
    if (options.min_order < 0 || options.max_order < options.min_order || options.patience < 1 ||
        !(options.r_squared_threshold > 0.0 && options.r_squared_threshold <= 1.0)) {
      return make_error(Errc::invalid_argument,
                        "polynomial escalation: options need 0 <= min_order <= max_order, "
                        "patience >= 1 and 0 < r_squared_threshold <= 1");
    }
    auto first = fit_polynomial(x, y, options.min_order);
    if (!first) {
      return first.error();
    }
    const char* crit = options.criterion == OrderCriterion::bic    ? "BIC"
                       : options.criterion == OrderCriterion::aicc ? "AICc"
                                                                   : "adjusted R²";
    PolynomialFit best = std::move(*first);
    const std::string thr = detail::format_number<3>(options.r_squared_threshold);
    auto finish = [&](OrderReason reason, const std::string& why) {
      best.reason = reason;
      best.explanation = "order " + std::to_string(best.order) +
                         ", R² = " + detail::r_squared_text(best.r_squared) + " (threshold " + thr +
                         "): " + why;
      return best;
    };
    if (best.r_squared >= options.r_squared_threshold) {
      return finish(OrderReason::threshold_reached, "R² reached the threshold");
    }
    int misses = 0;
    for (int k = options.min_order + 1; k <= options.max_order; ++k) {
      auto next = fit_polynomial(x, y, k);
      if (!next) {
        return finish(
            OrderReason::data_limited,
            "order " + std::to_string(k) + " cannot be fitted (" + next.error().message + ")");
      }
      if (detail::order_score(*next, options.criterion) <
          detail::order_score(best, options.criterion)) {
        best = std::move(*next);
        misses = 0;
        if (best.r_squared >= options.r_squared_threshold) {
          return finish(OrderReason::threshold_reached,
                        "R² reached the threshold and " + std::string(crit) + " improved");
        }
      } else if (++misses >= options.patience) {
        return finish(OrderReason::penalty_stopped,
                      std::string(crit) + " did not improve over " + std::to_string(misses) +
                          " further order(s) (up to " + std::to_string(k) +
                          "): more terms would fit noise");
      }
    }
    return finish(OrderReason::max_order_reached, "max_order " + std::to_string(options.max_order) +
                                                      " reached; best order by " + crit);
  }
}
FORCESENSE_SETUP_INSTANCE(
    Expected<PolynomialFit> fit_polynomial_escalating<std::span<const double>,
                                                      std::span<const double>>(
        const std::span<const double>&, const std::span<const double>&, const PolynomialOptions&))

}  // namespace forcesense
