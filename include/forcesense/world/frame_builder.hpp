/// \file
/// \brief `FrameBuilder`: a workpiece frame refined as touches arrive (plane, then edge, then
/// corner; the thesis' table example, section 5.5).
///
/// Conventions, units and the degenerate-geometry rules: world/frames.hpp.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/fit/line.hpp>
#include <forcesense/world/fit/plane.hpp>
#include <forcesense/world/three_point_frame.hpp>

namespace forcesense {

/// \brief Degrees of freedom of a workpiece frame fixed by data so far.
struct FixedDofs {
  int rotation = 0;     ///< rotational DOF fixed: 0, 2 (z axis known), 3 (z and x known)
  int translation = 0;  ///< translational DOF fixed: 0, 1 (along z), 2 (and along y), 3

  /// \brief Total fixed DOF, 0 to 6.
  [[nodiscard]] int total() const noexcept { return rotation + translation; }

  /// \brief True when all six DOF are fixed by data.
  [[nodiscard]] bool complete() const noexcept { return total() == 6; }
};

/// \brief A workpiece frame refined as touches arrive, as in the thesis' table example
/// (section 5.5): a plane fixes z and the height of the origin, an edge in that plane fixes x
/// and the origin's offset across the edge, a corner fixes the origin along the edge.
///
/// | step          | data                                  | fixes                      | DOF |
/// |---------------|---------------------------------------|----------------------------|-----|
/// | `add_plane`   | three touches on the face, or a fit   | z = face normal, origin z  | 3   |
/// | `add_edge`    | two touches on the side, or a fit     | x = edge in the plane, y   | 5   |
/// | `add_corner`  | one touch on the end face             | origin along the edge      | 6   |
///
/// DOF not yet fixed by data are taken from the initial guess (a vision frame, or the world
/// frame by default): after each step the frame is the guess moved as little as possible to
/// satisfy the data (x is the guess' x projected onto the new plane; the origin is the guess'
/// origin projected onto the plane, then onto the edge). Edge touches may lie on the side face
/// rather than on the edge itself when that face is perpendicular to the plane: they are
/// projected onto the plane. A corner touch on the end face is projected onto the edge line.
///
/// Order: an edge needs a plane, a corner needs an edge. Adding a plane or edge again replaces
/// the earlier one and keeps the later steps' data (re-projected); a failed step leaves the
/// builder unchanged.
class FrameBuilder {
 public:
  /// \brief Starts from a guess of the workpiece frame.
  ///
  /// A guess with NaN/Inf or a non-rotation, or thresholds that are not positive, are not
  /// refused here (a constructor has no result) but by `status()` and by every step, which then
  /// fail and change nothing.
  /// \param[in] T_world_guess initial guess of `T_world_workpiece` (e.g. a vision frame) [m]
  /// \param[in] tol degeneracy thresholds used by every step, both > 0
  explicit FrameBuilder(const Isometry3& T_world_guess = Isometry3::Identity(),
                        const FrameTolerances& tol = {})
      : guess_(T_world_guess), frame_(T_world_guess), tol_(tol) {}

  /// \brief Whether the builder can be used: ok, or `not_finite` for a guess holding NaN/Inf,
  /// `invalid_argument` for a guess whose rotation is not orthonormal with det +1 (|RᵀR − I| >
  /// 1e-6) or for thresholds that are not positive.
  [[nodiscard]] Status status() const { return check_setup("FrameBuilder"); }

  /// \brief Fixes the face plane from three touches on it; z becomes its normal.
  ///
  /// The normal is `(p2 − p1) × (p3 − p1)` normalised (the cross product of equations 5-23 to
  /// 5-26), the plane passes through the touches' centroid, and the normal's sign is chosen to
  /// agree with the current z axis (the guess' z before any plane); when the plane is within
  /// `tol.min_sine` of containing the current z axis, the sign from the touch order is kept.
  /// \param[in] p1 first touch on the face, in the world frame [m]
  /// \param[in] p2 second touch on the face, in the world frame [m]
  /// \param[in] p3 third touch on the face, in the world frame [m]
  /// \return ok, or the errors of `frame_from_three_points` (non-finite, coincident, collinear)
  Status add_plane(const Vector3& p1, const Vector3& p2, const Vector3& p3) {
    if (Status s = check_setup("FrameBuilder::add_plane"); !s) {
      return s;
    }
    auto T = frame_from_three_points(p1, p2, p3, tol_);
    if (!T) {
      return Error{T.error().code, "FrameBuilder::add_plane: " + T.error().message};
    }
    const Vector3 n = T->linear().col(2);
    return set_plane(n, n.dot((p1 + p2 + p3) / 3.0), "FrameBuilder::add_plane");
  }

  /// \brief Fixes the face plane `n · p = d` from a fit; z becomes its normal.
  ///
  /// The normal is normalised; its sign (with d's) is chosen to agree with the current z axis
  /// as for three touches.
  /// \param[in] normal normal of the plane, in the world frame (any length > min_length) [-]
  /// \param[in] offset d in `n · p = d` for the given normal, in the world frame [m · |n|]
  /// \return ok; `not_finite` for NaN/Inf; `degenerate` when `|normal| < tol.min_length`
  Status add_plane(const Vector3& normal, double offset) {
    constexpr const char* where = "FrameBuilder::add_plane";
    if (Status s = check_setup(where); !s) {
      return s;
    }
    if (!normal.allFinite() || !std::isfinite(offset)) {
      return detail::not_finite_error(where, "the plane");
    }
    const double len = normal.norm();
    if (len < tol_.min_length) {
      return make_error(Errc::degenerate,
                        std::string(where) + ": |normal| = " + detail::format_number<3>(len) +
                            " < min_length = " + detail::format_number<3>(tol_.min_length));
    }
    return set_plane(normal / len, offset / len, where);
  }

  /// \brief Fixes the face plane from a plane fitted to many touches (`fit_plane`); as the
  /// normal-and-offset overload.
  /// \param[in] plane the fitted plane, world frame
  /// \return as `add_plane(normal, offset)`
  Status add_plane(const PlaneFit& plane) {
    return add_plane(plane.normal, plane.normal.dot(plane.point));
  }

  /// \brief Fixes x along an edge from a line fitted to touches (`fit_line`); as
  /// `add_edge_line`.
  /// \param[in] line the fitted line, world frame
  /// \return as `add_edge_line`
  Status add_edge(const Line3Fit& line) { return add_edge_line(line.point, line.direction); }

  /// \brief Fixes x along an edge from two touches, pointing from p1 toward p2.
  ///
  /// The touches are projected onto the plane; x is `p2 − p1` projected and normalised.
  /// \param[in] p1 first touch on the edge (or on a side face perpendicular to the plane) [m]
  /// \param[in] p2 second touch, farther along +x, in the world frame [m]
  /// \return ok; `invalid_argument` before a plane; `not_finite`; `degenerate` when the
  ///   projected touches are within `tol.min_length` of each other or p2 − p1 is within
  ///   `tol.min_sine` (sine of its angle to the normal) of the plane normal
  Status add_edge(const Vector3& p1, const Vector3& p2) {
    constexpr const char* where = "FrameBuilder::add_edge";
    if (Status s = check_setup(where); !s) {
      return s;
    }
    if (!p1.allFinite() || !p2.allFinite()) {
      return detail::not_finite_error(where, "a touch");
    }
    if (!has_plane_) {
      return make_error(Errc::invalid_argument,
                        std::string(where) + ": no plane yet; call add_plane first");
    }
    const Vector3 d = p2 - p1;
    const double projected = (d - d.dot(normal_) * normal_).norm();
    if (projected < tol_.min_length) {
      return detail::coincident_error(where, "p1 and p2 projected onto the plane", projected,
                                      tol_.min_length);
    }
    return set_edge(p1, d, true, where);
  }

  /// \brief Fixes x along an edge given as a fitted line; the sign of x agrees with the current
  /// x axis (a fitted direction has no sign of its own).
  /// \param[in] point     a point on the line, in the world frame [m]
  /// \param[in] direction direction of the line, in the world frame (any length) [-]
  /// \return ok; `invalid_argument` before a plane; `not_finite`; `degenerate` when
  ///   `|direction| < tol.min_length` or it is within `tol.min_sine` of the plane normal
  Status add_edge_line(const Vector3& point, const Vector3& direction) {
    constexpr const char* where = "FrameBuilder::add_edge_line";
    if (Status s = check_setup(where); !s) {
      return s;
    }
    if (!point.allFinite() || !direction.allFinite()) {
      return detail::not_finite_error(where, "the line");
    }
    if (direction.norm() < tol_.min_length) {
      return make_error(Errc::degenerate,
                        std::string(where) +
                            ": |direction| = " + detail::format_number<3>(direction.norm()) +
                            " < min_length = " + detail::format_number<3>(tol_.min_length));
    }
    return set_edge(point, direction, false, where);
  }

  /// \brief Fixes the origin: the touch projected onto the edge line.
  /// \param[in] p touch on the end face at the corner, in the world frame [m]
  /// \return ok; `invalid_argument` before an edge; `not_finite` for NaN/Inf
  Status add_corner(const Vector3& p) {
    constexpr const char* where = "FrameBuilder::add_corner";
    if (Status s = check_setup(where); !s) {
      return s;
    }
    if (!p.allFinite()) {
      return detail::not_finite_error(where, "the touch");
    }
    if (!has_edge_) {
      return make_error(Errc::invalid_argument,
                        std::string(where) + ": no edge yet; call add_edge or add_edge_line first");
    }
    corner_ = p;
    has_corner_ = true;
    frame_ = compute();
    return {};
  }

  /// \brief The current estimate of `T_world_workpiece`: DOF fixed by data from the data, the
  /// others from the guess.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] const Isometry3& frame() const noexcept { return frame_; }

  /// \brief Which DOF the data fix so far.
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] FixedDofs fixed() const noexcept {
    FixedDofs f;
    if (has_plane_) {
      f.rotation = 2;
      f.translation = 1;
    }
    if (has_edge_) {
      f.rotation = 3;
      f.translation = 2;
    }
    if (has_corner_) {
      f.translation = 3;
    }
    return f;
  }

 private:
  [[nodiscard]] Status check_setup(const char* where) const {
    if (!guess_.matrix().allFinite()) {
      return detail::not_finite_error(where, "the initial guess");
    }
    const Matrix3 R = guess_.linear();
    if ((R.transpose() * R - Matrix3::Identity()).norm() > 1e-6 || !(R.determinant() > 0.0)) {
      return make_error(Errc::invalid_argument,
                        std::string(where) +
                            ": the initial guess is not a rotation (|RᵀR - I| > 1e-6 or det <= "
                            "0); pass a rigid transform");
    }
    return detail::check_tolerances(where, tol_);
  }

  Status set_plane(Vector3 n, double d, const char* where) {
    const Vector3 z_now = frame_.linear().col(2);
    if (n.dot(z_now) <= -tol_.min_sine) {
      n = -n;
      d = -d;
    }
    if (has_edge_) {
      const Status s = check_edge(n, edge_direction_, where);
      if (!s) {
        return s;
      }
    }
    normal_ = n;
    offset_ = d;
    has_plane_ = true;
    frame_ = compute();
    return {};
  }

  Status set_edge(const Vector3& point, const Vector3& dir, bool signed_dir, const char* where) {
    if (!has_plane_) {
      return make_error(Errc::invalid_argument,
                        std::string(where) + ": no plane yet; call add_plane first");
    }
    const Status s = check_edge(normal_, dir, where);
    if (!s) {
      return s;
    }
    edge_point_ = point;
    edge_direction_ = dir.normalized();
    edge_signed_ = signed_dir;
    has_edge_ = true;
    frame_ = compute();
    return {};
  }

  [[nodiscard]] Status check_edge(const Vector3& n, const Vector3& dir, const char* where) const {
    const double sine = detail::sine_between(dir, n);
    if (!(sine >= tol_.min_sine)) {
      return make_error(Errc::degenerate,
                        std::string(where) +
                            ": the edge is nearly parallel to the plane normal: sine of the "
                            "angle between them, |d × n| / (|d| |n|), = " +
                            detail::format_number<3>(sine) +
                            " < min_sine = " + detail::format_number<3>(tol_.min_sine) +
                            "; touch along an edge that lies in the face");
    }
    return {};
  }

  // Frame from the guess and the data held (plane, edge, corner), in that order.
  [[nodiscard]] Isometry3 compute() const noexcept {
    Isometry3 T = guess_;
    if (!has_plane_) {
      return T;
    }
    const Vector3& z = normal_;
    const Matrix3 R0 = guess_.linear();
    Vector3 x = R0.col(0) - R0.col(0).dot(z) * z;
    if (x.norm() < tol_.min_sine) {
      const Vector3 y = R0.col(1) - R0.col(1).dot(z) * z;
      x = y.cross(z);
    }
    x.normalize();
    Vector3 o = guess_.translation();
    o -= (z.dot(o) - offset_) * z;
    if (has_edge_) {
      Vector3 u = (edge_direction_ - edge_direction_.dot(z) * z).normalized();
      if (!edge_signed_ && u.dot(x) < 0.0) {
        u = -u;
      }
      x = u;
      const Vector3 q = edge_point_ - (z.dot(edge_point_) - offset_) * z;
      const Vector3& c = has_corner_ ? corner_ : o;
      o = q + x * x.dot(c - q);
    }
    T.linear() = detail::rotation_from_zx(z, x);
    T.translation() = o;
    return T;
  }

  Isometry3 guess_;
  Isometry3 frame_;
  FrameTolerances tol_;
  Vector3 normal_ = Vector3::UnitZ();
  double offset_ = 0.0;
  Vector3 edge_point_ = Vector3::Zero();
  Vector3 edge_direction_ = Vector3::UnitX();
  Vector3 corner_ = Vector3::Zero();
  bool edge_signed_ = false;
  bool has_plane_ = false;
  bool has_edge_ = false;
  bool has_corner_ = false;
};

}  // namespace forcesense
