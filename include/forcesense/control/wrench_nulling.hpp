/// \file
/// \brief `WrenchNulling`: small rotations that drive chosen wrench components to zero through a
/// position interface; the thesis' torque nulling (eq. 6-12, section 6.2.2.3) generalised to any
/// component and axis.
///
/// Sign convention and task frame: control/task.hpp. The guard and the failure behaviour are
/// those of `HybridForceController` (control/hybrid.hpp): a `collision` or `sensor_fault` verdict,
/// or a measurement that is not ok, gives a zero increment.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <string>

#include <Eigen/Core>

#include <forcesense/control/stiffness.hpp>
#include <forcesense/control/task.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/safety/verdict.hpp>

namespace forcesense {

/// \brief The thesis' torque-nulling gain, 0.05 degree per inch-pound (eq. 6-12), in SI
/// [rad/(N·m)].
inline constexpr double thesis_torque_nulling_gain = units::from_deg(0.05) / units::from_inlbf(1.0);

/// \brief One term of `WrenchNulling`: rotate about `axis` by `gain` times wrench component
/// `component`.
struct NullingTerm {
  int component = 4;                         ///< 0-5: fx fy fz nx ny nz (task frame)
  Vector3 axis = Vector3::UnitY();           ///< rotation axis, task frame (normalised by `make()`)
  double gain = thesis_torque_nulling_gain;  ///< [rad/(N·m)] for moments, [rad/N] for forces
  double expected_stiffness = 0.0;  ///< rotational stiffness d(component)/d(angle), >= 0 (0:
                                    ///< unknown) [N·m/rad or N/rad]
};

/// \brief Setup of `WrenchNulling`.
struct NullingConfig {
  std::array<NullingTerm, 6> terms{};      ///< the terms; the first `count` are used
  int count = 1;                           ///< terms in use, 1 .. 6
  double deadband = 0.0;                   ///< component magnitude ignored [N·m or N], >= 0
  double max_step = units::from_deg(1.0);  ///< largest rotation per cycle [rad], > 0
  int interface_delay = 1;                 ///< cycles before the interface applies a command
  double gain_margin = 0.8;                ///< fraction of the no-overshoot bound used, (0, 1]
  bool allow_gain_past_bound = false;      ///< explicit override of the bound
};

/// \brief Drives chosen wrench components to zero by small rotations about chosen axes: the
/// thesis' torque nulling (eq. 6-12, aligning the hand to a flat face by nulling the moment
/// about the sensor y axis with 0.05 deg/(in·lbf)) for any component and axis.
///
/// Each cycle dtheta = sum_j gain_j * deadband(w_{c_j}) * axis_j, scaled as a whole to at most
/// `max_step`. In the convention of control/task.hpp a positive gain relieves a moment about the
/// same axis (the tool turns with the moment the environment exerts); the thesis writes
/// dgamma = -K n_y for its own angle and moment signs. Guard and failures as for
/// `HybridForceController`.
///
/// Invariant: every term passed `make()`; unless overridden, gain_j * expected_stiffness_j stays
/// within the no-overshoot bound.
class WrenchNulling {
 public:
  /// \brief Checks the configuration and builds the law.
  /// \param[in] config terms, deadband, step limit, delay, margin and override
  /// \return the law, or an error naming the term
  static Expected<WrenchNulling> make(NullingConfig config) {
    if (config.count < 1 || config.count > 6) {
      return make_error(Errc::invalid_argument, "wrench nulling: count must be 1 .. 6");
    }
    if (!(config.max_step > 0.0) || !std::isfinite(config.max_step) || !(config.deadband >= 0.0) ||
        !std::isfinite(config.deadband)) {
      return make_error(Errc::invalid_argument,
                        "wrench nulling: max_step must be finite and > 0 [rad], deadband >= 0");
    }
    if (config.interface_delay < 0 || config.interface_delay > 10 ||
        !(config.gain_margin > 0.0 && config.gain_margin <= 1.0)) {
      return make_error(Errc::invalid_argument,
                        "wrench nulling: interface_delay 0 .. 10 cycles, gain_margin in (0, 1]");
    }
    for (int j = 0; j < config.count; ++j) {
      NullingTerm& t = config.terms[static_cast<std::size_t>(j)];
      const std::string name = "wrench nulling, term " + std::to_string(j);
      if (t.component < 0 || t.component > 5) {
        return make_error(Errc::invalid_argument, name + ": component must be 0 .. 5");
      }
      if (!t.axis.allFinite() || !(t.axis.norm() > 1e-9)) {
        return make_error(Errc::invalid_argument, name +
                                                      ": the axis must be a finite non-zero "
                                                      "vector");
      }
      t.axis.normalize();
      if (!std::isfinite(t.gain) || t.gain == 0.0 || !(t.expected_stiffness >= 0.0) ||
          !std::isfinite(t.expected_stiffness)) {
        return make_error(Errc::invalid_argument,
                          name + ": gain must be finite and non-zero, expected_stiffness >= 0");
      }
      const double bound =
          detail::gain_bound(t.expected_stiffness, config.gain_margin, config.interface_delay);
      if (std::abs(t.gain) > bound && !config.allow_gain_past_bound) {
        return make_error(Errc::out_of_range,
                          name + ": |gain| " + std::to_string(std::abs(t.gain)) +
                              " is past the stability bound " + std::to_string(bound) +
                              " for stiffness " + std::to_string(t.expected_stiffness) +
                              "; lower the gain, or override the bound explicitly");
      }
    }
    WrenchNulling w;
    w.cfg_ = config;
    return w;
  }

  /// \brief The configuration in use (axes normalised).
  [[nodiscard]] const NullingConfig& config() const noexcept { return cfg_; }

  /// \brief One cycle: the rotation increment (translation part zero).
  /// \param[in] m     this cycle's task measurement
  /// \param[in] guard this cycle's decision of the threshold monitor
  /// \return the command; zero increment when not ok
  /// \note Real-time: noexcept, no allocation. Thesis eq. 6-12.
  template <int N>
  [[nodiscard]] ControlCommand update(const TaskMeasurement& m, const Decision<N>& guard) noexcept {
    ControlCommand c = detail::guarded_command(m, guard);
    if (!c.ok()) {
      return c;
    }
    Vector3 dtheta = Vector3::Zero();
    for (int j = 0; j < cfg_.count; ++j) {
      const NullingTerm& t = cfg_.terms[static_cast<std::size_t>(j)];
      const double w = detail::deadband(wrench_component(m.wrench, t.component), cfg_.deadband);
      dtheta += t.gain * w * t.axis;
    }
    const double n = dtheta.norm();
    if (n > cfg_.max_step) {
      dtheta *= cfg_.max_step / n;  // one factor: the rotation axis is kept
      c.step_limited = 0x38U;
    }
    if (!dtheta.allFinite()) {
      c.health.set(HealthFlag::not_finite);
      return c;
    }
    c.increment.tail<3>() = dtheta;
    return c;
  }

 private:
  WrenchNulling() = default;

  NullingConfig cfg_{};
};

}  // namespace forcesense
