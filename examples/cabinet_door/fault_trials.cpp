// The cabinet-door demonstration's fault mode (see fault_trials.hpp).
#include "fault_trials.hpp"

#include <cmath>

namespace door_demo {

namespace sim = forcesense::sim;

const char* expected_cause(sim::FaultKind kind) {
  switch (kind) {
    case sim::FaultKind::dropout:
      return "stale: no sample";
    case sim::FaultKind::nan:
      return "not finite";
    case sim::FaultKind::spike:
    case sim::FaultKind::bias_drift:
      return "force limit";
    case sim::FaultKind::stuck:
      return "stuck";
    case sim::FaultKind::saturation:
      return "saturated";
    case sim::FaultKind::late:
      return "late";
  }
  return "?";
}

std::vector<FaultTrial> run_fault_trials(std::uint64_t seed) {
  std::vector<FaultTrial> out;
  sim::Random rng(seed ^ 0x5eedfa17ULL);
  // The window opens 0.4-0.6 s into the loop (step 1: the free move toward the estimated latch,
  // after the start pose's bias) and lasts 0.3 s; a push of 30 N in a random direction (the
  // step's limit is 4 lbf, 17.8 N) starts within 10 ms of it, before most faults are detected,
  // and lasts 0.1 s.
  for (const bool push : {false, true}) {
    for (int k = 0; k < sim::fault_kind_count; ++k) {
      FaultTrial ft;
      ft.with_push = push;
      sim::Fault& f = ft.fault;
      f.kind = static_cast<sim::FaultKind>(k);
      f.start_s = 0.2 + rng.uniform(0.4, 0.6);
      f.end_s = f.start_s + 0.3;
      const bool force_axis =
          f.kind == sim::FaultKind::spike || f.kind == sim::FaultKind::bias_drift;
      f.joint = force_axis ? rng.integer(1, 3) : rng.integer(1, 6);
      const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
      switch (f.kind) {
        case sim::FaultKind::spike:
          f.value = sign * 50.0;  // [N]
          break;
        case sim::FaultKind::bias_drift:
          f.value = sign * 100.0;  // [N/s]: past the limit within the window
          break;
        case sim::FaultKind::late:
          f.value = rng.uniform(0.0025, 0.0035);  // [s]: a cycle late, inside the watchdog
          break;
        default:
          f.value = sign;
          break;
      }
      TrialOptions o;
      o.seed = seed;
      o.max_time = f.end_s + 1.0;
      o.faults = {f};
      if (push) {
        ft.push.start_s = f.start_s + rng.uniform(0.0, 0.01);
        ft.push.end_s = ft.push.start_s + 0.1;
        const forcesense::Vector3 dir(rng.normal(), rng.normal(), rng.normal());
        ft.push.force_sensor = 30.0 * dir.normalized();
        o.pushes = {ft.push};
      }
      const TrialResult r = run_trial(o);
      ft.stopped = r.status.stopped;
      ft.stop_time = r.sim_time;
      ft.latency_s = r.sim_time - f.start_s;
      ft.stop_step = r.stop_step;
      ft.reason = r.reason;
      ft.reason_names_fault = ft.reason.find(expected_cause(f.kind)) != std::string::npos;
      ft.stopped_in_window = ft.stopped && r.sim_time >= f.start_s && r.sim_time <= f.end_s + 0.01;
      ft.stopped_by_push_end = push && ft.stopped && r.sim_time <= ft.push.end_s + 0.01;
      out.push_back(ft);
    }
  }
  return out;
}

}  // namespace door_demo
