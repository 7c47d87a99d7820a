// The demonstration's steps (see demo.hpp and the README of the program's --help).
#include "demo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/metrics.hpp>
#include <forcesense/safety/sensitivity.hpp>
#include <forcesense/safety/tuning.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>
#include <forcesense/signal/filters.hpp>

namespace rrc_demo {

namespace fs = forcesense;
using Arm = sim::ModelArm;
using State = fs::ChainState<Arm>;
using Sensors = fs::JointTorqueSensors<Arm>;

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr int monitored = 6;  // joints 1..6; joint 7 is neither calibrated nor monitored

JointVector deg(double a, double b, double c, double d, double e, double f, double g) {
  JointVector q;
  q << a, b, c, d, e, f, g;
  return q * fs::units::degree;
}

// The thesis' calibration configurations (rrc_collision_demo.md).
const JointVector q_odd = deg(-90, 90, 0, -90, 0, -90, 0);  // joints 1, 3, 5
const JointVector q_even = deg(0, 90, 0, -90, 0, 0, 0);     // joints 2, 4, 6

// The bottle: on link 6, 4.8 in from joint 6's axis along y6 (our reading of "4.8 inches from
// joint 6"); 1 kg of water; the empty bottle's mass is assumed (it cancels).
constexpr int bottle_body = 6;
const fs::Vector3 bottle_point(0.0, fs::units::from_in(4.8), 0.0);
constexpr double water_kg = 1.0;
constexpr double bottle_kg = 0.045;

void report(const Options& o, const std::string& step, double fraction) {
  if (o.progress) {
    o.progress(step, fraction);
  }
}

std::vector<sim::PointForce> hanging(double mass) {
  return {{bottle_body, bottle_point, mass * Arm::gravity_base()}};
}

JointVector gravity_model(const JointVector& q) {
  State s;
  JointVector tau = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  if (s.update(q)) {
    (void)fs::gravity_torques(s, tau);
  }
  return tau;
}

JointVector mean_of(const std::vector<JointVector>& v) {
  JointVector m = JointVector::Zero();
  for (const auto& x : v) {
    m += x;
  }
  return m / static_cast<double>(v.size());
}

// ---- step 1: calibration --------------------------------------------------------------------

struct Sweep {
  std::vector<JointVector> q[2];  // cruise samples, forward and backward
  std::vector<JointVector> counts[2];
};

// One joint swept at constant speed from `from` to `to` and back, the others at q0; only the
// cruise samples (commanded acceleration zero) are kept, so that inertia does not enter and the
// friction is a constant of opposite sign in the two directions.
Sweep sweep_joint(
    int joint, const JointVector& q0, double from, double to, double speed, sim::Random& rng) {
  JointVector a = q0;
  JointVector b = q0;
  a(joint - 1) = from;
  b(joint - 1) = to;
  sim::Trajectory traj(a);
  traj.dwell(0.5);
  traj.sweep_to(b, speed, 0.25);
  const double turn = traj.duration();
  traj.dwell(0.5);
  traj.sweep_to(a, speed, 0.25);
  const auto log = sim::simulate(traj, {}, {}, sim::RunConfig{}, rng);
  Sweep s;
  for (const auto& x : log) {
    if (x.qd_ref.cwiseAbs().maxCoeff() == 0.0 || x.qdd_ref.cwiseAbs().maxCoeff() != 0.0) {
      continue;
    }
    const int dir = x.stamp < turn ? 0 : 1;
    s.q[dir].push_back(x.q);
    s.counts[dir].push_back(x.counts);
  }
  return s;
}

void calibrate(const Options& o, sim::Random& rng, Result& res) {
  const sim::SensorConfig sensor;
  res.calibration.resize(7);
  for (int j = 1; j <= 7; ++j) {
    CalibrationRow& r = res.calibration[static_cast<std::size_t>(j - 1)];
    r.joint = j;
    r.gain_true = sensor.gain(j - 1);
    r.offset_true = sensor.offset(j - 1);
    r.offset_method = "none";
  }
  // Gains: the hanging bottle, empty then full, in the two published configurations.
  for (const bool odd : {true, false}) {
    const JointVector& q = odd ? q_odd : q_even;
    const auto empty_load = hanging(bottle_kg);
    const auto full_load = hanging(bottle_kg + water_kg);
    const auto before = sim::readings_at_rest(q, empty_load, sensor, o.rest_samples, rng);
    const auto loaded = sim::readings_at_rest(q, full_load, sensor, o.rest_samples, rng);
    State s;
    (void)s.update(q);
    const auto gains = fs::gain_from_known_load(
        s, fs::KnownLoad{bottle_body, bottle_point, water_kg}, before, loaded,
        odd ? std::vector<int>{1, 3, 5} : std::vector<int>{2, 4, 6});
    if (!gains) {
      for (int j : odd ? std::vector<int>{1, 3, 5} : std::vector<int>{2, 4, 6}) {
        res.calibration[static_cast<std::size_t>(j - 1)].message += gains.error().what() + " ";
      }
      continue;
    }
    for (const auto& g : *gains) {
      CalibrationRow& r = res.calibration[static_cast<std::size_t>(g.joint - 1)];
      r.gain_est = g.gain;
      r.gain_rel_std = g.relative_uncertainty;
      r.gain_trusted = g.trusted;
      if (!g.trusted) {
        r.message += g.message + " ";
      }
    }
    report(o, "calibration: known-load gains", odd ? 0.2 : 0.4);
  }
  // Joint 7 keeps the table's placeholder (not calibrated, as in the thesis).
  res.used.gain = sensor.gain;
  res.used.offset = sensor.offset;
  for (int j = 1; j <= monitored; ++j) {
    res.used.gain(j - 1) = res.calibration[static_cast<std::size_t>(j - 1)].gain_est;
  }
  res.used.offset(6) = 0.0;
  // Offsets: joints 1, 3, 5 turn fully (full-turn sinusoid); 2, 4, 6 cannot (extremum + 90 deg).
  std::vector<JointVector> all_q;
  std::vector<JointVector> all_counts;
  const double lim = fs::units::from_deg(179.0);
  const double lim_partial = fs::units::from_deg(118.0);
  for (int j = 1; j <= monitored; ++j) {
    CalibrationRow& r = res.calibration[static_cast<std::size_t>(j - 1)];
    const bool full = j % 2 == 1;
    const JointVector& q0 = full ? q_odd : q_even;
    const double span = full ? lim : lim_partial;
    const Sweep sw = sweep_joint(j, q0, -span, span, o.sweep_speed, rng);
    r.offset_method = full ? "full turn" : "partial range";
    double off[2] = {0.0, 0.0};
    double sd[2] = {0.0, 0.0};
    bool ok[2] = {false, false};
    bool have = true;
    for (int d = 0; d < 2; ++d) {
      auto fit = full ? fs::offset_from_full_sweep(sw.q[d], sw.counts[d], j, r.gain_est)
                      : fs::offset_from_extremum(sw.q[d], sw.counts[d], j, r.gain_est);
      if (!fit) {
        r.message += std::string(d == 0 ? "forward: " : "backward: ") + fit.error().what() + " ";
        have = false;
        continue;
      }
      off[d] = fit->offset;
      sd[d] = fit->offset_std;
      ok[d] = fit->trusted;
      if (!fit->trusted) {
        r.message += std::string(d == 0 ? "forward: " : "backward: ") + fit->message + " ";
      }
      all_q.insert(all_q.end(), sw.q[d].begin(), sw.q[d].end());
      all_counts.insert(all_counts.end(), sw.counts[d].begin(), sw.counts[d].end());
    }
    if (have) {
      // Friction adds +f in one direction and -f in the other: the mean cancels it.
      r.offset_est = 0.5 * (off[0] + off[1]);
      r.offset_std = 0.5 * std::hypot(sd[0], sd[1]);
      r.offset_trusted = ok[0] && ok[1];
      r.friction_est = 0.5 * std::abs(off[0] - off[1]);
      res.used.offset(j - 1) = r.offset_est;
    }
    report(o, "calibration: offset sweeps", 0.4 + 0.5 * j / monitored);
  }
  // The joint least-squares method over the same sweeps (both directions), no known mass.
  Calibration prior;
  prior.gain = sensor.gain;
  prior.offset = res.used.offset;
  const auto ls = fs::fit_joint_gains_offsets(Arm{}, all_q, all_counts, fs::Payload{}, {}, prior);
  if (ls) {
    for (int j = 1; j <= 7; ++j) {
      CalibrationRow& r = res.calibration[static_cast<std::size_t>(j - 1)];
      const auto& f = ls->joints[static_cast<std::size_t>(j - 1)];
      r.ls_gain = f.gain;
      r.ls_offset = f.offset;
      r.ls_trusted = f.trusted;
    }
  }
  report(o, "calibration", 1.0);
}

// ---- step 2: the model ----------------------------------------------------------------------

void check_model(const Options& o, sim::Random& rng, Result& res) {
  const sim::SensorConfig sensor;
  for (const bool odd : {true, false}) {
    ModelCheck m;
    m.name = odd ? "joints 1, 3, 5 configuration" : "joints 2, 4, 6 configuration";
    m.q = odd ? q_odd : q_even;
    m.model = gravity_model(m.q);
    const auto readings =
        sim::readings_at_rest(m.q, {}, sensor, std::max(50, o.rest_samples / 30), rng);
    m.measured = res.used.torque(mean_of(readings));
    res.model_check.push_back(m);
  }
}

sim::Trajectory free_motion(sim::Random& rng, int moves) {
  sim::Trajectory traj(deg(0, 60, 0, -60, 0, 30, 0));
  traj.dwell(1.0);
  traj.add_random_moves(rng, moves, {});
  return traj;
}

ResidualStats residual_stats(const std::vector<sim::RawSample>& log, const Calibration& cal) {
  ResidualStats st;
  double amax = 0.0;
  for (const auto& x : log) {
    amax = std::max(amax, x.qdd_ref.cwiseAbs().maxCoeff());
  }
  JointVector sq = JointVector::Zero();
  for (const auto& x : log) {
    const JointVector r = (cal.torque(x.counts) - gravity_model(x.q)).cwiseAbs();
    sq += r.cwiseProduct(r);
    const bool rest = x.qd_ref.cwiseAbs().maxCoeff() == 0.0;
    const bool acc = x.qdd_ref.cwiseAbs().maxCoeff() > 0.25 * amax;
    JointVector& bin = rest ? st.rest : (acc ? st.accelerating : st.cruise);
    bin = bin.cwiseMax(r);
  }
  st.rms = (sq / static_cast<double>(log.size())).cwiseSqrt();
  st.duration_s = log.empty() ? 0.0 : log.back().stamp - log.front().stamp;
  return st;
}

// ---- step 6: faults ------------------------------------------------------------------------

// The fault run's layout: one fault per slot of `fault_slot` seconds, each kind in turn; its
// window starts 0.5-1 s into the slot and lasts 1-2 s.
constexpr double fault_slot = 5.5;

std::vector<sim::Fault> random_faults(
    sim::Random& rng, double t0, int n, const JointVector& thresholds, const Calibration& cal) {
  std::vector<sim::Fault> out;
  for (int k = 0; k < n; ++k) {
    sim::Fault f;
    f.kind = static_cast<sim::FaultKind>(k % sim::fault_kind_count);
    f.start_s = t0 + fault_slot * k + rng.uniform(0.5, 1.0);
    f.end_s = f.start_s + rng.uniform(1.0, 2.0);
    f.joint = rng.integer(1, monitored);
    const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
    const auto j = static_cast<Eigen::Index>(f.joint - 1);
    switch (f.kind) {
      case sim::FaultKind::spike:
        // Beyond anything the joint can carry (>= 2000 counts, some 300 N m).
        f.value = sign * rng.uniform(2000.0, 6000.0);
        break;
      case sim::FaultKind::bias_drift:
        // A fast drift [counts/s] that reaches 2-4 times the joint's threshold by the window's
        // end; a slower one stays inside the band, where it cannot be told from model error.
        f.value =
            sign * rng.uniform(2.0, 4.0) * thresholds(j) / cal.gain(j) / (f.end_s - f.start_s);
        break;
      case sim::FaultKind::late:
        f.value = rng.uniform(0.04, 0.1);  // [s], beyond the 50 ms watchdog
        break;
      default:
        f.value = sign;  // the sign of a saturation
        break;
    }
    out.push_back(f);
  }
  return out;
}

// ---- step 3: thresholds -------------------------------------------------------------------

constexpr int block = 10;  // the thesis' averaging: 10 samples per data point

// The detector's data points of a free-motion log: mean residual of 10 samples (joint 7 +Inf:
// not monitored), with the largest commanded |qd| and |qdd| of each.
struct Blocks {
  std::vector<JointVector> r;
  std::vector<double> speed;
  std::vector<double> accel;
};

Blocks data_points(const std::vector<sim::RawSample>& log, const Calibration& cal, bool dynamic) {
  Blocks b;
  State s;
  JointVector sum = JointVector::Zero();
  double v = 0.0;
  double a = 0.0;
  int n = 0;
  for (const auto& x : log) {
    JointVector model;
    if (!s.update(x.q) ||
        !(dynamic ? fs::inverse_dynamics(s, x.qd_ref, x.qdd_ref, Arm::gravity_base(), fs::Payload{},
                                         model)
                  : fs::gravity_torques(s, model))) {
      continue;
    }
    sum += cal.torque(x.counts) - model;
    v = std::max(v, x.qd_ref.cwiseAbs().maxCoeff());
    a = std::max(a, x.qdd_ref.cwiseAbs().maxCoeff());
    if (++n == block) {
      JointVector r = sum / static_cast<double>(block);
      r(6) = inf;
      b.r.push_back(r);
      b.speed.push_back(v);
      b.accel.push_back(a);
      sum.setZero();
      v = 0.0;
      a = 0.0;
      n = 0;
    }
  }
  return b;
}

Config thesis_config(const JointVector& thresholds) {
  Config c;
  c.threshold = thresholds;
  c.average = block;
  return c;
}

// ---- step 4: collisions --------------------------------------------------------------------

JointVector band_over(const Config& c,
                      const std::vector<sim::RawSample>& log,
                      double t0,
                      double t1) {
  double v = 0.0;
  double a = 0.0;
  for (const auto& x : log) {
    if (x.stamp >= t0 - 0.2 && x.stamp <= t1) {
      v = std::max(v, x.qd_ref.cwiseAbs().maxCoeff());
      a = std::max(a, x.qdd_ref.cwiseAbs().maxCoeff());
    }
  }
  return c.threshold + v * c.velocity_gain + a * c.acceleration_gain;
}

const sim::RawSample& sample_at(const std::vector<sim::RawSample>& log, double t) {
  auto it = std::lower_bound(log.begin(), log.end(), t,
                             [](const sim::RawSample& x, double v) { return x.stamp < v; });
  return it == log.end() ? log.back() : *it;
}

// A collision the detector is promised to see: longer than two data points plus the position
// loop's rise time (so a whole data point of the full contact lies inside it, whatever the
// blocks' alignment), and stronger than the largest force that might go undetected for its
// point and direction with the band of that time (thesis factor 2).
constexpr double promise_duration = 0.05 + 2.0 * block * 0.02;

DetectorOutcome evaluate(const std::string& name,
                         const std::string& why,
                         const Config& cfg,
                         const MonitorRun& m,
                         const std::vector<sim::Collision>& truth,
                         const std::vector<sim::RawSample>& log) {
  DetectorOutcome d;
  d.name = name;
  d.why = why;
  d.config = cfg;
  d.alarms_s = m.alarms_s;
  std::vector<fs::TruthEvent> events;
  for (const auto& c : truth) {
    events.push_back({c.start_s, c.end_s, c.body, c.point, c.force});
  }
  const double grace = 0.25;  // a data point's averaging (0.2 s) plus a sample
  const auto metrics = fs::evaluate_detections(events, m.alarms_s, log.front().stamp,
                                               log.back().stamp + 0.02, grace);
  d.injected = static_cast<int>(truth.size());
  if (!metrics) {
    d.why += " (metrics refused: " + metrics.error().what() + ")";
    return d;
  }
  d.detected = static_cast<int>(metrics->detected);
  d.false_alarms = static_cast<int>(metrics->false_alarms);
  d.false_alarms_per_minute = metrics->false_alarms_per_minute;
  d.latency_median_s = metrics->latency_median_s;
  d.latency_max_s = metrics->latency_max_s;
  const Sensors sensors;
  std::vector<bool> missed(truth.size(), false);
  for (const auto& mi : metrics->missed) {
    missed[mi.event] = true;
  }
  for (std::size_t e = 0; e < truth.size(); ++e) {
    const auto& c = truth[e];
    State s;
    const sim::RawSample& at = sample_at(log, c.start_s);
    (void)s.update(at.q);
    const double f = c.force.norm();
    const auto und = fs::undetected_force_along(
        sensors, s, c.body, c.point, band_over(cfg, log, c.start_s, c.end_s), c.force / f, 2.0);
    const bool eligible =
        c.end_s - c.start_s >= promise_duration && und.detectable && f > und.force_n;
    d.eligible += eligible ? 1 : 0;
    d.eligible_detected += eligible && !missed[e] ? 1 : 0;
    if (missed[e]) {
      Missed mi;
      mi.event = static_cast<int>(e);
      mi.body = c.body;
      mi.force_n = f;
      mi.duration_s = c.end_s - c.start_s;
      mi.undetectable_n = und.force_n;
      mi.moving = at.qd_ref.cwiseAbs().maxCoeff() > 0.0;
      for (const auto& x : metrics->missed) {
        if (x.event == e) {
          mi.reason = x.reason;
        }
      }
      if (f <= und.force_n) {
        mi.reason = "below the largest undetected force for its point and direction (" +
                    std::to_string(static_cast<int>(std::lround(und.force_n))) + " N); " +
                    mi.reason;
      } else if (c.end_s - c.start_s < promise_duration) {
        mi.reason = "shorter than two data points; " + mi.reason;
      }
      d.missed.push_back(mi);
    }
  }
  return d;
}

// The fault run's collisions: for each fault one whose onset lies inside the window and one
// shortly after it, each longer than `promise_duration` and strong enough for its point and
// direction: 1.5-2.5 times the largest force that might go undetected there with the band of
// that time (factor 2), at most 150 N; a point and direction that would need more is drawn
// again. `pair[f]` gets the indices of fault f's two collisions.
std::vector<sim::Collision> fault_collisions(sim::Random& rng,
                                             const sim::Trajectory& traj,
                                             const std::vector<sim::Fault>& faults,
                                             const Config& cfg,
                                             std::vector<std::pair<int, int>>& pair) {
  const Sensors sensors;
  std::vector<sim::Collision> out;
  const auto draw = [&](double t0, double duration) {
    sim::Collision c;
    c.start_s = t0;
    c.end_s = t0 + duration;
    double v = 0.0;
    double a = 0.0;
    for (double t = t0 - 0.2; t <= c.end_s; t += 0.02) {
      const sim::Reference ref = traj.at(std::max(0.0, t));
      v = std::max(v, ref.qd.cwiseAbs().maxCoeff());
      a = std::max(a, ref.qdd.cwiseAbs().maxCoeff());
    }
    const JointVector band = cfg.threshold + v * cfg.velocity_gain + a * cfg.acceleration_gain;
    State s;
    (void)s.update(traj.at(t0).q);
    for (int attempt = 0; attempt < 200; ++attempt) {
      c.body = rng.integer(3, 7);
      c.point = sim::random_link_point(rng, c.body);
      const fs::Vector3 dir = sim::random_direction(rng);
      const auto und = fs::undetected_force_along(sensors, s, c.body, c.point, band, dir, 2.0);
      if (und.detectable && 1.5 * und.force_n <= 150.0) {
        c.force = rng.uniform(1.5, std::min(2.5, 150.0 / und.force_n)) * und.force_n * dir;
        break;
      }
      c.force = 150.0 * dir;
    }
    out.push_back(c);
    return static_cast<int>(out.size()) - 1;
  };
  pair.clear();
  for (const auto& f : faults) {
    const int during =
        draw(f.start_s + rng.uniform(0.0, 0.6) * (f.end_s - f.start_s), rng.uniform(0.6, 0.9));
    const double after_t0 =
        std::max(f.end_s, out[static_cast<std::size_t>(during)].end_s) + rng.uniform(0.3, 0.6);
    const int after = draw(after_t0, rng.uniform(0.6, 0.9));
    pair.emplace_back(during, after);
  }
  return out;
}

// ---- step 5: detectability -----------------------------------------------------------------

void detectability(const std::vector<sim::RawSample>& log,
                   const JointVector& thr,
                   const JointVector& table,
                   Detectability& out) {
  const Sensors sensors;
  State s;
  out.thresholds = thr;
  std::vector<double> worst;
  const fs::Vector3 origin = fs::Vector3::Zero();
  for (std::size_t k = 0; k < log.size(); k += block) {
    if (!s.update(log[k].q)) {
      continue;
    }
    double along[3];
    for (int a = 0; a < 3; ++a) {
      along[a] = fs::undetected_force_along(sensors, s, Arm::flange, origin, thr,
                                            fs::Vector3::Unit(a), 2.0)
                     .force_n;
    }
    out.x = std::max(out.x, along[0]);
    out.y = std::max(out.y, along[1]);
    out.z = std::max(out.z, along[2]);
    const auto w = fs::worst_undetected_force(sensors, s, Arm::flange, origin, thr, 2.0);
    worst.push_back(w.force_n);
    if (w.force_n > out.worst) {
      out.worst = w.force_n;
      out.worst_direction = w.direction;
      out.limiting_joint = w.component + 1;
      out.q = log[k].q;
    }
  }
  if (!worst.empty()) {
    std::nth_element(worst.begin(), worst.begin() + static_cast<long>(worst.size() / 2),
                     worst.end());
    out.worst_median = worst[worst.size() / 2];
  }
  (void)s.update(out.q);
  out.table_6_4_worst =
      fs::worst_undetected_force(sensors, s, Arm::flange, origin, table, 2.0).force_n;
  out.table_6_4_x =
      fs::undetected_force_along(sensors, s, Arm::flange, origin, table, fs::Vector3::UnitX(), 2.0)
          .force_n;
  out.table_6_4_y =
      fs::undetected_force_along(sensors, s, Arm::flange, origin, table, fs::Vector3::UnitY(), 2.0)
          .force_n;
  out.table_6_4_z =
      fs::undetected_force_along(sensors, s, Arm::flange, origin, table, fs::Vector3::UnitZ(), 2.0)
          .force_n;
  out.map = fs::detectability_map(sensors, s, thr, 5, 2.0);
}

}  // namespace

std::vector<FaultKindSummary> summarise(const std::vector<FaultOutcome>& faults) {
  std::vector<FaultKindSummary> out(static_cast<std::size_t>(sim::fault_kind_count));
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].kind = static_cast<sim::FaultKind>(k);
  }
  for (const auto& f : faults) {
    FaultKindSummary& s = out[static_cast<std::size_t>(f.fault.kind)];
    ++s.injected;
    s.stopped += f.stopped ? 1 : 0;
    if (f.stopped) {
      s.latency_max_s = std::max(s.latency_max_s, f.latency_s);
    }
    s.ok_after_stop += f.ok_after_stop;
    s.during += f.during >= 0 ? 1 : 0;
    s.during_stopped += f.during >= 0 && f.during_stopped ? 1 : 0;
    s.after += f.after >= 0 ? 1 : 0;
    s.after_detected += f.after >= 0 && f.after_detected ? 1 : 0;
    s.lost += f.lost();
  }
  return out;
}

// ---- the detector loop ----------------------------------------------------------------------

MonitorRun monitor(const std::vector<sim::RawSample>& stream,
                   const Calibration& cal,
                   const Config& config,
                   bool dynamic,
                   std::size_t faults,
                   bool keep_log) {
  MonitorRun out;
  out.ok_on_faulty.assign(faults, 0);
  const Sensors sensors;
  State state;
  const fs::Payload payload{};
  const JointVector bias = JointVector::Zero();
  auto detector = fs::CollisionDetector<Sensors>::make(config);
  auto guard = fs::StaleGuard::make({0, 0.05});
  if (!detector || !guard) {
    return out;
  }
  const sim::SensorConfig rails;
  // A channel repeating exactly the same count for 20 samples (0.4 s) is stuck: with the noise
  // of these sensors (0.7 counts) two successive readings agree about 4 times in 10, twenty in
  // a row about once in 10^8 samples per joint.
  constexpr int stuck_after = 20;
  std::array<int, 7> same{};
  JointVector last = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  std::vector<int> block_faults;      // faults that touched the samples of the current data point
  std::vector<int> block_collisions;  // collisions active on its faulty samples
  // The loop runs every 20 ms whether or not a sample arrived: when none did, the watchdog
  // (`is_stale`, 50 ms: two and a half periods) stops the arm. A sample that arrives more than
  // half a period after its time missed its cycle: it is stale as well.
  constexpr double period = 0.02;
  constexpr double max_age = 0.5 * period;
  double last_arrival = stream.empty() ? 0.0 : stream.front().stamp + stream.front().delay;
  for (const auto& x : stream) {
    const double arrival = x.stamp + x.delay;
    for (double tick = last_arrival + period; tick < arrival - 0.5 * period; tick += period) {
      if (guard->is_stale(tick)) {
        out.stops_s.push_back(tick);
        out.stop_verdicts.push_back(static_cast<int>(fs::Verdict::sensor_fault));
        detector->reset();  // no data: the next verdict needs a whole new block
        block_faults.clear();
        block_collisions.clear();
      }
    }
    last_arrival = std::max(last_arrival, arrival);
    fs::SensorSample<JointVector> sample;
    sample.stamp = x.stamp;
    sample.sequence = x.sequence;
    if (!guard->check(x.sequence, x.stamp).ok() || arrival - x.stamp > max_age) {
      sample.status.set(fs::HealthFlag::stale);
    }
    for (int i = 0; i < monitored; ++i) {
      if (std::abs(x.counts(i)) >= rails.full_scale) {
        sample.status.set(fs::HealthFlag::saturated, i);
      }
      same[static_cast<std::size_t>(i)] =
          x.counts(i) == last(i) ? same[static_cast<std::size_t>(i)] + 1 : 1;
      if (same[static_cast<std::size_t>(i)] >= stuck_after) {
        sample.status.set(fs::HealthFlag::device_fault, i);
      }
    }
    last = x.counts;
    sample.value = cal.torque(x.counts);
    const bool q_ok = state.update(x.q);
    auto ext = fs::isolate(sensors, state, sample, payload, bias);
    JointVector model = sensors.internal(state, payload);
    if (dynamic && q_ok && ext.ok()) {
      JointVector full;
      if (fs::inverse_dynamics(state, x.qd_ref, x.qdd_ref, Arm::gravity_base(), payload, full)) {
        ext.value -= full - model;
        model = full;
      }
    }
    // After a collision the arm is held: the detector stays latched (every data point a stop)
    // until `acknowledge()` finds a data point's residual back inside 70 % of its band (the
    // detector's `rearm_fraction`), as an operator re-arms once the arm is free. Re-arming at
    // once would read a drifting channel that model error pulls back under the band as ok a
    // moment after it stopped the arm, and `reset()` would take a push still going on for a new
    // payload. A collision verdict is an alarm when it latches, a hold while latched before.
    const bool held = detector->latched();
    const auto d = detector->update(sensors, state, ext, x.stamp, payload, x.qd_ref, x.qdd_ref);
    if (x.fault >= 0 &&
        std::find(block_faults.begin(), block_faults.end(), x.fault) == block_faults.end()) {
      block_faults.push_back(x.fault);
    }
    if (x.fault >= 0 && x.collision >= 0 &&
        std::find(block_collisions.begin(), block_collisions.end(), x.collision) ==
            block_collisions.end()) {
      block_collisions.push_back(x.collision);
    }
    if (d.fresh && d.verdict == fs::Verdict::ok) {
      for (int f : block_faults) {
        ++out.ok_on_faulty[static_cast<std::size_t>(f)];
        out.ok_faulty.emplace_back(d.latest, f);
      }
      for (int c : block_collisions) {
        out.ok_collision_faulty.emplace_back(d.latest, c);
      }
    }
    if (d.fresh) {
      block_faults.clear();
      block_collisions.clear();
    }
    const bool warming = d.health.has(fs::HealthFlag::warming_up) &&
                         d.health.bits == static_cast<std::uint32_t>(fs::HealthFlag::warming_up);
    if (d.stop() && !warming) {
      out.stops_s.push_back(d.latest);
      out.stop_verdicts.push_back(static_cast<int>(d.verdict));
    }
    if (keep_log) {
      LogRow row;
      row.t = x.stamp;
      row.q = x.q;
      row.measured = sample.value;
      row.model = model;
      const double v = x.qd_ref.cwiseAbs().maxCoeff();
      const double a = x.qdd_ref.cwiseAbs().maxCoeff();
      row.band = config.threshold + v * config.velocity_gain + a * config.acceleration_gain;
      row.collision = x.collision;
      row.verdict = static_cast<int>(d.verdict);
      out.log.push_back(row);
    }
    if (d.fresh && d.verdict == fs::Verdict::collision) {
      out.collisions_s.push_back(d.latest);
      if (!held) {
        out.alarms_s.push_back(d.latest);
      } else {
        (void)detector->acknowledge();  // re-armed once quiet: the run counts every detection
      }
    }
  }
  return out;
}

// ---- the whole demonstration ----------------------------------------------------------------

Result run(const Options& o) {
  const auto t_start = std::chrono::steady_clock::now();
  Result res;
  res.seed = o.seed;
  sim::Random master(o.seed);
  sim::Random rng_cal(master.fork());
  sim::Random rng_model(master.fork());
  sim::Random rng_free(master.fork());
  sim::Random rng_check(master.fork());
  sim::Random rng_collide(master.fork());
  sim::Random rng_fault(master.fork());

  calibrate(o, rng_cal, res);
  check_model(o, rng_model, res);

  for (int i = 0; i < 6; ++i) {
    res.thresholds_thesis(i) =
        fs::units::from_inlbf(sim::Thesis::table_6_4[static_cast<std::size_t>(i)].threshold_inlbf);
  }
  res.thresholds_thesis(6) = inf;

  // Free motion: the residual of the quasi-static model.
  report(o, "free motion", 0.0);
  const sim::Trajectory free_traj = free_motion(rng_free, o.free_moves);
  const auto free_log = sim::simulate(free_traj, {}, {}, sim::RunConfig{}, rng_free,
                                      [&](double f) { report(o, "free motion", f); });
  res.free_motion = residual_stats(free_log, res.used);

  // Step 3: thresholds from the free motion's data points.
  report(o, "thresholds", 0.0);
  Tuning& tu = res.tuning;
  const Blocks quasi = data_points(free_log, res.used, false);
  const Blocks dyn = data_points(free_log, res.used, true);
  tu.points = quasi.r.size();
  tu.margin = o.margin;
  tu.band_margin = o.band_margin;
  const double held = 0.3;
  // The smallest rate the log supports (the quantile needs ~K ln(20) / rate fit points), with
  // room: one in ~(fit points / 6 / 3 / 1.5).
  tu.quantile_rate =
      std::min(0.05, 1.5 * monitored * 3.0 / ((1.0 - held) * static_cast<double>(tu.points)));
  Config best;
  best.average = block;
  const auto tmax = fs::tune_max_error(quasi.r, 1.0, held);
  // The thresholds used take the largest error of the whole log (nothing held back: the more
  // motion the maximum sees, the better); `tmax` shows how a 30 % hold-back carries over.
  const auto tused = fs::tune_max_error(quasi.r, tu.margin, 0.0);
  const auto tq = fs::tune_quantile(quasi.r, tu.quantile_rate, held);
  const auto tb = fs::tune_motion_band(dyn.r, dyn.speed, dyn.accel, tu.quantile_rate, held);
  if (!tmax || !tused || !tq || !tb) {
    tu.error = !tmax ? tmax.error().what() : (!tq ? tq.error().what() : tb.error().what());
    res.thresholds = res.thresholds_thesis;
    best.threshold = res.thresholds_thesis;
  } else {
    tu.max_error = tmax->threshold;
    tu.thesis_method = tused->threshold;
    tu.rate_held_back_max = tmax->false_alarm_rate_held_back;
    tu.quantile = tq->threshold;
    tu.rate_held_back_quantile = tq->false_alarm_rate_held_back;
    tu.held_back = tmax->held_back;
    res.thresholds = tu.thesis_method;
    // The band's shape and scale from the fit (a quantile at the smallest rate the log supports,
    // about 2 % of the data points), times a margin for the tail beyond it.
    best.threshold = o.band_margin * tb->threshold;
    best.velocity_gain = o.band_margin * tb->velocity_gain;
    best.acceleration_gain = o.band_margin * tb->acceleration_gain;
    tu.rate_held_back_band = tb->false_alarm_rate_held_back;
  }
  tu.band = best;
  const Config thesis = thesis_config(res.thresholds);
  {
    const sim::Trajectory check_traj = free_motion(rng_check, o.check_moves);
    const auto check_log = sim::simulate(check_traj, {}, {}, sim::RunConfig{}, rng_check,
                                         [&](double f) { report(o, "thresholds", 0.5 * f); });
    tu.check_duration_s = check_traj.duration();
    MonitorRun check = monitor(check_log, res.used, thesis, false, 0, true);
    tu.check_false_alarms_thesis = static_cast<int>(check.alarms_s.size());
    res.free_log = std::move(check.log);
    tu.check_false_alarms_best =
        static_cast<int>(monitor(check_log, res.used, best, true, 0, false).alarms_s.size());
  }
  report(o, "thresholds", 1.0);

  // Step 4: the collision run.
  report(o, "collision run", 0.0);
  {
    sim::Trajectory traj(deg(0, 60, 0, -60, 0, 30, 0));
    traj.dwell(1.0);
    traj.add_random_moves(rng_collide, o.collision_moves, {});
    res.collisions = sim::random_collisions(rng_collide, 2.0, traj.duration() - 2.0, {});
    const auto log = sim::simulate(traj, res.collisions, {}, sim::RunConfig{}, rng_collide,
                                   [&](double f) { report(o, "collision run", 0.8 * f); });
    const MonitorRun mt = monitor(log, res.used, thesis, false, 0, true);
    const MonitorRun mb = monitor(log, res.used, best, true, 0, false);
    res.collision_log = mt.log;
    res.detectors.push_back(
        evaluate("thesis", "quasi-static gravity model, 10-sample average, fixed thresholds",
                 thesis, mt, res.collisions, log));
    res.detectors.push_back(evaluate(
        "best",
        "rigid-body model (point masses, commanded qd and qdd), 10-sample average, band growing "
        "with the commanded speed and acceleration",
        best, mb, res.collisions, log));
    report(o, "collision run", 0.9);
    // Step 5: detectability over the poses of the collision run.
    detectability(log, res.thresholds, res.thresholds_thesis, res.detectability);
  }
  report(o, "collision run", 1.0);

  // Fault run: faults injected while the arm moves, each with a collision during its window
  // and one shortly after it.
  report(o, "fault run", 0.0);
  {
    const int n = sim::fault_kind_count * std::max(1, (o.fault_moves + 4) / 8);
    sim::Trajectory traj(deg(0, 60, 0, -60, 0, 30, 0));
    traj.dwell(1.0);
    sim::MoveOptions moving;
    moving.dwell_min = 0.1;
    moving.dwell_max = 0.3;
    traj.add_random_moves(rng_fault, o.fault_moves, moving);
    const double t0 = 2.0;
    while (traj.duration() < t0 + fault_slot * n + 1.0) {
      traj.add_random_moves(rng_fault, 1, moving);
    }
    const auto faults = random_faults(rng_fault, t0, n, res.thresholds, res.used);
    std::vector<std::pair<int, int>> pair;
    res.fault_collisions = fault_collisions(rng_fault, traj, faults, thesis, pair);
    const auto clean = sim::simulate(traj, res.fault_collisions, {}, sim::RunConfig{}, rng_fault,
                                     [&](double f) { report(o, "fault run", f); });
    const auto stream = sim::inject_faults(clean, faults, sim::SensorConfig{});
    const MonitorRun m = monitor(stream, res.used, thesis, false, faults.size(), false);
    const double grace = 0.25;  // as for the collision run: a data point's averaging + a sample
    for (std::size_t f = 0; f < faults.size(); ++f) {
      FaultOutcome fo;
      fo.fault = faults[f];
      fo.ok_on_faulty = m.ok_on_faulty[f];
      double first_stop = inf;
      for (std::size_t k = 0; k < m.stops_s.size(); ++k) {
        if (m.stops_s[k] >= faults[f].start_s && m.stops_s[k] <= faults[f].end_s + 0.5) {
          fo.stopped = true;
          fo.latency_s = m.stops_s[k] - faults[f].start_s;
          fo.verdict = std::string(fs::to_string(static_cast<fs::Verdict>(m.stop_verdicts[k])));
          first_stop = m.stops_s[k];
          break;
        }
      }
      // The fault's own stop: the first one while no true collision pushed (a collision's stop
      // may come before a drift or a stuck channel can be seen; its tail, while the position
      // loop settles, is still its own).
      double own_stop = inf;
      for (const double t : m.stops_s) {
        bool pushed = false;
        for (const auto& c : res.fault_collisions) {
          pushed = pushed || (t >= c.start_s && t <= c.end_s + 2.0 * grace);
        }
        if (t >= first_stop && !pushed) {
          own_stop = t;
          break;
        }
      }
      for (const auto& [t, fi] : m.ok_faulty) {
        fo.ok_after_stop += fi == static_cast<int>(f) && t > own_stop ? 1 : 0;
      }
      fo.during = pair[f].first;
      fo.after = pair[f].second;
      const auto& cd = res.fault_collisions[static_cast<std::size_t>(fo.during)];
      for (std::size_t k = 0; k < m.stops_s.size(); ++k) {
        if (m.stops_s[k] >= cd.start_s && m.stops_s[k] <= cd.end_s + grace) {
          fo.during_stopped = true;
          fo.during_latency_s = m.stops_s[k] - cd.start_s;
          fo.during_verdict =
              std::string(fs::to_string(static_cast<fs::Verdict>(m.stop_verdicts[k])));
          break;
        }
      }
      for (const auto& [t, c] : m.ok_collision_faulty) {
        fo.during_ok_on_faulty += c == fo.during ? 1 : 0;
      }
      // After: a collision verdict while it pushes, a new alarm or the hold of an earlier one
      // (the arm still stopped when it began).
      const auto& ca = res.fault_collisions[static_cast<std::size_t>(fo.after)];
      const auto in_after = [&](double t) { return t >= ca.start_s && t <= ca.end_s + grace; };
      for (const double t : m.collisions_s) {
        if (in_after(t)) {
          fo.after_detected = true;
          fo.after_held = std::none_of(m.alarms_s.begin(), m.alarms_s.end(), in_after);
          fo.after_latency_s = std::max(0.0, t - ca.start_s);
          break;
        }
      }
      res.faults.push_back(fo);
    }
  }
  report(o, "fault run", 1.0);
  res.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace rrc_demo
