/// \file
/// \brief `MomentumObserver<ChainT>`: the generalised-momentum observer of the external joint
/// torques, with a latched band test on its residual.
///
/// Model: `M(q) qdd + C(q, qd) qd + g(q) = tau + tau_ext`, with `tau` the joint (motor) torques
/// the user measures or commands. With `p = M(q) qd` and the Christoffel `C` (`dM/dt = C + C^T`)
/// the momentum obeys `dp/dt = tau + C^T qd - g + tau_ext`, and the residual
///
///   `r(t) = K (p(t) - p(t0) - integral_{t0}^{t} (tau + C^T qd - g + r) ds)`
///
/// has the dynamics `dr/dt = K (tau_ext - r)`: each component follows its external torque as a
/// first-order lag of time constant `1 / K_i` (De Luca and Mattone, "Sensorless robot collision
/// detection and hybrid force/motion control", ICRA 2005; Haddadin, De Luca and Albu-Schaeffer,
/// "Robot collisions: a survey on detection, isolation, and identification", IEEE T-RO 33(6),
/// 2017, section V). No joint acceleration is needed. `M`, `C^T qd` and `g` come from
/// chain/mass_matrix.hpp and chain/dynamics.hpp, with the configured payload and gravity.
///
/// Start: the first good sample after `make()`, `reset()` or a fault sets `p(t0) = M(q0) qd0` and
/// `r = 0`: the momentum estimate starts at the measured momentum, so there is no start-up peak
/// (the observer assumes no contact at t0; a contact already present then shows only as it
/// changes). That sample's verdict is `sensor_fault` with `warming_up` (no residual yet: never
/// ok); from the next one the residual is tested.
///
/// Integration of the integral over one sample period `dt` (selectable, `ObserverIntegration`):
/// - `euler`: explicit (left end point) Euler, `I += dt (beta_{k-1} + r_{k-1})` with
///   `beta = tau + C^T qd - g`; the residual's pole is `1 - K dt`, so `make()` requires
///   `K_i max_period <= 0.5` (no overshoot, well inside stability). Error of the lag's time
///   constant about `K dt / 2` relative.
/// - `trapezoidal`: `I += dt/2 (beta_{k-1} + beta_k + r_{k-1} + r_k)`, solved for `r_k` in closed
///   form (K is diagonal): `r_k = K (p_k - p0 - I_{k-1} - dt/2 (beta_{k-1} + beta_k + r_{k-1})) /
///   (1 + K dt / 2)`; pole `(1 - K dt/2) / (1 + K dt/2)`, stable for every dt, time-constant
///   error about `(K dt)^2 / 12`. The default.
///
/// Decision: component i fires when `|r_i| > threshold_i`; any firing latches a collision until
/// `reset()` (the latch survives faults). Fail-safe (the rule of `CollisionDetector`): a
/// non-finite q, qd, tau or stamp, sample status flags that are not ok (`stale`, `saturated`, a
/// device fault: the transport's `HealthFlags`), a stamp that does not advance or a period longer
/// than `max_period` (`stale`) give `sensor_fault`; the observer then restarts at the next good
/// sample, because an integral with a gap is no longer the momentum balance. So does a residual
/// that overflows on finite but huge inputs (`not_finite`): it is never band-tested as NaN.
///
/// \code
///   auto observer = forcesense::MomentumObserver<Arm>::make(chain, config);   // setup
///   // per cycle:
///   const auto d = observer->update(q, qd, tau_measured, stamp, sample_health);
///   if (d.stop()) { stop_arm(); }          // collision (latched) or sensor_fault
///   const auto& tau_ext = observer->residual();
/// \endcode
#pragma once

#include <bitset>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/mass_matrix.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/safety/verdict.hpp>

namespace forcesense {

/// \brief How a `MomentumObserver` integrates over one sample period (see observer.hpp).
enum class ObserverIntegration {
  euler,        ///< explicit Euler on the left end point; needs K_i max_period <= 0.5
  trapezoidal,  ///< trapezoidal rule, solved for the new residual in closed form; any K dt
};

/// \brief Configuration of a `MomentumObserver`.
/// \tparam ChainT the chain
template <class ChainT>
struct ObserverConfig {
  using JointVector = typename ChainT::JointVector;  ///< one value per joint
  /// Observer gain K_i per joint [1/s], finite and > 0: the residual's bandwidth (time constant
  /// 1 / K_i).
  JointVector gain = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Band on |r_i| per joint [N m or N], > 0; +Inf: joint not monitored. At least one finite.
  JointVector threshold = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  ObserverIntegration integration = ObserverIntegration::trapezoidal;  ///< the integration rule
  /// Longest sample period accepted [s], finite and > 0; a longer gap is `stale`.
  double max_period = std::numeric_limits<double>::quiet_NaN();
  Payload payload{};  ///< the tool's payload model [kg, m tool frame]
  /// Gravity in base frame 0 [m/s^2]; the robot's documented mounting by default.
  Vector3 gravity = ChainT::gravity_base();
};

/// \brief Generalised-momentum observer with a latched band test (see observer.hpp).
///
/// Invariants: the configuration passed `make()`; `residual()` is the residual of the last good
/// sample (zero after a start, NaN after a fault until the next start); the latch is cleared only
/// by `reset()`.
/// \tparam ChainT a `Chain<Robot>`
template <class ChainT>
class MomentumObserver {
 public:
  using JointVector = typename ChainT::JointVector;  ///< one value per joint
  static constexpr int dof = ChainT::dof;            ///< number of joints
  using Result = Decision<dof>;                      ///< the per-cycle result

  /// \brief Builds an observer for `chain`, checking the configuration.
  /// \param[in] chain  the chain (its tool transform places the payload)
  /// \param[in] config gains, bands, integration rule, period limit, payload, gravity
  /// \return the observer, or an error naming the field, the joint and what to do
  static Expected<MomentumObserver> make(const ChainT& chain,
                                         const ObserverConfig<ChainT>& config) {
    if (!(config.max_period > 0.0) || !std::isfinite(config.max_period)) {
      return make_error(Errc::invalid_argument,
                        "momentum observer: max_period must be finite and > 0 [s] (the longest "
                        "sample period to accept, e.g. 1.5 times the control period)");
    }
    bool any = false;
    for (Eigen::Index i = 0; i < dof; ++i) {
      const double k = config.gain(i);
      if (!std::isfinite(k) || !(k > 0.0)) {
        return make_error(Errc::invalid_argument, "momentum observer: gain of joint " +
                                                      std::to_string(i + 1) +
                                                      " must be finite and > 0 [1/s]");
      }
      if (config.integration == ObserverIntegration::euler && k * config.max_period > 0.5) {
        return make_error(Errc::invalid_argument,
                          "momentum observer: with Euler integration gain * max_period must be "
                          "<= 0.5 (joint " +
                              std::to_string(i + 1) +
                              "); lower the gain or choose trapezoidal integration");
      }
      const double t = config.threshold(i);
      if (std::isnan(t) || !(t > 0.0)) {
        return make_error(Errc::invalid_argument, "momentum observer: threshold of joint " +
                                                      std::to_string(i + 1) +
                                                      " must be > 0 (+Inf: not monitored)");
      }
      any = any || std::isfinite(t);
    }
    if (!any) {
      return make_error(Errc::invalid_argument,
                        "momentum observer: every threshold is +Inf; nothing would be monitored");
    }
    if (!config.gravity.allFinite()) {
      return make_error(Errc::not_finite, "momentum observer: gravity holds NaN or Inf");
    }
    if (!detail::payload_finite(config.payload) || !(config.payload.mass >= 0.0)) {
      return make_error(Errc::invalid_argument,
                        "momentum observer: payload mass must be finite and >= 0 and its CoG "
                        "finite");
    }
    return MomentumObserver(chain, config);
  }

  /// \brief Clears the latch; the next good sample starts the observer afresh.
  /// \note Real-time: noexcept, no allocation.
  void reset() noexcept {
    latched_ = false;
    latched_fired_.reset();
    restart();
  }

  /// \brief One cycle: updates the chain state from `q`, computes `M`, `C^T qd` and `g`, advances
  /// the observer by the period since the previous sample and band-tests the residual.
  /// \param[in] q      joint positions [rad or m]
  /// \param[in] qd     joint velocities [rad/s or m/s]
  /// \param[in] tau    joint (motor) torques of this sample [N m or N]
  /// \param[in] stamp  the sample's time [s], strictly increasing
  /// \param[in] status the sample's health from the transport (e.g. `StaleGuard`, saturation)
  /// \return the decision: `sensor_fault` on a bad sample (see observer.hpp) and on the sample
  ///         that starts the observer (`warming_up`), else `collision` when latched, else `ok`
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Result update(const JointVector& q,
                              const JointVector& qd,
                              const JointVector& tau,
                              double stamp,
                              const HealthFlags& status = {}) noexcept {
    Result d;
    d.health = status;
    d.stamp = stamp;
    d.latest = stamp;
    d.fresh = true;
    for (int i = 0; i < dof; ++i) {
      if (!std::isfinite(q(i)) || !std::isfinite(qd(i)) || !std::isfinite(tau(i))) {
        d.health.set(HealthFlag::not_finite, i);
      }
    }
    if (!std::isfinite(stamp)) {
      d.health.set(HealthFlag::not_finite);
    } else if (started_ && (!(stamp > stamp_) || stamp - stamp_ > config_.max_period)) {
      d.health.set(HealthFlag::stale);
    }
    if (!d.health.ok()) {
      return fault(d);
    }
    JointVector beta;
    JointVector coriolis;
    if (!state_.update(q) || !mass_matrix(state_, config_.payload, M_) ||
        !coriolis_transpose_times_qd(state_, qd, config_.payload, coriolis) ||
        !gravity_torques(state_, config_.gravity, config_.payload, beta)) {
      d.health.set(HealthFlag::invalid_state);
      return fault(d);
    }
    beta = tau + coriolis - beta;  // tau + C^T qd - g
    const JointVector p = M_ * qd;
    if (!started_) {
      started_ = true;
      p0_ = p;
      integral_.setZero();
      r_.setZero();
      beta_ = beta;
      stamp_ = stamp;
      d.verdict = Verdict::sensor_fault;
      d.health.set(HealthFlag::warming_up);
      return d;
    }
    const double dt = stamp - stamp_;
    if (config_.integration == ObserverIntegration::euler) {
      integral_ += dt * (beta_ + r_);
      r_ = config_.gain.cwiseProduct(p - p0_ - integral_);
    } else {
      const JointVector known = integral_ + (0.5 * dt) * (beta_ + beta + r_);
      r_ = (config_.gain.cwiseProduct(p - p0_ - known).array() /
            (1.0 + (0.5 * dt) * config_.gain.array()))
               .matrix();
      integral_ = known + (0.5 * dt) * r_;
    }
    if (!r_.allFinite() || !integral_.allFinite()) {
      d.health.set(HealthFlag::not_finite);
      return fault(d);
    }
    beta_ = beta;
    stamp_ = stamp;
    d.ratio = 0.0;
    for (int i = 0; i < dof; ++i) {
      const double ratio = std::abs(r_(i)) / config_.threshold(i);
      if (ratio > d.ratio || d.worst < 0) {
        d.ratio = ratio;
        d.worst = i;
      }
      if (std::abs(r_(i)) > config_.threshold(i)) {
        d.fired.set(static_cast<std::size_t>(i));
      }
    }
    if (!latched_ && d.fired.any()) {
      latched_ = true;
      latched_fired_ = d.fired;
    }
    d.verdict = latched_ ? Verdict::collision : Verdict::ok;
    return d;
  }

  /// \brief The residual of the last good sample, the estimate of the external joint torques
  /// [N m or N]; zero on a start, NaN after a fault until the next start.
  [[nodiscard]] const JointVector& residual() const noexcept { return r_; }

  /// \brief The mass matrix of the last good sample.
  [[nodiscard]] const MassMatrix<ChainT>& mass() const noexcept { return M_; }

  /// \brief True while a collision is latched.
  [[nodiscard]] bool latched() const noexcept { return latched_; }

  /// \brief Joints that fired in the sample that latched the collision.
  [[nodiscard]] const std::bitset<static_cast<std::size_t>(dof)>& latched_fired() const noexcept {
    return latched_fired_;
  }

  /// \brief True once a good sample has started the observer (false after a fault or reset).
  [[nodiscard]] bool started() const noexcept { return started_; }

  /// \brief The chain state of the last sample (invalid after a non-finite q).
  [[nodiscard]] const ChainState<ChainT>& state() const noexcept { return state_; }

  /// \brief The configuration.
  [[nodiscard]] const ObserverConfig<ChainT>& config() const noexcept { return config_; }

 private:
  MomentumObserver(const ChainT& chain, const ObserverConfig<ChainT>& config) noexcept
      : config_(config), state_(chain) {
    reset();
  }

  static constexpr double nan() noexcept { return std::numeric_limits<double>::quiet_NaN(); }

  void restart() noexcept {
    started_ = false;
    r_.setConstant(nan());
    p0_.setConstant(nan());
    integral_.setConstant(nan());
    beta_.setConstant(nan());
    stamp_ = nan();
  }

  Result fault(Result& d) noexcept {
    d.verdict = Verdict::sensor_fault;
    d.ratio = nan();
    restart();
    return d;
  }

  ObserverConfig<ChainT> config_;
  ChainState<ChainT> state_;
  MassMatrix<ChainT> M_ = MassMatrix<ChainT>::Zero();
  JointVector p0_ = JointVector::Zero();
  JointVector integral_ = JointVector::Zero();
  JointVector r_ = JointVector::Zero();
  JointVector beta_ = JointVector::Zero();
  double stamp_ = nan();
  bool started_ = false;
  bool latched_ = false;
  std::bitset<static_cast<std::size_t>(dof)> latched_fired_{};
};

}  // namespace forcesense
