// Real-time rules for isolate_collision(): no allocation per cycle (counted global allocator and
// Eigen's malloc guard), on confident, ambiguous and fail-safe paths.
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include <forcesense/isolation/collision.hpp>
#include <forcesense/isolation/link_geometry.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

TEST_CASE("collision isolation allocates nothing per cycle", "[realtime][isolation][collision]") {
  // Setup (may allocate). Radius 6 cm for every link: a test value, not robot data.
  const auto caps = fs::dh_link_capsules(ft::K1207i{}, {0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.06});
  REQUIRE(caps.has_value());
  const auto cand = fs::capsule_candidates(*caps, 0.05);
  REQUIRE(cand.has_value());
  const auto joints = ft::k1207i_joints();
  ft::K1207iState state;
  fs::CollisionOptions<7> opt;
  opt.noise_sigma.setConstant(0.2);
  const std::vector<fs::ContactCandidate>& c = *cand;
  double sink = 0.0;
  int faults = 0;
  int found = 0;

  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  for (int k = 0; k < 200; ++k) {
    ft::K1207i::JointVector q = ft::K1207i::JointVector::Constant(0.01 * k);
    if (k % 50 == 49) {
      q(2) = std::nan("");  // the fail-safe path runs too
    }
    (void)state.update(q);
    const auto& p = c[static_cast<std::size_t>(k * 7) % c.size()];
    ft::K1207i::JointVector r =
        joints.contact_map(state, p.body, p.p_body) * fs::Vector3(10.0, -20.0, 5.0);
    if (k % 40 == 39) {
      r(0) = std::nan("");
    }
    const auto hit = fs::isolate_collision(joints, state, r, c, opt);
    faults += hit.ok() ? 0 : 1;
    found += hit.confident ? 1 : 0;
    sink += hit.ok() ? hit.chi2 : 0.0;
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(faults >= 8);
  CHECK(found > 0);
  CHECK(std::isfinite(sink));
}
