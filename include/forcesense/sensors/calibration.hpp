/// \file
/// \brief Counts-to-units calibration: the six-axis 6x6 matrix fit and the thesis' per-axis line
/// fit; joint torque sensor gain and offset (thesis eq. 5-1) from a known load (eq. 5-4), from
/// a full-turn gravity sweep, from the extremum of a partial sweep, and from a joint
/// least-squares fit of every joint at once against the chain's gravity model.
///
/// Everything here except the `apply`-style members of the calibration structs is setup code:
/// it may allocate and returns `Expected<...>` whose error message says what to change.
///
/// Joint torque convention: `torque = gain * counts + offset` (thesis eq. 5-1), torque in the
/// holding convention of `gravity_torques` (see sensors/joint_torque_array.hpp) [N·m], gain
/// [N·m per count], offset [N·m]. Joints are numbered 1..dof in arguments and messages; vectors
/// hold joint i at index i-1.
///
/// Trust criteria (stated once, used by every joint method's `trusted` flag). Each method
/// estimates the standard error of what it returns from its own residuals (white-noise
/// least-squares covariance; a residual variance never below the quantisation floor
/// `count_resolution^2 / 12`). A result is trusted when its 3-sigma uncertainty is within the
/// tolerance: `gain_tolerance` (relative, default 1%, the precision of the gains of thesis
/// Table 6-1) and `offset_tolerance` (default 0.1 N·m ≈ 0.9 in·lbf, the resolution of the
/// offsets of Table 6-1). Methods whose premise is a particular sweep add the checks their
/// premise needs (a full turn; an interior extremum with the slope check; a gravity-torque range
/// well above the residual; for both sweep methods, counts that follow the gravity sinusoid
/// over the whole sweep, well above the noise estimated from the data), each documented at the
/// function. The known-load gain estimates its noise from repeated samples per reading and
/// trusts only with an upper confidence bound of that estimate.
///
/// The SVD-based fits are templates with one defaulted parameter only so that Eigen's SVD is
/// compiled where they are called; see "Why the fits are templates" in world/fitting.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/detail/sensors/format.hpp>

namespace forcesense {

// ==== six-axis sensors =========================================================================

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
    s += (i ? ", " : "") + cal_num(v(i));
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
  return cal_num(100.0 * fraction) + " %";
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
                              " is stuck: it reads " + cal_num(v) + " counts in " +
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
                              cal_num(v) + " counts in " + std::to_string(run) +
                              " readings whose loads should read " + cal_num(plo) + " to " +
                              cal_num(phi) +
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
                          detail::cal_num(m.condition) + " > " +
                          detail::cal_num(options.max_condition) +
                          "; least-excited load direction [fx fy fz nx ny nz] " +
                          detail::direction_text(m.weakest));
  }
  for (Eigen::Index i = 0; i < 6; ++i) {
    if (!(m.excitation(i) >= options.min_excitation_ratio * m.sigma(i))) {
      return make_error(
          Errc::degenerate,
          std::string(what) + ": count channel " + std::to_string(i) +
              " does not follow the loads: its fitted response ranges over " +
              detail::cal_num(m.excitation(i)) + " counts against a noise of " +
              detail::cal_num(m.sigma(i)) +
              " counts (needs >= " + detail::cal_num(options.min_excitation_ratio) +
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
                          detail::cal_num(s_cond) + " > " + detail::cal_num(options.max_condition) +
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
        " of the readings are over " + detail::cal_num(options.outlier_sigmas) +
        " noise sigmas out: a systematic error (wrong or swapped load labels, a wrong model), "
        "not outliers");
  } else if (!outliers.empty()) {
    std::string list;
    for (const int k : outliers) {
      list += (list.empty() ? "" : ", ") + std::to_string(k);
    }
    if (!options.reject_outliers) {
      add("outlier reading(s) " + list + " (over " + detail::cal_num(options.outlier_sigmas) +
          " noise sigmas out): check them, or set reject_outliers to refit without them");
    }
  }
  for (Eigen::Index i = 0; i < 6; ++i) {
    if (!(m.sigma(i) <= 3.0 * m.sigma_robust(i))) {
      add("residuals of count channel " + std::to_string(i) + " are far above its noise (RMS " +
          detail::cal_num(m.sigma(i)) + " counts, robust estimate " +
          detail::cal_num(m.sigma_robust(i)) + ")");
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
          detail::cal_num(m.condition) + ", about " + detail::cal_num(fit.max_trusted_condition) +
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
                            ": condition number " + detail::cal_num(ls.condition) + " > " +
                            detail::cal_num(options.max_condition) +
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

// ==== joint torque sensors =====================================================================

/// \brief Gains and offsets of a joint torque sensor array: `torque = gain * counts + offset`
/// per joint (thesis eq. 5-1).
/// \tparam Dof number of joints
template <int Dof>
struct JointTorqueCalibration {
  using JointVector = Eigen::Matrix<double, Dof, 1>;  ///< one value per joint

  JointVector gain = JointVector::Ones();    ///< [N·m per count]
  JointVector offset = JointVector::Zero();  ///< [N·m]

  /// \brief Joint torques for raw counts.
  /// \param[in] counts raw readings (count units)
  /// \return torques, holding convention [N·m]
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] JointVector torque(const JointVector& counts) const noexcept {
    return gain.cwiseProduct(counts) + offset;
  }
};

/// \brief A known mass hung from a point of the chain (thesis §5: a one-litre bottle).
struct KnownLoad {
  int body = 0;                     ///< body it hangs from (0 base .. dof+2 tool)
  Vector3 point = Vector3::Zero();  ///< hanging point, in that body's frame [m]
  double mass = 0.0;                ///< mass added between the two readings [kg], > 0
};

/// \brief Options of `gain_from_known_load`.
struct KnownLoadOptions {
  double gain_tolerance = 0.01;   ///< trusted when 3 sigma of the gain is within this fraction
  double min_lever = 1e-3;        ///< refuse a joint whose lever arm to the load is below [m]
  double count_resolution = 1.0;  ///< size of one count step (integer counts: 1)
  /// Noise of one sample stated by the caller (e.g. from a long record of the sensor at rest)
  /// [counts, 1 sigma]; 0: estimate it from the spread of the samples of each reading.
  double noise_sd = 0.0;
  /// Confidence of the upper bound on the noise estimated from the data (see
  /// `gain_from_known_load`); in (0, 1).
  double noise_confidence = 0.99;
};

/// \brief Gain of one joint from a known load.
struct KnownLoadGain {
  int joint = 0;                      ///< 1..dof
  double gain = 0.0;                  ///< [N·m per count]
  double model_torque = 0.0;          ///< torque change the load makes, from the model [N·m]
  double delta_counts = 0.0;          ///< mean(loaded) - mean(before) [counts]
  double delta_counts_std = 0.0;      ///< standard error of delta_counts [counts]
  double relative_uncertainty = 0.0;  ///< 1 sigma of the gain, relative (noise estimate)
  double noise_sd = 0.0;              ///< noise of one sample, estimated or stated [counts]
  double noise_dof = 0.0;             ///< degrees of freedom of noise_sd (0 when stated)
  /// 1 sigma of the gain, relative, with the noise at its upper confidence bound (infinite when
  /// the noise cannot be estimated: one sample per reading and no stated noise).
  double relative_uncertainty_bound = 0.0;
  bool trusted = false;  ///< 3 * relative_uncertainty_bound <= gain_tolerance
  std::string message;   ///< why not trusted (empty when trusted)
};

namespace detail {

template <int Dof>
Status check_joint_series(const std::vector<Eigen::Matrix<double, Dof, 1>>& v,
                          const char* what,
                          const char* name,
                          std::size_t needed) {
  if (v.size() < needed) {
    return make_error(Errc::too_few_samples,
                      std::string(what) + ": needs >= " + std::to_string(needed) + " " + name +
                          " samples; got " + std::to_string(v.size()));
  }
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!v[k].allFinite()) {
      return make_error(Errc::not_finite, std::string(what) + ": " + name + " sample " +
                                              std::to_string(k) + " holds NaN or Inf");
    }
  }
  return {};
}

/// Mean and variance (unbiased) of component i over a series.
template <int Dof>
void cal_mean_var(const std::vector<Eigen::Matrix<double, Dof, 1>>& v,
                  Eigen::Index i,
                  double& mean,
                  double& var) {
  mean = 0.0;
  for (const auto& x : v) {
    mean += x(i);
  }
  mean /= static_cast<double>(v.size());
  var = 0.0;
  for (const auto& x : v) {
    var += (x(i) - mean) * (x(i) - mean);
  }
  var = v.size() > 1 ? var / static_cast<double>(v.size() - 1) : 0.0;
}

/// Squared standard error of a mean of n samples of variance var: below half a count step of
/// spread, averaging does not beat quantisation, so the quantisation variance res^2/12 is
/// added undivided.
inline double cal_mean_variance(double var, std::size_t n, double res) {
  double v = var / static_cast<double>(n);
  if (var < 0.25 * res * res) {
    v += res * res / 12.0;
  }
  return v;
}

}  // namespace detail

/// \brief Gain of each listed joint from readings before and while a known mass hangs
/// (thesis eq. 5-4): `gain = delta_torque_model / delta_counts`.
///
/// The model torque change is the holding torque of the load's weight, `-J_p^T (m g_base)` at
/// the hanging point (the chain's `joint_torques_from_force`, negated; gravity
/// `state.chain().gravity_base()`); the offset cancels in the difference. Thesis procedure
/// (shared/data/thesis/rrc_collision_demo.md): 1 kg (a full one-litre bottle) 4.8 in from
/// joint 6; joints 1, 3, 5 in [-90, 90, 0, -90, 0, -90, 0] deg, joints 2, 4, 6 in
/// [0, 90, 0, -90, 0, 0, 0] deg. To cancel the container, take the "before" readings with the
/// empty bottle hanging and the "loaded" readings with it full; `load.mass` is then the
/// contents' mass.
/// Noise and trust. The noise of one sample is `options.noise_sd` when the caller states it,
/// else the pooled spread of the samples of both readings (nu = n_before + n_loaded - 2 degrees
/// of freedom). The standard error of `delta_counts` follows from it (averaging many samples
/// helps only when the noise dithers the quantisation; below half a count step of spread one
/// count step's variance / 12 is added undivided). Estimated from few samples, the spread is
/// itself uncertain (with 2 samples per reading it is below a tenth of the true noise one time
/// in 100), so trust uses an upper confidence bound of the noise variance:
/// `nu s^2 / chi2_nu(1 - noise_confidence)` (chi-square lower quantile; below half a count
/// step of spread, s^2 + res^2 / 12, for the quantisation the spread may not show). `trusted` when
/// 3 sigma of the gain, with that bound, is within `gain_tolerance`: a gain whose true 3 sigma
/// exceeds the tolerance is then trusted at most 1 - noise_confidence of the time. With one sample
/// per reading and no stated noise there is no estimate: the gain is returned, not trusted, and
/// `message` says to take more samples per reading or state the noise. Refusals: an invalid state;
/// NaN/Inf; no samples; mass not > 0; a joint index outside 1..dof; a joint about which the load's
/// lever arm is below `min_lever` (`degenerate`: use the other configuration); a joint whose counts
/// did not change significantly (|delta| < 3 sigma: `degenerate`: is the load hanging, is the
/// sensor alive?). \param[in] state         chain state in the calibration configuration \param[in]
/// load          where the mass hangs and how much was added \param[in] counts_before raw readings
/// before (or with the empty container), each dim dof \param[in] counts_loaded raw readings while
/// the mass hangs \param[in] joints        joints to calibrate in this configuration (1-based)
/// \param[in] options       tolerances
/// \return one result per listed joint, in the order given
template <class ChainT>
Expected<std::vector<KnownLoadGain>> gain_from_known_load(
    const ChainState<ChainT>& state,
    const KnownLoad& load,
    const std::vector<typename ChainT::JointVector>& counts_before,
    const std::vector<typename ChainT::JointVector>& counts_loaded,
    const std::vector<int>& joints,
    const KnownLoadOptions& options = {}) {
  constexpr const char* what = "known-load gain";
  if (!state.valid()) {
    return make_error(Errc::invalid_argument,
                      "known-load gain: the chain state is invalid; update it with the "
                      "calibration configuration first");
  }
  if (Status s = detail::check_joint_series(counts_before, what, "before", 1); !s) {
    return s.error();
  }
  if (Status s = detail::check_joint_series(counts_loaded, what, "loaded", 1); !s) {
    return s.error();
  }
  if (!(load.mass > 0.0) || !std::isfinite(load.mass) || !load.point.allFinite()) {
    return make_error(Errc::invalid_argument,
                      "known-load gain: the load mass must be finite and > 0 [kg] and its point "
                      "finite [m]");
  }
  if (load.body < 0 || load.body > ChainT::tool) {
    return make_error(
        Errc::invalid_argument,
        "known-load gain: load body " + std::to_string(load.body) + " is not on the chain");
  }
  if (joints.empty()) {
    return make_error(Errc::invalid_argument, "known-load gain: no joint listed");
  }
  if (!(options.noise_sd >= 0.0) || !std::isfinite(options.noise_sd) ||
      !(options.noise_confidence > 0.5 && options.noise_confidence < 1.0)) {
    return make_error(Errc::invalid_argument,
                      "known-load gain: options.noise_sd must be finite and >= 0 [counts] (0: "
                      "estimate it) and options.noise_confidence in (0.5, 1)");
  }
  const double res = options.count_resolution;
  const std::size_t nb = counts_before.size();
  const std::size_t nl = counts_loaded.size();
  const double nu = static_cast<double>(nb + nl) - 2.0;
  const bool stated = options.noise_sd > 0.0;
  const double chi2 = nu > 0.0 ? chi_square_quantile(1.0 - options.noise_confidence,
                                                     static_cast<int>(std::min(nu, 1e9)))
                               : 0.0;
  const Vector3 g = state.chain().gravity_base();
  typename ChainT::JointVector jtf;
  if (!joint_torques_from_force(state, load.body, load.point, Vector3(load.mass * g), jtf)) {
    return make_error(Errc::invalid_argument,
                      "known-load gain: the chain state is invalid or the load (mass, point) is "
                      "not finite");
  }
  std::vector<KnownLoadGain> out;
  for (const int j : joints) {
    if (j < 1 || j > ChainT::dof) {
      return make_error(Errc::invalid_argument, "known-load gain: joint " + std::to_string(j) +
                                                    " is not in 1.." + std::to_string(ChainT::dof));
    }
    const auto i = static_cast<Eigen::Index>(j - 1);
    KnownLoadGain r;
    r.joint = j;
    r.model_torque = -jtf(i);
    const double lever = std::abs(r.model_torque) / (load.mass * g.norm());
    if (!(lever >= options.min_lever)) {
      return make_error(Errc::degenerate,
                        "known-load gain: joint " + std::to_string(j) +
                            ": the load's lever arm "
                            "about this joint is " +
                            detail::cal_num(lever * 1e3) + " mm (< " +
                            detail::cal_num(options.min_lever * 1e3) +
                            " mm) in this configuration, so it makes no measurable torque; use "
                            "a configuration where it hangs away from the joint's axis");
    }
    double mb = 0.0;
    double vb = 0.0;
    double ml = 0.0;
    double vl = 0.0;
    detail::cal_mean_var(counts_before, i, mb, vb);
    detail::cal_mean_var(counts_loaded, i, ml, vl);
    const double pooled =
        nu > 0.0 ? (static_cast<double>(nb - 1) * vb + static_cast<double>(nl - 1) * vl) / nu : 0.0;
    const double var = stated ? options.noise_sd * options.noise_sd : pooled;
    const auto delta_variance = [&](double v) {
      return detail::cal_mean_variance(v, nb, res) + detail::cal_mean_variance(v, nl, res);
    };
    r.noise_sd = std::sqrt(var);
    r.noise_dof = stated ? 0.0 : nu;
    r.delta_counts = ml - mb;
    r.delta_counts_std = std::sqrt(delta_variance(var));
    if (!(std::abs(r.delta_counts) > 3.0 * r.delta_counts_std)) {
      return make_error(
          Errc::degenerate,
          "known-load gain: joint " + std::to_string(j) + ": counts changed by " +
              detail::cal_num(r.delta_counts) + " +- " + detail::cal_num(r.delta_counts_std) +
              " only, while the model expects a torque change of " +
              detail::cal_num(r.model_torque) + " N m; is the load hanging and the sensor alive?");
    }
    r.gain = r.model_torque / r.delta_counts;
    r.relative_uncertainty = r.delta_counts_std / std::abs(r.delta_counts);
    const bool estimable = stated || nu > 0.0;
    if (estimable) {
      // Below half a count step of spread the samples may not show the noise the quantisation
      // hides: one step's variance / 12 is added before bounding.
      const double shown = var < 0.25 * res * res ? var + res * res / 12.0 : var;
      const double var_bound = stated ? var : nu * shown / chi2;
      r.relative_uncertainty_bound =
          std::sqrt(delta_variance(var_bound)) / std::abs(r.delta_counts);
    } else {
      r.relative_uncertainty_bound = std::numeric_limits<double>::infinity();
    }
    r.trusted = 3.0 * r.relative_uncertainty_bound <= options.gain_tolerance;
    if (!estimable) {
      r.message = "joint " + std::to_string(j) +
                  ": one sample per reading, so the noise cannot be estimated from the data and "
                  "the gain cannot be trusted; take >= 2 samples per reading (many more for a "
                  "tight bound) or state the sensor's noise in options.noise_sd";
    } else if (!r.trusted) {
      r.message = "joint " + std::to_string(j) + ": gain uncertain by up to " +
                  detail::cal_num(100.0 * r.relative_uncertainty_bound) + " % (1 sigma at the " +
                  detail::cal_num(100.0 * options.noise_confidence) +
                  " % upper bound of the noise, from " + detail::cal_num(nu) +
                  " degrees of freedom; the load moved " + detail::cal_num(r.delta_counts) +
                  " counts); average more samples or hang a larger mass / longer lever";
    }
    out.push_back(std::move(r));
  }
  return out;
}

/// \brief Options of the sweep-based offset methods.
struct SweepOptions {
  double offset_tolerance = 0.1;  ///< trusted when 3 sigma of the offset is within [N·m]
  /// Full-turn method: the sweep must cover at least this range of the swept joint [rad].
  double full_turn = units::from_deg(350.0);
  /// The other joints may move at most this much during the sweep [rad].
  double fixed_joint_tolerance = units::from_deg(0.5);
  double count_resolution = 1.0;  ///< size of one count step (integer counts: 1)
  /// Partial-range method: half-width of the quadratic fit around the extremum [rad].
  /// (The counts are even about the extremum, so a symmetric window gives an unbiased vertex
  /// however wide; wider windows average more samples.)
  double extremum_window = units::from_deg(30.0);
  /// Partial-range method: half-width of the line fit around the zero-torque angle [rad].
  /// Both methods: half-width of the windows of the residual structure check.
  double zero_window = units::from_deg(10.0);
  /// Partial-range method: the slope at the zero-torque angle must match the amplitude (one
  /// cycle per turn) and be the largest slope of the sweep within this fraction.
  double slope_tolerance = 0.1;
  /// Both methods: trusted only when the gravity sinusoid's amplitude is at least this many
  /// times the noise of one sample (estimated from the data).
  /// (10: a peak-to-peak range of 20 x the noise, `fit_joint_gains_offsets`' default ratio.)
  double min_amplitude_ratio = 10.0;
};

/// \brief Offset of one joint from a gravity sweep of that joint.
struct SweepOffset {
  int joint = 0;                    ///< 1..dof
  double offset = 0.0;              ///< [N·m]
  double zero_torque_counts = 0.0;  ///< counts at zero gravity torque [counts]
  double amplitude = 0.0;           ///< amplitude of the gravity sinusoid [counts]
  double residual_rms = 0.0;        ///< of the sinusoid / local fits [counts]
  double offset_std = 0.0;          ///< 1 sigma of `offset` [N·m]
  double coverage = 0.0;            ///< range of the swept joint [rad]
  double condition_number = 0.0;    ///< of the column-scaled regression (full-turn method)
  double q_extremum = 0.0;          ///< partial-range method: angle of the counts' extremum [rad]
  double q_zero = 0.0;              ///< partial-range method: q_extremum +- 90 deg [rad]
  double slope_ratio = 0.0;         ///< partial-range method: |slope at q_zero| / amplitude
  /// Noise of one sample, from successive differences of the whole-sweep sinusoid fit's
  /// residuals in joint-angle order [counts] (at least the quantisation's res / sqrt(12)).
  double noise_sd = 0.0;
  /// Residual variance of the whole-sweep sinusoid fit over noise_sd^2 (1 for a sinusoid plus
  /// white noise).
  double residual_ratio = 0.0;
  /// Largest |mean residual| of the whole-sweep sinusoid fit over a window of +-zero_window
  /// [counts], and the window's centre [rad].
  double max_local_deviation = 0.0;
  double q_max_deviation = 0.0;  ///< centre of that window [rad]
  bool trusted = false;          ///< see the trust criteria in the file comment
  std::string message;           ///< why not trusted (empty when trusted)
};

namespace detail {

template <int Dof>
Status check_sweep(const std::vector<Eigen::Matrix<double, Dof, 1>>& q,
                   const std::vector<Eigen::Matrix<double, Dof, 1>>& counts,
                   int joint,
                   double gain,
                   const SweepOptions& options,
                   const char* what,
                   std::size_t needed) {
  if (joint < 1 || joint > Dof) {
    return make_error(Errc::invalid_argument, std::string(what) + ": joint " +
                                                  std::to_string(joint) + " is not in 1.." +
                                                  std::to_string(Dof));
  }
  if (q.size() != counts.size()) {
    return make_error(Errc::invalid_argument, std::string(what) + ": " + std::to_string(q.size()) +
                                                  " joint samples but " +
                                                  std::to_string(counts.size()) + " count samples");
  }
  if (Status s = check_joint_series(q, what, "joint", needed); !s) {
    return s;
  }
  if (Status s = check_joint_series(counts, what, "count", needed); !s) {
    return s;
  }
  if (!std::isfinite(gain) || gain == 0.0) {
    return make_error(Errc::invalid_argument,
                      std::string(what) +
                          ": the gain must be finite and nonzero; calibrate it "
                          "first (gain_from_known_load)");
  }
  const auto i = static_cast<Eigen::Index>(joint - 1);
  for (Eigen::Index k = 0; k < Dof; ++k) {
    if (k == i) {
      continue;
    }
    double lo = q[0](k);
    double hi = lo;
    for (const auto& x : q) {
      lo = std::min(lo, x(k));
      hi = std::max(hi, x(k));
    }
    if (hi - lo > options.fixed_joint_tolerance) {
      return make_error(Errc::invalid_argument,
                        std::string(what) + ": joint " + std::to_string(k + 1) + " moved by " +
                            cal_num(units::to_deg(hi - lo)) + " deg during the sweep of joint " +
                            std::to_string(joint) +
                            "; the gravity sinusoid needs every other joint held still");
    }
  }
  return {};
}

/// Least-squares polynomial y = sum c_p d^p (p < order) over samples with |x - x0| <= w.
struct CalLocalFit {
  Eigen::VectorXd c;
  Eigen::MatrixXd cov;  // scaled by the residual variance
  double rms = 0.0;
  Eigen::Index count = 0;
};

template <class = void>
bool cal_local_fit(const Eigen::VectorXd& x,
                   const Eigen::VectorXd& y,
                   double x0,
                   double w,
                   int order,
                   double res,
                   CalLocalFit& out) {
  std::vector<Eigen::Index> idx;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    if (std::abs(x(k) - x0) <= w) {
      idx.push_back(k);
    }
  }
  const auto m = static_cast<Eigen::Index>(idx.size());
  if (m < order + 2) {
    return false;
  }
  Eigen::MatrixXd A(m, order);
  Eigen::VectorXd b(m);
  for (Eigen::Index r = 0; r < m; ++r) {
    const double d = x(idx[static_cast<std::size_t>(r)]) - x0;
    double p = 1.0;
    for (Eigen::Index c = 0; c < order; ++c) {
      A(r, c) = p;
      p *= d;
    }
    b(r) = y(idx[static_cast<std::size_t>(r)]);
  }
  const LeastSquares ls = least_squares(A, b);
  if (!std::isfinite(ls.condition)) {
    return false;
  }
  const double var = std::max(ls.rss / static_cast<double>(m - order), res * res / 12.0);
  out.c = ls.x;
  out.cov = var * ls.cov_factor;
  out.rms = std::sqrt(ls.rss / static_cast<double>(m));
  out.count = m;
  return true;
}

/// Variance of the vertex -c1 / (2 c2) of a quadratic local fit (delta method).
inline double cal_vertex_variance(const CalLocalFit& f) {
  const double c1 = f.c(1);
  const double c2 = f.c(2);
  const Eigen::Vector3d grad(0.0, -1.0 / (2.0 * c2), c1 / (2.0 * c2 * c2));
  return grad.dot(f.cov * grad);
}

/// Whole-sweep check of the gravity sinusoid `counts = c + a sin q + b cos q`.
struct CalSinusoidCheck {
  LeastSquares ls;               // the fit
  double noise_var = 0.0;        // of one sample, from successive residual differences
  double amplitude = 0.0;        // hypot(a, b) [counts]
  double amplitude_std = 0.0;    // its standard error [counts]
  double residual_ratio = 0.0;   // residual variance / noise_var
  double residual_limit = 0.0;   // residual_ratio above this: structure
  double max_deviation = 0.0;    // largest |window mean residual| [counts]
  double q_max_deviation = 0.0;  // where [rad]
  bool local_structure = false;  // some window mean beyond its allowance
};

/// Fits the sinusoid over every sample and checks what it leaves. The noise is estimated from
/// successive differences of the residuals in joint-angle order, which a smooth model error
/// hardly affects (white noise assumed from sample to sample). Structure: (1) the residual
/// variance must match that noise within 10 / sqrt(n) (about 5 standard errors); (2) over every
/// window of +-`w` (64 centres along the sweep) the mean residual must be within 4.5 standard
/// errors of zero plus half a count step (quantisation without dither can bias a window's mean
/// by that much).
template <class = void>
CalSinusoidCheck cal_sinusoid_check(const Eigen::VectorXd& x,
                                    const Eigen::VectorXd& y,
                                    double w,
                                    double res) {
  const Eigen::Index n = x.size();
  Eigen::MatrixXd A(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    A(k, 0) = 1.0;
    A(k, 1) = std::sin(x(k));
    A(k, 2) = std::cos(x(k));
  }
  CalSinusoidCheck out;
  out.ls = least_squares(A, y);
  if (!(out.ls.condition < 1e10)) {
    return out;
  }
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) {
    order[static_cast<std::size_t>(k)] = k;
  }
  std::sort(order.begin(), order.end(),
            [&](Eigen::Index l, Eigen::Index r) { return x(l) < x(r); });
  const Eigen::VectorXd& e = out.ls.residual;
  double d2 = 0.0;
  for (std::size_t k = 1; k < order.size(); ++k) {
    const double d = e(order[k]) - e(order[k - 1]);
    d2 += d * d;
  }
  out.noise_var = std::max(d2 / (2.0 * static_cast<double>(n - 1)), res * res / 12.0);
  out.amplitude = std::hypot(out.ls.x(1), out.ls.x(2));
  out.amplitude_std =
      std::sqrt(out.noise_var * std::max(out.ls.cov_factor(1, 1), out.ls.cov_factor(2, 2)));
  out.residual_ratio = out.ls.rss / static_cast<double>(n - 3) / out.noise_var;
  out.residual_limit = 1.0 + 10.0 / std::sqrt(static_cast<double>(n));
  const double lo = x.minCoeff();
  const double hi = x.maxCoeff();
  constexpr int centres = 64;
  for (int p = 0; p <= centres; ++p) {
    const double c =
        hi - lo > 2.0 * w
            ? lo + w + (hi - lo - 2.0 * w) * static_cast<double>(p) / static_cast<double>(centres)
            : 0.5 * (lo + hi);
    double sum = 0.0;
    int m = 0;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (std::abs(x(k) - c) <= w) {
        sum += e(k);
        ++m;
      }
    }
    if (m == 0) {
      continue;
    }
    const double mean = sum / static_cast<double>(m);
    const double allowed = 4.5 * std::sqrt(out.noise_var / static_cast<double>(m)) + 0.5 * res;
    if (std::abs(mean) > out.max_deviation) {
      out.max_deviation = std::abs(mean);
      out.q_max_deviation = c;
    }
    if (std::abs(mean) > allowed) {
      out.local_structure = true;
    }
  }
  return out;
}

/// The sinusoid checks' verdict on a sweep: fills the diagnostics of `r`, returns `degenerate`
/// when the counts show no significant sinusoid at all, appends to `r.message` and returns
/// false (not trusted) when the amplitude is too small against the noise or the residuals
/// have structure.
inline Status cal_apply_sinusoid_check(const CalSinusoidCheck& chk,
                                       const SweepOptions& options,
                                       const char* what,
                                       int joint,
                                       SweepOffset& r,
                                       bool& passed) {
  const std::string name = "joint " + std::to_string(joint) + ": ";
  r.noise_sd = std::sqrt(chk.noise_var);
  r.residual_ratio = chk.residual_ratio;
  r.max_local_deviation = chk.max_deviation;
  r.q_max_deviation = chk.q_max_deviation;
  if (!(chk.amplitude > 5.0 * chk.amplitude_std)) {
    return make_error(Errc::degenerate,
                      std::string(what) + ": " + name + "the counts show no gravity sinusoid " +
                          "(amplitude " + cal_num(chk.amplitude) + " +- " +
                          cal_num(chk.amplitude_std) + " counts, noise " + cal_num(r.noise_sd) +
                          " counts): is the sensor alive and the joint carrying the links "
                          "beyond it?");
  }
  passed = true;
  if (!(chk.amplitude >= options.min_amplitude_ratio * r.noise_sd)) {
    passed = false;
    r.message += name + "the gravity sinusoid's amplitude (" + cal_num(chk.amplitude) +
                 " counts) is only " + cal_num(chk.amplitude / r.noise_sd) + " x the noise (need " +
                 cal_num(options.min_amplitude_ratio) +
                 "): a weak or dead sensor, or a joint that carries little weight. ";
  }
  if (!(chk.residual_ratio <= chk.residual_limit) || chk.local_structure) {
    passed = false;
    r.message += name + "the counts deviate from the gravity sinusoid beyond the noise (" +
                 cal_num(r.noise_sd) + " counts): residual variance " +
                 cal_num(chk.residual_ratio) + " x the noise's, mean deviation up to " +
                 cal_num(chk.max_deviation) + " counts around " +
                 cal_num(units::to_deg(chk.q_max_deviation)) +
                 " deg (contact, cable drag or a local disturbance during the sweep?). ";
  }
  return {};
}

/// A sweep offset whose figures overflowed (a huge gain or count level: offset = -gain x counts)
/// is an error, never a result.
inline Status cal_check_offset_finite(const SweepOffset& r, const char* what) {
  if (std::isfinite(r.offset) && std::isfinite(r.zero_torque_counts)) {
    return {};
  }
  return make_error(Errc::not_finite, std::string(what) + ": joint " + std::to_string(r.joint) +
                                          ": overflow: the offset (-gain x " +
                                          cal_num(r.zero_torque_counts) +
                                          " zero-torque counts) is not finite; check the "
                                          "gain's units and the counts' range");
}

}  // namespace detail

/// \brief Offset of revolute joint `joint` by centring the gravity sinusoid of a slow full-turn
/// sweep (thesis §5, rrc_collision_demo.md): fits `counts = a + b sin q + c cos q` and returns
/// `offset = -gain * a`.
///
/// Why this works: with every other joint still, the gravity torque about the swept joint is
/// `B sin q + C cos q` with no constant term (each weight's moment arm rotates with the joint),
/// so the counts' mean level `a` is the zero-torque reading, where `gain * a + offset = 0`.
/// Inertia and friction are neglected (slow sweep; thesis' quasi-static model). A sweep in both
/// directions averages out friction.
/// Trusted when the sweep covers at least `full_turn`, 3 sigma of the offset (from the fit's
/// covariance) is within `offset_tolerance`, and the counts follow the sinusoid: its amplitude
/// is at least `min_amplitude_ratio` times the noise (estimated from successive differences of
/// the residuals), and the residuals show no structure beyond the noise, neither over the whole
/// sweep (residual variance against the noise) nor locally (mean residual over every window
/// of +-`zero_window` within 4.5 standard errors plus half a count step); otherwise `message`
/// says which failed. A shorter
/// sweep still fits (the model holds on any range) but rests on the sinusoid model alone: use
/// `offset_from_extremum` or `fit_joint_gains_offsets` for joints that cannot turn fully.
/// Refusals: joint outside 1..dof; sample counts differ or fewer than 4; NaN/Inf; gain not
/// finite or zero; another joint moved more than `fixed_joint_tolerance` (`invalid_argument`);
/// the regression is singular (`ill_conditioned`: the joint hardly moved); the amplitude is not
/// significant, within 5 standard errors of zero (`degenerate`: a dead or constant sensor); the
/// offset overflows the double range (`not_finite`: a huge gain or count level).
/// \param[in] q       joint samples [rad], dim dof each
/// \param[in] counts  raw count samples, same length
/// \param[in] joint   the swept joint, 1..dof
/// \param[in] gain    its gain [N·m per count] (from `gain_from_known_load`)
/// \param[in] options tolerances
/// \return the offset with its diagnostics
template <int Dof>
Expected<SweepOffset> offset_from_full_sweep(
    const std::vector<Eigen::Matrix<double, Dof, 1>>& q,
    const std::vector<Eigen::Matrix<double, Dof, 1>>& counts,
    int joint,
    double gain,
    const SweepOptions& options = {}) {
  constexpr const char* what = "full-turn sweep offset";
  if (Status s = detail::check_sweep(q, counts, joint, gain, options, what, 4); !s) {
    return s.error();
  }
  const auto i = static_cast<Eigen::Index>(joint - 1);
  const auto n = static_cast<Eigen::Index>(q.size());
  Eigen::VectorXd x(n);
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    x(k) = q[static_cast<std::size_t>(k)](i);
    y(k) = counts[static_cast<std::size_t>(k)](i);
  }
  const double lo = x.minCoeff();
  const double hi = x.maxCoeff();
  const detail::CalSinusoidCheck chk =
      detail::cal_sinusoid_check(x, y, options.zero_window, options.count_resolution);
  const detail::LeastSquares& ls = chk.ls;
  SweepOffset r;
  r.joint = joint;
  r.coverage = hi - lo;
  r.condition_number = ls.condition;
  if (!(ls.condition < 1e10)) {
    return make_error(Errc::ill_conditioned,
                      std::string(what) + ": joint " + std::to_string(joint) + " covered only " +
                          detail::cal_num(units::to_deg(r.coverage)) +
                          " deg; the sinusoid cannot be fitted (condition number " +
                          detail::cal_num(ls.condition) + ")");
  }
  bool sinusoid = false;
  if (Status s = detail::cal_apply_sinusoid_check(chk, options, what, joint, r, sinusoid); !s) {
    return s.error();
  }
  const double var = std::max(ls.rss / static_cast<double>(n - 3),
                              options.count_resolution * options.count_resolution / 12.0);
  r.zero_torque_counts = ls.x(0);
  r.amplitude = std::hypot(ls.x(1), ls.x(2));
  r.residual_rms = std::sqrt(ls.rss / static_cast<double>(n));
  r.offset = -gain * r.zero_torque_counts;
  r.offset_std = std::abs(gain) * std::sqrt(var * ls.cov_factor(0, 0));
  if (Status st = detail::cal_check_offset_finite(r, what); !st) {
    return st.error();
  }
  const bool turn = r.coverage >= options.full_turn;
  const bool precise = 3.0 * r.offset_std <= options.offset_tolerance;
  r.trusted = turn && precise && sinusoid;
  if (!turn) {
    r.message += "joint " + std::to_string(joint) + ": the sweep covers " +
                 detail::cal_num(units::to_deg(r.coverage)) + " deg < " +
                 detail::cal_num(units::to_deg(options.full_turn)) +
                 " deg: too short to trust for the full-turn method (it rests on the sinusoid "
                 "model alone); sweep a full turn, or use offset_from_extremum or "
                 "fit_joint_gains_offsets. ";
  }
  if (!precise) {
    r.message += "joint " + std::to_string(joint) + ": offset uncertain by " +
                 detail::cal_num(r.offset_std) + " N m (1 sigma) > tolerance " +
                 detail::cal_num(options.offset_tolerance) + " / 3; sweep more samples or slower";
  }
  return r;
}

/// \brief Offset of a joint that cannot turn fully (thesis §5, rrc_collision_demo.md): find the
/// extremum of the counts, step 90 deg from it to where the gravity torque is zero (one cycle
/// per turn), read the counts there, and check that the slope there is extreme.
///
/// Steps: (1) a quadratic fit of counts against q in a window of `extremum_window` around the
/// sweep's largest (else smallest) smoothed reading, re-centred on its vertex until it settles,
/// gives
/// `q_extremum`; the window must lie inside the sweep (an interior extremum). (2) `q_zero =
/// q_extremum +- 90 deg`, whichever has a `zero_window` inside the sweep; a line fit there gives
/// the zero-torque counts and the slope. (3) Slope check: the slope at `q_zero` must equal the
/// sinusoid's amplitude |counts(q_extremum) - counts(q_zero)| per radian, and be the largest
/// slope of the sweep (line fits over the same window along it, each less three standard
/// errors), both within `slope_tolerance` plus three standard errors of the slope. `offset = -gain
/// * counts(q_zero)`; its 1 sigma combines the line fit's intercept error with the slope times the
/// vertex's angle error (delta method). (0, before the steps) The whole sweep must follow the
/// gravity sinusoid: the checks of `offset_from_full_sweep` (amplitude significant, else
/// `degenerate`; amplitude at least `min_amplitude_ratio` times the noise; no structure in the
/// residuals over the whole sweep or any +-`zero_window` window), which catch what two local
/// slopes miss, such as a disturbance right at the zero-torque angles. Trusted when these and
/// the slope check pass and 3 sigma of the offset is within `offset_tolerance`. Refusals (as
/// `offset_from_full_sweep`, plus): no interior extremum (`degenerate`: sweep through the
/// angle where the joint's gravity torque peaks, `extremum_window` beyond it on both sides);
/// neither q_extremum +- 90 deg reachable (`degenerate`).
/// \param[in] q       joint samples [rad], dim dof each
/// \param[in] counts  raw count samples, same length
/// \param[in] joint   the swept joint, 1..dof
/// \param[in] gain    its gain [N·m per count]
/// \param[in] options windows and tolerances
/// \return the offset with its diagnostics
template <int Dof>
Expected<SweepOffset> offset_from_extremum(const std::vector<Eigen::Matrix<double, Dof, 1>>& q,
                                           const std::vector<Eigen::Matrix<double, Dof, 1>>& counts,
                                           int joint,
                                           double gain,
                                           const SweepOptions& options = {}) {
  constexpr const char* what = "partial-range offset";
  if (Status s = detail::check_sweep(q, counts, joint, gain, options, what, 8); !s) {
    return s.error();
  }
  const auto i = static_cast<Eigen::Index>(joint - 1);
  const auto n = static_cast<Eigen::Index>(q.size());
  Eigen::VectorXd x(n);
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    x(k) = q[static_cast<std::size_t>(k)](i);
    y(k) = counts[static_cast<std::size_t>(k)](i);
  }
  const double lo = x.minCoeff();
  const double hi = x.maxCoeff();
  const double we = options.extremum_window;
  const double wz = options.zero_window;
  const double res = options.count_resolution;
  const auto inside = [&](double c, double w) { return c - w >= lo && c + w <= hi; };
  // (0) the whole sweep must follow the gravity sinusoid.
  SweepOffset r;
  bool sinusoid = false;
  if (Status s = detail::cal_apply_sinusoid_check(detail::cal_sinusoid_check(x, y, wz, res),
                                                  options, what, joint, r, sinusoid);
      !s) {
    return s.error();
  }
  // (1) interior extremum: start from the largest, then the smallest, of the counts smoothed
  // over +-extremum_window/6 (a noisy flat top would otherwise put the start anywhere on it),
  // among centres whose whole window lies inside the sweep.
  constexpr int probes = 128;
  double c_max = 0.0;
  double c_min = 0.0;
  double y_max = -std::numeric_limits<double>::infinity();
  double y_min = std::numeric_limits<double>::infinity();
  if (hi - lo > 2.0 * we) {
    for (int p = 0; p <= probes; ++p) {
      const double c =
          lo + we + (hi - lo - 2.0 * we) * static_cast<double>(p) / static_cast<double>(probes);
      double sum = 0.0;
      int cnt = 0;
      for (Eigen::Index k = 0; k < n; ++k) {
        if (std::abs(x(k) - c) <= we / 6.0) {
          sum += y(k);
          ++cnt;
        }
      }
      if (cnt == 0) {
        continue;
      }
      const double m = sum / static_cast<double>(cnt);
      if (m > y_max) {
        y_max = m;
        c_max = c;
      }
      if (m < y_min) {
        y_min = m;
        c_min = c;
      }
    }
  }
  double q_ext = 0.0;
  detail::CalLocalFit quad;
  bool found = false;
  for (const double start : {c_max, c_min}) {
    if (!std::isfinite(y_max)) {
      break;
    }
    double c = start;
    bool ok = false;
    for (int it = 0; it < 50; ++it) {
      if (!inside(c, we) || !detail::cal_local_fit(x, y, c, we, 3, res, quad) ||
          !(quad.c(2) != 0.0)) {
        break;
      }
      const double dv = -quad.c(1) / (2.0 * quad.c(2));
      if (std::abs(dv) > we) {
        break;
      }
      // Settled when the step is within half the vertex's own standard error: re-centring swaps
      // samples in and out of the window, so under noise the steps do not shrink to zero.
      const double sd = std::sqrt(std::max(detail::cal_vertex_variance(quad), 0.0));
      if (std::abs(dv) <= std::max(1e-9, 0.5 * sd)) {
        ok = true;
        c += dv;
        break;
      }
      c += dv;
    }
    if (ok) {
      q_ext = c;
      found = true;
      break;
    }
  }
  if (!found) {
    return make_error(Errc::degenerate,
                      std::string(what) + ": joint " + std::to_string(joint) +
                          ": the counts have no interior extremum in the sweep [" +
                          detail::cal_num(units::to_deg(lo)) + ", " +
                          detail::cal_num(units::to_deg(hi)) +
                          "] deg; sweep through the angle where the joint's gravity torque "
                          "peaks, at least " +
                          detail::cal_num(units::to_deg(we)) + " deg beyond it on both sides");
  }
  r.joint = joint;
  r.coverage = hi - lo;
  r.q_extremum = q_ext;
  const double var_qext = detail::cal_vertex_variance(quad);
  const double y_ext = quad.c(0);
  // (2) zero-torque angle 90 deg from the extremum.
  const double quarter = std::numbers::pi / 2.0;
  double q0 = q_ext + quarter;
  double best_margin = -std::numeric_limits<double>::infinity();
  for (const double c : {q_ext + quarter, q_ext - quarter}) {
    const double margin = std::min(c - lo, hi - c) - wz;
    if (margin > best_margin) {
      best_margin = margin;
      q0 = c;
    }
  }
  detail::CalLocalFit line;
  if (!inside(q0, wz) || !detail::cal_local_fit(x, y, q0, wz, 2, res, line)) {
    return make_error(Errc::degenerate, std::string(what) + ": joint " + std::to_string(joint) +
                                            ": the sweep [" + detail::cal_num(units::to_deg(lo)) +
                                            ", " + detail::cal_num(units::to_deg(hi)) +
                                            "] deg does not reach 90 deg from "
                                            "the extremum at " +
                                            detail::cal_num(units::to_deg(q_ext)) + " deg (+-" +
                                            detail::cal_num(units::to_deg(wz)) + " deg)");
  }
  r.q_zero = q0;
  r.zero_torque_counts = line.c(0);
  const double slope = line.c(1);
  r.amplitude = std::abs(y_ext - line.c(0));
  r.residual_rms = std::max(quad.rms, line.rms);
  r.slope_ratio = r.amplitude > 0.0 ? std::abs(slope) / r.amplitude : 0.0;
  // (3) the slope there must be the sweep's largest.
  // Largest slope along the sweep that is significantly there: the maximum over probes of
  // |slope| - 3 sigma (a maximum of many noisy slopes is biased upwards otherwise).
  double max_slope = 0.0;
  for (int p = 0; p <= probes; ++p) {
    const double c =
        lo + wz + (hi - lo - 2.0 * wz) * static_cast<double>(p) / static_cast<double>(probes);
    detail::CalLocalFit f;
    if (inside(c, wz) && detail::cal_local_fit(x, y, c, wz, 2, res, f)) {
      max_slope =
          std::max(max_slope, std::abs(f.c(1)) - 3.0 * std::sqrt(std::max(f.cov(1, 1), 0.0)));
    }
  }
  // Both checks allow for the slope's own 3-sigma noise: they fail on a significant mismatch,
  // and a noise-dominated sweep is caught by the precision check below.
  const double slope_sd = std::sqrt(std::max(line.cov(1, 1), 0.0));
  const bool ratio_ok = std::abs(std::abs(slope) - r.amplitude) <=
                        options.slope_tolerance * r.amplitude + 3.0 * slope_sd;
  const bool extreme_ok =
      std::abs(slope) + 3.0 * slope_sd >= (1.0 - options.slope_tolerance) * max_slope;
  r.offset = -gain * r.zero_torque_counts;
  r.offset_std =
      std::abs(gain) * std::sqrt(line.cov(0, 0) + slope * slope * std::max(var_qext, 0.0));
  if (Status st = detail::cal_check_offset_finite(r, what); !st) {
    return st.error();
  }
  const bool precise = 3.0 * r.offset_std <= options.offset_tolerance;
  r.trusted = sinusoid && ratio_ok && extreme_ok && precise;
  if (!ratio_ok) {
    r.message += "joint " + std::to_string(joint) + ": slope at q_zero is " +
                 detail::cal_num(r.slope_ratio) +
                 " x the amplitude (1 for a gravity sinusoid): the counts are not one cycle per "
                 "turn here (contact, cable, wrong extremum?). ";
  }
  if (!extreme_ok) {
    r.message += "joint " + std::to_string(joint) + ": the slope at q_zero (" +
                 detail::cal_num(std::abs(slope)) + " counts/rad) is not the sweep's largest (" +
                 detail::cal_num(max_slope) + "). ";
  }
  if (!precise) {
    r.message += "joint " + std::to_string(joint) + ": offset uncertain by " +
                 detail::cal_num(r.offset_std) + " N m (1 sigma) > tolerance " +
                 detail::cal_num(options.offset_tolerance) + " / 3; sweep more samples";
  }
  return r;
}

/// \brief Options of `fit_joint_gains_offsets`.
struct JointFitOptions {
  double gain_tolerance = 0.01;   ///< trusted when 3 sigma of the gain is within this fraction
  double offset_tolerance = 0.1;  ///< trusted when 3 sigma of the offset is within [N·m]
  /// Trusted only when the gravity-torque range a joint saw is at least this many times the
  /// RMS of its fit residual (in N·m).
  double min_excitation_ratio = 20.0;
  double count_resolution = 1.0;  ///< size of one count step (integer counts: 1)
};

/// \brief Fit report of one joint.
struct JointFit {
  int joint = 0;                     ///< 1..dof
  double gain = 0.0;                 ///< [N·m per count] (the prior's when not identifiable)
  double offset = 0.0;               ///< [N·m] (the prior's when not identifiable)
  double gain_std = 0.0;             ///< 1 sigma [N·m per count]
  double offset_std = 0.0;           ///< 1 sigma [N·m]
  double residual_rms = 0.0;         ///< RMS of model torque - calibrated torque [N·m]
  double residual_rms_counts = 0.0;  ///< the same in counts
  double condition_number = 0.0;     ///< of the column-scaled regressors [torque, 1]
  double excitation = 0.0;           ///< range (max - min) of the model gravity torque seen [N·m]
  double excitation_ratio = 0.0;     ///< excitation / residual_rms
  bool identifiable = false;         ///< the torque varied and the counts followed it
  bool trusted = false;              ///< see `fit_joint_gains_offsets`
  std::string message;               ///< why not trusted (empty when trusted)
};

/// \brief Report of `fit_joint_gains_offsets`: the calibration and one `JointFit` per joint.
template <int Dof>
struct JointFitReport {
  JointTorqueCalibration<Dof> calibration;  ///< identifiable joints fitted, others the prior's
  std::array<JointFit, static_cast<std::size_t>(Dof)> joints{};  ///< joint i at index i-1
  int samples = 0;                                               ///< samples used

  /// \brief True when every joint's fit is trusted.
  [[nodiscard]] bool all_trusted() const noexcept {
    return std::all_of(joints.begin(), joints.end(), [](const JointFit& j) { return j.trusted; });
  }
};

/// \brief Joint least-squares fit of gain and offset of every joint at once, against the
/// chain's gravity model, over any slow motion (beyond the thesis; no known mass needed).
///
/// For every sample the model holding torque `tau_model = g(q)` (with `payload`) is computed;
/// per joint the counts are regressed on it, `counts = alpha * tau_model + beta` (noise is in
/// the counts, the model torque is exact, so this direction is unbiased), giving
/// `gain = 1 / alpha` and `offset = -beta / alpha`, with standard errors from the regression's
/// covariance (delta method).
/// Criterion for "too short to trust", per joint: trusted when (1) the range of gravity torque
/// the joint saw is at least `min_excitation_ratio` (default 20) times the RMS of its residual
/// in N·m — the sweep's signal must stand clear of everything the model does not explain,
/// since the standard errors assume white residuals and shrink with the sample count however
/// little the joint was excited — and (2) 3 sigma of the gain is within `gain_tolerance` and
/// 3 sigma of the offset within `offset_tolerance`. A joint whose model torque does not vary
/// (e.g. a roll axis with its CoG on the axis, or the last joint with no tool) is not
/// identifiable: it keeps the `prior`'s gain and offset and says so.
/// Quasi-static: inertia and Coriolis torques are neglected (thesis §6), so move slowly.
/// Refusals: sizes differ or fewer than 3 samples; NaN/Inf; a joint vector the chain state
/// rejects.
/// \param[in] chain   the chain (mount and tool as during the motion)
/// \param[in] q       joint samples [rad]
/// \param[in] counts  raw count samples, same length
/// \param[in] payload mass carried at the tool during the motion
/// \param[in] options tolerances
/// \param[in] prior   values kept for joints that cannot be identified
/// \return the calibration and the per-joint report
template <class ChainT>
Expected<JointFitReport<ChainT::dof>> fit_joint_gains_offsets(
    const ChainT& chain,
    const std::vector<typename ChainT::JointVector>& q,
    const std::vector<typename ChainT::JointVector>& counts,
    const Payload& payload = {},
    const JointFitOptions& options = {},
    const JointTorqueCalibration<ChainT::dof>& prior = {}) {
  constexpr int dof = ChainT::dof;
  constexpr const char* what = "joint gain/offset fit";
  if (q.size() != counts.size()) {
    return make_error(Errc::invalid_argument, std::string(what) + ": " + std::to_string(q.size()) +
                                                  " joint samples but " +
                                                  std::to_string(counts.size()) + " count samples");
  }
  if (Status s = detail::check_joint_series(q, what, "joint", 3); !s) {
    return s.error();
  }
  if (Status s = detail::check_joint_series(counts, what, "count", 3); !s) {
    return s.error();
  }
  const auto n = static_cast<Eigen::Index>(q.size());
  Eigen::MatrixXd tau(n, dof);
  ChainState<ChainT> state(chain);
  for (Eigen::Index k = 0; k < n; ++k) {
    typename ChainT::JointVector t;
    if (!state.update(q[static_cast<std::size_t>(k)]) ||
        !gravity_torques(state, chain.gravity_base(), payload, t)) {
      return make_error(Errc::invalid_argument, std::string(what) + ": sample " +
                                                    std::to_string(k) +
                                                    ": the gravity model rejected it (payload "
                                                    "not finite?)");
    }
    tau.row(k) = t.transpose();
  }
  JointFitReport<dof> rep;
  rep.samples = static_cast<int>(n);
  rep.calibration = prior;
  const double res = options.count_resolution;
  for (Eigen::Index i = 0; i < dof; ++i) {
    JointFit& f = rep.joints[static_cast<std::size_t>(i)];
    f.joint = static_cast<int>(i + 1);
    f.gain = prior.gain(i);
    f.offset = prior.offset(i);
    const std::string name = "joint " + std::to_string(i + 1) + ": ";
    f.excitation = tau.col(i).maxCoeff() - tau.col(i).minCoeff();
    Eigen::MatrixXd A(n, 2);
    A.col(0) = tau.col(i);
    A.col(1).setOnes();
    Eigen::VectorXd y(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      y(k) = counts[static_cast<std::size_t>(k)](i);
    }
    const double scale = 1.0 + tau.col(i).cwiseAbs().maxCoeff();
    if (!(f.excitation > 1e-9 * scale)) {
      f.message = name + "the gravity torque about this joint never changed (range " +
                  detail::cal_num(f.excitation) +
                  " N m): not identifiable from this motion; prior kept";
      continue;
    }
    const detail::LeastSquares ls = detail::least_squares(A, y);
    f.condition_number = ls.condition;
    const double alpha = ls.x(0);
    const double beta = ls.x(1);
    const double var = std::max(ls.rss / static_cast<double>(n - 2), res * res / 12.0);
    const Eigen::Matrix2d cov = var * ls.cov_factor;
    if (!std::isfinite(ls.condition) || !(std::abs(alpha) * f.excitation > 3.0 * std::sqrt(var))) {
      f.message = name + "the counts follow the model torque by only " +
                  detail::cal_num(alpha * f.excitation) + " counts over its range of " +
                  detail::cal_num(f.excitation) + " N m (noise " + detail::cal_num(std::sqrt(var)) +
                  " counts): the motion is too short to identify this joint (or its sensor "
                  "does not respond); prior kept";
      continue;
    }
    f.identifiable = true;
    f.gain = 1.0 / alpha;
    f.offset = -beta / alpha;
    f.gain_std = std::sqrt(cov(0, 0)) / (alpha * alpha);
    const double d_alpha = beta / (alpha * alpha);
    const double d_beta = -1.0 / alpha;
    f.offset_std = std::sqrt(std::max(d_alpha * d_alpha * cov(0, 0) + d_beta * d_beta * cov(1, 1) +
                                          2.0 * d_alpha * d_beta * cov(0, 1),
                                      0.0));
    f.residual_rms_counts = std::sqrt(ls.rss / static_cast<double>(n));
    f.residual_rms = std::abs(f.gain) * std::max(f.residual_rms_counts, res / std::sqrt(12.0));
    f.excitation_ratio = f.excitation / f.residual_rms;
    rep.calibration.gain(i) = f.gain;
    rep.calibration.offset(i) = f.offset;
    const bool excited = f.excitation_ratio >= options.min_excitation_ratio;
    const bool gain_ok = 3.0 * f.gain_std <= options.gain_tolerance * std::abs(f.gain);
    const bool offset_ok = 3.0 * f.offset_std <= options.offset_tolerance;
    f.trusted = excited && gain_ok && offset_ok;
    if (!excited) {
      f.message += name + "too short to trust: gravity-torque range " +
                   detail::cal_num(f.excitation) + " N m is only " +
                   detail::cal_num(f.excitation_ratio) + " x the residual RMS (need " +
                   detail::cal_num(options.min_excitation_ratio) +
                   "); move this joint (or the links beyond it) through a larger range. ";
    }
    if (!gain_ok) {
      f.message +=
          name + "too short or too noisy to trust: gain uncertain by " +
          detail::cal_num(100.0 * f.gain_std / std::abs(f.gain)) +
          " % (1 sigma; need 3 sigma <= " + detail::cal_num(100.0 * options.gain_tolerance) +
          " %). ";
    }
    if (!offset_ok) {
      f.message += name + "too short or too noisy to trust: offset uncertain by " +
                   detail::cal_num(f.offset_std) +
                   " N m (1 sigma; need 3 sigma <= " + detail::cal_num(options.offset_tolerance) +
                   " N m). ";
    }
  }
  return rep;
}

}  // namespace forcesense
