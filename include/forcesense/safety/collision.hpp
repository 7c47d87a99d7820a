/// \file
/// \brief `CollisionDetector<S>`: the band test of the thesis' Figure 5-4 over the isolated
/// measurement, with averaging of k samples, m-of-n debounce, bands that grow with the commanded
/// joint speed and acceleration, a latched collision, and payload-mismatch reporting.
///
/// Per data point (the mean of `average` isolated samples), component i fires when
/// `|r_i| > band_i`, with `band_i = threshold_i + velocity_gain_i * max_j |qd_j| +
/// acceleration_gain_i * max_j |qdd_j|` (the largest commanded |q̇|, |q̈| over the averaged
/// samples; the thesis saw its largest model errors while the arm accelerated). A data point
/// with any component fired counts; `debounce_m` of the last `debounce_n` counting data points
/// latch a collision, which `reset()` clears, or `acknowledge()` once the residual is back within
/// `rearm_fraction` of the band.
///
/// Time stamps: a verdict's `stamp` is the mean time of the samples averaged into it, `latest`
/// the time of the newest one, so `latest - stamp` is the averaging's latency. A push that
/// starts with a block and passes the band in every data point is latched at the end of the
/// `debounce_m`-th block: `debounce_m * average - 1` sample periods after its first sample.
///
/// Payload mismatch. A residual that is already there in the first data point after `reset()`
/// or a payload change (a change of the `payload` argument), of at least `mismatch_fraction` of
/// the band and shaped like an extra mass at the payload's CoG (alignment, band-weighted, of
/// at least `mismatch_alignment`), is a tool or payload the model does not know: it is reported
/// as `contact` with `payload_mismatch` and the mass error, not as a collision. While it is, the
/// band test runs on the residual minus the part an extra mass between zero and the reported one
/// explains, so a collision on top of it is still detected; it clears when the residual falls
/// below `mismatch_fraction` of the band (the model was corrected, or the object was lifted
/// after the payload was changed at grasp). A residual that appears later is a collision, whatever
/// its shape: a push along gravity on the tool and a new payload cannot be told apart, and the
/// safe reading is the collision.
///
/// \code
///   auto detector = forcesense::CollisionDetector<Joints>::make(config);      // setup
///   // per cycle:
///   (void)state.update(q);
///   const auto d = detector->update(joints, state, sample, payload, bias, qd_cmd, qdd_cmd);
///   if (d.stop()) { stop_arm(); }          // collision (latched) or sensor_fault
///   // once the arm is free again, re-arm (refused while the residual is near the band):
///   if (d.fresh && detector->latched()) { (void)detector->acknowledge(); }
/// \endcode
/// Source: thesis sections 5.3 and 6.3.3.2, Figure 5-4, Table 6-4
/// (shared/data/thesis/rrc_collision_demo.md).
#pragma once

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/payload.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/verdict.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Configuration of a `CollisionDetector`.
/// \tparam M the policy's `Measurement` type
template <class M>
struct CollisionConfig {
  /// Band at rest per component [policy units], > 0; +Inf: component not monitored (the
  /// K1207i's joint 7). At least one finite.
  M threshold = M::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Band growth per rad/s of the largest commanded |q̇| [policy units / (rad/s)], >= 0.
  M velocity_gain = M::Zero();
  /// Band growth per rad/s² of the largest commanded |q̈| [policy units / (rad/s²)], >= 0.
  M acceleration_gain = M::Zero();
  int average = 1;                   ///< samples per data point, in [1, 1000] (the thesis: 10)
  int debounce_m = 1;                ///< counting data points needed, in [1, debounce_n]
  int debounce_n = 1;                ///< out of the last n data points, in [1, 64]
  double mismatch_fraction = 0.5;    ///< share of the band a payload mismatch must reach, (0, 1]
  double mismatch_alignment = 0.95;  ///< least squared cosine to an extra tool mass, (0, 1)
  /// Share of the band every component of the last data point must be back within for
  /// `acknowledge()` to re-arm, (0, 1].
  double rearm_fraction = 0.7;
};

/// \brief Band-test collision detector over the isolated measurement of sensor policy `S`.
///
/// Invariants: the configuration passed `make()`; the block holds fewer than `average` samples;
/// the latch is cleared only by `reset()` or a successful `acknowledge()`.
/// \tparam S     the sensor policy (`ForceSensor`)
/// \tparam State the chain state type it reads (default `S::State`)
template <class S, class State = typename S::State>
  requires ForceSensor<S, State>

class CollisionDetector {
 public:
  using Measurement = typename S::Measurement;               ///< the policy's measurement
  static constexpr int size = S::size;                       ///< its length
  using Result = Decision<size>;                             ///< the per-cycle result
  using JointVector = Eigen::Matrix<double, State::dof, 1>;  ///< commanded q̇ [rad/s], q̈

  /// \brief Builds a detector, checking the configuration.
  /// \param[in] config bands, averaging, debounce and mismatch settings
  /// \return the detector, or an error naming the field, the component and what to do
  static Expected<CollisionDetector> make(const CollisionConfig<Measurement>& config) {
    bool any = false;
    for (Eigen::Index i = 0; i < size; ++i) {
      const double t = config.threshold(i);
      if (std::isnan(t) || !(t > 0.0)) {
        return make_error(Errc::invalid_argument, "collision detector: threshold of component " +
                                                      std::to_string(i) +
                                                      " must be > 0 (+Inf: not monitored)");
      }
      any = any || std::isfinite(t);
      if (!std::isfinite(config.velocity_gain(i)) || config.velocity_gain(i) < 0.0 ||
          !std::isfinite(config.acceleration_gain(i)) || config.acceleration_gain(i) < 0.0) {
        return make_error(Errc::invalid_argument,
                          "collision detector: velocity and acceleration gains of component " +
                              std::to_string(i) + " must be finite and >= 0");
      }
    }
    if (!any) {
      return make_error(Errc::invalid_argument,
                        "collision detector: every threshold is +Inf; nothing would be monitored");
    }
    if (config.average < 1 || config.average > 1000) {
      return make_error(Errc::invalid_argument,
                        "collision detector: average must be in [1, 1000] samples");
    }
    if (config.debounce_n < 1 || config.debounce_n > 64 || config.debounce_m < 1 ||
        config.debounce_m > config.debounce_n) {
      return make_error(Errc::invalid_argument,
                        "collision detector: debounce needs 1 <= m <= n <= 64 (m of the last n "
                        "data points)");
    }
    if (!(config.mismatch_fraction > 0.0) || !(config.mismatch_fraction <= 1.0) ||
        !(config.mismatch_alignment > 0.0) || !(config.mismatch_alignment < 1.0)) {
      return make_error(Errc::invalid_argument,
                        "collision detector: mismatch_fraction must be in (0, 1] and "
                        "mismatch_alignment in (0, 1)");
    }
    if (!(config.rearm_fraction > 0.0) || !(config.rearm_fraction <= 1.0)) {
      return make_error(Errc::invalid_argument,
                        "collision detector: rearm_fraction must be in (0, 1]");
    }
    return CollisionDetector(config);
  }

  /// \brief Clears the latch, the debounce history, the block and the payload-mismatch state;
  /// the next data point is checked for a payload mismatch again.
  /// \note Real-time: noexcept, no allocation.
  void reset() noexcept {
    latched_ = false;
    latched_fired_.reset();
    history_ = 0;
    restart_block();
    onset_ = true;
    mismatch_ = nan();
    last_ = Result{};
    last_.health.set(HealthFlag::warming_up);
  }

  /// \brief Re-arms after a collision: clears the latch and the debounce history when the last
  /// data point was good (no fault since) and every component of its residual is within
  /// `rearm_fraction` of its band. Unlike `reset()` it keeps the block, the payload model and
  /// the payload-mismatch state: re-arming is not a new payload, so a push still going on is not
  /// taken for one. Until the next data point the repeated verdict stays `collision`.
  /// \return true when no collision is latched afterwards; false while it stays latched (the
  ///         residual is still near or over the band, or the last reading was a fault)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool acknowledge() noexcept {
    // The last data point's ratio; NaN after a fault or a reset (`Decision`'s default).
    if (latched_ && last_.ratio < config_.rearm_fraction) {
      latched_ = false;
      latched_fired_.reset();
      history_ = 0;
    }
    return !latched_;
  }

  /// \brief True while a collision is latched.
  [[nodiscard]] bool latched() const noexcept { return latched_; }

  /// \brief Components that fired in the data point that latched the collision.
  [[nodiscard]] const std::bitset<static_cast<std::size_t>(size)>& latched_fired() const noexcept {
    return latched_fired_;
  }

  /// \brief The configuration.
  [[nodiscard]] const CollisionConfig<Measurement>& config() const noexcept { return config_; }

  /// \brief One cycle: isolates the sample (`isolate()` with the bias at its stamp) and feeds it.
  /// \param[in] sensor  the sensor policy
  /// \param[in] state   chain state of this cycle (updated from the sample's joint vector)
  /// \param[in] sample  the reading
  /// \param[in] payload the payload model [kg, m tool frame]; a change starts a mismatch check
  /// \param[in] bias    the bias in use
  /// \param[in] qd_cmd  commanded joint velocity [rad/s]
  /// \param[in] qdd_cmd commanded joint acceleration [rad/s²]
  /// \return the decision (see the other overload)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Result update(const S& sensor,
                              const State& state,
                              const typename S::Sample& sample,
                              const Payload& payload,
                              const Bias<Measurement>& bias,
                              const JointVector& qd_cmd,
                              const JointVector& qdd_cmd) noexcept {
    return update(sensor, state, isolate(sensor, state, sample, payload, bias), sample.stamp,
                  payload, qd_cmd, qdd_cmd);
  }

  /// \brief One cycle on an already isolated reading.
  ///
  /// `sensor_fault` when the reading is not ok, the stamp is not finite, the state is invalid or a
  /// commanded vector or the payload is not finite: the block is discarded (the next data point
  /// needs `average` good samples) and the latch is kept. A data point whose mean residual, mean
  /// stamp or monitored band overflows the double range on finite inputs is `sensor_fault` too
  /// (`not_finite`). Between data points the last data
  /// point's verdict is repeated with `fresh` false; before the first one the verdict is
  /// `sensor_fault` with `warming_up` (no data yet: never ok). At a data point: `collision` when
  /// latched, else `contact` during a payload mismatch, else `ok`.
  /// \param[in] sensor   the sensor policy (its contact map gives the shape of a tool mass)
  /// \param[in] state    chain state of this cycle
  /// \param[in] external this cycle's `isolate()` result
  /// \param[in] stamp    the sample's time stamp [s]
  /// \param[in] payload  the payload model used for `external` [kg, m tool frame]
  /// \param[in] qd_cmd   commanded joint velocity [rad/s]
  /// \param[in] qdd_cmd  commanded joint acceleration [rad/s²]
  /// \return the decision
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Result update(const S& sensor,
                              const State& state,
                              const Isolated<Measurement>& external,
                              double stamp,
                              const Payload& payload,
                              const JointVector& qd_cmd,
                              const JointVector& qdd_cmd) noexcept {
    Result fault;
    fault.health = external.health;
    fault.stamp = stamp;
    fault.latest = stamp;
    fault.fresh = true;
    if (!std::isfinite(stamp)) {
      fault.health.set(HealthFlag::not_finite);
    }
    if (!state.valid()) {
      fault.health.set(HealthFlag::invalid_state);
    }
    if (!qd_cmd.allFinite() || !qdd_cmd.allFinite() || !detail::payload_valid(payload)) {
      fault.health.set(HealthFlag::invalid_input);
    }
    if (!fault.health.ok() || !external.value.allFinite()) {
      fault.health.set(HealthFlag::invalid_input);
      restart_block();
      last_ = fault;
      return fault;
    }
    if (payload.mass != payload_.mass || payload.cog_tool != payload_.cog_tool) {
      // A new payload model: the residual of the next data point says whether it is right.
      payload_ = payload;
      restart_block();
      onset_ = true;
      mismatch_ = nan();
    }
    sum_ += external.value;
    stamp_sum_ += stamp;
    speed_ = std::max(speed_, qd_cmd.cwiseAbs().maxCoeff());
    accel_ = std::max(accel_, qdd_cmd.cwiseAbs().maxCoeff());
    ++count_;
    if (count_ < config_.average) {
      Result held = last_;
      held.fresh = false;
      return held;
    }
    const double n = static_cast<double>(count_);
    const Measurement r = sum_ / n;
    Result d;
    d.fresh = true;
    d.stamp = stamp_sum_ / n;
    d.latest = stamp;
    const Measurement band =
        config_.threshold + speed_ * config_.velocity_gain + accel_ * config_.acceleration_gain;
    restart_block();
    // Shape of an extra 1 kg at the payload's CoG, and the band-weighted fit of the residual.
    const Measurement a = sensor.contact_map(state, State::body_count - 1, payload.cog_tool) *
                          state.chain().gravity_base();
    const Measurement w = (band.array().isFinite()).select(band.cwiseInverse(), 0.0);
    const Measurement rw = r.cwiseProduct(w);
    const Measurement aw = a.cwiseProduct(w);
    const double aa = aw.squaredNorm();
    const double rr = rw.squaredNorm();
    const double ar = aw.dot(rw);
    const double dm = aa > 0.0 ? ar / aa : 0.0;
    const bool shaped = aa > 0.0 && rr > 0.0 && ar * ar >= config_.mismatch_alignment * aa * rr;
    const double ratio_r = max_ratio(r, band);
    if (!a.allFinite()) {
      d.verdict = Verdict::sensor_fault;
      d.health.set(HealthFlag::invalid_state);
      last_ = d;
      return d;
    }
    // Finite but huge inputs can overflow the block's sums or a band: never band-test an Inf
    // residual against its debounce or a monitored component against an infinite band.
    bool overflow = !r.allFinite() || !std::isfinite(d.stamp);
    for (int i = 0; i < size; ++i) {
      overflow = overflow || (std::isfinite(config_.threshold(i)) && !std::isfinite(band(i)));
    }
    if (overflow) {
      d.verdict = Verdict::sensor_fault;
      d.ratio = nan();
      d.health.set(HealthFlag::not_finite);
      last_ = d;
      return d;
    }
    if (onset_) {
      onset_ = false;
      if (ratio_r >= config_.mismatch_fraction && shaped) {
        mismatch_ = dm;
      }
    }
    Measurement tested = r;
    if (std::isfinite(mismatch_)) {
      if (ratio_r < config_.mismatch_fraction) {
        mismatch_ = nan();
      } else {
        const double explained = std::clamp(dm, std::min(0.0, mismatch_), std::max(0.0, mismatch_));
        tested = r - explained * a;
        d.payload_mismatch = true;
        d.payload_error = explained;
      }
    }
    d.ratio = 0.0;
    for (int i = 0; i < size; ++i) {
      const double q = std::abs(tested(i)) / band(i);
      if (q > d.ratio || d.worst < 0) {
        d.ratio = q;
        d.worst = i;
      }
      if (std::abs(tested(i)) > band(i)) {
        d.fired.set(static_cast<std::size_t>(i));
      }
    }
    const std::uint64_t mask = config_.debounce_n >= 64
                                   ? ~std::uint64_t{0}
                                   : ((std::uint64_t{1} << config_.debounce_n) - 1U);
    history_ = ((history_ << 1U) | (d.fired.any() ? 1U : 0U)) & mask;
    if (!latched_ &&
        std::bitset<64>(history_).count() >= static_cast<std::size_t>(config_.debounce_m)) {
      latched_ = true;
      latched_fired_ = d.fired;
    }
    d.verdict =
        latched_ ? Verdict::collision : (d.payload_mismatch ? Verdict::contact : Verdict::ok);
    last_ = d;
    return d;
  }

 private:
  explicit CollisionDetector(const CollisionConfig<Measurement>& config) noexcept
      : config_(config) {
    reset();
  }

  static constexpr double nan() noexcept { return std::numeric_limits<double>::quiet_NaN(); }

  static double max_ratio(const Measurement& r, const Measurement& band) noexcept {
    double m = 0.0;
    for (int i = 0; i < size; ++i) {
      m = std::max(m, std::abs(r(i)) / band(i));
    }
    return m;
  }

  void restart_block() noexcept {
    sum_.setZero();
    stamp_sum_ = 0.0;
    speed_ = 0.0;
    accel_ = 0.0;
    count_ = 0;
  }

  CollisionConfig<Measurement> config_;
  Measurement sum_ = Measurement::Zero();
  double stamp_sum_ = 0.0;
  double speed_ = 0.0;
  double accel_ = 0.0;
  int count_ = 0;
  std::uint64_t history_ = 0;
  bool latched_ = false;
  std::bitset<static_cast<std::size_t>(size)> latched_fired_{};
  bool onset_ = true;
  double mismatch_ = nan();
  Payload payload_{};
  Result last_{};
};

}  // namespace forcesense
