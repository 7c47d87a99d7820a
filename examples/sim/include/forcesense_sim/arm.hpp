/// \file
/// \brief The simulated arm: forward dynamics of the truth model, a stiff position controller
/// and a fixed-step integrator.
///
/// Dynamics. `M(q) qdd + h(q, qd) + f(qd) = tau + sum_k J_k^T F_k`, with the truth model's
/// (truth.hpp) mass matrix M, Coriolis, centrifugal and gravity terms h, the output-side friction
/// f, the actuator torque tau and external point forces F_k. M is built column by column from
/// the library's recursive Newton-Euler `inverse_dynamics` (column i = tau for qdd = e_i with
/// qd = 0 and no gravity), h is `inverse_dynamics(q, qd, 0, g)`: 8 Newton-Euler passes and a 7x7
/// LDLT per step, O(n^2) where a composite-rigid-body or articulated-body algorithm would be
/// cheaper, which is fine for a simulation. Without contacts the computed-torque loop needs
/// neither: `M v + h = inverse_dynamics(q, qd, v)` and `qdd = v`, one pass per step (tests/sim
/// checks that this path equals the full one).
///
/// Controller (1 kHz, zero-order hold): computed torque from the sim's own full model,
/// `tau = M(q) (qdd_ref + Kp e + Kd de) + h(q, qd) + f(qd)`, e = q_ref - q, with Kp = w^2,
/// Kd = 2 zeta w (w = 2 pi 10 Hz, zeta = 1 by default): a stiff, critically damped position loop
/// whose error stays zero in free motion and which pushes back on every contact. A contact force
/// reaches the sensors through this loop: 1 - (1 + w t) exp(-w t) of J^T F after t (82 % after
/// 50 ms, 99 % after 0.1 s); until then the links' inertia takes the rest.
///
/// Integrator: semi-implicit (symplectic) Euler with a fixed step (default 1 ms):
/// `qd_{k+1} = qd_k + dt qdd_k`, `q_{k+1} = q_k + dt qd_{k+1}`; first order, with a bounded
/// energy error on conservative motion (tests/sim checks the energy balance of a free swing).
///
/// Sensors. The torque transmitted through joint i's sensor is the actuator torque tau_i (the
/// friction acts on the output side, between the sensor and the link), which by the equation
/// above equals `inverse_dynamics(q, qd, qdd) + f(qd) - sum J^T F`: the distal links' dynamics,
/// the friction and the contacts (`transmitted_torque`).
#pragma once

#include <cmath>
#include <numbers>
#include <span>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/payload.hpp>
#include <forcesense/chain/state.hpp>

#include "forcesense_sim/truth.hpp"

namespace forcesense::sim {

using JointMatrix = Eigen::Matrix<double, 7, 7>;  ///< 7 x 7 (mass matrix)

/// \brief A force applied at a point fixed on a body (a contact, or a hanging mass' weight).
struct PointForce {
  int body = 0;                     ///< body index (chain.hpp: 1..7 links, 8 flange, 9 tool)
  Vector3 point = Vector3::Zero();  ///< point in the body's frame [m]
  Vector3 force = Vector3::Zero();  ///< force on the arm, base axes [N]
};

/// \brief Position, velocity and acceleration the controller tracks.
struct Reference {
  JointVector q = JointVector::Zero();    ///< [rad]
  JointVector qd = JointVector::Zero();   ///< [rad/s]
  JointVector qdd = JointVector::Zero();  ///< [rad/s^2]
};

/// \brief Simulation settings.
struct ArmConfig {
  double dt = 1e-3;                                  ///< integration and control step [s]
  double bandwidth = 2.0 * std::numbers::pi * 10.0;  ///< w of the position loop [rad/s]
  double damping = 1.0;                              ///< zeta of the position loop
  Friction friction{};                               ///< output-side joint friction
};

/// \brief What one step did (values at the start of the step, where the torque was applied).
struct StepRecord {
  double t = 0.0;                                 ///< time [s]
  JointVector q = JointVector::Zero();            ///< [rad]
  JointVector qd = JointVector::Zero();           ///< [rad/s]
  JointVector qdd = JointVector::Zero();          ///< [rad/s^2]
  JointVector tau = JointVector::Zero();          ///< actuator = transmitted torque [N m]
  JointVector tau_contact = JointVector::Zero();  ///< sum J^T F of the point forces [N m]
};

/// \brief Mass matrix of the truth model at the state's q, from `inverse_dynamics` columns.
/// \param[in]  s an updated state of `TruthArm`
/// \param[out] M the 7 x 7 mass matrix [kg m^2]
/// \return false when the state is invalid
inline bool mass_matrix(const ChainState<TruthArm>& s, JointMatrix& M) {
  const JointVector zero = JointVector::Zero();
  for (Eigen::Index i = 0; i < 7; ++i) {
    JointVector e = zero;
    e(i) = 1.0;
    JointVector col;
    if (!inverse_dynamics(s, zero, e, Vector3::Zero(), Payload{}, col)) {
      return false;
    }
    M.col(i) = col;
  }
  M = 0.5 * (M + M.transpose()).eval();  // symmetric to rounding
  return true;
}

/// \brief Sum of J^T F over the point forces at the state's q [N m].
inline JointVector contact_torque(const ChainState<TruthArm>& s, std::span<const PointForce> f) {
  JointVector sum = JointVector::Zero();
  for (const PointForce& p : f) {
    JointVector t;
    if (joint_torques_from_force(s, p.body, p.point, p.force, t)) {
      sum += t;
    } else {
      sum.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return sum;
}

/// \brief The simulated arm (state, controller, integrator).
class ArmSim {
 public:
  /// \brief An arm at rest at `q0`.
  /// \param[in] q0     start configuration [rad]
  /// \param[in] config step, loop gains, friction
  explicit ArmSim(const JointVector& q0, const ArmConfig& config = {}) : config_(config), q_(q0) {}

  /// \brief One controlled step tracking `ref` with the point forces `forces` applied.
  /// \return the record of the step
  StepRecord step(const Reference& ref, std::span<const PointForce> forces) {
    return advance(&ref, nullptr, forces);
  }

  /// \brief One uncontrolled step with actuator torque `tau` [N m] (free swing when zero).
  /// \return the record of the step
  StepRecord step_torque(const JointVector& tau, std::span<const PointForce> forces) {
    return advance(nullptr, &tau, forces);
  }

  /// \brief Kinetic plus potential energy of the truth model (potential zero at the base) [J].
  [[nodiscard]] double energy() {
    (void)state_.update(q_);
    JointMatrix M;
    (void)mass_matrix(state_, M);
    double potential = 0.0;
    const Vector3 g = TruthArm::gravity_base();
    for (int i = 1; i <= 7; ++i) {
      potential -=
          RrcK1207iTruth::masses[static_cast<std::size_t>(i - 1)].mass * g.dot(state_.cog_base(i));
    }
    return 0.5 * qd_.dot(M * qd_) + potential;
  }

  [[nodiscard]] const JointVector& q() const noexcept { return q_; }  ///< [rad]

  [[nodiscard]] const JointVector& qd() const noexcept { return qd_; }  ///< [rad/s]

  [[nodiscard]] double time() const noexcept { return t_; }  ///< [s]

  [[nodiscard]] const ArmConfig& config() const noexcept { return config_; }  ///< settings

 private:
  StepRecord advance(const Reference* ref,
                     const JointVector* tau_in,
                     std::span<const PointForce> forces) {
    StepRecord r;
    r.t = t_;
    r.q = q_;
    r.qd = qd_;
    (void)state_.update(q_);
    const JointVector f = config_.friction.torque(qd_);
    if (ref != nullptr && forces.empty()) {
      // Computed torque without contacts: M v + h = inverse_dynamics(q, qd, v), and the
      // closed loop gives qdd = v exactly; one Newton-Euler pass instead of eight and a solve.
      const double w = config_.bandwidth;
      r.qdd = ref->qdd + w * w * (ref->q - q_) + 2.0 * config_.damping * w * (ref->qd - qd_);
      (void)inverse_dynamics(state_, qd_, r.qdd, TruthArm::gravity_base(), Payload{}, r.tau);
      r.tau += f;
      r.tau_contact.setZero();
      qd_ += config_.dt * r.qdd;
      q_ += config_.dt * qd_;
      t_ += config_.dt;
      return r;
    }
    JointMatrix M;
    (void)mass_matrix(state_, M);
    JointVector h;
    (void)inverse_dynamics(state_, qd_, JointVector::Zero(), TruthArm::gravity_base(), Payload{},
                           h);
    if (ref != nullptr) {
      const double w = config_.bandwidth;
      const JointVector v =
          ref->qdd + w * w * (ref->q - q_) + 2.0 * config_.damping * w * (ref->qd - qd_);
      r.tau = M * v + h + f;
    } else {
      r.tau = *tau_in;
    }
    r.tau_contact = contact_torque(state_, forces);
    r.qdd = M.ldlt().solve(r.tau - h - f + r.tau_contact);
    qd_ += config_.dt * r.qdd;
    q_ += config_.dt * qd_;
    t_ += config_.dt;
    return r;
  }

  ArmConfig config_;
  ChainState<TruthArm> state_{};
  JointVector q_;
  JointVector qd_ = JointVector::Zero();
  double t_ = 0.0;
};

/// \brief The torque each joint's sensor transmits, from the truth model: the distal links'
/// dynamics plus the output-side friction minus the contacts' J^T F.
/// \param[in] q      configuration [rad]
/// \param[in] qd     velocity [rad/s]
/// \param[in] qdd    acceleration [rad/s^2]
/// \param[in] forces point forces on the arm (contacts, hanging weights)
/// \param[in] friction the friction model
/// \return the transmitted torque [N m]; NaN when q is not finite
inline JointVector transmitted_torque(const JointVector& q,
                                      const JointVector& qd,
                                      const JointVector& qdd,
                                      std::span<const PointForce> forces,
                                      const Friction& friction = {}) {
  ChainState<TruthArm> s;
  JointVector tau = JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
  if (!s.update(q) || !inverse_dynamics(s, qd, qdd, TruthArm::gravity_base(), Payload{}, tau)) {
    return tau;
  }
  return tau + friction.torque(qd) - contact_torque(s, forces);
}

}  // namespace forcesense::sim
