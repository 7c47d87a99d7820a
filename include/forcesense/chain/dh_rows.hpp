/// \file
/// \brief Constexpr builders for robot descriptions: D-H rows, link mass properties and joint
/// limits, in SI or in the millimetres and degrees of most data sheets (converted once, at
/// compile time). The robots in forcesense/robots/ are written with these; so are users' robots.
///
/// \code
/// struct MyArm {
///   static constexpr std::string_view name = "my_arm";
///   static constexpr std::array<forcesense::DhLink, 2> links{
///       forcesense::dh_row_mm_deg(0.0, 0.0, 300.0, 0.0),     // a, alpha, d, theta offset
///       forcesense::dh_row_mm_deg(250.0, 90.0, 0.0, 0.0)};
///   static constexpr std::array<forcesense::LinkMass, 2> masses{
///       forcesense::point_mass_mm(3.0, 0.0, 0.0, 150.0),
///       forcesense::point_mass_mm(1.5, 125.0, 0.0, 0.0)};
///   static constexpr std::array<forcesense::JointLimits, 2> limits{
///       forcesense::joint_limits_deg(-170.0, 170.0, 180.0, 40.0),
///       forcesense::joint_limits_deg(-120.0, 120.0, 180.0, 20.0)};
///   static constexpr forcesense::DhLink flange = forcesense::dh_row_mm_deg(0.0, 0.0, 80.0, 0.0);
///   static constexpr std::array<double, 3> gravity{0.0, 0.0, -9.80665};
/// };
/// using Arm = forcesense::Chain<MyArm>;
/// \endcode
///
/// Every row here is a modified D-H row (Craig eq. 3.6). The chain folds each row at compile
/// time through an adapter chosen per row type (chain.hpp, `detail::DhRow`); the other row kind,
/// a URDF joint's fixed transform followed by motion about an arbitrary axis, has its own type,
/// builders and adapter (chain/axis_link.hpp, `detail::AxisRow`), so the D-H rows keep their
/// folded fast path.
#pragma once

#include <array>

#include <forcesense/chain/dh.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense {

/// \brief A D-H row in SI, in the column order of most D-H tables.
/// \param[in] a_prev       a_{i-1}: length along x_{i-1} [m]
/// \param[in] alpha_prev   alpha_{i-1}: twist about x_{i-1} [rad]
/// \param[in] d            d_i: offset along z_i [m] (prismatic: at q = 0)
/// \param[in] theta_offset theta_i at q = 0 [rad]
/// \param[in] type         what the joint variable moves
/// \return the row
constexpr DhLink dh_row(double a_prev,
                        double alpha_prev,
                        double d,
                        double theta_offset,
                        JointType type = JointType::revolute) noexcept {
  return DhLink{alpha_prev, a_prev, d, theta_offset, type};
}

/// \brief A D-H row from a table in millimetres and degrees (same column order as `dh_row`).
/// \param[in] a_prev_mm        a_{i-1} [mm]
/// \param[in] alpha_prev_deg   alpha_{i-1} [deg]
/// \param[in] d_mm             d_i [mm]
/// \param[in] theta_offset_deg theta_i at q = 0 [deg]
/// \param[in] type             what the joint variable moves
/// \return the row, in SI
constexpr DhLink dh_row_mm_deg(double a_prev_mm,
                               double alpha_prev_deg,
                               double d_mm,
                               double theta_offset_deg,
                               JointType type = JointType::revolute) noexcept {
  return dh_row(units::from_mm(a_prev_mm), units::from_deg(alpha_prev_deg), units::from_mm(d_mm),
                units::from_deg(theta_offset_deg), type);
}

/// \brief A point mass: no inertia tensor (the dynamics treat it as zero).
/// \param[in] mass [kg]
/// \param[in] cog  centre of gravity in the link's D-H frame [m]
/// \return the link's mass properties
constexpr LinkMass point_mass(double mass, const std::array<double, 3>& cog) noexcept {
  return LinkMass{mass, cog, {}, false};
}

/// \brief A point mass with its CoG in millimetres in the link's D-H frame.
/// \param[in] mass  [kg]
/// \param[in] cx_mm CoG x [mm]
/// \param[in] cy_mm CoG y [mm]
/// \param[in] cz_mm CoG z [mm]
/// \return the link's mass properties, in SI
constexpr LinkMass point_mass_mm(double mass, double cx_mm, double cy_mm, double cz_mm) noexcept {
  return point_mass(mass, {units::from_mm(cx_mm), units::from_mm(cy_mm), units::from_mm(cz_mm)});
}

/// \brief A rigid link: mass, CoG and inertia tensor about the CoG.
/// \param[in] mass    [kg]
/// \param[in] cog     centre of gravity in the link's D-H frame [m]
/// \param[in] inertia tensor entries about the CoG, link axes: xx, yy, zz, xy, xz, yz [kg m^2]
///                    (`xy` is the tensor entry, not the negated product of inertia)
/// \return the link's mass properties
constexpr LinkMass rigid_link(double mass,
                              const std::array<double, 3>& cog,
                              const std::array<double, 6>& inertia) noexcept {
  return LinkMass{mass, cog, inertia, true};
}

/// \brief Joint limits in SI; 0 for `velocity` or `effort` means "not published".
/// \param[in] lower    lowest position [rad] (prismatic: [m])
/// \param[in] upper    highest position [rad] (prismatic: [m])
/// \param[in] velocity largest speed [rad/s] (prismatic: [m/s])
/// \param[in] effort   largest torque [N m] (prismatic: force [N])
/// \return the limits
constexpr JointLimits joint_limits(double lower,
                                   double upper,
                                   double velocity,
                                   double effort) noexcept {
  return JointLimits{lower, upper, velocity, effort};
}

/// \brief Limits of a revolute joint from degrees and degrees per second; effort unchanged.
/// \param[in] lower_deg      lowest angle [deg]
/// \param[in] upper_deg      highest angle [deg]
/// \param[in] velocity_deg_s largest speed [deg/s]; 0 = not published
/// \param[in] effort         largest torque [N m]; 0 = not published
/// \return the limits, in SI
constexpr JointLimits joint_limits_deg(double lower_deg,
                                       double upper_deg,
                                       double velocity_deg_s,
                                       double effort) noexcept {
  return joint_limits(units::from_deg(lower_deg), units::from_deg(upper_deg),
                      units::from_deg(velocity_deg_s), effort);
}

}  // namespace forcesense
