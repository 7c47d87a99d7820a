/// \file
/// \brief Contact point from a wrist wrench (intrinsic contact sensing): the line of action of a
/// single contact force with no contact moment, and its intersection with a known tool surface
/// (plane, sphere, cylinder: fingertip shapes), choosing the root where the force pushes into the
/// surface.
///
/// Thesis 5.5.1.1, eqs. 5-20 to 5-22; Bicchi, Salisbury and Brock, "Contact sensing from force
/// measurements", IJRR 12(3), 1993. A force `f` at a point `r` (sensor frame) reads as `f` and
/// the moment `n = r x f` about the sensor origin. Every point of the line `r0 + s u`, with
/// `u = f / |f|` and `r0 = f x n / |f|^2` (the point nearest the sensor origin), explains the
/// reading; the surface picks one. A convex surface crosses the line twice: the contact is the
/// crossing where `f . normal < 0` (the environment pushes the tool inward), i.e. where the line
/// enters the surface. `n . u` is the part of the moment no single point force can make (a
/// contact moment, or noise); it is reported.
///
/// Everything here is per cycle: noexcept, no allocation; inputs and surfaces in the sensor frame.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include <forcesense/core/health.hpp>
#include <forcesense/core/spatial.hpp>

namespace forcesense {

/// \brief A plane: the tool's contact face. Outward normal `normal` (unit), through `point`.
struct PlaneSurface {
  Vector3 point = Vector3::Zero();    ///< a point of the plane, sensor frame [m]
  Vector3 normal = Vector3::UnitZ();  ///< outward unit normal, sensor frame
};

/// \brief A sphere: a round fingertip.
struct SphereSurface {
  Vector3 centre = Vector3::Zero();  ///< centre, sensor frame [m]
  double radius = 0.0;               ///< [m], > 0
};

/// \brief A cylinder of finite or infinite length: a finger's shaft.
struct CylinderSurface {
  Vector3 point = Vector3::Zero();  ///< a point of the axis, sensor frame [m]
  Vector3 axis = Vector3::UnitZ();  ///< unit axis direction
  double radius = 0.0;              ///< [m], > 0
  double half_length = std::numeric_limits<double>::infinity();  ///< extent either side of
                                                                 ///< `point` along the axis [m]
};

/// \brief The line of action of a contact force seen in a wrench.
///
/// Invariant: when `contact` is false or `health` is not ok, `point`, `direction` and
/// `moment_residual` are NaN.
struct [[nodiscard]] ContactLine {
  Vector3 point = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());      ///< nearest
                                                                                    ///< the origin
  Vector3 direction = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< f/|f|
  double force = std::numeric_limits<double>::quiet_NaN();                          ///< |f| [N]
  double moment_residual = std::numeric_limits<double>::quiet_NaN();  ///< n . u [N·m]
  bool contact = false;  ///< |f| at or above the threshold
  HealthFlags health{};  ///< fault on a non-finite wrench or threshold

  /// \brief True when the line may be used (a contact is seen and the input was good).
  [[nodiscard]] bool ok() const noexcept { return health.ok() && contact; }
};

/// \brief A contact point on a tool surface.
///
/// Invariant: unless `ok()`, `point` and `normal` are NaN. `health` is ok with `contact` false
/// below the force threshold ("no contact", not a point); `invalid_input` when the line of action
/// misses the surface or the force pulls out of it (the reading is not one push on this surface).
struct [[nodiscard]] ContactPoint {
  Vector3 point = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());   ///< [m]
  Vector3 normal = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< outward
  double force = std::numeric_limits<double>::quiet_NaN();                       ///< |f| [N]
  double moment_residual = std::numeric_limits<double>::quiet_NaN();             ///< n . u [N·m]
  bool contact = false;  ///< |f| at or above the threshold
  HealthFlags health{};  ///< see the invariant

  /// \brief True when `point` may be acted on.
  [[nodiscard]] bool ok() const noexcept { return health.ok() && contact; }
};

/// \brief The line of action of a single contact force (eqs. 5-20 to 5-22).
/// \param[in] w_sensor        force [N] and moment about the sensor origin [N·m], sensor frame
///                            (an isolated external wrench)
/// \param[in] force_threshold smallest |f| taken as a contact [N], >= 0
/// \return the line; `contact` false below the threshold; a fault (`not_finite` or
///         `invalid_input`) on a non-finite wrench or a bad threshold, and `not_finite` when a
///         finite reading's line overflows the double range (|f| or |n| near the largest
///         double, or |f| near the smallest)
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline ContactLine line_of_action(const Wrench& w_sensor,
                                                double force_threshold) noexcept {
  ContactLine out;
  if (!w_sensor.all_finite()) {
    out.health.set(HealthFlag::not_finite);
    return out;
  }
  if (!(force_threshold >= 0.0) || !std::isfinite(force_threshold)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  out.force = w_sensor.force.stableNorm();  // no overflow of |f|^2 for huge components
  if (!(out.force >= force_threshold) || !(out.force > 0.0)) {
    return out;
  }
  out.contact = true;
  const Vector3 u = w_sensor.force / out.force;
  const Vector3 point = u.cross(w_sensor.torque) / out.force;  // f x n / |f|^2
  const double moment_residual = w_sensor.torque.dot(u);
  if (!std::isfinite(out.force) || !point.allFinite() || !std::isfinite(moment_residual)) {
    out.health.set(HealthFlag::not_finite);
    return out;
  }
  out.direction = u;
  out.point = point;
  out.moment_residual = moment_residual;
  return out;
}

namespace detail {

/// The crossing of the line `p0 + s u` with a quadric `a s^2 + 2 b s + c = 0` where the line
/// enters (the smaller root, whose normal faces against `u`); NaN when they do not meet.
inline double entering_root(double a, double b, double c) noexcept {
  const double disc = b * b - a * c;
  if (!(a > 0.0) || !(disc >= 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // (-b - sq) / a, through the product of the roots (c / a) when b < 0 to avoid cancellation.
  const double sq = std::sqrt(disc);
  return b >= 0.0 ? (-b - sq) / a : c / (-b + sq);
}

/// `n` is the outward normal at `p` computed from the surface's geometry, unit when `p` lies on
/// the surface: a crossing lost to rounding (a line of action far from the surface, huge
/// readings) gives a normal off unit length and is refused like a miss.
inline ContactPoint contact_from(const ContactLine& line,
                                 const Vector3& p,
                                 const Vector3& n) noexcept {
  ContactPoint out;
  out.force = line.force;
  out.moment_residual = line.moment_residual;
  out.contact = true;
  const double nn = n.norm();
  // Pushing into the surface: the force points against the outward normal.
  if (!p.allFinite() || !(std::abs(nn - 1.0) <= 1e-6) || !(line.direction.dot(n) < 0.0)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  out.point = p;
  out.normal = n / nn;
  return out;
}

/// Copies the line's state into a point result when the line gives no point.
inline bool line_unusable(const ContactLine& line, ContactPoint& out) noexcept {
  if (line.ok()) {
    return false;
  }
  out.health = line.health;
  out.force = line.force;
  out.contact = line.contact;
  return true;
}

}  // namespace detail

/// \brief Where a single contact force touches a plane: the line of action's crossing, if the
/// force pushes into the plane's face.
/// \param[in] w_sensor        force [N] and moment about the sensor origin [N·m], sensor frame
/// \param[in] plane           the tool face, sensor frame
/// \param[in] force_threshold smallest |f| taken as a contact [N]
/// \return the point and outward normal; see `ContactPoint` for the failure cases
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline ContactPoint contact_point(const Wrench& w_sensor,
                                                const PlaneSurface& plane,
                                                double force_threshold) noexcept {
  ContactPoint out;
  const ContactLine line = line_of_action(w_sensor, force_threshold);
  if (detail::line_unusable(line, out)) {
    return out;
  }
  const double nn = plane.normal.norm();
  if (!(nn > 0.0) || !plane.point.allFinite() || !std::isfinite(nn)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  const Vector3 n = plane.normal / nn;
  const double un = line.direction.dot(n);
  const double s = (plane.point - line.point).dot(n) / un;
  return detail::contact_from(line, line.point + s * line.direction, n);
}

/// \brief Where a single contact force touches a sphere: the crossing where the line of action
/// enters it (the force pushes inward there).
/// \param[in] w_sensor        force [N] and moment about the sensor origin [N·m], sensor frame
/// \param[in] sphere          the fingertip, sensor frame
/// \param[in] force_threshold smallest |f| taken as a contact [N]
/// \return the point and outward normal; see `ContactPoint` for the failure cases
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline ContactPoint contact_point(const Wrench& w_sensor,
                                                const SphereSurface& sphere,
                                                double force_threshold) noexcept {
  ContactPoint out;
  const ContactLine line = line_of_action(w_sensor, force_threshold);
  if (detail::line_unusable(line, out)) {
    return out;
  }
  if (!(sphere.radius > 0.0) || !std::isfinite(sphere.radius) || !sphere.centre.allFinite()) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  const Vector3 w = line.point - sphere.centre;
  const double s = detail::entering_root(1.0, line.direction.dot(w),
                                         w.squaredNorm() - sphere.radius * sphere.radius);
  const Vector3 p = line.point + s * line.direction;
  return detail::contact_from(line, p, (p - sphere.centre) / sphere.radius);
}

/// \brief Where a single contact force touches a cylinder: the crossing where the line of
/// action enters its side, within its length.
/// \param[in] w_sensor        force [N] and moment about the sensor origin [N·m], sensor frame
/// \param[in] cylinder        the finger shaft, sensor frame
/// \param[in] force_threshold smallest |f| taken as a contact [N]
/// \return the point and outward normal; see `ContactPoint` for the failure cases
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline ContactPoint contact_point(const Wrench& w_sensor,
                                                const CylinderSurface& cylinder,
                                                double force_threshold) noexcept {
  ContactPoint out;
  const ContactLine line = line_of_action(w_sensor, force_threshold);
  if (detail::line_unusable(line, out)) {
    return out;
  }
  const double an = cylinder.axis.norm();
  if (!(cylinder.radius > 0.0) || !std::isfinite(cylinder.radius) || !(an > 0.0) ||
      !std::isfinite(an) || !cylinder.point.allFinite() || !(cylinder.half_length > 0.0)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  const Vector3 d = cylinder.axis / an;
  const Vector3 w = line.point - cylinder.point;
  const Vector3 w_perp = w - w.dot(d) * d;
  const Vector3 u_perp = line.direction - line.direction.dot(d) * d;
  const double s = detail::entering_root(u_perp.squaredNorm(), u_perp.dot(w_perp),
                                         w_perp.squaredNorm() - cylinder.radius * cylinder.radius);
  const Vector3 p = line.point + s * line.direction;
  const Vector3 rel = p - cylinder.point;
  const double along = rel.dot(d);
  if (!(std::abs(along) <= cylinder.half_length)) {
    out.health.set(HealthFlag::invalid_input);
    return out;
  }
  return detail::contact_from(line, p, (rel - along * d) / cylinder.radius);
}

}  // namespace forcesense
