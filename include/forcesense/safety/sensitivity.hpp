/// \file
/// \brief Detectability: the largest contact force that might go undetected by a threshold test,
/// along one direction and over every direction (the thesis' Figure 6-19 method, generalised to
/// any sensor policy and made exact over the unit sphere) and a detectability map along the links;
/// safety/force_limits.hpp checks them against the ISO/TS 15066 body-region force limits.
///
/// Method. A force `f` [N, base axes] at a point shows in the measurement as `A f`, with `A` the
/// policy's `contact_map(state, body, p_body)`. A threshold test on component i fires once
/// `|(A f)_i| > thr_i`. Following the thesis, a force is taken as surely detected only when some
/// component sees `factor` times its threshold (the thesis uses twice the threshold: a force that
/// gives exactly the threshold may or may not fire, depending on noise and on the model error
/// already present in the residual). Along a unit direction u the largest force that might go
/// undetected is
///   F(u) = min_i factor * thr_i / |(A u)_i|   over the monitored components,
/// and the worst case over directions is the largest-norm point of the polytope
/// `{f : |(A f)_i| <= factor * thr_i for every monitored i}`, which lies on one of its vertices.
///
/// \code
///   const auto w = forcesense::worst_undetected_force(joints, state, forcesense::Chain<R>::flange,
///                                                     forcesense::Vector3::Zero(), thresholds);
///   if (!w.detectable) { std::puts(w.reason); }             // some direction gives no reading
///   else { std::printf("up to %.1f N may go unnoticed\n", w.force_n); }
///   const auto map = forcesense::detectability_map(joints, state, thresholds);   // setup
/// \endcode
/// Source: thesis section 6.3.3.2 and Figure 6-19 (shared/data/thesis/rrc_collision_demo.md,
/// "Sensitivity").
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief The largest force that might go undetected, for one direction or the worst one.
///
/// Invariant (fail-safe): `detectable` is true only when `force_n` is finite; when an input
/// holds NaN, `force_n` is NaN and `detectable` false, so the figure never reads as "small".
struct UndetectedForce {
  double force_n = std::numeric_limits<double>::quiet_NaN();  ///< largest force magnitude that
                                                              ///< might go undetected [N]; +Inf
                                                              ///< when undetectable, NaN on bad
                                                              ///< input
  Vector3 direction = Vector3::Constant(
      std::numeric_limits<double>::quiet_NaN());  ///< unit
                                                  ///< direction it is for [base axes]; for an
                                                  ///< undetectable result, a direction that gives
                                                  ///< no reading
  int component = -1;       ///< the limiting measurement component (index); -1 if none
  bool detectable = false;  ///< false when some direction gives no reading, or on bad input
  const char* reason = "not computed";  ///< why not detectable (a string literal); "" when it is
};

namespace detail {

/// Relative size below which a row's reading of a unit direction counts as zero (rounding in
/// the contact map: a joint whose axis passes through the point reads ~1e-17 m, not 0).
inline constexpr double sensitivity_zero = 1e-12;

inline UndetectedForce undetected_nan(const char* reason) noexcept {
  UndetectedForce r;
  r.reason = reason;
  return r;
}

/// Checks map, thresholds and factor; returns a non-null reason when they are unusable.
template <int N>
const char* sensitivity_input_error(const Eigen::Matrix<double, N, 3>& map,
                                    const Eigen::Matrix<double, N, 1>& threshold,
                                    double factor) noexcept {
  if (map.hasNaN() || !map.allFinite()) {
    return "the contact map holds NaN or Inf (invalid kinematics or point): not a number";
  }
  if (threshold.hasNaN()) {
    return "a threshold is NaN: not a number";
  }
  for (int i = 0; i < N; ++i) {
    if (!(threshold(i) > 0.0)) {
      return "a threshold is <= 0 (use +Inf for a component that is not monitored)";
    }
  }
  if (!std::isfinite(factor) || !(factor > 0.0)) {
    return "the factor must be finite and > 0 (the thesis uses 2)";
  }
  return nullptr;
}

/// A unit vector orthogonal to `a` (nonzero).
inline Vector3 any_orthogonal(const Vector3& a) noexcept {
  Vector3 e = Vector3::Zero();
  Eigen::Index k = 0;
  a.cwiseAbs().minCoeff(&k);
  e(k) = 1.0;
  return a.cross(e).normalized();
}

}  // namespace detail

/// \brief Largest force along one direction that might go undetected:
/// `F(u) = min_i factor * thr_i / |(A u)_i|` over the monitored components.
///
/// A component is monitored when its threshold is finite (> 0); +Inf means not monitored (the
/// K1207i's joint 7). A component whose reading of `u` is below 1e-12 of the map's largest
/// monitored row norm counts as not reading it.
/// \tparam N number of measurement components
/// \param[in] map       contact map `A` (N x 3) [policy units / N], from `contact_map`
/// \param[in] threshold per-component threshold [policy units], > 0; +Inf: not monitored
/// \param[in] u         direction of the force [base axes], nonzero (normalised here)
/// \param[in] factor    multiple of the threshold a reading must reach to count as surely
///                      detected, > 0. The thesis' 2 leaves room for noise and for model error
///                      already in the residual; pass 1 for the strict limit of the test itself
///                      (forces above it always fire on a noise-free residual, so 1 is the figure
///                      to compare with a detector that has been shown to have no residual error,
///                      or to check a threshold against a simulation)
/// \return `force_n` [N] and the limiting `component`; `direction` is `u` normalised.
///         `detectable` false with `force_n` +Inf when no monitored component reads `u`; NaN
///         `force_n` and `detectable` false when an input is NaN/Inf or out of its domain
/// \note Real-time: noexcept, no allocation.
template <int N>
[[nodiscard]] UndetectedForce undetected_force_along(const Eigen::Matrix<double, N, 3>& map,
                                                     const Eigen::Matrix<double, N, 1>& threshold,
                                                     const Vector3& u,
                                                     double factor = 2.0) noexcept {
  if (const char* bad = detail::sensitivity_input_error<N>(map, threshold, factor)) {
    return detail::undetected_nan(bad);
  }
  if (!u.allFinite()) {
    return detail::undetected_nan("the direction holds NaN or Inf: not a number");
  }
  const double un = u.norm();
  if (!(un > 0.0)) {
    return detail::undetected_nan("the direction is zero: give a unit direction");
  }
  UndetectedForce r;
  r.direction = u / un;
  double scale = 0.0;
  bool monitored = false;
  for (int i = 0; i < N; ++i) {
    if (std::isfinite(threshold(i))) {
      monitored = true;
      scale = std::max(scale, map.row(i).norm());
    }
  }
  if (!monitored) {
    r.force_n = std::numeric_limits<double>::infinity();
    r.reason = "no component is monitored (every threshold is +Inf)";
    return r;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(threshold(i))) {
      continue;
    }
    const double s = std::abs(map.row(i).dot(r.direction));
    if (s <= detail::sensitivity_zero * scale || !(s > 0.0)) {
      continue;
    }
    const double f = factor * threshold(i) / s;
    if (f < best) {
      best = f;
      r.component = i;
    }
  }
  r.force_n = best;
  if (r.component < 0) {
    r.reason = "no monitored component reads a force along this direction";
    return r;
  }
  r.detectable = true;
  r.reason = "";
  return r;
}

/// \brief Largest force over every direction that might go undetected: the exact maximum of
/// `F(u)` over the unit sphere (see `undetected_force_along`).
///
/// Method: the forces that stay undetected form the polytope `{f : |(A f)_i| <= factor * thr_i}`
/// over the monitored components; its largest-norm point is a vertex. Every triple of monitored
/// rows that are not (nearly) coplanar, with the four sign patterns that differ by more than a
/// global sign, gives a candidate vertex (a 3x3 solve by cross products); candidates that meet
/// every constraint (to 1e-9 relative) are kept and the largest is returned. When no such triple
/// exists the monitored rows have rank < 3: some direction gives no reading, and that direction
/// is returned with `detectable` false.
///
/// Cost: only monitored rows that are not zero enter, K of them; the enumeration is O(K^3) triples
/// times an O(K) feasibility check, O(K^4) in all. Fine for joint arrays (K <= 7: 35 triples) and
/// six-axis sensors (K <= 6: 20 triples). For a skin the map of a point has nonzero rows only for
/// the taxel that covers it (K <= 1: rank < 3, answered at once: a skin reads only the normal
/// force); a map with hundreds of nonzero rows would take O(K^4) time.
/// \tparam N number of measurement components
/// \param[in] map       contact map `A` (N x 3) [policy units / N]
/// \param[in] threshold per-component threshold [policy units], > 0; +Inf: not monitored
/// \param[in] factor    multiple of the threshold needed to count as detected, > 0 (thesis: 2; see
///                      `undetected_force_along` for when to pass 1)
/// \return the worst `force_n` [N], its `direction` and the limiting `component`; `detectable`
///         false with +Inf and a direction that gives no reading when the monitored rows have rank
///         < 3; NaN `force_n` and `detectable` false when an input is NaN/Inf or out of its domain
/// \note Real-time: noexcept, no allocation (fixed-size; N index slots on the stack).
template <int N>
[[nodiscard]] UndetectedForce worst_undetected_force(const Eigen::Matrix<double, N, 3>& map,
                                                     const Eigen::Matrix<double, N, 1>& threshold,
                                                     double factor = 2.0) noexcept {
  if (const char* bad = detail::sensitivity_input_error<N>(map, threshold, factor)) {
    return detail::undetected_nan(bad);
  }
  // Rows scaled by their limit: the polytope is {f : |b_i . f| <= 1}.
  Eigen::Matrix<double, N, 3> b;
  std::array<int, static_cast<std::size_t>(N)> rows{};
  int k = 0;
  double scale = 0.0;
  for (int i = 0; i < N; ++i) {
    if (std::isfinite(threshold(i))) {
      scale = std::max(scale, map.row(i).norm());
    }
  }
  for (int i = 0; i < N; ++i) {
    if (std::isfinite(threshold(i)) && map.row(i).norm() > detail::sensitivity_zero * scale &&
        scale > 0.0) {
      b.row(k) = map.row(i) / (factor * threshold(i));
      rows[static_cast<std::size_t>(k)] = i;
      ++k;
    }
  }
  UndetectedForce r;
  double best = -1.0;
  Vector3 vertex = Vector3::Zero();
  bool independent = false;
  int pair_i = -1;
  int pair_j = -1;
  for (int i = 0; i < k; ++i) {
    for (int j = i + 1; j < k; ++j) {
      const Vector3 bi = b.row(i).transpose();
      const Vector3 bj = b.row(j).transpose();
      if (bi.cross(bj).norm() > detail::sensitivity_zero * bi.norm() * bj.norm()) {
        pair_i = i;
        pair_j = j;
      }
    }
  }
  if constexpr (N >= 3) {
    for (int i = 0; i < k; ++i) {
      const Vector3 bi = b.row(i).transpose();
      for (int j = i + 1; j < k; ++j) {
        const Vector3 bj = b.row(j).transpose();
        const Vector3 cij = bi.cross(bj);
        for (int l = j + 1; l < k; ++l) {
          const Vector3 bl = b.row(l).transpose();
          const double det = bl.dot(cij);
          if (!(std::abs(det) > detail::sensitivity_zero * bi.norm() * bj.norm() * bl.norm())) {
            continue;
          }
          independent = true;
          const Vector3 cjl = bj.cross(bl);
          const Vector3 cli = bl.cross(bi);
          // Signs (+, s1, s2); the vertex for (-, -s1, -s2) is its negative, with the same norm.
          for (int sign = 0; sign < 4; ++sign) {
            const double s1 = (sign & 1) != 0 ? -1.0 : 1.0;
            const double s2 = (sign & 2) != 0 ? -1.0 : 1.0;
            const Vector3 f = (cjl + s1 * cli + s2 * cij) / det;
            const double n2 = f.squaredNorm();
            if (!(n2 > best)) {
              continue;
            }
            bool feasible = true;
            for (int m = 0; m < k && feasible; ++m) {
              feasible = std::abs(b.row(m).dot(f)) <= 1.0 + 1e-9;
            }
            if (feasible) {
              best = n2;
              vertex = f;
            }
          }
        }
      }
    }
  }
  if (independent && !(best >= 0.0)) {
    return detail::undetected_nan("no vertex met every constraint (numerically degenerate map)");
  }
  if (!independent) {
    r.force_n = std::numeric_limits<double>::infinity();
    if (k == 0) {
      r.direction = Vector3::UnitX();
      r.reason = "no monitored component reads any force at this point (rank 0)";
    } else if (pair_i < 0) {
      r.direction = detail::any_orthogonal(b.row(0).transpose());
      r.reason = "the monitored components read only one force direction (rank 1)";
    } else {
      r.direction = b.row(pair_i).transpose().cross(b.row(pair_j).transpose()).normalized();
      r.reason = "the monitored components read only a plane of force directions (rank 2)";
    }
    return r;
  }
  // The vertex is where three constraints are tight; report the component `along` finds
  // limiting there, so that the two functions agree.
  const UndetectedForce along = undetected_force_along<N>(map, threshold, vertex, factor);
  r.force_n = std::sqrt(best);
  r.direction = vertex / r.force_n;
  r.component = along.component >= 0 ? along.component : rows[0];
  r.detectable = true;
  r.reason = "";
  return r;
}

/// \brief `undetected_force_along` for a force at a point on a body, through the policy's
/// contact map.
/// \tparam S     the sensor policy (`ForceSensor`)
/// \tparam State the chain state it reads
/// \param[in] policy    the sensor policy
/// \param[in] s         chain state of the configuration
/// \param[in] body      body the point is fixed to (0 base .. dof+2 tool)
/// \param[in] p_body    the point, in that body's frame [m]
/// \param[in] threshold per-component threshold [policy units], > 0; +Inf: not monitored
/// \param[in] u         direction of the force [base axes], nonzero
/// \param[in] factor    multiple of the threshold needed to count as detected, > 0 (thesis: 2)
/// \return see the matrix overload; NaN and not detectable when the state is invalid
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires ForceSensor<S, State>

[[nodiscard]] UndetectedForce undetected_force_along(const S& policy,
                                                     const State& s,
                                                     int body,
                                                     const Vector3& p_body,
                                                     const typename S::Measurement& threshold,
                                                     const Vector3& u,
                                                     double factor = 2.0) noexcept {
  const Eigen::Matrix<double, S::size, 1> t = threshold;
  return undetected_force_along<S::size>(policy.contact_map(s, body, p_body), t, u, factor);
}

/// \brief `worst_undetected_force` for a force at a point on a body, through the policy's
/// contact map.
/// \tparam S     the sensor policy (`ForceSensor`)
/// \tparam State the chain state it reads
/// \param[in] policy    the sensor policy
/// \param[in] s         chain state of the configuration
/// \param[in] body      body the point is fixed to (0 base .. dof+2 tool)
/// \param[in] p_body    the point, in that body's frame [m]
/// \param[in] threshold per-component threshold [policy units], > 0; +Inf: not monitored
/// \param[in] factor    multiple of the threshold needed to count as detected, > 0 (thesis: 2)
/// \return see the matrix overload; NaN and not detectable when the state is invalid
/// \note Real-time: noexcept, no allocation.
template <class S, class State>
  requires ForceSensor<S, State>

[[nodiscard]] UndetectedForce worst_undetected_force(const S& policy,
                                                     const State& s,
                                                     int body,
                                                     const Vector3& p_body,
                                                     const typename S::Measurement& threshold,
                                                     double factor = 2.0) noexcept {
  const Eigen::Matrix<double, S::size, 1> t = threshold;
  return worst_undetected_force<S::size>(policy.contact_map(s, body, p_body), t, factor);
}

/// \brief One point of a detectability map.
struct DetectabilityPoint {
  int body = 0;                          ///< body the point is fixed to
  Vector3 point = Vector3::Zero();       ///< the point, in that body's frame [m]
  Vector3 point_base = Vector3::Zero();  ///< the point, in the base frame [m]
  UndetectedForce worst{};               ///< `worst_undetected_force` there
};

/// \brief Worst undetected force at points sampled along every link of the chain, for one
/// configuration (setup: allocates the result).
///
/// Sampling: for each link body b = 1..dof, `points_per_link` points evenly spaced on the
/// segment from the origin of frame b to the origin of frame b+1 (the flange for b = dof), both
/// ends included; with Craig's modified D-H that segment is fixed on link b. Then the same number
/// on the segment from the flange origin to the tool origin, on the tool body (a single point when
/// the two coincide). The base (body 0) is not sampled. Points are where the kinematic skeleton
/// runs, not on the links' surfaces: the figure is for a contact on the link's axis line.
/// \tparam S     the sensor policy (`ForceSensor`)
/// \tparam State the chain state it reads
/// \param[in] policy          the sensor policy
/// \param[in] s               chain state of the configuration
/// \param[in] threshold       per-component threshold [policy units], > 0; +Inf: not monitored
/// \param[in] points_per_link points per segment, both ends included; values below 2 are taken
///                            as 2 (default 5)
/// \param[in] factor          multiple of the threshold needed to count as detected, > 0
/// \return one entry per point, links in order then the tool; every entry NaN and not
///         detectable when the state is invalid
template <class S, class State>
  requires ForceSensor<S, State>

[[nodiscard]] std::vector<DetectabilityPoint> detectability_map(
    const S& policy,
    const State& s,
    const typename S::Measurement& threshold,
    int points_per_link = 5,
    double factor = 2.0) {
  const int n = std::max(points_per_link, 2);
  constexpr int dof = State::dof;
  constexpr int flange = dof + 1;
  constexpr int tool = dof + 2;
  std::vector<DetectabilityPoint> out;
  out.reserve(static_cast<std::size_t>((dof + 1) * n));
  const auto sample = [&](int body, const Vector3& a_base, const Vector3& b_base, int count) {
    const Isometry3& T = s.T_base_body(body);
    const Isometry3 T_body_base = T.inverse(Eigen::Isometry);
    for (int j = 0; j < count; ++j) {
      const double t = count == 1 ? 0.0 : static_cast<double>(j) / static_cast<double>(count - 1);
      DetectabilityPoint p;
      p.body = body;
      p.point_base = a_base + t * (b_base - a_base);
      p.point = T_body_base * p.point_base;
      p.worst = worst_undetected_force(policy, s, body, p.point, threshold, factor);
      out.push_back(p);
    }
  };
  for (int b = 1; b <= dof; ++b) {
    sample(b, s.T_base_body(b).translation(), s.T_base_body(b + 1).translation(), n);
  }
  const Vector3 f0 = s.T_base_body(flange).translation();
  const Vector3 t0 = s.T_base_body(tool).translation();
  const bool same = f0.allFinite() && t0.allFinite() && (t0 - f0).norm() == 0.0;
  sample(tool, f0, t0, same ? 1 : n);
  return out;
}

}  // namespace forcesense
