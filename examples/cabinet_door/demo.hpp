// The cabinet-door demonstration's core: one trial (a cabinet, the vision estimate, the five
// steps on the simulated LWA3) and the Monte Carlo over randomised cabinets. main.cpp adds the
// command line, the report, JSON, CSV and plots; tests/demo runs small cases.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/tasks/door_opening.hpp>

#include "forcesense_sim/cabinet.hpp"
#include "forcesense_sim/door_rig.hpp"
#include "forcesense_sim/wrench_faults.hpp"

namespace door_demo {

/// Settings of one trial.
struct TrialOptions {
  std::uint64_t seed = 1;                 ///< draws the cabinet, the vision error, bias and noise
  double vision_position = 0.02;          ///< vision error bound [m]
  double vision_angle = 0.0872664625997;  ///< vision error bound (5°) [rad]
  double max_time = 120.0;                ///< simulated time limit [s]
  bool log = false;                       ///< keep the per-cycle log (CSV, plots)
  double centring_gain = 0.02;            ///< the rig IK's null-space centring, per step
  double parking_error = 0.02;  ///< bound of the base's parking error per horizontal axis [m]
  /// Parkings tried: the base is parked again while the start pose is out of the arm's reach
  int max_parkings = 3;
  bool push_doors = false;  ///< the doors swing away from the robot (the push policy opens them)
  /// The latches are knobs turned by a lever (`sim::make_knob`; the `TurnKnob` policy)
  bool knob_latches = false;
  std::vector<forcesense::sim::Fault> faults;  ///< injected on the F/T samples (wrench_faults.hpp)
  std::vector<forcesense::sim::Push> pushes;   ///< true contact pushes on the hand
};

/// One logged cycle.
struct LogRow {
  double t = 0.0;                                     ///< [s]
  int step = 0;                                       ///< 0..4
  double force = 0.0;                                 ///< measured force norm [N]
  double true_force = 0.0;                            ///< true contact force norm [N]
  double door_angle = 0.0;                            ///< true door angle [rad]
  Eigen::Vector3d palm = Eigen::Vector3d::Zero();     ///< true palm position, world [m]
  Eigen::Vector3d command = Eigen::Vector3d::Zero();  ///< commanded palm position, world [m]
};

/// One trial's outcome against the truth.
struct TrialResult {
  std::uint64_t seed = 0;
  forcesense::sim::CabinetParams cabinet;
  forcesense::sim::VisionEstimate vision;
  bool success = false;            ///< door open to 90° without a stop
  int parkings = 1;                ///< parkings until the start pose was in reach
  std::string stop_step;           ///< the step that stopped (empty on success)
  std::string reason;              ///< why ("" on success), with what the sample checks found
  forcesense::DoorStatus status;   ///< the task's last status (findings, forces, times)
  int steps_reached = 0;           ///< 1..5
  double plane_angle_error = 0.0;  ///< |found face direction - true| [rad]
  double latch_error = 0.0;        ///< |found latch point - true| [m] (NaN if not found)
  double true_latch_turn = 0.0;    ///< the knob's largest turn in step 3 (true; 0: no knob) [rad]
  Eigen::Vector2d true_hinge = Eigen::Vector2d::Zero();  ///< [m]
  double true_radius = 0.0;       ///< fixed fingertip's distance from the hinge at the hook [m]
  double hinge_error = 0.0;       ///< prior fit centre error [m] (NaN if none)
  double radius_error = 0.0;      ///< prior fit radius - truth [m]
  double hinge_error_pull = 0.0;  ///< the prior fit's error at the end of step 4 [m]
  double hyper_error_pull = 0.0;  ///< free Hyper fit on the same step-4 arc [m] (Inf if refused)
  Eigen::Vector2d pull_hinge = Eigen::Vector2d::Zero();   ///< prior fit's centre, end of step 4
  double pull_radius = 0.0;                               ///< its radius [m]
  Eigen::Vector2d hyper_hinge = Eigen::Vector2d::Zero();  ///< Hyper fit's centre (step-4 arc)
  double hyper_radius = 0.0;                              ///< its radius [m] (0 if refused)
  double pull_angle = 0.0;                                ///< angle reached in step 4 [rad]
  double palm_turn = 1.0;        ///< the plan's palm turn in step 5 (`DoorConfig::open_turn`)
  double open_palm_turn = 0.0;   ///< the palm's true turn in step 5 (horizontal) [rad]
  double open_door_turn = 0.0;   ///< the door's true turn in step 5 [rad]
  double open_pair_force = 0.0;  ///< largest force on fingertip 1 or 2 in step 5, curled [N]
  bool side_correct = false;     ///< the hinge side found is the true one
  double door_angle = 0.0;       ///< true door angle at the end [rad]
  double max_true_force = 0.0;   ///< largest true contact force norm [N]
  std::array<double, 5> max_true_force_step{};  ///< per step [N]
  double overshoot = 0.0;  ///< largest measured force above its step's limit [N] (0 if none)
  double sim_time = 0.0;   ///< simulated time [s]
  std::vector<Eigen::Vector2d> arc;  ///< recorded arc [m]
  std::size_t pull_points = 0;       ///< arc points at the end of step 4
  std::vector<LogRow> log;           ///< when TrialOptions::log
};

/// Runs one trial.
TrialResult run_trial(const TrialOptions& options);

/// Monte Carlo summary.
struct MonteCarlo {
  int trials = 0;
  int successes = 0;
  double success_rate = 0.0;
  double hinge_median = 0.0;  ///< prior fit, end of step 4 [m]
  double hinge_p95 = 0.0;
  double hyper_median = 0.0;  ///< free Hyper fit, same arcs [m]
  double hyper_p95 = 0.0;
  double final_hinge_median = 0.0;  ///< prior fit on the whole arc (steps 4 and 5) [m]
  double final_hinge_p95 = 0.0;
  double max_force = 0.0;       ///< largest measured force norm over all trials and steps [N]
  double max_true_force = 0.0;  ///< largest true contact force [N]
  double max_overshoot = 0.0;   ///< largest measured force above its step's limit [N]
  double side_correct_rate = 0.0;
  int reparked = 0;      ///< trials whose base was parked more than once
  double seconds = 0.0;  ///< wall time [s]

  struct Failure {
    std::uint64_t seed;
    std::string step;
    std::string reason;
  };

  std::vector<Failure> failures;
  std::vector<TrialResult> results;  ///< without logs
};

/// Runs `trials` trials with seeds seed, seed + 1, ...; `progress(done, total)` after each.
MonteCarlo run_monte_carlo(std::uint64_t seed,
                           int trials,
                           const TrialOptions& base,
                           const std::function<void(int, int)>& progress);

/// Quantile of `v` (linear interpolation; Inf values sort last). `v` is copied.
double quantile(std::vector<double> v, double q);

}  // namespace door_demo
