/// \file
/// \brief Constexpr builders that convert robot data from its source units (mm, degrees) to SI
/// once, so that robot descriptions read row for row like their source tables.
#pragma once

#include <forcesense/chain/dh.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense::detail {

/// A revolute D-H row from a table in the source's column order: a_{i-1} [mm], alpha_{i-1} [deg],
/// d_i [mm], theta offset [deg].
constexpr DhLink dh_row_mm_deg(double a_prev_mm,
                               double alpha_prev_deg,
                               double d_mm,
                               double theta_offset_deg) {
  return DhLink{units::from_deg(alpha_prev_deg), units::from_mm(a_prev_mm), units::from_mm(d_mm),
                units::from_deg(theta_offset_deg), JointType::revolute};
}

/// Joint limits from degrees and degrees per second; effort [N m] unchanged.
constexpr JointLimits limits_deg(double lower_deg,
                                 double upper_deg,
                                 double velocity_deg_s,
                                 double effort) {
  return JointLimits{units::from_deg(lower_deg), units::from_deg(upper_deg),
                     units::from_deg(velocity_deg_s), effort};
}

/// A point mass [kg] with its CoG in millimetres in the link frame.
constexpr LinkMass point_mass_mm(double mass, double cx_mm, double cy_mm, double cz_mm) {
  return LinkMass{
      mass, {units::from_mm(cx_mm), units::from_mm(cy_mm), units::from_mm(cz_mm)}, {}, false};
}

}  // namespace forcesense::detail
