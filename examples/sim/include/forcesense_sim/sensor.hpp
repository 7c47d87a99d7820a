/// \file
/// \brief The joint torque sensors as raw counts, and a fault injector on the sample stream.
///
/// Sensor: `counts_i = clamp(round((tau_i - offset_i) / gain_i + n_i), -full_scale, full_scale)`
/// with the true gains and offsets of thesis Table 6-1 (truth.hpp), Gaussian noise n_i and
/// integer quantisation, so that `torque = gain * counts + offset` (thesis eq. 5-1) recovers
/// tau to within the noise.
///
/// Faults (faults.hpp: dropout, NaN, spike, stuck, saturation, bias drift, late delivery) act on
/// the counts, in counts (a drift in counts per second), with the converter's rail
/// `full_scale`.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "forcesense_sim/faults.hpp"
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
  double delay = 0.0;  ///< delivered this long after `stamp` (a late sample) [s]
};

/// \brief Applies the faults to a sample stream (the truth fields are left as they were).
/// \param[in] in     the clean stream, in time order
/// \param[in] faults the faults (faults.hpp)
/// \param[in] cfg    the sensors (for the rails)
/// \return the faulty stream in the order the transport delivers it (dropped samples removed,
///         late ones with their `delay` and after the samples that overtake them), `fault` set on
///         the samples a fault altered
inline std::vector<RawSample> inject_faults(const std::vector<RawSample>& in,
                                            const std::vector<Fault>& faults,
                                            const SensorConfig& cfg) {
  std::vector<RawSample> out;
  out.reserve(in.size());
  FaultInjector<JointVector> injector(faults, JointVector::Constant(cfg.full_scale));
  for (const RawSample& s0 : in) {
    RawSample s = s0;
    const FaultEffect e = injector.apply(s.stamp, s.counts);
    s.fault = e.fault;
    s.delay = e.delay;
    if (!e.drop) {
      out.push_back(s);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const RawSample& a, const RawSample& b) {
    return a.stamp + a.delay < b.stamp + b.delay;
  });
  return out;
}

}  // namespace forcesense::sim
