/// \file
/// \brief Minimal always-inlined 3- and 4-vectors on raw doubles for the chain kernels.
///
/// Why not Eigen here: in the unrolled per-link loops the callers grow large, and GCC at -O2 then
/// stops inlining Eigen's small fixed-size functions (EIGEN_STRONG_INLINE is a plain `inline` on
/// GCC), leaving every cross product and assignment as a call. These helpers are forced inline.
/// They read and write Eigen's storage directly: an Isometry3's 4x4 matrix is column-major, column
/// j at data()[4j .. 4j+3] (rotation columns end in 0, the translation column in 1).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include <forcesense/detail/chain/unroll.hpp>

namespace forcesense::detail {

struct V3 {
  double x;
  double y;
  double z;
};

FORCESENSE_DETAIL_INLINE inline V3 load3(const double* p) noexcept {
  return {p[0], p[1], p[2]};
}

FORCESENSE_DETAIL_INLINE inline void store3(const V3& v, double* p) noexcept {
  p[0] = v.x;
  p[1] = v.y;
  p[2] = v.z;
}

FORCESENSE_DETAIL_INLINE inline V3 operator+(const V3& a, const V3& b) noexcept {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}

FORCESENSE_DETAIL_INLINE inline V3 operator-(const V3& a, const V3& b) noexcept {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}

FORCESENSE_DETAIL_INLINE inline V3 operator-(const V3& a) noexcept {
  return {-a.x, -a.y, -a.z};
}

FORCESENSE_DETAIL_INLINE inline V3 operator*(double s, const V3& a) noexcept {
  return {s * a.x, s * a.y, s * a.z};
}

FORCESENSE_DETAIL_INLINE inline V3& operator+=(V3& a, const V3& b) noexcept {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}

FORCESENSE_DETAIL_INLINE inline double dot(const V3& a, const V3& b) noexcept {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

FORCESENSE_DETAIL_INLINE inline V3 cross(const V3& a, const V3& b) noexcept {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// k x for a factor k that is a compile-time constant of the description (a D-H length, a CoG
/// coordinate): an exact zero k drops the product once inlined (the compiler may not fold 0 * x
/// itself, as 0 * Inf is NaN). Inputs are finite here, checked by every kernel beforehand.
FORCESENSE_DETAIL_INLINE inline double cmul(double k, double x) noexcept {
  return k == 0.0 ? 0.0 : k * x;
}

/// a x k for a constant k (see `cmul`): the terms of zero components of k vanish.
FORCESENSE_DETAIL_INLINE inline V3 cross_const(const V3& a, const V3& k) noexcept {
  return {cmul(k.z, a.y) - cmul(k.y, a.z), cmul(k.x, a.z) - cmul(k.z, a.x),
          cmul(k.y, a.x) - cmul(k.x, a.y)};
}

/// k x b for a constant k (see `cmul`).
FORCESENSE_DETAIL_INLINE inline V3 const_cross(const V3& k, const V3& b) noexcept {
  return {cmul(k.y, b.z) - cmul(k.z, b.y), cmul(k.z, b.x) - cmul(k.x, b.z),
          cmul(k.x, b.y) - cmul(k.y, b.x)};
}

/// Column j (0..3) of a column-major 4x4.
FORCESENSE_DETAIL_INLINE inline V3 col3(const double* m4, int j) noexcept {
  return load3(m4 + 4 * j);
}

/// 3x3 (upper-left of a column-major 4x4) times v.
FORCESENSE_DETAIL_INLINE inline V3 rotate(const double* m4, const V3& v) noexcept {
  return v.x * col3(m4, 0) + v.y * col3(m4, 1) + v.z * col3(m4, 2);
}

/// 3x3 transposed (upper-left of a column-major 4x4) times v.
FORCESENSE_DETAIL_INLINE inline V3 rotate_transpose(const double* m4, const V3& v) noexcept {
  return {dot(col3(m4, 0), v), dot(col3(m4, 1), v), dot(col3(m4, 2), v)};
}

/// A read-only view of a rigid frame stored as an Isometry3's column-major 4x4 (`m4`): the axes
/// of the frame and its origin in the parent frame, and the rotation applied to vectors.
struct FrameView {
  const double* m4;

  FORCESENSE_DETAIL_INLINE V3 x() const noexcept { return col3(m4, 0); }

  FORCESENSE_DETAIL_INLINE V3 y() const noexcept { return col3(m4, 1); }

  /// The frame's z axis: a D-H joint's axis.
  FORCESENSE_DETAIL_INLINE V3 z() const noexcept { return col3(m4, 2); }

  /// The frame's origin: a point on a D-H joint's axis.
  FORCESENSE_DETAIL_INLINE V3 origin() const noexcept { return col3(m4, 3); }

  /// v given in the frame, expressed in the parent: R v.
  FORCESENSE_DETAIL_INLINE V3 rotate(const V3& v) const noexcept { return detail::rotate(m4, v); }

  /// v given in the parent, expressed in the frame: R^T v.
  FORCESENSE_DETAIL_INLINE V3 unrotate(const V3& v) const noexcept {
    return rotate_transpose(m4, v);
  }

  /// The point p given in the frame, in the parent: o + R p.
  FORCESENSE_DETAIL_INLINE V3 point(const V3& p) const noexcept { return origin() + rotate(p); }
};

/// S v for the symmetric 3x3 S = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]] stored as
/// (xx, yy, zz, xy, xz, yz), the order of `LinkMass::inertia`.
FORCESENSE_DETAIL_INLINE inline V3 sym_mul(const std::array<double, 6>& S, const V3& v) noexcept {
  return {S[0] * v.x + S[3] * v.y + S[4] * v.z, S[3] * v.x + S[1] * v.y + S[5] * v.z,
          S[4] * v.x + S[5] * v.y + S[2] * v.z};
}

/// Writes quiet NaN to the n values at p (the fail-safe fill of every chain kernel's outputs).
FORCESENSE_DETAIL_INLINE inline void fill_nan(double* p, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = std::numeric_limits<double>::quiet_NaN();
  }
}

/// A whole 4x4 column; element-wise loops the SLP vectoriser pairs into SSE2 operations.
struct V4 {
  double v[4];
};

FORCESENSE_DETAIL_INLINE inline V4 load4(const double* p) noexcept {
  return {{p[0], p[1], p[2], p[3]}};
}

FORCESENSE_DETAIL_INLINE inline void store4(const V4& a, double* p) noexcept {
  for (std::size_t i = 0; i < 4; ++i) {
    p[i] = a.v[i];
  }
}

FORCESENSE_DETAIL_INLINE inline V4 operator+(const V4& a, const V4& b) noexcept {
  V4 r;
  for (std::size_t i = 0; i < 4; ++i) {
    r.v[i] = a.v[i] + b.v[i];
  }
  return r;
}

FORCESENSE_DETAIL_INLINE inline V4 operator-(const V4& a, const V4& b) noexcept {
  V4 r;
  for (std::size_t i = 0; i < 4; ++i) {
    r.v[i] = a.v[i] - b.v[i];
  }
  return r;
}

FORCESENSE_DETAIL_INLINE inline V4 operator-(const V4& a) noexcept {
  V4 r;
  for (std::size_t i = 0; i < 4; ++i) {
    r.v[i] = -a.v[i];
  }
  return r;
}

FORCESENSE_DETAIL_INLINE inline V4 operator*(double s, const V4& a) noexcept {
  V4 r;
  for (std::size_t i = 0; i < 4; ++i) {
    r.v[i] = s * a.v[i];
  }
  return r;
}

/// True when all n values are finite (x - x is 0 exactly for finite x, NaN otherwise).
FORCESENSE_DETAIL_INLINE inline bool all_finite(const double* p, std::size_t n) noexcept {
  double acc = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    acc += p[i] - p[i];
  }
  return acc == 0.0;
}

}  // namespace forcesense::detail
