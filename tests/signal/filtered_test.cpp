// signal/filtered.hpp: the result type every filter returns.
#include <cmath>

#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/signal/filtered.hpp>

#include "support/catch.hpp"

using forcesense::Filtered;
using forcesense::Health;

TEST_CASE("Health names are the enumerator names", "[signal][filtered]") {
  CHECK(forcesense::to_string(Health::ok) == "ok");
  CHECK(forcesense::to_string(Health::warming_up) == "warming_up");
  CHECK(forcesense::to_string(Health::fault) == "fault");
  STATIC_REQUIRE(forcesense::to_string(Health::fault) == "fault");
}

TEST_CASE("a default Filtered is all NaN and warming up, and only ok is ok", "[signal][filtered]") {
  const Filtered<double> d;
  CHECK(std::isnan(d.value));
  CHECK(d.status == Health::warming_up);
  CHECK_FALSE(d.ok());

  const Filtered<forcesense::Vector6> v;
  CHECK(v.value.array().isNaN().all());
  CHECK_FALSE(v.ok());

  const Filtered<forcesense::Wrench> w;
  CHECK(w.value.force.array().isNaN().all());
  CHECK(w.value.torque.array().isNaN().all());
  CHECK_FALSE(w.ok());

  CHECK(Filtered<double>{1.0, Health::ok}.ok());
  CHECK_FALSE(Filtered<double>{1.0, Health::fault}.ok());
}
