// make_rrc_recording: writes the simulated RRC K1207i telemetry recording (rrc/recording.hpp)
// in the feed format of rrc/telemetry.hpp. The build runs it to make rrc_monitor's default
// input; --drop and --garble make a copy with a lost and a malformed line for the fault test.
#include <cstdio>
#include <string>
#include <string_view>

#include "common/cli.hpp"
#include "rrc/recording.hpp"

namespace hw = forcesense::hardware;

int main(int argc, char** argv) {
  hw::rrc::RecordingOptions o;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--help") {
      std::puts(
          "Usage: make_rrc_recording --out FILE [--drop SEQ]... [--garble SEQ]... "
          "[--seed N] [--duration S]");
      return 0;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "make_rrc_recording: %s needs a value\n", argv[i]);
      return 2;
    }
    const std::string_view v = argv[++i];
    const auto n = hw::cli::unsigned_number(v, 0xFFFFFFFFULL);
    if (a == "--out") {
      out = std::string(v);
    } else if ((a == "--drop" || a == "--garble" || a == "--seed") && n) {
      const auto seq = static_cast<std::uint32_t>(*n);
      if (a == "--seed") {
        o.seed = seq;
      } else {
        (a == "--drop" ? o.drop : o.garble).push_back(seq);
      }
    } else if (a == "--duration" && hw::cli::number(v) && *hw::cli::number(v) > 0.0) {
      o.duration = *hw::cli::number(v);
    } else {
      std::fprintf(stderr, "make_rrc_recording: bad option '%s %s'\n", argv[i - 1], argv[i]);
      return 2;
    }
  }
  if (out.empty()) {
    std::fprintf(stderr, "make_rrc_recording: --out FILE is required\n");
    return 2;
  }
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "make_rrc_recording: cannot write '%s'\n", out.c_str());
    return 1;
  }
  const forcesense::Status s = hw::rrc::write_recording(f, o);
  const bool closed = std::fclose(f) == 0;
  if (!s || !closed) {
    std::fprintf(stderr, "make_rrc_recording: %s\n",
                 s ? "could not close the output" : s.error().what().c_str());
    return 1;
  }
  return 0;
}
