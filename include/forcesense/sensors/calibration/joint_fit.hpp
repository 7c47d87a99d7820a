/// \file
/// \brief Gain and offset of every joint torque sensor at once by a joint least-squares fit
/// against the chain's gravity model: `fit_joint_gains_offsets`. Conventions and trust
/// criteria: sensors/calibration/joint_torque.hpp.
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/sensors/calibration/joint_torque.hpp>

namespace forcesense {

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
                  detail::format_number<4>(f.excitation) +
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
                  detail::format_number<4>(alpha * f.excitation) + " counts over its range of " +
                  detail::format_number<4>(f.excitation) + " N m (noise " +
                  detail::format_number<4>(std::sqrt(var)) +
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
                   detail::format_number<4>(f.excitation) + " N m is only " +
                   detail::format_number<4>(f.excitation_ratio) + " x the residual RMS (need " +
                   detail::format_number<4>(options.min_excitation_ratio) +
                   "); move this joint (or the links beyond it) through a larger range. ";
    }
    if (!gain_ok) {
      f.message += name + "too short or too noisy to trust: gain uncertain by " +
                   detail::format_number<4>(100.0 * f.gain_std / std::abs(f.gain)) +
                   " % (1 sigma; need 3 sigma <= " +
                   detail::format_number<4>(100.0 * options.gain_tolerance) + " %). ";
    }
    if (!offset_ok) {
      f.message += name + "too short or too noisy to trust: offset uncertain by " +
                   detail::format_number<4>(f.offset_std) + " N m (1 sigma; need 3 sigma <= " +
                   detail::format_number<4>(options.offset_tolerance) + " N m). ";
    }
  }
  return rep;
}

}  // namespace forcesense
