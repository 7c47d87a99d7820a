// signal/sample_status.hpp: the result type every filter returns.
#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/signal/sample_status.hpp>

#include "support/catch.hpp"

using forcesense::Filtered;
using forcesense::SampleStatus;

TEST_CASE("SampleStatus names are the enumerator names", "[signal][sample_status]") {
  CHECK(forcesense::to_string(SampleStatus::ok) == "ok");
  CHECK(forcesense::to_string(SampleStatus::warming_up) == "warming_up");
  CHECK(forcesense::to_string(SampleStatus::fault) == "fault");
  STATIC_REQUIRE(forcesense::to_string(SampleStatus::fault) == "fault");
}

TEST_CASE("a default Filtered is zero and warming up, and only ok is ok",
          "[signal][sample_status]") {
  const Filtered<double> d;
  CHECK(d.value == 0.0);
  CHECK(d.status == SampleStatus::warming_up);
  CHECK_FALSE(d.ok());

  const Filtered<forcesense::Vector6> v;
  CHECK(v.value == forcesense::Vector6::Zero());
  CHECK_FALSE(v.ok());

  const Filtered<forcesense::Wrench> w;
  CHECK(w.value.force == forcesense::Vector3::Zero());
  CHECK(w.value.torque == forcesense::Vector3::Zero());
  CHECK_FALSE(w.ok());

  CHECK(Filtered<double>{1.0, SampleStatus::ok}.ok());
  CHECK_FALSE(Filtered<double>{1.0, SampleStatus::fault}.ok());
}
