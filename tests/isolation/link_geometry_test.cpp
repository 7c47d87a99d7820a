// The link capsules follow the D-H segments (fixed in each link's frame whatever the joint
// angles) and the candidate points lie on the capsule surfaces with unit outward normals.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Core>

#include <forcesense/isolation/link_geometry.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

// Test value, not robot data: no robot in shared/data publishes link diameters.
constexpr std::array<double, 7> kLinkRadius{0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.06};

double distance_to_segment(const fs::Vector3& p, const fs::Vector3& a, const fs::Vector3& b) {
  const fs::Vector3 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

}  // namespace

TEST_CASE("K1207i link capsules run along the D-H segments of rrc_k1207i_dh.csv",
          "[isolation][collision][geometry]") {
  const auto caps = fs::dh_link_capsules(ft::K1207i{}, kLinkRadius);
  REQUIRE(caps.has_value());
  REQUIRE(caps->size() == 7);
  // Frame i+1's origin in frame i: (a_i, -sin(alpha_i) d_{i+1}, cos(alpha_i) d_{i+1}).
  const auto& c = *caps;
  CHECK(c[0].body == 1);
  CHECK(c[6].body == 7);
  CHECK_THAT((c[0].b_body - fs::Vector3(0.1016, 0.0, 0.0)).norm(), WithinAbs(0.0, 1e-12));
  CHECK_THAT((c[1].b_body - fs::Vector3(-0.1016, -0.5461, 0.0)).norm(), WithinAbs(0.0, 1e-12));
  CHECK_THAT((c[2].b_body - fs::Vector3(-0.085725, 0.0, 0.0)).norm(), WithinAbs(0.0, 1e-12));
  CHECK_THAT((c[3].b_body - fs::Vector3(0.085725, -0.5461, 0.0)).norm(), WithinAbs(0.0, 1e-12));
  CHECK_THAT((c[5].b_body - fs::Vector3(0.059055, -0.1778, 0.0)).norm(), WithinAbs(0.0, 1e-12));
  // Frame 7 is at the tool plate: link 7's capsule is a sphere about it.
  CHECK_THAT(c[6].b_body.norm(), WithinAbs(0.0, 1e-12));
  for (const auto& cap : c) {
    CHECK_THAT(cap.a_body.norm(), WithinAbs(0.0, 0.0));
    CHECK(cap.radius == 0.06);
  }
}

TEST_CASE("the segment end is a fixed point of its link at any joint angles",
          "[isolation][collision][geometry]") {
  const auto caps = fs::dh_link_capsules(ft::K1207i{}, kLinkRadius);
  REQUIRE(caps.has_value());
  std::mt19937 rng(7);
  ft::K1207iState state;
  for (int trial = 0; trial < 20; ++trial) {
    REQUIRE(state.update(ft::random_joint_positions<ft::K1207i>(rng)));
    for (int b = 1; b <= 7; ++b) {
      const fs::Vector3 next = state.T_base_body(b + 1).translation();
      const fs::Vector3 end =
          state.T_base_body(b) * (*caps)[static_cast<std::size_t>(b - 1)].b_body;
      CHECK_THAT((next - end).norm(), WithinAbs(0.0, 1e-12));
    }
  }
}

TEST_CASE("capsule candidates lie on the surface with unit outward normals",
          "[isolation][collision][geometry]") {
  const auto caps = fs::dh_link_capsules(ft::K1207i{}, kLinkRadius);
  REQUIRE(caps.has_value());
  const double spacing = 0.02;
  const auto cand = fs::capsule_candidates(*caps, spacing);
  REQUIRE(cand.has_value());
  std::array<int, 8> per_body{};
  for (const auto& c : *cand) {
    REQUIRE(c.body >= 1);
    REQUIRE(c.body <= 7);
    ++per_body[static_cast<std::size_t>(c.body)];
    const auto& cap = (*caps)[static_cast<std::size_t>(c.body - 1)];
    CHECK_THAT(distance_to_segment(c.p_body, cap.a_body, cap.b_body), WithinAbs(0.06, 1e-12));
    CHECK_THAT(c.n_body.norm(), WithinAbs(1.0, 1e-12));
    // Outward: stepping along the normal moves away from the segment.
    CHECK(distance_to_segment(c.p_body + 0.01 * c.n_body, cap.a_body, cap.b_body) > 0.0699);
  }
  // Density: the samples cover the area at about one per spacing^2 (between 0.7 and 2 of it).
  for (int b = 1; b <= 7; ++b) {
    const auto& cap = (*caps)[static_cast<std::size_t>(b - 1)];
    const double area = 2.0 * std::numbers::pi * 0.06 * (cap.b_body - cap.a_body).norm() +
                        4.0 * std::numbers::pi * 0.0036;
    const double expected = area / (spacing * spacing);
    CHECK(per_body[static_cast<std::size_t>(b)] > 0.7 * expected);
    CHECK(per_body[static_cast<std::size_t>(b)] < 2.0 * expected);
  }
}

TEST_CASE("link capsules and candidates reject bad radii and spacings",
          "[isolation][collision][geometry]") {
  auto radius = kLinkRadius;
  radius[3] = 0.0;
  const auto bad = fs::dh_link_capsules(ft::K1207i{}, radius);
  REQUIRE_FALSE(bad.has_value());
  CHECK(bad.error().code == fs::Errc::invalid_argument);
  CHECK(bad.error().message.find("link 4") != std::string::npos);
  radius[3] = std::nan("");
  CHECK_FALSE(fs::dh_link_capsules(ft::K1207i{}, radius).has_value());

  const auto caps = fs::dh_link_capsules(ft::K1207i{}, kLinkRadius);
  REQUIRE(caps.has_value());
  CHECK_FALSE(fs::capsule_candidates(*caps, 0.0).has_value());
  CHECK_FALSE(fs::capsule_candidates(*caps, std::nan("")).has_value());
  CHECK_FALSE(fs::capsule_candidates(*caps, 1e-6).has_value());
  auto broken = *caps;
  broken[2].radius = -0.01;
  CHECK_FALSE(fs::capsule_candidates(broken, 0.02).has_value());
}
