/// \file
/// \brief `DoorOpening<ChainT, Latch>`: the thesis' cabinet-door procedure as a per-cycle state
/// machine over five steps (vision estimate, touch and align, lift the latch, pull ajar while
/// fitting the hinge, open to 90°), with a force limit per step and the threshold monitor's stop
/// in every step.
///
/// Source: thesis section 6.2 and shared/data/thesis/cabinet_demo.md (frames, steps, the 4 lbf
/// limit, 0.7 lbf normal force, 3 lbf lifting force, 0.05 °/in·lbf alignment gain).
///
/// Frames: "world" is the chain's world (`ChainT::T_world_base`), the thesis' Global frame, with
/// gravity along -z and the hinge axis vertical (the thesis' assumption). The command is the pose
/// of the chain's tool frame (the end effector: the palm centre, x toward the fixed finger) in
/// the world; a position-controlled arm follows it through `DifferentialIk`. Forces are those
/// the environment exerts on the hand, as the wrist sensor reports them after `isolate()`.
///
/// Per cycle the caller:
///   1. updates the `ChainState` from the measured joints and isolates the wrench (bias from the
///      tare the task asks for at the start of step 2, `DoorStatus::tare_request`);
///   2. calls `step()`, which checks the wrench against the step's limits (`ThresholdMonitor`),
///      returns the next end-effector pose, the hand request (`DoorOutput::curl_pair`) and the
///      status with what has been found;
///   3. outside the real-time part (it allocates), calls `refit()` when `fit_due()`: the
///      circle-through-the-first-contact fit with the face-direction prior
///      (`world/fit/circle_prior.hpp`), whose result the following cycles use.
/// A stop (force limit, sensor fault, the arm not following, a step's time or travel exhausted)
/// is final: the command holds the measured pose and the status names the reason.
///
/// The door policy (`DoorConfig::swing`) says which way the door opens: a pull door is pulled by
/// the handle, a push door pushed by the face; the latch policy (`Latch`, tasks/latch.hpp: lift a
/// release, turn a knob) how step 3 frees it and what force steps 4 and 5 keep on it. Step 5 keeps
/// the fixed finger on the handle to 90° (the thesis reaches behind the door instead). With
/// `DoorConfig::open_turn` < 1 the palm turns less than the door, so the wrist sweeps less of the
/// arm's reach; fingers 1 and 2 are curled first so that they stay off the face.
///
/// \code
///   auto task = forcesense::DoorOpening<Arm>::make(wrist, config, vision);   // setup
///   // per cycle:
///   const auto out = task->step(isolated, state, stamp);
///   if (out.status.stopped) { hold(); }           // out.status.reason says why
///   command(out.T_world_ee);                        // the arm follows through the IK
///   hand.curl_pair(out.curl_pair);                  // fingers 1 and 2 (step 5, open_turn < 1)
///   if (task->fit_due()) { (void)task->refit(); }   // outside the real-time part
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/threshold.hpp>
#include <forcesense/safety/verdict.hpp>
#include <forcesense/sensors/six_axis.hpp>
#include <forcesense/tasks/latch.hpp>
#include <forcesense/world/fit/circle_prior.hpp>

namespace forcesense {

/// \brief The five steps of the cabinet procedure (thesis 6.2).
enum class DoorStep : std::uint8_t {
  vision = 0,      ///< 1: move to the pose in front of the latch that the vision estimate gives
  touch = 1,       ///< 2: tare, approach the face, align to it by nulling the vertical torque
  lift_latch = 2,  ///< 3: slide up keeping the normal force, find the latch, keep lifting it
  pull_ajar = 3,   ///< 4: pull from the face (push into it: `DoorSwing`) on the arc; fit the hinge
  open = 4,  ///< 5: follow the fitted arc about the hinge to the opening angle (see `open_turn`)
};

/// \brief Number of steps.
inline constexpr std::size_t door_step_count = 5;

/// \brief Short name of a step, for reports.
constexpr const char* to_string(DoorStep s) noexcept {
  switch (s) {
    case DoorStep::vision:
      return "vision";
    case DoorStep::touch:
      return "touch";
    case DoorStep::lift_latch:
      return "lift_latch";
    case DoorStep::pull_ajar:
      return "pull_ajar";
    case DoorStep::open:
      return "open";
  }
  return "unknown";
}

/// \brief Door policy: which way the door swings open, seen from the robot. The hinge side is
/// not set: step 4 finds it from the arc's curvature.
enum class DoorSwing : std::uint8_t {
  pull,  ///< toward the robot: step 4 pulls the handle away from the face at `pull_speed`
  push,  ///< away from it: step 4 pushes the face at `pull_speed`, at most with `normal_force`
};

/// \brief The vision estimate of step 1: the latch point the operator clicked and the face
/// direction from the line fitted to the cloud points beside it (thesis step 1).
struct DoorVision {
  Vector3 latch = Vector3::Zero();       ///< latch point (Workpiece origin), world [m]
  Vector3 into_face = Vector3::UnitX();  ///< horizontal direction into the door face, world
  double position_error = 0.02;          ///< bound on the latch point's error [m] (start offset)
};

/// \brief Settings of the procedure. Numbers from thesis/cabinet_demo.md where it gives them.
///
/// Invariant (checked by `make`): every limit, gain, speed and time is finite and > 0, the
/// fingertip geometry is finite, `min_pull_angle < max_pull_angle < open_angle <= pi`,
/// `0 <= open_turn <= 1` and `curl_time >= 0` (finite).
struct DoorConfig {
  double cycle_period = 0.002;  ///< control period [s]
  /// Force-norm limit per step (thesis: 4 lbf in steps 2-5; the same for step 1) [N]
  std::array<double, door_step_count> force_limit{units::from_lbf(4.0), units::from_lbf(4.0),
                                                  units::from_lbf(4.0), units::from_lbf(4.0),
                                                  units::from_lbf(4.0)};
  double contact_level = units::from_lbf(0.35);  ///< force norm reported as contact [N]
  double touch_force = units::from_lbf(0.35);    ///< normal force that ends the approach [N]
  double normal_force = units::from_lbf(0.7);    ///< normal force kept on the face [N]
  /// Alignment gain: yaw increment per cycle per vertical moment (0.05 °/in·lbf, thesis)
  /// [rad/(N·m)]
  double align_gain = units::from_deg(0.05) / units::from_inlbf(1.0);
  double align_tolerance = units::from_inlbf(0.15);  ///< |vertical moment| counted as aligned [N·m]
  double align_time = 0.3;  ///< time aligned and at the normal force before step 3 [s]
  double force_tolerance = units::from_lbf(0.2);  ///< |normal force error| counted as held [N]
  /// Force loop gain: position increment per cycle per force error (proportional only) [m/N]
  double force_gain = 1.5e-5;
  double free_speed = 0.05;  ///< free-motion speed (step 1) [m/s]
  /// Turn rate of the free motion (step 1), and the most the alignment (step 2) and the pull
  /// (step 4) may turn the hand [rad/s]
  double free_turn_rate = 0.5;
  double approach_speed = 0.01;  ///< approach speed along the palm normal (step 2) [m/s]
  /// The approach (step 2) waits while the measured tool is this far behind the command, so an
  /// arm held up on the way never runs into the face at its catching-up speed [m]
  double approach_lead = 0.001;
  double pull_speed = 0.02;      ///< pull speed (step 4) [m/s]
  double open_speed = 0.03;      ///< speed along the arc (step 5) [m/s]
  double start_below = 0.01;     ///< thesis: 10 mm below the latch (the vision bound is added) [m]
  double start_back = 0.05;      ///< thesis: 50 mm back from the face [m]
  double settle_time = 0.3;      ///< still time before the tare [s]
  double max_approach = 0.12;    ///< approach travel after which the face counts as missing [m]
  double tracking_limit = 0.02;  ///< largest command-to-measured distance before a stop [m]
  double step_timeout = 30.0;    ///< longest time any one step may take [s]
  /// Fingertip sphere centres in the end-effector frame (BH8 kinematics at the task's finger
  /// angles) [m]; tip 3 is the fixed finger's, which meets the latch release.
  std::array<Vector3, 3> tips{Vector3::Zero(), Vector3::Zero(), Vector3::Zero()};
  double tip_radius = 0.012;  ///< radius of the rounded fingertips [m]
  double arc_spacing = 1e-3;  ///< distance between recorded arc points [m]
  int fit_every = 5;          ///< new arc points between fits
  double point_sd = 0.0;      ///< arc point noise for the fit [m]; 0 = estimate from the data
  double direction_sd = units::from_deg(0.5);  ///< face direction uncertainty for the prior [rad]
  double hinge_sd_limit = 0.005;  ///< pull until the hinge centre's largest sd is below [m]
  double min_side_sigmas = 3.0;   ///< pull until the hinge side is this sure
  double min_pull_angle = units::from_deg(5.0);  ///< pull at least this far [rad]
  /// And at least this far from where the pull started: short arcs bend with the force loop's
  /// transients more than with the door [m]
  double min_pull_distance = 0.05;
  /// Then open anyway, once `min_pull_distance` is pulled too [rad]
  double max_pull_angle = units::from_deg(30.0);
  double open_angle = units::from_deg(90.0);  ///< opening angle that ends step 5 [rad]
  DoorSwing swing = DoorSwing::pull;          ///< the door policy
  /// Fraction of the door's turn in step 5 that the palm turns with, in [0, 1]. Below 1 the
  /// task first asks the hand to curl fingers 1 and 2 out of the way (`DoorOutput::curl_pair`)
  /// and holds `curl_time` for it: the fixed finger keeps the handle while the palm lags the
  /// door, so the wrist sweeps less of the arm's reach. 1: the palm keeps facing the door.
  double open_turn = 1.0;
  double curl_time = 1.0;  ///< time step 5 holds still while fingers 1 and 2 curl [s]
};

/// \brief What the procedure has found so far (world frame, SI).
struct DoorFindings {
  bool plane_found = false;                 ///< step 2 done
  Vector3 plane_point = Vector3::Zero();    ///< a point of the face (fingertip contacts) [m]
  Vector3 plane_normal = Vector3::UnitX();  ///< horizontal unit normal into the face
  Vector3 face_x = Vector3::UnitY();  ///< horizontal unit direction along the face (Workpiece x)
  bool latch_found = false;           ///< step 3 met the latch
  Vector3 latch_point = Vector3::Zero();  ///< where the fingertip met the latch [m]
  double latch_turn = 0.0;   ///< the latch's turn in step 3 (`TurnKnob`; 0 for `LiftRelease`) [rad]
  bool hinge_found = false;  ///< a hinge fit is held
  Eigen::Vector2d hinge = Eigen::Vector2d::Zero();  ///< hinge axis position (x, y) [m]
  double radius = 0.0;                              ///< fitted radius of the grasp point's arc [m]
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of (hinge x, hinge y, radius) [m²]
  double hinge_sd = std::numeric_limits<double>::infinity();  ///< largest sd of the centre [m]
  HingeSide side = HingeSide::left;  ///< hinge side seen from the robot facing the door
  double side_sigmas = 0.0;          ///< how sure the side is (radius over its sd)
  int arc_points = 0;                ///< arc points recorded
  int fits = 0;                      ///< hinge fits run
  double angle = 0.0;                ///< opening angle reached [rad]
};

/// \brief The status of one cycle.
struct DoorStatus {
  DoorStep step = DoorStep::vision;  ///< the active step (at a stop: the step that stopped)
  bool done = false;                 ///< the door is open to `open_angle`
  bool stopped = false;              ///< a safe stop: final, see `reason`
  Verdict verdict = Verdict::ok;     ///< the threshold monitor's verdict this cycle
  const char* reason = "";           ///< why it stopped (static text), else ""
  bool tare_request = false;         ///< hold still: tare the sensor now and call `tare_done()`
  double force = 0.0;                ///< this cycle's force norm [N] (NaN on a fault)
  std::array<double, door_step_count> max_force{};  ///< largest force norm per step [N]
  std::array<double, door_step_count> step_time{};  ///< time spent per step [s]
  DoorFindings findings;                            ///< what has been found
};

/// \brief One cycle's output: the next end-effector pose, the hand request and the status.
struct DoorOutput {
  Isometry3 T_world_ee = Isometry3::Identity();  ///< commanded tool pose in the world [m]
  /// Curl fingers 1 and 2 (the spreading pair) fully, away from the door; the fixed finger stays.
  /// Set from step 5's start when `DoorConfig::open_turn` < 1, and kept after a stop.
  bool curl_pair = false;
  DoorStatus status;  ///< step, stop, findings
};

/// \brief The cabinet procedure (see the file comment).
///
/// Invariants: the configuration passed `make()`; the arc buffer holds at most `arc_capacity`
/// points; once `stopped` or `done`, the command holds and nothing changes.
/// \tparam ChainT a `Chain<Robot>` whose tool frame is the end effector
/// \tparam Latch  the latch policy (tasks/latch.hpp: `LiftRelease`, `TurnKnob`)
template <class ChainT, DoorLatch Latch = LiftRelease>
class DoorOpening {
 public:
  using Wrist = SixAxisWrist<ChainT>;                ///< the wrist sensor policy
  using Monitor = ThresholdMonitor<Wrist>;           ///< per-step force limits
  static constexpr std::size_t arc_capacity = 1024;  ///< arc buffer size (points)

  /// \brief Checks the settings and builds the task.
  /// \param[in] wrist  the wrist sensor (its frame reads the wrench; its range bounds the limits)
  /// \param[in] config the settings
  /// \param[in] vision the step-1 estimate
  /// \param[in] latch  the latch policy's settings
  /// \return the task, or an error naming the setting
  static Expected<DoorOpening> make(const Wrist& wrist,
                                    const DoorConfig& config,
                                    const DoorVision& vision,
                                    const Latch& latch = {}) {
    const auto bad = [](const std::string& what) {
      return make_error(Errc::invalid_argument, "door opening: " + what);
    };
    const DoorConfig& c = config;
    const auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
    for (const double v :
         {c.cycle_period,   c.contact_level,   c.touch_force,    c.normal_force,
          c.align_gain,     c.align_tolerance, c.align_time,     c.force_tolerance,
          c.force_gain,     c.free_speed,      c.free_turn_rate, c.approach_speed,
          c.approach_lead,  c.pull_speed,      c.open_speed,     c.start_below,
          c.start_back,     c.settle_time,     c.max_approach,   c.tracking_limit,
          c.step_timeout,   c.tip_radius,      c.arc_spacing,    c.direction_sd,
          c.hinge_sd_limit, c.min_side_sigmas, c.min_pull_angle, c.min_pull_distance,
          c.max_pull_angle, c.open_angle}) {
      if (!pos(v)) {
        return bad("every limit, gain, speed, distance and time must be finite and > 0");
      }
    }
    if (!(c.point_sd >= 0.0) || !std::isfinite(c.point_sd) || c.fit_every < 1) {
      return bad("point_sd must be finite and >= 0, fit_every >= 1");
    }
    if (c.swing != DoorSwing::pull && c.swing != DoorSwing::push) {
      return bad("swing must be DoorSwing::pull or DoorSwing::push");
    }
    if (!(c.open_turn >= 0.0 && c.open_turn <= 1.0) || !(c.curl_time >= 0.0) ||
        !std::isfinite(c.curl_time)) {
      return bad("need 0 <= open_turn <= 1 and a finite curl_time >= 0 [s]");
    }
    if (!(c.min_pull_angle < c.max_pull_angle && c.max_pull_angle < c.open_angle &&
          c.open_angle <= std::numbers::pi)) {
      return bad("need min_pull_angle < max_pull_angle < open_angle <= pi");
    }
    if (const char* why = latch.check()) {
      return bad(why);
    }
    for (const auto& t : c.tips) {
      if (!t.allFinite()) {
        return bad("fingertip positions must be finite");
      }
    }
    if (!vision.latch.allFinite() || !vision.into_face.allFinite() ||
        !(Eigen::Vector2d(vision.into_face.x(), vision.into_face.y()).norm() > 1e-6) ||
        !(vision.position_error >= 0.0) || !std::isfinite(vision.position_error)) {
      return bad("the vision estimate must be finite with a horizontal face direction");
    }
    std::vector<ThresholdProfile<Vector6>> profiles;
    for (std::size_t k = 0; k < door_step_count; ++k) {
      ThresholdProfile<Vector6> p;
      p.force_upper = c.force_limit[k];
      p.force_lower = std::min(c.contact_level, 0.5 * c.force_limit[k]);
      profiles.push_back(p);
    }
    auto monitor = Monitor::make(wrist, std::move(profiles));
    if (!monitor) {
      return Error{monitor.code(), "door opening: " + monitor.error().message};
    }
    DoorOpening t(wrist, c, vision, latch, std::move(*monitor));
    return t;
  }

  /// \brief One control cycle.
  ///
  /// Stops (final; the command holds the measured pose) when: the wrench is not ok or the state
  /// is not valid or `stamp` is not finite (`sensor_fault`); a force passes the step's limit
  /// (`collision`); the measured tool is more than `tracking_limit` from the last command; a
  /// step runs out of time or travel (the face or the latch not found, no hinge fit).
  /// \param[in] wrench this cycle's isolated wrench [N, N·m], sensor frame
  /// \param[in] state  this cycle's chain state (measured joints)
  /// \param[in] stamp  the sample's time [s]
  /// \return the next end-effector pose and the status
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] DoorOutput step(const Isolated<Vector6>& wrench,
                                const ChainState<ChainT>& state,
                                double stamp) noexcept {
    DoorOutput out;
    if (!started_) {
      started_ = true;
      t_step_ = stamp;
      if (state.valid()) {
        T_cmd_ = world_tool(state);
      }
    }
    if (status_.stopped || status_.done) {
      out.T_world_ee = T_cmd_;
      out.curl_pair = curl_;
      out.status = status_;
      return out;
    }
    const auto decision = monitor_.update(wrench, stamp);
    status_.verdict = decision.verdict;
    status_.tare_request = false;
    const std::size_t k = static_cast<std::size_t>(status_.step);
    if (!state.valid() || !std::isfinite(stamp) || decision.verdict == Verdict::sensor_fault) {
      status_.force = std::numeric_limits<double>::quiet_NaN();
      return stop(state, "sensor fault: the wrench, the joint state or the time stamp is bad");
    }
    const Isometry3 T_w_ee = world_tool(state);
    const Isometry3 T_w_s = state.chain().T_world_base * wrist_.T_base_sensor(state);
    f_ = T_w_s.linear() * wrench.value.template head<3>();
    n_ = T_w_s.linear() * wrench.value.template tail<3>();
    status_.force = f_.norm();
    status_.max_force[k] = std::max(status_.max_force[k], status_.force);
    status_.step_time[k] = stamp - t_step_;
    if (must_stop(decision.verdict)) {
      return stop(state, "force limit of the step exceeded");
    }
    if ((T_w_ee.translation() - T_cmd_.translation()).norm() > c_.tracking_limit) {
      return stop(state, "the arm does not follow the command");
    }
    if (stamp - t_step_ > c_.step_timeout) {
      return stop(state, "the step ran out of time");
    }
    const char* failure = nullptr;
    switch (status_.step) {
      case DoorStep::vision:
        failure = run_vision(T_w_ee, stamp);
        break;
      case DoorStep::touch:
        failure = run_touch(T_w_ee, stamp);
        break;
      case DoorStep::lift_latch:
        failure = run_lift(T_w_ee, stamp);
        break;
      case DoorStep::pull_ajar:
        failure = run_pull(T_w_ee, stamp);
        break;
      case DoorStep::open:
        failure = run_open(T_w_ee, stamp);
        break;
    }
    if (failure != nullptr) {
      return stop(state, failure);
    }
    out.T_world_ee = T_cmd_;
    out.curl_pair = curl_;
    out.status = status_;
    return out;
  }

  /// \brief Confirms that the tare asked for by `tare_request` is in place (isolated wrenches
  /// from the next cycle on use it).
  /// \note Real-time: noexcept, no allocation.
  void tare_done() noexcept { tared_ = true; }

  /// \brief True when enough new arc points are recorded for another hinge fit.
  [[nodiscard]] bool fit_due() const noexcept {
    return arc_count_ >= 6 && arc_count_ - fitted_count_ >= static_cast<std::size_t>(c_.fit_every);
  }

  /// \brief Fits the hinge to the recorded arc: circle through the first point with the face
  /// direction of step 2 as the prior (`fit_circle_with_prior`); the next cycles use the result.
  /// \return ok, or the fit's error (the previous fit, if any, stays in use)
  /// \note Setup-class: allocates; call it outside the real-time part.
  Status refit() {
    fitted_count_ = arc_count_;
    if (arc_count_ < 3) {
      return make_error(Errc::too_few_samples, "door opening: fewer than 3 arc points");
    }
    CirclePrior prior;
    prior.point = arc_[0];
    prior.point_sd = c_.point_sd;
    prior.direction = Eigen::Vector2d(face_x_.x(), face_x_.y());
    prior.direction_sd = c_.direction_sd;
    prior.facing = Eigen::Vector2d(into_.x(), into_.y());
    CircleFitOptions options;
    options.point_sd = c_.point_sd;
    const auto fit = fit_circle_with_prior(arc().subspan(1), prior, options);
    if (!fit) {
      return fit.error();
    }
    DoorFindings& f = status_.findings;
    f.hinge_found = true;
    f.hinge = fit->circle.centre;
    f.radius = fit->circle.radius;
    f.covariance = fit->circle.covariance;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es;  // closed form (see isolate_collision)
    es.computeDirect(fit->circle.centre_covariance(), Eigen::EigenvaluesOnly);
    f.hinge_sd = std::sqrt(std::max(es.eigenvalues()(1), 0.0));
    f.side = fit->side;
    f.side_sigmas = fit->side_sigmas;
    ++f.fits;
    return {};
  }

  /// \brief The recorded arc of the grasp point, the fixed finger's tip centre (world x, y) [m].
  [[nodiscard]] std::span<const Eigen::Vector2d> arc() const noexcept {
    return {arc_.data(), arc_count_};
  }

  /// \brief The latest status.
  [[nodiscard]] const DoorStatus& status() const noexcept { return status_; }

  /// \brief The settings in use.
  [[nodiscard]] const DoorConfig& config() const noexcept { return c_; }

 private:
  DoorOpening(
      const Wrist& wrist, const DoorConfig& c, const DoorVision& v, const Latch& l, Monitor&& m)
      : wrist_(wrist), c_(c), vision_(v), latch_(l), monitor_(std::move(m)) {
    into_ = Vector3(v.into_face.x(), v.into_face.y(), 0.0).normalized();
    face_x_ = into_.cross(Vector3::UnitZ());
  }

  [[nodiscard]] static Isometry3 world_tool(const ChainState<ChainT>& state) noexcept {
    return state.chain().T_world_base * state.T_base_body(ChainT::tool);
  }

  /// End-effector orientation for a face whose inward normal is `into`: palm normal (z) into
  /// the face, x (the fixed finger) up.
  [[nodiscard]] static Matrix3 facing(const Vector3& into) noexcept {
    Matrix3 R;
    R.col(2) = into;
    R.col(0) = Vector3::UnitZ();
    R.col(1) = R.col(2).cross(R.col(0));
    return R;
  }

  DoorOutput stop(const ChainState<ChainT>& state, const char* why) noexcept {
    status_.stopped = true;
    status_.reason = why;
    if (state.valid()) {
      T_cmd_ = world_tool(state);
    }
    DoorOutput out;
    out.T_world_ee = T_cmd_;
    out.curl_pair = curl_;
    out.status = status_;
    return out;
  }

  void next_step(DoorStep s, double stamp) noexcept {
    status_.step = s;
    phase_ = 0;
    t_step_ = stamp;
    t_phase_ = stamp;
  }

  /// Moves the command toward `T_goal` at the free-motion speed; true when there.
  bool move_toward(const Isometry3& T_goal) noexcept {
    const Vector3 d = T_goal.translation() - T_cmd_.translation();
    const double step = c_.free_speed * c_.cycle_period;
    const Eigen::Quaterniond q_cmd(T_cmd_.linear());
    const Eigen::Quaterniond q_goal(T_goal.linear());
    const double ang = q_cmd.angularDistance(q_goal);
    const double turn = c_.free_turn_rate * c_.cycle_period;
    const bool at_p = d.norm() <= step;
    const bool at_r = ang <= turn;
    T_cmd_.translation() += at_p ? d : Vector3(d * (step / d.norm()));
    T_cmd_.linear() =
        (at_r ? q_goal : q_cmd.slerp(turn / ang, q_goal)).normalized().toRotationMatrix();
    return at_p && at_r;
  }

  /// Force loop: moves the command along `axis` to bring the force on the hand along it to
  /// `desired` (the position-controlled force loop: increment = gain x force error).
  void regulate(const Vector3& axis, double desired) noexcept {
    T_cmd_.translation() += c_.force_gain * (f_.dot(axis) - desired) * axis;
  }

  /// Rotates the command about the vertical axis through `pivot` (world) [rad].
  void yaw(double angle, const Vector3& pivot) noexcept {
    const Matrix3 R = Eigen::AngleAxisd(angle, Vector3::UnitZ()).toRotationMatrix();
    T_cmd_.linear() = R * T_cmd_.linear();
    T_cmd_.translation() = pivot + R * (T_cmd_.translation() - pivot);
  }

  /// The fingertips' centroid under the command (world) [m].
  [[nodiscard]] Vector3 tip_centroid() const noexcept {
    return T_cmd_ * ((c_.tips[0] + c_.tips[1] + c_.tips[2]) / 3.0);
  }

  [[nodiscard]] double palm_pressure() const noexcept {
    return -f_.dot(T_cmd_.linear().col(2));  // the face pushes the hand back along -z
  }

  const char* run_vision(const Isometry3& /*T_w_ee*/, double stamp) noexcept {
    if (phase_ == 0) {
      // Fingertip 3 below the latch (thesis 10 mm, plus the vision error bound so it always
      // starts below the release) and start_back from the estimated face.
      Isometry3 T = Isometry3::Identity();
      T.linear() = facing(into_);
      const Vector3 tip3 = vision_.latch -
                           (c_.start_below + vision_.position_error) * Vector3::UnitZ() -
                           (c_.start_back + c_.tip_radius) * into_;
      T.translation() = tip3 - T.linear() * c_.tips[2];
      T_goal_ = T;
      phase_ = 1;
    }
    if (phase_ == 1 && move_toward(T_goal_)) {
      phase_ = 2;
      t_phase_ = stamp;
    }
    if (phase_ == 2 && stamp - t_phase_ >= c_.settle_time) {
      next_step(DoorStep::touch, stamp);
      monitor_select();
    }
    return nullptr;
  }

  const char* run_touch(const Isometry3& T_w_ee, double stamp) noexcept {
    const Vector3 z = T_cmd_.linear().col(2);
    if (phase_ == 0) {  // hold still for the tare
      status_.tare_request = !tared_;
      if (tared_) {
        phase_ = 1;
        p_start_ = T_cmd_.translation();
      }
      return nullptr;
    }
    if (phase_ == 1) {  // approach along the palm normal until the face is felt
      if (palm_pressure() > c_.touch_force) {
        phase_ = 2;
        t_phase_ = stamp;
        return nullptr;
      }
      if ((T_cmd_.translation() - p_start_).norm() > c_.max_approach) {
        return "the door face was not found within the approach travel";
      }
      if ((T_cmd_.translation() - T_w_ee.translation()).norm() <= c_.approach_lead) {
        T_cmd_.translation() += c_.approach_speed * c_.cycle_period * z;
      }
      return nullptr;
    }
    // Align: null the moment about the vertical axis, keep the normal force.
    // Turn about the fingertips' centroid, so that the tips roll on the face instead of sliding
    // sideways (their friction would otherwise hold a moment that mimics alignment).
    const double nz = n_.z();
    const double max_turn = c_.free_turn_rate * c_.cycle_period;
    yaw(std::clamp(c_.align_gain * nz, -max_turn, max_turn), tip_centroid());
    regulate(z, -c_.normal_force);
    const bool held = std::abs(nz) < c_.align_tolerance &&
                      std::abs(palm_pressure() - c_.normal_force) < c_.force_tolerance;
    if (!held) {
      t_phase_ = stamp;
    } else if (stamp - t_phase_ >= c_.align_time) {
      DoorFindings& f = status_.findings;
      const Vector3 zm = T_w_ee.linear().col(2);
      into_ = Vector3(zm.x(), zm.y(), 0.0).normalized();
      face_x_ = into_.cross(Vector3::UnitZ());
      f.plane_normal = into_;
      f.face_x = face_x_;
      Vector3 sum = Vector3::Zero();
      for (const auto& t : c_.tips) {
        sum += T_w_ee * t + c_.tip_radius * zm;
      }
      f.plane_point = sum / 3.0;
      f.plane_found = true;
      next_step(DoorStep::lift_latch, stamp);
      monitor_select();
      p_start_ = T_cmd_.translation();
    }
    return nullptr;
  }

  const char* run_lift(const Isometry3& T_w_ee, double stamp) noexcept {
    const Vector3 z = T_cmd_.linear().col(2);
    regulate(z, -c_.normal_force);
    if (phase_ == 0) {
      if (-f_.z() > latch_.contact_force) {  // the latch pushes the hand down
        DoorFindings& f = status_.findings;
        f.latch_point = T_w_ee * c_.tips[2] + c_.tip_radius * Vector3::UnitZ();
        f.latch_found = true;
        phase_ = 1;
        track_ = LatchTrack{};
        track_.met = f.latch_point;
        track_.held_since = stamp;
        return nullptr;
      }
      if (T_cmd_.translation().z() - p_start_.z() > latch_.max_travel) {
        return "the latch was not found within the lifting travel";
      }
      T_cmd_.translation().z() += latch_.slide_speed * c_.cycle_period;
      return nullptr;
    }
    const LatchAction action = latch_.release(latch_sense(stamp), track_);
    if (action.failure != nullptr) {
      return action.failure;
    }
    T_cmd_ = action.move * T_cmd_;
    status_.findings.latch_turn = track_.turn;
    if (action.released) {
      next_step(DoorStep::pull_ajar, stamp);
      monitor_select();
      pull_dir_ = -away() * into_;
      record(T_w_ee * c_.tips[2], true);
    }
    return nullptr;
  }

  /// Records the grasp point when it moved arc_spacing from the last one.
  void record(const Vector3& p, bool first) noexcept {
    const Eigen::Vector2d q(p.x(), p.y());
    if (first) {
      arc_count_ = 0;
    }
    if (arc_count_ > 0 && (q - arc_[arc_count_ - 1]).norm() < c_.arc_spacing) {
      return;
    }
    if (arc_count_ < arc_capacity) {
      arc_[arc_count_++] = q;
      status_.findings.arc_points = static_cast<int>(arc_count_);
    }
  }

  /// Opening angle of the grasp point `p` about the fitted hinge: the turn of the hinge-to-hand
  /// vector from the first arc point, taken with the door closed. (The thesis measures from
  /// Workpiece x, the face direction. The grasp point sits in front of the face, the fingertip
  /// behind the release's lip, so that angle starts at atan(offset / radius), 4-5 deg on the
  /// simulated cabinets, and the door stopped that much short of `open_angle`.)
  [[nodiscard]] double angle_of(const Vector3& p) const noexcept { return std::abs(turn_of(p)); }

  /// The signed turn about z of the hinge-to-`p` vector from the first arc point's, about the
  /// fitted hinge [rad] (the sign says which way the door opens).
  [[nodiscard]] double turn_of(const Vector3& p) const noexcept {
    const Eigen::Vector2d a = arc_[0] - status_.findings.hinge;
    const Eigen::Vector2d b = Eigen::Vector2d(p.x(), p.y()) - status_.findings.hinge;
    return std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
  }

  /// +1 for a door that opens toward the robot (step 4 moves away from the face), -1 for one that
  /// opens away from it (step 4 moves into the face).
  [[nodiscard]] double away() const noexcept { return c_.swing == DoorSwing::pull ? 1.0 : -1.0; }

  /// What the latch policy is told this cycle: the face as step 2 found it, turned in steps 4
  /// and 5 by the grasp point `p`'s turn about the hinge fit since the arc's first point.
  [[nodiscard]] LatchSense latch_sense(double stamp, const Vector3* p = nullptr) const noexcept {
    const DoorFindings& f = status_.findings;
    LatchSense s;
    s.force = f_;
    s.into = into_;
    s.along = face_x_;
    s.stamp = stamp;
    s.cycle_period = c_.cycle_period;
    s.force_gain = c_.force_gain;
    s.angle = f.angle;
    s.fit_trusted = f.hinge_found && f.hinge_sd <= c_.hinge_sd_limit;
    if (p != nullptr && f.hinge_found) {
      const Eigen::AngleAxisd turned(turn_of(*p), Vector3::UnitZ());
      s.into = turned * into_;
      s.along = turned * face_x_;
    }
    return s;
  }

  const char* run_pull(const Isometry3& T_w_ee, double stamp) noexcept {
    DoorFindings& f = status_.findings;
    const Vector3 p = T_w_ee * c_.tips[2];
    record(p, false);
    if (f.hinge_found) {
      f.angle = angle_of(p);
      // Along the fitted arc's tangent, away from the face (pull) or into it (push).
      const Eigen::Vector2d r = Eigen::Vector2d(p.x(), p.y()) - f.hinge;
      Vector3 t(-r.y(), r.x(), 0.0);
      t.normalize();
      if (away() * t.dot(into_) > 0.0) {
        t = -t;
      }
      if (f.side_sigmas >= c_.min_side_sigmas) {
        pull_dir_ = t;
      }
      const double pulled = (Eigen::Vector2d(p.x(), p.y()) - arc_[0]).norm();
      if (f.side_sigmas >= c_.min_side_sigmas && f.angle >= c_.min_pull_angle &&
          pulled >= c_.min_pull_distance && f.hinge_sd <= c_.hinge_sd_limit) {
        return start_open(T_w_ee, stamp);
      }
      // An early fit of a few points can put the hinge centimetres from the hand, and the angle
      // about it reads 30 degrees on a millimetre arc: the distance pulled guards this exit too.
      if (f.angle >= c_.max_pull_angle && pulled >= c_.min_pull_distance) {
        return start_open(T_w_ee, stamp);
      }
    }
    if (arc_count_ >= arc_capacity) {
      return f.hinge_found ? start_open(T_w_ee, stamp) : "no hinge fit within the arc buffer";
    }
    // Keep the palm facing the door as it turns (fingertips 1 and 2 would otherwise meet the
    // swinging face): turn toward the arc's normal, and null the vertical moment as in step 2.
    const Vector3 want = -away() * pull_dir_;
    const Vector3 have = T_cmd_.linear().col(2);
    const double turn = std::atan2(have.cross(want).z(), have.dot(want));
    const double max_turn = c_.free_turn_rate * c_.cycle_period;
    yaw(std::clamp(turn, -max_turn, max_turn) + c_.align_gain * n_.z(), T_cmd_ * c_.tips[2]);
    // A push moves at pull_speed while the face pushes back less than normal_force, and is held
    // at that force by the force loop beyond it: unbounded, the push presses the fingertips into
    // the face until their friction carries part of the lifting force, and a stiff latch drops.
    const double push = -f_.dot(pull_dir_);
    const double advance = c_.swing == DoorSwing::pull || push < c_.normal_force
                               ? c_.pull_speed * c_.cycle_period
                               : c_.force_gain * (c_.normal_force - push);
    T_cmd_.translation() += advance * pull_dir_;
    // Follow the arc: across the pull direction, keep only the latch's force (none for a
    // release lifted straight up); keep lifting.
    const Vector3 lateral = Vector3::UnitZ().cross(pull_dir_);
    const Vector3 hold = latch_.hold(latch_sense(stamp, &p), track_);
    regulate(lateral, hold.dot(lateral));
    regulate(Vector3::UnitZ(), hold.z());
    return nullptr;
  }

  const char* start_open(const Isometry3& T_w_ee, double stamp) noexcept {
    const DoorFindings& f = status_.findings;
    if (!f.hinge_found || f.side_sigmas < 1.0) {
      return "the hinge could not be found from the arc";
    }
    const Vector3 p = T_w_ee * c_.tips[2];
    anchor_open(p);
    // The opening direction of the polar angle: the way the path has turned so far.
    open_sign_ = turn_of(p) >= 0.0 ? 1.0 : -1.0;
    next_step(DoorStep::open, stamp);
    monitor_select();
    curl_ = c_.open_turn < 1.0;
    return nullptr;
  }

  /// Step 5's polar coordinates about the current hinge fit, anchored at the grasp point `p`:
  /// angle, radius, radial offset, and the fit they belong to.
  void anchor_open(const Vector3& p) noexcept {
    const DoorFindings& f = status_.findings;
    const Eigen::Vector2d r = Eigen::Vector2d(p.x(), p.y()) - f.hinge;
    open_phi_ = std::atan2(r.y(), r.x());
    open_radius_ = f.radius;
    radial_offset_ = r.norm() - open_radius_;
    open_fits_ = f.fits;
  }

  const char* run_open(const Isometry3& T_w_ee, double stamp) noexcept {
    DoorFindings& f = status_.findings;
    const Vector3 p = T_w_ee * c_.tips[2];
    record(p, false);
    f.angle = angle_of(p);
    if (f.angle >= c_.open_angle) {
      status_.done = true;
      return nullptr;
    }
    const Vector3 hold = latch_.hold(latch_sense(stamp, &p), track_);
    if (phase_ == 0) {  // hold the door (and the lift) while the hand curls fingers 1 and 2
      regulate(Vector3::UnitZ(), hold.z());
      if (!curl_ || stamp - t_phase_ >= c_.curl_time) {
        phase_ = 1;
        anchor_open(T_cmd_ * c_.tips[2]);
      }
      return nullptr;
    }
    if (f.fits != open_fits_) {
      // A new fit moves the centre the path turns about: re-anchor on it at the commanded
      // point, so that the command does not jump by the centre's change.
      anchor_open(T_cmd_ * c_.tips[2]);
    }
    // Radial compliance: the radius follows the radial force (null it, but for the latch's).
    const Vector3 radial(std::cos(open_phi_), std::sin(open_phi_), 0.0);
    radial_offset_ += c_.force_gain * (f_.dot(radial) - hold.dot(radial));
    const double dphi = open_sign_ * c_.open_speed * c_.cycle_period / open_radius_;
    open_phi_ += dphi;
    const double r = open_radius_ + radial_offset_;
    yaw(c_.open_turn * dphi, T_cmd_ * c_.tips[2]);  // the palm lags the door (fixed finger held)
    Vector3 tip = T_cmd_ * c_.tips[2];
    tip.x() = f.hinge.x() + r * std::cos(open_phi_);
    tip.y() = f.hinge.y() + r * std::sin(open_phi_);
    T_cmd_.translation() = tip - T_cmd_.linear() * c_.tips[2];
    regulate(Vector3::UnitZ(), hold.z());
    return nullptr;
  }

  void monitor_select() noexcept { (void)monitor_.select(static_cast<std::size_t>(status_.step)); }

  Wrist wrist_;
  DoorConfig c_;
  DoorVision vision_;
  Latch latch_;
  LatchTrack track_{};
  Monitor monitor_;
  DoorStatus status_{};
  bool started_ = false;
  bool tared_ = false;
  int phase_ = 0;
  double t_step_ = 0.0;
  double t_phase_ = 0.0;
  Isometry3 T_cmd_ = Isometry3::Identity();
  Isometry3 T_goal_ = Isometry3::Identity();
  Vector3 into_ = Vector3::UnitX();
  Vector3 face_x_ = Vector3::UnitY();
  Vector3 p_start_ = Vector3::Zero();
  Vector3 pull_dir_ = Vector3::Zero();
  Vector3 f_ = Vector3::Zero();
  Vector3 n_ = Vector3::Zero();
  std::array<Eigen::Vector2d, arc_capacity> arc_{};
  std::size_t arc_count_ = 0;
  std::size_t fitted_count_ = 0;
  double open_phi_ = 0.0;
  double open_radius_ = 0.0;
  double open_sign_ = 1.0;
  double radial_offset_ = 0.0;
  int open_fits_ = 0;
  bool curl_ = false;
};

}  // namespace forcesense
