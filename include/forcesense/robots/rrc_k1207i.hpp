/// \file
/// \brief Robotics Research K1207i, the 7-DOF arm of the thesis' collision-detection
/// demonstration (joint torque sensor in every joint).
#pragma once

#include <array>
#include <string_view>

#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense::robots {

/// \brief Robotics Research K1207i description (Craig modified D-H, SI units).
///
/// Sources (shared/data):
/// - kinematics: robots/rrc_k1207i_dh.csv (derived from the rpiRobotics/ik-geo product-of-
///   exponentials model, wrist offset 2.325 in, the value that reproduces the thesis' gravity
///   model). Frame 0 sits on joint 1's axis at the shoulder; frame 7 is at the tool plate, so the
///   flange is frame 7 (identity `flange`). At q = 0 the roll axes 1, 3, 5, 7 are collinear along
///   z0.
/// - masses and CoGs: thesis Table 6-2 (thesis/rrc_k1207i_link_mass.csv), CoGs in the link
///   frames. Link 1 is joined to the ground before any sensor: mass 0. No inertia data: every link
///   is a point mass (the thesis' model is quasi-static). The table's weight_lb column for link 7
///   (10.5732 lb) is twice its mass_kg (2.403 kg) times 2.2; the mass_kg column is used.
/// - mounting (robots/rrc_k1207i.md): base z0 horizontal, gravity along -x0:
///   g_base = (-9.80665, 0, 0) m/s^2.
/// - joint limits: NOT published. Simulation stand-ins from robots/rrc_k1207i.md: +-180 deg for
///   joints 1, 3, 5, 7 and +-120 deg for joints 2, 4, 6; velocity and effort 0 = not published.
struct RrcK1207i {
  static constexpr std::string_view name = "rrc_k1207i";  ///< identifier

  /// D-H rows, joint i in row i: a_{i-1} [mm], alpha_{i-1} [deg], d_i [mm], theta offset [deg]
  /// (robots/rrc_k1207i_dh.csv).
  static constexpr std::array<DhLink, 7> links{
      dh_row_mm_deg(0.0, 0.0, 0.0, 0.0),       dh_row_mm_deg(101.6, -90.0, 0.0, 0.0),
      dh_row_mm_deg(-101.6, 90.0, 546.1, 0.0), dh_row_mm_deg(-85.725, -90.0, 0.0, 0.0),
      dh_row_mm_deg(85.725, 90.0, 546.1, 0.0), dh_row_mm_deg(-59.055, -90.0, 0.0, 0.0),
      dh_row_mm_deg(59.055, 90.0, 177.8, 0.0),
  };

  /// Link masses [kg] and CoGs [mm in the link frame], thesis Table 6-2.
  static constexpr std::array<LinkMass, 7> masses{
      point_mass_mm(0.0, 0.0, 0.0, 0.0),       point_mass_mm(19.051, 0.0, 0.0, 0.0),
      point_mass_mm(9.299, 0.0, 0.0, -222.25), point_mass_mm(11.249, 0.0, 0.0, 0.0),
      point_mass_mm(5.897, 0.0, 0.0, -226.06), point_mass_mm(4.536, 0.0, 0.0, 0.0),
      point_mass_mm(2.403, 0.0, 0.0, -55.8),
  };

  /// Working limits for simulation (not published; see above). Velocity and effort unknown (0).
  static constexpr std::array<JointLimits, 7> limits{
      joint_limits_deg(-180.0, 180.0, 0.0, 0.0), joint_limits_deg(-120.0, 120.0, 0.0, 0.0),
      joint_limits_deg(-180.0, 180.0, 0.0, 0.0), joint_limits_deg(-120.0, 120.0, 0.0, 0.0),
      joint_limits_deg(-180.0, 180.0, 0.0, 0.0), joint_limits_deg(-120.0, 120.0, 0.0, 0.0),
      joint_limits_deg(-180.0, 180.0, 0.0, 0.0),
  };

  /// Frame 7 is the tool plate (flange): identity.
  static constexpr DhLink flange{};

  /// Thesis mounting: gravity along -x0 [m/s^2] (robots/rrc_k1207i.md).
  static constexpr std::array<double, 3> gravity{-units::standard_gravity, 0.0, 0.0};
};

/// \brief The thesis' published sensor and threshold tables for the K1207i, in the units they
/// were published in (inch-pounds); convert with core/units.hpp (`units::from_inlbf`).
struct RrcK1207iThesis {
  /// \brief One joint torque sensor's calibration: torque = gain * counts + offset.
  struct SensorCalibration {
    double gain_inlbf_per_count;  ///< [in lbf per count]
    double offset_inlbf;          ///< [in lbf]
  };

  /// \brief One joint's row of Table 6-4.
  struct Threshold {
    double max_error_inlbf;  ///< largest model error seen in free motion [in lbf]
    double threshold_inlbf;  ///< the threshold chosen from it [in lbf]
  };

  /// Table 6-1 (thesis/rrc_k1207i_torque_sensor_calibration.csv), joints 1..7. Joint 7 was not
  /// calibrated: its row is the table's placeholder (gain -1, offset 0).
  static constexpr std::array<SensorCalibration, 7> table_6_1{{{-1.3, -150.0},
                                                               {-1.23, 120.0},
                                                               {-1.376, -13.0},
                                                               {-1.337, 40.0},
                                                               {-1.55, -18.0},
                                                               {-1.55, 2.5},
                                                               {-1.0, 0.0}}};

  /// Table 6-4 (thesis/rrc_k1207i_thresholds.csv), joints 1..6; joint 7 was not monitored.
  static constexpr std::array<Threshold, 6> table_6_4{
      {{213.20, 200.0}, {119.58, 100.0}, {60.90, 60.0}, {94.66, 90.0}, {8.64, 10.0}, {9.40, 10.0}}};
};

}  // namespace forcesense::robots
