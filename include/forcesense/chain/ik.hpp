/// \file
/// \brief `DifferentialIk<ChainT>`: one damped least-squares step from a Cartesian increment of the
/// tool to a joint increment, with manipulability-dependent damping, joint position and velocity
/// limits, and a null-space term that centres the joints and pushes them away from their limits.
///
/// The step (Nakamura and Hanafusa 1986; Wampler 1986; Chiaverini 1997), for the task Jacobian J
/// (rows 0-2 of the geometric Jacobian in position mode, all six in pose mode) with singular
/// value decomposition J = U S V^T:
///   - manipulability w = prod(sigma_i); damping lambda^2 = lambda_min^2 when w >= w0, else
///     lambda_min^2 + lambda_max^2 (1 - w / w0)^2, so lambda >= lambda_min > 0 always;
///   - task step dq_t = sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T dx (damped: bounded by
///     |dx| / (2 lambda) in every direction, finite at a singularity);
///   - null-space step dq_n = N z with N = I - V_r V_r^T, V_r the right singular vectors of the
///     singular values above `rank_tolerance` (the projector of the exact rank-truncated
///     pseudo-inverse, N = I - J^+ J, not of the damped inverse, so J dq_n = 0 to rounding when
///     J has full rank); z = centring (q_mid - q) plus a repulsive term within `limit_margin` of
///     a limit;
///   - velocity limits, the task first: the task step is scaled by one factor
///     s = min(1, min_i(v_max_i dt / |dq_t,i|)) (so its Cartesian direction is kept), and the
///     null-space step gets what the limits leave, dq = s dq_t + s_n dq_n with the largest
///     s_n in [0, 1] that keeps every |dq_i| <= v_max_i dt (s_n = 0 when s < 1): a secondary
///     wish never slows the task down;
///   - position limits: a joint whose step would leave [lower, upper] is stopped at the limit
///     and the remaining joints re-solve what is left of the task (at most dof rounds).
///
/// A configuration is reported singular when the smallest singular value is below
/// `singular_threshold`; the result then names the Cartesian direction of that singular value
/// (the left singular vector u_min, [linear; angular] in base axes).
///
/// Increments are in base frame 0 at the tool point: `dx` is [dp; dtheta], the translation of
/// the point [m] and the rotation vector of the body [rad], the same as a twist times one cycle.
///
/// \code
///   auto ik = forcesense::DifferentialIk<Arm>::make({});        // setup: checks the options
///   const auto r = ik->toward(state, T_base_target, forcesense::IkMode::pose);   // per cycle
///   if (r.ok()) { q += r.dq; }                                  // otherwise r.dq is zero
/// \endcode
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>

namespace forcesense {

/// \brief Which part of the tool pose the step controls.
enum class IkMode : std::uint8_t {
  position,  ///< the point's position only (3 task rows); orientation is left to the null space
  pose,      ///< position and orientation (6 task rows)
};

/// \brief Options of `DifferentialIk`, checked by `make()`.
struct IkOptions {
  int body = -1;                    ///< body the task point is on; -1: the chain's tool
  Vector3 point = Vector3::Zero();  ///< the task point in that body's frame [m]
  double damping_min = 1e-6;        ///< lambda_min, the damping far from singularities (> 0)
  double damping_max = 0.05;        ///< lambda_max, added as the manipulability drops to zero
  /// w0: manipulability below which damping is added [m^3 in position mode; m^3 rad^3 for pose]
  double manipulability_threshold = 1e-3;
  double singular_threshold = 1e-3;  ///< smallest singular value that flags `singular` [m/rad]
  double rank_tolerance = 1e-9;      ///< singular values at or below it span no task direction
  double centring_gain = 0.0;        ///< null-space pull toward the middle of each range, per step
  double limit_margin = 0.1;         ///< zone near a limit where the repulsive term acts [rad]
  double limit_gain = 0.1;           ///< repulsive pull, fraction of the zone entered, per step
  double limit_guard = 1e-6;         ///< distance kept from each position limit [rad]
  double cycle_period = 1e-3;        ///< dt: the step is taken in this time [s]
  double velocity_scale = 1.0;       ///< fraction of each robot velocity limit used, (0, 1]
  /// Largest |dq_i| per step for joints whose robot velocity limit is 0 (not published) [rad]
  double unpublished_step_limit = std::numeric_limits<double>::infinity();
};

/// \brief One differential IK step and how it was obtained.
///
/// Invariant: when `health.ok()` is false, `dq` is zero (hold the joints): a command is never
/// built from bad data. `dq` always respects the position limits and velocity limits.
/// \tparam Dof number of joints
template <int Dof>
struct [[nodiscard]] IkStep {
  Eigen::Matrix<double, Dof, 1> dq = Eigen::Matrix<double, Dof, 1>::Zero();  ///< joint increment
                                                                             ///< [rad or m]
  /// The null-space part of `dq` (centring and limit repulsion, cut to the velocity limits the
  /// task step leaves) [rad or m]
  Eigen::Matrix<double, Dof, 1> dq_null = Eigen::Matrix<double, Dof, 1>::Zero();
  HealthFlags health{};   ///< `invalid_state` / `invalid_input` / `not_finite` when not ok
  bool singular = false;  ///< smallest singular value < singular_threshold
  Vector6 singular_direction = Vector6::Zero();  ///< u_min, [linear; angular] base axes (unit)
  double sigma_min = std::numeric_limits<double>::quiet_NaN();       ///< smallest singular value
  double manipulability = std::numeric_limits<double>::quiet_NaN();  ///< w = prod(sigma_i)
  double damping = std::numeric_limits<double>::quiet_NaN();         ///< lambda used (> 0)
  double velocity_scale = 1.0;  ///< factor s <= 1 the task step was scaled by for velocity limits
  double null_scale = 1.0;      ///< factor s_n in [0, 1] the null-space step was scaled by
  int rank = 0;                 ///< singular values above rank_tolerance
  std::uint32_t clamped = 0;    ///< bit i: joint i+1 was stopped at a position limit

  /// \brief True when `dq` may be commanded.
  [[nodiscard]] bool ok() const noexcept { return health.ok(); }
};

/// \brief Damped least-squares differential IK for a chain (see the file comment for the method).
///
/// Invariant: the options passed `make()`'s checks. Stateless between calls: every step reads
/// the cycle's `ChainState`.
/// \tparam ChainT a `Chain<Robot>`
template <class ChainT>
class DifferentialIk {
 public:
  static constexpr int dof = ChainT::dof;            ///< number of joints
  using JointVector = typename ChainT::JointVector;  ///< one value per joint
  using Step = IkStep<dof>;                          ///< the per-cycle result

  /// \brief Checks the options and builds the solver.
  /// \param[in] options damping, tolerances, limits and gains
  /// \return the solver, or `invalid_argument` naming the option and its allowed range
  static Expected<DifferentialIk> make(const IkOptions& options) {
    const auto bad = [](const std::string& what) {
      return make_error(Errc::invalid_argument, "differential IK: " + what);
    };
    const IkOptions& o = options;
    if (o.body != -1 && (o.body < 1 || o.body > ChainT::tool)) {
      return bad("body " + std::to_string(o.body) + " is not a moving body; use 1 .. " +
                 std::to_string(ChainT::tool) + ", or -1 for the tool");
    }
    if (!o.point.allFinite()) {
      return bad("the task point holds NaN or Inf");
    }
    if (!(o.damping_min > 0.0) || !std::isfinite(o.damping_min)) {
      return bad("damping_min must be finite and > 0 (the damped solve needs lambda > 0)");
    }
    if (!(o.damping_max >= 0.0) || !std::isfinite(o.damping_max)) {
      return bad("damping_max must be finite and >= 0");
    }
    if (!(o.manipulability_threshold > 0.0) || !std::isfinite(o.manipulability_threshold)) {
      return bad("manipulability_threshold must be finite and > 0");
    }
    if (!(o.singular_threshold > 0.0) || !(o.rank_tolerance > 0.0) ||
        !std::isfinite(o.singular_threshold) || !std::isfinite(o.rank_tolerance)) {
      return bad("singular_threshold and rank_tolerance must be finite and > 0");
    }
    if (!(o.centring_gain >= 0.0 && o.centring_gain <= 1.0) ||
        !(o.limit_gain >= 0.0 && o.limit_gain <= 1.0)) {
      return bad("centring_gain and limit_gain are fractions per step, in [0, 1]");
    }
    if (!(o.limit_margin >= 0.0) || !std::isfinite(o.limit_margin) || !(o.limit_guard >= 0.0) ||
        !std::isfinite(o.limit_guard)) {
      return bad("limit_margin and limit_guard must be finite and >= 0 [rad]");
    }
    if (!(o.cycle_period > 0.0) || !std::isfinite(o.cycle_period)) {
      return bad("cycle_period must be finite and > 0 [s]");
    }
    if (!(o.velocity_scale > 0.0 && o.velocity_scale <= 1.0)) {
      return bad("velocity_scale must be in (0, 1]");
    }
    if (!(o.unpublished_step_limit > 0.0)) {
      return bad("unpublished_step_limit must be > 0 [rad] (+Inf: unbounded)");
    }
    for (int i = 0; i < dof; ++i) {
      const JointLimits& l = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
      if (!(l.lower + 2.0 * o.limit_guard < l.upper)) {
        return bad("joint " + std::to_string(i + 1) +
                   " has an empty range once limit_guard is kept from both limits");
      }
    }
    DifferentialIk ik;
    ik.o_ = o;
    if (ik.o_.body == -1) {
      ik.o_.body = ChainT::tool;
    }
    for (int i = 0; i < dof; ++i) {
      const JointLimits& l = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
      ik.lower_(i) = l.lower + o.limit_guard;
      ik.upper_(i) = l.upper - o.limit_guard;
      ik.max_step_(i) = l.velocity > 0.0 ? l.velocity * o.velocity_scale * o.cycle_period
                                         : o.unpublished_step_limit;
    }
    return ik;
  }

  /// \brief The options in use (body resolved).
  [[nodiscard]] const IkOptions& options() const noexcept { return o_; }

  /// \brief One step for a Cartesian increment.
  /// \param[in] state this cycle's chain state
  /// \param[in] dx    increment [dp; dtheta] in base frame 0 at the task point [m, rad]; in
  ///                  position mode the rotation part is ignored
  /// \param[in] mode  position-only or full pose
  /// \return the step; zero `dq` and a fault when the state is invalid or `dx` is not finite
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Step solve(const ChainState<ChainT>& state,
                           const Vector6& dx,
                           IkMode mode) const noexcept {
    if (mode == IkMode::position) {
      return solve_rows<3>(state, dx);
    }
    return solve_rows<6>(state, dx);
  }

  /// \brief One step toward a target pose of the task point's frame (orientation: the body's).
  /// \param[in] state         this cycle's chain state
  /// \param[in] T_base_target target pose in base frame 0 (position only is used in
  ///                          `IkMode::position`)
  /// \param[in] mode          position-only or full pose
  /// \return the step (see `solve`)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Step toward(const ChainState<ChainT>& state,
                            const Isometry3& T_base_target,
                            IkMode mode) const noexcept {
    return solve(state, pose_error(state, T_base_target), mode);
  }

  /// \brief The error [dp; dtheta] from the current task frame to `T_base_target`, base axes:
  /// position difference and the rotation vector of R_target R_current^T.
  /// \param[in] state         this cycle's chain state
  /// \param[in] T_base_target target pose in base frame 0
  /// \return the error [m, rad]; NaN when the state is invalid
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector6 pose_error(const ChainState<ChainT>& state,
                                   const Isometry3& T_base_target) const noexcept {
    const Isometry3& T = state.T_base_body(o_.body);
    const Vector3 p = T.translation() + T.linear() * o_.point;
    Vector6 e;
    e.template head<3>() = T_base_target.translation() - p;
    const Matrix3 dR = T_base_target.linear() * T.linear().transpose();
    const Eigen::AngleAxisd aa(dR);
    e.template tail<3>() = aa.angle() * aa.axis();
    return e;
  }

 private:
  DifferentialIk() = default;

  template <int M>
  [[nodiscard]] Step solve_rows(const ChainState<ChainT>& state, const Vector6& dx) const noexcept {
    Step r;
    if (!state.valid()) {
      r.health.set(HealthFlag::invalid_state);
    }
    if (!dx.template head<M>().allFinite()) {
      r.health.set(HealthFlag::invalid_input);
    }
    if (!r.health.ok()) {
      return r;
    }
    typename ChainT::Jacobian J6;
    if (!jacobian(state, o_.body, o_.point, J6)) {
      r.health.set(HealthFlag::invalid_state);
      return r;
    }
    using TaskJ = Eigen::Matrix<double, M, dof>;
    using TaskV = Eigen::Matrix<double, M, 1>;
    const TaskJ J = J6.template topRows<M>();
    const JointVector q = state.q();

    // Null-space wish: centring plus repulsion from limits.
    JointVector z;
    for (int i = 0; i < dof; ++i) {
      const double mid = 0.5 * (lower_(i) + upper_(i));
      double zi = o_.centring_gain * (mid - q(i));
      if (o_.limit_margin > 0.0) {
        const double to_upper = upper_(i) - q(i);
        const double to_lower = q(i) - lower_(i);
        if (to_upper < o_.limit_margin) {
          zi -= o_.limit_gain * (o_.limit_margin - std::max(to_upper, 0.0));
        }
        if (to_lower < o_.limit_margin) {
          zi += o_.limit_gain * (o_.limit_margin - std::max(to_lower, 0.0));
        }
      }
      z(i) = zi;
    }

    // Joints stopped at a limit drop out of the task (column zeroed) and keep their step.
    JointVector fixed_dq = JointVector::Zero();
    std::uint32_t locked = 0;
    TaskV task = dx.template head<M>();
    JointVector dq = JointVector::Zero();
    for (int round = 0; round <= dof; ++round) {
      TaskJ Jf = J;
      for (int i = 0; i < dof; ++i) {
        if ((locked >> static_cast<unsigned>(i)) & 1U) {
          Jf.col(i).setZero();
        }
      }
      const TaskV rhs = task - J * fixed_dq;
      const Eigen::JacobiSVD<TaskJ> svd(Jf, Eigen::ComputeFullU | Eigen::ComputeFullV);
      if (svd.info() != Eigen::Success) {
        // Eigen leaves the factors unset for a non-finite matrix: never read them.
        r.health.set(HealthFlag::not_finite);
        r.dq.setZero();
        r.dq_null.setZero();
        return r;
      }
      const auto& S = svd.singularValues();
      const auto& U = svd.matrixU();
      const auto& V = svd.matrixV();
      double w = 1.0;
      for (int i = 0; i < M; ++i) {
        w *= S(i);
      }
      const double w0 = o_.manipulability_threshold;
      double lambda2 = o_.damping_min * o_.damping_min;
      if (w < w0) {
        const double f = 1.0 - w / w0;
        lambda2 += o_.damping_max * o_.damping_max * f * f;
      }
      // Locked columns are zero, so their unit vectors lie in the null space of Jf; taking them
      // out of z keeps the locked joints' steps as fixed.
      JointVector z_free = z;
      for (int i = 0; i < dof; ++i) {
        if ((locked >> static_cast<unsigned>(i)) & 1U) {
          z_free(i) = 0.0;
        }
      }
      JointVector dq_task = JointVector::Zero();
      JointVector range_proj = JointVector::Zero();  // V_r V_r^T z, so dq_null = (I - J^+ J) z
      int rank = 0;
      const TaskV ut_rhs = U.transpose() * rhs;
      for (int i = 0; i < M; ++i) {
        dq_task += (S(i) / (S(i) * S(i) + lambda2) * ut_rhs(i)) * V.col(i);
        if (S(i) > o_.rank_tolerance) {
          range_proj += V.col(i).dot(z_free) * V.col(i);
          ++rank;
        }
      }
      JointVector dq_null = z_free - range_proj;
      for (int i = 0; i < dof; ++i) {
        if ((locked >> static_cast<unsigned>(i)) & 1U) {
          dq_null(i) = 0.0;
          dq_task(i) = 0.0;
        }
      }
      const JointVector primary = fixed_dq + dq_task;
      if (round == 0) {
        r.sigma_min = S(M - 1);
        r.manipulability = w;
        r.damping = std::sqrt(lambda2);
        r.rank = rank;
        r.singular = S(M - 1) < o_.singular_threshold;
        if (r.singular) {
          r.singular_direction.setZero();
          r.singular_direction.template head<M>() = U.col(M - 1);
        }
      }
      // Velocity limits: one factor for the task step, so its direction is kept; the null-space
      // step takes what is left, |primary_i + s_n null_i| <= max_i.
      double s = 1.0;
      for (int i = 0; i < dof; ++i) {
        const double a = std::abs(primary(i));
        if (a > max_step_(i)) {
          s = std::min(s, max_step_(i) / a);
        }
      }
      double s_n = s < 1.0 ? 0.0 : 1.0;
      for (int i = 0; i < dof && s_n > 0.0; ++i) {
        const double b = std::abs(dq_null(i));
        if (std::abs(primary(i) + dq_null(i)) > max_step_(i) && b > 0.0) {
          const double toward = dq_null(i) > 0.0 ? primary(i) : -primary(i);
          s_n = std::min(s_n, std::max(0.0, (max_step_(i) - toward) / b));
        }
      }
      dq = s * primary + s_n * dq_null;
      r.dq_null = s_n * dq_null;
      r.velocity_scale = s;
      r.null_scale = s_n;
      // Position limits: stop the joints that would cross and re-solve without them.
      bool crossed = false;
      for (int i = 0; i < dof; ++i) {
        if ((locked >> static_cast<unsigned>(i)) & 1U) {
          continue;
        }
        const double next = q(i) + dq(i);
        if (next > upper_(i) || next < lower_(i)) {
          const double target = std::clamp(q(i), lower_(i), upper_(i));
          const double bound = next > upper_(i) ? upper_(i) : lower_(i);
          // From outside the range, move back inside; from inside, stop at the limit.
          fixed_dq(i) = (q(i) > upper_(i) || q(i) < lower_(i)) ? target - q(i) : bound - q(i);
          locked |= 1U << static_cast<unsigned>(i);
          crossed = true;
        }
      }
      if (!crossed) {
        break;
      }
      dq = fixed_dq;  // everything locked on the last round: hold at the limits
      r.dq_null.setZero();
    }
    if (!dq.allFinite()) {
      r.health.set(HealthFlag::not_finite);
      return r;
    }
    // Rounding in a re-solved round may leave a joint a hair past its bound: clip exactly.
    for (int i = 0; i < dof; ++i) {
      const double lo = std::min(lower_(i), q(i));
      const double hi = std::max(upper_(i), q(i));
      dq(i) = std::clamp(q(i) + dq(i), lo, hi) - q(i);
    }
    r.clamped = locked;
    r.dq = dq;
    return r;
  }

  IkOptions o_{};
  JointVector lower_ = JointVector::Zero();
  JointVector upper_ = JointVector::Zero();
  JointVector max_step_ = JointVector::Zero();
};

}  // namespace forcesense
