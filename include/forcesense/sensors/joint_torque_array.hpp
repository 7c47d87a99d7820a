/// \file
/// \brief `JointTorqueSensors`: a torque sensor in every joint (the RRC K1207i's); models
/// `JointTorqueArray`.
///
/// Sign convention (read this before using the numbers). Component i-1 of the measurement is
/// the torque the joint's actuator applies about +z of D-H frame i [N·m] — the holding torque,
/// what a joint torque sensor reads while the arm is still (shared/data/robots/rrc_k1207i.md;
/// thesis eq. 5-1 calibrates the sensors to this model torque). With the manipulator equation
/// `M(q) qdd + C(q, qd) qd + g(q) = tau + J_p^T f_ext`, at rest `tau = g(q) - J_p^T f_ext`:
///   - `internal(state, payload)` is `g(q)` with the payload, the chain's `gravity_torques`; in
///     motion, `internal(state, motion, payload)` is the full inverse dynamics (`ModelsMotion`);
///   - `contact_map(state, body, p)` is `-J_p^T`, the change a contact force `f` [N, base axes]
///     at the point causes: the actuators push back against it. Joints beyond the contact body
///     have zero rows (their columns of `J_p` are zero). Note the minus sign: a residual
///     `measured - internal` of a contact is `-J_p^T f`, not `+J_p^T f`.
/// The two agree: `g(q) = -sum_links J_cog^T (m g_base)`, each weight being a force at its CoG.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/motion.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Torque sensors about every joint axis of chain `ChainT`; models `JointTorqueArray`.
///
/// Invariant: every range is > 0 (possibly +Inf: no saturation check for that joint).
/// \tparam ChainT a `Chain<Robot>`
template <class ChainT>
class JointTorqueSensors {
 public:
  /// Torque about each joint axis, holding convention [N·m] (see the file comment).
  using Measurement = typename ChainT::JointVector;
  /// Number of joints.
  static constexpr int size = ChainT::dof;
  /// Measurement with time stamp, sequence and status.
  using Sample = SensorSample<Measurement>;
  /// Map from a force [N, base axes] to the joint torques: `-J_p^T` [m].
  using ContactMap = Eigen::Matrix<double, size, 3>;
  /// Map from a wrench [f; n] at a point [N, N·m, base axes] to the joint torques: `-J^T`.
  using WrenchMap = Eigen::Matrix<double, size, 6>;
  /// The chain state read by the per-cycle members.
  using State = ChainState<ChainT>;

  /// \brief Sensors with unbounded range (no saturation check).
  JointTorqueSensors() noexcept { limit_.setConstant(std::numeric_limits<double>::infinity()); }

  /// \brief Sensors with a measuring range per joint.
  /// \param[in] range |torque| at which joint i-1's reading is flagged saturated [N·m], > 0
  ///                  (+Inf disables the check for that joint)
  /// \return the sensors, or `invalid_argument` naming the first bad joint (1-based)
  static Expected<JointTorqueSensors> make(const Measurement& range) {
    for (Eigen::Index i = 0; i < size; ++i) {
      if (!(range(i) > 0.0)) {
        return make_error(Errc::invalid_argument,
                          "joint torque sensors: range of joint " + std::to_string(i + 1) +
                              " must be > 0 [N m] (use +Inf for no saturation check)");
      }
    }
    JointTorqueSensors s;
    s.limit_ = range;
    return s;
  }

  /// \brief Per-joint range [N·m].
  [[nodiscard]] const Measurement& range() const noexcept { return limit_; }

  /// \brief Holding torques of gravity at rest: the chain's `gravity_torques` with the payload,
  /// gravity `state.chain().gravity_base()`.
  /// \param[in] state   chain state of this cycle
  /// \param[in] payload mass [kg] held at the tool frame, CoG in the tool frame [m]
  /// \return g(q) [N·m]; all NaN (fail-safe: never a plausible "no load") when
  ///         `!state.valid()`, the payload's mass or CoG is NaN/Inf, or the gravity model
  ///         rejects the input
  /// \note Real-time: noexcept, no allocation. Thesis §5 (quasi-static gravity model).
  [[nodiscard]] Measurement internal(const State& state, const Payload& payload) const noexcept {
    Measurement tau;
    if (!state.valid() || !std::isfinite(payload.mass) || !payload.cog_tool.allFinite() ||
        !gravity_torques(state, state.chain().gravity_base(), payload, tau)) {
      return Measurement::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return tau;
  }

  /// \brief What the joints read without contacts while the arm moves: the rigid-body inverse
  /// dynamics `M(q) q̈ + C(q, q̇) q̇ + g(q)` of the chain with the payload as a rigid body on the
  /// tool (the chain's `inverse_dynamics`), gravity `state.chain().gravity_base()`.
  ///
  /// Friction is not a rigid-body term and is not included: pass a `JointFriction` to the
  /// in-motion `isolate()`. With `motion.qd = motion.qdd = 0` this equals `internal(state,
  /// payload)`.
  /// \param[in] state   chain state of this cycle (supplies q)
  /// \param[in] motion  joint velocities [rad/s] and accelerations [rad/s²] of this cycle
  /// \param[in] payload mass [kg], CoG in the tool frame [m], inertia about the CoG [kg·m²]
  /// \return tau [N·m]; all NaN (fail-safe) when `!state.valid()`, the motion is not finite or
  ///         the payload (its inertia included) is not finite
  /// \note Real-time: noexcept, no allocation. Craig ch. 6 (iterative Newton-Euler).
  [[nodiscard]] Measurement internal(const State& state,
                                     const Motion<size>& motion,
                                     const Payload& payload) const noexcept {
    Measurement tau;
    if (!state.valid() || !motion.finite() ||
        !inverse_dynamics(state, motion.qd, motion.qdd, state.chain().gravity_base(), payload,
                          tau)) {
      return Measurement::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return tau;
  }

  /// \brief Map from a force at a body point to the joint torque readings: `-J_p^T`, where
  /// `J_p` is the position Jacobian (d point / d q, base axes) of the point.
  ///
  /// Rows of joints beyond `body` are zero; a body outside [0, dof+2] gives a zero map.
  /// \param[in] state  chain state of this cycle
  /// \param[in] body   body the point is fixed to (0 base .. dof+2 tool)
  /// \param[in] p_body the point, in that body's frame [m]
  /// \return the dof x 3 map [m]; all NaN (fail-safe) when `!state.valid()` or `p_body` holds
  ///         NaN/Inf, whatever the body
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] ContactMap contact_map(const State& state,
                                       int body,
                                       const Vector3& p_body) const noexcept {
    if (!state.valid() || !p_body.allFinite()) {
      return ContactMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    if (body < 0 || body > ChainT::tool) {
      return ContactMap::Zero();
    }
    typename ChainT::Jacobian J;
    if (!jacobian(state, body, p_body, J, Frame::base)) {
      return ContactMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return -J.template topRows<3>().transpose();
  }

  /// \brief Map from a wrench at a body point to the joint torque readings: `-J^T`, where `J`
  /// is the 6 x dof geometric Jacobian of the point (rows: velocity of the point, angular
  /// velocity of the body; base axes), so `M * [f; n]` is the reading change of a force `f` [N]
  /// and a moment `n` [N·m] (base axes) at the point. Models `MapsWrenches`.
  ///
  /// Its first three columns are `contact_map(state, body, p_body)`; rows of joints beyond
  /// `body` are zero; a body outside [0, dof+2] gives a zero map.
  /// \param[in] state  chain state of this cycle
  /// \param[in] body   body the point is fixed to (0 base .. dof+2 tool)
  /// \param[in] p_body the point, in that body's frame [m]
  /// \return the dof x 6 map [m | -]; all NaN (fail-safe) when `!state.valid()` or `p_body`
  ///         holds NaN/Inf, whatever the body
  /// \note Real-time: noexcept, no allocation. Thesis eq. 4-29 (tau = J^T F).
  [[nodiscard]] WrenchMap wrench_map(const State& state,
                                     int body,
                                     const Vector3& p_body) const noexcept {
    if (!state.valid() || !p_body.allFinite()) {
      return WrenchMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    if (body < 0 || body > ChainT::tool) {
      return WrenchMap::Zero();
    }
    typename ChainT::Jacobian J;
    if (!jacobian(state, body, p_body, J, Frame::base)) {
      return WrenchMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return -J.transpose();
  }

  /// \brief Flags a sample: keeps the transport's flags, adds `not_finite` (a torque or the
  /// time stamp is NaN/Inf) and `saturated` (|torque| >= range); `component` is the first bad
  /// joint, 0-based.
  /// \param[in] sample the sample to check
  /// \return its status
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] HealthFlags check(const Sample& sample) const noexcept {
    HealthFlags s = sample.status;
    if (!std::isfinite(sample.stamp)) {
      s.set(HealthFlag::not_finite);
    }
    for (Eigen::Index i = 0; i < size; ++i) {
      const double v = sample.value(i);
      if (!std::isfinite(v)) {
        s.set(HealthFlag::not_finite, static_cast<int>(i));
      } else if (std::abs(v) >= limit_(i)) {
        s.set(HealthFlag::saturated, static_cast<int>(i));
      }
    }
    return s;
  }

 private:
  Measurement limit_;
};

}  // namespace forcesense
