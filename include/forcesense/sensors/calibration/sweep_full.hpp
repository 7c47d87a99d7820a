/// \file
/// \brief `offset_from_full_sweep`: the offset of a joint torque sensor from a full-turn gravity
/// sweep of its joint, by centring the gravity sinusoid (sensors/calibration/sweep.hpp holds the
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
  Eigen::VectorXd x;
  Eigen::VectorXd y;
  detail::sweep_series(q, counts, joint, x, y);
  const Eigen::Index n = x.size();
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
                          detail::format_number<4>(units::to_deg(r.coverage)) +
                          " deg; the sinusoid cannot be fitted (condition number " +
                          detail::format_number<4>(ls.condition) + ")");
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
                 detail::format_number<4>(units::to_deg(r.coverage)) + " deg < " +
                 detail::format_number<4>(units::to_deg(options.full_turn)) +
                 " deg: too short to trust for the full-turn method (it rests on the sinusoid "
                 "model alone); sweep a full turn, or use offset_from_extremum or "
                 "fit_joint_gains_offsets. ";
  }
  if (!precise) {
    r.message += "joint " + std::to_string(joint) + ": offset uncertain by " +
                 detail::format_number<4>(r.offset_std) + " N m (1 sigma) > tolerance " +
                 detail::format_number<4>(options.offset_tolerance) +
                 " / 3; sweep more samples or slower";
  }
  return r;
}

}  // namespace forcesense
