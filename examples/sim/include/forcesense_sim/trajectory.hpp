/// \file
/// \brief Joint-space trajectories: rest-to-rest quintic (minimum-jerk) segments between poses,
/// with dwells, and random free-space moves between reachable poses inside the joint limits.
///
/// A segment from q0 to q1 over T seconds follows `q0 + (q1 - q0) s(tau)`, tau = (t - t0) / T,
/// `s = 10 tau^3 - 15 tau^4 + 6 tau^5`: zero velocity and acceleration at both ends, peak speed
/// 1.875 |dq| / T and peak acceleration 5.774 |dq| / T^2. Random moves pick T from the larger of
/// the speed and acceleration limits.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "forcesense_sim/arm.hpp"
#include "forcesense_sim/random.hpp"
#include "forcesense_sim/truth.hpp"

namespace forcesense::sim {

/// \brief Shape of a segment.
enum class SegmentKind {
  quintic,    ///< rest to rest, minimum jerk
  ramp_up,    ///< from rest to velocity v: qd = v (3 tau^2 - 2 tau^3), qdd zero at both ends
  cruise,     ///< constant velocity v
  ramp_down,  ///< from velocity v to rest: qd = v (1 - 3 tau^2 + 2 tau^3)
};

/// \brief One segment (a dwell when a quintic has q0 == q1).
struct Segment {
  double t0 = 0.0;                          ///< start [s]
  double t1 = 0.0;                          ///< end [s], > t0
  JointVector q0 = JointVector::Zero();     ///< start pose [rad]
  JointVector q1 = JointVector::Zero();     ///< end pose [rad]
  SegmentKind kind = SegmentKind::quintic;  ///< shape
  JointVector v = JointVector::Zero();      ///< cruise velocity (ramps and cruise) [rad/s]
};

/// \brief Limits of random moves.
struct MoveOptions {
  double max_speed = 0.35;        ///< peak joint speed [rad/s]
  double max_acceleration = 0.6;  ///< peak joint acceleration [rad/s^2]
  double max_step = 1.0;          ///< largest change of a joint per move [rad]
  double margin = 0.35;           ///< keep targets this far inside the working limits [rad]
  double min_duration = 1.0;      ///< shortest move [s]
  double dwell_min = 0.5;         ///< shortest rest after a move [s]
  double dwell_max = 3.0;         ///< longest rest after a move [s]
};

/// \brief A sequence of segments starting at t = 0.
class Trajectory {
 public:
  /// \brief A trajectory resting at `q0`.
  explicit Trajectory(const JointVector& q0 = JointVector::Zero()) : end_(q0) {}

  /// \brief Appends a quintic move to `q1` lasting `duration` [s] (> 0).
  void move_to(const JointVector& q1, double duration) {
    segments_.push_back(
        {duration_, duration_ + duration, end_, q1, SegmentKind::quintic, JointVector::Zero()});
    duration_ += duration;
    end_ = q1;
  }

  /// \brief Appends a constant-speed sweep to `q1`: a smooth ramp up over `ramp_time`, a cruise at
  /// `speed` (of the joint that moves most) and a ramp down; the ramps cover speed * ramp_time / 2
  /// each, so `q1` must be farther than speed * ramp_time away.
  void sweep_to(const JointVector& q1, double speed, double ramp_time) {
    const JointVector dq = q1 - end_;
    const double d = dq.cwiseAbs().maxCoeff();
    const JointVector v = speed * dq / d;
    const double T = ramp_time;
    const JointVector a = end_ + 0.5 * T * v;
    const JointVector b = q1 - 0.5 * T * v;
    const double cruise = (d - speed * T) / speed;
    segments_.push_back({duration_, duration_ + T, end_, a, SegmentKind::ramp_up, v});
    segments_.push_back({duration_ + T, duration_ + T + cruise, a, b, SegmentKind::cruise, v});
    segments_.push_back(
        {duration_ + T + cruise, duration_ + 2.0 * T + cruise, b, q1, SegmentKind::ramp_down, v});
    duration_ += 2.0 * T + cruise;
    end_ = q1;
  }

  /// \brief Appends a rest of `duration` [s] at the current end pose.
  void dwell(double duration) { move_to(end_, duration); }

  /// \brief Appends a move to `q1` whose duration meets the speed and acceleration limits.
  void move_limited(const JointVector& q1, const MoveOptions& o) {
    const double d = (q1 - end_).cwiseAbs().maxCoeff();
    const double T = std::max(
        {o.min_duration, 1.875 * d / o.max_speed, std::sqrt(5.7735 * d / o.max_acceleration)});
    move_to(q1, T);
  }

  /// \brief Appends `moves` random free-space moves, each followed by a random dwell: every
  /// joint steps by at most `max_step` to a target inside the working limits less `margin`.
  void add_random_moves(Random& rng, int moves, const MoveOptions& o) {
    for (int m = 0; m < moves; ++m) {
      JointVector q1;
      for (Eigen::Index i = 0; i < 7; ++i) {
        const auto& lim = RrcK1207iTruth::limits[static_cast<std::size_t>(i)];
        const double lo = std::max(lim.lower + o.margin, end_(i) - o.max_step);
        const double hi = std::min(lim.upper - o.margin, end_(i) + o.max_step);
        q1(i) = rng.uniform(lo, hi);
      }
      move_limited(q1, o);
      dwell(rng.uniform(o.dwell_min, o.dwell_max));
    }
  }

  /// \brief The reference at time t (the end pose at rest beyond the end).
  [[nodiscard]] Reference at(double t) const {
    Reference r;
    r.q = end_;
    if (segments_.empty() || t >= duration_) {
      return r;
    }
    auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                               [](double x, const Segment& s) { return x < s.t1; });
    if (it == segments_.end()) {
      return r;
    }
    const Segment& s = *it;
    const double T = s.t1 - s.t0;
    const double tau = std::clamp((t - s.t0) / T, 0.0, 1.0);
    const double t2 = tau * tau;
    const double t3 = t2 * tau;
    const double p = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    const double v = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / T;
    const double a = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (T * T);
    switch (s.kind) {
      case SegmentKind::quintic: {
        const JointVector dq = s.q1 - s.q0;
        r.q = s.q0 + p * dq;
        r.qd = v * dq;
        r.qdd = a * dq;
        break;
      }
      case SegmentKind::cruise:
        r.q = s.q0 + (t - s.t0) * s.v;
        r.qd = s.v;
        r.qdd.setZero();
        break;
      case SegmentKind::ramp_up:
        r.q = s.q0 + T * (t3 - 0.5 * t2 * t2) * s.v;
        r.qd = (3.0 * t2 - 2.0 * t3) * s.v;
        r.qdd = 6.0 * tau * (1.0 - tau) / T * s.v;
        break;
      case SegmentKind::ramp_down:
        r.q = s.q0 + T * (tau - t3 + 0.5 * t2 * t2) * s.v;
        r.qd = (1.0 - 3.0 * t2 + 2.0 * t3) * s.v;
        r.qdd = -6.0 * tau * (1.0 - tau) / T * s.v;
        break;
    }
    return r;
  }

  [[nodiscard]] double duration() const noexcept { return duration_; }  ///< [s]

  [[nodiscard]] const JointVector& end() const noexcept { return end_; }  ///< final pose

  [[nodiscard]] const std::vector<Segment>& segments() const noexcept { return segments_; }

 private:
  std::vector<Segment> segments_;
  double duration_ = 0.0;
  JointVector end_;
};

}  // namespace forcesense::sim
