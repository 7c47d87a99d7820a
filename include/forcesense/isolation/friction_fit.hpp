/// \file
/// \brief `identify_friction`: per-joint least squares of the Coulomb and viscous coefficients of
/// `JointFriction` from a free-motion log, after the rigid-body model is subtracted, with the
/// residual RMS and the coefficients' standard deviations. Setup code (allocates, returns
/// `Expected`).
///
/// Each log sample holds q, q̇, q̈ and the joint torques read (bias removed, no contact). The
/// residual `r = tau - inverse_dynamics(q, q̇, q̈, payload)` of joint i is modelled as
/// `r_i = F_c,i tanh(q̇_i / v_s,i) + F_v,i q̇_i + e_i`, linear in (F_c, F_v) for the given
/// smoothing velocities, and solved by the repository's least-squares kernel
/// (detail/core/least_squares.hpp, column-scaled SVD). The noise is estimated from the residuals,
/// never assumed: `s_i^2 = RSS_i / (K - 2)` (unbiased for K samples and 2 parameters), and the
/// coefficients' covariance is `s_i^2 (A^T A)^-1`.
///
/// A log is refused, naming the joint and the reason, when its velocities cannot tell the two
/// terms apart: one direction of motion only (the Coulomb level is then indistinguishable from
/// a torque offset or a model error), or a nearly constant speed |q̇| (then `tanh(q̇/v_s)` and
/// `q̇` are proportional); and as a catch-all when the scaled regressors' condition number is
/// too large.
///
/// \code
///   const auto fit = forcesense::identify_friction(arm, log, v_smooth, payload);
///   if (!fit) { std::puts(fit.error().message.c_str()); }
///   else { friction = fit->model; }          // fit->coulomb_sd, fit->viscous_sd, fit->rms
/// \endcode
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/isolation/friction.hpp>

namespace forcesense {

/// \brief One sample of a free-motion log (no contact): joint positions, velocities,
/// accelerations and the joint torques read, bias removed.
/// \tparam N number of joints
template <int N>
struct FrictionLogSample {
  using JointVector = Eigen::Matrix<double, N, 1>;  ///< one value per joint

  JointVector q = JointVector::Zero();    ///< joint positions [rad]
  JointVector qd = JointVector::Zero();   ///< joint velocities [rad/s]
  JointVector qdd = JointVector::Zero();  ///< joint accelerations [rad/s²]
  JointVector tau = JointVector::Zero();  ///< joint torques read, holding convention [N·m]
};

/// \brief The refusal limits of `identify_friction`.
struct FrictionFitOptions {
  /// A sample moves in a direction when |q̇| > this many smoothing velocities.
  double moving = 3.0;
  /// Each direction needs at least this fraction of the samples (and at least 3).
  double min_fraction_per_direction = 0.05;
  /// The speeds |q̇| of the moving samples need a standard deviation of at least this fraction
  /// of their mean.
  double min_speed_spread = 0.1;
  /// Largest accepted condition number of the column-scaled regressors [tanh(q̇/v_s), q̇].
  double max_condition = 100.0;
};

/// \brief Identified friction with its uncertainties.
/// \tparam N number of joints
template <int N>
struct FrictionFit {
  using JointVector = Eigen::Matrix<double, N, 1>;  ///< one value per joint

  JointFriction<N> model;                        ///< the estimates (and the given v_s)
  JointVector coulomb_sd = JointVector::Zero();  ///< standard deviation of F_c [N·m]
  JointVector viscous_sd = JointVector::Zero();  ///< standard deviation of F_v [N·m·s/rad]
  JointVector rms = JointVector::Zero();         ///< residual RMS after the fit [N·m]
  JointVector noise = JointVector::Zero();  ///< estimated torque noise s_i = sqrt(RSS/(K-2)) [N·m]
  JointVector condition = JointVector::Zero();  ///< of the scaled regressors, per joint
  int samples = 0;                              ///< K, the log's length
};

/// \brief Coulomb and viscous friction of every joint from a free-motion log (see the file
/// comment for the model, the noise estimate and the refusals).
/// \param[in] chain    the chain (its mount sets gravity, its tool carries the payload)
/// \param[in] log      K >= 10 samples of free motion, torques bias-corrected
/// \param[in] v_smooth smoothing velocity of each joint's sign [rad/s], finite and > 0
/// \param[in] payload  the payload held during the log (mass, CoG, inertia)
/// \param[in] options  refusal limits
/// \return the fit, or an error: `invalid_argument` (v_s), `too_few_samples`, `not_finite`
///         (naming the sample), `degenerate` (naming the joint: one direction only, or constant
///         speed) or `ill_conditioned`
template <class ChainT>
Expected<FrictionFit<ChainT::dof>> identify_friction(
    const ChainT& chain,
    std::span<const FrictionLogSample<ChainT::dof>> log,
    const typename ChainT::JointVector& v_smooth,
    const Payload& payload = {},
    const FrictionFitOptions& options = {}) {
  constexpr int n = ChainT::dof;
  const auto K = static_cast<Eigen::Index>(log.size());
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v_smooth(i)) || !(v_smooth(i) > 0.0)) {
      return make_error(Errc::invalid_argument,
                        "friction fit: v_smooth of joint " + std::to_string(i + 1) +
                            " must be finite and > 0 [rad/s] (about the velocity noise level)");
    }
  }
  if (K < 10) {
    return make_error(Errc::too_few_samples,
                      "friction fit: " + std::to_string(K) +
                          " log samples; log at least 10 (in practice hundreds, moving each "
                          "joint both ways at several speeds)");
  }
  if (!std::isfinite(payload.mass) || payload.mass < 0.0 || !payload.cog_tool.allFinite() ||
      !payload.inertia_cog.allFinite()) {
    return make_error(Errc::invalid_argument,
                      "friction fit: the payload's mass must be finite and >= 0 and its CoG "
                      "and inertia finite");
  }
  // The residual of every sample after the rigid-body model.
  Eigen::MatrixXd r(K, n);
  ChainState<ChainT> state(chain);
  for (Eigen::Index k = 0; k < K; ++k) {
    const auto& s = log[static_cast<std::size_t>(k)];
    if (!s.q.allFinite() || !s.qd.allFinite() || !s.qdd.allFinite() || !s.tau.allFinite()) {
      return make_error(Errc::not_finite, "friction fit: log sample " + std::to_string(k) +
                                              " holds NaN or Inf; drop it from the log");
    }
    typename ChainT::JointVector tau_model;
    if (!state.update(s.q) ||
        !inverse_dynamics(state, s.qd, s.qdd, chain.gravity_base(), payload, tau_model)) {
      return make_error(Errc::not_finite, "friction fit: the rigid-body model of log sample " +
                                              std::to_string(k) + " is not finite");
    }
    r.row(k) = (s.tau - tau_model).transpose();
  }
  FrictionFit<n> fit;
  fit.samples = static_cast<int>(K);
  fit.model.v_smooth = v_smooth;
  const auto min_per_direction = static_cast<Eigen::Index>(
      std::max(3.0, std::ceil(options.min_fraction_per_direction * static_cast<double>(K))));
  for (int i = 0; i < n; ++i) {
    const std::string joint = "friction fit: joint " + std::to_string(i + 1);
    const double moving = options.moving * v_smooth(i);
    Eigen::Index up = 0;
    Eigen::Index down = 0;
    double sum = 0.0;
    double sum2 = 0.0;
    Eigen::MatrixXd A(K, 2);
    for (Eigen::Index k = 0; k < K; ++k) {
      const double qd = log[static_cast<std::size_t>(k)].qd(i);
      A(k, 0) = std::tanh(qd / v_smooth(i));
      A(k, 1) = qd;
      if (std::abs(qd) > moving) {
        (qd > 0.0 ? up : down) += 1;
        sum += std::abs(qd);
        sum2 += qd * qd;
      }
    }
    if (up < min_per_direction || down < min_per_direction) {
      return make_error(Errc::degenerate,
                        joint + " moves in one direction only (" + std::to_string(up) +
                            " samples with qd > " + std::to_string(moving) + " rad/s, " +
                            std::to_string(down) + " below -" + std::to_string(moving) + "; need " +
                            std::to_string(min_per_direction) +
                            " each): its Coulomb friction cannot be told from a torque offset; "
                            "log motion in both directions");
    }
    const auto moving_count = static_cast<double>(up + down);
    const double mean = sum / moving_count;
    const double spread = std::sqrt(std::max(0.0, sum2 / moving_count - mean * mean)) / mean;
    if (spread < options.min_speed_spread) {
      return make_error(Errc::degenerate,
                        joint + ": its speed |qd| is nearly constant (standard deviation " +
                            std::to_string(100.0 * spread) + " % of the mean " +
                            std::to_string(mean) +
                            " rad/s): Coulomb and viscous friction cannot be separated; log "
                            "several speeds, slow ones included");
    }
    const detail::LeastSquares ls = detail::least_squares(A, Eigen::VectorXd(r.col(i)));
    fit.condition(i) = ls.condition;
    if (!(ls.condition <= options.max_condition)) {
      return make_error(Errc::ill_conditioned,
                        joint +
                            ": the regressors tanh(qd/v_s) and qd are nearly dependent "
                            "(condition " +
                            std::to_string(ls.condition) +
                            "); log a wider range of speeds in both directions");
    }
    const double s2 = ls.rss / static_cast<double>(K - 2);
    fit.model.coulomb(i) = ls.x(0);
    fit.model.viscous(i) = ls.x(1);
    fit.coulomb_sd(i) = std::sqrt(s2 * ls.cov_factor(0, 0));
    fit.viscous_sd(i) = std::sqrt(s2 * ls.cov_factor(1, 1));
    fit.rms(i) = std::sqrt(ls.rss / static_cast<double>(K));
    fit.noise(i) = std::sqrt(s2);
  }
  return fit;
}

}  // namespace forcesense
