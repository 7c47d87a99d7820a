/// \file
/// \brief Sensor-policy concepts: `ForceSensor` and its refinements `SixAxisSensor`,
/// `JointTorqueArray`, `ContactSkin` and `ModelsMotion` (DESIGN.md §4, STYLE.md §3.3).
///
/// A sensor policy tells the generic algorithms (isolation, collision detection, thresholds,
/// sensitivity) three things about one kind of sensor, and nothing else:
///   1. what it measures: a fixed-size `Measurement` column vector in SI units, delivered with
///      sample metadata (`SensorSample`: time stamp, sequence number, status bits);
///   2. what internal sources produce in that measurement: `internal(state, payload)` (link
///      weights, tool weight, the payload's weight);
///   3. how a contact force would show in it: `contact_map(state, body, p_body)`, the fixed-size
///      `size x 3` matrix that maps a pure force at a point on a body, given in base-frame axes
///      [N], to the change it causes in the measurement.
///
/// The concepts are built from small `detail::` concepts, mp-units style, so that a failing
/// `static_assert` names the missing piece. A policy is an object (it holds its mounting,
/// ranges, taxel geometry); its per-cycle members are `const` and `noexcept`, which the concepts
/// enforce.
///
/// Semantic requirements every policy meets (the compiler cannot check these; the policies'
/// tests do, in tests/sensors/):
///   - Superposition. A sensor at rest reads, up to noise and bias,
///     `internal(state, payload) + sum_k contact_map(state, body_k, p_k) * f_k` for contact
///     forces `f_k` [N, base axes] at points `p_k` [m, body frame].
///   - Gravity is a force at a centre of gravity. For every weight the sensor can see (a link
///     beyond the sensor, the tool, the payload), its part of `internal` equals
///     `contact_map(state, body, cog) * (m * g_base)`; weights the sensor cannot see contribute
///     nothing, and `contact_map` is zero for bodies it cannot see.
///   - Units: SI throughout ([N], [N·m], [m], [s]); frames as each policy documents.
///   - Invalid kinematics: if `state.valid()` is false (a non-finite joint vector was given to
///     `ChainState::update`), `internal` and `contact_map` return all-NaN results, so that any
///     isolation built on them fails its finiteness check and yields `sensor_fault` (fail-safe);
///     they never return a plausible-looking number from stale kinematics.
///   - `check(sample)` never passes a sample with a NaN/Inf value or time stamp, or a component
///     at or beyond the sensor's range; it keeps every flag the transport already set. It has
///     no history, so staleness is judged by `StaleGuard` (signal/stale_guard.hpp), whose fault the
///     transport records as `HealthFlag::stale`.
///   - Per-cycle members (`internal`, `contact_map`, `check`) are `noexcept`, allocate nothing and
///     use fixed-size types only.
#pragma once

#include <concepts>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include <forcesense/chain/motion.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>

namespace forcesense {

/// \brief One sensor sample: a measurement in the policy's SI units and frame, with metadata.
/// \tparam M the policy's fixed-size `Measurement` type
template <class M>
struct SensorSample {
  M value = M::Zero();         ///< the measurement (units and frame: see the policy)
  double stamp = 0.0;          ///< acquisition time [s], monotonic clock of the user's choice
  std::uint32_t sequence = 0;  ///< sample counter from the device or transport (uint32 and
                               ///< wrapping, as ATI RDT; `StaleGuard` in signal/stale_guard.hpp
                               ///< checks it and the stamp, and its verdict sets `stale`)
  HealthFlags status{};        ///< flags already set by the transport (device status word, ...)
};

/// \brief A tactile element of a contact skin. Geometry is fixed to one body of the chain.
struct Taxel {
  int body = 0;  ///< body index (0 base, 1..dof links, dof+1 flange, dof+2 tool)
  Vector3 position = Vector3::Zero();  ///< centre of the taxel, in the body frame [m]
  Vector3 normal = Vector3::UnitZ();   ///< outward unit normal of the surface, in the body frame
  double area = 0.0;                   ///< sensing area [m²]; its radius is sqrt(area / pi)
};

namespace detail {

/// A fixed-size column vector of doubles (an Eigen plain matrix with one column).
template <class M>
concept FixedSizeColumn = std::derived_from<M, Eigen::MatrixBase<M>> &&
                          std::same_as<typename M::Scalar, double> &&
                          (static_cast<int>(M::ColsAtCompileTime) == 1) &&
                          (static_cast<int>(M::RowsAtCompileTime) > 0);

/// The chain state a policy reads: a `ChainState`-like type with a compile-time `dof` and a
/// validity flag.
template <class State>
concept ChainStateLike = requires(const State& state) {
  { State::dof } -> std::convertible_to<int>;
  { state.valid() } -> std::same_as<bool>;
};

/// `S::Measurement` is a fixed-size column and `S::size` is its length.
template <class S>
concept HasMeasurement = requires {
  typename S::Measurement;
  requires FixedSizeColumn<typename S::Measurement>;
  { S::size } -> std::convertible_to<int>;
  requires static_cast<int>(S::size) == static_cast<int>(S::Measurement::RowsAtCompileTime);
};

/// `S::Sample` is the measurement with its metadata.
template <class S>
concept HasSample = requires {
  typename S::Sample;
  requires std::same_as<typename S::Sample, SensorSample<typename S::Measurement>>;
};

/// `S::ContactMap` is the `size x 3` matrix from a force [N] to the measurement.
template <class S>
concept HasContactMapType = requires {
  typename S::ContactMap;
  requires std::same_as<typename S::ContactMap, Eigen::Matrix<double, S::size, 3>>;
};

/// `s.internal(state, payload)` predicts the reading of internal sources, `noexcept`.
template <class S, class State>
concept PredictsInternal = requires(const S& s, const State& state, const Payload& payload) {
  { s.internal(state, payload) } -> std::same_as<typename S::Measurement>;
  requires noexcept(s.internal(state, payload));
};

/// `s.internal(state, motion, payload)` predicts the reading of internal sources while the chain
/// moves (`Motion<State::dof>`), `noexcept`.
template <class S, class State>
concept PredictsMotion = requires(const S& s,
                                  const State& state,
                                  const Motion<State::dof>& motion,
                                  const Payload& payload) {
  { s.internal(state, motion, payload) } -> std::same_as<typename S::Measurement>;
  requires noexcept(s.internal(state, motion, payload));
};

/// `s.contact_map(state, body, p_body)` gives the map of a force at a body point, `noexcept`.
template <class S, class State>
concept MapsContacts = requires(const S& s, const State& state, int body, const Vector3& p_body) {
  { s.contact_map(state, body, p_body) } -> std::same_as<typename S::ContactMap>;
  requires noexcept(s.contact_map(state, body, p_body));
};

/// `s.wrench_map(state, body, p_body)` gives the `size x 6` map of a wrench at a body point,
/// `noexcept`.
template <class S, class State>
concept MapsWrenchesAt = requires(const S& s, const State& state, int body, const Vector3& p_body) {
  { s.wrench_map(state, body, p_body) } -> std::same_as<Eigen::Matrix<double, S::size, 6>>;
  requires noexcept(s.wrench_map(state, body, p_body));
};

/// `s.check(sample)` flags non-finite and saturated samples, `noexcept`.
template <class S>
concept ChecksSamples = requires(const S& s, const typename S::Sample& sample) {
  { s.check(sample) } -> std::same_as<HealthFlags>;
  requires noexcept(s.check(sample));
};

/// Six components, readable as a named `Wrench`, with a sensor frame on the chain.
template <class S, class State>
concept WrenchReading = (static_cast<int>(S::size) == 6) &&
                        requires(const S& s, const State& state, const typename S::Measurement& m) {
  { s.to_wrench(m) } -> std::same_as<Wrench>;
  requires noexcept(s.to_wrench(m));
  { s.T_base_sensor(state) } -> std::same_as<Isometry3>;
  requires noexcept(s.T_base_sensor(state));
};

/// One component per joint of the chain.
template <class S, class State>
concept PerJointReading = (static_cast<int>(S::size) == static_cast<int>(State::dof));

/// Taxel geometry: `s.taxel(i)` and the taxel covering a body point (`-1` when none).
template <class S>
concept TaxelGeometry = requires(const S& s, int i, int body, const Vector3& p_body) {
  { s.taxel(i) } -> std::same_as<const Taxel&>;
  requires noexcept(s.taxel(i));
  { s.covering_taxel(body, p_body) } -> std::same_as<int>;
  requires noexcept(s.covering_taxel(body, p_body));
};

}  // namespace detail

/// \brief A force sensor policy on a kinematic chain (DESIGN.md §4).
///
/// Syntactic requirements (checked here), for `const S& s`, a `const State& state`
/// (`ChainState<C>`), a `const Payload& payload`, an `int body` and a `const Vector3& p_body`:
///   - `S::Measurement`: fixed-size Eigen column of doubles; `S::size` its length;
///   - `S::Sample` is `SensorSample<S::Measurement>` (time stamp [s], sequence, status bits);
///   - `S::ContactMap` is `Eigen::Matrix<double, S::size, 3>`;
///   - `s.internal(state, payload) -> S::Measurement`, `noexcept`: the reading that link, tool
///     and payload weights produce at rest (payload: mass [kg], CoG in the chain's tool frame);
///   - `s.contact_map(state, body, p_body) -> S::ContactMap`, `noexcept`: `M * f_base` is the
///     change in the reading caused by a pure force `f_base` [N, base-frame axes] acting at the
///     point `p_body` [m] fixed on body `body` (0 base, 1..dof links, dof+1 flange, dof+2 tool);
///   - `s.check(sample) -> HealthFlags`, `noexcept`: the transport's flags plus `not_finite`
///     and `saturated` found in the sample.
///
/// Semantic requirements: see the file comment (superposition, gravity as a force at the CoG,
/// SI units, NaN on invalid kinematics, real-time rules).
/// Parameters: `S` is the policy type, `State` the chain state type it reads
/// (`ChainState<Chain<Robot>>`); every refinement below takes the same two.
template <class S, class State>
concept ForceSensor = detail::ChainStateLike<State> && detail::HasMeasurement<S> &&
    detail::HasSample<S> && detail::HasContactMapType<S> && detail::PredictsInternal<S, State> &&
    detail::MapsContacts<S, State> && detail::ChecksSamples<S>;

/// \brief A six-axis force/torque sensor: a `ForceSensor` whose measurement is one wrench.
///
/// Adds: `S::size == 6`, the order is [fx, fy, fz, nx, ny, nz] (`_fn`, as ROS and KDL) in the
/// sensor frame with the moment about the sensor origin; `s.to_wrench(m) -> Wrench` names the
/// parts (`noexcept`); `s.T_base_sensor(state) -> Isometry3` is the pose of the sensor frame in
/// the base frame (`noexcept`).
template <class S, class State>
concept SixAxisSensor = ForceSensor<S, State> && detail::WrenchReading<S, State>;

/// \brief Torque sensors in every joint: a `ForceSensor` with one component per joint.
///
/// Adds: `S::size == State::dof`; component i-1 is the torque about joint i's axis (+z of D-H
/// frame i) [N·m], in the holding (actuator) convention of the chain's `gravity_torques`: what
/// the sensor reads when the arm holds still.
template <class S, class State>
concept JointTorqueArray = ForceSensor<S, State> && detail::PerJointReading<S, State>;

/// \brief A contact skin: a `ForceSensor` whose components are taxels measuring normal force.
///
/// Adds: `s.taxel(i) -> const Taxel&` (body, position, outward normal, area) and
/// `s.covering_taxel(body, p_body) -> int`, the taxel that senses a contact at that point
/// (-1 when none), both `noexcept`. Component i is the pressing force on taxel i [N] (positive
/// when pushed inward, against its outward normal).
template <class S, class State>
concept ContactSkin = ForceSensor<S, State> && detail::TaxelGeometry<S>;

/// \brief A `ForceSensor` that also models what the internal sources produce while the chain
/// moves: the weights plus the inertial forces of everything it carries.
///
/// Adds: `s.internal(state, motion, payload) -> S::Measurement`, `noexcept`, for a
/// `Motion<State::dof>` (q̇, q̈ of this cycle): the reading without contacts at that motion
/// (joint torques: the rigid-body inverse dynamics; wrist: the downstream bodies' weights minus
/// their mass times acceleration, moved to the sensor). Semantic requirements: with
/// `motion.qd = motion.qdd = 0` it equals `internal(state, payload)`; all NaN when
/// `!state.valid()`, the motion is not finite or the payload (inertia included) is not finite.
/// The skin does not model it: no weight or inertial force of the arm presses on a taxel (its
/// `internal` is zero at rest and in motion alike), so the quasi-static `isolate()` is already
/// exact for it, and the in-motion `isolate()` does not compile for it rather than suggest a
/// motion model that does not exist.
template <class S, class State>
concept ModelsMotion = ForceSensor<S, State> && detail::PredictsMotion<S, State>;

/// \brief A `ForceSensor` that also says how a full wrench at a body point shows in its reading
/// (optional: the wrist sensor and the joint torque sensors have it, a skin of normal-force
/// taxels does not).
///
/// Adds: `s.wrench_map(state, body, p_body) -> Eigen::Matrix<double, S::size, 6>`, `noexcept`:
/// `M * [f; n]` is the change in the reading caused by a force `f` [N] and a moment `n` [N·m],
/// both in base-frame axes, acting at the point `p_body` [m] fixed on body `body`. Its first
/// three columns equal `contact_map(state, body, p_body)`; it is zero for bodies the sensor
/// cannot see and all NaN when `!state.valid()` or `p_body` is not finite (as `contact_map`).
/// Joint torques: `-J^T` with `J` the 6 x dof geometric Jacobian of the point (base axes);
/// wrist sensor: the wrench transform (adjoint) from the point to the sensor origin, sensor axes.
template <class S, class State>
concept MapsWrenches = ForceSensor<S, State> && detail::MapsWrenchesAt<S, State>;

}  // namespace forcesense
