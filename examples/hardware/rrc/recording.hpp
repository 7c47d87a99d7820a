/// \file
/// \brief The simulated RRC K1207i recording that `rrc_monitor` reads by default: a slow
/// quasi-static move about the thesis' calibration pose, joint torques from the library's
/// gravity model, turned into raw counts with the thesis' calibration (Table 6-1), with noise,
/// and one injected push on link 5.
///
/// Simulation choices (not robot data): the move, the noise (a tenth of each joint's
/// threshold of thesis Table 6-4, so free motion stays far below the thresholds after the
/// 10-sample mean), and the push (30 N along base y at 0.1 m along link 5's z axis, as in
/// examples/quickstart). Rate 50 Hz as in the thesis' demonstration.
#pragma once

#include <cstdint>
#include <cstdio>
#include <vector>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>

#include "rrc/telemetry.hpp"

namespace forcesense::hardware::rrc {

/// \brief Thesis Table 6-4 collision thresholds in SI (shared/data/thesis/
/// rrc_k1207i_thresholds.csv); joint 7 was not used (+Inf).
/// \return thresholds [N·m]
JointVector thesis_thresholds() noexcept;

/// \brief What to record.
struct RecordingOptions {
  double rate = 50.0;                            ///< samples per second [Hz]
  double duration = 12.0;                        ///< [s]
  std::uint32_t seed = 20261215;                 ///< noise seed
  double push_start = 6.0;                       ///< push begins [s]
  double push_end = 7.0;                         ///< push ends [s]
  Vector3 push_force = Vector3(0.0, 30.0, 0.0);  ///< [N], base axes
  int push_body = 5;                             ///< link pushed
  Vector3 push_point = Vector3(0.0, 0.0, 0.1);   ///< [m], in that link's frame
  std::vector<std::uint32_t> drop;               ///< sequence numbers left out (a lost sample)
  std::vector<std::uint32_t> garble;             ///< sequence numbers written as a malformed line
};

/// \brief The sample at time `t` without noise and push: the angles and holding torques.
/// \param[in]  t   [s]
/// \param[out] q   joint angles [rad]
/// \param[out] tau gravity holding torques [N·m]
void recording_pose(double t, JointVector& q, JointVector& tau) noexcept;

/// \brief Writes the recording in the feed format (rrc/telemetry.hpp), with a header comment.
/// \param[in] out     destination
/// \param[in] options what to record
/// \return success, or `invalid_argument` / `io_error`
Status write_recording(std::FILE* out, const RecordingOptions& options);

}  // namespace forcesense::hardware::rrc
