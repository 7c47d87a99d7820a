// Fuzz target: RRC telemetry lines (rrc/telemetry.hpp). The input is split at '\n' into lines;
// each goes through `parse_line` and, when it parses, the decoder. A parsed line must hold the
// format's promises (finite time and angles, integral counts below 2^31), a decoded sample with ok
// health must be finite, and a line formatted back must parse to the same counts and sequence.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_input.hpp"
#include "rrc/telemetry.hpp"

namespace rrc = forcesense::hardware::rrc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  forcesense::StaleGuardConfig guard;
  guard.max_lost = 2;
  guard.max_time_gap = 0.1;
  auto decoder = rrc::TelemetryDecoder::make(rrc::thesis_calibration(), guard);
  FORCESENSE_FUZZ_CHECK(decoder.has_value());
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    const rrc::LineParse p = rrc::parse_line(line);
    FORCESENSE_FUZZ_CHECK(!rrc::to_string(p.error).empty());
    if (!p.ok()) {
      FORCESENSE_FUZZ_CHECK(p.field >= 0 && p.field <= 18);
      const rrc::RrcSample bad = rrc::TelemetryDecoder::bad_line(0.0);
      FORCESENSE_FUZZ_CHECK(!bad.torque.status.ok() && bad.torque.value.hasNaN());
      continue;
    }
    FORCESENSE_FUZZ_CHECK(line.size() <= rrc::max_line_length + 2);
    FORCESENSE_FUZZ_CHECK(std::isfinite(p.line.stamp) && p.line.q.allFinite());
    for (Eigen::Index j = 0; j < rrc::joints; ++j) {
      const double c = p.line.counts(j);
      FORCESENSE_FUZZ_CHECK(std::isfinite(c) && c == std::trunc(c) && std::abs(c) < 2147483648.0);
    }
    const rrc::RrcSample s = decoder->decode(p.line);
    if (s.torque.status.ok()) {
      FORCESENSE_FUZZ_CHECK(s.torque.value.allFinite() && std::isfinite(s.torque.stamp));
      FORCESENSE_FUZZ_CHECK(p.line.status == 0U);
    }
    std::array<char, rrc::max_line_length + 2> buffer{};
    const std::size_t n = rrc::format_line(p.line, buffer);
    if (n > 0) {
      const rrc::LineParse again = rrc::parse_line(std::string_view(buffer.data(), n));
      FORCESENSE_FUZZ_CHECK(again.ok());
      FORCESENSE_FUZZ_CHECK(again.line.sequence == p.line.sequence);
      FORCESENSE_FUZZ_CHECK(again.line.counts == p.line.counts);
      FORCESENSE_FUZZ_CHECK(again.line.status == p.line.status);
    }
  }
  return 0;
}
