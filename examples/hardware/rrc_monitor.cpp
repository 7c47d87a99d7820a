// rrc_monitor: the thesis' collision check on RRC K1207i telemetry.
//
// Reads the telemetry feed (rrc/telemetry.hpp: sequence, time, 7 angles, 7 raw torque counts
// per line) from a file or pipe, or as UDP datagrams on 127.0.0.1, calibrates the counts
// (thesis Table 6-1), subtracts the gravity model, averages the residuals over 10 samples and
// compares each joint with its threshold (Table 6-4). A lost, repeated, late or malformed
// sample makes its block a sensor_fault, never "ok". By default it reads the recording the
// build generates from the simulation (make_rrc_recording). Exit: 0 feed ended without a
// sensor fault, 3 with one, 1 input failed, 2 bad command line.
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>

#include "common/cli.hpp"
#include "common/udp.hpp"
#include "monitor_checks.hpp"
#include "rrc/recording.hpp"
#include "rrc/telemetry.hpp"

namespace fs = forcesense;
namespace hw = forcesense::hardware;
namespace rrc = forcesense::hardware::rrc;
using Arm = fs::Chain<fs::robots::RrcK1207i>;

#ifndef FORCESENSE_RRC_RECORDING
#define FORCESENSE_RRC_RECORDING "rrc_recording.txt"
#endif

namespace {

constexpr const char* usage =
    "Usage: rrc_monitor [--file PATH | --udp-port N] [options]\n"
    "The thesis' collision check (10-sample mean of measured - gravity model torque against\n"
    "per-joint thresholds) on RRC K1207i telemetry lines: seq t q1..q7[rad] c1..c7[counts].\n"
    "\n"
    "  --file PATH        feed file or pipe ('-': standard input); default: the simulated\n"
    "                     recording " FORCESENSE_RRC_RECORDING
    "\n"
    "  --udp-port N       receive one line per datagram on 127.0.0.1:N instead\n"
    "  --duration S       with --udp-port: stop after S seconds (default 10)\n"
    "  --max-time-gap S   largest gap between samples (bridge clock) [s] (default 0.1)\n"
    "  --max-lost N       lost samples tolerated between two samples (default 0)\n"
    "  --help             this text\n";

int usage_error(const std::string& m) {
  std::fprintf(stderr, "rrc_monitor: %s (see --help)\n", m.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file = FORCESENSE_RRC_RECORDING;
  std::optional<std::uint16_t> udp_port;
  double duration = 10.0;
  fs::StaleGuardConfig guard{0, 0.1};
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--help") {
      std::fputs(usage, stdout);
      return 0;
    }
    if (a != "--file" && a != "--udp-port" && a != "--duration" && a != "--max-time-gap" &&
        a != "--max-lost") {
      return usage_error("unknown option '" + std::string(a) + "'");
    }
    if (i + 1 >= argc) {
      return usage_error(std::string(a) + " needs a value");
    }
    const std::string_view v = argv[++i];
    if (a == "--file") {
      file = std::string(v);
    } else if (a == "--udp-port") {
      const auto p = hw::cli::unsigned_number(v, 65535);
      if (!p || *p == 0) {
        return usage_error("--udp-port: '" + std::string(v) + "' is not a port (1..65535)");
      }
      udp_port = static_cast<std::uint16_t>(*p);
    } else if (a == "--max-lost") {
      const auto n = hw::cli::unsigned_number(v, 0xFFFFFFFFULL);
      if (!n) {
        return usage_error("--max-lost: '" + std::string(v) + "' is not a whole number");
      }
      guard.max_lost = static_cast<std::uint32_t>(*n);
    } else {
      const auto x = hw::cli::number(v);
      if (!x || !(*x > 0.0)) {
        return usage_error(std::string(a) + ": '" + std::string(v) + "' is not a number > 0");
      }
      (a == "--duration" ? duration : guard.max_time_gap) = *x;
    }
  }

  auto decoder = rrc::TelemetryDecoder::make(rrc::thesis_calibration(), guard);
  auto check = hw::BlockResidualCheck<rrc::joints>::make(rrc::thesis_thresholds());
  if (!decoder || !check) {
    std::fprintf(stderr, "rrc_monitor: %s\n",
                 (decoder ? check.error() : decoder.error()).message.c_str());
    return 1;
  }
  const fs::JointTorqueSensors<Arm> sensors;  // unbounded range: the counts are int32-checked
  fs::ChainState<Arm> state{Arm{}};

  std::FILE* in = nullptr;
  std::optional<rrc::UdpLineReceiver> udp;
  if (udp_port) {
    auto r = rrc::UdpLineReceiver::bind(hw::SocketAddress::loopback_v4(*udp_port));
    if (!r) {
      std::fprintf(stderr, "rrc_monitor: %s\n", r.error().what().c_str());
      return 1;
    }
    udp.emplace(std::move(*r));
    std::printf("listening on 127.0.0.1:%u for %.1f s\n", static_cast<unsigned>(*udp_port),
                duration);
  } else {
    in = file == "-" ? stdin : std::fopen(file.c_str(), "r");
    if (in == nullptr) {
      std::fprintf(stderr, "rrc_monitor: cannot open '%s'\n", file.c_str());
      return 1;
    }
  }
  rrc::LineReader reader(in != nullptr ? in : stdin);

  std::size_t points = 0;
  std::size_t counts[4] = {0, 0, 0, 0};
  std::size_t samples = 0;
  std::size_t bad_lines = 0;
  hw::Verdict shown = hw::Verdict::ok;
  bool first = true;
  double last_t = 0.0;
  const double t_end = hw::monotonic_seconds() + duration;
  std::size_t datagrams = 0;
  for (;;) {
    std::string_view text;
    if (udp) {
      if (hw::monotonic_seconds() > t_end) {
        break;
      }
      if (!udp->next(text)) {
        (void)udp->wait(0.05);
        continue;
      }
      ++datagrams;
    } else {
      bool eof = false;
      text = reader.next(eof);
      if (eof) {
        break;
      }
    }
    const rrc::LineParse p = rrc::parse_line(text);
    if (p.error == rrc::LineError::comment) {
      continue;
    }
    rrc::RrcSample s;
    if (!p.ok()) {
      ++bad_lines;
      std::printf("line %zu: %s (field %d)\n", udp ? datagrams : reader.line_number(),
                  std::string(rrc::to_string(p.error)).c_str(), p.field);
      s = rrc::TelemetryDecoder::bad_line(last_t);
    } else {
      s = decoder->decode(p.line);
      last_t = p.line.stamp;
      if (!decoder->last_check().ok()) {
        std::printf("t=%.3f s  sample %u: stale (%s, %u lost)\n", p.line.stamp,
                    static_cast<unsigned>(p.line.sequence),
                    std::string(fs::to_string(decoder->last_check().reason)).c_str(),
                    static_cast<unsigned>(decoder->last_check().lost));
      }
    }
    ++samples;
    const fs::HealthFlags status = sensors.check(s.torque);
    rrc::JointVector residual =
        rrc::JointVector::Constant(std::numeric_limits<double>::quiet_NaN());
    if (state.update(s.q)) {
      residual = s.torque.value - sensors.internal(state, fs::Payload{});
    }
    const auto r = check->update(residual, status.ok() && state.valid());
    if (!r) {
      continue;
    }
    ++points;
    ++counts[static_cast<int>(r->verdict)];
    if (first || r->verdict != shown) {
      std::printf("t=%.3f s  verdict %s", last_t, std::string(fs::to_string(r->verdict)).c_str());
      if (r->component >= 0) {
        std::printf(" (largest: joint %d at %.2f x its threshold)", r->component + 1, r->ratio);
      }
      std::printf("\n");
      shown = r->verdict;
      first = false;
    }
  }
  if (in != nullptr && in != stdin) {
    std::fclose(in);
  }
  if (udp && samples == 0) {
    std::printf("no telemetry received: sensor_fault\n");
    ++counts[3];
  }
  std::printf(
      "summary: %zu samples, %zu data points: ok %zu, collision %zu, sensor_fault %zu; "
      "%zu malformed lines, %llu samples lost\n",
      samples, points, counts[0], counts[2], counts[3], bad_lines,
      static_cast<unsigned long long>(decoder->guard().lost_total()));
  return counts[3] > 0 ? 3 : 0;
}
