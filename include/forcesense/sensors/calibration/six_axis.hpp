/// \file
/// \brief Counts-to-wrench calibration of a six-axis sensor: the full 6x6 matrix fit
/// (`fit_six_axis`) and the thesis' per-axis line fit (`fit_six_axis_per_axis`), with their
/// uncertainty and trust verdict; `weight_wrench`, the load a hanging mass exerts.
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change; only the `apply`-style members of the calibration structs are per-cycle.
///
/// The SVD-based fits are templates with one defaulted parameter only so that Eigen's SVD is
/// compiled where they are called; see "Why the fits are templates" in world/fit/common.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/detail/core/least_squares.hpp>

namespace forcesense {

/// \brief Counts-to-wrench calibration of a six-axis sensor: `[f; n] = C * counts + offset`.
///
/// Invariant: finite entries. The identity with zero offset reads counts as SI units.
struct SixAxisCalibration {
  /// Row i maps the six count channels to component i of [fx fy fz nx ny nz] [N or N·m / count].
  Matrix6 counts_to_wrench = Matrix6::Identity();
  /// Reading at zero counts, [fx fy fz nx ny nz] [N, N·m].
  Vector6 offset = Vector6::Zero();

  /// \brief The measurement for raw counts, `_fn` order, sensor frame.
  /// \param[in] counts the six raw channels (as the device reports them, in count units)
  /// \return [f; n] [N, N·m]; not finite when `counts` is not (check the sample afterwards)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector6 measurement(const Vector6& counts) const noexcept {
    return counts_to_wrench * counts + offset;
  }

  /// \brief The same as a named wrench.
  /// \param[in] counts the six raw channels
  /// \return the wrench in the sensor frame [N, N·m]
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Wrench wrench(const Vector6& counts) const noexcept {
    return Wrench::from_vector_fn(measurement(counts));
  }
};

/// \brief One calibration reading: raw counts under a known load.
struct SixAxisLoadSample {
  Vector6 counts = Vector6::Zero();  ///< raw channels (average several samples per load)
  Wrench load{};  ///< applied wrench, sensor frame, moment about the sensor origin [N, N·m]
};

/// \brief Options of the six-axis fits: refusal limits and the trust criterion.
///
/// Trust criterion of both fits (the `trusted` flag of `SixAxisFit`): the fit is trusted when
/// (1) it has at least `min_residual_dof` residual degrees of freedom per channel (readings
/// minus 7), so that the noise estimated from the residuals is itself usable; (2) no reading is
/// an outlier (see `outlier_sigmas`), or the outliers were left out (`reject_outliers`);
/// (3) the residuals look like noise: per channel, the RMS residual is within 3 times the
/// robust (median-based) noise estimate, and per axis the fit reproduces its own readings
/// within `accuracy` of full scale (RMS); (4) the predicted worst error on full-scale wrenches,
/// 3 sigma from the covariance of the fitted matrix and offsets, is within `accuracy` of full
/// scale on every axis (and, for the per-axis fit, that plus the error of ignoring cross-talk).
struct SixAxisFitOptions {
  /// Largest accepted condition number of the centred, column-scaled load matrix (and of the
  /// fitted counts-per-wrench matrix): beyond it the fit is refused as numerically singular.
  /// Trust is decided by the predicted error, which implies a much lower limit at a given noise
  /// (reported as `SixAxisFit::max_trusted_condition`).
  double max_condition = 1e6;
  /// Required accuracy as a fraction of full scale (default 1 %, the accuracy class of
  /// common wrist F/T sensors): the fit is trusted only when its predicted worst error on
  /// full-scale wrenches is within it.
  double accuracy = 0.01;
  /// Full scale per axis [N, N·m]; the accuracy and the predicted error refer to wrenches with
  /// every component within ± full scale. An entry <= 0 means "the largest |load| of that axis
  /// in the readings" (then the fit is judged over the calibrated range only; pass the sensor's
  /// rated range to judge it over its whole range).
  Vector6 full_scale = Vector6::Zero();
  /// Fewest residual degrees of freedom per channel (readings - 7) for a trusted fit: the noise
  /// estimate from 30 degrees of freedom is within about ±13 % (1 sigma).
  int min_residual_dof = 30;
  /// Size of one count step (integer counts: 1); the noise estimate is never below
  /// `count_resolution / sqrt(12)`.
  double count_resolution = 1.0;
  /// A count channel whose fitted response ranges over less than this many times its noise
  /// across the readings is refused as dead or stuck (a dead channel's pure noise gives about
  /// 1 to 2; a working channel thousands).
  double min_excitation_ratio = 5.0;
  /// This many readings or more at exactly a channel's largest (or smallest) value under
  /// different loads are refused as clipping (saturation).
  int clip_run = 3;
  /// A reading whose residual is more than this many robust noise sigmas out in any channel is
  /// an outlier.
  double outlier_sigmas = 6.0;
  /// Refit without the outliers (they are still listed). Off by default: a listed outlier
  /// leaves the fit untrusted until it is checked.
  bool reject_outliers = false;
  /// More outliers than this fraction of the readings is taken for a systematic error (wrong or
  /// swapped load labels, a wrong model), not for outliers: none is rejected, the fit is
  /// untrusted.
  double max_outlier_fraction = 0.1;
};

/// \brief Result of a six-axis fit, with its uncertainty and the verdict of the trust
/// criterion of `SixAxisFitOptions`.
struct SixAxisFit {
  SixAxisCalibration calibration;  ///< the fitted calibration
  /// 1 sigma of each entry of `calibration.counts_to_wrench` [N or N·m / count].
  Matrix6 counts_to_wrench_std = Matrix6::Zero();
  Vector6 offset_std = Vector6::Zero();    ///< 1 sigma of `calibration.offset` [N, N·m]
  Vector6 residual_rms = Vector6::Zero();  ///< per axis, RMS of load - fit [N, N·m]
  Vector6 residual_max = Vector6::Zero();  ///< per axis, largest |load - fit| [N, N·m]
  Vector6 noise_counts = Vector6::Zero();  ///< per channel, noise from the residuals [counts]
  Vector6 full_scale = Vector6::Zero();    ///< the full scale judged against [N, N·m]
  /// Per axis, predicted worst error (3 sigma) on wrenches within ± full scale, as a fraction
  /// of full scale, from the covariance of the matrix and offsets.
  Vector6 predicted_error = Vector6::Zero();
  double predicted_worst_error = 0.0;  ///< largest entry of `predicted_error`
  /// Per-axis fit only: worst error on wrenches within ± full scale caused by ignoring the
  /// cross-talk that the 6x6 fit of the same readings sees, as a fraction of full scale.
  Vector6 crosstalk_error = Vector6::Zero();
  bool crosstalk_modelled = true;  ///< false for the per-axis fit, which ignores cross-talk
  double condition_number = 0.0;   ///< of the centred, column-scaled load matrix (1 = ideal)
  /// About the condition number at which, at this noise, the predicted error would reach the
  /// accuracy (the predicted error grows about in proportion to the condition number).
  double max_trusted_condition = 0.0;
  int samples = 0;            ///< readings used
  int residual_dof = 0;       ///< residual degrees of freedom per channel (readings used - 7)
  std::vector<int> outliers;  ///< indices of readings found to be outliers (0-based)
  std::vector<int> rejected;  ///< indices left out of the fit (`reject_outliers`)
  bool trusted = false;       ///< see `SixAxisFitOptions`
  std::string message;        ///< why not trusted (empty when trusted)
};

/// \brief The wrench a mass hanging at a point exerts on the sensor: its weight at its CoG,
/// moved to the sensor origin.
/// \param[in] mass       [kg]
/// \param[in] g_sensor   gravitational acceleration in sensor axes [m/s²] (e.g. the sensor's
///                       orientation in a calibration fixture times (0, 0, -9.80665))
/// \param[in] cog_sensor the mass's centre of gravity in the sensor frame [m]
/// \return the load in the sensor frame, moment about the sensor origin [N, N·m]
/// \note Real-time: noexcept, no allocation.
inline Wrench weight_wrench(double mass,
                            const Vector3& g_sensor,
                            const Vector3& cog_sensor) noexcept {
  const Vector3 f = mass * g_sensor;
  return {f, cog_sensor.cross(f)};
}

namespace detail {

inline const char* six_axis_name(Eigen::Index i) noexcept {
  constexpr std::array<const char*, 6> names{"fx", "fy", "fz", "nx", "ny", "nz"};
  return names[static_cast<std::size_t>(i)];
}

inline std::string direction_text(const Eigen::VectorXd& v) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    s += (i ? ", " : "") + format_number<4>(v(i));
  }
  return s + ")";
}

inline Status check_six_axis_samples(const std::vector<SixAxisLoadSample>& samples,
                                     std::size_t needed,
                                     const char* what) {
  if (samples.size() < needed) {
    return make_error(Errc::too_few_samples, std::string(what) +
                                                 " needs >= " + std::to_string(needed) +
                                                 " loads; got " + std::to_string(samples.size()));
  }
  // Products of two values enter the fit's sums of squares: beyond 1e100 they would overflow
  // (or lose every digit to it) long before any real sensor's range.
  constexpr double max_magnitude = 1e100;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!samples[k].counts.allFinite() || !samples[k].load.all_finite()) {
      return make_error(Errc::not_finite,
                        std::string(what) + ": reading " + std::to_string(k) + " holds NaN or Inf");
    }
    if (samples[k].counts.cwiseAbs().maxCoeff() > max_magnitude ||
        samples[k].load.to_vector_fn().cwiseAbs().maxCoeff() > max_magnitude) {
      return make_error(Errc::out_of_range,
                        std::string(what) + ": reading " + std::to_string(k) +
                            " holds a value beyond 1e100, which would overflow the fit's sums "
                            "of squares; give counts and loads in their natural units (N, N m)");
    }
  }
  return {};
}

inline std::string six_axis_percent(double fraction) {
  return format_number<4>(100.0 * fraction) + " %";
}

/// Full scale per axis: the option's, or the largest |load| of the readings.
inline Vector6 six_axis_full_scale(const std::vector<SixAxisLoadSample>& samples,
                                   const Vector6& option) {
  Vector6 fs = option;
  for (Eigen::Index j = 0; j < 6; ++j) {
    if (!(fs(j) > 0.0)) {
      fs(j) = 0.0;
      for (const auto& s : samples) {
        fs(j) = std::max(fs(j), std::abs(s.load.to_vector_fn()(j)));
      }
    }
  }
  return fs;
}

/// The forward model `counts = S load + b` fitted per channel on the readings marked in `use`
/// (counts are the noisy side, loads are known: this direction has no attenuation bias).
struct SixAxisForward {
  Matrix6 S = Matrix6::Zero();             ///< counts per unit load
  Vector6 b = Vector6::Zero();             ///< counts at zero load
  Vector6 w_mean = Vector6::Zero();        ///< mean load of the readings used
  Matrix6 P = Matrix6::Zero();             ///< (Wc^T Wc)^-1 of the centred loads
  Vector6 sigma = Vector6::Zero();         ///< noise per channel from the residuals [counts]
  Vector6 sigma_robust = Vector6::Zero();  ///< the same from the median |residual| [counts]
  Vector6 excitation = Vector6::Zero();    ///< range of the fitted counts per channel
  Eigen::MatrixXd residual;                ///< counts - S load - b for every reading (n x 6)
  double condition = 0.0;                  ///< of the centred, column-scaled load matrix
  Eigen::VectorXd weakest;                 ///< least-excited load direction (scaled)
  int used = 0;                            ///< readings used
  int dof = 0;                             ///< used - 7
};

template <class = void>
SixAxisForward six_axis_forward(const std::vector<SixAxisLoadSample>& samples,
                                const std::vector<char>& use,
                                double count_resolution) {
  SixAxisForward m;
  Vector6 c_mean = Vector6::Zero();
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (use[k]) {
      ++m.used;
      c_mean += samples[k].counts;
      m.w_mean += samples[k].load.to_vector_fn();
    }
  }
  c_mean /= static_cast<double>(m.used);
  m.w_mean /= static_cast<double>(m.used);
  Eigen::MatrixXd W(m.used, 6);
  Eigen::MatrixXd Y(m.used, 6);
  Eigen::Index row = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (use[k]) {
      W.row(row) = (samples[k].load.to_vector_fn() - m.w_mean).transpose();
      Y.row(row) = (samples[k].counts - c_mean).transpose();
      ++row;
    }
  }
  m.dof = m.used - 7;
  const double floor = count_resolution * count_resolution / 12.0;
  for (Eigen::Index i = 0; i < 6; ++i) {
    const LeastSquares ls = least_squares(W, Y.col(i));
    if (i == 0) {
      m.condition = ls.condition;
      m.weakest = ls.weakest;
      m.P = ls.cov_factor;
    }
    m.S.row(i) = ls.x.transpose();
    m.sigma(i) = std::sqrt(std::max(m.dof > 0 ? ls.rss / m.dof : 0.0, floor));
    const Eigen::VectorXd fitted = W * ls.x;
    m.excitation(i) = fitted.maxCoeff() - fitted.minCoeff();
  }
  m.b = c_mean - m.S * m.w_mean;
  const auto n = static_cast<Eigen::Index>(samples.size());
  m.residual.resize(n, 6);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto& s = samples[static_cast<std::size_t>(k)];
    m.residual.row(k) = (s.counts - m.S * s.load.to_vector_fn() - m.b).transpose();
  }
  // Median |residual| of the readings used, scaled to a Gaussian sigma and for the parameters.
  const double dof_scale = m.dof > 0 ? std::sqrt(static_cast<double>(m.used) / m.dof) : 1.0;
  std::vector<double> a;
  for (Eigen::Index i = 0; i < 6; ++i) {
    a.clear();
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (use[k]) {
        a.push_back(std::abs(m.residual(static_cast<Eigen::Index>(k), i)));
      }
    }
    const auto mid = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
    std::nth_element(a.begin(), mid, a.end());
    m.sigma_robust(i) = std::max(1.4826 * *mid * dof_scale, std::sqrt(floor));
  }
  return m;
}

/// Refuses a stuck channel (half the readings or more at exactly one value under different
/// loads) and a channel that clips: `clip_run` or more readings at exactly its largest (or
/// smallest) value whose loads, by the fit of the other readings, should read differently by
/// more than 10 noise sigmas.
template <class = void>
Status check_six_axis_clipping(const std::vector<SixAxisLoadSample>& samples,
                               const SixAxisFitOptions& options,
                               const char* what) {
  const std::size_t n = samples.size();
  for (Eigen::Index i = 0; i < 6; ++i) {
    double lo = samples.front().counts(i);
    double hi = lo;
    for (const auto& s : samples) {
      lo = std::min(lo, s.counts(i));
      hi = std::max(hi, s.counts(i));
    }
    for (const double v : {hi, lo}) {
      std::vector<char> rest(n, 1);
      std::size_t run = 0;
      bool loads_differ = false;
      const SixAxisLoadSample* first = nullptr;
      for (std::size_t k = 0; k < n; ++k) {
        if (samples[k].counts(i) == v) {
          rest[k] = 0;
          ++run;
          if (first == nullptr) {
            first = &samples[k];
          } else if (samples[k].load.to_vector_fn() != first->load.to_vector_fn()) {
            loads_differ = true;
          }
        }
      }
      if (!loads_differ || run < static_cast<std::size_t>(std::max(options.clip_run, 2))) {
        continue;
      }
      if (2 * run >= n || n - run < 8) {
        return make_error(Errc::degenerate,
                          std::string(what) + ": count channel " + std::to_string(i) +
                              " is stuck: it reads " + format_number<4>(v) + " counts in " +
                              std::to_string(run) + " of " + std::to_string(n) +
                              " readings under different loads; is it connected?");
      }
      const SixAxisForward m = six_axis_forward(samples, rest, options.count_resolution);
      double plo = std::numeric_limits<double>::infinity();
      double phi = -plo;
      for (std::size_t k = 0; k < n; ++k) {
        if (!rest[k]) {
          const double c = m.S.row(i).dot(samples[k].load.to_vector_fn()) + m.b(i);
          plo = std::min(plo, c);
          phi = std::max(phi, c);
        }
      }
      if (phi - plo > 10.0 * m.sigma(i)) {
        return make_error(Errc::out_of_range,
                          std::string(what) + ": count channel " + std::to_string(i) + " reads " +
                              format_number<4>(v) + " counts in " + std::to_string(run) +
                              " readings whose loads should read " + format_number<4>(plo) +
                              " to " + format_number<4>(phi) +
                              ": the channel clips (saturates) there; keep the loads within its "
                              "range or leave those readings out");
      }
    }
  }
  return {};
}

/// A reading and how many robust noise sigmas its residual is out.
struct SixAxisWorst {
  std::size_t index = 0;
  double sigmas = 0.0;
};

/// The reading used whose residual is the most robust sigmas out.
inline SixAxisWorst six_axis_worst(const SixAxisForward& m, const std::vector<char>& use) {
  SixAxisWorst worst;
  for (std::size_t k = 0; k < use.size(); ++k) {
    if (!use[k]) {
      continue;
    }
    for (Eigen::Index i = 0; i < 6; ++i) {
      const double z = std::abs(m.residual(static_cast<Eigen::Index>(k), i)) / m.sigma_robust(i);
      if (z > worst.sigmas) {
        worst = {k, z};
      }
    }
  }
  return worst;
}

/// Largest over the 64 corners of the box |w_j| <= fs_j of f(w) for a convex f.
template <class F>
double six_axis_box_max(const Vector6& fs, F&& f) {
  double best = 0.0;
  for (unsigned corner = 0; corner < 64U; ++corner) {
    Vector6 w;
    for (Eigen::Index j = 0; j < 6; ++j) {
      w(j) = (corner >> static_cast<unsigned>(j)) & 1U ? fs(j) : -fs(j);
    }
    best = std::max(best, f(w));
  }
  return best;
}

}  // namespace detail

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
template <class = void>
Expected<SixAxisFit> fit_six_axis(const std::vector<SixAxisLoadSample>& samples,
                                  const SixAxisFitOptions& options = {}) {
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
      return make_error(Errc::degenerate, std::string(what) + ": count channel " +
                                              std::to_string(j) +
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
template <class = void>
Expected<SixAxisFit> fit_six_axis_per_axis(const std::vector<SixAxisLoadSample>& samples,
                                           const SixAxisFitOptions& options = {}) {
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
                            ": condition number " + detail::format_number<4>(ls.condition) + " > " +
                            detail::format_number<4>(options.max_condition) +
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
    fit.predicted_error(j) = 3.0 * std::sqrt(std::max(var_at(fs), var_at(-fs))) / std::abs(a) / fs;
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

}  // namespace forcesense
