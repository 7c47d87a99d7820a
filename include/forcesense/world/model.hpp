/// \file
/// \brief `WorldModel`: named geometric features with covariance, provenance and time, and the
/// fusion of a vision prior with touch measurements in information form.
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
///
/// Fusion (the information filter's measurement update, Thrun, Burgard and Fox, Probabilistic
/// Robotics, 2005, section 3.5, done in a local chart as in Solà, Deray and Atchuthan, "A micro
/// Lie theory for state estimation in robotics", 2018): the measurement is expressed in the
/// estimate's chart, z = x_meas ⊟ x_est (so x_est ⊞ z = x_meas), with its covariance carried over
/// by the chart Jacobian J, R = J Σ_meas Jᵀ. The informations add, `Y = Σ_est⁻¹ + R⁻¹`, `y = R⁻¹ z`
/// (the estimate sits at the chart's origin), the step is `δ = Y⁻¹ y`, the new value `x_est ⊞ δ`,
/// and the new covariance `Y⁻¹` re-expressed in the new value's chart. For points and curves this
/// is exact; for the others it is one Gauss-Newton step, accurate while the two inputs differ by a
/// few degrees (measurements more than 60 degrees apart in direction are refused as
/// `incompatible`). Chart Jacobians are central differences over fixed-size matrices (no
/// allocation).
///
/// Gate and independence: the measurement update above assumes that the measurement is
/// consistent with the estimate and independent of everything fused before. `fuse` therefore
/// (1) refuses an innovation whose NIS `zᵀ (Σ_est + R)⁻¹ z` exceeds the χ² quantile of the
/// feature's dimension at `WorldModel::gate_probability()` (default 0.997, the 3-sigma rate: a
/// right measurement is refused 3 times in 1000) as `rejected_inconsistent`, unless the caller
/// sets `FuseOptions::force`; and (2) refuses as `rejected_duplicate` a measurement that was
/// already fused: one with the id (`FuseOptions::id`), or without an id the source and time stamp,
/// of one of the last `FeatureRecord::history_length` measurements of that feature (the prior
/// from `add` included), one bit-identical to such a measurement, or one equal to the current
/// estimate itself (value and covariance). Fusing evidence twice, or a prior into itself, would
/// shrink the covariance without any new information. Measurements must be independent of each
/// other and of the prior: the model cannot detect a measurement derived from an earlier one
/// (e.g. the same touches refitted), so do not fuse those.
///
/// Set-up (constructing the model, `add`, `set_gate_probability`) may allocate and returns
/// `Status`. `fuse` and `replace` on an existing feature are per-cycle: noexcept, no allocation,
/// result code.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/world/fitting.hpp>
#include <forcesense/world/frames.hpp>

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

/// \brief A feature name of at most 31 characters, stored in place (never allocates).
class FeatureName {
 public:
  static constexpr std::size_t max_length = 31;  ///< longest accepted name

  /// \brief The empty name.
  constexpr FeatureName() = default;

  /// \brief From a string literal, checked at compile time.
  template <std::size_t N>
  consteval FeatureName(const char (&s)[N]) {  // NOLINT(google-explicit-constructor)
    static_assert(N >= 2 && N - 1 <= max_length, "a feature name has 1 to 31 characters");
    for (std::size_t i = 0; i + 1 < N; ++i) {
      chars_[i] = s[i];
    }
    size_ = static_cast<std::uint8_t>(N - 1);
  }

  /// \brief From any string.
  /// \param[in] s the name
  /// \return the name, or `invalid_argument` when it is empty or longer than `max_length`
  static Expected<FeatureName> make(std::string_view s) {
    if (s.empty() || s.size() > max_length) {
      return make_error(Errc::invalid_argument, "feature name '" + std::string(s) + "' has " +
                                                    std::to_string(s.size()) +
                                                    " characters; use 1 to 31");
    }
    FeatureName n;
    for (std::size_t i = 0; i < s.size(); ++i) {
      n.chars_[i] = s[i];
    }
    n.size_ = static_cast<std::uint8_t>(s.size());
    return n;
  }

  /// \brief The name's characters.
  [[nodiscard]] constexpr std::string_view view() const noexcept { return {chars_.data(), size_}; }

 private:
  std::array<char, max_length + 1> chars_{};
  std::uint8_t size_ = 0;
};

/// \brief The provenance of one fused measurement, kept to refuse fusing it twice.
struct MeasurementTag {
  Source source = Source::operator_input;  ///< where it came from
  double time = 0.0;                       ///< its time stamp [s]
  std::uint64_t id = 0;                    ///< its id (`FuseOptions::id`), 0 when none
  std::uint64_t fingerprint = 0;           ///< hash of its value and covariance as given
};

/// \brief A named feature with its provenance.
struct FeatureRecord {
  /// Number of recent measurements remembered per feature for duplicate detection.
  static constexpr std::size_t history_length = 16;

  FeatureName name;                        ///< unique within the model
  Feature feature;                         ///< value and covariance
  Source source = Source::operator_input;  ///< source of the most recent measurement
  std::uint8_t sources = 0;                ///< bitwise OR of every `Source` that contributed
  double time = 0.0;                       ///< time stamp of the most recent measurement [s]
  int measurements = 0;                    ///< measurements fused so far (1 after `add`)
  /// Tags of the last `history_length` measurements (ring buffer; `history_size` valid).
  std::array<MeasurementTag, history_length> history{};
  std::size_t history_size = 0;  ///< number of valid entries in `history`
  std::size_t history_next = 0;  ///< where the next tag is written

  /// \brief Remembers a fused measurement.
  /// \param[in] tag its provenance
  void remember(const MeasurementTag& tag) noexcept {
    history[history_next] = tag;
    history_next = (history_next + 1) % history_length;
    history_size = history_size < history_length ? history_size + 1 : history_length;
  }

  /// \brief True when `tag` names a measurement remembered: the same non-zero id, or (without
  /// an id) the same source and time stamp, or the same fingerprint.
  /// \param[in] tag the candidate's provenance
  [[nodiscard]] bool seen(const MeasurementTag& tag) const noexcept {
    for (std::size_t i = 0; i < history_size; ++i) {
      const MeasurementTag& h = history[i];
      const bool same_id = tag.id != 0 && h.id == tag.id;
      const bool same_stamp = tag.id == 0 && h.source == tag.source && h.time == tag.time;
      if (same_id || same_stamp || h.fingerprint == tag.fingerprint) {
        return true;
      }
    }
    return false;
  }

  /// \brief True when a measurement from `s` has contributed.
  [[nodiscard]] bool has_source(Source s) const noexcept {
    return (sources & static_cast<std::uint8_t>(s)) != 0;
  }

  /// \brief The feature's kind (the variant's alternatives are in `FeatureKind` order).
  [[nodiscard]] FeatureKind kind() const noexcept {
    return static_cast<FeatureKind>(feature.index());
  }
};

/// \brief Outcome of `WorldModel::fuse` / `replace`.
enum class FuseStatus : std::uint8_t {
  fused,           ///< done
  not_found,       ///< no feature of that name
  wrong_kind,      ///< the feature of that name has another kind
  invalid_value,   ///< NaN/Inf, zero direction, radius ≤ 0, or a non-rotation
  bad_covariance,  ///< a covariance (or the fused information) is not positive definite
  incompatible,    ///< directions more than 60 degrees apart, or curves of different order
  /// NIS above the χ² gate: the measurement contradicts the estimate (an outlier, a wrong
  /// association, or an optimistic covariance); not fused unless `FuseOptions::force`
  rejected_inconsistent,
  /// the same measurement (id, source and time stamp, identical values) was fused already, or it
  /// is the estimate itself; fusing it again would count the same evidence twice
  rejected_duplicate,
};

/// \brief Short name of a fuse status, for messages and logs.
constexpr std::string_view to_string(FuseStatus s) noexcept {
  switch (s) {
    case FuseStatus::fused:
      return "fused";
    case FuseStatus::not_found:
      return "not_found";
    case FuseStatus::wrong_kind:
      return "wrong_kind";
    case FuseStatus::invalid_value:
      return "invalid_value";
    case FuseStatus::bad_covariance:
      return "bad_covariance";
    case FuseStatus::incompatible:
      return "incompatible";
    case FuseStatus::rejected_inconsistent:
      return "rejected_inconsistent";
    case FuseStatus::rejected_duplicate:
      return "rejected_duplicate";
  }
  return "unknown";
}

/// \brief Options of one `WorldModel::fuse`.
struct FuseOptions {
  /// Fuse even when the NIS exceeds the gate (the caller insists the measurement is right and
  /// the covariances are honest); the result is `fused` with the NIS reported. Duplicates are
  /// still refused.
  bool force = false;
  /// Identifies the measurement (e.g. a touch's sequence number); 0 = none. With an id the
  /// duplicate check compares ids instead of source and time stamp.
  std::uint64_t id = 0;
};

/// \brief What `fuse` did: a status and the innovation's squared Mahalanobis distance.
struct FuseResult {
  FuseStatus status =
      FuseStatus::not_found;  ///< `fused` on success; the feature is unchanged otherwise
  /// `zᵀ (Σ_est + R)⁻¹ z`, χ²-distributed with `dof` degrees of freedom when both inputs are
  /// right; set when fused or `rejected_inconsistent`, 0 otherwise.
  double nis = 0.0;
  /// The χ² quantile `nis` was compared with (infinity when the gate is off); 0 when not reached.
  double gate = 0.0;

  /// \brief True when fused.
  [[nodiscard]] bool ok() const noexcept { return status == FuseStatus::fused; }
};

namespace detail {

// J = ∂ to.local(from.retract(offset + ε)) / ∂ε at ε = 0, by central differences.
template <class F>
typename F::Covariance chart_jacobian(const F& from,
                                      const F& to,
                                      const typename F::Tangent& offset) noexcept {
  constexpr double h = 1e-6;
  typename F::Covariance J;
  for (Eigen::Index i = 0; i < F::dof; ++i) {
    typename F::Tangent e = offset;
    e(i) += h;
    const typename F::Tangent plus = to.local(from.retract(e));
    e(i) -= 2.0 * h;
    J.col(i) = (plus - to.local(from.retract(e))) / (2.0 * h);
  }
  return J;
}

// Information-form fusion at the estimate's chart origin: prior (0, P), measurement (z, R).
// Writes the step and the fused covariance; false when a matrix is not positive definite.
template <class Vec, class Mat>
FuseStatus fuse_information(
    const Mat& P, const Mat& R, const Vec& z, Vec& delta, Mat& P_post, double& nis) noexcept {
  const Eigen::Index n = z.size();
  const Eigen::LLT<Mat> llt_p(P);
  const Eigen::LLT<Mat> llt_r(R);
  if (llt_p.info() != Eigen::Success || llt_r.info() != Eigen::Success) {
    return FuseStatus::bad_covariance;
  }
  const Mat I = Mat::Identity(n, n);
  const Mat Y_r = llt_r.solve(I);
  const Mat Y = llt_p.solve(I) + Y_r;
  const Eigen::LLT<Mat> llt_y(Y);
  if (llt_y.info() != Eigen::Success) {
    return FuseStatus::bad_covariance;
  }
  delta = llt_y.solve(Y_r * z);
  P_post = llt_y.solve(I);
  P_post = (0.5 * (P_post + P_post.transpose())).eval();
  const Eigen::LLT<Mat> llt_s(P + R);
  nis = z.dot(llt_s.solve(z));
  if (!delta.allFinite() || !P_post.allFinite() || !std::isfinite(nis)) {
    return FuseStatus::bad_covariance;
  }
  return FuseStatus::fused;
}

template <class F>
bool covariance_ok(const F& f) noexcept {
  using C = typename F::Covariance;
  if (!f.covariance.allFinite() ||
      !(f.covariance - f.covariance.transpose()).isZero(1e-9 * (1.0 + f.covariance.norm()))) {
    return false;
  }
  return Eigen::LLT<C>(f.covariance).info() == Eigen::Success;
}

// FNV-1a hash of the value and covariance exactly as given (bit patterns of the doubles).
template <class F>
std::uint64_t fingerprint(const F& f) noexcept {
  std::uint64_t h = 14695981039346656037ULL;
  auto mix = [&h](double v) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) {
      h ^= (bits >> (8 * i)) & 0xffU;
      h *= 1099511628211ULL;
    }
  };
  auto mix_all = [&mix](const auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      mix(m.data()[i]);
    }
  };
  mix(static_cast<double>(F::kind));
  if constexpr (std::is_same_v<F, PointFeature>) {
    mix_all(f.position);
  } else if constexpr (std::is_same_v<F, PlaneFeature>) {
    mix_all(f.normal);
    mix(f.offset);
  } else if constexpr (std::is_same_v<F, LineFeature>) {
    mix_all(f.point);
    mix_all(f.direction);
  } else if constexpr (std::is_same_v<F, CircleFeature>) {
    mix_all(f.centre);
    mix(f.radius);
    mix_all(f.axis);
  } else if constexpr (std::is_same_v<F, FrameFeature>) {
    mix_all(f.T_world_frame.matrix());
  } else {
    mix_all(f.coefficients);
    mix(f.x_offset);
    mix(f.x_scale);
  }
  mix_all(f.covariance);
  return h;
}

// True when m is the estimate e itself (to rounding): the same value and covariance.
template <class F>
bool same_as_estimate(const F& e, const F& m) noexcept {
  if constexpr (std::is_same_v<F, CurveFeature>) {
    if (!e.compatible(m)) {
      return false;
    }
    const double scale = 1.0 + e.coefficients.norm();
    if ((m.coefficients - e.coefficients).norm() > 1e-12 * scale) {
      return false;
    }
  } else {
    F n = m;
    if (!n.normalise() || !e.compatible(n)) {
      return false;
    }
    if (e.local(n).norm() > 1e-12) {
      return false;
    }
  }
  return (m.covariance - e.covariance).norm() <= 1e-9 * e.covariance.norm();
}

// Fuses measurement m (value and covariance in its own chart) into estimate e.
template <class F>
FuseStatus fuse_feature(F& e, F m, double& nis) noexcept {
  if (!m.normalise()) {
    return FuseStatus::invalid_value;
  }
  if (!e.compatible(m)) {
    return FuseStatus::incompatible;
  }
  if (!covariance_ok(m)) {
    return FuseStatus::bad_covariance;
  }
  using C = typename F::Covariance;
  if constexpr (std::is_same_v<F, CurveFeature>) {
    C P_post;
    CurveFeature::Coefficients delta;
    const CurveFeature::Coefficients z = m.coefficients - e.coefficients;
    const FuseStatus s = fuse_information(e.covariance, m.covariance, z, delta, P_post, nis);
    if (s == FuseStatus::fused) {
      e.coefficients += delta;
      e.covariance = P_post;
    }
    return s;
  } else {
    using T = typename F::Tangent;
    const T z = e.local(m);
    const C J = chart_jacobian(m, e, T::Zero());
    const C R = J * m.covariance * J.transpose();
    T delta;
    C P_post;
    const FuseStatus s = fuse_information(e.covariance, C((0.5 * (R + R.transpose())).eval()), z,
                                          delta, P_post, nis);
    if (s != FuseStatus::fused) {
      return s;
    }
    F post = e.retract(delta);
    const C G = chart_jacobian(e, post, delta);
    post.covariance = G * P_post * G.transpose();
    post.covariance = (0.5 * (post.covariance + post.covariance.transpose())).eval();
    if (!post.normalise()) {
      return FuseStatus::invalid_value;
    }
    e = post;
    return FuseStatus::fused;
  }
}

}  // namespace detail

/// \brief Named features of the world with covariance, provenance and time; a vision prior is
/// refined by touches through `fuse`.
///
/// Capacity is fixed at construction: `add` (set-up) stores a new feature and may allocate;
/// `fuse` and `replace` on an existing one never allocate. Names are looked up by linear search
/// over at most `capacity()` records, each compared in place.
///
/// Typical use (the cabinet, thesis section 6.2.2): `add("door_face", vision_plane,
/// Source::vision, t0)`, then after touching the face `fuse("door_face", touch_plane,
/// Source::touch, t1)`; `get<PlaneFeature>("door_face")` returns the fused value.
class WorldModel {
 public:
  /// \brief An empty model that can hold `capacity` features.
  /// \param[in] capacity largest number of features (default 64)
  explicit WorldModel(std::size_t capacity = 64) : capacity_(capacity) {
    records_.reserve(capacity);
    set_thresholds(default_gate_probability);
  }

  /// Default probability of the consistency gate: a right measurement passes with 0.997 (the
  /// 3-sigma rate, as the rest of the library's consistency checks); one 10 sigma off in one
  /// component (NIS 100) is refused for every dimension up to 10 (χ²(0.997, 10) = 26.6).
  static constexpr double default_gate_probability = 0.997;

  /// \brief Sets the probability of the consistency gate: `fuse` refuses an innovation whose NIS
  /// exceeds the χ² quantile of the feature's dimension at this probability. Set-up code.
  /// \param[in] probability 0 < p < 1, or exactly 1 to turn the gate off
  /// \return ok, or `invalid_argument` naming the value
  Status set_gate_probability(double probability) {
    if (!(probability > 0.0 && probability <= 1.0)) {
      return make_error(Errc::invalid_argument,
                        "WorldModel::set_gate_probability: " + detail::world_number(probability) +
                            " is not in (0, 1]; 1 turns the gate off");
    }
    set_thresholds(probability);
    return {};
  }

  /// \brief The gate's probability (1 when off).
  [[nodiscard]] double gate_probability() const noexcept { return gate_probability_; }

  /// \brief The gate's threshold on the NIS for a feature of `dof` chart dimensions.
  /// \param[in] dof chart dimension, 1 to `CurveFeature::max_coefficients`
  /// \return the χ² quantile, infinity when the gate is off, NaN for another `dof`
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] double gate_threshold(int dof) const noexcept {
    if (dof < 1 || dof > CurveFeature::max_coefficients) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    return gate_thresholds_[static_cast<std::size_t>(dof)];
  }

  /// \brief Adds a new feature as its first measurement (e.g. a vision prior). Set-up code.
  /// \param[in] name    unique name, 1 to 31 characters
  /// \param[in] feature value and covariance (directions are normalised)
  /// \param[in] source  where it came from
  /// \param[in] time    time stamp of the measurement [s]
  /// \return ok, or an error: `invalid_argument` for a bad or duplicate name or a non-finite
  ///   time or an invalid value (NaN/Inf, zero direction, radius <= 0, non-rotation, curve
  ///   covariance of the wrong size); `out_of_range` when the model is full; `ill_conditioned`
  ///   when the covariance is not symmetric positive definite.
  template <class F>
  Status add(std::string_view name, const F& feature, Source source, double time) {
    auto n = FeatureName::make(name);
    if (!n) {
      return Error{n.error().code, "WorldModel::add: " + n.error().message};
    }
    if (find_record(name) != nullptr) {
      return make_error(Errc::invalid_argument, "WorldModel::add: a feature named '" +
                                                    std::string(name) +
                                                    "' exists already; use fuse or replace");
    }
    if (records_.size() >= capacity_) {
      return make_error(Errc::out_of_range, "WorldModel::add: the model is full (capacity " +
                                                std::to_string(capacity_) +
                                                "); construct it with a larger capacity");
    }
    if (!std::isfinite(time)) {
      return make_error(Errc::invalid_argument, "WorldModel::add: time stamp is not finite");
    }
    F f = feature;
    if (!f.normalise()) {
      return make_error(Errc::invalid_argument,
                        "WorldModel::add: '" + std::string(name) +
                            "' has a NaN/Inf value, a zero direction, a radius <= 0, a "
                            "non-rotation or a covariance of the wrong size");
    }
    if (!detail::covariance_ok(f)) {
      return make_error(Errc::ill_conditioned, "WorldModel::add: the covariance of '" +
                                                   std::string(name) +
                                                   "' is not symmetric positive definite");
    }
    const auto s = static_cast<std::uint8_t>(source);
    records_.push_back(FeatureRecord{*n, Feature{f}, source, s, time, 1});
    records_.back().remember(MeasurementTag{source, time, 0, detail::fingerprint(feature)});
    return {};
  }

  /// \brief Fuses a measurement into an existing feature by their covariances (information
  /// form, see the file comment) and records its source and time.
  /// \param[in] name        name of an existing feature of the same kind
  /// \param[in] measurement value and covariance in its own chart
  /// \param[in] source      where the measurement came from
  /// \param[in] time        its time stamp [s]
  /// \return `fused` and the innovation's NIS, or a failure status with the feature unchanged;
  ///   `rejected_inconsistent` (NIS above the gate) and `rejected_duplicate` (fused already, or the
  ///   estimate itself) as described in the file comment
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  FuseResult fuse(std::string_view name,
                  const F& measurement,
                  Source source,
                  double time) noexcept {
    return fuse(name, measurement, source, time, FuseOptions{});
  }

  /// \brief As the other `fuse`, with an id for the duplicate check and the choice to fuse a
  /// measurement that fails the gate.
  /// \param[in] name        name of an existing feature of the same kind
  /// \param[in] measurement value and covariance in its own chart, independent of what was fused
  /// \param[in] source      where the measurement came from
  /// \param[in] time        its time stamp [s]
  /// \param[in] options     `force` to fuse despite the gate, `id` to identify the measurement
  /// \return as the other `fuse`; with `force`, `fused` despite an NIS above `gate`
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  FuseResult fuse(std::string_view name,
                  const F& measurement,
                  Source source,
                  double time,
                  const FuseOptions& options) noexcept {
    FuseResult r;
    FeatureRecord* rec = find_mutable(name);
    if (rec == nullptr) {
      r.status = FuseStatus::not_found;
      return r;
    }
    F* est = std::get_if<F>(&rec->feature);
    if (est == nullptr) {
      r.status = FuseStatus::wrong_kind;
      return r;
    }
    if (!std::isfinite(time)) {
      r.status = FuseStatus::invalid_value;
      return r;
    }
    F candidate = *est;
    double nis = 0.0;
    r.status = detail::fuse_feature(candidate, measurement, nis);
    if (r.status != FuseStatus::fused) {
      return r;
    }
    const MeasurementTag tag{source, time, options.id, detail::fingerprint(measurement)};
    if (rec->seen(tag) || detail::same_as_estimate(*est, measurement)) {
      r.status = FuseStatus::rejected_duplicate;
      return r;
    }
    r.nis = nis;
    r.gate = gate_threshold(static_cast<int>(est->covariance.rows()));
    if (!(nis <= r.gate) && !options.force) {
      r.status = FuseStatus::rejected_inconsistent;
      return r;
    }
    *est = candidate;
    stamp(*rec, source, time);
    rec->remember(tag);
    return r;
  }

  /// \brief Overwrites an existing feature with a new value (e.g. an operator's correction),
  /// discarding what was fused before; its provenance is kept and this source added. The
  /// duplicate history restarts with this value (earlier measurements no longer count in it).
  /// \param[in] name    name of an existing feature of the same kind
  /// \param[in] feature new value and covariance
  /// \param[in] source  where it came from
  /// \param[in] time    its time stamp [s]
  /// \return `fused` on success, or a failure status with the feature unchanged
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  FuseResult replace(std::string_view name, const F& feature, Source source, double time) noexcept {
    FuseResult r;
    FeatureRecord* rec = find_mutable(name);
    if (rec == nullptr) {
      r.status = FuseStatus::not_found;
      return r;
    }
    F* est = std::get_if<F>(&rec->feature);
    if (est == nullptr) {
      r.status = FuseStatus::wrong_kind;
      return r;
    }
    F f = feature;
    if (!f.normalise() || !std::isfinite(time)) {
      r.status = FuseStatus::invalid_value;
      return r;
    }
    if (!detail::covariance_ok(f)) {
      r.status = FuseStatus::bad_covariance;
      return r;
    }
    *est = f;
    stamp(*rec, source, time);
    rec->history_size = 0;
    rec->history_next = 0;
    rec->remember(MeasurementTag{source, time, 0, detail::fingerprint(feature)});
    r.status = FuseStatus::fused;
    return r;
  }

  /// \brief The feature of that name and kind, or null.
  /// \param[in] name the feature's name
  /// \return a pointer into the model (valid while the model lives and is not moved), or null when
  /// there
  ///   is no feature of that name or it has another kind
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  [[nodiscard]] const F* find(std::string_view name) const noexcept {
    const FeatureRecord* rec = find_record(name);
    return rec == nullptr ? nullptr : std::get_if<F>(&rec->feature);
  }

  /// \brief The record (feature and provenance) of that name, or null.
  /// \param[in] name the feature's name
  /// \return a pointer into the model (valid while the model lives and is not moved), or null
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] const FeatureRecord* find_record(std::string_view name) const noexcept {
    for (const FeatureRecord& r : records_) {
      if (r.name.view() == name) {
        return &r;
      }
    }
    return nullptr;
  }

  /// \brief A copy of the feature of that name and kind.
  /// \param[in] name the feature's name
  /// \return the feature, or an error: `invalid_argument` naming the missing feature and the
  ///   names held, or naming the kind it has instead
  template <class F>
  [[nodiscard]] Expected<F> get(std::string_view name) const {
    auto rec = record(name);
    if (!rec) {
      return rec.error();
    }
    const F* f = std::get_if<F>(&rec->feature);
    if (f == nullptr) {
      return make_error(Errc::invalid_argument, "WorldModel::get: '" + std::string(name) +
                                                    "' is a " +
                                                    std::string(to_string(rec->kind())) +
                                                    ", not a " + std::string(to_string(F::kind)));
    }
    return *f;
  }

  /// \brief A copy of the record (feature and provenance) of that name.
  /// \param[in] name the feature's name
  /// \return the record, or `invalid_argument` naming the missing feature and the names held
  [[nodiscard]] Expected<FeatureRecord> record(std::string_view name) const {
    const FeatureRecord* rec = find_record(name);
    if (rec == nullptr) {
      std::string held;
      for (const FeatureRecord& r : records_) {
        held += held.empty() ? "" : ", ";
        held += r.name.view();
      }
      return make_error(Errc::invalid_argument, "WorldModel: no feature named '" +
                                                    std::string(name) + "' (the model holds " +
                                                    (held.empty() ? std::string("none") : held) +
                                                    ")");
    }
    return *rec;
  }

  /// \brief True when a feature of that name exists.
  /// \param[in] name the feature's name
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool contains(std::string_view name) const noexcept {
    return find_record(name) != nullptr;
  }

  /// \brief Number of features held.
  [[nodiscard]] std::size_t size() const noexcept { return records_.size(); }

  /// \brief Largest number of features.
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }

  /// \brief All records, in the order they were added.
  [[nodiscard]] const std::vector<FeatureRecord>& records() const noexcept { return records_; }

 private:
  FeatureRecord* find_mutable(std::string_view name) noexcept {
    for (FeatureRecord& r : records_) {
      if (r.name.view() == name) {
        return &r;
      }
    }
    return nullptr;
  }

  static void stamp(FeatureRecord& rec, Source source, double time) noexcept {
    rec.source = source;
    rec.sources = static_cast<std::uint8_t>(rec.sources | static_cast<std::uint8_t>(source));
    rec.time = time;
    ++rec.measurements;
  }

  void set_thresholds(double probability) noexcept {
    gate_probability_ = probability;
    gate_thresholds_[0] = 0.0;
    for (std::size_t k = 1; k < gate_thresholds_.size(); ++k) {
      gate_thresholds_[k] = probability < 1.0
                                ? chi_square_quantile(probability, static_cast<int>(k))
                                : std::numeric_limits<double>::infinity();
    }
  }

  std::size_t capacity_;
  std::vector<FeatureRecord> records_;
  double gate_probability_ = default_gate_probability;
  std::array<double, CurveFeature::max_coefficients + 1> gate_thresholds_{};
};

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
