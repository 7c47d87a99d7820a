/// \file
/// \brief `JointTorqueCalibration`, the gains and offsets every joint calibration method
/// returns, the conventions and trust criteria they share, and their input checks.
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
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>

namespace forcesense {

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

namespace detail {

/// Checks a series of joint vectors: at least `needed` samples, every one finite.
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

}  // namespace detail

}  // namespace forcesense
