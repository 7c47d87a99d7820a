// SensorStatus::ok() (sensors/concepts.hpp): the status a transport fills and a StaleGuard
// verdict sets. Only the known informational bit may be set in an ok sample; every fault flag and
// every bit that is not a SampleFlag makes it bad.
#include <cstdint>

#include <forcesense/sensors/concepts.hpp>

#include "support/catch.hpp"

using forcesense::SampleFlag;
using forcesense::SensorStatus;

TEST_CASE("SensorStatus is ok with no bit or only monitor_latched set", "[signal][sensor_status]") {
  CHECK(SensorStatus{}.ok());
  SensorStatus s;
  s.set(SampleFlag::monitor_latched);
  CHECK(s.ok());
}

TEST_CASE("SensorStatus is not ok with any fault flag set", "[signal][sensor_status]") {
  for (const SampleFlag f : {SampleFlag::saturated, SampleFlag::not_finite,
                             SampleFlag::device_fault, SampleFlag::stale}) {
    SensorStatus s;
    s.set(SampleFlag::monitor_latched);
    s.set(f);
    CHECK_FALSE(s.ok());
  }
}

TEST_CASE("SensorStatus counts a bit it does not know as a fault", "[signal][sensor_status]") {
  // Every single bit outside the SampleFlag values: a transport that sets one (a newer flag, or
  // a corrupted word) must not be read as ok.
  const auto bit_of = [](SampleFlag f) { return static_cast<std::uint32_t>(f); };
  const std::uint32_t latched = bit_of(SampleFlag::monitor_latched);
  const std::uint32_t known = bit_of(SampleFlag::saturated) | bit_of(SampleFlag::not_finite) |
                              bit_of(SampleFlag::device_fault) | bit_of(SampleFlag::stale) |
                              latched;
  int unknown = 0;
  for (unsigned k = 0; k < 32; ++k) {
    const std::uint32_t bit = std::uint32_t{1} << k;
    if ((bit & known) != 0U) {
      continue;
    }
    ++unknown;
    CHECK_FALSE(SensorStatus{bit, -1}.ok());
    CHECK_FALSE(SensorStatus{bit | latched, -1}.ok());
  }
  CHECK(unknown == 27);
}
