/// \file
/// \brief The frame of three touched points with its quality: `frame_from_three_points`,
/// `ThreePointFrame`, `FrameTolerances`.
///
/// Conventions, units and the degenerate-geometry rules: world/frames.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>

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
                          format_number<3>(tol.min_sine) +
                          ", min_length = " + format_number<3>(tol.min_length) + ")");
  }
  return {};
}

inline Error coincident_error(const char* where, const char* what, double distance, double limit) {
  return make_error(Errc::degenerate, std::string(where) + ": " + what +
                                          " coincide: distance = " + format_number<3>(distance) +
                                          " m < min_length = " + format_number<3>(limit) +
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
                                                  detail::format_number<3>(touch_sd) + " m < 0");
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
                          detail::format_number<3>(sine) +
                          " < min_sine = " + detail::format_number<3>(tol.min_sine) +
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

}  // namespace forcesense
