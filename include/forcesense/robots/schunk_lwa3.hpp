/// \file
/// \brief Schunk LWA3 7-DOF arm, the arm of the thesis' cabinet-door demonstration.
#pragma once

#include <array>
#include <numbers>
#include <string_view>

#include <Eigen/Geometry>

#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense::robots {

/// \brief Schunk LWA3 description (Craig modified D-H, SI units).
///
/// Sources (shared/data):
/// - kinematics and limits: robots/schunk_lwa3_dh.csv, equivalent to ipa320/schunk_modular_robotics
///   lwa.urdf.xacro. Shoulder, elbow and wrist axes intersect (all a = 0). Frame 7 is 192.7 mm
///   past the wrist centre and carries the F/T sensor: the flange is frame 7 (identity).
/// - masses: none published (the URDF has 0.01 kg placeholders). All link masses are 0 here, so
///   `gravity_torques` and `inverse_dynamics` give only payload terms. The cabinet demo needs no
///   arm masses: the wrist sensor sees only what is downstream of it (robots/schunk_lwa3.md).
///
/// Mounting and gravity (robots/schunk_lwa3.md, thesis/cabinet_demo.md). Derivation:
/// 1. The URDF's fixed transform from the arm's mounting flange M to frame 1 is
///    TransZ(-250 mm) RotZ(180 deg). Row 1 of the table is all zeros, so frame 1 at q1 = 0 is D-H
///    frame 0: `T_M_0 = TransZ(-0.25 m) RotZ(pi)`, hence `R_M_0 = diag(-1, -1, 1)` (x and y
///    flipped, z shared). At q = 0 the arm extends along -z0 = -z_M.
/// 2. The thesis' manipulator base frame is taken as the mounting flange M: its z axis is at
///    +45 deg to Global z, measured about Global y, so `R_G_M = RotY(+45 deg)` and
///    z_M = (sin 45, 0, cos 45) in Global (x forward, z up, gravity (0, 0, -g)).
/// 3. `g_M = R_G_M^T (0, 0, -g) = (g sin 45, 0, -g cos 45)`, and
///    `g_0 = R_M_0^T g_M = (-g sin 45, 0, -g cos 45) = (-g/sqrt2, 0, -g/sqrt2)` m/s^2.
/// `T_mount_base()` and `T_global_base_cabinet_demo()` give these transforms for a chain's
/// `T_world_base`. Caveat: with this reading the arm at q = 0 points down and backwards in
/// Global, (-1/sqrt2, 0, -1/sqrt2); if the thesis' "base z" meant the direction along the arm,
/// z_M would be reversed. The thesis gives no further detail.
struct SchunkLwa3 {
  static constexpr std::string_view name = "schunk_lwa3";  ///< identifier

  /// D-H rows, joint i in row i: a_{i-1} [mm], alpha_{i-1} [deg], d_i [mm], theta offset [deg]
  /// (robots/schunk_lwa3_dh.csv).
  static constexpr std::array<DhLink, 7> links{
      dh_row_mm_deg(0.0, 0.0, 0.0, 0.0),      dh_row_mm_deg(0.0, 90.0, 0.0, 0.0),
      dh_row_mm_deg(0.0, -90.0, -408.0, 0.0), dh_row_mm_deg(0.0, 90.0, 0.0, 0.0),
      dh_row_mm_deg(0.0, -90.0, -316.5, 0.0), dh_row_mm_deg(0.0, 90.0, 0.0, 0.0),
      dh_row_mm_deg(0.0, -90.0, -192.7, 0.0),
  };

  /// No published masses: zero (see above).
  static constexpr std::array<LinkMass, 7> masses{};

  /// Limits from robots/schunk_lwa3_dh.csv: lower, upper [deg], velocity [deg/s], effort [N m].
  static constexpr std::array<JointLimits, 7> limits{
      joint_limits_deg(-180.0, 180.0, 114.6, 370.0), joint_limits_deg(-112.9, 112.9, 114.6, 370.0),
      joint_limits_deg(-180.0, 180.0, 114.6, 176.0), joint_limits_deg(-112.9, 112.9, 114.6, 176.0),
      joint_limits_deg(-180.0, 180.0, 114.6, 41.6),  joint_limits_deg(-112.9, 112.9, 114.6, 20.1),
      joint_limits_deg(-180.0, 180.0, 114.6, 9.6),
  };

  /// Frame 7 carries the F/T sensor (flange): identity.
  static constexpr DhLink flange{};

  /// Cabinet-demo mounting: gravity in D-H frame 0, (-g/sqrt2, 0, -g/sqrt2) [m/s^2] (derivation
  /// above; 1/sqrt2 = cos 45 deg = sin 45 deg).
  static constexpr std::array<double, 3> gravity{
      -units::standard_gravity * 0.5 * std::numbers::sqrt2, 0.0,
      -units::standard_gravity * 0.5 * std::numbers::sqrt2};

  /// \brief Pose of D-H frame 0 in the arm's mounting flange: TransZ(-250 mm) RotZ(180 deg) (URDF).
  [[nodiscard]] static Isometry3 T_mount_base() noexcept {
    Isometry3 T = Isometry3::Identity();
    T.translate(Vector3(0.0, 0.0, units::from_mm(-250.0)));
    T.rotate(Eigen::AngleAxisd(units::from_deg(180.0), Vector3::UnitZ()));
    return T;
  }

  /// \brief Pose of D-H frame 0 in the cabinet demo's Global frame: mounting flange at
  /// (470, 0, 420) mm rotated RotY(+45 deg), then `T_mount_base()` (thesis/cabinet_demo.md; the
  /// origin is "about" that point in the thesis).
  [[nodiscard]] static Isometry3 T_global_base_cabinet_demo() noexcept {
    Isometry3 T = Isometry3::Identity();
    T.translate(Vector3(units::from_mm(470.0), 0.0, units::from_mm(420.0)));
    T.rotate(Eigen::AngleAxisd(units::from_deg(45.0), Vector3::UnitY()));
    return T * T_mount_base();
  }
};

}  // namespace forcesense::robots
