/// \file
/// \brief The cabinet's Workpiece frame from vision (cabinet demonstration step 1):
/// `vision_frame` from the latch point and a line or the cloud points beside it.
///
/// Conventions, units and the degenerate-geometry rules: world/frames.hpp.
///
/// The overload from cloud points, like the fits, takes any contiguous range of points; see
/// "Inputs, and where the fits are compiled" in world/fit/common.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/config.hpp>
#include <forcesense/core/ranges.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/fit/line.hpp>
#include <forcesense/world/three_point_frame.hpp>

namespace forcesense {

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
inline Expected<VisionFrame> vision_frame(const Vector3& latch_point,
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
                          detail::format_number<3>(sine) + " < min_sine_to_vertical = " +
                          detail::format_number<3>(options.min_sine_to_vertical) +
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
inline Expected<VisionFrame> vision_frame(const Vector3& latch_point,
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
  // g = yᵀ B / |d_h| and var = g C gᵀ with C the tilts' covariance, written out: Eigen's general
  // product would cost every includer a second of compile time for two 2-vectors.
  const Vector3 y = R.col(1);
  const double g0 = y.dot(line.basis.col(0)) / horizontal;
  const double g1 = y.dot(line.basis.col(1)) / horizontal;
  const Eigen::Matrix2d C = line.covariance.bottomRightCorner<2, 2>();
  const double var_yaw = g0 * g0 * C(0, 0) + g0 * g1 * (C(0, 1) + C(1, 0)) + g1 * g1 * C(1, 1);
  f->yaw_sd = std::sqrt(std::max(0.0, var_yaw));
  const Matrix3 vertical = z * z.transpose();
  f->covariance.bottomRightCorner<3, 3>() += var_yaw * vertical;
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
template <ContiguousRangeOf<Vector3> Points>
Expected<VisionFrame> vision_frame(const Vector3& latch_point,
                                   const Points& cloud_points,
                                   const VisionFrameOptions& options = {}) {
  if constexpr (!std::same_as<Points, std::span<const Vector3>>) {
    return vision_frame(latch_point, std::span<const Vector3>(cloud_points), options);
  } else {
    FitOptions fit_options;
    fit_options.point_sd = options.cloud_point_sd;
    auto line = fit_line(cloud_points, {}, fit_options);
    if (!line) {
      return Error{line.error().code, "vision_frame: " + line.error().message};
    }
    return vision_frame(latch_point, *line, cloud_points.back() - cloud_points.front(), options);
  }
}
FORCESENSE_SETUP_INSTANCE(Expected<VisionFrame> vision_frame<std::span<const Vector3>>(
    const Vector3&, const std::span<const Vector3>&, const VisionFrameOptions&))

}  // namespace forcesense
