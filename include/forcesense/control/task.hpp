/// \file
/// \brief The control layer's common vocabulary: the sign convention, the task frame, per-axis
/// selection (force, position, free), the per-cycle measurement and command, and the increment
/// handed to the differential IK.
///
/// **Sign convention (one for the whole control layer).** Every wrench, measured or desired, is
/// the wrench the environment exerts on the tool, expressed in the task frame with the moment
/// about the task frame's origin. This is what the wrist sensor's isolated reading is
/// (sensors/six_axis.hpp: what the downstream side exerts on the sensor, minus the weights).
/// To press on a surface with 3 N, the desired force is 3 N pointing from the surface into the
/// tool (the surface pushes back). Every law moves the tool *with* the excess wrench, as a person
/// pushing it expects: if the environment pushes harder than desired along +x, the tool moves
/// along +x (away from what pushes), so for a force axis
///     dx = K (f_measured - f_desired),   K > 0,
/// which is the thesis' Figure 5-7 law dx = K (f_desired - f_measured) written for the force the
/// tool exerts on the environment (the opposite sign). The same holds for moments: a rotation
/// along the excess moment relieves it.
///
/// **Task frame and increments.** Task axes are [x, y, z, rx, ry, rz] of the task frame: three
/// translations of the task origin and three rotations about the task axes through it. A command
/// is an increment [dp; dtheta] in the task frame for one cycle [m, rad]; `tool_increment()`
/// turns it into the base-frame increment of the tool point that `DifferentialIk::solve` takes.
///
/// **Failure rule.** A command that is not ok has a zero increment (hold the current position:
/// the safe command for a position interface) and says why: the guard's verdict, the
/// measurement's health, or a limit.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/verdict.hpp>

namespace forcesense {

/// \brief What one task axis does (Craig's selection matrix, ch. 11, per axis).
enum class AxisMode : std::uint8_t {
  free,      ///< not commanded: zero increment
  position,  ///< follows the position reference
  force,     ///< regulates the wrench component to its set-point
};

/// \brief One cycle's input to a control law: the wrench and the tool pose in the task frame.
///
/// Invariant when `health.ok()`: every field is finite.
struct TaskMeasurement {
  Wrench wrench{Vector3::Constant(std::numeric_limits<double>::quiet_NaN()),
                Vector3::Constant(std::numeric_limits<double>::quiet_NaN())};  ///< environment on
                                                                               ///< tool, task
                                                                               ///< frame [N, N·m]
  Isometry3 T_task_tool = Isometry3::Identity();  ///< the tool pose in the task frame [m]
  HealthFlags health{};                           ///< the reading's and the kinematics' health

  /// \brief True when the measurement may be acted on: its health is ok and every field is
  /// finite (a law never trusts the flag alone).
  [[nodiscard]] bool ok() const noexcept {
    return health.ok() && wrench.all_finite() && T_task_tool.matrix().allFinite();
  }
};

namespace detail {

/// The health of a control command's inputs: the measurement's (plus `not_finite` when a field
/// is NaN or Inf under an ok flag) and, for a `sensor_fault` verdict, the guard's.
template <int N>
HealthFlags command_health(const TaskMeasurement& m, const Decision<N>& guard) noexcept {
  HealthFlags h = m.health;
  if (h.ok() && !m.ok()) {
    h.set(HealthFlag::not_finite);
  }
  if (guard.verdict == Verdict::sensor_fault) {
    h.merge(guard.health);
    if (h.ok()) {
      h.set(HealthFlag::invalid_input);
    }
  }
  return h;
}

/// Soft deadband: shrinks e toward zero by `band`.
inline double deadband(double e, double band) noexcept {
  if (e > band) {
    return e - band;
  }
  if (e < -band) {
    return e + band;
  }
  return 0.0;
}

}  // namespace detail

/// \brief One cycle's command of a control law.
///
/// Invariant: when `ok()` is false, `increment` is zero (hold); `verdict` is the guard's verdict
/// handed over unchanged.
struct [[nodiscard]] ControlCommand {
  Vector6 increment = Vector6::Zero();  ///< [dp; dtheta] in the task frame for this cycle [m, rad]
  Verdict verdict = Verdict::sensor_fault;  ///< the guard's verdict this cycle
  HealthFlags health{};                     ///< why the command is not ok, if not
  std::uint8_t step_limited = 0;            ///< bit a: axis a hit its per-cycle step limit
  std::uint8_t gain_limited = 0;            ///< bit a: axis a's gain was reduced to its bound
  Vector6 stiffness =
      Vector6::Constant(std::numeric_limits<double>::quiet_NaN());  ///< contact stiffness used
                                                                    ///< per axis [N/m, N·m/rad]
  Vector6 gain_bound =
      Vector6::Constant(std::numeric_limits<double>::infinity());  ///< largest stable gain per
                                                                   ///< axis [m/N, rad/(N·m)]

  /// \brief True when `increment` may be commanded: the inputs were ok and the guard allows it.
  [[nodiscard]] bool ok() const noexcept { return health.ok() && !must_stop(verdict); }
};

namespace detail {

/// The command every law starts a cycle from: zero increment, the guard's verdict and the
/// inputs' health (`command_health`); the law acts only when it is `ok()`.
template <int N>
ControlCommand guarded_command(const TaskMeasurement& m, const Decision<N>& guard) noexcept {
  ControlCommand c;
  c.verdict = guard.verdict;
  c.health = command_health(m, guard);
  return c;
}

}  // namespace detail

/// \brief The component `a` (0-5: fx fy fz nx ny nz) of a wrench.
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline double wrench_component(const Wrench& w, int a) noexcept {
  return a < 3 ? w.force(a) : w.torque(a - 3);
}

/// \brief Builds the task measurement of one cycle from an isolated wrist reading.
///
/// The sensor's wrench is moved to the task frame (`transform_wrench`, moment about the task
/// origin); the tool pose is `T_base_task^-1 T_base_body(tool_body)`. Fails (NaN wrench, health
/// not ok) when the reading is not ok, the state is invalid or `T_base_task` is not finite.
/// \param[in] sensor      the wrist sensor policy (`T_base_sensor`, `to_wrench`)
/// \param[in] state       this cycle's chain state
/// \param[in] external    this cycle's `isolate()` result [N, N·m, sensor frame]
/// \param[in] T_base_task pose of the task frame in base frame 0
/// \param[in] tool_body   the body whose pose is the tool pose (default: the chain's tool)
/// \return the measurement
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
[[nodiscard]] TaskMeasurement task_measurement(const S& sensor,
                                               const State& state,
                                               const Isolated<Vector6>& external,
                                               const Isometry3& T_base_task,
                                               int tool_body = State::ChainType::tool) noexcept {
  TaskMeasurement m;
  m.health = external.health;
  if (!state.valid()) {
    m.health.set(HealthFlag::invalid_state);
  }
  if (!T_base_task.matrix().allFinite()) {
    m.health.set(HealthFlag::invalid_input);
  }
  if (!m.health.ok()) {
    return m;
  }
  const Isometry3 T_task_base = T_base_task.inverse(Eigen::Isometry);
  const Isometry3 T_task_sensor = T_task_base * sensor.T_base_sensor(state);
  const Wrench w = transform_wrench(T_task_sensor, sensor.to_wrench(external.value));
  m.T_task_tool = T_task_base * state.T_base_body(tool_body);
  if (!w.all_finite() || !m.T_task_tool.matrix().allFinite()) {
    m.health.set(HealthFlag::not_finite);
    return m;
  }
  m.wrench = w;
  return m;
}

/// \brief The base-frame increment [dp; dtheta] of the tool point for a task-frame increment.
///
/// The task increment translates the task origin by dp and rotates about the task axes through
/// it by dtheta, so the tool point moves by dp + dtheta x (p_tool - o_task) (first order).
/// \param[in] increment   [dp; dtheta] in the task frame [m, rad]
/// \param[in] T_base_task pose of the task frame in base frame 0
/// \param[in] p_base_tool the tool point in base frame 0 [m]
/// \return [dp_tool; dtheta] in base axes, for `DifferentialIk::solve` [m, rad]
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline Vector6 tool_increment(const Vector6& increment,
                                            const Isometry3& T_base_task,
                                            const Vector3& p_base_tool) noexcept {
  const Matrix3 R = T_base_task.linear();
  const Vector3 dp = R * increment.head<3>();
  const Vector3 dtheta = R * increment.tail<3>();
  Vector6 out;
  out.head<3>() = dp + dtheta.cross(p_base_tool - T_base_task.translation());
  out.tail<3>() = dtheta;
  return out;
}

}  // namespace forcesense
