/// \file
/// \brief Offset of a joint torque sensor from a gravity sweep of its joint, what the two methods
/// share: their options, their result and the checks that the counts follow the gravity
/// sinusoid. The methods: sweep_full.hpp (a full turn, `offset_from_full_sweep`) and
/// sweep_extremum.hpp (the extremum of a partial sweep, `offset_from_extremum`). Conventions
/// and trust criteria: sensors/calibration/joint_torque.hpp.
///
/// Setup code: it may allocate and returns `Expected<...>` whose error message says what to
/// change.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/sensors/calibration/joint_torque.hpp>

namespace forcesense {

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
                            format_number<4>(units::to_deg(hi - lo)) +
                            " deg during the sweep of joint " + std::to_string(joint) +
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

template <class DerivedX, class DerivedY>
bool cal_local_fit(const Eigen::MatrixBase<DerivedX>& x,
                   const Eigen::MatrixBase<DerivedY>& y,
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
template <class DerivedX, class DerivedY>
CalSinusoidCheck cal_sinusoid_check(const Eigen::MatrixBase<DerivedX>& x,
                                    const Eigen::MatrixBase<DerivedY>& y,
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
                          "(amplitude " + format_number<4>(chk.amplitude) + " +- " +
                          format_number<4>(chk.amplitude_std) + " counts, noise " +
                          format_number<4>(r.noise_sd) +
                          " counts): is the sensor alive and the joint carrying the links "
                          "beyond it?");
  }
  passed = true;
  if (!(chk.amplitude >= options.min_amplitude_ratio * r.noise_sd)) {
    passed = false;
    r.message += name + "the gravity sinusoid's amplitude (" + format_number<4>(chk.amplitude) +
                 " counts) is only " + format_number<4>(chk.amplitude / r.noise_sd) +
                 " x the noise (need " + format_number<4>(options.min_amplitude_ratio) +
                 "): a weak or dead sensor, or a joint that carries little weight. ";
  }
  if (!(chk.residual_ratio <= chk.residual_limit) || chk.local_structure) {
    passed = false;
    r.message += name + "the counts deviate from the gravity sinusoid beyond the noise (" +
                 format_number<4>(r.noise_sd) + " counts): residual variance " +
                 format_number<4>(chk.residual_ratio) + " x the noise's, mean deviation up to " +
                 format_number<4>(chk.max_deviation) + " counts around " +
                 format_number<4>(units::to_deg(chk.q_max_deviation)) +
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
                                          format_number<4>(r.zero_torque_counts) +
                                          " zero-torque counts) is not finite; check the "
                                          "gain's units and the counts' range");
}

/// The swept joint's angles `x` [rad] and counts `y` over the sweep (joint 1..dof, checked).
template <int Dof>
void sweep_series(const std::vector<Eigen::Matrix<double, Dof, 1>>& q,
                  const std::vector<Eigen::Matrix<double, Dof, 1>>& counts,
                  int joint,
                  Eigen::VectorXd& x,
                  Eigen::VectorXd& y) {
  const auto i = static_cast<Eigen::Index>(joint - 1);
  const auto n = static_cast<Eigen::Index>(q.size());
  x.resize(n);
  y.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    x(k) = q[static_cast<std::size_t>(k)](i);
    y(k) = counts[static_cast<std::size_t>(k)](i);
  }
}

}  // namespace detail

}  // namespace forcesense
