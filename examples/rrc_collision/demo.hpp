// The thesis' collision-detection demonstration on the simulated RRC K1207i, as a library the
// program (main.cpp) and the tests (tests/demo) call: calibration, model validation, thresholds,
// collision run, detectability and fault run, each returning what it found.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/sensitivity.hpp>
#include <forcesense/sensors/calibration.hpp>

#include "forcesense_sim/scenario.hpp"
#include "forcesense_sim/sensor.hpp"

namespace rrc_demo {

namespace sim = forcesense::sim;
using JointVector = sim::JointVector;
using Calibration = forcesense::JointTorqueCalibration<7>;
using Config = forcesense::CollisionConfig<JointVector>;

/// Sizes of the scenario; the defaults are the program's, the tests use smaller ones.
struct Options {
  std::uint64_t seed = 1;    ///< every random number derives from it
  int rest_samples = 15000;  ///< samples per known-load reading (300 s at 50 Hz)
  double sweep_speed = 0.2;  ///< offset sweeps [rad/s]
  int free_moves = 150;      ///< moves of the threshold-tuning free motion
  int check_moves = 24;      ///< moves of the independent free-motion check
  int collision_moves = 60;  ///< moves of the collision run
  int fault_moves = 16;      ///< moves of the fault run
  double margin = 1.5;       ///< factor on the tuned thresholds and band
  double band_margin = 2.0;  ///< factor on the tuned motion band (its scale is a quantile)
  std::function<void(const std::string&, double)> progress;  ///< step name, fraction done
};

/// Step 1, one joint.
struct CalibrationRow {
  int joint = 0;                ///< 1..7
  double gain_true = 0.0;       ///< [N m per count]
  double gain_est = 0.0;        ///< known-load gain [N m per count]
  double gain_rel_std = 0.0;    ///< its 1 sigma, relative
  bool gain_trusted = false;    ///< the library's verdict
  double offset_true = 0.0;     ///< [N m]
  double offset_est = 0.0;      ///< sweep offset, mean of both directions [N m]
  double offset_std = 0.0;      ///< its 1 sigma [N m]
  bool offset_trusted = false;  ///< both directions trusted
  double friction_est = 0.0;    ///< half the difference of the two directions [N m]
  std::string offset_method;    ///< "full turn", "partial range" or "none"
  double ls_gain = 0.0;         ///< joint least-squares fit [N m per count]
  double ls_offset = 0.0;       ///< [N m]
  bool ls_trusted = false;      ///< the library's verdict
  std::string message;          ///< why something is not trusted

  [[nodiscard]] bool trusted() const { return gain_trusted && offset_trusted; }
};

/// Step 2: the model in one calibration configuration.
struct ModelCheck {
  std::string name;                            ///< which configuration
  JointVector q = JointVector::Zero();         ///< [rad]
  JointVector model = JointVector::Zero();     ///< gravity model [N m]
  JointVector measured = JointVector::Zero();  ///< calibrated mean reading at rest [N m]
};

/// Largest |measured - modelled| of a free motion per joint, split by what the arm was doing.
struct ResidualStats {
  JointVector rest = JointVector::Zero();          ///< commanded at rest [N m]
  JointVector cruise = JointVector::Zero();        ///< moving, |qdd| below a quarter of its peak
  JointVector accelerating = JointVector::Zero();  ///< |qdd| above a quarter of its peak
  JointVector rms = JointVector::Zero();           ///< over the whole motion
  double duration_s = 0.0;                         ///< of the motion
};

/// Step 3: thresholds from the free-motion residuals (per 10-sample data point).
struct Tuning {
  std::size_t points = 0;                           ///< data points of the tuning log
  double margin = 0.0;                              ///< factor on the largest error
  double band_margin = 0.0;                         ///< factor on the tuned band
  double quantile_rate = 0.0;                       ///< target false alarms per data point
  JointVector max_error = JointVector::Zero();      ///< largest |residual| (fit part) [N m]
  JointVector thesis_method = JointVector::Zero();  ///< max error x margin [N m]
  JointVector quantile = JointVector::Zero();       ///< quantile method [N m]
  double rate_held_back_max = 0.0;                  ///< held-back rate of the used thresholds
  double rate_held_back_quantile = 0.0;             ///< held-back rate, quantile method
  Config band;                                      ///< the best detector's band
  double rate_held_back_band = 0.0;                 ///< held-back rate of the band
  std::string held_back;                            ///< which part was held back
  double check_duration_s = 0.0;                    ///< independent free-motion check run
  int check_false_alarms_thesis = 0;                ///< alarms of the thesis detector on it
  int check_false_alarms_best = 0;                  ///< alarms of the best detector on it
  std::string error;                                ///< a tuning refusal, if any
};

/// Step 5: the largest force that might go undetected at the flange origin.
struct Detectability {
  JointVector q = JointVector::Zero();           ///< pose where the worst case is largest [rad]
  JointVector thresholds = JointVector::Zero();  ///< thresholds used [N m], joint 7 +Inf
  double x = 0.0;                                ///< along base x, largest over the run [N]
  double y = 0.0;                                ///< along base y [N]
  double z = 0.0;                                ///< along base z [N]
  double worst = 0.0;                            ///< worst direction, largest over the run [N]
  double worst_median = 0.0;                     ///< median over the run's poses [N]
  forcesense::Vector3 worst_direction = forcesense::Vector3::Zero();  ///< at that pose
  int limiting_joint = 0;                                             ///< 1-based
  double table_6_4_worst = 0.0;  ///< the same pose with Table 6-4's thresholds [N]
  double table_6_4_x = 0.0;      ///< along x with Table 6-4's thresholds [N]
  double table_6_4_y = 0.0;
  double table_6_4_z = 0.0;
  std::vector<forcesense::DetectabilityPoint> map;  ///< along the links at that pose
};

/// One detector's result on the collision run.
struct Missed {
  int event = 0;                ///< index of the true collision
  int body = 0;                 ///< link
  double force_n = 0.0;         ///< magnitude
  double duration_s = 0.0;      ///< how long it pushed
  double undetectable_n = 0.0;  ///< largest undetected force for its point and direction
  bool moving = false;          ///< the arm was commanded to move at the onset
  std::string reason;           ///< why it was missed
};

struct DetectorOutcome {
  std::string name;            ///< which detector
  std::string why;             ///< what it is
  Config config;               ///< its configuration
  int injected = 0;            ///< true collisions
  int detected = 0;            ///< of them, detected
  int eligible = 0;            ///< long and strong enough to be promised (see the test)
  int eligible_detected = 0;   ///< of them, detected
  std::vector<Missed> missed;  ///< the others
  int false_alarms = 0;        ///< alarms outside every collision
  double false_alarms_per_minute = 0.0;
  double latency_median_s = 0.0;  ///< onset to alarm
  double latency_max_s = 0.0;
  std::vector<double> alarms_s;  ///< alarm times
};

/// Step 6: one injected fault, and the two collisions injected with it: one that starts inside
/// the fault's window and one shortly after it.
struct FaultOutcome {
  sim::Fault fault;               ///< what was injected
  bool stopped = false;           ///< a stop verdict followed within the fault (+ 0.5 s)
  double latency_s = 0.0;         ///< fault start to the first stop
  std::string verdict;            ///< the stop's verdict
  int ok_on_faulty = 0;           ///< fresh "ok" verdicts computed from faulty samples
  int ok_after_stop = 0;          ///< of them, after its own first stop (no collision)
  int during = -1;                ///< index into Result::fault_collisions of the one during, or -1
  bool during_stopped = false;    ///< a stop verdict while it pushed (+ 0.25 s)
  std::string during_verdict;     ///< that stop's verdict
  double during_latency_s = 0.0;  ///< its onset to that stop
  int during_ok_on_faulty = 0;    ///< fresh "ok" verdicts on faulty samples while it pushed
  int after = -1;                 ///< index of the one after the window, or -1
  bool after_detected = false;    ///< a collision verdict while it pushed (+ 0.25 s)
  bool after_held = false;        ///< that verdict held the arm from an earlier stop (no new alarm)
  double after_latency_s = 0.0;   ///< its onset to that verdict

  /// Collisions of this fault with neither a stop (during) nor a detection (after).
  [[nodiscard]] int lost() const {
    return (during >= 0 && !during_stopped ? 1 : 0) + (after >= 0 && !after_detected ? 1 : 0);
  }
};

/// Step 6 per fault kind.
struct FaultKindSummary {
  sim::FaultKind kind = sim::FaultKind::nan;
  int injected = 0;
  int stopped = 0;
  double latency_max_s = 0.0;  ///< slowest first stop
  int ok_after_stop = 0;       ///< fresh ok verdicts on faulty data after the fault's stop
  int during = 0;              ///< collisions during a fault window
  int during_stopped = 0;      ///< of them, covered by a stop verdict
  int after = 0;               ///< collisions after a fault window
  int after_detected = 0;      ///< of them, detected as collisions
  int lost = 0;                ///< during not stopped + after not detected
};

/// Per-kind totals of `faults`, one entry per kind in `sim::FaultKind` order.
std::vector<FaultKindSummary> summarise(const std::vector<FaultOutcome>& faults);

/// One logged 50 Hz sample for the plots and CSV files.
struct LogRow {
  double t = 0.0;
  JointVector q = JointVector::Zero();
  JointVector measured = JointVector::Zero();  ///< calibrated [N m]
  JointVector model = JointVector::Zero();     ///< the detector's internal model [N m]
  JointVector band = JointVector::Zero();      ///< the detector's band at that moment [N m]
  int collision = -1;                          ///< true collision index or -1
  int verdict = 0;                             ///< forcesense::Verdict as int
};

struct Result {
  std::uint64_t seed = 0;
  std::vector<CalibrationRow> calibration;
  Calibration used;  ///< the calibration the later steps use (known-load gains, sweep offsets)
  std::vector<ModelCheck> model_check;
  ResidualStats free_motion;
  JointVector thresholds_thesis = JointVector::Zero();  ///< Table 6-4 [N m], joint 7 +Inf
  JointVector thresholds = JointVector::Zero();         ///< the thesis' detector's [N m]
  Tuning tuning;
  std::vector<DetectorOutcome> detectors;  ///< thesis first, then the best
  std::vector<sim::Collision> collisions;
  Detectability detectability;
  std::vector<FaultOutcome> faults;
  std::vector<sim::Collision> fault_collisions;  ///< ground truth of the fault run
  std::vector<LogRow> collision_log;             ///< the thesis detector on the collision run
  std::vector<LogRow> free_log;  ///< the thesis detector on the free-motion check run
  double wall_time_s = 0.0;
};

/// The whole demonstration.
Result run(const Options& options);

/// The collision detector loop over a sample stream (guards, calibration, isolation, bands).
/// `dynamic` subtracts the library's rigid-body model (point masses, commanded qd, qdd) as well.
struct MonitorRun {
  std::vector<double> alarms_s;      ///< collision latches (each holds the arm until re-armed)
  std::vector<double> collisions_s;  ///< every fresh collision verdict: latches and holds
  std::vector<double> stops_s;       ///< every stop verdict (collision or sensor fault)
  std::vector<int> stop_verdicts;    ///< their verdicts
  std::vector<int> ok_on_faulty;     ///< per fault index: fresh ok verdicts on faulty data
  std::vector<std::pair<double, int>> ok_faulty;            ///< each of them: (time, fault index)
  std::vector<std::pair<double, int>> ok_collision_faulty;  ///< (time, collision index): fresh
                                                            ///< ok on faulty colliding samples
  std::vector<LogRow> log;                                  ///< per sample (when asked)
};

MonitorRun monitor(const std::vector<sim::RawSample>& stream,
                   const Calibration& cal,
                   const Config& config,
                   bool dynamic,
                   std::size_t faults,
                   bool keep_log);

}  // namespace rrc_demo
