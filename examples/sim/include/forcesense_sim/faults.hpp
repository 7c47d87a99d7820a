/// \file
/// \brief Injected sensor faults with their ground truth, and the one per-sample injector that
/// both simulated sensors use: the joint torque counts of the RRC K1207i (sensor.hpp,
/// `inject_faults` on a recorded stream) and the ATI Gamma wrench of the cabinet rig (applied
/// cycle by cycle in the closed loop).
///
/// Each fault acts over [start, end) on one channel (dropout and late: the whole sample):
/// - dropout: samples are lost (their sequence numbers are skipped);
/// - nan: the channel reads NaN;
/// - spike: one sample (the first of the window) jumps by `value`;
/// - stuck: the channel repeats the value it had at `start`;
/// - saturation: the channel reads its rail (sign of `value`);
/// - bias_drift: the channel's offset grows by `value` per second from `start`;
/// - late: the samples are delivered `value` seconds after their time (a transport latency
///   step; later samples may overtake them).
/// Values that a fault pushes past a rail read the rail (the converter clamps).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace forcesense::sim {

/// \brief Kinds of injected sensor faults.
enum class FaultKind { dropout, nan, spike, stuck, saturation, bias_drift, late };

/// \brief Number of fault kinds.
inline constexpr int fault_kind_count = 7;

/// \brief Name of a fault kind.
constexpr std::string_view to_string(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::dropout:
      return "dropout";
    case FaultKind::nan:
      return "nan";
    case FaultKind::spike:
      return "spike";
    case FaultKind::stuck:
      return "stuck";
    case FaultKind::saturation:
      return "saturation";
    case FaultKind::bias_drift:
      return "bias_drift";
    case FaultKind::late:
      return "late";
  }
  return "unknown";
}

/// \brief One injected fault (ground truth).
struct Fault {
  FaultKind kind = FaultKind::nan;  ///< what
  double start_s = 0.0;             ///< first affected time [s]
  double end_s = 0.0;               ///< end (exclusive) [s]
  int joint = 1;                    ///< affected channel, 1-based (a joint or a wrench axis)
  double value = 0.0;  ///< spike size, rail sign, drift per second [channel units] or delay [s]
};

/// \brief What a fault did to one sample.
struct FaultEffect {
  bool drop = false;   ///< the sample is lost
  double delay = 0.0;  ///< it is delivered this long after its time [s]
  int fault = -1;      ///< index of the fault that altered it, or -1
};

/// \brief Applies a list of faults to the samples of one stream, one sample at a time, in time
/// order (a stuck channel remembers its value, a spike fires once).
/// \tparam V the channel vector (fixed-size Eigen column)
template <class V>
class FaultInjector {
 public:
  /// \brief An injector for `faults`, with the channels' rails.
  /// \param[in] faults the faults (ground truth)
  /// \param[in] rail   per channel, the largest magnitude the sensor can report (> 0)
  FaultInjector(std::vector<Fault> faults, const V& rail)
      : faults_(std::move(faults)),
        rail_(rail),
        stuck_(faults_.size(), std::numeric_limits<double>::quiet_NaN()),
        spiked_(faults_.size(), false) {}

  /// \brief The faults.
  [[nodiscard]] const std::vector<Fault>& faults() const noexcept { return faults_; }

  /// \brief Alters `value`, the sample taken at `stamp`, by the faults active then.
  /// \param[in]     stamp time of the sample [s]
  /// \param[in,out] value its channels
  /// \return whether it is lost or late, and which fault altered it
  FaultEffect apply(double stamp, V& value) {
    FaultEffect e;
    for (std::size_t f = 0; f < faults_.size(); ++f) {
      const Fault& F = faults_[f];
      if (stamp < F.start_s || stamp >= F.end_s) {
        continue;
      }
      // `fault` marks the samples the fault altered (a spike: one sample).
      if (F.kind != FaultKind::spike || !spiked_[f]) {
        e.fault = static_cast<int>(f);
      }
      const auto j = static_cast<Eigen::Index>(F.joint - 1);
      const double rail = rail_(j);
      switch (F.kind) {
        case FaultKind::dropout:
          e.drop = true;
          break;
        case FaultKind::nan:
          value(j) = std::numeric_limits<double>::quiet_NaN();
          break;
        case FaultKind::spike:
          if (!spiked_[f]) {
            value(j) = std::clamp(value(j) + F.value, -rail, rail);
            spiked_[f] = true;
          }
          break;
        case FaultKind::stuck:
          if (std::isnan(stuck_[f])) {
            stuck_[f] = value(j);
          }
          value(j) = stuck_[f];
          break;
        case FaultKind::saturation:
          value(j) = F.value < 0.0 ? -rail : rail;
          break;
        case FaultKind::bias_drift:
          value(j) = std::clamp(value(j) + F.value * (stamp - F.start_s), -rail, rail);
          break;
        case FaultKind::late:
          e.delay = std::max(e.delay, F.value);
          break;
      }
    }
    return e;
  }

 private:
  std::vector<Fault> faults_;
  V rail_;
  std::vector<double> stuck_;
  std::vector<bool> spiked_;
};

}  // namespace forcesense::sim
