/// \file
/// \brief Workpiece frames from touched or seen points: the three-point frame, a frame refined
/// as touches arrive (plane, then edge, then corner), and the cabinet's vision frame.
///
/// All points and directions are expressed in one fixed frame called "world" here (the robot's
/// Global or base frame); every result is `T_world_workpiece`, the pose of the workpiece frame in
/// that frame [m]. The functions are setup code: they allocate only for error messages and
/// return `Expected`/`Status`; nothing throws.
///
/// Degenerate geometry is refused with a message that names the measure and the threshold:
/// - two points closer than `FrameTolerances::min_length` [m] are coincident;
/// - two directions a and b whose sine `|a × b| / (|a| |b|)` is below
///   `FrameTolerances::min_sine` are (nearly) parallel; for three points this is the sine of the
///   angle between the edge vectors p2 − p1 and p3 − p1, i.e. the points are nearly collinear.
///   With touch noise σ [m] on edges of length L [m], the angular error of a normal grows like
///   σ / (L · sine), which is why a small sine is refused rather than used.
///
/// The `vision_frame` overloads are templates only so that their bodies (one calls `fit_line`)
/// are compiled where they are called; see "Why the fits are templates" in world/fitting.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/world/format.hpp>
#include <forcesense/world/fitting.hpp>

namespace forcesense {

/// \brief Thresholds below which frame geometry is refused as degenerate. Both must be positive
/// (a zero threshold would accept exactly collinear or coincident points).
struct FrameTolerances {
  /// Smallest accepted sine of the angle between two directions that must span a plane
  /// (edge vectors of three points, an edge and a face normal) [-], 0 < min_sine <= 1. 0.01 is
  /// about 0.57 degrees.
  double min_sine = 0.01;
  /// Smallest accepted distance between two points that must be distinct [m], > 0.
  double min_length = 1e-6;
};

/// \brief The frame of three points with its quality: `T_world_workpiece` itself (this type is an
/// `Isometry3`), how well the triangle conditions it, and the orientation uncertainty from the
/// stated touch noise.
struct ThreePointFrame : Isometry3 {
  /// \brief The identity frame, zero quality.
  ThreePointFrame() : Isometry3(Isometry3::Identity()) {}

  /// Smallest height of the triangle p1 p2 p3 over its longest edge [-]: 0 for collinear points,
  /// sqrt(3)/2 = 0.866 for an equilateral triangle. With touch noise σ on a triangle of longest
  /// edge L, the tilt error of z grows like σ / (L · conditioning).
  double conditioning = 0.0;
  /// Sine of the angle between p2 - p1 and p3 - p1 (the measure `min_sine` bounds) [-].
  double sine = 0.0;
  /// Standard deviation of each touch coordinate the covariance assumes [m].
  double touch_sd = 0.0;
  /// First-order covariance of the frame's orientation for isotropic touch noise `touch_sd` on
  /// every coordinate of p1, p2, p3: of the rotation vector φ in world axes, `R_true = Exp(φ) R`
  /// (the chart of `FrameFeature`) [rad²]; zero when `touch_sd` is 0.
  Matrix3 orientation_covariance = Matrix3::Zero();
  /// Covariance of the origin (p1) [m²]: touch_sd² I.
  Matrix3 origin_covariance = Matrix3::Zero();

  /// \brief RMS angle between the estimated and the true z axis (the plane normal) [rad]:
  /// sqrt(tr((I - z zᵀ) Σ_φ)).
  [[nodiscard]] double z_axis_sd() const {
    const Vector3 z = linear().col(2);
    return std::sqrt(std::max(
        0.0, ((Matrix3::Identity() - z * z.transpose()) * orientation_covariance).trace()));
  }

  /// \brief Covariance over (origin [m], rotation vector [rad]) in the chart of `FrameFeature`
  /// (the origin p1 and the rotation are correlated through p1; first order).
  Matrix6 covariance = Matrix6::Zero();
};

namespace detail {

// Sine of the angle between a and b, |a × b| / (|a| |b|); 0 when either is zero.
inline double sine_between(const Vector3& a, const Vector3& b) noexcept {
  const double na = a.norm();
  const double nb = b.norm();
  if (na == 0.0 || nb == 0.0) {
    return 0.0;
  }
  return a.cross(b).norm() / (na * nb);
}

inline Error not_finite_error(const char* where, const char* what) {
  return make_error(Errc::not_finite,
                    std::string(where) + ": " + what + " holds NaN or Inf; check the sensor data");
}

inline Status check_tolerances(const char* where, const FrameTolerances& tol) {
  if (!(std::isfinite(tol.min_sine) && tol.min_sine > 0.0 && tol.min_sine <= 1.0) ||
      !(std::isfinite(tol.min_length) && tol.min_length > 0.0)) {
    return make_error(Errc::invalid_argument,
                      std::string(where) +
                          ": tolerances need 0 < min_sine <= 1 and min_length > 0 "
                          "(got min_sine = " +
                          world_number(tol.min_sine) +
                          ", min_length = " + world_number(tol.min_length) + ")");
  }
  return {};
}

inline Error coincident_error(const char* where, const char* what, double distance, double limit) {
  return make_error(Errc::degenerate, std::string(where) + ": " + what +
                                          " coincide: distance = " + world_number(distance) +
                                          " m < min_length = " + world_number(limit) +
                                          " m; use points farther apart");
}

// Rotation whose columns are x, z × x, z for a unit z and a unit x orthogonal to it.
inline Matrix3 rotation_from_zx(const Vector3& z, const Vector3& x) noexcept {
  Matrix3 R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

// Rotation of the three-point frame (equations 5-23 to 5-26), for non-degenerate points.
inline Matrix3 three_point_rotation(const Vector3& p1, const Vector3& p2, const Vector3& p3) {
  const Vector3 x = (p2 - p1).normalized();
  const Vector3 z = x.cross(p3 - p1).normalized();
  return rotation_from_zx(z, x);
}

// Rotation vector φ with Exp(φ) = R.
inline Vector3 rotation_vector(const Matrix3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Smallest height of the triangle over its longest edge; 0 for a degenerate triangle.
inline double triangle_conditioning(const Vector3& p1, const Vector3& p2, const Vector3& p3) {
  const double a = (p2 - p1).norm();
  const double b = (p3 - p2).norm();
  const double c = (p1 - p3).norm();
  const double longest = std::max({a, b, c});
  if (!(longest > 0.0)) {
    return 0.0;
  }
  const double area2 = (p2 - p1).cross(p3 - p1).norm();  // twice the area
  return area2 / (longest * longest);                    // smallest height = 2 area / longest edge
}

}  // namespace detail

/// \brief The frame of three points: origin at p1, x toward p2, z normal to the plane of the
/// three points, y completing a right-handed frame.
///
/// Thesis section 5.5, equations 5-23 to 5-26: `x = (p2 − p1) / |p2 − p1|`,
/// `z = x × (p3 − p1) / |x × (p3 − p1)|`, `y = z × x`, origin at p1. So p3 lies on the +y side
/// of the x axis, and the z axis points toward a viewer who sees p1, p2, p3 counter-clockwise.
///
/// Passing the thresholds says nothing about accuracy: just above `min_sine` the z axis can be
/// tens of degrees off for sub-millimetre touch noise. The result therefore carries its
/// `conditioning` and, for a stated `touch_sd`, the first-order covariance of its orientation
/// (the Jacobian of the rotation vector with respect to the nine coordinates, by central
/// differences, times touch_sd²); check `z_axis_sd()` or `orientation_covariance` before use.
///
/// \param[in] p1  origin of the frame, in the world frame [m]
/// \param[in] p2  a point on the +x axis, in the world frame [m]
/// \param[in] p3  a point in the x-y plane on the +y side, in the world frame [m]
/// \param[in] tol degeneracy thresholds
/// \param[in] touch_sd standard deviation of each coordinate of each touch [m], >= 0; 0 gives
///   zero covariances
/// \return `T_world_workpiece` with its quality, or an error: `not_finite` for NaN/Inf input;
///   `invalid_argument` for thresholds that are not positive or a negative `touch_sd`;
///   `degenerate` when p2 or p3 is within `tol.min_length` of p1, or when the sine of the angle
///   between p2 − p1 and p3 − p1 (`|x × v| / (|x| |v|)`) is below `tol.min_sine` (nearly
///   collinear points); the message gives the measure and the threshold.
inline Expected<ThreePointFrame> frame_from_three_points(const Vector3& p1,
                                                         const Vector3& p2,
                                                         const Vector3& p3,
                                                         const FrameTolerances& tol = {},
                                                         double touch_sd = 0.0) {
  constexpr const char* where = "frame_from_three_points";
  if (!p1.allFinite() || !p2.allFinite() || !p3.allFinite() || !std::isfinite(touch_sd)) {
    return detail::not_finite_error(where, "a point or touch_sd");
  }
  if (Status s = detail::check_tolerances(where, tol); !s) {
    return s.error();
  }
  if (!(touch_sd >= 0.0)) {
    return make_error(Errc::invalid_argument, std::string(where) + ": touch_sd = " +
                                                  detail::world_number(touch_sd) + " m < 0");
  }
  const Vector3 e = p2 - p1;
  const Vector3 v = p3 - p1;
  if (e.norm() < tol.min_length) {
    return detail::coincident_error(where, "p1 and p2", e.norm(), tol.min_length);
  }
  if (v.norm() < tol.min_length) {
    return detail::coincident_error(where, "p1 and p3", v.norm(), tol.min_length);
  }
  const double sine = detail::sine_between(e, v);
  if (!(sine >= tol.min_sine)) {
    return make_error(Errc::degenerate,
                      std::string(where) +
                          ": points are nearly collinear: sine of the angle between p2 - p1 and "
                          "p3 - p1, |x × v| / (|x| |v|), = " +
                          detail::world_number(sine) +
                          " < min_sine = " + detail::world_number(tol.min_sine) +
                          "; touch p3 farther from the line through p1 and p2");
  }
  ThreePointFrame T;
  T.linear() = detail::three_point_rotation(p1, p2, p3);
  T.translation() = p1;
  T.sine = sine;
  T.conditioning = detail::triangle_conditioning(p1, p2, p3);
  T.touch_sd = touch_sd;
  if (touch_sd > 0.0) {
    // J = ∂φ/∂(p1, p2, p3), φ = log(R(p + h e_i) R(p)ᵀ), by central differences.
    const double h = 1e-6 * std::max(e.norm(), v.norm());
    const Matrix3 Rt = T.linear().transpose();
    Eigen::Matrix<double, 3, 9> J;
    for (int i = 0; i < 9; ++i) {
      std::array<Vector3, 3> plus{p1, p2, p3};
      std::array<Vector3, 3> minus{p1, p2, p3};
      plus[static_cast<std::size_t>(i / 3)](i % 3) += h;
      minus[static_cast<std::size_t>(i / 3)](i % 3) -= h;
      const Vector3 a =
          detail::rotation_vector(detail::three_point_rotation(plus[0], plus[1], plus[2]) * Rt);
      const Vector3 b =
          detail::rotation_vector(detail::three_point_rotation(minus[0], minus[1], minus[2]) * Rt);
      J.col(i) = (a - b) / (2.0 * h);
    }
    const double var = touch_sd * touch_sd;
    T.orientation_covariance = var * J * J.transpose();
    T.origin_covariance = var * Matrix3::Identity();
    // Origin p1 = the first three coordinates: cov(p1, φ) = var J₁ᵀ.
    T.covariance.topLeftCorner<3, 3>() = T.origin_covariance;
    T.covariance.bottomRightCorner<3, 3>() = T.orientation_covariance;
    T.covariance.bottomLeftCorner<3, 3>() = var * J.leftCols<3>();
    T.covariance.topRightCorner<3, 3>() = var * J.leftCols<3>().transpose();
  }
  return T;
}

/// \brief Settings of the cabinet's vision frame.
struct VisionFrameOptions {
  /// Global z in the world frame: vertical, against gravity; Workpiece z is this (the door is
  /// assumed vertical, cabinet demonstration step 1). Any length > 0.
  Vector3 up = Vector3::UnitZ();
  /// Smallest accepted sine of the angle between the fitted line and `up`, `|d × up| / (|d| |up|)`
  /// [-]. The heading error of x grows like 1 / sine; 0.2 refuses lines within 11.5 degrees of
  /// vertical (a latch line is horizontal: sine 1).
  double min_sine_to_vertical = 0.2;
  /// Covariance of the clicked latch point (the origin), world frame [m²]; zero when unknown.
  Matrix3 latch_covariance = Matrix3::Zero();
  /// Standard deviation of the door's true vertical about `up` (how well "the door is vertical"
  /// holds) [rad]; 0 treats it as exact (the frame covariance is then singular about the
  /// horizontal axes and must be made positive before it enters a `WorldModel`).
  double vertical_sd = 0.0;
  /// Noise of each cloud coordinate for the line fit [m]; 0 estimates it from the residuals.
  double cloud_point_sd = 0.0;
  /// Standard deviation of each tilt of a line direction given directly (the direction overload
  /// of `vision_frame`) [rad]; the heading about `up` then has sd `direction_sd / |d_h|`, d_h the
  /// direction's horizontal part. 0 treats the direction as exact (a singular covariance that a
  /// `WorldModel` refuses). The fitted-line overloads take the tilts from the fit instead.
  double direction_sd = 0.0;
};

/// \brief The cabinet's vision frame and what is known about it.
struct VisionFrame {
  Isometry3 T_world_workpiece = Isometry3::Identity();  ///< Workpiece frame in the world [m]
  double line_tilt = 0.0;  ///< angle of the line above the horizontal plane [rad], >= 0
  double yaw_sd = 0.0;     ///< standard deviation of x's heading about `up` [rad]; 0 without a fit
  /// Covariance over (origin [m], rotation vector in world axes [rad]), the chart of
  /// `FrameFeature`: the latch covariance, the heading variance about `up` and `vertical_sd²`
  /// about the horizontal axes.
  Matrix6 covariance = Matrix6::Zero();
};

/// \brief The cabinet's Workpiece frame from vision (cabinet demonstration step 1, thesis
/// section 6.2.2, figures in shared/data/thesis/cabinet_demo.md): origin at the clicked latch
/// point, z = Global z (`options.up`), x along the fitted line made horizontal (the line's
/// direction with its `up` component removed), y = z × x.
///
/// A fitted line has no sign; x is chosen to point along `x_hint` (e.g. from the first cloud
/// point to the last); when the hint is perpendicular to the horizontal line direction, the
/// line's own sign is kept.
/// \param[in] latch_point    clicked latch point, world frame [m]
/// \param[in] line_direction direction of the line fitted beside the latch, world frame [-]
/// \param[in] x_hint         a direction x should point along, world frame [-]
/// \param[in] options        vertical, threshold and uncertainty settings
/// \return the frame with `yaw_sd` = `options.direction_sd / |d_h|`, or an error: `not_finite`;
///   `invalid_argument` for a negative `direction_sd` or `vertical_sd`; `degenerate` when
///   `options.up` or the direction is zero, or the sine of the line's angle to vertical,
///   `|d × up| / (|d| |up|)`, is below `options.min_sine_to_vertical` (nearly vertical line)
template <class = void>
Expected<VisionFrame> vision_frame(const Vector3& latch_point,
                                   const Vector3& line_direction,
                                   const Vector3& x_hint,
                                   const VisionFrameOptions& options = {}) {
  constexpr const char* where = "vision_frame";
  if (!latch_point.allFinite() || !line_direction.allFinite() || !x_hint.allFinite() ||
      !options.up.allFinite() || !options.latch_covariance.allFinite() ||
      !std::isfinite(options.vertical_sd) || !std::isfinite(options.direction_sd)) {
    return detail::not_finite_error(where, "an input");
  }
  if (!(options.direction_sd >= 0.0) || !(options.vertical_sd >= 0.0)) {
    return make_error(Errc::invalid_argument,
                      std::string(where) + ": options.direction_sd and vertical_sd must be >= 0");
  }
  if (!(options.up.norm() > 0.0) || !(line_direction.norm() > 0.0)) {
    return make_error(Errc::degenerate,
                      std::string(where) + ": the line direction or options.up is zero");
  }
  const Vector3 z = options.up.normalized();
  const double sine = detail::sine_between(line_direction, z);
  if (!(sine >= options.min_sine_to_vertical)) {
    return make_error(Errc::degenerate,
                      std::string(where) +
                          ": the fitted line is nearly vertical: sine of its angle to Global z, "
                          "|d × up| / (|d| |up|), = " +
                          detail::world_number(sine) + " < min_sine_to_vertical = " +
                          detail::world_number(options.min_sine_to_vertical) +
                          "; pick cloud points left and right of the latch, not above and below");
  }
  const Vector3 d = line_direction.normalized();
  Vector3 x = (d - d.dot(z) * z).normalized();
  if (x.dot(x_hint) < 0.0) {
    x = -x;
  }
  VisionFrame f;
  f.T_world_workpiece.linear() = detail::rotation_from_zx(z, x);
  f.T_world_workpiece.translation() = latch_point;
  f.line_tilt = std::asin(std::min(1.0, std::abs(d.dot(z))));
  f.covariance.topLeftCorner<3, 3>() = options.latch_covariance;
  const Matrix3 vertical = z * z.transpose();
  f.covariance.bottomRightCorner<3, 3>() =
      options.vertical_sd * options.vertical_sd * (Matrix3::Identity() - vertical);
  // A tilt t of d toward y = z × x turns x about z by t / |d_h| (y ⟂ d, so every tilt direction
  // of sd direction_sd contributes its component along y).
  const double horizontal = (d - d.dot(z) * z).norm();
  f.yaw_sd = options.direction_sd / horizontal;
  f.covariance.bottomRightCorner<3, 3>() += f.yaw_sd * f.yaw_sd * vertical;
  return f;
}

/// \brief The vision frame from a fitted line, with the heading uncertainty from the fit's
/// covariance: a tilt t of the line's direction turns x about `up` by
/// `(y · B t) / |d_h|`, with B the fit's `basis`, y = z × x and d_h the horizontal part of the
/// direction.
/// \param[in] latch_point clicked latch point, world frame [m]
/// \param[in] line        line fitted to cloud points beside the latch, world frame
/// \param[in] x_hint      a direction x should point along, world frame [-]
/// \param[in] options     vertical, threshold and uncertainty settings
/// \return as the direction overload, with `yaw_sd` and the heading variance filled in
template <class = void>
Expected<VisionFrame> vision_frame(const Vector3& latch_point,
                                   const Line3Fit& line,
                                   const Vector3& x_hint,
                                   const VisionFrameOptions& options = {}) {
  VisionFrameOptions direction_options = options;
  direction_options.direction_sd = 0.0;
  auto f = vision_frame(latch_point, line.direction, x_hint, direction_options);
  if (!f) {
    return f;
  }
  if (!line.covariance.allFinite() || !line.basis.allFinite()) {
    return detail::not_finite_error("vision_frame", "the line's covariance");
  }
  const Matrix3 R = f->T_world_workpiece.linear();
  const Vector3 z = R.col(2);
  const Vector3 d = line.direction.normalized();
  const double horizontal = (d - d.dot(z) * z).norm();
  const Eigen::RowVector2d g = R.col(1).transpose() * line.basis / horizontal;
  const double var_yaw = (g * line.covariance.bottomRightCorner<2, 2>() * g.transpose())(0, 0);
  f->yaw_sd = std::sqrt(std::max(0.0, var_yaw));
  f->covariance.bottomRightCorner<3, 3>() += var_yaw * z * z.transpose();
  return f;
}

/// \brief The vision frame from the clicked latch point and the cloud points beside it (the
/// thesis used 20 equally spaced points left and right of the latch): a total-least-squares
/// line (`fit_line`) through the points, x along it from the first point toward the last.
/// \param[in] latch_point  clicked latch point, world frame [m]
/// \param[in] cloud_points depth-cloud points beside the latch, world frame [m], >= 3
/// \param[in] options      vertical, threshold and uncertainty settings
/// \return as the fitted-line overload, or the errors of `fit_line` (too few, coincident,
///   collinear, non-finite points), prefixed with "vision_frame: "
template <class = void>
Expected<VisionFrame> vision_frame(const Vector3& latch_point,
                                   std::span<const Vector3> cloud_points,
                                   const VisionFrameOptions& options = {}) {
  FitOptions fit_options;
  fit_options.point_sd = options.cloud_point_sd;
  auto line = fit_line(cloud_points, {}, fit_options);
  if (!line) {
    return Error{line.error().code, "vision_frame: " + line.error().message};
  }
  return vision_frame(latch_point, *line, cloud_points.back() - cloud_points.front(), options);
}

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
                        std::string(where) + ": |normal| = " + detail::world_number(len) +
                            " < min_length = " + detail::world_number(tol_.min_length));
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
                            ": |direction| = " + detail::world_number(direction.norm()) +
                            " < min_length = " + detail::world_number(tol_.min_length));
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
                            detail::world_number(sine) +
                            " < min_sine = " + detail::world_number(tol_.min_sine) +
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
