/// \file
/// \brief A simple collision-geometry model of a serial chain: one capsule per link along its
/// kinematic segment, and candidate contact points (surface samples with outward normals) for
/// `isolate_collision` (isolation/collision.hpp).
///
/// Model. Link i (body i, 1..dof) is a capsule around the straight segment from the origin of
/// its own frame to the origin of the next frame (frame i+1; the flange for i = dof), both ends
/// expressed in link i's frame. That end point does not depend on the joint angles: with Craig's
/// modified D-H (and with axis rows) the next frame's origin is a fixed point of link i, the
/// joint's motion is applied after it. The segment is where the kinematic skeleton runs, not a
/// CAD model: it is a chord across an offset elbow and it has zero length when two frames share
/// an origin (the RRC K1207i's link 7, whose frame is already at the tool plate: its capsule is
/// a sphere about the plate centre). Adjacent capsules overlap at the joints, so a contact near
/// a joint is genuinely ambiguous between the two links; the isolation says so.
///
/// Radii. None of the robot data in shared/data publishes link diameters (rrc_k1207i.md,
/// schunk_lwa3.md, the Franka Panda's CSV files), so the radius of every capsule is a parameter
/// the caller chooses and documents; nothing here supplies a default. Measure the arm, or take
/// the value from the vendor's drawing.
///
/// \code
///   const auto caps = forcesense::dh_link_capsules(arm, radii);            // setup
///   const auto cand = forcesense::capsule_candidates(*caps, 0.02);         // 2 cm spacing
///   const auto hit = forcesense::isolate_collision(joints, state, residual, *cand, options);
/// \endcode
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>

namespace forcesense {

/// \brief A capsule fixed to one body: the points within `radius` of the segment `a_body`,
/// `b_body`.
///
/// Invariant (as built by `dh_link_capsules`): `radius` > 0 and finite; `a_body`, `b_body`
/// finite; they may coincide (a sphere).
struct LinkCapsule {
  int body = 0;                      ///< body index (1..dof for links, dof+1 flange, dof+2 tool)
  Vector3 a_body = Vector3::Zero();  ///< first end of the segment, in the body frame [m]
  Vector3 b_body = Vector3::Zero();  ///< second end of the segment, in the body frame [m]
  double radius = 0.0;               ///< radius [m] (an approximation: see the file comment)
};

/// \brief A candidate contact point on a body's surface, with the surface's outward normal.
struct ContactCandidate {
  int body = 0;                       ///< body index (0 base .. dof+2 tool)
  Vector3 p_body = Vector3::Zero();   ///< the point, in the body's frame [m]
  Vector3 n_body = Vector3::UnitZ();  ///< outward unit normal of the surface, body frame
};

/// \brief One capsule per link of `chain`, around the segment from the link's frame origin to
/// the next frame's origin (the flange for the last link), in the link's frame.
/// \tparam ChainT a `Chain<Robot>`
/// \param[in] chain  the chain (its mount and tool do not matter)
/// \param[in] radius radius of link i's capsule in entry i-1 [m], finite and > 0; an assumption
///                   the caller documents (no robot in shared/data publishes link diameters)
/// \return `dof` capsules, link 1 first; `invalid_argument` naming the first bad radius
/// \note Setup code: allocates.
template <class ChainT>
[[nodiscard]] Expected<std::vector<LinkCapsule>> dh_link_capsules(
    const ChainT& chain, const std::array<double, static_cast<std::size_t>(ChainT::dof)>& radius) {
  for (std::size_t i = 0; i < radius.size(); ++i) {
    if (!std::isfinite(radius[i]) || !(radius[i] > 0.0)) {
      return make_error(Errc::invalid_argument, "link capsules: the radius of link " +
                                                    std::to_string(i + 1) +
                                                    " must be finite and > 0 [m]");
    }
  }
  ChainState<ChainT> state(chain);
  if (!state.update(ChainT::JointVector::Zero())) {
    return make_error(Errc::not_finite, "link capsules: the chain's kinematics are not finite");
  }
  std::vector<LinkCapsule> out;
  out.reserve(radius.size());
  for (int b = 1; b <= ChainT::dof; ++b) {
    LinkCapsule c;
    c.body = b;
    c.b_body = state.T_base_body(b).inverse() * state.T_base_body(b + 1).translation();
    c.radius = radius[static_cast<std::size_t>(b - 1)];
    out.push_back(c);
  }
  return out;
}

namespace detail {

/// Appends the samples of one capsule; `spacing` > 0 is the target distance between samples.
inline void sample_capsule(const LinkCapsule& c,
                           double spacing,
                           std::vector<ContactCandidate>& out) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  const Vector3 d = c.b_body - c.a_body;
  const double length = d.norm();
  const bool sphere = !(length > 1e-9);
  const Vector3 u = sphere ? Vector3::UnitZ() : Vector3(d / length);
  Eigen::Index k = 0;
  u.cwiseAbs().minCoeff(&k);
  const Vector3 e1 = u.cross(Vector3::Unit(k)).normalized();
  const Vector3 e2 = u.cross(e1);
  const double r = c.radius;
  const auto around = [&](double ring_radius) {
    return std::max(1, static_cast<int>(std::ceil(two_pi * ring_radius / spacing)));
  };
  const auto push = [&](const Vector3& origin, const Vector3& n) {
    out.push_back(ContactCandidate{c.body, origin + r * n, n});
  };
  // The cylinder: rings along the segment, ends included (one ring for a sphere).
  const int rings = sphere ? 1 : static_cast<int>(std::ceil(length / spacing)) + 1;
  const int m = std::max(3, around(r));
  for (int i = 0; i < rings; ++i) {
    const double s = rings == 1 ? 0.0 : length * static_cast<double>(i) / (rings - 1);
    const double shift = (i % 2 == 0) ? 0.0 : 0.5;  // stagger alternate rings
    for (int j = 0; j < m; ++j) {
      const double phi = two_pi * (static_cast<double>(j) + shift) / m;
      push(c.a_body + s * u, std::cos(phi) * e1 + std::sin(phi) * e2);
    }
  }
  // The two hemispherical caps: rings of latitude from the equator (excluded) to the pole.
  const int lat = std::max(1, static_cast<int>(std::ceil(0.5 * std::numbers::pi * r / spacing)));
  for (const double side : {-1.0, 1.0}) {
    const Vector3 end = side < 0.0 ? c.a_body : c.b_body;
    for (int i = 1; i <= lat; ++i) {
      const double theta = 0.5 * std::numbers::pi * static_cast<double>(i) / lat;
      const int count = i == lat ? 1 : around(r * std::cos(theta));
      for (int j = 0; j < count; ++j) {
        const double phi = two_pi * static_cast<double>(j) / count;
        const Vector3 n = std::cos(theta) * (std::cos(phi) * e1 + std::sin(phi) * e2) +
                          side * std::sin(theta) * u;
        push(end, n.normalized());
      }
    }
  }
}

}  // namespace detail

/// \brief Candidate contact points on the surfaces of `capsules`: rings around each segment
/// (alternate rings staggered by half a step) and rings of latitude on both hemispherical caps,
/// about `spacing` apart, each with its outward unit normal.
///
/// A point of a capsule's surface may lie inside a neighbouring capsule (at the joints); it is
/// kept, since the overlap moves with the joint angle.
/// \param[in] capsules the capsules (e.g. from `dh_link_capsules`), radius finite and > 0, ends
///                     finite
/// \param[in] spacing  target distance between neighbouring samples [m], finite and > 0, and at
///                     least 1e-3 of the largest capsule radius (bounds the count)
/// \return the candidates, capsule by capsule; `invalid_argument` for a bad capsule or spacing
/// \note Setup code: allocates. The count grows as (size / spacing)^2.
[[nodiscard]] inline Expected<std::vector<ContactCandidate>> capsule_candidates(
    std::span<const LinkCapsule> capsules, double spacing) {
  if (!std::isfinite(spacing) || !(spacing > 0.0)) {
    return make_error(Errc::invalid_argument,
                      "capsule candidates: the spacing must be finite and > 0 [m]");
  }
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const LinkCapsule& c = capsules[i];
    if (!std::isfinite(c.radius) || !(c.radius > 0.0) || !c.a_body.allFinite() ||
        !c.b_body.allFinite()) {
      return make_error(Errc::invalid_argument,
                        "capsule candidates: capsule " + std::to_string(i) +
                            " needs a finite radius > 0 and finite segment ends");
    }
    if (spacing < 1e-3 * c.radius) {
      return make_error(Errc::invalid_argument,
                        "capsule candidates: the spacing is below 1e-3 of capsule " +
                            std::to_string(i) + "'s radius; use a coarser spacing");
    }
  }
  std::vector<ContactCandidate> out;
  for (const LinkCapsule& c : capsules) {
    detail::sample_capsule(c, spacing, out);
  }
  return out;
}

}  // namespace forcesense
