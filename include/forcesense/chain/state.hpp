/// \file
/// \brief `ChainState`: every frame, joint axis, joint origin and CoG of a chain for one joint
/// vector, computed once per cycle by `update()`; every kinematics and dynamics function reads it.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/chain.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/chain/compose.hpp>
#include <forcesense/detail/chain/rows.hpp>
#include <forcesense/detail/chain/sincos.hpp>
#include <forcesense/detail/chain/unroll.hpp>
#include <forcesense/detail/chain/vec.hpp>

namespace forcesense {

/// \brief Per-cycle kinematic workspace of a `Chain` (pinocchio's Data): the pose of every body
/// in base frame 0 and the CoG of every link in base frame 0, for the joint vector last given to
/// `update()`.
///
/// Invariants:
/// - `valid()` is true exactly when the last `update()` received a finite joint vector; a newly
///   constructed state is invalid.
/// - When valid, `T_base_body(b)` is the pose of body b for `q()` (Craig eq. 3.6 chained), with
///   `T_base_body(0)` the identity, and `cog_base(i) = T_base_body(i) * Robot::masses[i-1].cog`.
/// - When invalid (fail-safe, chain.hpp): `q()`, the rotation and translation of every pose
///   (the base's included), every axis, origin and CoG are quiet NaN (the bottom row of each pose
///   stays 0 0 0 1), so that anything computed from an invalid state is NaN, never the identity
///   or zero. Every kinematics and dynamics function given an invalid state fills its outputs
///   with NaN and returns false. `update()` is `[[nodiscard]]`: check it.
///
/// \tparam ChainT a `Chain<Robot>`
template <class ChainT>
class ChainState {
 public:
  using ChainType = ChainT;                              ///< the chain type
  using RobotType = typename ChainT::RobotType;          ///< the constexpr description
  using JointVector = typename ChainT::JointVector;      ///< one value per joint [rad or m]
  static constexpr int dof = ChainT::dof;                ///< number of joints
  static constexpr int body_count = ChainT::body_count;  ///< base, links, flange, tool

  /// \brief A state for `chain` (its mount and tool are copied), invalid until `update()`.
  /// \param[in] chain the chain whose mount and tool transforms this state uses
  explicit ChainState(const ChainT& chain = ChainT{}) noexcept : chain_(chain) {
    tool_is_identity_ = chain_.T_flange_tool.matrix() == Eigen::Matrix4d::Identity();
    invalidate();
  }

  /// \brief Computes every frame and CoG for joint vector `q`: each joint's sine and cosine once
  /// (all joints together, fdlibm polynomials, within 2.3e-16 of std::sin/std::cos), then one
  /// folded D-H step per link (Craig eq. 3.6), the flange, the tool and the CoGs.
  /// \param[in] q joint values (dim dof) [rad for revolute, m for prismatic joints]
  /// \return true when `q` is finite; false when it holds NaN or Inf, in which case the state is
  ///         set to the documented fail-safe (`valid()` false, every pose, axis, origin, CoG and
  ///         `q()` NaN).
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool update(const JointVector& q) noexcept {
    if (!detail::all_finite(q.data(), static_cast<std::size_t>(dof))) {
      invalidate();
      return false;
    }
    if (!valid_) {
      T_base_body_[0].setIdentity();  // NaN while invalid; every other pose is rewritten below
    }
    for (Eigen::Index i = 0; i < dof; ++i) {
      q_.data()[i] = q.data()[i];
    }
    constexpr DhLink base_row = detail::base_row<RobotType>();
    // Frame preceding joint 1: the base itself, or the fixed `Robot::base` row beyond it.
    if constexpr (detail::is_identity_row(base_row)) {
      compose_links(T_base_body_[0]);
    } else {
      Isometry3 T_base_pre = Isometry3::Identity();
      detail::compose_dh<detail::BaseRow<RobotType>, true>(T_base_body_[0], 0.0, 1.0, 0.0,
                                                           T_base_pre);
      compose_links(T_base_pre);
    }
    constexpr auto n = static_cast<std::size_t>(dof);
    if constexpr (detail::is_identity_row(RobotType::flange)) {
      copy_pose(T_base_body_[n], T_base_body_[n + 1]);
    } else if constexpr (detail::AxisRows<RobotType>) {
      detail::compose_fixed<detail::FlangeRow<RobotType>>(T_base_body_[n], T_base_body_[n + 1]);
    } else {
      detail::compose_dh<detail::FlangeRow<RobotType>, true>(T_base_body_[n], 0.0, 1.0, 0.0,
                                                             T_base_body_[n + 1]);
    }
    if (tool_is_identity_) {
      copy_pose(T_base_body_[n + 1], T_base_body_[n + 2]);
    } else {
      detail::compose_rigid(T_base_body_[n + 1], chain_.T_flange_tool, T_base_body_[n + 2]);
    }
    detail::static_for<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t k = decltype(i)::value;
      constexpr LinkMass m = RobotType::masses[k];
      const Isometry3& T = T_base_body_[k + 1];
      if constexpr (m.cog[0] == 0.0 && m.cog[1] == 0.0 && m.cog[2] == 0.0) {
        const double* M = T.data();
        double* out = cog_base_[k + 1].data();
        out[0] = M[12];
        out[1] = M[13];
        out[2] = M[14];
      } else {
        // Whole 4-element columns (SSE2 pairs); the fourth entry is dropped.
        const double* M = T.data();
        detail::V4 c = detail::load4(M + 12);
        if constexpr (m.cog[0] != 0.0) {
          c = c + m.cog[0] * detail::load4(M);
        }
        if constexpr (m.cog[1] != 0.0) {
          c = c + m.cog[1] * detail::load4(M + 4);
        }
        if constexpr (m.cog[2] != 0.0) {
          c = c + m.cog[2] * detail::load4(M + 8);
        }
        double* out = cog_base_[k + 1].data();
        out[0] = c.v[0];
        out[1] = c.v[1];
        out[2] = c.v[2];
      }
    });
    valid_ = true;
    return true;
  }

  /// \brief True when the last `update()` succeeded (see the class invariants).
  [[nodiscard]] bool valid() const noexcept { return valid_; }

  /// \brief The chain (mount and tool) this state uses.
  [[nodiscard]] const ChainT& chain() const noexcept { return chain_; }

  /// \brief Replaces the tool transform; the tool pose is recomputed at once when valid.
  /// \param[in] T_flange_tool pose of the tool frame in the flange frame (rigid)
  /// \note Real-time: noexcept, no allocation.
  void set_tool(const Isometry3& T_flange_tool) noexcept {
    chain_.T_flange_tool = T_flange_tool;
    tool_is_identity_ = chain_.T_flange_tool.matrix() == Eigen::Matrix4d::Identity();
    if (valid_) {
      constexpr auto n = static_cast<std::size_t>(dof);
      detail::compose_rigid(T_base_body_[n + 1], chain_.T_flange_tool, T_base_body_[n + 2]);
    }
  }

  /// \brief Replaces the mount transform (used by `T_world_body` and world-frame outputs).
  /// \param[in] T_world_base pose of base frame 0 in the world frame (rigid)
  /// \note Real-time: noexcept, no allocation.
  void set_mount(const Isometry3& T_world_base) noexcept { chain_.T_world_base = T_world_base; }

  /// \brief The joint vector of the last successful update (NaN when invalid) [rad or m].
  [[nodiscard]] const JointVector& q() const noexcept { return q_; }

  /// \brief Pose of body `body` in base frame 0 (body indices: see chain.hpp).
  /// \param[in] body 0 .. dof + 2; out of range is a programming error and aborts
  /// \return T_base_body; rotation and translation NaN when the state is invalid
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] const Isometry3& T_base_body(int body) const noexcept {
    FORCESENSE_ASSERT(body >= 0 && body < body_count, "ChainState: body index out of range");
    return T_base_body_[static_cast<std::size_t>(body)];
  }

  /// \brief Pose of body `body` in the world frame: `chain().T_world_base * T_base_body(body)`.
  /// \param[in] body 0 .. dof + 2
  /// \return T_world_body; rotation and translation NaN when the state is invalid
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Isometry3 T_world_body(int body) const noexcept {
    Isometry3 T;
    detail::compose_rigid(chain_.T_world_base, T_base_body(body), T);
    T.makeAffine();
    return T;
  }

  /// \brief Unit axis of joint `joint` in base frame 0: z_i for D-H rows, the row's `axis`
  /// turned into base frame 0 for axis rows.
  /// \param[in] joint 1 .. dof
  /// \return the axis [unitless]; NaN when the state is invalid
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector3 axis_base(int joint) const noexcept {
    FORCESENSE_ASSERT(joint >= 1 && joint <= dof, "ChainState: joint index out of range");
    const auto& R = T_base_body_[static_cast<std::size_t>(joint)].linear();
    if constexpr (detail::AxisRows<RobotType>) {
      const auto& a = RobotType::links[static_cast<std::size_t>(joint - 1)].axis;
      return R * Vector3(a[0], a[1], a[2]);
    } else {
      return R.col(2);
    }
  }

  /// \brief Origin of frame `joint` (a point on the joint's axis) in base frame 0 [m]; NaN when
  /// the state is invalid.
  /// \param[in] joint 1 .. dof
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector3 origin_base(int joint) const noexcept {
    FORCESENSE_ASSERT(joint >= 1 && joint <= dof, "ChainState: joint index out of range");
    return T_base_body_[static_cast<std::size_t>(joint)].translation();
  }

  /// \brief CoG of link `link` in base frame 0 [m] (Robot::masses[link-1].cog moved by the link);
  /// NaN when the state is invalid.
  /// \param[in] link 1 .. dof
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] const Vector3& cog_base(int link) const noexcept {
    FORCESENSE_ASSERT(link >= 1 && link <= dof, "ChainState: link index out of range");
    return cog_base_[static_cast<std::size_t>(link)];
  }

  /// \brief All body poses, indexed by body (0 .. dof + 2); for unrolled algorithms.
  [[nodiscard]] const std::array<Isometry3, static_cast<std::size_t>(body_count)>& poses()
      const noexcept {
    return T_base_body_;
  }

  /// \brief cos(theta_i) of every revolute joint i (index i - 1) for the last successful update,
  /// theta_i = q_i + theta_offset_i (axis rows: theta_i = q_i); entries of prismatic joints and
  /// past dof are unspecified. For unrolled algorithms that work in link frames.
  [[nodiscard]] const auto& joint_cos() const noexcept { return cos_; }

  /// \brief sin(theta_i) of every revolute joint i (index i - 1); see `joint_cos()`.
  [[nodiscard]] const auto& joint_sin() const noexcept { return sin_; }

  /// \brief All link CoGs in base frame 0, indexed by link (entry 0 is zero; the others NaN when
  /// the state is invalid) [m].
  [[nodiscard]] const std::array<Vector3, static_cast<std::size_t>(dof + 1)>& cogs()
      const noexcept {
    return cog_base_;
  }

 private:
  FORCESENSE_DETAIL_INLINE static void copy_pose(const Isometry3& from, Isometry3& to) noexcept {
    const double* f = from.data();
    double* t = to.data();
    for (int i = 0; i < 16; ++i) {
      t[i] = f[i];
    }
  }

  void compose_links(const Isometry3& T_base_pre) noexcept {
    constexpr auto n = static_cast<std::size_t>(dof);
    // Every joint's sine and cosine at once (prismatic slots unused), then one folded step each.
    constexpr std::size_t m = detail::padded_size<n>;
    std::array<double, m> theta{};
    detail::static_for<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t k = decltype(i)::value;
      using Row = detail::LinkRow<RobotType, k>;
      if constexpr (Row::revolute) {
        if constexpr (detail::classify_angle(Row::theta_offset) == detail::AngleKind::zero) {
          theta[k] = q_.data()[k];
        } else {
          theta[k] = q_.data()[k] + Row::theta_offset;
        }
      } else {
        theta[k] = 0.0;
      }
    });
    std::array<double, m>& s = sin_;
    std::array<double, m>& c = cos_;
    detail::sincos_array(theta, s, c);
    detail::static_for<n>([&](auto i) FORCESENSE_DETAIL_INLINE {
      constexpr std::size_t k = decltype(i)::value;
      const Isometry3& prev = k == 0 ? T_base_pre : T_base_body_[k];
      detail::compose_row<detail::LinkRow<RobotType, k>>(prev, q_.data()[k], c[k], s[k],
                                                         T_base_body_[k + 1]);
    });
  }

  void invalidate() noexcept {
    valid_ = false;
    detail::fill_nan(q_.data(), static_cast<std::size_t>(dof));
    for (auto& T : T_base_body_) {
      double* M = T.data();
      for (int j = 0; j < 4; ++j) {
        detail::fill_nan(M + 4 * j, 3);
        M[4 * j + 3] = j == 3 ? 1.0 : 0.0;
      }
    }
    cog_base_[0].setZero();
    for (std::size_t i = 1; i < cog_base_.size(); ++i) {
      detail::fill_nan(cog_base_[i].data(), 3);
    }
  }

  ChainT chain_;
  JointVector q_;
  std::array<Isometry3, static_cast<std::size_t>(body_count)> T_base_body_;
  std::array<Vector3, static_cast<std::size_t>(dof + 1)> cog_base_;
  std::array<double, detail::padded_size<static_cast<std::size_t>(dof)>> cos_{};
  std::array<double, detail::padded_size<static_cast<std::size_t>(dof)>> sin_{};
  bool tool_is_identity_ = true;
  bool valid_ = false;
};

}  // namespace forcesense
