/// \file
/// \brief Scenarios: random collisions on links 3 to 7 with their ground truth, and the run that
/// integrates the arm along a trajectory and samples the sensors at 50 Hz.
///
/// Contact points (ASSUMPTIONS, the arm's shape is not published): links 3 and 5 are cylinders
/// of radius 0.06 and 0.05 m along z of their frame from z = -0.50 m to 0; links 4 and 6 are
/// spheres of radius 0.08 and 0.06 m about their frame origin; link 7 is a cylinder of radius
/// 0.05 m from z = -0.12 m to 0 (the tool plate at z = 0). A collision pushes with a constant
/// force (base axes) at a point on that surface, in a random direction, for its duration.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <span>
#include <vector>

#include "forcesense_sim/arm.hpp"
#include "forcesense_sim/random.hpp"
#include "forcesense_sim/sensor.hpp"
#include "forcesense_sim/trajectory.hpp"

namespace forcesense::sim {

/// \brief One injected collision (ground truth).
struct Collision {
  double start_s = 0.0;             ///< onset [s]
  double end_s = 0.0;               ///< release [s]
  int body = 3;                     ///< link 3..7
  Vector3 point = Vector3::Zero();  ///< contact point in the link's frame [m]
  Vector3 force = Vector3::Zero();  ///< force on the arm, base axes [N]
};

/// \brief Ranges of random collisions.
struct CollisionOptions {
  double force_min = 5.0;     ///< smallest magnitude [N]
  double force_max = 80.0;    ///< largest magnitude [N]
  double duration_min = 0.1;  ///< shortest [s]
  double duration_max = 1.5;  ///< longest [s]
  double gap_min = 3.0;       ///< least time between two collisions [s]
  double gap_max = 12.0;      ///< most time between two collisions [s]
};

/// \brief A random point on the assumed surface of link `body` (3..7), in its frame [m].
inline Vector3 random_link_point(Random& rng, int body) {
  const double phi = rng.uniform(0.0, 2.0 * std::numbers::pi);
  if (body == 4 || body == 6) {
    const double r = body == 4 ? 0.08 : 0.06;
    const double z = rng.uniform(-1.0, 1.0);
    const double s = std::sqrt(1.0 - z * z);
    return {r * s * std::cos(phi), r * s * std::sin(phi), r * z};
  }
  const double r = body == 3 ? 0.06 : 0.05;
  const double len = body == 7 ? 0.12 : 0.50;
  return {r * std::cos(phi), r * std::sin(phi), -rng.uniform(0.0, len)};
}

/// \brief A random unit vector (uniform on the sphere).
inline Vector3 random_direction(Random& rng) {
  const double z = rng.uniform(-1.0, 1.0);
  const double phi = rng.uniform(0.0, 2.0 * std::numbers::pi);
  const double s = std::sqrt(1.0 - z * z);
  return {s * std::cos(phi), s * std::sin(phi), z};
}

/// \brief Random collisions between `t_begin` and `t_end`, one after another with random gaps.
inline std::vector<Collision> random_collisions(Random& rng,
                                                double t_begin,
                                                double t_end,
                                                const CollisionOptions& o) {
  std::vector<Collision> out;
  double t = t_begin + rng.uniform(o.gap_min, o.gap_max);
  while (true) {
    Collision c;
    c.start_s = t;
    c.end_s = t + rng.uniform(o.duration_min, o.duration_max);
    if (c.end_s > t_end) {
      break;
    }
    c.body = rng.integer(3, 7);
    c.point = random_link_point(rng, c.body);
    c.force = rng.uniform(o.force_min, o.force_max) * random_direction(rng);
    out.push_back(c);
    t = c.end_s + rng.uniform(o.gap_min, o.gap_max);
  }
  return out;
}

/// \brief Settings of a run.
struct RunConfig {
  ArmConfig arm{};              ///< dynamics, controller, integrator
  SensorConfig sensor{};        ///< gains, offsets, noise
  double sample_period = 0.02;  ///< sensor and joint sampling (50 Hz) [s]
};

/// \brief Integrates the arm along `trajectory` (from its start pose, at rest) and samples the
/// sensors every `sample_period`.
/// \param[in] trajectory what the controller tracks
/// \param[in] collisions contacts applied over their intervals
/// \param[in] loads      forces applied throughout (e.g. a hanging mass' weight)
/// \param[in] cfg        settings
/// \param[in] rng        noise source (sensor noise)
/// \param[in] progress   called with the fraction done (may be empty)
/// \return the 50 Hz samples with their truth
inline std::vector<RawSample> simulate(const Trajectory& trajectory,
                                       const std::vector<Collision>& collisions,
                                       std::span<const PointForce> loads,
                                       const RunConfig& cfg,
                                       Random& rng,
                                       const std::function<void(double)>& progress = {}) {
  ArmSim arm(trajectory.at(0.0).q, cfg.arm);
  const double dt = cfg.arm.dt;
  const auto steps = static_cast<long>(std::ceil(trajectory.duration() / dt));
  const long every = std::max(1L, std::lround(cfg.sample_period / dt));
  std::vector<RawSample> out;
  out.reserve(static_cast<std::size_t>(steps / every + 1));
  std::vector<PointForce> forces(loads.begin(), loads.end());
  const std::size_t base = forces.size();
  std::uint32_t seq = 0;
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Reference ref = trajectory.at(t);
    forces.resize(base);
    int active = -1;
    for (std::size_t c = 0; c < collisions.size(); ++c) {
      if (t >= collisions[c].start_s && t < collisions[c].end_s) {
        forces.push_back({collisions[c].body, collisions[c].point, collisions[c].force});
        active = static_cast<int>(c);
      }
    }
    const StepRecord r = arm.step(ref, forces);
    if (k % every == 0) {
      RawSample s;
      s.stamp = t;
      s.sequence = seq++;
      s.q = r.q;
      s.counts = sensor_counts(cfg.sensor, r.tau, rng);
      s.q_ref = ref.q;
      s.qd_ref = ref.qd;
      s.qdd_ref = ref.qdd;
      s.tau_true = r.tau;
      s.tau_contact = r.tau_contact;
      s.collision = active;
      out.push_back(s);
    }
    if (progress && k % 20000 == 0) {
      progress(static_cast<double>(k) / static_cast<double>(steps));
    }
  }
  if (progress) {
    progress(1.0);
  }
  return out;
}

/// \brief `n` readings of the sensors while the arm holds still at `q` with the point forces
/// `loads`: at rest with the position loop settled the transmitted torque is
/// `transmitted_torque(q, 0, 0, loads)` exactly (tests/sim checks this against a settled run),
/// so the readings are drawn from it without integrating.
inline std::vector<JointVector> readings_at_rest(const JointVector& q,
                                                 std::span<const PointForce> loads,
                                                 const SensorConfig& sensor,
                                                 int n,
                                                 Random& rng) {
  const JointVector tau =
      transmitted_torque(q, JointVector::Zero(), JointVector::Zero(), loads, Friction{});
  std::vector<JointVector> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    out.push_back(sensor_counts(sensor, tau, rng));
  }
  return out;
}

}  // namespace forcesense::sim
