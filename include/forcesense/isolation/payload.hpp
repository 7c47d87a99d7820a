/// \file
/// \brief Payload identification for any `ForceSensor` policy: mass and CoG (and, for a six-axis
/// sensor, its force and torque bias) from K >= 3 static samples, with honest uncertainties. The
/// poses for those samples: isolation/pose_proposal.hpp. Setup code (allocates, returns
/// `Expected`).
///
/// The structure used (thesis 5.5.2, eqs. 5-8 to 5-10). A weight is a force at its CoG and a
/// policy's `contact_map` is affine in the point, so the payload's part of `internal(state,
/// payload)` is linear in `theta = [m, m c_x, m c_y, m c_z]` (c the CoG in the tool frame):
///   `internal(state, {m, c}) = internal(state, {}) + Phi(state) theta`,
/// with `Phi`'s columns read from the policy itself: `internal({1, 0}) - internal({})` and
/// `internal({1, e_j}) - internal({1, 0})`. Stacking K static samples
/// `y_k = measured_k - internal(state_k, {}) = Phi_k theta + b + e_k` gives one linear least
/// squares problem for the wrist sensor (with `b`, the six bias components, estimated
/// jointly: [m, m c, F_bias, T_bias]) and for the joint torque sensors (bias optional) alike.
///
/// Noise is estimated from the data, never assumed: the rows are split into groups of one unit
/// (force and torque rows of a six-axis sensor; one group for every other policy), each group's
/// variance is estimated from its residuals with the leverage correction (unbiased for linear
/// least squares), and the solve is repeated with those weights. The reported covariance is
/// `(A^T W A)^-1` of the final weights; the CoG's follows by the delta method.
///
/// Measured (tests/isolation/payload_montecarlo_test.cpp, 1000 trials, fixed seed, proposed
/// poses): Schunk LWA3 + ATI Gamma SI-130-10, 1.0 kg, 6 poses, noise 0.05 N / 0.002 N·m per
/// averaged sample, bias estimated: mass within 0.5 % in 98.0 % of trials, CoG within 1 mm in
/// 99.1 %; RRC K1207i joint torques, 5 kg, 10 poses, 0.2 N·m per joint: mass within 1 % and CoG
/// within 5 mm in 100 %. Reported sigmas: |error| < 2 sigma in 91.7-94.6 % (wrist, all 10
/// parameters) and 95.1-96.1 % (joints) of trials.
///
/// \code
///   const auto poses = forcesense::propose_poses(wrist, arm, candidates, 6);   // setup
///   // ... move to each pose, average a still window into samples[k], update states[k] ...
///   const auto est = forcesense::identify_payload(wrist, states, samples);
///   if (!est) { std::puts(est.error().message.c_str()); }
///   else { payload = est->payload; }   // est->mass_sd, est->cog_sd, est->condition
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Options of `identify_payload` and `propose_poses`.
struct PayloadOptions {
  /// Estimate the sensor's bias (one offset per component) with the payload. -1: the policy's
  /// default (yes for a six-axis sensor, no for every other policy); 0 no; 1 yes.
  int estimate_bias = -1;
  /// Above this condition number (of the column-scaled, weighted regressor) the result is refused
  /// as `ill_conditioned`; above 1e8 as `degenerate`.
  double max_condition = 1e4;
};

/// \brief An identified payload with its uncertainties.
/// \tparam M the policy's `Measurement` type
template <class M>
struct PayloadEstimate {
  Payload payload;                   ///< mass [kg] and CoG in the tool frame [m]
  double mass_sd = 0.0;              ///< standard deviation of the mass [kg]
  Vector3 cog_sd = Vector3::Zero();  ///< standard deviations of the CoG [m] (delta method)
  bool bias_estimated = false;       ///< true when `bias` was estimated
  M bias = M::Zero();                ///< sensor bias [policy units]; zero when not estimated
  M bias_sd = M::Zero();             ///< its standard deviations; zero when not estimated
  M noise = M::Zero();  ///< noise of one sample of each component, estimated from the residuals
  M residual_rms = M::Zero();  ///< RMS over the samples of each component's residual
  double condition = 0.0;      ///< condition number of the column-scaled, weighted regressor
  int samples = 0;             ///< static samples used
  /// Covariance of [m, m c_x, m c_y, m c_z, bias...] (4 or 4 + size parameters).
  Eigen::MatrixXd covariance;
};

namespace detail {

/// The payload regressor of one state: `internal(state, {m, c}) = base + Phi [m; m c]`.
template <class S, class State>
Eigen::Matrix<double, S::size, 4> payload_regressor(const S& sensor,
                                                    const State& state,
                                                    typename S::Measurement& base) noexcept {
  Eigen::Matrix<double, S::size, 4> Phi;
  base = sensor.internal(state, Payload{});
  const typename S::Measurement unit = sensor.internal(state, Payload{1.0, Vector3::Zero()});
  Phi.col(0) = unit - base;
  for (int j = 0; j < 3; ++j) {
    Phi.col(1 + j) = sensor.internal(state, Payload{1.0, Vector3::Unit(j)}) - unit;
  }
  return Phi;
}

/// Unit group of component `i`: force rows 0, torque rows 1 for a six-axis sensor; 0 otherwise.
template <class S, class State>
constexpr int payload_group(Eigen::Index i) noexcept {
  if constexpr (SixAxisSensor<S, State>) {
    return i < 3 ? 0 : 1;
  } else {
    return 0;
  }
}

template <class S, class State>
bool payload_bias_default(int option) noexcept {
  if (option >= 0) {
    return option != 0;
  }
  return SixAxisSensor<S, State>;
}

/// Names of the parameters, for messages.
template <class S, class State>
std::string payload_parameter_name(Eigen::Index j) {
  static constexpr const char* names[4] = {"mass", "mass*cog_x", "mass*cog_y", "mass*cog_z"};
  if (j < 4) {
    return names[j];
  }
  const Eigen::Index i = j - 4;
  if constexpr (SixAxisSensor<S, State>) {
    static constexpr const char* bias_names[6] = {"force bias x",  "force bias y",
                                                  "force bias z",  "torque bias x",
                                                  "torque bias y", "torque bias z"};
    return bias_names[i];
  } else {
    return "bias of component " + std::to_string(i);
  }
}

/// The parameters taking part in the weakest direction, for messages.
template <class S, class State>
std::string payload_weakest(const Eigen::VectorXd& v) {
  std::string s;
  const double vmax = v.cwiseAbs().maxCoeff();
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    if (std::abs(v(j)) >= 0.25 * vmax) {
      if (!s.empty()) {
        s += ", ";
      }
      s += payload_parameter_name<S, State>(j);
    }
  }
  return s;
}

/// Stacked regressor of K states: rows k*size + i, columns [theta, bias].
template <class S, class State>
void payload_rows(const S& sensor,
                  const State& state,
                  bool with_bias,
                  Eigen::Index k,
                  Eigen::MatrixXd& A,
                  typename S::Measurement& base) noexcept {
  constexpr Eigen::Index n = S::size;
  A.block(k * n, 0, n, 4) = payload_regressor(sensor, state, base);
  if (with_bias) {
    A.block(k * n, 4, n, n).setIdentity();
  }
}

}  // namespace detail

/// \brief Identifies the payload's mass and CoG (and, for a six-axis sensor, the sensor's bias)
/// from K >= 3 static samples of any `ForceSensor` policy.
///
/// Refuses, naming the reason: `invalid_argument` (different numbers of states and samples);
/// `too_few_samples` (K < 3, or too few rows left to estimate a group's noise); `not_finite` (a
/// sample fails `sensor.check()` or a state is invalid; the index is named); `degenerate` (the
/// poses do not excite the parameters, such as poses that differ only by a rotation about
/// gravity, or a sensor that does not see the payload; the parameters that cannot be told apart
/// are named); `ill_conditioned` (condition number above `options.max_condition`, or an estimate
/// or standard deviation beyond the double range: a parameter whose regressor column is tiny).
/// \param[in] sensor  the sensor policy (its `internal()` with no payload is the known part)
/// \param[in] states  chain state of each static pose (dim K)
/// \param[in] samples the sensor's reading in each pose, each averaged over a still window
/// \param[in] options bias estimation and the condition limit
/// \return the estimate with standard deviations, residual RMS and the condition number
/// \note Setup code: allocates. Thesis 5.5.2, eqs. 5-8 to 5-10.
template <class S, class State>

  requires ForceSensor<S, State> Expected<PayloadEstimate<typename S::Measurement>>
  identify_payload(const S& sensor,
                   std::span<const State> states,
                   std::span<const typename S::Sample> samples,
                   const PayloadOptions& options = {}) {
    using M = typename S::Measurement;
    constexpr Eigen::Index n = S::size;
    if (states.size() != samples.size()) {
      return make_error(Errc::invalid_argument,
                        "identify_payload: " + std::to_string(states.size()) + " states but " +
                            std::to_string(samples.size()) + " samples; give one state per sample");
    }
    const auto K = static_cast<Eigen::Index>(samples.size());
    if (K < 3) {
      return make_error(Errc::too_few_samples,
                        "identify_payload: " + std::to_string(K) +
                            " static samples; take at least 3 in different orientations "
                            "(propose_poses chooses them)");
    }
    const bool with_bias = detail::payload_bias_default<S, State>(options.estimate_bias);
    const Eigen::Index p = 4 + (with_bias ? n : 0);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(K * n, p);
    Eigen::VectorXd y(K * n);
    for (Eigen::Index k = 0; k < K; ++k) {
      const auto& sample = samples[static_cast<std::size_t>(k)];
      const auto& state = states[static_cast<std::size_t>(k)];
      const HealthFlags st = sensor.check(sample);
      if (!st.ok()) {
        return make_error(Errc::not_finite, "identify_payload: sample " + std::to_string(k) +
                                                " fails the sensor check (status bits " +
                                                std::to_string(st.bits) + ", component " +
                                                std::to_string(st.component) +
                                                "); retake it or leave it out");
      }
      if (!state.valid()) {
        return make_error(Errc::not_finite, "identify_payload: state " + std::to_string(k) +
                                                " is invalid (its joint vector was not finite)");
      }
      M base;
      detail::payload_rows(sensor, state, with_bias, k, A, base);
      y.segment(k * n, n) = sample.value - base;
    }
    if (!A.allFinite() || !y.allFinite()) {
      return make_error(Errc::not_finite, "identify_payload: the model or a sample is not finite");
    }
    if (A.leftCols(4).cwiseAbs().maxCoeff() == 0.0) {
      return make_error(Errc::degenerate,
                        "identify_payload: this sensor does not see the payload's weight in any "
                        "pose (its internal() does not depend on the payload)");
    }
    // The least squares scale columns to unit norm, so a payload parameter whose column is
    // negligible beside the others (poses that differ by a tiny angle) would look excited.
    const double column_max = A.leftCols(4).colwise().norm().maxCoeff();
    for (Eigen::Index j = 0; j < 4; ++j) {
      if (!(A.col(j).norm() > 1e-8 * column_max)) {
        return make_error(Errc::degenerate,
                          "identify_payload: the poses do not excite " +
                              detail::payload_parameter_name<S, State>(j) + " (its regressor is " +
                              detail::format_number<4>(A.col(j).norm()) + " against " +
                              detail::format_number<4>(column_max) +
                              "); use poses that turn the tool relative to gravity");
      }
    }
    // Row groups of one unit; their noise is estimated from the residuals.
    constexpr int groups = 2;
    std::array<double, groups> rows_in{};
    for (Eigen::Index i = 0; i < n; ++i) {
      rows_in[static_cast<std::size_t>(detail::payload_group<S, State>(i))] +=
          static_cast<double>(K);
    }
    Eigen::VectorXd w = Eigen::VectorXd::Ones(K * n);
    std::array<double, groups> var{};
    detail::LeastSquares ls;
    constexpr int passes = 3;
    for (int pass = 0; pass < passes; ++pass) {
      ls = detail::least_squares(A, y, w);
      if (!(ls.condition < 1e8)) {
        const std::string which = detail::payload_weakest<S, State>(ls.weakest);
        return make_error(Errc::degenerate,
                          "identify_payload: the poses do not excite the parameters: " + which +
                              " cannot be told apart (condition number " +
                              detail::format_number<4>(ls.condition) +
                              "); use poses that turn the tool relative to gravity (rotations "
                              "about the vertical alone do not count)");
      }
      std::array<double, groups> rss{};
      std::array<double, groups> lev{};
      double y_scale = 0.0;
      for (Eigen::Index r = 0; r < K * n; ++r) {
        const auto g = static_cast<std::size_t>(detail::payload_group<S, State>(r % n));
        rss[g] += ls.residual(r) * ls.residual(r);
        lev[g] += ls.leverage(r);
        y_scale = std::max(y_scale, std::abs(y(r)));
      }
      for (std::size_t g = 0; g < groups; ++g) {
        if (rows_in[g] == 0.0) {
          continue;
        }
        const double dof = rows_in[g] - lev[g];
        if (dof < 0.5) {
          return make_error(Errc::too_few_samples,
                            "identify_payload: " + std::to_string(K) +
                                " samples leave no residual to estimate the noise from; take more "
                                "poses");
        }
        // A floor keeps exact (noise-free) data from giving infinite weights.
        const double floor = 1e-15 * (y_scale + 1.0);
        var[g] = std::max(rss[g] / dof, floor * floor);
      }
      for (Eigen::Index r = 0; r < K * n; ++r) {
        w(r) = 1.0 / var[static_cast<std::size_t>(detail::payload_group<S, State>(r % n))];
      }
    }
    ls = detail::least_squares(A, y, w);
    if (ls.condition > options.max_condition) {
      return make_error(Errc::ill_conditioned,
                        "identify_payload: condition number " +
                            detail::format_number<4>(ls.condition) + " above the limit " +
                            detail::format_number<4>(options.max_condition) +
                            "; the weakest combination involves " +
                            detail::payload_weakest<S, State>(ls.weakest) +
                            ": add poses that change the tool's orientation relative to gravity");
    }
    PayloadEstimate<M> e;
    const double m = ls.x(0);
    if (!(std::abs(m) > 0.0)) {
      return make_error(Errc::degenerate,
                        "identify_payload: the estimated mass is zero, so the CoG is undefined; "
                        "is a payload held?");
    }
    const Vector3 h = ls.x.segment<3>(1);
    e.payload.mass = m;
    e.payload.cog_tool = h / m;
    e.covariance = ls.cov_factor;
    e.mass_sd = std::sqrt(ls.cov_factor(0, 0));
    Eigen::Matrix<double, 3, 4> J;
    J.col(0) = -e.payload.cog_tool / m;
    J.rightCols<3>() = Matrix3::Identity() / m;
    const Matrix3 cov_c = J * ls.cov_factor.topLeftCorner(4, 4) * J.transpose();
    e.cog_sd = cov_c.diagonal().cwiseMax(0.0).cwiseSqrt();
    e.bias_estimated = with_bias;
    if (with_bias) {
      e.bias = ls.x.tail(n);
      e.bias_sd = ls.cov_factor.diagonal().tail(n).cwiseMax(0.0).cwiseSqrt();
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      e.noise(i) = std::sqrt(var[static_cast<std::size_t>(detail::payload_group<S, State>(i))]);
      double s = 0.0;
      for (Eigen::Index k = 0; k < K; ++k) {
        s += ls.residual(k * n + i) * ls.residual(k * n + i);
      }
      e.residual_rms(i) = std::sqrt(s / static_cast<double>(K));
    }
    e.condition = ls.condition;
    e.samples = static_cast<int>(K);
    // Well conditioned after column scaling, yet a parameter whose regressor column is tiny
    // (poses with extreme joint values) has a variance, or a CoG from a vanishing mass, beyond
    // the double range: not an estimate.
    const bool finite = std::isfinite(e.payload.mass) && e.payload.cog_tool.allFinite() &&
                        std::isfinite(e.mass_sd) && e.cog_sd.allFinite() &&
                        e.covariance.allFinite() && e.bias.allFinite() && e.bias_sd.allFinite() &&
                        e.noise.allFinite() && e.residual_rms.allFinite();
    if (!finite) {
      Eigen::Index worst = 0;  // the parameter with the largest (or a non-finite) variance
      for (Eigen::Index j = 0; j < p; ++j) {
        const double vj = ls.cov_factor(j, j);
        if (!std::isfinite(vj) || vj > ls.cov_factor(worst, worst)) {
          worst = j;
          if (!std::isfinite(vj)) {
            break;
          }
        }
      }
      return make_error(Errc::ill_conditioned,
                        "identify_payload: the estimate or its uncertainty overflows (mass " +
                            detail::format_number<4>(m) + " kg); the poses barely excite " +
                            detail::payload_parameter_name<S, State>(worst) +
                            ": use ordinary poses that turn the tool relative to gravity");
    }
    return e;
  }

}  // namespace forcesense
