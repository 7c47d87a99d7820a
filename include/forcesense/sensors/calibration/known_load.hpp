/// \file
/// \brief Gain of joint torque sensors from a known load hung from the chain (thesis eq. 5-4):
/// `gain_from_known_load`, `KnownLoad`, `KnownLoadGain`. Conventions and trust criteria:
/// sensors/calibration/joint_torque.hpp.
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/sensors/calibration/joint_torque.hpp>

namespace forcesense {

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
                            detail::format_number<4>(lever * 1e3) + " mm (< " +
                            detail::format_number<4>(options.min_lever * 1e3) +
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
      return make_error(Errc::degenerate, "known-load gain: joint " + std::to_string(j) +
                                              ": counts changed by " +
                                              detail::format_number<4>(r.delta_counts) + " +- " +
                                              detail::format_number<4>(r.delta_counts_std) +
                                              " only, while the model expects a torque change of " +
                                              detail::format_number<4>(r.model_torque) +
                                              " N m; is the load hanging and the sensor alive?");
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
      r.message =
          "joint " + std::to_string(j) + ": gain uncertain by up to " +
          detail::format_number<4>(100.0 * r.relative_uncertainty_bound) + " % (1 sigma at the " +
          detail::format_number<4>(100.0 * options.noise_confidence) +
          " % upper bound of the noise, from " + detail::format_number<4>(nu) +
          " degrees of freedom; the load moved " + detail::format_number<4>(r.delta_counts) +
          " counts); average more samples or hang a larger mass / longer lever";
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace forcesense
