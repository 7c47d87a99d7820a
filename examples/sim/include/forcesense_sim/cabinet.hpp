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
///   - or, with `knob`, the latch is a knob turned by a lever whose end is the tab: the lever
///     turns about an axis normal to the face at `knob_offset` from its end (its underside is a
///     line through the axis), once the torque of the fingertip's push about that axis passes
///     `latch_force * |knob_offset|` (then against `knob_spring`), up to `knob_max_turn`; the
///     latch is released while it is turned by `knob_release`. The contact is frictionless, so
///     the lever pushes the fingertip along its normal, which tilts with the turn;
///   - while the fixed finger's tip is under the tab it hooks the handle: a horizontal spring of
///     `grip_stiffness` ties it to the door (the handle's lip; the hand can pull the door). The
///     lip is the handle's outer edge: toward the face the finger moves freely (the anchor
///     follows it in), so the lip holds the finger back and never pushes it off the face;
///   - the door stays where it is put: it turns only when the torque the contacts put on it
///     passes `hinge_friction`, and only when the latch is released or it is already past the
///     catch; it cannot close past 0;
///   - it opens toward the robot (a pull door: the handle's hook opens it, a push on the face
///     closes it) or, with `opens_away`, away from it (a push door: the other way round).
///   - a fingertip beside the door's free edge, behind the face plane, meets the edge's corner
///     (the same stiffness, no friction), so that a tip moved back over the face from beside the
///     door feels the edge instead of the whole depth of the face at once;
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
  bool knob = false;  ///< the latch is a knob turned by the lever under the fixed finger
  /// The knob's axis from the lever's end (the latch point) along the face, > 0 away from the
  /// hinge [m]; the lever reaches `tab_half_width` beyond its end
  double knob_offset = 0.08;
  double knob_spring = 1.28;                   ///< knob torsion spring beyond breakaway [N·m/rad]
  double knob_release = units::from_deg(3.0);  ///< knob turn that frees the door [rad]
  double knob_max_turn = units::from_deg(10.0);  ///< the knob's end stop [rad]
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

/// \brief The knob's axis from the lever's end along the face, positive to the robot's right
/// (`TurnKnob::axis_offset`'s convention; `CabinetParams::knob_offset` is positive away from the
/// hinge) [m].
[[nodiscard]] inline double knob_axis_right(const CabinetParams& c) noexcept {
  return c.hinge_left ? c.knob_offset : -c.knob_offset;
}

/// \brief Turns a cabinet's latch into a knob (`CabinetParams::knob`): the knob's axis 8 cm from
/// the lever's end on either side of it, a breakaway force at the end of 1.2-1.8 lbf (the
/// lightest holds more than the task's 1 lbf contact force at the end, the heaviest still turns
/// past its release with a 3 lbf lift where the finger meets the lever 2 cm in from its end).
inline void make_knob(CabinetParams& c, Random& rng) {
  c.knob = true;
  c.knob_offset = rng.uniform() < 0.5 ? 0.08 : -0.08;
  c.latch_force = units::from_lbf(rng.uniform(1.2, 1.8));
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

  /// \brief True while the release is lifted (the knob turned) far enough to free the door.
  [[nodiscard]] bool released() const noexcept {
    return p_.knob ? turn_ >= p_.knob_release : lift_ >= p_.latch_travel;
  }

  /// \brief The knob's turn [rad] (0 without a knob).
  [[nodiscard]] double turn() const noexcept { return turn_; }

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
        // The door's free edge: a tip beside it, behind the face plane, meets its corner.
        const double edge = p_.radius + p_.edge_margin;
        const Eigen::Vector2d c(u - edge, w);  // from the corner to the tip centre (u, w)
        const double corner_pen = radius - c.norm();
        if (u > edge && corner_pen > 0.0 && z > p_.latch.z() - p_.door_below &&
            z < p_.latch.z() + p_.door_above) {
          const Eigen::Vector2d push = p_.face_stiffness * corner_pen * c.normalized();
          force[i] += push.x() * t_now + push.y() * n_now;
          torque -= swing_ * edge * push.y();
          stiffness += p_.face_stiffness * edge * edge;
        }
      }
    }
    // The release (or the knob's lever) and the handle's hook act on the fixed finger only.
    const Vector3 d = tips[2] - hinge_;
    const double u = d.dot(t_now);
    const double w = d.dot(n_now);
    const bool beside = w < p_.tab_depth && w > -0.02;  // within the tab's depth off the face
    Hook at;  // where the tip is on the latch, and the latch's push on it
    if (p_.knob) {
      at = knob(tips[2], radius, u, beside, t_now);
    } else {
      const double top = tips[2].z() + radius;
      at.under = std::abs(u - p_.radius) <= p_.tab_half_width && beside &&
                 tips[2].z() < p_.latch.z() + lift_;
      const double pen = top - p_.latch.z();  // against the release at rest
      double vertical = 0.0;
      if (at.under && pen - lift_ > 0.0) {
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
      at.push = -vertical * Vector3::UnitZ();
      at.gap = pen - lift_;
      at.along = u;
      at.along_dir = t_now;
    }
    force[2] += at.push;
    {
      const bool engaged = at.under && at.gap > -0.005;
      if (engaged) {
        if (!hooked_) {
          hook_ = Eigen::Vector2d(at.along, w);
          hook_u_ = u;
          hooked_ = true;
        }
        hook_.y() = std::min(hook_.y(), w);
        const Eigen::Vector2d e = Eigen::Vector2d(at.along, w) - hook_;
        force[2] -= p_.grip_stiffness * (e.x() * at.along_dir + e.y() * n_now);
        torque += swing_ * p_.grip_stiffness * e.y() * hook_u_;
        stiffness += p_.grip_stiffness * hook_u_ * hook_u_;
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
  /// The fixed finger at the latch: whether it is under it, its gap to it (> 0: pressing), its
  /// coordinate along the latch's hook and that direction, and the latch's push on it.
  struct Hook {
    bool under = false;
    double gap = -1.0;
    double along = 0.0;
    Vector3 along_dir = Vector3::Zero();
    Vector3 push = Vector3::Zero();
  };

  /// The knob's lever against the fixed finger at `tip` (u: along the door from the hinge): sets
  /// the knob's turn and returns the contact. The turn is where the push's torque about the
  /// axis meets the breakaway torque plus the spring; that torque falls as the lever turns away,
  /// so bisection finds it.
  Hook knob(const Vector3& tip, double radius, double u, bool beside, const Vector3& t_now) {
    const double s = p_.knob_offset >= 0.0 ? 1.0 : -1.0;
    const double arm = std::abs(p_.knob_offset);
    const Eigen::Vector2d q(u - (p_.radius + p_.knob_offset), tip.z() - p_.latch.z());
    // The lever toward its end, and its underside's upward normal, at turn phi (face plane).
    const auto lever = [s](double phi) {
      return Eigen::Vector2d(-s * std::cos(phi), std::sin(phi));
    };
    const auto normal = [s](double phi) {
      return Eigen::Vector2d(s * std::sin(phi), std::cos(phi));
    };
    const auto pen = [&](double phi) { return radius + q.dot(normal(phi)); };
    const auto excess = [&](double phi) {  // the push's torque beyond the knob's [N·m]
      return p_.tab_stiffness * std::max(pen(phi), 0.0) * q.dot(lever(phi)) - p_.latch_force * arm -
             p_.knob_spring * phi;
    };
    Hook h;
    const double reach = q.dot(lever(turn_));
    h.under =
        reach >= 0.0 && reach <= arm + p_.tab_half_width && beside && q.dot(normal(turn_)) < 0.0;
    if (!h.under || pen(0.0) <= 0.0 || excess(0.0) <= 0.0) {
      turn_ = 0.0;
    } else if (excess(p_.knob_max_turn) >= 0.0) {
      turn_ = p_.knob_max_turn;
    } else {
      double lo = 0.0;
      double hi = p_.knob_max_turn;
      for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        (excess(mid) > 0.0 ? lo : hi) = mid;
      }
      turn_ = lo;
    }
    const Eigen::Vector2d m = normal(turn_);
    const Eigen::Vector2d l = lever(turn_);
    h.gap = pen(turn_);
    if (h.under && h.gap > 0.0) {
      h.push = -p_.tab_stiffness * h.gap * (m.x() * t_now + m.y() * Vector3::UnitZ());
    }
    h.along = q.dot(l);
    h.along_dir = l.x() * t_now + l.y() * Vector3::UnitZ();
    return h;
  }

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
  double turn_ = 0.0;
  std::array<Eigen::Vector2d, 3> anchor_{};
  std::array<bool, 3> anchored_{};
  bool hooked_ = false;
  Eigen::Vector2d hook_ = Eigen::Vector2d::Zero();  // (along the hook, off the face) [m]
  double hook_u_ = 0.0;                             // the hook's distance from the hinge [m]
};

}  // namespace forcesense::sim
