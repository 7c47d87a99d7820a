// Fuzz target: the Net F/T configuration page (netft/config.hpp). Any text goes through
// `parse_netft_config` and `active_configuration`; a configuration that parses must keep its
// invariant (every number finite and > 0), and an error must carry a message.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_input.hpp"
#include "netft/config.hpp"

namespace netft = forcesense::hardware::netft;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  const auto config = netft::parse_netft_config(xml);
  if (config.has_value()) {
    const netft::NetFtConfig& c = *config;
    auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    FORCESENSE_FUZZ_CHECK(positive(c.counts_per_force));
    FORCESENSE_FUZZ_CHECK(positive(c.counts_per_torque));
    FORCESENSE_FUZZ_CHECK(positive(c.rdt_rate));
    for (double r : c.range.limit_fn) {
      FORCESENSE_FUZZ_CHECK(positive(r));
    }
  } else {
    FORCESENSE_FUZZ_CHECK(!config.error().message.empty());
  }
  const auto index = netft::active_configuration(xml);
  FORCESENSE_FUZZ_CHECK(!index.has_value() || *index >= 0);
  // The unit tables, on the same text (a short prefix, as a unit spelling).
  const std::string_view unit = xml.substr(0, 16);
  const auto fu = netft::force_unit_in_newton(unit);
  FORCESENSE_FUZZ_CHECK(!fu.has_value() || (std::isfinite(*fu) && *fu > 0.0));
  const auto tu = netft::torque_unit_in_newton_metre(unit);
  FORCESENSE_FUZZ_CHECK(!tu.has_value() || (std::isfinite(*tu) && *tu > 0.0));
  return 0;
}
