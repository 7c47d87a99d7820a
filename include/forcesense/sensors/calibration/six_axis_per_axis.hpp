/// \file
/// \brief `fit_six_axis_per_axis`: the thesis' per-axis line calibration of a six-axis sensor,
/// trusted only when the 6x6 fit on the same readings (six_axis_matrix.hpp) shows the
/// cross-talk it ignores to be small enough.
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/config.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/sensors/calibration/six_axis.hpp>
#include <forcesense/sensors/calibration/six_axis_matrix.hpp>

namespace forcesense {

/// \brief The thesis' simple case: one line per axis, `counts_i = a_i load_i + b_i` (counts
/// fitted on the known load, as in `fit_six_axis`), giving `load_i = counts_i / a_i - b_i /
/// a_i` and a diagonal `counts_to_wrench`: cross-talk between channels is ignored.
///
/// Because it ignores cross-talk, it also runs `fit_six_axis` on the same readings to see how
/// much cross-talk there is: `crosstalk_error` is the worst error on full-scale wrenches that
/// ignoring it causes, and the fit is trusted only when the 6x6 fit is trusted and the line
/// fit's own predicted error plus `crosstalk_error` is within `accuracy` on every axis.
/// Refusals: fewer than 2 readings; NaN/Inf; a channel whose counts never vary or an axis whose
/// load never varies (`degenerate`, naming the axis: every axis must be excited); a line whose
/// column-scaled regressors [load_i, 1] have a condition number above `max_condition`; and
/// every refusal of `fit_six_axis` on the same readings: load sets that cannot reveal the
/// cross-talk (fewer than 7 readings, loads that vary together, e.g. all proportional to one
/// wrench) are refused, since on them a per-axis fit looks fine whatever the cross-talk. The
/// reported condition number is the largest over axes of that of [load_i, 1].
/// \param[in] samples readings under known loads
/// \param[in] options refusal limits and trust criterion
/// \return the diagonal calibration with uncertainty, residuals and the trust verdict
template <ContiguousRangeOf<SixAxisLoadSample> Samples>
Expected<SixAxisFit> fit_six_axis_per_axis(const Samples& samples,
                                           const SixAxisFitOptions& options = {}) {
  if constexpr (!std::same_as<Samples, std::span<const SixAxisLoadSample>>) {
    return fit_six_axis_per_axis(std::span<const SixAxisLoadSample>(samples), options);
  } else {
    const char* what = "six-axis per-axis line fit";
    if (Status s = detail::check_six_axis_samples(samples, 2, what); !s) {
      return s.error();
    }
    const auto n = static_cast<Eigen::Index>(samples.size());
    SixAxisFit fit;
    fit.crosstalk_modelled = false;
    fit.samples = static_cast<int>(n);
    fit.residual_dof = static_cast<int>(n) - 2;
    fit.full_scale = detail::six_axis_full_scale(samples, options.full_scale);
    fit.calibration.counts_to_wrench.setZero();
    const double floor = options.count_resolution * options.count_resolution / 12.0;
    for (Eigen::Index j = 0; j < 6; ++j) {
      Eigen::MatrixXd A(n, 2);
      Eigen::VectorXd y(n);
      for (Eigen::Index k = 0; k < n; ++k) {
        const auto& s = samples[static_cast<std::size_t>(k)];
        A(k, 0) = s.load.to_vector_fn()(j);
        A(k, 1) = 1.0;
        y(k) = s.counts(j);
      }
      if (y.maxCoeff() == y.minCoeff()) {
        return make_error(Errc::degenerate, std::string(what) + ": counts of " +
                                                detail::six_axis_name(j) +
                                                " never change; load that axis with at least two "
                                                "different loads");
      }
      if (!(A.col(0).maxCoeff() - A.col(0).minCoeff() >
            1e-12 * (1.0 + A.col(0).cwiseAbs().maxCoeff()))) {
        return make_error(Errc::degenerate, std::string(what) + ": the load in " +
                                                detail::six_axis_name(j) +
                                                " never varies; every axis needs at least two "
                                                "different loads");
      }
      const detail::LeastSquares ls = detail::least_squares(A, y);
      fit.condition_number = std::max(fit.condition_number, ls.condition);
      if (!(ls.condition <= options.max_condition)) {
        return make_error(Errc::ill_conditioned,
                          std::string(what) + ": axis " + detail::six_axis_name(j) +
                              ": condition number " + detail::format_number<4>(ls.condition) +
                              " > " + detail::format_number<4>(options.max_condition) +
                              " (load spread too small next to the load level)");
      }
      const double a = ls.x(0);
      const double sigma2 = std::max(fit.residual_dof > 0 ? ls.rss / fit.residual_dof : 0.0, floor);
      fit.noise_counts(j) = std::sqrt(sigma2);
      fit.calibration.counts_to_wrench(j, j) = 1.0 / a;
      fit.calibration.offset(j) = -ls.x(1) / a;
      // Var of the prediction a w + b at w: sigma^2 [w 1] (A^T A)^-1 [w 1]^T; the load read
      // back from counts errs by that over |a|.
      const auto var_at = [&ls, sigma2](double w) {
        const Eigen::Vector2d x(w, 1.0);
        return sigma2 * x.dot(ls.cov_factor * x);
      };
      fit.counts_to_wrench_std(j, j) = std::sqrt(sigma2 * ls.cov_factor(0, 0)) / (a * a);
      fit.offset_std(j) = std::sqrt(var_at(fit.calibration.offset(j))) / std::abs(a);
      const double fs = fit.full_scale(j);
      fit.predicted_error(j) =
          3.0 * std::sqrt(std::max(var_at(fs), var_at(-fs))) / std::abs(a) / fs;
    }
    for (const auto& s : samples) {
      const Vector6 r = (s.load.to_vector_fn() - fit.calibration.measurement(s.counts)).cwiseAbs();
      fit.residual_rms += r.cwiseProduct(r);
      fit.residual_max = fit.residual_max.cwiseMax(r);
    }
    fit.residual_rms = (fit.residual_rms / static_cast<double>(n)).cwiseSqrt();
    fit.predicted_worst_error = fit.predicted_error.maxCoeff();

    // How much cross-talk the per-axis fit ignores: the 6x6 fit of the same readings.
    const Expected<SixAxisFit> full = fit_six_axis(samples, options);
    if (!full) {
      return make_error(full.code(),
                        std::string(what) +
                            ": it ignores cross-talk, and these readings cannot reveal it (the 6x6 "
                            "fit of them is refused: " +
                            full.error().message + ")");
    }
    fit.outliers = full->outliers;
    fit.max_trusted_condition = full->max_trusted_condition;
    // Counts the 6x6 model predicts for w, read by the diagonal calibration.
    const Matrix6 S = Eigen::JacobiSVD<Matrix6>(full->calibration.counts_to_wrench,
                                                Eigen::ComputeFullU | Eigen::ComputeFullV)
                          .solve(Matrix6::Identity());
    const Vector6 b = -S * full->calibration.offset;
    const Matrix6 E = fit.calibration.counts_to_wrench * S - Matrix6::Identity();
    const Vector6 e0 = fit.calibration.counts_to_wrench * b + fit.calibration.offset;
    for (Eigen::Index j = 0; j < 6; ++j) {
      fit.crosstalk_error(j) =
          detail::six_axis_box_max(
              fit.full_scale, [&](const Vector6& w) { return std::abs(E.row(j).dot(w) + e0(j)); }) /
          fit.full_scale(j);
    }
    std::string why;
    if (!full->trusted) {
      why = "the 6x6 fit of the same readings, which judges the cross-talk, is not trusted: " +
            full->message;
    }
    const Vector6 total = fit.predicted_error + fit.crosstalk_error;
    Eigen::Index worst = 0;
    const double total_worst = total.maxCoeff(&worst);
    if (!(total_worst <= options.accuracy)) {
      why += std::string(why.empty() ? "" : "; ") + "predicted error on full-scale wrenches " +
             detail::six_axis_percent(total_worst) + " of full scale in " +
             detail::six_axis_name(worst) + " > " + detail::six_axis_percent(options.accuracy) +
             ", of which " + detail::six_axis_percent(fit.crosstalk_error(worst)) +
             " from the cross-talk the per-axis fit ignores: use fit_six_axis";
    }
    fit.trusted = why.empty();
    fit.message = why;
    return fit;
  }
}
FORCESENSE_SETUP_INSTANCE(
    Expected<SixAxisFit> fit_six_axis_per_axis<std::span<const SixAxisLoadSample>>(
        const std::span<const SixAxisLoadSample>&, const SixAxisFitOptions&))

}  // namespace forcesense
