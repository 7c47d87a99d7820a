/// \file
/// \brief The joint torque sensors as raw counts, and a fault injector on the sample stream.
///
/// Sensor: `counts_i = clamp(round((tau_i - offset_i) / gain_i + n_i), -full_scale, full_scale)`
/// with the true gains and offsets of thesis Table 6-1 (truth.hpp), Gaussian noise n_i and
/// integer quantisation, so that `torque = gain * counts + offset` (thesis eq. 5-1) recovers
/// tau to within the noise.
///
/// Faults, each over [start, end) on one joint's channel (dropout: the whole sample):
/// - dropout: samples are lost (their sequence numbers are skipped);
/// - nan: the channel reads NaN;
/// - spike: one sample jumps by `value` counts;
/// - stuck: the channel repeats the value it had at `start`;
/// - saturation: the channel reads the converter's rail (`full_scale`, sign of `value`).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include "forcesense_sim/random.hpp"
#include "forcesense_sim/truth.hpp"

namespace forcesense::sim {

/// \brief The sensors' true characteristics.
struct SensorConfig {
  JointVector gain = true_gains();      ///< [N m per count] (Table 6-1)
  JointVector offset = true_offsets();  ///< [N m] (Table 6-1)
  double noise_counts = 0.7;            ///< 1 sigma [counts] (assumed)
  double full_scale = 32767.0;          ///< converter rail [counts] (16 bit)
};

/// \brief Raw counts for a transmitted torque.
/// \param[in] cfg the sensors
/// \param[in] tau transmitted torque [N m]
/// \param[in] rng noise source
/// \return integer counts (as doubles), clamped to the rails
inline JointVector sensor_counts(const SensorConfig& cfg, const JointVector& tau, Random& rng) {
  JointVector c;
  for (Eigen::Index i = 0; i < 7; ++i) {
    const double x =
        std::round((tau(i) - cfg.offset(i)) / cfg.gain(i) + cfg.noise_counts * rng.normal());
    c(i) = std::clamp(x, -cfg.full_scale, cfg.full_scale);
  }
  return c;
}

/// \brief One 50 Hz sample as the transport delivers it, with the sim's truth alongside.
struct RawSample {
  double stamp = 0.0;                             ///< [s]
  std::uint32_t sequence = 0;                     ///< transport counter
  JointVector q = JointVector::Zero();            ///< measured joint angles [rad]
  JointVector counts = JointVector::Zero();       ///< raw torque counts
  JointVector q_ref = JointVector::Zero();        ///< commanded position [rad]
  JointVector qd_ref = JointVector::Zero();       ///< commanded velocity [rad/s]
  JointVector qdd_ref = JointVector::Zero();      ///< commanded acceleration [rad/s^2]
  JointVector tau_true = JointVector::Zero();     ///< true transmitted torque [N m]
  JointVector tau_contact = JointVector::Zero();  ///< true J^T F of the contacts [N m]
  int collision = -1;                             ///< index of the active true collision, or -1
  int fault = -1;                                 ///< index of the active injected fault, or -1
};

/// \brief Kinds of injected sensor faults.
enum class FaultKind { dropout, nan, spike, stuck, saturation };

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
  }
  return "unknown";
}

/// \brief One injected fault (ground truth).
struct Fault {
  FaultKind kind = FaultKind::nan;  ///< what
  double start_s = 0.0;             ///< first affected time [s]
  double end_s = 0.0;               ///< end (exclusive) [s]
  int joint = 1;                    ///< affected channel, 1-based (dropout: all)
  double value = 0.0;               ///< spike size or rail sign [counts]
};

/// \brief Applies the faults to a sample stream (the truth fields are left as they were).
/// \param[in] in     the clean stream
/// \param[in] faults the faults
/// \param[in] cfg    the sensors (for the rails)
/// \return the faulty stream (dropped samples removed, `fault` set on the samples a fault
///         altered)
inline std::vector<RawSample> inject_faults(const std::vector<RawSample>& in,
                                            const std::vector<Fault>& faults,
                                            const SensorConfig& cfg) {
  std::vector<RawSample> out;
  out.reserve(in.size());
  std::vector<double> stuck(faults.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<bool> spiked(faults.size(), false);
  for (const RawSample& s0 : in) {
    RawSample s = s0;
    bool drop = false;
    for (std::size_t f = 0; f < faults.size(); ++f) {
      const Fault& F = faults[f];
      if (s.stamp < F.start_s || s.stamp >= F.end_s) {
        continue;
      }
      // `fault` marks the samples the fault altered (a spike: one sample).
      if (F.kind != FaultKind::spike || !spiked[f]) {
        s.fault = static_cast<int>(f);
      }
      const auto j = static_cast<Eigen::Index>(F.joint - 1);
      switch (F.kind) {
        case FaultKind::dropout:
          drop = true;
          break;
        case FaultKind::nan:
          s.counts(j) = std::numeric_limits<double>::quiet_NaN();
          break;
        case FaultKind::spike:
          if (!spiked[f]) {
            s.counts(j) = std::clamp(s.counts(j) + F.value, -cfg.full_scale, cfg.full_scale);
            spiked[f] = true;
          }
          break;
        case FaultKind::stuck:
          if (std::isnan(stuck[f])) {
            stuck[f] = s.counts(j);
          }
          s.counts(j) = stuck[f];
          break;
        case FaultKind::saturation:
          s.counts(j) = F.value < 0.0 ? -cfg.full_scale : cfg.full_scale;
          break;
      }
    }
    if (!drop) {
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace forcesense::sim
