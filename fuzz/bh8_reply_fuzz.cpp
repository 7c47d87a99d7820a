// Fuzz target: Barrett BH8-262 replies (bus/barrett_bh8.hpp). The first byte picks the command
// the reply answers; the rest is what the hand sent back. A reply that parses has a status code
// >= 0 and text without surrounding white space; positions that parse are finite and within the
// travel; the command builders refuse non-finite angles.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "barrett_bh8.hpp"
#include "fuzz_input.hpp"

namespace bh8 = forcesense::hardware::bh8;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  forcesense::fuzz::Input in(data, size);
  const std::array<std::string, 6> commands = {
      bh8::initialise_command(),    bh8::close_fingers_command(),   bh8::open_fingers_command(),
      bh8::get_positions_command(), bh8::move_to_default_command(), std::string("FGET P")};
  const std::string& command = commands[in.byte() % commands.size()];
  const double angle = in.any_double();
  const int motor = in.in_range(-2, 6);
  const std::string_view received = in.rest();

  const auto reply = bh8::parse_exchange(command, received);
  if (reply.has_value()) {
    FORCESENSE_FUZZ_CHECK(reply->status_code >= 0);
    const std::string& t = reply->text;
    if (!t.empty()) {  // the protocol's white space: space, tab, CR, LF
      FORCESENSE_FUZZ_CHECK(std::string_view(" \t\r\n").find(t.front()) == std::string_view::npos);
      FORCESENSE_FUZZ_CHECK(std::string_view(" \t\r\n").find(t.back()) == std::string_view::npos);
    }
    FORCESENSE_FUZZ_CHECK(!bh8::describe_status(reply->status_code).empty() ||
                          reply->status_code == 0);
  } else {
    FORCESENSE_FUZZ_CHECK(!reply.error().message.empty());
  }
  const auto positions = bh8::parse_positions(received);
  if (positions.has_value()) {
    for (double a : *positions) {
      FORCESENSE_FUZZ_CHECK(std::isfinite(a) && std::abs(a) < 10.0);
    }
  }
  const auto spread = bh8::spread_command(angle);
  const auto dp = bh8::set_default_position_command(motor, angle);
  if (!std::isfinite(angle)) {
    FORCESENSE_FUZZ_CHECK(!spread.has_value() && !dp.has_value());
  }
  if (dp.has_value()) {
    FORCESENSE_FUZZ_CHECK(motor >= 1 && motor <= 4);
  }
  return 0;
}
