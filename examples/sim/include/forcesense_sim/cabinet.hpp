/// \file
/// \brief The simulated cabinet of the thesis' door demonstration (section 6.2): a door on a
/// vertical hinge with friction, a face of finite stiffness, a latch whose release must be lifted
/// with a force before the door moves, and spring contacts with Coulomb friction for the
/// fingertips.
///
/// Model (quasi-static, one update per control cycle):
///   - the door turns about a vertical hinge axis lying in the plane of its outer face; the
///     latch release is a tab protruding from the outer face at `radius` from the hinge;
///   - a fingertip is a sphere; against the outer face it gets a normal force
///     `face_stiffness * penetration` and a tangential stick spring of the same stiffness whose
///     force is capped at `tip_friction * normal` (the anchor slides when it is exceeded);
///   - the tab's underside pushes a fingertip below it down with a stiff spring; the tab rises
///     once that force passes `latch_force` (then against a soft spring), and the latch is
///     released while the tab is up by `latch_travel`;
///   - while the fixed finger's tip is under the tab it hooks the handle: a horizontal spring of
///     `grip_stiffness` ties it to the door (the handle's lip; the hand can pull the door). The
///     lip is the handle's outer edge: toward the face the finger moves freely (the anchor
///     follows it in), so the lip holds the finger back and never pushes it off the face;
///   - the door stays where it is put: it turns only when the torque the contacts put on it
///     passes `hinge_friction`, and only when the latch is released or it is already past the
///     catch; it cannot close past 0;
///   - it opens toward the robot (a pull door: the handle's hook opens it, a push on the face
///     closes it) or, with `opens_away`, away from it (a push door: the other way round).
/// Not modelled: the cabinet's carcass and contacts of the palm or links with the door.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/units.hpp>

#include "forcesense_sim/random.hpp"

namespace forcesense::sim {

/// \brief One cabinet's description (world = the thesis' Global frame, z up) [SI].
struct CabinetParams {
  double radius = 0.45;     ///< hinge axis to the grasp point at the latch [m]
  bool hinge_left = true;   ///< the hinge is left of the latch, seen from the robot (+y side)
  bool opens_away = false;  ///< the door swings away from the robot (a push door)
  Vector3 latch = Vector3(0.90, 0.0, 0.62);  ///< underside of the latch release at the face [m]
  double face_yaw = 0.0;  ///< the face's inward normal is (cos, sin, 0) of this angle [rad]
  double face_stiffness = 5000.0;             ///< fingertip-face contact stiffness [N/m]
  double hinge_friction = 0.4;                ///< hinge friction torque [N·m]
  double latch_force = units::from_lbf(2.0);  ///< lifting force that starts the release [N]
  double latch_travel = 0.003;                ///< release lift that frees the door [m]
  double latch_max_travel = 0.012;            ///< the release's end stop [m]
  double latch_spring = 200.0;                ///< release spring beyond breakaway [N/m]
  double tab_stiffness = 20000.0;             ///< release underside contact stiffness [N/m]
  double tab_half_width = 0.04;               ///< release width / 2, along the face [m]
  double tab_depth = 0.03;                    ///< how far the release protrudes from the face [m]
  double grip_stiffness = 3000.0;             ///< the handle's hook on the fixed finger [N/m]
  double tip_friction = 0.3;                  ///< fingertip-face Coulomb coefficient
  double edge_margin = 0.12;                  ///< door beyond the latch up to its free edge [m]
  double catch_angle = units::from_deg(1.0);  ///< opening past which the catch no longer holds
  double door_below = 0.45;                   ///< door face below the latch [m]
  double door_above = 0.25;                   ///< door face above the latch [m]
};

/// \brief +1 for a door that opens toward the robot (along the closed face's outward normal),
/// -1 for one that opens away from it (`CabinetParams::opens_away`).
[[nodiscard]] inline double swing_sign(const CabinetParams& p) noexcept {
  return p.opens_away ? -1.0 : 1.0;
}

/// \brief Unit direction from the hinge toward the latch of a door open by `angle` [rad], from
/// its closed direction `t0`, the closed face's outward normal `n0` and `swing_sign`.
[[nodiscard]] inline Vector3 door_along(const Vector3& t0,
                                        const Vector3& n0,
                                        double swing,
                                        double angle) noexcept {
  return std::cos(angle) * t0 + swing * std::sin(angle) * n0;
}

/// \brief Outward face normal of that door (see `door_along`).
[[nodiscard]] inline Vector3 door_normal(const Vector3& t0,
                                         const Vector3& n0,
                                         double swing,
                                         double angle) noexcept {
  return std::cos(angle) * n0 - swing * std::sin(angle) * t0;
}

/// \brief Draws a cabinet for the Monte Carlo: radius 0.3-0.6 m, either hinge side, latch
/// height 0.6-0.75 m, 0.95-1.05 m ahead and 0.38-0.48 m left of the base (a default; the demo
/// parks the base per door instead, `random_cabinet_in_reach` in door_rig.hpp), face yaw ±5°, latch
/// force 1-2.5 lbf, face stiffness 2-8 kN/m, hinge friction 0.2-0.8 N·m, fingertip friction
/// 0.2-0.5.
inline CabinetParams random_cabinet(Random& rng) {
  CabinetParams c;
  c.radius = rng.uniform(0.3, 0.6);
  c.hinge_left = rng.uniform() < 0.5;
  c.latch = Vector3(rng.uniform(0.95, 1.05), rng.uniform(0.38, 0.48), rng.uniform(0.6, 0.75));
  c.face_yaw = units::from_deg(rng.uniform(-5.0, 5.0));
  c.latch_force = units::from_lbf(rng.uniform(1.0, 2.5));
  c.face_stiffness = rng.uniform(2000.0, 8000.0);
  c.hinge_friction = rng.uniform(0.2, 0.8);
  c.tip_friction = rng.uniform(0.2, 0.5);
  return c;
}

/// \brief The cabinet's state and contact forces (see the file comment).
class Cabinet {
 public:
  /// \brief A closed, latched cabinet.
  explicit Cabinet(const CabinetParams& p) : p_(p) {
    into0_ = Vector3(std::cos(p.face_yaw), std::sin(p.face_yaw), 0.0);
    n0_ = -into0_;
    const Vector3 across = into0_.cross(Vector3::UnitZ());
    t0_ = p.hinge_left ? across : Vector3(-across);
    hinge_ = p.latch - p.radius * t0_;
    hinge_.z() = 0.0;
    swing_ = swing_sign(p);
  }

  /// \brief The description.
  [[nodiscard]] const CabinetParams& params() const noexcept { return p_; }

  /// \brief Hinge axis point at z = 0 [m].
  [[nodiscard]] const Vector3& hinge() const noexcept { return hinge_; }

  /// \brief Opening angle [rad] (0 closed).
  [[nodiscard]] double angle() const noexcept { return theta_; }

  /// \brief True while the release is lifted far enough to free the door.
  [[nodiscard]] bool released() const noexcept { return lift_ >= p_.latch_travel; }

  /// \brief The release's lift [m].
  [[nodiscard]] double lift() const noexcept { return lift_; }

  /// \brief True while the fixed finger hooks the handle.
  [[nodiscard]] bool hooked() const noexcept { return hooked_; }

  /// \brief Inward face normal of the closed door (horizontal unit).
  [[nodiscard]] const Vector3& into_face() const noexcept { return into0_; }

  /// \brief Unit direction from the hinge toward the latch, closed door.
  [[nodiscard]] const Vector3& hinge_to_latch() const noexcept { return t0_; }

  /// \brief Where the grasp point (the latch at the face) is at the current angle [m].
  [[nodiscard]] Vector3 latch_now() const noexcept {
    Vector3 p = hinge_ + p_.radius * t();
    p.z() = p_.latch.z();
    return p;
  }

  /// \brief One cycle: the forces on the three fingertips, then the door's and the release's
  /// response to them.
  /// \param[in]  tips   fingertip sphere centres, world [m] (index 2: the fixed finger)
  /// \param[in]  radius fingertip radius [m]
  /// \param[out] force  force the cabinet exerts on each fingertip, world [N]
  void step(const std::array<Vector3, 3>& tips, double radius, std::array<Vector3, 3>& force) {
    const Vector3 t_now = t();
    const Vector3 n_now = n();
    double torque = 0.0;     // opening torque the contacts put on the door [N·m]
    double stiffness = 0.0;  // of that torque against the angle [N·m/rad]
    for (std::size_t i = 0; i < 3; ++i) {
      force[i].setZero();
      const Vector3 d = tips[i] - hinge_;
      const double u = d.dot(t_now);
      const double w = d.dot(n_now);
      const double z = tips[i].z();
      const double pen = radius - w;
      const bool on_face = u >= 0.0 && u <= p_.radius + p_.edge_margin && pen > 0.0 && w > -0.02 &&
                           z > p_.latch.z() - p_.door_below && z < p_.latch.z() + p_.door_above;
      if (on_face) {
        const double normal = p_.face_stiffness * pen;
        if (!anchored_[i]) {
          anchor_[i] = Eigen::Vector2d(u, z);
          anchored_[i] = true;
        }
        Eigen::Vector2d slip = Eigen::Vector2d(u, z) - anchor_[i];
        Eigen::Vector2d ft = -p_.face_stiffness * slip;
        const double cap = p_.tip_friction * normal;
        if (ft.norm() > cap) {
          ft *= cap / ft.norm();
          anchor_[i] = Eigen::Vector2d(u, z) + ft / p_.face_stiffness;
        }
        force[i] += normal * n_now + ft.x() * t_now + ft.y() * Vector3::UnitZ();
        torque -= swing_ * u * normal;  // the tip pushes a pull door closed, a push door open
        stiffness += p_.face_stiffness * u * u;
      } else {
        anchored_[i] = false;
      }
    }
    // The release and the handle's hook act on the fixed finger only.
    {
      const Vector3 d = tips[2] - hinge_;
      const double u = d.dot(t_now);
      const double w = d.dot(n_now);
      const double top = tips[2].z() + radius;
      const bool under = std::abs(u - p_.radius) <= p_.tab_half_width && w < p_.tab_depth &&
                         w > -0.02 && tips[2].z() < p_.latch.z() + lift_;
      const double pen = top - p_.latch.z();  // against the release at rest
      double vertical = 0.0;
      if (under && pen - lift_ > 0.0) {
        const double push = p_.tab_stiffness * pen;  // at lift 0
        if (push <= p_.latch_force) {
          lift_ = 0.0;
          vertical = push;
        } else {
          lift_ = std::min((push - p_.latch_force) / (p_.tab_stiffness + p_.latch_spring),
                           p_.latch_max_travel);
          vertical = p_.tab_stiffness * (pen - lift_);
        }
      } else {
        lift_ = 0.0;
      }
      force[2].z() -= vertical;
      const bool engaged = under && pen - lift_ > -0.005;
      if (engaged) {
        if (!hooked_) {
          hook_ = Eigen::Vector2d(u, w);
          hooked_ = true;
        }
        hook_.y() = std::min(hook_.y(), w);
        const Eigen::Vector2d e = Eigen::Vector2d(u, w) - hook_;
        force[2] -= p_.grip_stiffness * (e.x() * t_now + e.y() * n_now);
        torque += swing_ * p_.grip_stiffness * e.y() * hook_.x();
        stiffness += p_.grip_stiffness * hook_.x() * hook_.x();
      } else {
        hooked_ = false;
      }
    }
    const bool free = released() || theta_ > p_.catch_angle;
    if (free && stiffness > 0.0) {
      double dtheta = 0.0;
      if (torque > p_.hinge_friction) {
        dtheta = (torque - p_.hinge_friction) / stiffness;
      } else if (torque < -p_.hinge_friction && theta_ > 0.0) {
        dtheta = (torque + p_.hinge_friction) / stiffness;
      }
      theta_ = std::max(0.0, theta_ + 0.5 * dtheta);
    }
  }

 private:
  [[nodiscard]] Vector3 t() const noexcept { return door_along(t0_, n0_, swing_, theta_); }

  [[nodiscard]] Vector3 n() const noexcept { return door_normal(t0_, n0_, swing_, theta_); }

  CabinetParams p_;
  Vector3 into0_;
  Vector3 n0_;
  Vector3 t0_;
  Vector3 hinge_;
  double swing_ = 1.0;  // +1: opens toward the robot (along n0), -1: away from it
  double theta_ = 0.0;
  double lift_ = 0.0;
  std::array<Eigen::Vector2d, 3> anchor_{};
  std::array<bool, 3> anchored_{};
  bool hooked_ = false;
  Eigen::Vector2d hook_ = Eigen::Vector2d::Zero();
};

}  // namespace forcesense::sim
