/// \file
/// \brief The geometric features of the world model (point, plane, line, circle, frame, curve),
/// each a value with a covariance over a local chart, and `Feature`, any one of them.
///
/// Every feature is expressed in one fixed world frame (the robot's Global or base frame) and
/// carries a covariance over a minimal local parameterisation (a "chart") around its current
/// value. The charts, the covariance sizes and the units:
///
/// - `PointFeature`: position p [m]; 3 DOF; p' = p + δ.
/// - `PlaneFeature`: unit normal n and offset d of n · x = d [m]; 3 DOF;
///   n' = N(n + B(n) δ₀₁), d' = d + δ₂.
/// - `LineFeature`: a point p [m] and unit direction u; 4 DOF;
///   u' = N(u + B(u) δ₀₁), p' = p + B(u) δ₂₃.
/// - `CircleFeature`: centre c [m], radius r [m], unit axis a; 6 DOF;
///   c' = c + δ₀₁₂, r' = r + δ₃, a' = N(a + B(a) δ₄₅).
/// - `FrameFeature`: `T_world_frame` (p, R); 6 DOF; p' = p + δ₀₁₂, R' = Exp(δ₃₄₅) R (rotation
///   vector in world axes).
/// - `CurveFeature`: coefficients c₀..c_k of y = Σ cᵢ tⁱ, t = (x − x_offset) / x_scale; k + 1 DOF;
///   c' = c + δ.
///
/// N(v) = v / |v|, and `B(n) = tangent_basis(n)` is a fixed orthonormal basis of the plane
/// perpendicular to n. So a plane's covariance is 3x3 over (two normal tilts [rad], offset [m]),
/// a line's 4x4 over (two direction tilts [rad], two offsets across the line [m]), a circle's
/// 6x6 over (centre [m], radius [m], two axis tilts [rad]) and a frame's 6x6 over (position [m],
/// rotation vector in world axes [rad]). Angles are small tilts: for a tilt δ the normal turns by
/// atan|δ| ≈ |δ|. A line's reference point stays in the plane through it perpendicular to u.
/// Planes, lines and circle axes have no sign of their own: (n, d) is the same plane as
/// (−n, −d), so a measurement is flipped to agree with the estimate before fusion.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <variant>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>

namespace forcesense {

/// \brief Where a measurement came from.
enum class Source : std::uint8_t {
  vision = 1,          ///< a camera or depth image (e.g. the operator-clicked latch and its line)
  touch = 2,           ///< contact found with the force sensor
  operator_input = 4,  ///< entered by a person (a prior from a drawing, a correction)
};

/// \brief Short name of a source, for messages and logs.
constexpr std::string_view to_string(Source s) noexcept {
  switch (s) {
    case Source::vision:
      return "vision";
    case Source::touch:
      return "touch";
    case Source::operator_input:
      return "operator_input";
  }
  return "unknown";
}

/// \brief Which kind of geometry a feature is.
enum class FeatureKind : std::uint8_t { point, plane, line, circle, frame, curve };

/// \brief Short name of a feature kind, for messages.
constexpr std::string_view to_string(FeatureKind k) noexcept {
  switch (k) {
    case FeatureKind::point:
      return "point";
    case FeatureKind::plane:
      return "plane";
    case FeatureKind::line:
      return "line";
    case FeatureKind::circle:
      return "circle";
    case FeatureKind::frame:
      return "frame";
    case FeatureKind::curve:
      return "curve";
  }
  return "unknown";
}

/// \brief A fixed orthonormal basis [e1 e2] of the plane perpendicular to the unit vector n; the
/// charts of planes, lines and circles use it.
///
/// With a the world axis least aligned with n (smallest |n_i|, the first on ties),
/// `e1 = (n × a) / |n × a|` and `e2 = n × e1`, so (e1, e2, n) is right-handed.
/// \param[in] n unit vector (not checked)
/// \return the 3x2 matrix [e1 e2]
/// \note Real-time: noexcept, no allocation.
inline Eigen::Matrix<double, 3, 2> tangent_basis(const Vector3& n) noexcept {
  Eigen::Index i = 0;
  n.cwiseAbs().minCoeff(&i);
  const Vector3 e1 = n.cross(Vector3::Unit(i)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = e1;
  B.col(1) = n.cross(e1);
  return B;
}

namespace detail {

// Cosine below which two directions are not the same feature's (60 degrees): the projective
// chart's linearisation is unreliable beyond it.
inline constexpr double min_direction_alignment = 0.5;

inline Matrix3 so3_exp(const Vector3& phi) noexcept {
  const double angle = phi.norm();
  if (angle < 1e-12) {
    return Matrix3::Identity() + skew(phi);
  }
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

inline Vector3 so3_log(const Matrix3& R) noexcept {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Unit vector n ⊞ t in the projective chart, and its inverse, v expressed at n.
inline Vector3 direction_retract(const Vector3& n, const Eigen::Vector2d& t) noexcept {
  return (n + tangent_basis(n) * t).normalized();
}

inline Eigen::Vector2d direction_local(const Vector3& n, const Vector3& v) noexcept {
  return tangent_basis(n).transpose() * v / n.dot(v);
}

inline bool is_unit(const Vector3& v) noexcept {
  return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-9;
}

}  // namespace detail

/// \brief A point, e.g. the latch. Covariance over the position [m²].
struct PointFeature {
  static constexpr FeatureKind kind = FeatureKind::point;  ///< feature kind
  static constexpr int dof = 3;                            ///< chart dimension
  using Tangent = Eigen::Matrix<double, dof, 1>;           ///< chart coordinates
  using Covariance = Eigen::Matrix<double, dof, dof>;      ///< covariance over the chart

  Vector3 position = Vector3::Zero();              ///< in the world frame [m]
  Covariance covariance = Covariance::Identity();  ///< of the position [m²]

  /// \brief The value moved by δ in this feature's chart (covariance kept).
  /// \param[in] d chart coordinates δ (see the file comment)
  [[nodiscard]] PointFeature retract(const Tangent& d) const noexcept {
    PointFeature f = *this;
    f.position += d;
    return f;
  }

  /// \brief Chart coordinates of `o` around this value: `retract(local(o))` is `o`.
  /// \param[in] o another value of the same kind
  [[nodiscard]] Tangent local(const PointFeature& o) const noexcept {
    return o.position - position;
  }

  /// \brief True when `o` can be expressed in this feature's chart.
  /// \param[in] o the measurement to fuse
  [[nodiscard]] bool compatible([[maybe_unused]] const PointFeature& o) const noexcept {
    return true;
  }

  /// \brief Normalises the value in place; false when it is not finite.
  bool normalise() noexcept { return position.allFinite(); }
};

/// \brief A plane `n · x = d` with unit normal n, e.g. a door face or table top. Covariance over
/// (two tilts of n along `tangent_basis(n)` [rad], d [m]).
struct PlaneFeature {
  static constexpr FeatureKind kind = FeatureKind::plane;  ///< feature kind
  static constexpr int dof = 3;                            ///< chart dimension
  using Tangent = Eigen::Matrix<double, dof, 1>;           ///< chart coordinates
  using Covariance = Eigen::Matrix<double, dof, dof>;      ///< covariance over the chart

  Vector3 normal = Vector3::UnitZ();               ///< unit normal, in the world frame [-]
  double offset = 0.0;                             ///< d: signed distance of the origin [m]
  Covariance covariance = Covariance::Identity();  ///< over (tilt₁, tilt₂ [rad], d [m])

  /// \brief The value moved by δ in this feature's chart (covariance kept).
  /// \param[in] d chart coordinates δ (see the file comment)
  [[nodiscard]] PlaneFeature retract(const Tangent& d) const noexcept {
    PlaneFeature f = *this;
    f.normal = detail::direction_retract(normal, d.head<2>());
    f.offset += d(2);
    return f;
  }

  /// \brief Chart coordinates of `o` around this value (flipped to agree with this normal).
  /// \param[in] o another value of the same kind
  [[nodiscard]] Tangent local(const PlaneFeature& o) const noexcept {
    const double s = normal.dot(o.normal) < 0.0 ? -1.0 : 1.0;
    Tangent t;
    t << detail::direction_local(normal, s * o.normal), s * o.offset - offset;
    return t;
  }

  /// \brief True when the normals are within 60 degrees (either sign).
  /// \param[in] o the measurement to fuse
  [[nodiscard]] bool compatible(const PlaneFeature& o) const noexcept {
    return std::abs(normal.dot(o.normal)) >= detail::min_direction_alignment;
  }

  /// \brief Makes the normal unit length (scaling d with it); false when not finite or zero.
  bool normalise() noexcept {
    const double len = normal.norm();
    if (!normal.allFinite() || !std::isfinite(offset) || !(len > 0.0)) {
      return false;
    }
    normal /= len;
    offset /= len;
    return true;
  }
};

/// \brief An infinite line, e.g. a hinge axis or an edge. Covariance over (two tilts of u along
/// `tangent_basis(u)` [rad], two offsets of the point across the line along the same basis [m]).
struct LineFeature {
  static constexpr FeatureKind kind = FeatureKind::line;  ///< feature kind
  static constexpr int dof = 4;                           ///< chart dimension
  using Tangent = Eigen::Matrix<double, dof, 1>;          ///< chart coordinates
  using Covariance = Eigen::Matrix<double, dof, dof>;     ///< covariance over the chart

  Vector3 point = Vector3::Zero();                 ///< a point on the line, world frame [m]
  Vector3 direction = Vector3::UnitZ();            ///< unit direction, world frame [-]
  Covariance covariance = Covariance::Identity();  ///< over (tilt₁, tilt₂ [rad], b₁, b₂ [m])

  /// \brief The value moved by δ in this feature's chart (covariance kept).
  /// \param[in] d chart coordinates δ (see the file comment)
  [[nodiscard]] LineFeature retract(const Tangent& d) const noexcept {
    LineFeature f = *this;
    f.direction = detail::direction_retract(direction, d.head<2>());
    f.point = point + tangent_basis(direction) * d.tail<2>();
    return f;
  }

  /// \brief Chart coordinates of `o` around this value: its direction's tilts and where it
  /// crosses the plane through `point` perpendicular to `direction`.
  /// \param[in] o another value of the same kind
  [[nodiscard]] Tangent local(const LineFeature& o) const noexcept {
    const Vector3 u = normal_sign(o) * o.direction;
    const Vector3 q = o.point + u * (direction.dot(point - o.point) / direction.dot(u));
    Tangent t;
    t << detail::direction_local(direction, u), tangent_basis(direction).transpose() * (q - point);
    return t;
  }

  /// \brief True when the directions are within 60 degrees (either sign).
  /// \param[in] o the measurement to fuse
  [[nodiscard]] bool compatible(const LineFeature& o) const noexcept {
    return std::abs(direction.dot(o.direction)) >= detail::min_direction_alignment;
  }

  /// \brief Makes the direction unit length; false when not finite or zero.
  bool normalise() noexcept {
    const double len = direction.norm();
    if (!direction.allFinite() || !point.allFinite() || !(len > 0.0)) {
      return false;
    }
    direction /= len;
    return true;
  }

 private:
  [[nodiscard]] double normal_sign(const LineFeature& o) const noexcept {
    return direction.dot(o.direction) < 0.0 ? -1.0 : 1.0;
  }
};

/// \brief A circle in space, e.g. the latch's path about the hinge (centre on the hinge axis,
/// radius = door radius, axis = hinge direction). Covariance over (centre [m], radius [m], two
/// tilts of the axis along `tangent_basis(axis)` [rad]).
struct CircleFeature {
  static constexpr FeatureKind kind = FeatureKind::circle;  ///< feature kind
  static constexpr int dof = 6;                             ///< chart dimension
  using Tangent = Eigen::Matrix<double, dof, 1>;            ///< chart coordinates
  using Covariance = Eigen::Matrix<double, dof, dof>;       ///< covariance over the chart

  Vector3 centre = Vector3::Zero();                ///< in the world frame [m]
  double radius = 1.0;                             ///< [m], > 0
  Vector3 axis = Vector3::UnitZ();                 ///< unit normal of the circle's plane [-]
  Covariance covariance = Covariance::Identity();  ///< over (c [m], r [m], tilt₁, tilt₂ [rad])

  /// \brief The value moved by δ in this feature's chart (covariance kept).
  /// \param[in] d chart coordinates δ (see the file comment)
  [[nodiscard]] CircleFeature retract(const Tangent& d) const noexcept {
    CircleFeature f = *this;
    f.centre += d.head<3>();
    f.radius += d(3);
    f.axis = detail::direction_retract(axis, d.tail<2>());
    return f;
  }

  /// \brief Chart coordinates of `o` around this value (axis flipped to agree).
  /// \param[in] o another value of the same kind
  [[nodiscard]] Tangent local(const CircleFeature& o) const noexcept {
    const double s = axis.dot(o.axis) < 0.0 ? -1.0 : 1.0;
    Tangent t;
    t << o.centre - centre, o.radius - radius, detail::direction_local(axis, s * o.axis);
    return t;
  }

  /// \brief True when the axes are within 60 degrees (either sign).
  /// \param[in] o the measurement to fuse
  [[nodiscard]] bool compatible(const CircleFeature& o) const noexcept {
    return std::abs(axis.dot(o.axis)) >= detail::min_direction_alignment;
  }

  /// \brief Makes the axis unit length; false when not finite, zero, or radius ≤ 0.
  bool normalise() noexcept {
    const double len = axis.norm();
    if (!axis.allFinite() || !centre.allFinite() || !(len > 0.0) || !(radius > 0.0) ||
        !std::isfinite(radius)) {
      return false;
    }
    axis /= len;
    return true;
  }
};

/// \brief A frame, e.g. the workpiece frame. Covariance over (position [m], rotation vector in
/// world axes [rad]): `R' = Exp(φ) R`.
struct FrameFeature {
  static constexpr FeatureKind kind = FeatureKind::frame;  ///< feature kind
  static constexpr int dof = 6;                            ///< chart dimension
  using Tangent = Eigen::Matrix<double, dof, 1>;           ///< chart coordinates
  using Covariance = Eigen::Matrix<double, dof, dof>;      ///< covariance over the chart

  Isometry3 T_world_frame = Isometry3::Identity();  ///< pose of the frame in the world [m]
  Covariance covariance = Covariance::Identity();   ///< over (p [m], φ [rad]), world axes

  /// \brief The value moved by δ in this feature's chart (covariance kept).
  /// \param[in] d chart coordinates δ (see the file comment)
  [[nodiscard]] FrameFeature retract(const Tangent& d) const noexcept {
    FrameFeature f = *this;
    f.T_world_frame.translation() += d.head<3>();
    f.T_world_frame.linear() = detail::so3_exp(d.tail<3>()) * T_world_frame.linear();
    return f;
  }

  /// \brief Chart coordinates of `o` around this value.
  /// \param[in] o another value of the same kind
  [[nodiscard]] Tangent local(const FrameFeature& o) const noexcept {
    Tangent t;
    t << o.T_world_frame.translation() - T_world_frame.translation(),
        detail::so3_log(o.T_world_frame.linear() * T_world_frame.linear().transpose());
    return t;
  }

  /// \brief Always true: any two rotations have a chart difference (angles below 180 degrees).
  /// \param[in] o the measurement to fuse
  [[nodiscard]] bool compatible([[maybe_unused]] const FrameFeature& o) const noexcept {
    return true;
  }

  /// \brief Re-orthonormalises the rotation; false when not finite or far from a rotation
  /// (`|RᵀR − I| > 1e-6` or det < 0).
  bool normalise() noexcept {
    const Matrix3 R = T_world_frame.linear();
    if (!T_world_frame.matrix().allFinite() ||
        (R.transpose() * R - Matrix3::Identity()).norm() > 1e-6 || R.determinant() < 0.0) {
      return false;
    }
    T_world_frame.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    return true;
  }
};

/// \brief A polynomial curve `y = Σ cᵢ tⁱ`, i = 0..order, with the scaled variable
/// `t = (x − x_offset) / x_scale` (as `PolynomialFit`, for conditioning), in coordinates the caller
/// names (e.g. x and y of a workpiece frame). Covariance over the coefficients. Curves fuse only
/// with curves of the same order, offset and scale (`curve_feature` re-expresses a fit in a
/// chosen scaling).
struct CurveFeature {
  static constexpr FeatureKind kind = FeatureKind::curve;  ///< feature kind
  static constexpr int max_coefficients = 10;              ///< order ≤ 9
  /// Coefficients c₀..c_order; fixed storage, never allocates.
  using Coefficients = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_coefficients, 1>;
  /// Covariance of the coefficients; fixed storage, never allocates.
  using Covariance =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_coefficients, max_coefficients>;

  Coefficients coefficients = Coefficients::Zero(1);   ///< c₀..c_order [unit of y]
  Covariance covariance = Covariance::Identity(1, 1);  ///< of the coefficients [(unit of y)²]
  double x_offset = 0.0;                               ///< [unit of x]
  double x_scale = 1.0;                                ///< [unit of x], > 0

  /// \brief Polynomial order (number of coefficients − 1).
  [[nodiscard]] int order() const noexcept { return static_cast<int>(coefficients.size()) - 1; }

  /// \brief y at x, by Horner's rule in t.
  [[nodiscard]] double operator()(double x) const noexcept {
    const double t = (x - x_offset) / x_scale;
    double y = 0.0;
    for (Eigen::Index i = coefficients.size() - 1; i >= 0; --i) {
      y = y * t + coefficients(i);
    }
    return y;
  }

  /// \brief True when both have the same order, offset and scale.
  /// \param[in] o the measurement to fuse
  [[nodiscard]] bool compatible(const CurveFeature& o) const noexcept {
    return o.coefficients.size() == coefficients.size() && o.x_offset == x_offset &&
           o.x_scale == x_scale;
  }

  /// \brief False when not finite, empty, `x_scale` ≤ 0, or the covariance's size does not match.
  bool normalise() noexcept {
    return coefficients.size() >= 1 && coefficients.allFinite() &&
           covariance.rows() == coefficients.size() && covariance.cols() == coefficients.size() &&
           std::isfinite(x_offset) && std::isfinite(x_scale) && x_scale > 0.0;
  }
};

/// \brief Any feature; the alternatives are in `FeatureKind` order.
using Feature = std::
    variant<PointFeature, PlaneFeature, LineFeature, CircleFeature, FrameFeature, CurveFeature>;
static_assert(std::variant_size_v<Feature> == 6 &&
              std::is_same_v<
                  std::variant_alternative_t<static_cast<std::size_t>(FeatureKind::curve), Feature>,
                  CurveFeature>);

}  // namespace forcesense
