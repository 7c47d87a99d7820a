/// \file
/// \brief `Admittance`: the alternative contact law, a virtual mass-damper-spring per task axis
/// driven by the excess wrench, in physical units, through a position interface.
///
/// Per active axis, with h the cycle period and e = w - w_desired (environment on tool, the
/// convention of control/task.hpp, so a push moves the tool along the push):
///     M dv/dt + D v + K x = e,
/// discretised semi-implicitly (symplectic Euler): v' = v + h (e - D v - K x) / M, x' = x + h v'.
/// The update matrix has determinant 1 - h D / M and trace 2 - h D / M - h^2 K / M; `make()`
/// requires M > 0, 0 < h D / M < 1 (damped, no sign flip of v per step) and, for K > 0, both
/// eigenvalues strictly inside the unit circle (Jury: |trace| < 1 + determinant). x is the
/// displacement from the anchor, the pose at `start()`; K pulls back toward it.
///
/// Run-time parameter changes are blended linearly over `blend_time`, so no parameter jumps.
/// Both stability quantities, h D / M and (2 h D + h^2 K) / M (Jury's second condition), are
/// ratios of functions linear in the blend fraction, hence monotone along the blend, so a change
/// whose end points are stable is stable all the way; `set_parameters` checks both ends. The law
/// refuses to start unless the bias is fresh (age and tilt within limits) and the guard sees no
/// contact; on any failure it holds (zero increment, velocity zeroed) and stops, and a new
/// `start()` re-anchors at the current pose, so an old reference is never replayed.
///
/// \code
///   forcesense::AdmittanceConfig cfg;                 // all six axes, 2 kg, 40 N s/m, no spring
///   auto adm = forcesense::Admittance::make(cfg);     // setup: checks the discretisation
///   if (!adm->start(bias.age(now), bias.tilt(wrist, state), decision)) { /* re-tare */ }
///   const auto cmd = adm->update(measurement, decision);                 // per cycle
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>

#include <forcesense/control/task.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/safety/verdict.hpp>

namespace forcesense {

/// \brief One task axis of an `Admittance`. Units: translations [kg, N·s/m, N/m, m]; rotations
/// [kg·m², N·m·s/rad, N·m/rad, rad].
struct AdmittanceAxis {
  bool active = true;      ///< false: the axis holds (zero increment)
  double mass = 2.0;       ///< virtual mass M, > 0
  double damping = 40.0;   ///< virtual damping D, > 0
  double stiffness = 0.0;  ///< virtual stiffness K toward the anchor, >= 0
  double max_step = 2e-3;  ///< per-cycle step limit, > 0 [m or rad]
};

/// \brief Setup of an `Admittance`.
struct AdmittanceConfig {
  std::array<AdmittanceAxis, 6> axes{};         ///< task axes x, y, z, rx, ry, rz
  double cycle_period = 0.01;                   ///< h [s], > 0
  double blend_time = 0.5;                      ///< parameter changes blend over this [s], >= 0
  double max_bias_age = 60.0;                   ///< oldest bias `start()` accepts [s]
  double max_bias_tilt = units::from_deg(2.0);  ///< largest tilt since the tare [rad]
};

namespace detail {

/// Empty when the axis' discretisation with period h is stable (see admittance.hpp).
inline std::string check_admittance_axis(const AdmittanceAxis& a, double h, int i) {
  if (!a.active) {
    return {};
  }
  const std::string name = "admittance, axis " + std::to_string(i) + " (x y z rx ry rz)";
  if (!(a.mass > 0.0) || !std::isfinite(a.mass)) {
    return name + ": the virtual mass must be finite and > 0 [kg or kg m^2]";
  }
  if (!(a.damping > 0.0) || !std::isfinite(a.damping) || !(a.stiffness >= 0.0) ||
      !std::isfinite(a.stiffness)) {
    return name + ": damping must be finite and > 0, stiffness finite and >= 0";
  }
  if (!(a.max_step > 0.0) || !std::isfinite(a.max_step)) {
    return name + ": max_step must be finite and > 0 [m or rad]";
  }
  const double hd = h * a.damping / a.mass;
  if (!(hd < 1.0)) {
    return name + ": h D / M = " + std::to_string(hd) +
           " >= 1, the discrete velocity flips sign each cycle; raise the mass or lower the "
           "damping (M > " +
           std::to_string(h * a.damping) + ")";
  }
  const double det = 1.0 - hd;
  const double trace = 2.0 - hd - h * h * a.stiffness / a.mass;
  if (a.stiffness > 0.0 && !(std::abs(trace) < 1.0 + det)) {
    return name + ": h^2 K / M = " + std::to_string(h * h * a.stiffness / a.mass) +
           " is too large for a stable discretisation at this period; raise the mass or lower "
           "the stiffness";
  }
  return {};
}

}  // namespace detail

/// \brief Admittance control through a position interface (see the file comment).
///
/// Invariants: every parameter set in use or blended toward passed the stability check; the
/// increment is zero whenever `running()` is false.
class Admittance {
 public:
  /// \brief Checks the configuration and builds the law (not running until `start()`).
  /// \param[in] config axes, period, blend time and bias limits
  /// \return the law, or `invalid_argument` naming the axis and the number to change
  static Expected<Admittance> make(const AdmittanceConfig& config) {
    const double h = config.cycle_period;
    if (!(h > 0.0) || !std::isfinite(h)) {
      return make_error(Errc::invalid_argument, "admittance: cycle_period must be finite and > 0");
    }
    if (!(config.blend_time >= 0.0) || !std::isfinite(config.blend_time) ||
        !(config.max_bias_age >= 0.0) || !(config.max_bias_tilt >= 0.0)) {
      return make_error(Errc::invalid_argument,
                        "admittance: blend_time, max_bias_age and max_bias_tilt must be >= 0");
    }
    for (int i = 0; i < 6; ++i) {
      auto msg = detail::check_admittance_axis(config.axes[static_cast<std::size_t>(i)], h, i);
      if (!msg.empty()) {
        return make_error(Errc::invalid_argument, std::move(msg));
      }
    }
    Admittance a;
    a.cfg_ = config;
    a.from_ = config.axes;
    return a;
  }

  /// \brief The configuration (the parameters last asked for).
  [[nodiscard]] const AdmittanceConfig& config() const noexcept { return cfg_; }

  /// \brief True between a successful `start()` and the next failure or `stop()`.
  [[nodiscard]] bool running() const noexcept { return running_; }

  /// \brief True while a parameter change is being blended in.
  [[nodiscard]] bool blending() const noexcept { return blend_elapsed_ < cfg_.blend_time; }

  /// \brief Changes the parameters, blended over `blend_time` from the ones in use now.
  /// Which axes are active cannot change while running (stop first).
  /// \param[in] axes the new parameters
  /// \return an error (nothing changed) when the new set is not stable
  Status set_parameters(const std::array<AdmittanceAxis, 6>& axes) {
    const std::array<AdmittanceAxis, 6> now = current();
    for (int i = 0; i < 6; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (running_ && axes[ui].active != now[ui].active) {
        return make_error(Errc::invalid_argument,
                          "admittance: axis " + std::to_string(i) +
                              " cannot be switched on or off while running; stop() first");
      }
      auto msg = detail::check_admittance_axis(axes[ui], cfg_.cycle_period, i);
      if (!msg.empty()) {
        return make_error(Errc::invalid_argument, std::move(msg));
      }
    }
    from_ = now;
    cfg_.axes = axes;
    blend_elapsed_ = 0.0;
    if (!(cfg_.blend_time > 0.0)) {
      from_ = axes;
    }
    return {};
  }

  /// \brief The parameters in use this cycle (blended).
  [[nodiscard]] std::array<AdmittanceAxis, 6> current() const noexcept {
    if (!(cfg_.blend_time > 0.0) || blend_elapsed_ >= cfg_.blend_time) {
      return cfg_.axes;
    }
    std::array<AdmittanceAxis, 6> p{};
    const double t = blend_elapsed_ / cfg_.blend_time;
    for (std::size_t i = 0; i < 6; ++i) {
      p[i] = blend(from_[i], cfg_.axes[i], t);
    }
    return p;
  }

  /// \brief Starts (or restarts) the law with the anchor at the current pose.
  /// \param[in] bias_age  age of the sensor bias [s] (`Bias::age`)
  /// \param[in] bias_tilt tilt of the sensor since the tare [rad] (`Bias::tilt`)
  /// \param[in] guard     this cycle's monitor decision; must be `ok` (no contact)
  /// \return an error saying what to do when the bias is stale or a contact or fault is seen
  template <int N>
  Status start(double bias_age, double bias_tilt, const Decision<N>& guard) {
    if (!(bias_age >= 0.0 && bias_age <= cfg_.max_bias_age) ||
        !(bias_tilt >= 0.0 && bias_tilt <= cfg_.max_bias_tilt)) {
      return make_error(Errc::out_of_range, "admittance: the bias is not fresh (age " +
                                                std::to_string(bias_age) + " s, tilt " +
                                                std::to_string(bias_tilt) + " rad; limits " +
                                                std::to_string(cfg_.max_bias_age) + " s, " +
                                                std::to_string(cfg_.max_bias_tilt) +
                                                " rad); tare again with nothing touching the tool");
    }
    if (guard.verdict != Verdict::ok) {
      return make_error(Errc::invalid_argument, std::string("admittance: the guard says ") +
                                                    std::string(to_string(guard.verdict)) +
                                                    "; start only with the tool free of contact");
    }
    x_.setZero();
    v_.setZero();
    running_ = true;
    return {};
  }

  /// \brief Stops the law (holds); `start()` again to resume.
  /// \note Real-time: noexcept, no allocation.
  void stop() noexcept {
    running_ = false;
    v_.setZero();
  }

  /// \brief Displacement from the anchor [m, rad] (task axes).
  [[nodiscard]] const Vector6& displacement() const noexcept { return x_; }

  /// \brief Virtual velocity [m/s, rad/s] (task axes).
  [[nodiscard]] const Vector6& velocity() const noexcept { return v_; }

  /// \brief One cycle.
  ///
  /// Zero increment and a stop (hold, velocity zeroed, `running()` false) when the measurement
  /// is not ok, the guard says stop, `desired` is not finite or the result is not finite; zero
  /// increment with `invalid_state` while not running.
  /// \param[in] m       this cycle's task measurement
  /// \param[in] guard   this cycle's monitor decision
  /// \param[in] desired the wrench to hold (environment on tool, task frame) [N, N·m]
  /// \return the command
  /// \note Real-time: noexcept, no allocation.
  template <int N>
  [[nodiscard]] ControlCommand update(const TaskMeasurement& m,
                                      const Decision<N>& guard,
                                      const Wrench& desired = Wrench::Zero()) noexcept {
    ControlCommand c = detail::guarded_command(m, guard);
    if (!desired.all_finite()) {
      c.health.set(HealthFlag::invalid_input);
    }
    if (!c.ok()) {
      stop();
      return c;
    }
    if (!running_) {
      c.health.set(HealthFlag::invalid_state);
      return c;
    }
    const std::array<AdmittanceAxis, 6> p = current();
    const double h = cfg_.cycle_period;
    Vector6 inc = Vector6::Zero();
    Vector6 v = v_;
    for (int i = 0; i < 6; ++i) {
      const AdmittanceAxis& a = p[static_cast<std::size_t>(i)];
      if (!a.active) {
        v(i) = 0.0;
        continue;
      }
      const double e = wrench_component(m.wrench, i) - wrench_component(desired, i);
      v(i) += h * (e - a.damping * v(i) - a.stiffness * x_(i)) / a.mass;
      double step = h * v(i);
      if (std::abs(step) > a.max_step) {
        step = std::copysign(a.max_step, step);
        v(i) = step / h;
        c.step_limited |= static_cast<std::uint8_t>(1U << static_cast<unsigned>(i));
      }
      inc(i) = step;
    }
    if (!inc.allFinite() || !v.allFinite()) {
      c.health.set(HealthFlag::not_finite);
      stop();
      return c;
    }
    v_ = v;
    x_ += inc;
    if (cfg_.blend_time > 0.0 && blend_elapsed_ < cfg_.blend_time) {
      blend_elapsed_ = std::min(cfg_.blend_time, blend_elapsed_ + h);
    }
    c.increment = inc;
    return c;
  }

 private:
  Admittance() = default;

  static AdmittanceAxis blend(const AdmittanceAxis& a, const AdmittanceAxis& b, double t) noexcept {
    AdmittanceAxis r = b;
    if (a.active != b.active) {
      return r;  // switched on or off (only while stopped): nothing to blend
    }
    r.mass = a.mass + t * (b.mass - a.mass);
    r.damping = a.damping + t * (b.damping - a.damping);
    r.stiffness = a.stiffness + t * (b.stiffness - a.stiffness);
    r.max_step = a.max_step + t * (b.max_step - a.max_step);
    return r;
  }

  AdmittanceConfig cfg_{};
  std::array<AdmittanceAxis, 6> from_{};
  double blend_elapsed_ = std::numeric_limits<double>::infinity();
  Vector6 x_ = Vector6::Zero();
  Vector6 v_ = Vector6::Zero();
  bool running_ = false;
};

}  // namespace forcesense
