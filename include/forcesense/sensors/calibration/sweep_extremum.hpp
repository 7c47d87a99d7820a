/// \file
/// \brief `offset_from_extremum`: the offset of a joint torque sensor whose joint cannot turn
/// fully, from the extremum of a partial gravity sweep (sensors/calibration/sweep.hpp holds the
/// options, the result and the checks).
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
#include <forcesense/sensors/calibration/sweep.hpp>

namespace forcesense {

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
  Eigen::VectorXd x;
  Eigen::VectorXd y;
  detail::sweep_series(q, counts, joint, x, y);
  const Eigen::Index n = x.size();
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
                          detail::format_number<4>(units::to_deg(lo)) + ", " +
                          detail::format_number<4>(units::to_deg(hi)) +
                          "] deg; sweep through the angle where the joint's gravity torque "
                          "peaks, at least " +
                          detail::format_number<4>(units::to_deg(we)) +
                          " deg beyond it on both sides");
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
    return make_error(Errc::degenerate,
                      std::string(what) + ": joint " + std::to_string(joint) + ": the sweep [" +
                          detail::format_number<4>(units::to_deg(lo)) + ", " +
                          detail::format_number<4>(units::to_deg(hi)) +
                          "] deg does not reach 90 deg from "
                          "the extremum at " +
                          detail::format_number<4>(units::to_deg(q_ext)) + " deg (+-" +
                          detail::format_number<4>(units::to_deg(wz)) + " deg)");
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
                 detail::format_number<4>(r.slope_ratio) +
                 " x the amplitude (1 for a gravity sinusoid): the counts are not one cycle per "
                 "turn here (contact, cable, wrong extremum?). ";
  }
  if (!extreme_ok) {
    r.message += "joint " + std::to_string(joint) + ": the slope at q_zero (" +
                 detail::format_number<4>(std::abs(slope)) +
                 " counts/rad) is not the sweep's largest (" + detail::format_number<4>(max_slope) +
                 "). ";
  }
  if (!precise) {
    r.message += "joint " + std::to_string(joint) + ": offset uncertain by " +
                 detail::format_number<4>(r.offset_std) + " N m (1 sigma) > tolerance " +
                 detail::format_number<4>(options.offset_tolerance) + " / 3; sweep more samples";
  }
  return r;
}

}  // namespace forcesense
