// The Net F/T configuration page netftapi2.xml (examples/hardware/netft/config.hpp).
#include <string>

#include <forcesense/core/units.hpp>

#include "netft/config.hpp"
#include "support/catch.hpp"

namespace netft = forcesense::hardware::netft;
namespace units = forcesense::units;
using Catch::Matchers::WithinRel;
using forcesense::Errc;

namespace {
std::string page(const std::string& cpf,
                 const std::string& cpt,
                 const std::string& fu,
                 const std::string& tu,
                 const std::string& mr,
                 const std::string& rate) {
  return "<?xml version=\"1.0\"?><netft><setcfgsel>0</setcfgsel><cfgcpf>" + cpf +
         "</cfgcpf>\n<cfgcpt> " + cpt + " </cfgcpt><scfgfu>" + fu + "</scfgfu><scfgtu>" + tu +
         "</scfgtu><cfgmr>" + mr + "</cfgmr><comrdtrate>" + rate + "</comrdtrate></netft>";
}
}  // namespace

TEST_CASE("netftapi2.xml in N and Nm gives the counts per unit and the ratings",
          "[hardware][netft][config]") {
  const auto c = netft::parse_netft_config(
      page("1000000", "1000000", "N", "Nm", "130;130;400;10;10;10", "7000"));
  REQUIRE(c);
  CHECK(c->counts_per_force == 1e6);
  CHECK(c->counts_per_torque == 1e6);
  CHECK(c->rdt_rate == 7000.0);
  CHECK(c->range.limit_fn == std::array<double, 6>{130, 130, 400, 10, 10, 10});
  CHECK(c->force_unit == "N");
  CHECK(c->torque_unit == "Nm");
}

TEST_CASE("netftapi2.xml in other units is converted to SI", "[hardware][netft][config]") {
  // lbf and lbf-in: counts per lbf / N per lbf = counts per N.
  const auto c = netft::parse_netft_config(
      page("1000000", "1000", "lbf", "lbf-in", "30, 30, 100, 100, 100, 100", "1000"));
  REQUIRE(c);
  CHECK_THAT(c->counts_per_force, WithinRel(1e6 / units::from_lbf(1.0), 1e-12));
  CHECK_THAT(c->counts_per_torque, WithinRel(1000.0 / units::from_inlbf(1.0), 1e-12));
  CHECK_THAT(c->range.limit_fn[2], WithinRel(units::from_lbf(100.0), 1e-12));
  CHECK_THAT(c->range.limit_fn[5], WithinRel(units::from_inlbf(100.0), 1e-12));
  // N·mm: 1e9 counts per N·m from cfgcpt 1e6 per N·mm (shared/data/sensors/ati_netft_rdt.md).
  const auto mm = netft::parse_netft_config(
      page("1000000", "1000000", "N", "Nmm", "130 130 400 10000 10000 10000", "7000"));
  REQUIRE(mm);
  CHECK_THAT(mm->counts_per_torque, WithinRel(1e9, 1e-12));
  CHECK_THAT(mm->range.limit_fn[3], WithinRel(10.0, 1e-12));
}

TEST_CASE("a malformed netftapi2.xml is refused with the element named",
          "[hardware][netft][config]") {
  const auto refused = [](const std::string& xml, Errc code, const std::string& text) {
    const auto c = netft::parse_netft_config(xml);
    REQUIRE_FALSE(c);
    CHECK(c.error().code == code);
    INFO(c.error().message);
    CHECK(c.error().message.find(text) != std::string::npos);
  };
  const std::string mr = "130;130;400;10;10;10";
  refused("<html>not the page</html>", Errc::parse_error, "scfgfu");
  refused("<netft><scfgfu>N</scfgfu><scfgtu>Nm</scfgtu><cfgcpt>1</cfgcpt><cfgmr>" + mr +
              "</cfgmr><comrdtrate>7000</comrdtrate></netft>",
          Errc::parse_error, "cfgcpf");
  refused(page("abc", "1000000", "N", "Nm", mr, "7000"), Errc::parse_error, "cfgcpf");
  refused(page("0", "1000000", "N", "Nm", mr, "7000"), Errc::out_of_range, "cfgcpf");
  refused(page("-5", "1000000", "N", "Nm", mr, "7000"), Errc::out_of_range, "cfgcpf");
  refused(page("1e6", "1000000", "N", "Nm", mr, "nan"), Errc::parse_error, "comrdtrate");
  refused(page("1000000", "1000000", "g", "Nm", mr, "7000"), Errc::parse_error, "force unit 'g'");
  refused(page("1000000", "1000000", "N", "ozf-in", mr, "7000"), Errc::parse_error,
          "torque unit 'ozf-in'");
  refused(page("1000000", "1000000", "N", "Nm", "130;130;400;10;10", "7000"), Errc::parse_error,
          "has 5 values");
  refused(page("1000000", "1000000", "N", "Nm", "130;130;400;10;10;10;10", "7000"),
          Errc::parse_error, "more than 6");
  refused(page("1000000", "1000000", "N", "Nm", "130;130;0;10;10;10", "7000"), Errc::out_of_range,
          "axis 2");
  refused(page("1000000", "1000000", "N", "Nm", "130;130;x;10;10;10", "7000"), Errc::parse_error,
          "'x'");
  refused("<netft><cfgcpf>1000000</netft>", Errc::parse_error, "scfgfu");
}

TEST_CASE("the simulator's generated page parses back to its numbers",
          "[hardware][netft][config]") {
  const std::string xml =
      netft::make_netft_config_xml(1e6, 1e9, "N", "Nmm", {130, 130, 400, 1e4, 1e4, 1e4}, 7000.0);
  const auto c = netft::parse_netft_config(xml);
  REQUIRE(c);
  CHECK(c->counts_per_force == 1e6);
  CHECK_THAT(c->counts_per_torque, WithinRel(1e12, 1e-12));
  CHECK_THAT(c->range.limit_fn[4], WithinRel(10.0, 1e-12));
  CHECK(c->rdt_rate == 7000.0);
}

TEST_CASE("the active configuration index is read from setcfgsel", "[hardware][netft][config]") {
  CHECK(netft::active_configuration("<netft><setcfgsel>3</setcfgsel></netft>") == 3);
  CHECK(netft::active_configuration("<netft><setcfgsel> 0 </setcfgsel></netft>") == 0);
  CHECK_FALSE(netft::active_configuration("<netft></netft>"));
  CHECK_FALSE(netft::active_configuration("<netft><setcfgsel>-1</setcfgsel></netft>"));
  CHECK_FALSE(netft::active_configuration("<netft><setcfgsel>two</setcfgsel></netft>"));
}
