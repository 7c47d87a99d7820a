// Verdict and Decision (safety/verdict.hpp): names, which verdicts mean stop, and the fail-safe
// default of a decision that was never filled in.
#include <cmath>

#include <forcesense/safety/verdict.hpp>

#include "support/catch.hpp"

namespace fs = forcesense;

TEST_CASE("collision and sensor_fault mean stop, ok and contact do not", "[safety][verdict]") {
  CHECK_FALSE(fs::must_stop(fs::Verdict::ok));
  CHECK_FALSE(fs::must_stop(fs::Verdict::contact));
  CHECK(fs::must_stop(fs::Verdict::collision));
  CHECK(fs::must_stop(fs::Verdict::sensor_fault));
  CHECK(fs::to_string(fs::Verdict::sensor_fault) == "sensor_fault");
  CHECK(fs::to_string(fs::Verdict::contact) == "contact");
}

TEST_CASE("a decision that was never filled in is a sensor_fault with NaN figures",
          "[safety][verdict]") {
  const fs::Decision<7> d{};
  CHECK(d.verdict == fs::Verdict::sensor_fault);
  CHECK(d.stop());
  CHECK_FALSE(d.ok());
  CHECK(d.fired.none());
  CHECK(d.worst == -1);
  CHECK(std::isnan(d.ratio));
  CHECK(std::isnan(d.stamp));
  CHECK_FALSE(d.payload_mismatch);
}
