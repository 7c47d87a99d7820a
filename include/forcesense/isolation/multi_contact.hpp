/// \file
/// \brief Several contacts at once from one wrist wrench: the force magnitudes at `Count` known
/// contact points along known directions (the Barrett hand's fingertips), with a solvability
/// check, and the two-fingertip torque balance used to align a hand to a surface.
///
/// Thesis eq. 5-27: with `Count` point contacts of known position `r_k` and force direction
/// `u_k` (sensor frame, moments taken as zero: rounded fingertips), the wrist reads
/// `[f; n] = sum_k f_k [u_k; r_k x u_k] = M f`, a 6 x Count map. The magnitudes are its
/// weighted least-squares solution (the noise budget per wrench component weights the rows);
/// they can be told apart only when `M` has full column rank and is well conditioned, which
/// the result reports (rank, condition number of the scaled normal matrix, `near_singular`),
/// as `estimate_wrench` does (isolation/wrench_estimate.hpp, the same solver). The wrench the
/// contacts do not explain, `w - M f`, and its weighted square sum (chi-square with 6 - Count
/// degrees of freedom when the model holds) say whether the reading is these contacts at all.
///
/// Thesis eq. 6-11 (cabinet demo, shared/data/thesis/cabinet_demo.md step 2): with fingertip 3
/// centred on the sensor's y axis (r_3x = 0) and fingertips 1 and 2 symmetric (r_2x = -r_1x),
/// each pushing on a face along the sensor z axis with forces f_1z and f_2z (the forces the
/// fingertips apply to the face; the tool feels their opposite), the moment about the sensor y
/// axis is `n_y = r_1x (f_1z - f_2z)`: zero when the hand is square to the face, so it is the
/// alignment signal (delta_gamma = -K n_y).
///
/// Everything here is per cycle: noexcept, no allocation, fixed sizes.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>

namespace forcesense {

/// \brief `Count` known point contacts on the tool, in the sensor frame.
/// \tparam Count number of contacts, 1..6
template <int Count>
struct ContactSet {
  static_assert(Count >= 1 && Count <= 6, "ContactSet: 1 to 6 contacts (one wrench has 6 parts)");
  std::array<Vector3, Count> point{};      ///< r_k, sensor frame [m]
  std::array<Vector3, Count> direction{};  ///< u_k, unit direction of the force on the tool
                                           ///< (e.g. minus the fingertip's outward normal)
};

/// \brief Force magnitudes at known contacts, with their uncertainty and solvability.
///
/// Invariant: when `health` is not ok, every number is NaN and `rank` is 0. When
/// `near_singular` (the magnitudes cannot be told apart), `magnitude` is the damped solution
/// and must not be acted on as separate forces; `trusted()` is false.
/// \tparam Count number of contacts
template <int Count>
struct [[nodiscard]] ContactForces {
  /// f_k along u_k [N] (negative: the contact pulls)
  Eigen::Matrix<double, Count, 1> magnitude =
      Eigen::Matrix<double, Count, 1>::Constant(std::numeric_limits<double>::quiet_NaN());
  /// covariance of `magnitude` from the noise budget [N^2]
  Eigen::Matrix<double, Count, Count> covariance =
      Eigen::Matrix<double, Count, Count>::Constant(std::numeric_limits<double>::quiet_NaN());
  /// w - M f, [f; n] order [N, N·m]: the part of the reading the contacts do not explain
  Vector6 unexplained = Vector6::Constant(std::numeric_limits<double>::quiet_NaN());
  double chi_square = std::numeric_limits<double>::quiet_NaN();  ///< sum (unexplained / sd)^2
  double condition = std::numeric_limits<double>::quiet_NaN();   ///< scaled normal matrix
  int rank = 0;                                                  ///< of the 6 x Count map
  bool near_singular = false;  ///< rank short or condition above the limit
  HealthFlags health{};        ///< fault on invalid input

  /// \brief True when the input was valid.
  [[nodiscard]] bool ok() const noexcept { return health.ok(); }

  /// \brief True when the input was valid and the magnitudes can be told apart.
  [[nodiscard]] bool trusted() const noexcept { return health.ok() && !near_singular; }
};

/// \brief The 6 x Count map of eq. 5-27: column k is `[u_k; r_k x u_k]` ([f; n] order).
/// \param[in] contacts the contact points and force directions, sensor frame
/// \return the map [-, m]
/// \note Real-time: noexcept, no allocation.
template <int Count>
[[nodiscard]] Eigen::Matrix<double, 6, Count> contact_force_map(
    const ContactSet<Count>& contacts) noexcept {
  Eigen::Matrix<double, 6, Count> M;
  for (int k = 0; k < Count; ++k) {
    const auto i = static_cast<std::size_t>(k);
    M.col(k).template head<3>() = contacts.direction[i];
    M.col(k).template tail<3>() = contacts.point[i].cross(contacts.direction[i]);
  }
  return M;
}

/// \brief Force magnitudes at `Count` known contacts from one wrist wrench (eq. 5-27).
///
/// Faults (all NaN, see `ContactForces`): `not_finite` when the wrench holds NaN/Inf;
/// `invalid_input` when a point is not finite, a direction is not a unit vector (|u| within
/// 1e-6 of 1), the noise budget is not finite and > 0, or an option is out of its domain
/// (`options.part` is ignored). Magnitudes that cannot be told apart (two contacts on one line
/// of action, more unknowns than independent wrench parts) are flagged `near_singular`, never NaN.
/// \param[in] w_sensor    the isolated wrist wrench: force [N] and moment about the sensor
///                        origin [N·m], sensor frame
/// \param[in] contacts    the contact points and force directions, sensor frame
/// \param[in] noise_sd_fn noise or model-error budget per wrench component, [fx fy fz nx ny nz]
///                        [N, N·m], each > 0 and finite
/// \param[in] options     the solver's tuning (as `estimate_wrench`)
/// \return the magnitudes, their covariance, the unexplained wrench and the solvability
/// \note Real-time: noexcept, no allocation.
template <int Count>
[[nodiscard]] ContactForces<Count> contact_forces(
    const Wrench& w_sensor,
    const ContactSet<Count>& contacts,
    const Vector6& noise_sd_fn,
    const WrenchEstimateOptions& options = {}) noexcept {
  ContactForces<Count> out;
  if (!w_sensor.all_finite()) {
    out.health.set(HealthFlag::not_finite);
    return out;
  }
  bool valid = detail::options_valid(options);
  for (std::size_t k = 0; k < static_cast<std::size_t>(Count); ++k) {
    valid = valid && contacts.point[k].allFinite() &&
            std::abs(contacts.direction[k].norm() - 1.0) <= 1e-6;
  }
  for (int i = 0; i < 6; ++i) {
    valid = valid && noise_sd_fn(i) > 0.0 && std::isfinite(noise_sd_fn(i)) &&
            std::isfinite(1.0 / (noise_sd_fn(i) * noise_sd_fn(i)));
  }
  if (!valid) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  const Eigen::Matrix<double, 6, Count> M = contact_force_map(contacts);
  const Vector6 w = w_sensor.to_vector_fn();
  const Vector6 weight = noise_sd_fn.cwiseInverse().cwiseAbs2();
  WrenchEstimate scratch;
  const detail::SolveInfo info = detail::normal_solve<Count>(M, w, weight, options, scratch);
  const Vector6 x = scratch.wrench.to_vector_fn();
  out.magnitude = x.template head<Count>();
  out.covariance = scratch.covariance.template topLeftCorner<Count, Count>();
  out.unexplained = w - M * out.magnitude;
  out.chi_square = out.unexplained.cwiseQuotient(noise_sd_fn).squaredNorm();
  out.condition = info.condition;
  out.rank = info.rank;
  out.near_singular = info.near_singular;
  if (!std::isfinite(out.magnitude.sum() + out.covariance.sum() + out.chi_square)) {
    out = ContactForces<Count>{};
    out.health.set(HealthFlag::not_finite);
  }
  return out;
}

/// \brief The two-fingertip torque balance of eq. 6-11: `n_y = r_1x (f_1z - f_2z)`.
/// \param[in] r1x x coordinate of fingertip 1 in the sensor frame (fingertip 2 at -r1x) [m]
/// \param[in] f1z force fingertip 1 applies to the face, along sensor z [N]
/// \param[in] f2z force fingertip 2 applies to the face, along sensor z [N]
/// \return the moment about the sensor y axis the wrist reads [N·m]
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] constexpr double two_fingertip_moment(double r1x, double f1z, double f2z) noexcept {
  return r1x * (f1z - f2z);
}

/// \brief The alignment signal of eq. 6-11 read back: the fingertip force difference
/// `f_1z - f_2z = n_y / r_1x` from the wrist's moment about its y axis.
///
/// Faults (NaN and not ok): `not_finite` when `w_sensor` holds NaN/Inf; `invalid_input` when
/// `r1x` is not finite or |r1x| < 1e-4 m (the fingertips too close to the axis to tell the
/// forces apart).
/// \param[in] w_sensor the isolated wrist wrench, sensor frame [N, N·m]
/// \param[in] r1x      x coordinate of fingertip 1 in the sensor frame [m]
/// \return f_1z - f_2z [N] with its health
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline Isolated<Eigen::Matrix<double, 1, 1>> fingertip_force_difference(
    const Wrench& w_sensor, double r1x) noexcept {
  Isolated<Eigen::Matrix<double, 1, 1>> out;
  if (!w_sensor.all_finite()) {
    out.health.set(HealthFlag::not_finite);
    return out;
  }
  if (!std::isfinite(r1x) || !(std::abs(r1x) >= 1e-4)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  out.value(0) = w_sensor.torque.y() / r1x;
  return out;
}

}  // namespace forcesense
