/// \file
/// \brief Bias (tare) of a force sensor with staleness: `TareAccumulator` (checked samples,
/// per cycle), `tare()` (the bias and why it is refused), `Bias` (the bias in use, re-tared
/// without a jump, its age and the angle turned since). isolation/drift.hpp says when a tare is
/// needed (`DriftMonitor`).
///
/// What a tare stores. `bias = mean(measured - internal(state, payload))` over samples taken
/// while the arm is still and nothing touches it. With a correct tool model that offset is the
/// sensor's own and stays valid in every pose; with an unknown or wrong tool model (the thesis'
/// case, section 5.2.5: bias valid only while the orientation is unchanged) the unmodelled weight
/// is folded into the bias and is right only in the tare's orientation. So the tare also keeps
/// the direction of gravity in the sensor's frame: `Bias::tilt()` says how far the sensor has
/// turned relative to gravity since, and `Bias::age()` how old the bias is; a user decides from
/// them (and from `DriftMonitor`, isolation/drift.hpp) when to tare again.
///
/// Reference frame of the gravity direction: the sensor frame for a `SixAxisSensor`
/// (`T_base_sensor`), the chain's tool frame for every other policy.
///
/// Rules: nothing biases implicitly (an un-tared `Bias` gives NaN, so `isolate` faults); a tare
/// uses only samples that pass the sensor's check; it refuses an unsteady window (the arm moved
/// or a contact varied) and, when a previous bias is given, a change larger than the drift
/// allowance plus the noise (a contact is seen); a re-tare blends from the old bias to the new
/// one over `blend_time`, so the isolated output does not jump.
///
/// \code
///   forcesense::TareAccumulator<Wrist> acc(50);          // setup
///   // per cycle, while still and free:  (void)acc.add(wrist, state, sample, payload);
///   auto tared = forcesense::tare(acc, config, bias.state());   // on the user's command
///   if (!tared) { report(tared.error().message); } else { (void)bias.set(*tared, now); }
///   const auto ext = forcesense::isolate(wrist, state, sample, payload, bias);  // per cycle
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

namespace detail {

inline constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();

/// Rotation base -> reference frame of a policy: the sensor frame of a six-axis sensor, the
/// tool frame otherwise.
template <class S, class State>
Matrix3 R_base_reference(const S& sensor, const State& state) noexcept {
  if constexpr (SixAxisSensor<S, State>) {
    return sensor.T_base_sensor(state).linear();
  } else {
    return state.T_base_body(State::body_count - 1).linear();
  }
}

}  // namespace detail

/// \brief Unit direction of gravity in the policy's reference frame (sensor frame of a
/// six-axis sensor, tool frame otherwise).
/// \param[in] sensor the sensor policy
/// \param[in] state  chain state of this cycle
/// \return the unit vector; all NaN when the state is invalid or gravity is zero
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires ForceSensor<S, State>

[[nodiscard]] Vector3 gravity_direction(const S& sensor, const State& state) noexcept {
  const Vector3 g_base = state.chain().gravity_base();
  const double n = g_base.norm();
  if (!state.valid() || !(n > 0.0) || !std::isfinite(n)) {
    return Vector3::Constant(detail::nan_value);
  }
  return detail::R_base_reference(sensor, state).transpose() * (g_base / n);
}

/// \brief A stored tare: readable and settable, so a user can save and restore it.
///
/// Invariant of a valid state (`valid()`): `bias` and `noise` finite, `noise >= 0`,
/// `gravity_reference` a unit vector, `stamp` finite, `samples >= 2`.
/// \tparam M the policy's `Measurement` type
template <class M>
struct BiasState {
  M bias = M::Constant(detail::nan_value);   ///< mean of measured - internal [policy units]
  M noise = M::Constant(detail::nan_value);  ///< std of one sample about that mean, from the
                                             ///< tare's own samples [policy units]
  Vector3 gravity_reference = Vector3::Constant(detail::nan_value);  ///< unit gravity direction
                                                                     ///< in the reference frame
  double stamp = detail::nan_value;  ///< time of the tare's last sample [s]
  int samples = 0;                   ///< samples averaged
  int rejected = 0;                  ///< samples refused by the sensor check (not averaged)

  /// \brief True when the invariant holds.
  [[nodiscard]] bool valid() const noexcept {
    return bias.allFinite() && noise.allFinite() && (noise.array() >= 0.0).all() &&
           gravity_reference.allFinite() && std::abs(gravity_reference.norm() - 1.0) < 1e-6 &&
           std::isfinite(stamp) && samples >= 2;
  }
};

/// \brief Collects the samples of one tare, per cycle: each is checked by the sensor and taken
/// only when good; the window is split in two halves so that `tare()` can tell a steady reading
/// from a drifting one.
///
/// Invariant: `used() <= capacity()`; once full, further samples are ignored.
/// \tparam S the sensor policy
template <class S>
class TareAccumulator {
 public:
  using Measurement = typename S::Measurement;  ///< the policy's measurement

  /// \brief An empty accumulator for `count` samples (clamped to >= 4).
  /// \param[in] count good samples to average (the first half and the second half are compared)
  explicit TareAccumulator(int count = 50) noexcept : capacity_(std::max(count, 4)) { reset(); }

  /// \brief Empties the accumulator.
  /// \note Real-time: noexcept, no allocation.
  void reset() noexcept {
    for (auto& h : half_) {
      h.n = 0;
      h.mean.setZero();
      h.m2.setZero();
    }
    gravity_sum_.setZero();
    last_stamp_ = detail::nan_value;
    rejected_ = 0;
  }

  /// \brief Adds one sample: `sample.value - internal(state, payload)`, when the sample passes
  /// `sensor.check()`, the state is valid and the result is finite.
  /// \param[in] sensor  the sensor policy
  /// \param[in] state   chain state of this sample
  /// \param[in] sample  the reading
  /// \param[in] payload the payload model the bias is taken against (CoG in the tool frame)
  /// \return ok when taken; the fault (sample flags, `invalid_state`, `invalid_input`,
  ///         `not_finite`) when refused (counted in `rejected()`); ok and nothing taken when full
  /// \note Real-time: noexcept, no allocation.
  template <class State>
    requires ForceSensor<S, State>

  [[nodiscard]] HealthFlags add(const S& sensor,
                                const State& state,
                                const typename S::Sample& sample,
                                const Payload& payload) noexcept {
    if (full()) {
      return {};
    }
    const Isolated<Measurement> r =
        isolate(sensor, state, sample, payload, Measurement::Zero().eval());
    const Vector3 g = gravity_direction(sensor, state);
    HealthFlags h = r.health;
    if (h.ok() && !g.allFinite()) {
      h.set(HealthFlag::invalid_state);
    }
    if (!h.ok()) {
      ++rejected_;
      return h;
    }
    Half& half = half_[used() < capacity_ / 2 ? 0 : 1];
    ++half.n;
    const Measurement delta = r.value - half.mean;
    half.mean += delta / static_cast<double>(half.n);
    half.m2 += delta.cwiseProduct(r.value - half.mean);
    gravity_sum_ += g;
    last_stamp_ = sample.stamp;
    return h;
  }

  /// \brief Good samples taken.
  [[nodiscard]] int used() const noexcept { return half_[0].n + half_[1].n; }

  /// \brief Samples refused by the sensor check, the state or finiteness.
  [[nodiscard]] int rejected() const noexcept { return rejected_; }

  /// \brief Samples wanted.
  [[nodiscard]] int capacity() const noexcept { return capacity_; }

  /// \brief True when `capacity()` good samples have been taken.
  [[nodiscard]] bool full() const noexcept { return used() >= capacity_; }

  /// \brief Count, mean and sum of squared deviations of half `k` (0 first, 1 second).
  /// \param[in] k 0 or 1
  /// \param[out] mean mean of measured - internal over the half [policy units]
  /// \param[out] m2   sum of squared deviations from that mean [policy units^2]
  /// \return samples in the half
  int half(int k, Measurement& mean, Measurement& m2) const noexcept {
    const Half& h = half_[k == 0 ? 0 : 1];
    mean = h.mean;
    m2 = h.m2;
    return h.n;
  }

  /// \brief Sum of the unit gravity directions of the samples taken (reference frame).
  [[nodiscard]] const Vector3& gravity_sum() const noexcept { return gravity_sum_; }

  /// \brief Time stamp of the last sample taken [s] (NaN when none).
  [[nodiscard]] double last_stamp() const noexcept { return last_stamp_; }

 private:
  struct Half {
    int n = 0;
    Measurement mean;
    Measurement m2;
  };

  int capacity_;
  std::array<Half, 2> half_{};
  Vector3 gravity_sum_ = Vector3::Zero();
  double last_stamp_ = detail::nan_value;
  int rejected_ = 0;
};

/// \brief How a tare judges its window.
/// \tparam M the policy's `Measurement` type
template <class M>
struct TareConfig {
  /// Largest change of each component from the previous bias that is still drift, not a contact
  /// [policy units], > 0 (for example the sensor's drift over the time between tares). Used only
  /// when a previous bias is given.
  M max_change = M::Constant(detail::nan_value);
  /// A difference counts as "above the noise level" beyond this many standard errors, > 0.
  double k_sigma = 4.0;
};

/// \brief The bias of a tare window, or why it must not be used (first tare: no previous bias,
/// so only the window's own steadiness is checked; the user asserts that nothing touches).
///
/// Refuses with: `too_few_samples` (fewer than 4 good samples); `not_finite`; `degenerate` when
/// the two halves of the window differ by more than `k_sigma` standard errors in a component
/// (the arm moved or a contact varied during the tare). The noise is estimated from the window
/// (pooled scatter within the halves), never assumed.
/// \param[in] acc    the collected samples
/// \param[in] config `k_sigma` (`max_change` is unused here)
/// \return the tare, or an error naming the component and the numbers
template <class S>
Expected<BiasState<typename S::Measurement>> tare(
    const TareAccumulator<S>& acc, const TareConfig<typename S::Measurement>& config) {
  using M = typename S::Measurement;
  if (!(config.k_sigma > 0.0) || !std::isfinite(config.k_sigma)) {
    return make_error(Errc::invalid_argument, "tare: k_sigma must be finite and > 0");
  }
  M m1;
  M m2;
  M q1;
  M q2;
  const int n1 = acc.half(0, m1, q1);
  const int n2 = acc.half(1, m2, q2);
  const int n = n1 + n2;
  if (n1 < 2 || n2 < 2) {
    return make_error(Errc::too_few_samples,
                      "tare: " + std::to_string(n) + " good samples (" +
                          std::to_string(acc.rejected()) +
                          " refused by the sensor check); keep the arm still and free and add at "
                          "least 4, 2 in each half of the window");
  }
  const double w1 = static_cast<double>(n1) / static_cast<double>(n);
  const M mean = w1 * m1 + (1.0 - w1) * m2;
  const M var = (q1 + q2) / static_cast<double>(n - 2);
  const M sd = var.cwiseMax(0.0).cwiseSqrt();
  if (!mean.allFinite() || !sd.allFinite()) {
    return make_error(Errc::not_finite, "tare: the window's mean or scatter is not finite");
  }
  const double se_scale = std::sqrt(1.0 / static_cast<double>(n1) + 1.0 / static_cast<double>(n2));
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    const double diff = std::abs(m1(i) - m2(i));
    const double tol =
        config.k_sigma * sd(i) * se_scale +
        64.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(m1(i)), std::abs(m2(i)));
    if (diff > tol) {
      return make_error(Errc::degenerate,
                        "tare: not steady: component " + std::to_string(i) + " changed by " +
                            detail::format_number<4>(diff) +
                            " between the two halves of the window (" +
                            detail::format_number<4>(config.k_sigma) +
                            " standard errors = " + detail::format_number<4>(tol) +
                            "); the arm moved or a contact varied: hold still, remove the "
                            "contact and tare again");
    }
  }
  BiasState<M> s;
  s.bias = mean;
  s.noise = sd;
  const double gn = acc.gravity_sum().norm();
  s.gravity_reference = acc.gravity_sum() / gn;
  s.stamp = acc.last_stamp();
  s.samples = n;
  s.rejected = acc.rejected();
  if (!s.valid()) {
    return make_error(Errc::not_finite,
                      "tare: gravity direction or time stamp of the window is not finite, or the "
                      "sensor turned half a turn during the tare");
  }
  return s;
}

/// \brief The bias of a tare window checked against the previous bias: as the first-tare
/// overload, and it also refuses (`out_of_range`) when a component moved from the previous bias
/// by more than `max_change` plus `k_sigma` standard errors of the two means: a contact is seen
/// (or the bias drifted beyond what `max_change` allows; a user who knows that nothing touches
/// calls the first-tare overload).
/// \param[in] acc      the collected samples
/// \param[in] config   `max_change` (> 0 per component) and `k_sigma`
/// \param[in] previous the bias in use (`Bias::state()`); must be valid
/// \return the tare, or an error naming the component and the numbers
template <class S>
Expected<BiasState<typename S::Measurement>> tare(
    const TareAccumulator<S>& acc,
    const TareConfig<typename S::Measurement>& config,
    const BiasState<typename S::Measurement>& previous) {
  if (!previous.valid()) {
    return make_error(Errc::invalid_argument,
                      "tare: the previous bias is not valid; for a first tare call tare(acc, "
                      "config) without one");
  }
  if (!config.max_change.allFinite() || !(config.max_change.array() > 0.0).all()) {
    return make_error(Errc::invalid_argument,
                      "tare: max_change must be finite and > 0 in every component (the largest "
                      "bias drift between two tares, policy units)");
  }
  auto next = tare(acc, config);
  if (!next) {
    return next;
  }
  const auto& s = *next;
  for (Eigen::Index i = 0; i < s.bias.size(); ++i) {
    const double d = std::abs(s.bias(i) - previous.bias(i));
    const double se =
        std::sqrt(s.noise(i) * s.noise(i) / static_cast<double>(s.samples) +
                  previous.noise(i) * previous.noise(i) / static_cast<double>(previous.samples));
    const double allowed = config.max_change(i) + config.k_sigma * se;
    if (d > allowed) {
      return make_error(Errc::out_of_range,
                        "tare: contact seen: component " + std::to_string(i) + " is " +
                            detail::format_number<4>(d) +
                            " from the previous bias, more than the drift "
                            "allowance plus noise (" +
                            detail::format_number<4>(allowed) +
                            "); remove the contact and tare again, or, if nothing touches (a "
                            "changed tool), tare without the previous bias");
    }
  }
  return next;
}

/// \brief The bias in use: a tare, blended in over `blend_time()` when it replaces another, with
/// its age and the angle the sensor has turned relative to gravity since.
///
/// Invariant: `at(t)` is NaN before the first successful `set()` (nothing biases implicitly);
/// afterwards it moves linearly from the bias in use at the time of `set()` to the new one over
/// `blend_time()`, then stays.
/// \tparam M the policy's `Measurement` type
template <class M>
class Bias {
 public:
  /// \brief An un-tared bias with a blend time.
  /// \param[in] blend_time time over which a re-tare is blended in [s]; negative or NaN gives 0
  explicit Bias(double blend_time = 0.2) noexcept
      : blend_time_(std::isfinite(blend_time) && blend_time > 0.0 ? blend_time : 0.0) {}

  /// \brief Starts using `state` at time `now`; from the first tare on, blends from the current
  /// bias so the output does not jump.
  /// \param[in] state a valid tare (from `tare()` or a saved `state()`)
  /// \param[in] now   time [s], in the clock of the samples' stamps
  /// \return ok; `invalid_input` (nothing changed) when `state` is not valid or `now` not finite
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] HealthFlags set(const BiasState<M>& state, double now) noexcept {
    HealthFlags h;
    if (!state.valid() || !std::isfinite(now)) {
      h.set(HealthFlag::invalid_input);
      return h;
    }
    from_ = state_.valid() ? at(now) : state.bias;
    if (!from_.allFinite()) {
      from_ = state.bias;
    }
    state_ = state;
    start_ = now;
    return h;
  }

  /// \brief The bias at time `stamp`: blended during a re-tare.
  /// \param[in] stamp time [s]
  /// \return the bias [policy units]; all NaN before the first `set()` or for a non-finite stamp
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] M at(double stamp) const noexcept {
    if (!state_.valid() || !std::isfinite(stamp)) {
      return M::Constant(detail::nan_value);
    }
    const double w = blend_time_ > 0.0 ? std::clamp((stamp - start_) / blend_time_, 0.0, 1.0) : 1.0;
    if (w >= 1.0) {
      return state_.bias;
    }
    return from_ + w * (state_.bias - from_);
  }

  /// \brief True while a re-tare is being blended in at `stamp`.
  [[nodiscard]] bool blending(double stamp) const noexcept {
    return state_.valid() && blend_time_ > 0.0 && stamp < start_ + blend_time_ &&
           (state_.bias - from_).cwiseAbs().maxCoeff() > 0.0;
  }

  /// \brief The stored tare (to save it; restore with `set()`).
  [[nodiscard]] const BiasState<M>& state() const noexcept { return state_; }

  /// \brief The blend time [s].
  [[nodiscard]] double blend_time() const noexcept { return blend_time_; }

  /// \brief Age of the bias: `now - state().stamp` [s]; NaN before the first tare.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] double age(double now) const noexcept {
    return state_.valid() ? now - state_.stamp : detail::nan_value;
  }

  /// \brief Angle the sensor's reference frame has turned relative to gravity since the tare
  /// [rad, 0..pi]: with an unknown tool model the bias holds only while this stays small.
  /// \param[in] sensor the sensor policy the tare was taken with
  /// \param[in] state  chain state of this cycle
  /// \return the angle; NaN before the first tare or when the state is invalid
  /// \note Real-time: noexcept, no allocation.
  template <class S, class State>
    requires ForceSensor<S, State>

  [[nodiscard]] double tilt(const S& sensor, const State& state) const noexcept {
    if (!state_.valid()) {
      return detail::nan_value;
    }
    const Vector3 g = gravity_direction(sensor, state);
    // atan2 of |cross| and dot keeps small angles accurate (acos loses them near 1).
    return std::atan2(g.cross(state_.gravity_reference).norm(), g.dot(state_.gravity_reference));
  }

 private:
  BiasState<M> state_{};
  M from_ = M::Constant(detail::nan_value);
  double start_ = detail::nan_value;
  double blend_time_;
};

/// \brief `isolate()` with the bias in use at the sample's time stamp (blended during a
/// re-tare): faults with `invalid_input` before the first tare.
/// \param[in] sensor  the sensor policy
/// \param[in] state   chain state of this cycle
/// \param[in] sample  the reading
/// \param[in] payload mass [kg] and CoG [m, tool frame] held at the tool
/// \param[in] bias    the bias in use
/// \return the external part and its health (see the general overload)
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires ForceSensor<S, State>

[[nodiscard]] Isolated<typename S::Measurement> isolate(
    const S& sensor,
    const State& state,
    const typename S::Sample& sample,
    const Payload& payload,
    const Bias<typename S::Measurement>& bias) noexcept {
  return isolate(sensor, state, sample, payload, bias.at(sample.stamp).eval());
}

}  // namespace forcesense
