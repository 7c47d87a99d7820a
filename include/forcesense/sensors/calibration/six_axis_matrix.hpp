/// \file
/// \brief `fit_six_axis`: the least-squares fit of a full 6x6 counts-to-wrench matrix and an
/// offset from readings under known loads, with its uncertainty and trust verdict
/// (sensors/calibration/six_axis.hpp holds the types and the checks it uses).
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change.
///
/// The fit, like the world fits, takes the samples as any contiguous range; see "Inputs, and where
/// the fits are compiled" in world/fit/common.hpp.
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

namespace forcesense {

/// \brief Least-squares fit of a full 6x6 counts-to-wrench matrix and an offset from readings
/// under known loads in known directions, with its uncertainty and a trust verdict.
///
/// Model: `counts_k = S load_k + b + noise` for every reading k, fitted per count channel
/// (7 unknowns each, the same regressors), then `C = S^-1` and `o = -C b`. Fitting counts on
/// the known loads, not loads on the noisy counts, avoids the attenuation bias of the latter
/// (gains too low by about the ratio of count noise variance to count spread variance).
/// The noise of each channel is estimated from its residuals (`readings - 7` degrees of
/// freedom, never below the quantisation floor); the covariance of `S` gives, by the delta
/// method, that of `C` and `o` and the predicted worst error on full-scale wrenches. The trust
/// criterion is stated at `SixAxisFitOptions`; an untrusted fit is returned with `trusted ==
/// false` and a `message` naming the axis, channel or readings at fault.
/// Outliers: the reading furthest out (in robust noise sigmas) is set aside and the model
/// refitted, until none is more than `outlier_sigmas` out; the readings so found are listed in
/// `outliers`, and left out of the returned fit only with `reject_outliers`.
/// Refusals: fewer than 7 readings (`too_few_samples`); NaN/Inf (`not_finite`); a count channel
/// that never changes, or whose fitted response is below `min_excitation_ratio` times its
/// noise (dead, stuck or disconnected; `degenerate`, naming it); a load component that never
/// varies (`degenerate`, naming it); a channel that clips (`out_of_range`, naming it); loads
/// whose centred, column-scaled matrix, or a fitted counts-per-wrench matrix, has a condition
/// number above `max_condition` (`ill_conditioned`, stating the condition number and the
/// least-excited direction). A good load set has loads of different size along and about each
/// axis, e.g. a mass hung at three CoG points not on one line with the sensor in many
/// orientations (with two points, or three nearly on a line, one torque direction stays
/// unexcited).
/// \param[in] samples readings, each averaged over many raw samples
/// \param[in] options refusal limits and trust criterion
/// \return the calibration with uncertainty, residuals, diagnostics and the trust verdict
template <ContiguousRangeOf<SixAxisLoadSample> Samples>
Expected<SixAxisFit> fit_six_axis(const Samples& samples, const SixAxisFitOptions& options = {}) {
  if constexpr (!std::same_as<Samples, std::span<const SixAxisLoadSample>>) {
    return fit_six_axis(std::span<const SixAxisLoadSample>(samples), options);
  } else {
    const char* what = "six-axis 6x6 fit";
    if (Status s = detail::check_six_axis_samples(samples, 7, what); !s) {
      return s.error();
    }
    const std::size_t n = samples.size();
    for (Eigen::Index j = 0; j < 6; ++j) {
      double clo = samples.front().counts(j);
      double chi = clo;
      double wlo = samples.front().load.to_vector_fn()(j);
      double whi = wlo;
      double wabs = 0.0;
      for (const auto& s : samples) {
        clo = std::min(clo, s.counts(j));
        chi = std::max(chi, s.counts(j));
        const double w = s.load.to_vector_fn()(j);
        wlo = std::min(wlo, w);
        whi = std::max(whi, w);
        wabs = std::max(wabs, std::abs(w));
      }
      if (clo == chi) {
        return make_error(Errc::degenerate,
                          std::string(what) + ": count channel " + std::to_string(j) +
                              " never changes across the loads; is it connected?");
      }
      if (!(whi - wlo > 1e-12 * (1.0 + wabs))) {
        return make_error(Errc::degenerate,
                          std::string(what) + ": the loads never vary in " +
                              detail::six_axis_name(j) +
                              "; add loads along/about that axis (other sensor orientations or "
                              "lever arms)");
      }
    }
    if (Status s = detail::check_six_axis_clipping(samples, options, what); !s) {
      return s.error();
    }
    std::vector<char> use(n, 1);
    detail::SixAxisForward m = detail::six_axis_forward(samples, use, options.count_resolution);
    if (!(m.condition <= options.max_condition)) {
      return make_error(Errc::ill_conditioned,
                        std::string(what) +
                            ": the loads do not excite every axis independently: condition number "
                            "of the centred, column-scaled load matrix " +
                            detail::format_number<4>(m.condition) + " > " +
                            detail::format_number<4>(options.max_condition) +
                            "; least-excited load direction [fx fy fz nx ny nz] " +
                            detail::direction_text(m.weakest));
    }
    for (Eigen::Index i = 0; i < 6; ++i) {
      if (!(m.excitation(i) >= options.min_excitation_ratio * m.sigma(i))) {
        return make_error(
            Errc::degenerate,
            std::string(what) + ": count channel " + std::to_string(i) +
                " does not follow the loads: its fitted response ranges over " +
                detail::format_number<4>(m.excitation(i)) + " counts against a noise of " +
                detail::format_number<4>(m.sigma(i)) +
                " counts (needs >= " + detail::format_number<4>(options.min_excitation_ratio) +
                " times); is it dead, stuck or disconnected, or are the load labels wrong?");
      }
    }

    // Outliers: set aside the reading furthest out and refit, until none is out.
    std::vector<int> outliers;
    bool systematic = false;
    {
      std::vector<char> keep = use;
      detail::SixAxisForward mk = m;
      const auto max_out =
          static_cast<std::size_t>(options.max_outlier_fraction * static_cast<double>(n));
      while (true) {
        const detail::SixAxisWorst w = detail::six_axis_worst(mk, keep);
        const std::size_t k = w.index;
        if (!(w.sigmas > options.outlier_sigmas)) {
          break;
        }
        if (outliers.size() >= max_out || mk.used <= 8) {
          systematic = true;
          break;
        }
        outliers.push_back(static_cast<int>(k));
        keep[k] = 0;
        mk = detail::six_axis_forward(samples, keep, options.count_resolution);
      }
      std::sort(outliers.begin(), outliers.end());
      if (options.reject_outliers && !systematic && !outliers.empty()) {
        use = keep;
        m = mk;
      }
    }

    SixAxisFit fit;
    fit.crosstalk_modelled = true;
    fit.samples = m.used;
    fit.residual_dof = m.dof;
    fit.condition_number = m.condition;
    fit.noise_counts = m.sigma;
    fit.full_scale = detail::six_axis_full_scale(samples, options.full_scale);
    fit.outliers = outliers;
    if (options.reject_outliers && !systematic) {
      fit.rejected = outliers;
    }
    const Eigen::JacobiSVD<Matrix6> svd(m.S, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double s_cond = svd.singularValues()(5) > 0.0
                              ? svd.singularValues()(0) / svd.singularValues()(5)
                              : std::numeric_limits<double>::infinity();
    if (!(s_cond <= options.max_condition)) {
      return make_error(Errc::ill_conditioned,
                        std::string(what) +
                            ": the fitted counts-per-wrench matrix is singular (condition number " +
                            detail::format_number<4>(s_cond) + " > " +
                            detail::format_number<4>(options.max_condition) +
                            "): the channels do not respond independently to the six axes");
    }
    const Matrix6 C = svd.solve(Matrix6::Identity());
    fit.calibration.counts_to_wrench = C;
    fit.calibration.offset = -C * m.b;

    // Uncertainty (delta method): the prediction of channel i at load w has variance
    // sigma_i^2 h(w), h(w) = 1/n + (w - w_mean)^T P (w - w_mean), independently per channel, so
    // the error of the calibrated wrench at w, -C (dS w + db), has covariance h(w) C Sigma C^T.
    const Vector6 sigma2 = m.sigma.cwiseProduct(m.sigma);
    const auto h = [&m](const Vector6& w) {
      const Vector6 d = w - m.w_mean;
      return 1.0 / m.used + d.dot(m.P * d);
    };
    const Matrix6 noise_w = C * sigma2.asDiagonal() * C.transpose();
    for (Eigen::Index a = 0; a < 6; ++a) {
      const double row_var = (C.row(a).transpose().cwiseProduct(C.row(a).transpose())).dot(sigma2);
      for (Eigen::Index bb = 0; bb < 6; ++bb) {
        fit.counts_to_wrench_std(a, bb) = std::sqrt(row_var * C.col(bb).dot(m.P * C.col(bb)));
      }
      fit.offset_std(a) = std::sqrt(row_var * h(fit.calibration.offset));
    }
    const double h_max = detail::six_axis_box_max(fit.full_scale, h);
    for (Eigen::Index j = 0; j < 6; ++j) {
      fit.predicted_error(j) = 3.0 * std::sqrt(h_max * noise_w(j, j)) / fit.full_scale(j);
    }
    fit.predicted_worst_error = fit.predicted_error.maxCoeff();
    fit.max_trusted_condition = fit.predicted_worst_error > 0.0
                                    ? m.condition * options.accuracy / fit.predicted_worst_error
                                    : std::numeric_limits<double>::infinity();

    for (std::size_t k = 0; k < n; ++k) {
      if (!use[k]) {
        continue;
      }
      const Vector6 r =
          (samples[k].load.to_vector_fn() - fit.calibration.measurement(samples[k].counts))
              .cwiseAbs();
      fit.residual_rms += r.cwiseProduct(r);
      fit.residual_max = fit.residual_max.cwiseMax(r);
    }
    fit.residual_rms = (fit.residual_rms / static_cast<double>(m.used)).cwiseSqrt();

    // The trust criterion, every failing part named.
    std::string why;
    const auto add = [&why](const std::string& s) { why += (why.empty() ? "" : "; ") + s; };
    if (m.dof < options.min_residual_dof) {
      add("only " + std::to_string(m.dof) + " residual degrees of freedom per channel (" +
          std::to_string(m.used) +
          " readings - 7 unknowns), needs >= " + std::to_string(options.min_residual_dof) +
          " to estimate the noise and so the accuracy: add readings");
    }
    if (systematic) {
      add("more than " + detail::six_axis_percent(options.max_outlier_fraction) +
          " of the readings are over " + detail::format_number<4>(options.outlier_sigmas) +
          " noise sigmas out: a systematic error (wrong or swapped load labels, a wrong model), "
          "not outliers");
    } else if (!outliers.empty()) {
      std::string list;
      for (const int k : outliers) {
        list += (list.empty() ? "" : ", ") + std::to_string(k);
      }
      if (!options.reject_outliers) {
        add("outlier reading(s) " + list + " (over " +
            detail::format_number<4>(options.outlier_sigmas) +
            " noise sigmas out): check them, or set reject_outliers to refit without them");
      }
    }
    for (Eigen::Index i = 0; i < 6; ++i) {
      if (!(m.sigma(i) <= 3.0 * m.sigma_robust(i))) {
        add("residuals of count channel " + std::to_string(i) + " are far above its noise (RMS " +
            detail::format_number<4>(m.sigma(i)) + " counts, robust estimate " +
            detail::format_number<4>(m.sigma_robust(i)) + ")");
      }
    }
    for (Eigen::Index j = 0; j < 6; ++j) {
      if (!(fit.residual_rms(j) <= options.accuracy * fit.full_scale(j))) {
        add(std::string("the fit does not reproduce its own readings in ") +
            detail::six_axis_name(j) + ": RMS residual " +
            detail::six_axis_percent(fit.residual_rms(j) / fit.full_scale(j)) +
            " of full scale (wrong load labels, clipping, outliers or a non-linear sensor)");
      }
    }
    Eigen::Index worst = 0;
    fit.predicted_error.maxCoeff(&worst);
    if (!(fit.predicted_worst_error <= options.accuracy)) {
      const std::string head = "predicted error on full-scale wrenches " +
                               detail::six_axis_percent(fit.predicted_worst_error) +
                               " of full scale in " + detail::six_axis_name(worst) + " > " +
                               detail::six_axis_percent(options.accuracy);
      if (why.empty()) {
        add(head +
            ": the loads do not excite every axis well enough at this noise (condition number " +
            detail::format_number<4>(m.condition) + ", about " +
            detail::format_number<4>(fit.max_trusted_condition) +
            " allowed; least-excited load direction [fx fy fz nx ny nz] " +
            detail::direction_text(m.weakest) + ")");
      } else {
        add(head + " (from the residuals above)");
      }
    }
    fit.trusted = why.empty();
    fit.message = why;
    return fit;
  }
}
FORCESENSE_SETUP_INSTANCE(Expected<SixAxisFit> fit_six_axis<std::span<const SixAxisLoadSample>>(
    const std::span<const SixAxisLoadSample>&, const SixAxisFitOptions&))

}  // namespace forcesense
