/// \file
/// \brief The simulated RRC K1207i's "truth": the library's kinematics and masses plus link
/// inertias, joint friction and the sensors' gains and offsets, everything the thesis' quasi-static
/// model leaves out.
///
/// ASSUMPTIONS (not published; plausible values, stated once here):
/// - Link inertias. Each link is a uniform solid of its published mass (thesis Table 6-2) about
///   its published CoG: links 3 and 5 (upper arm, forearm) are rods of 0.50 m along z of their
///   frame with radius 0.06 m and 0.05 m; links 2, 4 and 6 (shoulder, elbow, wrist housings)
///   are solid spheres of radius 0.10, 0.08 and 0.06 m; link 7 (tool plate) is a cylinder of
///   0.12 m along z, radius 0.05 m. Link 1 carries nothing (as in the published table: it is
///   joined to the ground before any sensor).
/// - Joint friction, on the output side of each torque sensor (so the sensor reads it):
///   viscous `fv * qd` plus smoothed Coulomb `fc * tanh(qd / v_s)`, v_s = 0.02 rad/s, with
///   fc = (6, 5, 2.5, 3, 0.3, 0.3, 0.2) N m and fv = (10, 8, 4, 4, 0.5, 0.5, 0.3) N m s/rad.
/// - The sensors' gains and offsets are thesis Table 6-1 (joint 7: its placeholder, never
///   calibrated or monitored); noise 0.7 counts (1 sigma, Gaussian), integer counts, a 16-bit
///   converter (saturating at +-32767 counts).
#pragma once

#include <array>
#include <cmath>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>

namespace forcesense::sim {

namespace detail {

/// Inertia about the CoG of a rod of length l and radius r along z: xx, yy, zz, xy, xz, yz.
constexpr std::array<double, 6> rod_z(double m, double l, double r) noexcept {
  const double t = m * (3.0 * r * r + l * l) / 12.0;
  return {t, t, 0.5 * m * r * r, 0.0, 0.0, 0.0};
}

/// Inertia of a solid sphere of radius r.
constexpr std::array<double, 6> sphere(double m, double r) noexcept {
  const double t = 0.4 * m * r * r;
  return {t, t, t, 0.0, 0.0, 0.0};
}

/// The library's link k (0-based) with an inertia tensor added.
constexpr LinkMass with_inertia(std::size_t k, const std::array<double, 6>& inertia) noexcept {
  const LinkMass m = robots::RrcK1207i::masses[k];
  return rigid_link(m.mass, m.cog, inertia);
}

constexpr double mass_of(std::size_t k) noexcept {
  return robots::RrcK1207i::masses[k].mass;
}

}  // namespace detail

/// \brief The simulated arm: `robots::RrcK1207i`'s D-H rows, limits, flange, gravity and masses,
/// plus the assumed link inertias of the file comment. Its inverse dynamics is the sim's truth.
struct RrcK1207iTruth {
  static constexpr std::string_view name = "rrc_k1207i_truth";  ///< identifier
  static constexpr auto links = robots::RrcK1207i::links;       ///< D-H rows (the library's)
  static constexpr auto limits = robots::RrcK1207i::limits;     ///< working limits (simulation)
  static constexpr DhLink flange = robots::RrcK1207i::flange;   ///< frame 7 is the tool plate
  static constexpr auto gravity = robots::RrcK1207i::gravity;   ///< base z0 horizontal
  /// Published masses and CoGs with the assumed inertias [kg, m, kg m^2].
  static constexpr std::array<LinkMass, 7> masses{
      robots::RrcK1207i::masses[0],
      detail::with_inertia(1, detail::sphere(detail::mass_of(1), 0.10)),
      detail::with_inertia(2, detail::rod_z(detail::mass_of(2), 0.50, 0.06)),
      detail::with_inertia(3, detail::sphere(detail::mass_of(3), 0.08)),
      detail::with_inertia(4, detail::rod_z(detail::mass_of(4), 0.50, 0.05)),
      detail::with_inertia(5, detail::sphere(detail::mass_of(5), 0.06)),
      detail::with_inertia(6, detail::rod_z(detail::mass_of(6), 0.12, 0.05)),
  };
};

using TruthArm = Chain<RrcK1207iTruth>;           ///< the simulated chain
using ModelArm = Chain<robots::RrcK1207i>;        ///< the library's (point-mass) chain
using JointVector = Eigen::Matrix<double, 7, 1>;  ///< one value per joint

/// \brief Joint friction on the output side of the sensors (file comment) [N m].
struct Friction {
  JointVector coulomb = (JointVector() << 6.0, 5.0, 2.5, 3.0, 0.3, 0.3, 0.2).finished();   ///< fc
  JointVector viscous = (JointVector() << 10.0, 8.0, 4.0, 4.0, 0.5, 0.5, 0.3).finished();  ///< fv
  double smoothing = 0.02;  ///< v_s of tanh(qd / v_s) [rad/s]

  /// \brief Friction torque opposing the motion (added to what the actuator must deliver).
  /// \param[in] qd joint velocities [rad/s]
  /// \return fv qd + fc tanh(qd / v_s) [N m]
  [[nodiscard]] JointVector torque(const JointVector& qd) const noexcept {
    JointVector t;
    for (Eigen::Index i = 0; i < 7; ++i) {
      t(i) = viscous(i) * qd(i) + coulomb(i) * std::tanh(qd(i) / smoothing);
    }
    return t;
  }
};

/// The thesis' tables, as published (robots/rrc_k1207i.hpp).
using Thesis = robots::RrcK1207iThesis;

/// \brief Table 6-1 in SI: gains [N m per count].
inline JointVector true_gains() {
  JointVector g;
  for (std::size_t i = 0; i < 7; ++i) {
    g(static_cast<Eigen::Index>(i)) = units::from_inlbf(Thesis::table_6_1[i].gain_inlbf_per_count);
  }
  return g;
}

/// \brief Table 6-1 in SI: offsets [N m].
inline JointVector true_offsets() {
  JointVector o;
  for (std::size_t i = 0; i < 7; ++i) {
    o(static_cast<Eigen::Index>(i)) = units::from_inlbf(Thesis::table_6_1[i].offset_inlbf);
  }
  return o;
}

}  // namespace forcesense::sim
