/// \file
/// \brief `HybridForceController`: a per-axis force error to position increment law through a
/// position interface, with hybrid force/position selection (Craig ch. 11; thesis section 5.4,
/// Figure 5-7; 6.2.2.3-6.2.2.5).
///
/// Sign convention and task frame: control/task.hpp (every wrench is the environment's on the
/// tool; dx = K (f_measured - f_desired) moves the tool with the excess force).
///
/// Per force axis a, each cycle: e = f_a - f_desired_a with a deadband (e shrinks by the deadband
/// toward zero), dx_a = K_eff e + I_a, limited to +-max_step; the integral I_a (optional, Ki) is
/// clamped to +-integral_limit and frozen while the step is limited (anti-windup). K_eff is the
/// configured gain, reduced to the stability bound of the contact stiffness unless the caller
/// overrode the bound explicitly (control/stiffness.hpp: K k <= margin * d^d / (d+1)^(d+1) for an
/// interface d cycles late). The stiffness is the larger of the prior given at setup and the
/// online estimate (a Theil-Sen slope of force against position over the last informative steps).
///
/// The guard: every update takes this cycle's `Decision` of the threshold monitor and hands its
/// verdict over in the command; `collision` (a latched limit) and `sensor_fault` give a zero
/// increment on every axis and reset the integrals, as does a measurement that is not ok.
///
/// \code
///   forcesense::HybridConfig cfg;                   // the latch step of the cabinet demo
///   cfg.axes[2] = forcesense::force_axis(2e-5, units::from_mm(1.0));   // normal: force
///   cfg.axes[0] = cfg.axes[1] = forcesense::position_axis(units::from_mm(2.0));
///   auto ctl = forcesense::HybridForceController::make(cfg);             // setup
///   // Both parts explicit: a `{}` Eigen vector is uninitialised, not zero.
///   const Wrench push{Vector3(0, 0, units::from_lbf(0.7)), Vector3::Zero()};  // 0.7 lbf back
///   ctl->set_force_target(push);
///   const auto cmd = ctl->update(measurement, monitor_decision);         // per cycle
///   if (cmd.ok()) { ik_step(tool_increment(cmd.increment, T_base_task, p_tool)); }
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/control/stiffness.hpp>
#include <forcesense/control/task.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/safety/verdict.hpp>

namespace forcesense {

/// \brief One task axis of a `HybridForceController`. Units: translations [m, N], rotations
/// [rad, N·m].
struct ForceAxis {
  AxisMode mode = AxisMode::free;  ///< what the axis does
  double gain = 0.0;               ///< K of a force axis, > 0 [m/N or rad/(N·m)]
  double deadband = 0.0;           ///< force error ignored around zero, >= 0 [N or N·m]
  double max_step = 0.0;           ///< per-cycle step limit of a commanded axis, > 0 [m or rad]
  double integral_gain = 0.0;      ///< Ki, >= 0 [m/(N·s) or rad/(N·m·s)]; 0: proportional only
  double integral_limit = 0.0;     ///< bound on the integral's contribution per cycle [m or rad]
  /// Fraction of a position axis' error corrected per cycle, in (0, 1]; a position interface
  /// `interface_delay` cycles late follows without overshoot up to `gain_margin *
  /// monotone_loop_gain(interface_delay)` (0.2 for the defaults), the bound `make()` enforces
  double position_gain = 0.2;
  double expected_stiffness = 0.0;  ///< prior contact stiffness, >= 0 (0: unknown) [N/m, N·m/rad]
  double min_motion = 1e-6;         ///< motion that makes a stiffness sample informative [m or rad]
};

/// \brief A force axis with gain `gain` [m/N or rad/(N·m)] and step limit `max_step` [m or rad].
[[nodiscard]] constexpr ForceAxis force_axis(double gain, double max_step) noexcept {
  ForceAxis a;
  a.mode = AxisMode::force;
  a.gain = gain;
  a.max_step = max_step;
  return a;
}

/// \brief A position axis with step limit `max_step` [m or rad].
[[nodiscard]] constexpr ForceAxis position_axis(double max_step) noexcept {
  ForceAxis a;
  a.mode = AxisMode::position;
  a.max_step = max_step;
  return a;
}

/// \brief Setup of a `HybridForceController`.
struct HybridConfig {
  std::array<ForceAxis, 6> axes{};     ///< task axes x, y, z, rx, ry, rz
  double cycle_period = 0.01;          ///< control period [s], > 0
  int interface_delay = 1;             ///< cycles before the position interface applies a command
  double gain_margin = 0.8;            ///< fraction of the no-overshoot bound used, in (0, 1]
  bool allow_gain_past_bound = false;  ///< explicit override: gains past the bound are kept
};

namespace detail {

/// Empty when the axis' numbers are valid; otherwise what is wrong.
inline std::string check_axis(const ForceAxis& a, int i) {
  const std::string name = "axis " + std::to_string(i) + " (x y z rx ry rz)";
  const auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (a.mode == AxisMode::free) {
    return {};
  }
  if (!(a.max_step > 0.0) || !std::isfinite(a.max_step)) {
    return name + ": max_step must be finite and > 0 [m or rad per cycle]";
  }
  if (a.mode == AxisMode::position) {
    if (!(a.position_gain > 0.0 && a.position_gain <= 1.0)) {
      return name + ": position_gain is the fraction of the error corrected per cycle, (0, 1]";
    }
    return {};
  }
  if (!(a.gain > 0.0) || !std::isfinite(a.gain)) {
    return name + ": a force axis needs a finite gain > 0 [m/N or rad/(N·m)]";
  }
  if (!finite_nonneg(a.deadband) || !finite_nonneg(a.integral_gain) ||
      !finite_nonneg(a.integral_limit) || !finite_nonneg(a.expected_stiffness)) {
    return name +
           ": deadband, integral_gain, integral_limit and expected_stiffness must be "
           "finite and >= 0";
  }
  if (a.integral_gain > 0.0 && !(a.integral_limit > 0.0)) {
    return name + ": an integral term needs integral_limit > 0 (its anti-windup bound)";
  }
  if (!(a.min_motion > 0.0) || !std::isfinite(a.min_motion)) {
    return name + ": min_motion must be finite and > 0 [m or rad]";
  }
  return {};
}

/// Rotation vector of a rotation matrix [rad].
inline Vector3 control_rotation_vector(const Matrix3& R) noexcept {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace detail

/// \brief Hybrid force/position control through a position interface (Craig ch. 11 selection;
/// thesis Figure 5-7 per force axis).
///
/// The stiffness estimate reads the tool's position in the task frame, so it needs a task frame
/// fixed in the world (the wall, the workpiece); with a frame that moves with the tool the
/// position never changes, no sample is informative and only `expected_stiffness` bounds the gain.
///
/// Invariants: the configuration passed `make()`; unless `allow_gain_past_bound`, no force
/// axis runs with K k beyond `gain_margin * monotone_loop_gain(interface_delay)` for the
/// stiffness in use; integrals stay within their limits.
class HybridForceController {
 public:
  using Estimator = StiffnessEstimator<16>;  ///< the per-axis stiffness estimator

  /// \brief Checks the configuration and builds the controller.
  /// \param[in] config axes, period, interface delay, margin and override
  /// \return the controller, or `invalid_argument` naming the axis and the number; a gain past
  ///         the bound of its `expected_stiffness` is refused unless `allow_gain_past_bound`
  static Expected<HybridForceController> make(const HybridConfig& config) {
    if (!(config.cycle_period > 0.0) || !std::isfinite(config.cycle_period)) {
      return make_error(Errc::invalid_argument,
                        "hybrid force control: cycle_period must be finite and > 0 [s]");
    }
    if (config.interface_delay < 0 || config.interface_delay > 10) {
      return make_error(Errc::invalid_argument,
                        "hybrid force control: interface_delay must be 0 .. 10 cycles");
    }
    if (!(config.gain_margin > 0.0 && config.gain_margin <= 1.0)) {
      return make_error(Errc::invalid_argument,
                        "hybrid force control: gain_margin must be in (0, 1]");
    }
    HybridForceController c;
    c.cfg_ = config;
    for (int i = 0; i < 6; ++i) {
      const ForceAxis& a = config.axes[static_cast<std::size_t>(i)];
      auto msg = detail::check_axis(a, i);
      if (!msg.empty()) {
        return make_error(Errc::invalid_argument, "hybrid force control: " + msg);
      }
      if (a.mode == AxisMode::position &&
          a.position_gain > config.gain_margin * monotone_loop_gain(config.interface_delay) &&
          !config.allow_gain_past_bound) {
        return make_error(
            Errc::out_of_range,
            "hybrid force control: axis " + std::to_string(i) + " position_gain " +
                std::to_string(a.position_gain) + " is past " +
                std::to_string(config.gain_margin * monotone_loop_gain(config.interface_delay)) +
                ", the no-overshoot bound for an interface " +
                std::to_string(config.interface_delay) +
                " cycle(s) late; lower it, or override the bound explicitly");
      }
      if (a.mode == AxisMode::force) {
        const double bound = c.bound_for(a.expected_stiffness);
        if (a.gain > bound && !config.allow_gain_past_bound) {
          return make_error(Errc::out_of_range, c.refusal(i, a.gain, a.expected_stiffness));
        }
      }
      c.est_[static_cast<std::size_t>(i)] = Estimator(a.min_motion);
    }
    return c;
  }

  /// \brief The configuration in use.
  [[nodiscard]] const HybridConfig& config() const noexcept { return cfg_; }

  /// \brief Sets the desired wrench of the force axes (environment on tool, task frame) [N, N·m].
  /// \return false (nothing changed) when it is not finite
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool set_force_target(const Wrench& desired) noexcept {
    if (!desired.all_finite()) {
      return false;
    }
    target_ = desired;
    return true;
  }

  /// \brief Sets the pose the position axes follow, in the task frame.
  /// \return false (nothing changed) when it is not finite
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool set_reference(const Isometry3& T_task_reference) noexcept {
    if (!T_task_reference.matrix().allFinite()) {
      return false;
    }
    reference_ = T_task_reference;
    return true;
  }

  /// \brief Changes the mode of axis `axis` (0-5); its integral restarts from zero. Switching to
  /// `force` or `position` needs the axis' gain and step limit to be valid.
  /// \param[in] axis task axis 0-5 (x y z rx ry rz)
  /// \param[in] mode the new mode
  /// \return an error naming what is missing; the mode is unchanged then
  Status set_mode(int axis, AxisMode mode) {
    if (axis < 0 || axis > 5) {
      return make_error(Errc::invalid_argument, "hybrid force control: axis must be 0 .. 5");
    }
    ForceAxis a = cfg_.axes[static_cast<std::size_t>(axis)];
    a.mode = mode;
    auto msg = detail::check_axis(a, axis);
    if (!msg.empty()) {
      return make_error(Errc::invalid_argument, "hybrid force control: " + msg);
    }
    cfg_.axes[static_cast<std::size_t>(axis)].mode = mode;
    integral_[axis] = 0.0;
    return {};
  }

  /// \brief Changes the gain of force axis `axis`; refused past the stability bound of the
  /// stiffness in use (prior or estimate) unless `override_bound` is true.
  /// \param[in] axis           task axis 0-5
  /// \param[in] gain           K > 0 [m/N or rad/(N·m)]
  /// \param[in] override_bound keep a gain past the bound (the caller takes the risk)
  /// \return `out_of_range` with the bound and the stiffness when refused
  Status set_gain(int axis, double gain, bool override_bound = false) {
    if (axis < 0 || axis > 5 || !(gain > 0.0) || !std::isfinite(gain)) {
      return make_error(Errc::invalid_argument,
                        "hybrid force control: need axis 0 .. 5 and a finite gain > 0");
    }
    const double k = stiffness_in_use(axis);
    if (gain > bound_for(k) && !override_bound && !cfg_.allow_gain_past_bound) {
      return make_error(Errc::out_of_range, refusal(axis, gain, k));
    }
    cfg_.axes[static_cast<std::size_t>(axis)].gain = gain;
    override_[static_cast<std::size_t>(axis)] = override_bound;
    return {};
  }

  /// \brief The stiffness the bound of axis `axis` uses: max(prior, estimate) [N/m, N·m/rad]; 0
  /// when neither is known.
  [[nodiscard]] double stiffness_in_use(int axis) const noexcept {
    const auto i = static_cast<std::size_t>(axis);
    const double est = est_[i].valid() ? est_[i].stiffness() : 0.0;
    return std::max(cfg_.axes[i].expected_stiffness, est);
  }

  /// \brief The largest gain axis `axis` may run with now [m/N or rad/(N·m)] (Inf: unknown
  /// stiffness).
  [[nodiscard]] double gain_bound(int axis) const noexcept {
    return bound_for(stiffness_in_use(axis));
  }

  /// \brief The stiffness estimator of axis `axis` (read-only).
  [[nodiscard]] const Estimator& estimator(int axis) const noexcept {
    return est_[static_cast<std::size_t>(axis)];
  }

  /// \brief The integral term of each axis, the part of the next step it contributes [m, rad].
  [[nodiscard]] const Vector6& integral() const noexcept { return integral_; }

  /// \brief Forgets the stiffness estimates and the integrals (a new contact).
  /// \note Real-time: noexcept, no allocation.
  void reset() noexcept {
    for (auto& e : est_) {
      e.reset();
    }
    integral_.setZero();
    have_last_ = false;
  }

  /// \brief One control cycle.
  ///
  /// Zero increment (hold) when the measurement is not ok or the guard says stop (`collision`:
  /// a latched limit, or `sensor_fault`); the guard's verdict and health are handed over.
  /// \param[in] m     this cycle's task measurement
  /// \param[in] guard this cycle's decision of the threshold monitor (or any `Decision<N>`)
  /// \return the command
  /// \note Real-time: noexcept, no allocation. Thesis Figure 5-7; Craig ch. 11.
  template <int N>
  [[nodiscard]] ControlCommand update(const TaskMeasurement& m, const Decision<N>& guard) noexcept {
    ControlCommand c = detail::guarded_command(m, guard);
    if (!c.ok()) {
      integral_.setZero();
      have_last_ = false;
      return c;
    }
    // Coordinates: translations directly, rotations accumulated from the pose changes.
    const Matrix3 R = m.T_task_tool.linear();
    if (!have_last_) {
      angle_.setZero();
    } else {
      angle_ += detail::control_rotation_vector(R * last_R_.transpose());
    }
    last_R_ = R;
    have_last_ = true;
    const Vector3 p = m.T_task_tool.translation();
    const Vector3 rot_error = detail::control_rotation_vector(reference_.linear() * R.transpose());
    Vector6 inc = Vector6::Zero();
    for (int i = 0; i < 6; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const ForceAxis& a = cfg_.axes[ui];
      const auto bit = static_cast<std::uint8_t>(1U << static_cast<unsigned>(i));
      const double x = i < 3 ? p(i) : angle_(i - 3);
      const double f = wrench_component(m.wrench, i);
      if (a.mode == AxisMode::force) {
        (void)est_[ui].add(x, f);
      }
      const double k = stiffness_in_use(i);
      c.stiffness(i) = k > 0.0 ? k : std::numeric_limits<double>::quiet_NaN();
      c.gain_bound(i) = bound_for(k);
      if (a.mode == AxisMode::free) {
        integral_(i) = 0.0;
        continue;
      }
      double step = 0.0;
      if (a.mode == AxisMode::position) {
        const double e = i < 3 ? reference_.translation()(i) - p(i) : rot_error(i - 3);
        step = a.position_gain * e;
      } else {
        double gain = a.gain;
        if (gain > c.gain_bound(i) && !override_[ui] && !cfg_.allow_gain_past_bound) {
          gain = c.gain_bound(i);
          c.gain_limited |= bit;
        }
        const double e = detail::deadband(f - wrench_component(target_, i), a.deadband);
        double integral = integral_(i);
        if (a.integral_gain > 0.0) {
          integral = std::clamp(integral + a.integral_gain * e * cfg_.cycle_period,
                                -a.integral_limit, a.integral_limit);
        }
        step = gain * e + integral;
        if (std::abs(step) <= a.max_step) {
          integral_(i) = integral;  // frozen while the step is limited (anti-windup)
        }
      }
      if (std::abs(step) > a.max_step) {
        step = std::copysign(a.max_step, step);
        c.step_limited |= bit;
      }
      inc(i) = step;
    }
    if (!inc.allFinite()) {
      c.health.set(HealthFlag::not_finite);
      integral_.setZero();
      return c;
    }
    c.increment = inc;
    return c;
  }

 private:
  HybridForceController() = default;

  [[nodiscard]] double bound_for(double k) const noexcept {
    return detail::gain_bound(k, cfg_.gain_margin, cfg_.interface_delay);
  }

  [[nodiscard]] std::string refusal(int axis, double gain, double k) const {
    return "hybrid force control: axis " + std::to_string(axis) + " gain " + std::to_string(gain) +
           " is past the stability bound " + std::to_string(bound_for(k)) +
           " for contact stiffness " + std::to_string(k) + " (K k <= " +
           std::to_string(cfg_.gain_margin * monotone_loop_gain(cfg_.interface_delay)) +
           " with an interface " + std::to_string(cfg_.interface_delay) +
           " cycle(s) late); lower the gain, or override the bound explicitly";
  }

  HybridConfig cfg_{};
  std::array<Estimator, 6> est_{};
  Wrench target_{};
  Isometry3 reference_ = Isometry3::Identity();
  Vector6 integral_ = Vector6::Zero();
  Vector3 angle_ = Vector3::Zero();
  Matrix3 last_R_ = Matrix3::Identity();
  std::array<bool, 6> override_{};
  bool have_last_ = false;
};

}  // namespace forcesense
