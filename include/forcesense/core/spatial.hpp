/// \file
/// \brief Wrenches, twists, and how they change frame.
///
/// Notation (documented once for the whole library): `T_a_b` is the pose of frame b expressed in
/// frame a, so `p_a = T_a_b * p_b` and `T_a_c = T_a_b * T_b_c`; `R_a_b` is its rotation and
/// `p_a_b` its translation (the origin of b in a). A `Wrench` expressed in frame a holds the force
/// and the moment about a's origin, both in a's axes; a `Twist` expressed in frame a holds the
/// angular velocity and the linear velocity of the body point that coincides with a's origin.
///
/// Six-vector orderings are always explicit: `_fn` is [force; torque] (ROS, KDL), `_nf` is
/// [torque; force] (the thesis' spatial form); for twists `_vw` is [linear; angular] (ROS, KDL)
/// and `_wv` is [angular; linear].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/config.hpp>

namespace forcesense {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Isometry3 = Eigen::Isometry3d;

/// \brief The matrix `[v]×` with `skew(v) * x == v.cross(x)`.
inline Matrix3 skew(const Vector3& v) noexcept {
  Matrix3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// \brief A force and a moment, named; never a bare six-vector of unknown order.
struct Wrench {
  Vector3 force = Vector3::Zero();   ///< [N]
  Vector3 torque = Vector3::Zero();  ///< moment about the frame's origin [N·m]

  /// \brief The zero wrench.
  static Wrench Zero() noexcept { return {}; }

  /// \brief [force; torque], the ROS and KDL order.
  [[nodiscard]] Vector6 to_vector_fn() const noexcept {
    Vector6 v;
    v << force, torque;
    return v;
  }

  /// \brief [torque; force], the thesis' spatial order.
  [[nodiscard]] Vector6 to_vector_nf() const noexcept {
    Vector6 v;
    v << torque, force;
    return v;
  }

  /// \brief From [force; torque].
  static Wrench from_vector_fn(const Vector6& v) noexcept { return {v.head<3>(), v.tail<3>()}; }

  /// \brief From [torque; force].
  static Wrench from_vector_nf(const Vector6& v) noexcept { return {v.tail<3>(), v.head<3>()}; }

  /// \brief True when no component is NaN or Inf.
  [[nodiscard]] bool all_finite() const noexcept { return force.allFinite() && torque.allFinite(); }

  Wrench& operator+=(const Wrench& o) noexcept {
    force += o.force;
    torque += o.torque;
    return *this;
  }

  Wrench& operator-=(const Wrench& o) noexcept {
    force -= o.force;
    torque -= o.torque;
    return *this;
  }

  Wrench& operator*=(double s) noexcept {
    force *= s;
    torque *= s;
    return *this;
  }

  friend Wrench operator+(Wrench a, const Wrench& b) noexcept { return a += b; }

  friend Wrench operator-(Wrench a, const Wrench& b) noexcept { return a -= b; }

  friend Wrench operator-(const Wrench& a) noexcept { return {-a.force, -a.torque}; }

  friend Wrench operator*(Wrench a, double s) noexcept { return a *= s; }

  friend Wrench operator*(double s, Wrench a) noexcept { return a *= s; }
};

/// \brief A linear and an angular velocity, named.
struct Twist {
  Vector3 linear = Vector3::Zero();   ///< velocity of the point at the frame's origin [m/s]
  Vector3 angular = Vector3::Zero();  ///< [rad/s]

  /// \brief The zero twist.
  static Twist Zero() noexcept { return {}; }

  /// \brief [linear; angular], the ROS and KDL order.
  [[nodiscard]] Vector6 to_vector_vw() const noexcept {
    Vector6 v;
    v << linear, angular;
    return v;
  }

  /// \brief [angular; linear].
  [[nodiscard]] Vector6 to_vector_wv() const noexcept {
    Vector6 v;
    v << angular, linear;
    return v;
  }

  /// \brief From [linear; angular].
  static Twist from_vector_vw(const Vector6& v) noexcept { return {v.head<3>(), v.tail<3>()}; }

  /// \brief From [angular; linear].
  static Twist from_vector_wv(const Vector6& v) noexcept { return {v.tail<3>(), v.head<3>()}; }

  /// \brief True when no component is NaN or Inf.
  [[nodiscard]] bool all_finite() const noexcept {
    return linear.allFinite() && angular.allFinite();
  }
};

/// \brief Instantaneous power of a twist against a wrench, both in the same frame [W].
/// Invariant under a change of frame (the reason the transforms below are what they are).
inline double power(const Twist& t, const Wrench& w) noexcept {
  return t.linear.dot(w.force) + t.angular.dot(w.torque);
}

/// \brief Re-expresses a wrench given in frame b in frame a, moving the moment to a's origin:
/// `f_a = R_a_b f_b`, `n_a = R_a_b n_b + p_a_b × f_a`.
/// \param[in] T_a_b pose of frame b in frame a
/// \param[in] w_b   wrench in frame b (moment about b's origin) [N, N·m]
/// \return the same wrench in frame a (moment about a's origin) [N, N·m]
/// \note Real-time: noexcept, no allocation.
inline Wrench transform_wrench(const Isometry3& T_a_b, const Wrench& w_b) noexcept {
  const Vector3 f_a = T_a_b.linear() * w_b.force;
  return {f_a, T_a_b.linear() * w_b.torque + T_a_b.translation().cross(f_a)};
}

/// \brief Re-expresses a twist given in frame b in frame a, with the linear velocity taken at a's
/// origin: `w_a = R_a_b w_b`, `v_a = R_a_b v_b + p_a_b × w_a`.
/// \param[in] T_a_b pose of frame b in frame a
/// \param[in] t_b   twist in frame b [m/s, rad/s]
/// \return the same rigid-body motion in frame a [m/s, rad/s]
/// \note Real-time: noexcept, no allocation.
inline Twist transform_twist(const Isometry3& T_a_b, const Twist& t_b) noexcept {
  const Vector3 w_a = T_a_b.linear() * t_b.angular;
  return {T_a_b.linear() * t_b.linear + T_a_b.translation().cross(w_a), w_a};
}

/// \brief 6x6 matrix `X` with `transform_wrench(T_a_b, w).to_vector_fn() == X * w.to_vector_fn()`:
/// `[R 0; [p]×R R]`.
inline Matrix6 wrench_adjoint_fn(const Isometry3& T_a_b) noexcept {
  const Matrix3 R = T_a_b.linear();
  Matrix6 X;
  X << R, Matrix3::Zero(), skew(T_a_b.translation()) * R, R;
  return X;
}

/// \brief 6x6 matrix `X` with `transform_wrench(T_a_b, w).to_vector_nf() == X * w.to_vector_nf()`:
/// `[R [p]×R; 0 R]`, the thesis' spatial force transform.
inline Matrix6 wrench_adjoint_nf(const Isometry3& T_a_b) noexcept {
  const Matrix3 R = T_a_b.linear();
  Matrix6 X;
  X << R, skew(T_a_b.translation()) * R, Matrix3::Zero(), R;
  return X;
}

/// \brief 6x6 matrix `X` with `transform_twist(T_a_b, t).to_vector_vw() == X * t.to_vector_vw()`:
/// `[R [p]×R; 0 R]`.
inline Matrix6 twist_adjoint_vw(const Isometry3& T_a_b) noexcept {
  const Matrix3 R = T_a_b.linear();
  Matrix6 X;
  X << R, skew(T_a_b.translation()) * R, Matrix3::Zero(), R;
  return X;
}

/// \brief 6x6 matrix `X` with `transform_twist(T_a_b, t).to_vector_wv() == X * t.to_vector_wv()`:
/// `[R 0; [p]×R R]`.
inline Matrix6 twist_adjoint_wv(const Isometry3& T_a_b) noexcept {
  const Matrix3 R = T_a_b.linear();
  Matrix6 X;
  X << R, Matrix3::Zero(), skew(T_a_b.translation()) * R, R;
  return X;
}

}  // namespace forcesense
