// netft_monitor: an ATI Net F/T wrist sensor on the Schunk LWA3, watched by a threshold check.
//
// It reads the sensor's configuration (netftapi2.xml), starts RDT streaming, biases the sensor,
// compensates the tool weight and checks each component of the isolated wrench against its
// limit, printing every change of verdict: ok, contact, or sensor_fault (a NaN, saturated,
// lost, out-of-order or late sample, or a device status fault; never "ok").
//
// By default it talks to a loopback simulator it starts itself (127.0.0.1, ephemeral ports),
// scripted with the tool weight, noise and one push, so it runs anywhere. `--address` binds it
// to a real sensor (numeric address, no default). Exit: 0 run completed without a sensor
// fault, 3 completed with one, 1 setup failed, 2 bad command line.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>
#include <forcesense/sensors/six_axis.hpp>

#include "common/cli.hpp"
#include "common/udp.hpp"
#include "monitor_checks.hpp"
#include "netft/client.hpp"
#include "netft/config.hpp"
#include "netft/simulator.hpp"

namespace fs = forcesense;
namespace hw = forcesense::hardware;
namespace netft = forcesense::hardware::netft;
using Arm = fs::Chain<fs::robots::SchunkLwa3>;
using Wrist = fs::SixAxisWrist<Arm>;

namespace {

constexpr const char* usage =
    "Usage: netft_monitor [options]\n"
    "Reads an ATI Net F/T sensor on the LWA3 wrist, biases it, compensates the tool weight and\n"
    "checks the isolated wrench against per-axis limits, printing each change of verdict.\n"
    "Without --address it starts its own loopback simulator (127.0.0.1, free ports).\n"
    "\n"
    "  --address IP        a real sensor (numeric IPv4 or IPv6 address; no default)\n"
    "  --port N            RDT UDP port with --address (default 49152)\n"
    "  --http-port N       HTTP port of netftapi2.xml with --address (default 80)\n"
    "  --config-xml FILE   read netftapi2.xml from FILE instead of over HTTP\n"
    "  --duration S        monitoring time [s] (default 1.5)\n"
    "  --rate HZ           control loop rate [Hz] (default 100)\n"
    "  --timeout S         receive time-out: no sample for S seconds is a fault (default 0.05)\n"
    "  --max-lost N        lost samples tolerated between two samples (default 0)\n"
    "  --average           hand over each cycle's mean instead of the newest sample\n"
    "  --force-limit N     limit on each force component [N] (default 5)\n"
    "  --torque-limit NM   limit on each torque component [N m] (default 0.5)\n"
    "  --tool-mass KG      tool mass [kg] (default 1.2)\n"
    "  --tool-cog X,Y,Z    tool centre of gravity, sensor frame [m] (default 0,0,0.08)\n"
    "  --q-deg Q1,...,Q7   LWA3 joint angles [deg] (default 0,30,0,60,0,45,0)\n"
    "  --no-bias           do not send the bias command\n"
    "simulator only (without --address):\n"
    "  --sim-drop SEQ            never send record SEQ\n"
    "  --sim-reorder SEQ         send record SEQ after its successor\n"
    "  --sim-silent-after N      fall silent after N records\n"
    "  --sim-status SEQ:WORD     send status WORD (e.g. 0x80020000) on record SEQ\n"
    "  --sim-xml FILE            serve this netftapi2.xml (default: Gamma SI-130-10, N, 7 kHz)\n"
    "  --help                    this text\n";

struct Options {
  std::optional<std::string> address;
  std::uint16_t port = netft::rdt_port;
  std::uint16_t http_port = 80;
  std::optional<std::string> config_xml;
  double duration = 1.5;
  double rate = 100.0;
  double timeout = 0.05;
  std::uint32_t max_lost = 0;
  bool average = false;
  bool bias = true;
  double force_limit = 5.0;
  double torque_limit = 0.5;
  double tool_mass = 1.2;
  fs::Vector3 tool_cog{0.0, 0.0, 0.08};
  Arm::JointVector q_deg = (Arm::JointVector() << 0, 30, 0, 60, 0, 45, 0).finished();
  std::vector<std::uint32_t> sim_drop;
  std::vector<std::uint32_t> sim_reorder;
  std::uint32_t sim_silent_after = 0;
  std::vector<netft::StatusWindow> sim_status;
  std::optional<std::string> sim_xml;
};

int usage_error(const std::string& message) {
  std::fprintf(stderr, "netft_monitor: %s (see --help)\n", message.c_str());
  return 2;
}

// Parses argv into `o`; returns -1 to go on, else the exit code.
int parse(int argc, char** argv, Options& o) {
  bool sim_option = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--help") {
      std::fputs(usage, stdout);
      return 0;
    }
    if (a == "--average") {
      o.average = true;
      continue;
    }
    if (a == "--no-bias") {
      o.bias = false;
      continue;
    }
    const bool takes_value = a == "--address" || a == "--port" || a == "--http-port" ||
                             a == "--config-xml" || a == "--duration" || a == "--rate" ||
                             a == "--timeout" || a == "--max-lost" || a == "--force-limit" ||
                             a == "--torque-limit" || a == "--tool-mass" || a == "--tool-cog" ||
                             a == "--q-deg" || a == "--sim-drop" || a == "--sim-reorder" ||
                             a == "--sim-silent-after" || a == "--sim-status" || a == "--sim-xml";
    if (!takes_value) {
      return usage_error("unknown option '" + std::string(a) + "'");
    }
    if (i + 1 >= argc || std::string_view(argv[i + 1]).rfind("--", 0) == 0) {
      return usage_error(std::string(a) + " needs a value");
    }
    const std::string_view v = argv[++i];
    const std::string name(a);
    const auto positive = [&](double& out) {
      const auto x = hw::cli::number(v);
      if (!x || !(*x > 0.0)) {
        return usage_error(name + ": '" + std::string(v) + "' is not a number > 0");
      }
      out = *x;
      return -1;
    };
    const auto port = [&](std::uint16_t& out) {
      const auto x = hw::cli::unsigned_number(v, 65535);
      if (!x || *x == 0) {
        return usage_error(name + ": '" + std::string(v) + "' is not a port (1..65535)");
      }
      out = static_cast<std::uint16_t>(*x);
      return -1;
    };
    const auto count = [&](std::uint32_t& out) {
      const auto x = hw::cli::unsigned_number(v, 0xFFFFFFFFULL);
      if (!x) {
        return usage_error(name + ": '" + std::string(v) + "' is not a whole number >= 0");
      }
      out = static_cast<std::uint32_t>(*x);
      return -1;
    };
    int r = -1;
    if (a == "--address") {
      o.address = std::string(v);
    } else if (a == "--port") {
      r = port(o.port);
    } else if (a == "--http-port") {
      r = port(o.http_port);
    } else if (a == "--config-xml") {
      o.config_xml = std::string(v);
    } else if (a == "--duration") {
      r = positive(o.duration);
    } else if (a == "--rate") {
      r = positive(o.rate);
    } else if (a == "--timeout") {
      r = positive(o.timeout);
    } else if (a == "--max-lost") {
      r = count(o.max_lost);
    } else if (a == "--force-limit") {
      r = positive(o.force_limit);
    } else if (a == "--torque-limit") {
      r = positive(o.torque_limit);
    } else if (a == "--tool-mass") {
      const auto x = hw::cli::number(v);
      if (!x || *x < 0.0) {
        return usage_error("--tool-mass: '" + std::string(v) + "' is not a mass >= 0 [kg]");
      }
      o.tool_mass = *x;
    } else if (a == "--tool-cog" || a == "--q-deg") {
      std::string error;
      const std::vector<double> xs = hw::cli::list(v, error);
      const std::size_t want = a == "--tool-cog" ? 3 : static_cast<std::size_t>(Arm::dof);
      if (xs.empty()) {
        return usage_error(name + ": " + error);
      }
      if (xs.size() != want) {
        return usage_error(name + ": expected " + std::to_string(want) + " values, got " +
                           std::to_string(xs.size()));
      }
      for (std::size_t k = 0; k < want; ++k) {
        (a == "--tool-cog" ? o.tool_cog(static_cast<Eigen::Index>(k))
                           : o.q_deg(static_cast<Eigen::Index>(k))) = xs[k];
      }
    } else if (a == "--sim-xml") {
      o.sim_xml = std::string(v);
      sim_option = true;
    } else if (a == "--sim-drop" || a == "--sim-reorder") {
      std::uint32_t seq = 0;
      r = count(seq);
      (a == "--sim-drop" ? o.sim_drop : o.sim_reorder).push_back(seq);
      sim_option = true;
    } else if (a == "--sim-silent-after") {
      r = count(o.sim_silent_after);
      sim_option = true;
    } else if (a == "--sim-status") {
      const std::size_t colon = v.find(':');
      const auto seq = hw::cli::unsigned_number(v.substr(0, colon), 0xFFFFFFFFULL);
      const auto word = colon == std::string_view::npos
                            ? std::nullopt
                            : hw::cli::unsigned_number(v.substr(colon + 1), 0xFFFFFFFFULL);
      if (!seq || !word) {
        return usage_error("--sim-status: expected SEQ:WORD, e.g. 3000:0x80020000");
      }
      o.sim_status.push_back({static_cast<std::uint32_t>(*seq), static_cast<std::uint32_t>(*seq),
                              static_cast<std::uint32_t>(*word)});
      sim_option = true;
    }
    if (r >= 0) {
      return r;
    }
  }
  if (sim_option && o.address) {
    return usage_error("--sim-* options drive the built-in simulator; drop --address to use it");
  }
  return -1;
}

std::string flag_text(const fs::HealthFlags& s, const netft::NetFtCycle& c) {
  std::string t;
  const auto add = [&](const std::string& x) { t += (t.empty() ? "" : ", ") + x; };
  if (s.has(fs::HealthFlag::stale)) {
    add("stale: " + std::string(fs::to_string(c.stale_reason)) +
        (c.lost > 0 ? ", " + std::to_string(c.lost) + " lost" : "") +
        (c.out_of_order > 0 ? ", " + std::to_string(c.out_of_order) + " out of order" : ""));
  }
  if (s.has(fs::HealthFlag::device_fault)) {
    add("device_fault");
  }
  if (s.has(fs::HealthFlag::saturated)) {
    add("saturated" + (s.component >= 0 ? " axis " + std::to_string(s.component) : ""));
  }
  if (s.has(fs::HealthFlag::not_finite)) {
    add("not_finite");
  }
  return t;
}

std::optional<std::string> read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return std::nullopt;
  }
  std::string s;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    s.append(buf, n);
  }
  std::fclose(f);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const int r = parse(argc, argv, o); r >= 0) {
    return r;
  }

  // The arm's pose and the wrist sensor on its flange, with the tool.
  const Arm::JointVector q = o.q_deg.unaryExpr([](double d) { return fs::units::from_deg(d); });
  fs::ChainState<Arm> state{Arm{}};
  if (!state.update(q)) {
    std::fprintf(stderr, "netft_monitor: joint angles not finite\n");
    return 1;
  }
  const fs::ToolLoad tool{o.tool_mass, o.tool_cog};

  // The device: the built-in loopback simulator, or the sensor at --address.
  std::unique_ptr<netft::NetFtSimulator> sim;
  fs::Expected<hw::SocketAddress> sensor = hw::SocketAddress::loopback_v4(0);
  hw::SocketAddress http = hw::SocketAddress::loopback_v4(0);
  if (o.address) {
    sensor = hw::SocketAddress::parse(*o.address, o.port);
    auto h = hw::SocketAddress::parse(*o.address, o.http_port);
    if (!sensor || !h) {
      return usage_error("--address: " + (sensor ? h.error() : sensor.error()).message);
    }
    http = *h;
  } else {
    // Simulated sensor: a Gamma SI-130-10 configuration (shared/data/sensors/ati_gamma.csv),
    // 1e6 counts per N and per N m, 7 kHz; reading = offset + tool weight + push + noise.
    const auto& r = fs::ati_gamma_si_130_10.limit_fn;
    netft::NetFtSimulatorOptions s;
    s.config_xml = netft::make_netft_config_xml(1e6, 1e6, "N", "Nm", r, 7000.0);
    if (o.sim_xml) {
      const auto text = read_file(*o.sim_xml);
      if (!text) {
        std::fprintf(stderr, "netft_monitor: cannot open '%s'\n", o.sim_xml->c_str());
        return 1;
      }
      s.config_xml = *text;
    }
    const auto wrist =
        Wrist::make(Arm::flange, fs::Isometry3::Identity(), fs::ati_gamma_si_130_10, tool);
    if (!wrist) {
      std::fprintf(stderr, "netft_monitor: %s\n", wrist.error().message.c_str());
      return 1;
    }
    s.offset << 3.0, -2.0, 5.0, 0.10, -0.20, 0.05;  // an unbiased sensor's zero [N, N m]
    s.load = wrist->internal(state, fs::Payload{});
    const fs::Vector3 f(0.0, 0.0, 12.0);   // a 12 N push on the tool ...
    const fs::Vector3 p(0.05, 0.0, 0.10);  // ... at this point of the sensor frame [m]
    fs::Vector6 push;
    push << f, p.cross(f);
    s.segments.push_back({0.8, 1.1, push});
    s.force_noise = 0.05;
    s.torque_noise = 0.002;
    s.drop = o.sim_drop;
    s.reorder = o.sim_reorder;
    s.silent_after = o.sim_silent_after;
    s.status = o.sim_status;
    s.max_duration = o.duration + 5.0;
    auto started = netft::NetFtSimulator::start(std::move(s));
    if (!started) {
      std::fprintf(stderr, "netft_monitor: %s\n", started.error().what().c_str());
      return 1;
    }
    sim = std::move(*started);
    sensor = sim->rdt_address();
    http = hw::SocketAddress::loopback_v4(sim->http_port());
    std::printf("loopback simulator: RDT %s, HTTP port %u\n", sensor->to_string().c_str(),
                static_cast<unsigned>(sim->http_port()));
  }

  // The configuration from the device (or a file): counts per unit and ratings.
  fs::Expected<netft::NetFtConfig> config = netft::NetFtConfig{};
  if (o.config_xml) {
    const auto text = read_file(*o.config_xml);
    if (!text) {
      std::fprintf(stderr, "netft_monitor: cannot open '%s'\n", o.config_xml->c_str());
      return 1;
    }
    config = netft::parse_netft_config(*text);
  } else {
    config = netft::fetch_netft_config(http, 2.0);
  }
  if (!config) {
    std::fprintf(stderr, "netft_monitor: %s\n", config.error().what().c_str());
    return 1;
  }
  std::printf("sensor: %.0f counts/N, %.0f counts/(N m), RDT %.0f Hz, Fz rating %.0f N\n",
              config->counts_per_force, config->counts_per_torque, config->rdt_rate,
              config->range.limit_fn[2]);
  const auto wrist = Wrist::make(Arm::flange, fs::Isometry3::Identity(), config->range, tool);
  if (!wrist) {
    std::fprintf(stderr, "netft_monitor: %s\n", wrist.error().message.c_str());
    return 1;
  }
  fs::Vector6 limit;
  limit << fs::Vector3::Constant(o.force_limit), fs::Vector3::Constant(o.torque_limit);
  const auto limits = hw::ComponentLimits<6>::make(limit);
  if (!limits) {
    std::fprintf(stderr, "netft_monitor: %s\n", limits.error().message.c_str());
    return 1;
  }

  netft::NetFtClientOptions co;
  co.sensor = *sensor;
  co.counts_per_force = config->counts_per_force;
  co.counts_per_torque = config->counts_per_torque;
  co.guard = {o.max_lost, o.timeout};
  co.handover = o.average ? netft::Handover::cycle_average : netft::Handover::newest;
  auto client = netft::NetFtClient::open(co);
  if (!client) {
    std::fprintf(stderr, "netft_monitor: %s\n", client.error().what().c_str());
    return 1;
  }
  if (const auto s = client->start_streaming(); !s) {
    std::fprintf(stderr, "netft_monitor: %s\n", s.error().what().c_str());
    return 1;
  }
  if (!client->wait(1.0)) {
    std::fprintf(stderr,
                 "netft_monitor: no data from %s within 1 s (UDP %u); check the "
                 "address and that RDT is enabled\n",
                 sensor->to_string().c_str(), static_cast<unsigned>(sensor->port()));
    return 1;
  }

  // Bias with the tool at this pose: the device's zero then holds the offset and the tool
  // weight at q_bias, so the compensation below is the tool weight's change since then.
  const fs::Vector6 tool_at_bias = wrist->internal(state, fs::Payload{});
  if (o.bias) {
    if (const auto s = client->bias(); !s) {
      std::fprintf(stderr, "netft_monitor: %s\n", s.error().what().c_str());
      return 1;
    }
    // Records already in flight are unbiased: let them pass (a sensor on a direct link
    // answers within a millisecond; the margin covers a busy machine running the simulator).
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  (void)client->poll(hw::monotonic_seconds());

  const double period = 1.0 / o.rate;
  const double t0 = hw::monotonic_seconds();
  hw::Verdict shown = hw::Verdict::ok;
  bool first = true;
  std::size_t cycles = 0;
  std::size_t counts[4] = {0, 0, 0, 0};
  for (double next = t0 + period;; next += period) {
    const double wake = next - hw::monotonic_seconds();
    if (wake > 0.0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(wake));
    }
    const double now = hw::monotonic_seconds();
    if (now - t0 > o.duration) {
      break;
    }
    const netft::NetFtCycle c = client->poll(now);
    const fs::HealthFlags status = wrist->check(c.sample);
    // A moving arm updates the state each cycle; this one holds still at q.
    const fs::Vector6 tool_now = wrist->internal(state, fs::Payload{});
    const fs::Vector6 isolated =
        c.sample.value - (tool_now - (o.bias ? tool_at_bias : fs::Vector6::Zero()));
    const hw::CheckResult r = limits->check(isolated, status.ok(), hw::Verdict::contact);
    ++cycles;
    ++counts[static_cast<int>(r.verdict)];
    if (first || r.verdict != shown) {
      std::printf("t=%.3f s  verdict %s", now - t0, std::string(fs::to_string(r.verdict)).c_str());
      if (r.verdict == hw::Verdict::sensor_fault) {
        std::printf(" (%s)", flag_text(status, c).c_str());
      } else if (r.component >= 0) {
        std::printf(" (largest: axis %d at %.2f x its limit)", r.component, r.ratio);
      }
      std::printf("\n");
      shown = r.verdict;
      first = false;
    }
  }
  (void)client->stop_streaming();
  const netft::NetFtTotals& t = client->totals();
  std::printf(
      "summary: %zu cycles: ok %zu, contact %zu, sensor_fault %zu; samples: %llu read, "
      "%llu skipped, %llu lost, %llu out of order, %llu rejected; max lag %.2f ms\n",
      cycles, counts[0], counts[1], counts[3], static_cast<unsigned long long>(t.records),
      static_cast<unsigned long long>(t.skipped), static_cast<unsigned long long>(t.lost),
      static_cast<unsigned long long>(t.out_of_order), static_cast<unsigned long long>(t.rejected),
      1000.0 * t.max_lag);
  return counts[3] > 0 ? 3 : 0;
}
