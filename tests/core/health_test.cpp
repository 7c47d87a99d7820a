// The health vocabulary: what each combination of bits means, unknown bits, merging.
#include <cstdint>

#include <forcesense/core/health.hpp>

#include "support/catch.hpp"

namespace fs = forcesense;

namespace {

constexpr std::uint32_t bit(fs::HealthFlag f) {
  return static_cast<std::uint32_t>(f);
}

}  // namespace

TEST_CASE("no bits is ok, informational bits stay ok, warming up is not a fault",
          "[core][health]") {
  fs::HealthFlags h;
  CHECK(h.health() == fs::Health::ok);
  CHECK(h.ok());
  h.set(fs::HealthFlag::monitor_latched);
  CHECK(h.ok());
  h.set(fs::HealthFlag::warming_up);
  CHECK(h.health() == fs::Health::warming_up);
  CHECK_FALSE(h.ok());
}

TEST_CASE("every fault bit makes a fault, also together with warming up", "[core][health]") {
  for (const auto f :
       {fs::HealthFlag::saturated, fs::HealthFlag::not_finite, fs::HealthFlag::device_fault,
        fs::HealthFlag::stale, fs::HealthFlag::invalid_state, fs::HealthFlag::invalid_input}) {
    fs::HealthFlags h;
    h.set(fs::HealthFlag::warming_up);
    h.set(f, 2);
    CHECK(h.health() == fs::Health::fault);
    CHECK(h.has(f));
    CHECK(h.component == 2);
    CHECK(fs::to_string(f) != "unknown");
  }
}

TEST_CASE("a bit this version does not know is a fault, never dropped", "[core][health]") {
  for (int b = 8; b < 32; ++b) {
    fs::HealthFlags h;
    h.bits = 1U << static_cast<unsigned>(b);
    CHECK(h.health() == fs::Health::fault);
  }
  fs::HealthFlags h;
  h.bits = bit(fs::HealthFlag::monitor_latched) | (1U << 31U);
  CHECK_FALSE(h.ok());
}

TEST_CASE("merge adds the upstream bits and keeps the first bad component", "[core][health]") {
  fs::HealthFlags down;
  down.set(fs::HealthFlag::saturated, 4);
  fs::HealthFlags up;
  up.set(fs::HealthFlag::stale, 1);
  down.merge(up);
  CHECK(down.has(fs::HealthFlag::saturated));
  CHECK(down.has(fs::HealthFlag::stale));
  CHECK(down.component == 4);
  fs::HealthFlags clean;
  clean.merge(up);
  CHECK(clean.component == 1);
  CHECK(clean.health() == fs::Health::fault);
  CHECK(fs::to_string(fs::Health::warming_up) == "warming_up");
}
