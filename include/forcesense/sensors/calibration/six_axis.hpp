/// \file
/// \brief Counts-to-wrench calibration of a six-axis sensor, what its two fits share: the
/// calibration (`SixAxisCalibration`), a reading under a known load, the fit options with the
/// trust criterion, the fit result, `weight_wrench` (the load a hanging mass exerts), and the
/// checks and forward model of the readings. The fits: six_axis_matrix.hpp (the full 6x6
/// matrix, `fit_six_axis`) and six_axis_per_axis.hpp (the thesis' per-axis lines,
/// `fit_six_axis_per_axis`).
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change; only the `apply`-style members of the calibration structs are per-cycle.
///
/// The SVD-based forward model and clipping check take the samples as any contiguous range, like
/// the fits; see "Inputs, and where the fits are compiled" in world/fit/common.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <forcesense/core/ranges.hpp>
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

inline Status check_six_axis_samples(std::span<const SixAxisLoadSample> samples,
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
inline Vector6 six_axis_full_scale(std::span<const SixAxisLoadSample> samples,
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

template <ContiguousRangeOf<SixAxisLoadSample> Samples>
SixAxisForward six_axis_forward(const Samples& samples,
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
template <ContiguousRangeOf<SixAxisLoadSample> Samples>
Status check_six_axis_clipping(const Samples& samples,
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

}  // namespace forcesense
