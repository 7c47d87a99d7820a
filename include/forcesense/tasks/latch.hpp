/// \file
/// \brief Latch policies of the cabinet-door task (`DoorOpening<ChainT, Latch>`): how step 3
/// frees the door and what force steps 4 and 5 keep on the latch. `LiftRelease` lifts a release
/// straight up (the thesis' latch); `TurnKnob` turns a knob by the end of its lever: it turns the
/// hand about the knob's axis (normal to the face), so that the fixed finger stays where it met
/// the lever while the lever's end rises on its arc.
///
/// Both policies first find the latch the same way (the task does it): the fixed finger slides up
/// the face at `slide_speed` until the latch pushes it down with more than `contact_force`.
/// Then, once per cycle, `release()` moves the hand to keep `lift_force` on the latch and says
/// when it counts as released; in steps 4 and 5 `hold()` gives the force to keep on the latch
/// (`LiftRelease`: the lifting force until the door is past the catch, then its `ajar_force`;
/// `TurnKnob`: the lifting force to the end, the knob kept turned).
///
/// Frames and units: world, SI; z up. Forces are those the environment exerts on the hand.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense {

/// \brief What the task tells the latch policy in a cycle (world frame, SI).
struct LatchSense {
  Vector3 force = Vector3::Zero();  ///< force of the environment on the hand [N]
  /// Horizontal unit normal into the face: as step 2 found it, turned with the door in steps 4-5
  Vector3 into = Vector3::UnitX();
  Vector3 along = Vector3::UnitY();  ///< horizontal unit along the face, `into` x z
  double stamp = 0.0;                ///< the sample's time [s]
  double cycle_period = 0.002;       ///< control period [s]
  double force_gain = 1.5e-5;        ///< the task's force loop gain [m/N per cycle]
  double angle = 0.0;                ///< door opening angle about the hinge fit [rad]
  bool fit_trusted = false;          ///< a hinge fit is held whose centre sd is in the limit
};

/// \brief What a policy remembers between cycles; the task owns it and resets it when the
/// fixed finger meets the latch.
struct LatchTrack {
  Vector3 met = Vector3::Zero();  ///< where the fixed finger's tip met the latch (its top) [m]
  double held_since = 0.0;        ///< since when the force is held within the tolerance [s]
  double turn = 0.0;              ///< the latch's turn so far (`TurnKnob`) [rad]
};

/// \brief One cycle of step 3 after the latch is met.
struct LatchAction {
  Isometry3 move = Isometry3::Identity();  ///< world motion of the command: T_cmd <- move T_cmd
  bool released = false;                   ///< the latch counts as released: go on to step 4
  const char* failure = nullptr;           ///< why the latch cannot be released (static text)
};

/// \brief Settings every latch policy has: finding the latch, the lifting force and its hold.
///
/// Invariant (checked by `check()`): every value finite and > 0, `contact_force < lift_force`.
struct LatchSettings {
  double contact_force = units::from_lbf(1.0);  ///< force that means "on the latch" [N]
  double lift_force = units::from_lbf(3.0);     ///< lifting force kept on the latch [N]
  double hold_time = 0.5;  ///< time the lifting force is held before pulling [s]
  double hold_tolerance = units::from_lbf(0.4);  ///< |force - lift_force| counted as held [N]
  double max_travel = 0.09;   ///< slide travel after which the latch counts as not found [m]
  double slide_speed = 0.01;  ///< speed up the face [m/s]

  /// \brief Null when the settings keep the invariant, else what is wrong (static text).
  [[nodiscard]] const char* check() const noexcept {
    for (const double v :
         {contact_force, lift_force, hold_time, hold_tolerance, max_travel, slide_speed}) {
      if (!positive(v)) {
        return positive_message;
      }
    }
    if (!(contact_force < lift_force)) {
      return "the latch contact force must be below the lifting force";
    }
    return nullptr;
  }

 protected:
  static constexpr const char* positive_message =
      "every latch force, time, travel, speed and angle must be finite and > 0";

  [[nodiscard]] static bool positive(double v) noexcept { return std::isfinite(v) && v > 0.0; }

  /// \brief True when `pushed` has been within `hold_tolerance` of `lift_force` for
  /// `hold_time`; restarts the timer while it is outside.
  [[nodiscard]] bool held(double pushed, double stamp, LatchTrack& t) const noexcept {
    if (!(std::abs(pushed - lift_force) <= hold_tolerance)) {
      t.held_since = stamp;
      return false;
    }
    return stamp - t.held_since >= hold_time;
  }
};

/// \brief Latch policy "lift a release under the latch" (the thesis' latch): keep `lift_force`
/// straight up on the release for `hold_time`.
struct LiftRelease : LatchSettings {
  /// Lifting force kept once the door is ajar past `release_angle` (the catch is cleared), the
  /// angle measured about a hinge fit whose centre sd is within `DoorConfig::hinge_sd_limit`: an
  /// early fit on a short arc can read the door as open while the catch still holds it [N]
  double ajar_force = units::from_lbf(1.0);
  double release_angle = units::from_deg(3.0);  ///< see `ajar_force` [rad]

  /// \brief Null when the settings keep the invariant (those of `LatchSettings`, and
  /// `ajar_force`, `release_angle` finite and > 0), else what is wrong (static text).
  [[nodiscard]] const char* check() const noexcept {
    if (const char* why = LatchSettings::check()) {
      return why;
    }
    return positive(ajar_force) && positive(release_angle) ? nullptr : positive_message;
  }

  /// \brief Step 3 after the release is met: the force loop lifts straight up.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] LatchAction release(const LatchSense& s, LatchTrack& t) const noexcept {
    LatchAction a;
    a.move.translation() = s.force_gain * (s.force.z() + lift_force) * Vector3::UnitZ();
    a.released = held(-s.force.z(), s.stamp, t);  // the release pushes the hand down
    return a;
  }

  /// \brief Steps 4 and 5: the force on the hand to keep from the release, straight down; the
  /// task's force loops null the rest of the force across the pull [N].
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector3 hold(const LatchSense& s, const LatchTrack& /*t*/) const noexcept {
    const double f = s.fit_trusted && s.angle > release_angle ? ajar_force : lift_force;
    return -f * Vector3::UnitZ();
  }
};

/// \brief Latch policy "turn a knob": the knob turns about an axis normal to the face and is
/// turned by its lever, whose end the fixed finger lifts. The policy turns the hand about the
/// knob's axis, taken at `axis_offset` along the face from where the finger met the lever, at
/// the height where it met it (the lever's underside). The force loop runs along the finger's arc
/// about that axis: the turn grows while the lever pushes back with less than `lift_force`. The
/// knob stays turned through steps 4 and 5 (see `hold()`). An axis misplaced along
/// the lever (the finger met it off its end) still moves the finger across the lever, not along
/// it; the turn then reads about the knob's turn times (finger to true axis) / (finger to taken
/// axis).
///
/// Fails (the task stops) when the turn passes `max_turn`: the knob did not hold the lifting
/// force within its throw (the finger slid off, or there is no knob).
///
/// Invariant (checked by `check()`): those of `LatchSettings`; `|axis_offset| >= 0.01` m,
/// finite; `0 < max_turn < pi/2`; `turn_rate > 0`, finite.
struct TurnKnob : LatchSettings {
  /// From where the finger meets the lever to the knob's axis, along the face, positive to the
  /// robot's right (`LatchSense::along`) [m]
  double axis_offset = 0.08;
  double max_turn = units::from_deg(30.0);  ///< largest turn before a stop [rad]
  double turn_rate = 0.2;                   ///< fastest turn of the hand about the axis [rad/s]

  /// \brief Null when the settings keep the invariant, else what is wrong (static text).
  [[nodiscard]] const char* check() const noexcept {
    if (const char* why = LatchSettings::check()) {
      return why;
    }
    if (!(std::abs(axis_offset) >= 0.01) || !std::isfinite(axis_offset) ||
        !(max_turn > 0.0 && max_turn < 0.5 * std::numbers::pi) || !positive(turn_rate)) {
      return "the knob needs |axis_offset| >= 0.01 m, 0 < max_turn < pi/2 and turn_rate > 0";
    }
    return nullptr;
  }

  /// \brief Step 3 after the lever is met: turn the hand about the knob's axis by the force
  /// loop's step along the finger's arc, at most `turn_rate`.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] LatchAction release(const LatchSense& s, LatchTrack& t) const noexcept {
    LatchAction a;
    const Vector3 pivot = t.met + axis_offset * s.along;
    const Vector3 axis = turn_axis(s);
    const Vector3 travel = arc_travel(s, t);
    const double pushed = -s.force.dot(travel);  // the lever pushes the finger back
    const double limit = turn_rate * s.cycle_period;
    const double step =
        std::clamp(s.force_gain * (lift_force - pushed) / std::abs(axis_offset), -limit, limit);
    t.turn += step;
    if (!(t.turn <= max_turn)) {
      a.failure = "the knob turned past max_turn without holding the lifting force";
      return a;
    }
    a.move =
        Eigen::Translation3d(pivot) * Eigen::AngleAxisd(step, axis) * Eigen::Translation3d(-pivot);
    a.released = held(pushed, s.stamp, t);
    return a;
  }

  /// \brief Steps 4 and 5: the force on the hand to keep from the lever: `lift_force` against
  /// the finger's direction of travel at the turn reached, in the face as it has turned with the
  /// door. The knob stays turned to the end: let go, it would turn back and carry the finger on
  /// its arc, a step of reach x (1 - cos turn) across the hinge arc.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector3 hold(const LatchSense& s, const LatchTrack& t) const noexcept {
    return -lift_force * arc_travel(s, t);
  }

 private:
  /// The turn axis that lifts the lever's end: the finger is on the far side of the knob's
  /// axis from `axis_offset`'s sign.
  [[nodiscard]] Vector3 turn_axis(const LatchSense& s) const noexcept {
    return axis_offset > 0.0 ? s.into : Vector3(-s.into);
  }

  /// The finger's unit direction of travel on its arc about the knob's axis at the turn so far.
  [[nodiscard]] Vector3 arc_travel(const LatchSense& s, const LatchTrack& t) const noexcept {
    const Vector3 axis = turn_axis(s);
    const Vector3 lever = Eigen::AngleAxisd(t.turn, axis) * Vector3(-axis_offset * s.along);
    return axis.cross(lever) / std::abs(axis_offset);
  }
};

/// \brief A latch policy: `LatchSettings` (finding, forces, the hold of steps 4 and 5) with
/// `check()` and `release()` as `LiftRelease` and `TurnKnob` have them.
template <class L>
concept DoorLatch = std::derived_from<L, LatchSettings> &&
    requires(const L& l, const LatchSense& s, LatchTrack& t) {
  { l.check() }
  noexcept->std::same_as<const char*>;
  { l.release(s, t) }
  noexcept->std::same_as<LatchAction>;
  { l.hold(s, t) }
  noexcept->std::same_as<Vector3>;
};

}  // namespace forcesense
