// The cabinet-door demonstration's fault mode: one trial per fault kind of forcesense_sim/
// faults.hpp injected on the F/T samples, each once alone and once with a true contact push
// during the fault's window, scored on the stop alone (not on the door opening).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "demo.hpp"

namespace door_demo {

/// One fault trial.
struct FaultTrial {
  forcesense::sim::Fault fault;      ///< what was injected (axis 1..6 = fx, fy, fz, nx, ny, nz)
  bool with_push = false;            ///< a push during the window as well
  forcesense::sim::Push push;        ///< that push (ground truth)
  bool stopped = false;              ///< the task stopped (a stop is final)
  double stop_time = 0.0;            ///< when [s]
  double latency_s = 0.0;            ///< fault start to the stop [s]
  std::string stop_step;             ///< in which step
  std::string reason;                ///< the stop's reason, with what the sample checks found
  bool reason_names_fault = false;   ///< `reason` says what the fault looks like (see below)
  bool stopped_in_window = false;    ///< stopped after the fault's start, by its end + 10 ms
  bool stopped_by_push_end = false;  ///< with a push: stopped before the push ended (+ 10 ms)
};

/// The words a stop's reason must contain for a fault of `kind` (spikes and drifts pass the
/// step's force limit: a reading beyond it cannot be told from a real push).
const char* expected_cause(forcesense::sim::FaultKind kind);

/// Runs the fault trials of cabinet `seed`: every kind alone, then every kind with a push.
std::vector<FaultTrial> run_fault_trials(std::uint64_t seed);

}  // namespace door_demo
