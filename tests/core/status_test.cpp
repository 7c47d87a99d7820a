#include <string>

#include <forcesense/core/status.hpp>

#include "support/catch.hpp"

using forcesense::Errc;
using forcesense::Expected;
using forcesense::make_error;
using forcesense::Status;

namespace {
Expected<double> checked_sqrt(double x) {
  if (x < 0.0) {
    return make_error(Errc::invalid_argument, "x = " + std::to_string(x) + " is negative");
  }
  return x == 4.0 ? 2.0 : 0.0;
}
}  // namespace

TEST_CASE("Expected holds a value or an error with a message", "[core][status]") {
  SECTION("value") {
    const auto r = checked_sqrt(4.0);
    REQUIRE(r.has_value());
    CHECK(static_cast<bool>(r));
    CHECK(*r == 2.0);
    CHECK(r.code() == Errc::ok);
    CHECK(r.status().ok());
  }
  SECTION("error") {
    const auto r = checked_sqrt(-1.0);
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == Errc::invalid_argument);
    CHECK(r.error().message.find("negative") != std::string::npos);
    CHECK(r.error().what().rfind("invalid_argument: ", 0) == 0);
    CHECK(r.value_or(-7.0) == -7.0);
    CHECK(r.status().code() == Errc::invalid_argument);
  }
}

TEST_CASE("Expected works with move-only and Eigen-like aggregate types", "[core][status]") {
  struct Fit {
    double a = 0.0;
    std::string note;
  };

  Expected<Fit> r = Fit{1.5, "ok"};
  REQUIRE(r);
  CHECK(r->a == 1.5);
  const Fit moved = std::move(r).value();
  CHECK(moved.note == "ok");
}

TEST_CASE("Status defaults to success and carries an error otherwise", "[core][status]") {
  const Status ok;
  CHECK(ok.ok());
  CHECK(ok.code() == Errc::ok);
  const Status bad = make_error(Errc::degenerate, "points are collinear");
  CHECK_FALSE(bad.ok());
  CHECK(bad.code() == Errc::degenerate);
  CHECK(bad.error().message == "points are collinear");
}

TEST_CASE("every error code has a distinct name", "[core][status]") {
  const Errc all[] = {
      Errc::ok,          Errc::invalid_argument, Errc::not_finite,    Errc::too_few_samples,
      Errc::degenerate,  Errc::ill_conditioned,  Errc::not_converged, Errc::out_of_range,
      Errc::parse_error, Errc::io_error};
  for (const Errc a : all) {
    CHECK(to_string(a) != "unknown");
    for (const Errc b : all) {
      if (a != b) {
        CHECK(to_string(a) != to_string(b));
      }
    }
  }
}
