/// \file
/// \brief Franka Emika Panda, a well-known modern 7-DOF reference arm for tests and benchmarks.
#pragma once

#include <array>
#include <string_view>

#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense::robots {

/// \brief Franka Emika Panda description (Craig modified D-H, SI units).
///
/// Sources (shared/data):
/// - kinematics: robots/franka_panda_dh.csv (frankaemika docs, control parameters); row F is the
///   flange, 107 mm along z7.
/// - dynamics: robots/franka_panda_inertia.csv, identified by Gaz, Cognetti, Oliva, Robuffo
///   Giordano and De Luca, "Dynamic identification of the Franka Emika Panda robot with retrieval
///   of feasible parameters using penalty-based optimization", IEEE RA-L 4(4), 2019. CoGs in the
///   link's D-H frame [m]; inertia tensors about the CoG, link axes [kg m^2].
/// - limits: robots/franka_panda_limits.csv (franka_ros joint_limits.yaml), in SI already.
/// - mounting: upright on a horizontal floor, gravity (0, 0, -9.80665) m/s^2 in base frame 0.
struct FrankaPanda {
  static constexpr std::string_view name = "franka_panda";  ///< identifier

  /// D-H rows, joint i in row i: a_{i-1} [mm], alpha_{i-1} [deg], d_i [mm], theta offset [deg].
  static constexpr std::array<DhLink, 7> links{
      dh_row_mm_deg(0.0, 0.0, 333.0, 0.0),     dh_row_mm_deg(0.0, -90.0, 0.0, 0.0),
      dh_row_mm_deg(0.0, 90.0, 316.0, 0.0),    dh_row_mm_deg(82.5, 90.0, 0.0, 0.0),
      dh_row_mm_deg(-82.5, -90.0, 384.0, 0.0), dh_row_mm_deg(0.0, 90.0, 0.0, 0.0),
      dh_row_mm_deg(88.0, 90.0, 0.0, 0.0),
  };

  /// Mass [kg], CoG (cx, cy, cz) [m], inertia (xx, yy, zz, xy, xz, yz) [kg m^2], Gaz et al. 2019.
  static constexpr std::array<LinkMass, 7> masses{
      rigid_link(4.970684,
                 {3.875e-03, 2.081e-03, 0.0},
                 {7.0337e-01, 7.0661e-01, 9.1170e-03, -1.3900e-04, 6.7720e-03, 1.9169e-02}),
      rigid_link(0.646926,
                 {-3.141e-03, -2.872e-02, 3.495e-03},
                 {7.9620e-03, 2.8110e-02, 2.5995e-02, -3.9250e-03, 1.0254e-02, 7.0400e-04}),
      rigid_link(3.228604,
                 {2.7518e-02, 3.9252e-02, -6.6502e-02},
                 {3.7242e-02, 3.6155e-02, 1.0830e-02, -4.7610e-03, -1.1396e-02, -1.2805e-02}),
      rigid_link(3.587895,
                 {-5.317e-02, 1.04419e-01, 2.7454e-02},
                 {2.5853e-02, 1.9552e-02, 2.8323e-02, 7.7960e-03, -1.3320e-03, 8.6410e-03}),
      rigid_link(1.225946,
                 {-1.1953e-02, 4.1065e-02, -3.8437e-02},
                 {3.5549e-02, 2.9474e-02, 8.6270e-03, -2.1170e-03, -4.0370e-03, 2.2900e-04}),
      rigid_link(1.666555,
                 {6.0149e-02, -1.4117e-02, -1.0517e-02},
                 {1.9640e-03, 4.3540e-03, 5.4330e-03, 1.0900e-04, -1.1580e-03, 3.4100e-04}),
      rigid_link(0.735522,
                 {1.0517e-02, -4.252e-03, 6.1597e-02},
                 {1.2516e-02, 1.0027e-02, 4.8150e-03, -4.2800e-04, -1.1960e-03, -7.4100e-04}),
  };

  /// Lower, upper [rad], velocity [rad/s], effort [N m] (robots/franka_panda_limits.csv).
  static constexpr std::array<JointLimits, 7> limits{
      joint_limits(-2.8973, 2.8973, 2.1750, 87.0), joint_limits(-1.7628, 1.7628, 2.1750, 87.0),
      joint_limits(-2.8973, 2.8973, 2.1750, 87.0), joint_limits(-3.0718, -0.0698, 2.1750, 87.0),
      joint_limits(-2.8973, 2.8973, 2.6100, 12.0), joint_limits(-0.0175, 3.7525, 2.6100, 12.0),
      joint_limits(-2.8973, 2.8973, 2.6100, 12.0),
  };

  /// Row F of robots/franka_panda_dh.csv: 107 mm along z7.
  static constexpr DhLink flange = dh_row_mm_deg(0.0, 0.0, 107.0, 0.0);

  /// Upright mounting: gravity along -z0 [m/s^2].
  static constexpr std::array<double, 3> gravity{0.0, 0.0, -units::standard_gravity};
};

}  // namespace forcesense::robots
