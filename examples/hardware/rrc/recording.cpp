#include "rrc/recording.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>

namespace forcesense::hardware::rrc {

namespace {
using Arm = Chain<robots::RrcK1207i>;
static_assert(Arm::dof == joints, "the feed carries one angle and one count per joint");

bool listed(const std::vector<std::uint32_t>& v, std::uint32_t s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}
}  // namespace

JointVector thesis_thresholds() noexcept {
  // Thesis Table 6-4; joint 7 was not used.
  JointVector t;
  for (std::size_t j = 0; j < 6; ++j) {
    t(static_cast<Eigen::Index>(j)) =
        units::from_inlbf(robots::RrcK1207iThesis::table_6_4[j].threshold_inlbf);
  }
  t(6) = std::numeric_limits<double>::infinity();
  return t;
}

void recording_pose(double t, JointVector& q, JointVector& tau) noexcept {
  // About the calibration pose of joints 2, 4, 6 (thesis §6: [0, 90, 0, -90, 0, 0, 0] deg):
  // joints 1, 2 and 4 swing 10 degrees with a 12 s period (slow: quasi-static).
  JointVector q0;
  q0 << 0.0, 90.0, 0.0, -90.0, 0.0, 0.0, 0.0;
  const double s = std::sin(2.0 * std::numbers::pi * t / 12.0);
  JointVector swing;
  swing << 10.0, 10.0, 0.0, -10.0, 0.0, 0.0, 0.0;
  q = (q0 + s * swing).unaryExpr([](double a) { return units::from_deg(a); });
  const JointTorqueSensors<Arm> sensors;
  ChainState<Arm> state{Arm{}};
  if (!state.update(q)) {
    tau.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  tau = sensors.internal(state, Payload{});
}

Status write_recording(std::FILE* out, const RecordingOptions& o) {
  if (!(o.rate > 0.0) || !(o.duration > 0.0) || !std::isfinite(o.rate * o.duration)) {
    return make_error(Errc::invalid_argument, "recording: rate and duration must be > 0");
  }
  const JointTorqueCalibration<joints> cal = thesis_calibration();
  JointVector sigma = thesis_thresholds() / 10.0;
  sigma(6) = units::from_inlbf(1.0);  // joint 7 has no threshold: a small noise of its own
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const JointTorqueSensors<Arm> sensors;
  ChainState<Arm> state{Arm{}};
  std::fprintf(out,
               "# forcesense-rrc-telemetry v1\n"
               "# seq t[s] q1..q7[rad] c1..c7[counts]; simulated RRC K1207i, gravity model + "
               "thesis Table 6-1 calibration + noise, push %.1f N on link %d at t = %.2f..%.2f s\n",
               o.push_force.norm(), o.push_body, o.push_start, o.push_end);
  const auto n = static_cast<std::uint32_t>(std::floor(o.duration * o.rate));
  std::array<char, max_line_length + 2> text{};
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t seq = k + 1;
    const double t = static_cast<double>(k) / o.rate;
    TelemetryLine line;
    JointVector tau;
    recording_pose(t, line.q, tau);
    if (t >= o.push_start && t < o.push_end && state.update(line.q)) {
      tau += sensors.contact_map(state, o.push_body, o.push_point) * o.push_force;
    }
    for (Eigen::Index j = 0; j < joints; ++j) {
      tau(j) += sigma(j) * unit(rng);
      line.counts(j) = std::round((tau(j) - cal.offset(j)) / cal.gain(j));
    }
    line.sequence = seq;
    line.stamp = t;
    if (listed(o.drop, seq)) {
      continue;
    }
    if (listed(o.garble, seq)) {
      // 16 fields, the fifth not a number: a bridge that wrote a word into an angle.
      std::fprintf(out, "%u %.6f 0 0 oops 0 0 0 0 0 0 0 0 0 0 0\n", static_cast<unsigned>(seq), t);
      continue;
    }
    const std::size_t len = format_line(line, text);
    if (len == 0 || std::fwrite(text.data(), 1, len, out) != len) {
      return make_error(Errc::io_error, "recording: could not write line " + std::to_string(seq));
    }
  }
  if (std::fflush(out) != 0) {
    return make_error(Errc::io_error, "recording: could not flush the output");
  }
  return {};
}

}  // namespace forcesense::hardware::rrc
