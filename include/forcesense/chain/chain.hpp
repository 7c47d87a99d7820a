/// \file
/// \brief `Chain<Robot>`: a serial chain as a type, built from a constexpr robot description.
///
/// A robot description is a struct of `static constexpr` data (see `RobotDescription`); the
/// chain adds the two run-time transforms a user sets once at setup, the mount (world -> base)
/// and the tool (flange -> tool). Sizes are compile-time, so every vector and matrix derived
/// from a chain is fixed-size; constant D-H values (alpha of 0, +-90 or 180 degrees, zero a or d,
/// zero masses) are folded away at compile time by `ChainState::update` and the dynamics.
///
/// Rows come in two kinds, stated once by the element type of `Robot::links`: D-H rows
/// (`DhLink`, chain/dh_rows.hpp) or axis rows (`AxisLink`, chain/axis_link.hpp: a URDF joint's
/// fixed transform, then motion about an arbitrary unit axis; tools/urdf_to_header writes them
/// from a URDF). Every kernel dispatches on the kind at compile time.
///
/// Body indices, used by every kinematics and dynamics function:
/// - 0: the base (D-H frame 0; for axis rows, the frame the first row's origin is given in);
/// - 1 .. dof: link i, whose frame is D-H frame i (axis rows: joint i's child frame), moved by
///   joint i;
/// - dof + 1: the flange (fixed to link dof through `Robot::flange`);
/// - dof + 2: the tool (fixed to the flange through `Chain::T_flange_tool`).
///
/// Also part of the chain's interface:
/// - `Chain::body_count`, `Chain::joint_type()`, `Chain::gravity_world()`;
/// - `ChainState::set_tool()` and `ChainState::set_mount()` (change the chain held by a state),
///   `ChainState::poses()` and `cogs()` (all poses and CoGs as arrays), `ChainState::ChainType`,
///   `RobotType` and `body_count`;
/// - `ChainState::update`, the dynamics functions and `jacobian` return a `[[nodiscard]] bool`,
///   true when the state and inputs were valid; see the fail-safe rule below;
/// - a `gravity_torques(state, tau)` overload (the robot's documented gravity, no payload) and a
///   `point_position(state, body, p, Frame)` overload for world coordinates;
/// - `Robot::base` (optional, fixed base -> predecessor of joint 1);
/// - the `ChainState` copies the chain (mount and tool) at construction instead of referring to
///   it, so a state never dangles; change them through `set_tool()` / `set_mount()`.
///
/// Fail-safe rule, for every per-cycle call of the chain layer (`ChainState::update` and every
/// kinematics and dynamics function): a call that cannot give a trustworthy answer (a non-finite
/// joint vector, an invalid state, a non-finite velocity, acceleration, gravity, payload, point,
/// force or moment) fills its outputs with quiet NaN and returns false, a `[[nodiscard]]` failure
/// (functions that return their result by value return it all NaN). An ignored failure thus
/// poisons downstream data instead of reading as "no load"; an invalid `ChainState` reads as NaN
/// poses, axes, origins and CoGs, never as the identity.
///
/// Robot descriptions are written with the public builders of chain/dh_rows.hpp.
///
/// \code
/// using Arm = forcesense::Chain<forcesense::robots::RrcK1207i>;
/// forcesense::ChainState<Arm> state;            // preallocated, invalid until updated
/// Arm::JointVector q = Arm::JointVector::Zero();
/// if (state.update(q)) {
///   Arm::JointVector tau;
///   if (forcesense::gravity_torques(state, tau)) {  // holding torques [N m]
///     // use tau
///   }
/// }
/// \endcode
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/axis_link.hpp>
#include <forcesense/chain/dh.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense {

namespace detail {

template <class T>
struct is_std_array : std::false_type {};

template <class T, std::size_t N>
struct is_std_array<std::array<T, N>> : std::true_type {};

template <class A, class T>
concept ArrayOf = is_std_array<std::remove_cvref_t<A>>::value &&
    std::is_same_v<typename std::remove_cvref_t<A>::value_type, T>;

template <class Robot>
concept HasBaseRow = requires {
  { Robot::base } -> std::convertible_to<DhLink>;
};

/// The fixed D-H row from the base to the predecessor of joint 1 (identity when absent).
template <class Robot>
consteval DhLink base_row() {
  if constexpr (HasBaseRow<Robot>) {
    return Robot::base;
  } else {
    return DhLink{};
  }
}

template <class Robot>
inline constexpr bool has_base_row = HasBaseRow<Robot>;

/// True when the row is the identity transform at q = 0 (used to skip a fixed row).
constexpr bool is_identity_row(const DhLink& l) {
  return l.type == JointType::revolute && classify_angle(l.alpha_prev) == AngleKind::zero &&
         classify_angle(l.theta_offset) == AngleKind::zero && l.a_prev == 0.0 && l.d == 0.0;
}

/// True when the fixed transform is exactly the identity.
constexpr bool is_identity_row(const FixedTransform& t) {
  return t.xyz == std::array<double, 3>{} && t.rotation == FixedTransform{}.rotation;
}

/// A constexpr D-H row `Source::value` in the row form of `detail::compose_dh` (its fields as
/// static constants). The kernels dispatch on the adapter (`is_axis`, detail/chain/rows.hpp):
/// D-H rows take the D-H steps, axis rows (`AxisRow`) their own, both folded at compile time.
template <class Source>
struct DhRow {
  static constexpr bool is_axis = false;
  static constexpr double alpha_prev = Source::value.alpha_prev;
  static constexpr double a_prev = Source::value.a_prev;
  static constexpr double d = Source::value.d;
  static constexpr double theta_offset = Source::value.theta_offset;
  static constexpr bool revolute = Source::value.type == JointType::revolute;
};

/// Index (0, 1, 2) of the coordinate axis that the unit vector `a` lies along, or 3.
constexpr int axis_index_of(const std::array<double, 3>& a) {
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>((k + 1) % 3);
    const auto j = static_cast<std::size_t>((k + 2) % 3);
    const double ak = a[static_cast<std::size_t>(k)];
    if (a[i] == 0.0 && a[j] == 0.0 && (ak == 1.0 || ak == -1.0)) {
      return k;
    }
  }
  return 3;
}

/// The rotation and translation of a fixed transform as one array (R row-major, then p).
constexpr std::array<double, 12> transform_values(const FixedTransform& t) {
  std::array<double, 12> v{};
  for (std::size_t i = 0; i < 9; ++i) {
    v[i] = t.rotation[i];
  }
  for (std::size_t i = 0; i < 3; ++i) {
    v[9 + i] = t.xyz[i];
  }
  return v;
}

/// A constexpr axis row `Source::value` (an `AxisLink`) in the row form of
/// `detail::compose_axis`.
template <class Source>
struct AxisRow {
  static constexpr bool is_axis = true;
  static constexpr std::array<double, 12> values = transform_values(Source::value.origin);
  static constexpr std::array<double, 3> axis = Source::value.axis;
  static constexpr int axis_index = axis_index_of(axis);
  static constexpr double axis_sign =
      axis_index < 3 && axis[static_cast<std::size_t>(axis_index % 3)] < 0.0 ? -1.0 : 1.0;
  static constexpr double theta_offset = 0.0;
  static constexpr bool revolute = Source::value.type == JointType::revolute;
};

/// A constexpr fixed transform `Source::value` (a `FixedTransform`) in the form of
/// `detail::compose_fixed`.
template <class Source>
struct FixedRow {
  static constexpr std::array<double, 12> values = transform_values(Source::value);
};

/// The adapter of a row of type `T`.
template <class Source, class T = std::remove_cvref_t<decltype(Source::value)>>
struct RowAdapter;

template <class Source>
struct RowAdapter<Source, DhLink> {
  using type = DhRow<Source>;
};

template <class Source>
struct RowAdapter<Source, AxisLink> {
  using type = AxisRow<Source>;
};

template <class Source>
struct RowAdapter<Source, FixedTransform> {
  using type = FixedRow<Source>;
};

// Holders of one constexpr row as a type (Clang 14 rejects class NTTPs holding doubles).
template <class Robot, std::size_t I>
struct LinkRowSource {
  static constexpr auto value = Robot::links[I];
};

template <class Robot>
struct FlangeRowSource {
  static constexpr auto value = Robot::flange;
};

template <class Robot>
struct BaseRowSource {
  static constexpr DhLink value = base_row<Robot>();
};

template <class Robot, std::size_t I>
using LinkRow = typename RowAdapter<LinkRowSource<Robot, I>>::type;  ///< row I of `Robot::links`

template <class Robot>
using FlangeRow = typename RowAdapter<FlangeRowSource<Robot>>::type;  ///< `Robot::flange`

template <class Robot>
using BaseRow = DhRow<BaseRowSource<Robot>>;  ///< `Robot::base`, or the identity

/// The two row kinds of a description: D-H rows with a D-H flange (and optional D-H base), or
/// axis rows with a fixed-transform flange.
template <class Robot>
concept DhRows = ArrayOf<decltype(Robot::links), DhLink> && requires {
  { Robot::flange } -> std::convertible_to<DhLink>;
};

template <class Robot>
concept AxisRows = ArrayOf<decltype(Robot::links), AxisLink> && !HasBaseRow<Robot> && requires {
  { Robot::flange } -> std::convertible_to<FixedTransform>;
};

}  // namespace detail

/// \brief What a robot description provides: `name`, and same-length `links` (row i = joint i),
/// `masses` (link i), `limits` (joint i), a fixed `flange`, and `gravity` (the documented
/// mounting's gravity in base frame 0 [m/s^2]). The rows are either `DhLink` with a `DhLink`
/// flange and optionally a fixed D-H `base` row, or `AxisLink` with a `FixedTransform` flange
/// (no `base`: fold a fixed base transform into the first row's origin). All data is
/// `static constexpr`, in SI units.
template <class Robot>
concept RobotDescription = requires {
  { Robot::name } -> std::convertible_to<std::string_view>;
}

&&(detail::DhRows<Robot> ||
   detail::AxisRows<Robot>)&&detail::ArrayOf<decltype(Robot::masses), LinkMass>&& detail::
        ArrayOf<decltype(Robot::limits), JointLimits>&& detail::ArrayOf<decltype(Robot::gravity),
                                                                        double> &&
    (Robot::links.size() >= 1) && (Robot::links.size() == Robot::masses.size()) &&
    (Robot::links.size() == Robot::limits.size()) && (Robot::gravity.size() == 3);

/// \brief A serial chain of `Robot::links.size()` joints with a mount and a tool transform.
///
/// The description (D-H rows, masses, limits) is compile-time; the two transforms are set at setup
/// and copied into each `ChainState`. Invariant: both transforms are rigid (rotation orthonormal).
/// Source: Craig, *Introduction to Robotics*, ch. 3 (modified D-H).
template <RobotDescription Robot>
class Chain {
 public:
  using RobotType = Robot;  ///< the constexpr description

  static constexpr int dof = static_cast<int>(Robot::links.size());  ///< number of joints
  static constexpr int base = 0;                                     ///< body index of the base
  static constexpr int flange = dof + 1;      ///< body index of the flange frame
  static constexpr int tool = dof + 2;        ///< body index of the tool frame
  static constexpr int body_count = dof + 3;  ///< bodies: base, links 1..dof, flange, tool

  using JointVector = Eigen::Matrix<double, dof, 1>;  ///< one value per joint [rad or m]
  /// Geometric Jacobian: rows 0-2 linear velocity [m/s], rows 3-5 angular velocity [rad/s].
  using Jacobian = Eigen::Matrix<double, 6, dof>;

  Isometry3 T_world_base = Isometry3::Identity();   ///< mount: pose of base frame 0 in the world
  Isometry3 T_flange_tool = Isometry3::Identity();  ///< tool: pose of the tool frame in the flange

  /// \brief The documented mounting's gravity in base frame 0, `Robot::gravity` [m/s^2].
  [[nodiscard]] static Vector3 gravity_base() noexcept {
    return {Robot::gravity[0], Robot::gravity[1], Robot::gravity[2]};
  }

  /// \brief Gravity of the documented mounting expressed in the world frame through
  /// `T_world_base` [m/s^2].
  [[nodiscard]] Vector3 gravity_world() const noexcept {
    return T_world_base.linear() * gravity_base();
  }

  /// \brief Type of joint `joint` (1 .. dof).
  [[nodiscard]] static constexpr JointType joint_type(int joint) noexcept {
    return Robot::links[static_cast<std::size_t>(joint - 1)].type;
  }
};

}  // namespace forcesense
