// HealthFlags::ok() (core/health.hpp), as a sample status: what a transport fills and a StaleGuard
// verdict sets. Only the known informational bit may be set in an ok sample; every fault flag and
// every bit that is not a HealthFlag makes it bad.
#include <cstdint>

#include <forcesense/sensors/concepts.hpp>

#include "support/catch.hpp"

using forcesense::HealthFlag;
using forcesense::HealthFlags;

TEST_CASE("HealthFlags is ok with no bit or only monitor_latched set", "[signal][sensor_status]") {
  CHECK(HealthFlags{}.ok());
  HealthFlags s;
  s.set(HealthFlag::monitor_latched);
  CHECK(s.ok());
}

TEST_CASE("HealthFlags is not ok with any fault flag set", "[signal][sensor_status]") {
  for (const HealthFlag f : {HealthFlag::saturated, HealthFlag::not_finite,
                             HealthFlag::device_fault, HealthFlag::stale}) {
    HealthFlags s;
    s.set(HealthFlag::monitor_latched);
    s.set(f);
    CHECK_FALSE(s.ok());
  }
}

TEST_CASE("HealthFlags counts a bit it does not know as a fault", "[signal][sensor_status]") {
  // Every single bit outside the HealthFlag values: a transport that sets one (a newer flag, or
  // a corrupted word) must not be read as ok.
  const auto bit_of = [](HealthFlag f) { return static_cast<std::uint32_t>(f); };
  const std::uint32_t latched = bit_of(HealthFlag::monitor_latched);
  const std::uint32_t known = bit_of(HealthFlag::saturated) | bit_of(HealthFlag::not_finite) |
                              bit_of(HealthFlag::device_fault) | bit_of(HealthFlag::stale) |
                              latched;
  int unknown = 0;
  for (unsigned k = 0; k < 32; ++k) {
    const std::uint32_t bit = std::uint32_t{1} << k;
    if ((bit & known) != 0U) {
      continue;
    }
    ++unknown;
    CHECK_FALSE(HealthFlags{bit, -1}.ok());
    CHECK_FALSE(HealthFlags{bit | latched, -1}.ok());
  }
  CHECK(unknown == 27);
}
