/// \file
/// \brief The fits as world-model features: `plane_feature`, `line_feature`, `circle_feature`,
/// `hinge_axis`, `frame_feature` and `curve_feature` carry a fit's value and covariance into the
/// feature's chart (world/features.hpp), ready for `WorldModel::add` and `fuse`.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/world/features.hpp>
#include <forcesense/world/fit/circle.hpp>
#include <forcesense/world/fit/line.hpp>
#include <forcesense/world/fit/plane.hpp>
#include <forcesense/world/fit/polynomial.hpp>
#include <forcesense/world/vision_frame.hpp>

namespace forcesense {

/// \brief A plane fit (`fit_plane`) as a `PlaneFeature`.
///
/// The fit's covariance over (offset along the normal at its centroid, tilts toward its basis)
/// is carried into this chart: tilts t map to `B(n)ᵀ basis t`, and `d = n · point` moves by
/// `δoffset + pointᵀ basis t` (first order).
/// \param[in] fit the plane, world frame
/// \return the feature; `WorldModel::add` / `fuse` check it
/// \note Real-time: noexcept, no allocation.
inline PlaneFeature plane_feature(const PlaneFit& fit) noexcept {
  PlaneFeature f;
  f.normal = fit.normal;
  f.offset = fit.normal.dot(fit.point);
  Matrix3 J = Matrix3::Zero();
  J.block<2, 2>(0, 1) = tangent_basis(fit.normal).transpose() * fit.basis;
  J(2, 0) = 1.0;
  J.block<1, 2>(2, 1) = fit.point.transpose() * fit.basis;
  f.covariance = J * fit.covariance * J.transpose();
  return f;
}

/// \brief A 3-D line fit (`fit_line`) as a `LineFeature` through the fit's centroid.
///
/// The fit's offsets and tilts along its basis are rotated into `tangent_basis(direction)`.
/// \param[in] fit the line, world frame
/// \return the feature; `WorldModel::add` / `fuse` check it
/// \note Real-time: noexcept, no allocation.
inline LineFeature line_feature(const Line3Fit& fit) noexcept {
  LineFeature f;
  f.point = fit.point;
  f.direction = fit.direction;
  const Eigen::Matrix2d R2 = tangent_basis(fit.direction).transpose() * fit.basis;
  Eigen::Matrix4d J = Eigen::Matrix4d::Zero();
  J.block<2, 2>(0, 2) = R2;
  J.block<2, 2>(2, 0) = R2;
  f.covariance = J * fit.covariance * J.transpose();
  return f;
}

/// \brief The door's arc as a `CircleFeature`: a circle fitted to the hand's Global x, y while
/// pulling the door ajar (cabinet demonstration step 4), with the hinge assumed parallel to
/// gravity (axis = Global z).
/// \param[in] fit       circle in the world x-y plane (centre x, y and radius) [m]
/// \param[in] height    world z of the circle's plane (the hand's height) [m]
/// \param[in] height_sd standard deviation of `height` [m], > 0 for use in a `WorldModel`
/// \param[in] axis_sd   standard deviation of each tilt of the hinge from vertical [rad], > 0
/// \return the feature; the (centre x, centre y, radius) block of the covariance is the fit's
/// \note Real-time: noexcept, no allocation.
inline CircleFeature circle_feature(const CircleFit& fit,
                                    double height,
                                    double height_sd,
                                    double axis_sd) noexcept {
  CircleFeature f;
  f.centre = Vector3(fit.centre.x(), fit.centre.y(), height);
  f.radius = fit.radius;
  f.axis = Vector3::UnitZ();
  f.covariance.setZero();
  constexpr std::array<int, 3> rows{0, 1, 3};
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      f.covariance(rows[i], rows[j]) =
          fit.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    }
  }
  f.covariance(2, 2) = height_sd * height_sd;
  f.covariance(4, 4) = f.covariance(5, 5) = axis_sd * axis_sd;
  return f;
}

/// \brief The hinge axis of a circle: the line through its centre along its axis.
///
/// The line's tilts are the circle's axis tilts (same basis); its offsets are the centre's
/// displacement across the axis, `B(a)ᵀ δc`.
/// \param[in] circle the circle (e.g. the door's arc)
/// \return the line, reference point at the centre
/// \note Real-time: noexcept, no allocation.
inline LineFeature hinge_axis(const CircleFeature& circle) noexcept {
  LineFeature f;
  f.point = circle.centre;
  f.direction = circle.axis;
  Eigen::Matrix<double, 4, 6> J = Eigen::Matrix<double, 4, 6>::Zero();
  J.block<2, 2>(0, 4) = Eigen::Matrix2d::Identity();
  J.block<2, 3>(2, 0) = tangent_basis(circle.axis).transpose();
  f.covariance = J * circle.covariance * J.transpose();
  return f;
}

/// \brief The cabinet's vision frame (`vision_frame`) as a `FrameFeature` (same chart).
/// \param[in] frame the vision frame and its covariance
/// \return the feature; set `VisionFrameOptions::latch_covariance` and `vertical_sd` so that
///   its covariance is positive definite before adding it to a `WorldModel`
/// \note Real-time: noexcept, no allocation.
inline FrameFeature frame_feature(const VisionFrame& frame) noexcept {
  FrameFeature f;
  f.T_world_frame = frame.T_world_workpiece;
  f.covariance = frame.covariance;
  return f;
}

/// \brief A polynomial fit (`fit_polynomial...`) as a `CurveFeature` re-expressed in the scaled
/// variable `t' = (x − x_offset) / x_scale`, so that curves fitted to different data share one
/// scaling and can be fused.
///
/// With `t = α t' + β`, α = x_scale / fit.x_scale, β = (x_offset − fit.x_offset) / fit.x_scale,
/// the coefficients map by `c'_j = Σ_k C(k, j) α^j β^(k−j) c_k` and the covariance by the same
/// matrix M: `Σ' = M Σ Mᵀ`.
/// \param[in] fit      the fit
/// \param[in] x_offset offset of the new scaled variable [unit of x]
/// \param[in] x_scale  scale of the new scaled variable [unit of x], > 0
/// \return the curve, or an error: `out_of_range` when the order exceeds 9; `invalid_argument`
///   for a covariance of the wrong size or `x_scale` ≤ 0; `not_finite`
inline Expected<CurveFeature> curve_feature(const PolynomialFit& fit,
                                            double x_offset,
                                            double x_scale) {
  const Eigen::Index p = fit.coefficients.size();
  if (p < 1 || p > CurveFeature::max_coefficients) {
    return make_error(Errc::out_of_range, "curve_feature: order " + std::to_string(p - 1) +
                                              " is outside 0 to " +
                                              std::to_string(CurveFeature::max_coefficients - 1));
  }
  if (fit.covariance.rows() != p || fit.covariance.cols() != p) {
    return make_error(Errc::invalid_argument,
                      "curve_feature: the fit's covariance does not match its coefficients");
  }
  if (!fit.coefficients.allFinite() || !fit.covariance.allFinite() || !std::isfinite(x_offset) ||
      !std::isfinite(x_scale) || !std::isfinite(fit.x_offset) || !std::isfinite(fit.x_scale)) {
    return make_error(Errc::not_finite, "curve_feature: the fit or the scaling holds NaN or Inf");
  }
  if (!(x_scale > 0.0) || !(fit.x_scale > 0.0)) {
    return make_error(Errc::invalid_argument, "curve_feature: x_scale must be > 0");
  }
  const double alpha = x_scale / fit.x_scale;
  const double beta = (x_offset - fit.x_offset) / fit.x_scale;
  CurveFeature::Covariance M = CurveFeature::Covariance::Zero(p, p);
  for (Eigen::Index k = 0; k < p; ++k) {
    double binom = 1.0;  // C(k, j)
    for (Eigen::Index j = 0; j <= k; ++j) {
      M(j, k) = binom * std::pow(alpha, static_cast<double>(j)) *
                std::pow(beta, static_cast<double>(k - j));
      binom = binom * static_cast<double>(k - j) / static_cast<double>(j + 1);
    }
  }
  // c' = M c and Σ' = M Σ Mᵀ as loops over the upper triangle of M (p ≤ 10): Eigen's dynamic
  // matrix product here would be instantiated in every file that includes this header.
  CurveFeature f;
  f.coefficients = CurveFeature::Coefficients::Zero(p);
  CurveFeature::Covariance MS = CurveFeature::Covariance::Zero(p, p);  // M Σ
  for (Eigen::Index j = 0; j < p; ++j) {
    for (Eigen::Index k = j; k < p; ++k) {
      f.coefficients(j) += M(j, k) * fit.coefficients(k);
      for (Eigen::Index l = 0; l < p; ++l) {
        MS(j, l) += M(j, k) * fit.covariance(k, l);
      }
    }
  }
  f.covariance = CurveFeature::Covariance::Zero(p, p);
  for (Eigen::Index j = 0; j < p; ++j) {
    for (Eigen::Index m = 0; m < p; ++m) {
      for (Eigen::Index l = m; l < p; ++l) {
        f.covariance(j, m) += MS(j, l) * M(m, l);
      }
    }
  }
  f.x_offset = x_offset;
  f.x_scale = x_scale;
  return f;
}

/// \brief A polynomial fit as a `CurveFeature` in the fit's own scaling.
/// \param[in] fit the fit
/// \return the curve, or the errors of the rescaling overload
inline Expected<CurveFeature> curve_feature(const PolynomialFit& fit) {
  return curve_feature(fit, fit.x_offset, fit.x_scale);
}

}  // namespace forcesense
