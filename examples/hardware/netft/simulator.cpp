#include "netft/simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <poll.h>
#include <random>
#include <time.h>
#include <utility>

#include "common/http.hpp"
#include "netft/rdt.hpp"

namespace forcesense::hardware::netft {

struct NetFtSimulator::Impl {
  NetFtSimulatorOptions o;
  NetFtConfig config;
  UdpSocket udp;
  std::optional<HttpResponder> http;
  std::mt19937 rng;
  std::normal_distribution<double> unit{0.0, 1.0};

  bool streaming = false;
  SocketAddress client;
  double t0 = 0.0;              // wall time streaming started [s]
  std::uint32_t seq = 0;        // last rdt_sequence generated
  std::uint32_t limit = 0;      // records requested (0: no limit)
  std::uint64_t generated = 0;  // records generated in this stream
  Vector6 bias = Vector6::Zero();
  bool holding = false;  // a record held back to be sent after its successor
  std::array<std::uint8_t, record_size> held{};

  Impl(NetFtSimulatorOptions options, NetFtConfig cfg, UdpSocket socket)
      : o(std::move(options)), config(std::move(cfg)), udp(std::move(socket)), rng(o.seed) {}

  static bool listed(const std::vector<std::uint32_t>& v, std::uint32_t s) noexcept {
    return std::find(v.begin(), v.end(), s) != v.end();
  }

  // The noiseless reading at stream time t [s], before the device's bias.
  [[nodiscard]] Vector6 truth(double t) const noexcept {
    Vector6 v = o.offset + o.load;
    for (const WrenchSegment& s : o.segments) {
      if (t >= s.start && t < s.end) {
        v += s.wrench;
      }
    }
    return v;
  }

  [[nodiscard]] double stream_time() const noexcept {
    return static_cast<double>(seq) / config.rdt_rate;
  }

  std::uint32_t status_of(std::uint32_t s) const noexcept {
    std::uint32_t word = 0;
    for (const StatusWindow& w : o.status) {
      if (s >= w.first && s <= w.last) {
        word |= w.status;
      }
    }
    return word;
  }

  static std::int32_t to_counts(double v) noexcept {
    constexpr double lo = std::numeric_limits<std::int32_t>::min();
    constexpr double hi = std::numeric_limits<std::int32_t>::max();
    const double r = std::round(v);
    return static_cast<std::int32_t>(r < lo ? lo : (r > hi ? hi : r));
  }

  // Generates the next record and sends it as the fault script says; returns records sent.
  int emit() noexcept {
    ++seq;
    ++generated;
    const double t = static_cast<double>(seq - 1) / config.rdt_rate;
    Vector6 v = truth(t) - bias;
    for (Eigen::Index i = 0; i < 6; ++i) {
      v(i) += (i < 3 ? o.force_noise : o.torque_noise) * unit(rng);
    }
    RdtRecord r;
    r.rdt_sequence = seq;
    r.ft_sequence = seq;
    r.status = status_of(seq);
    for (std::size_t i = 0; i < 6; ++i) {
      const double scale = i < 3 ? config.counts_per_force : config.counts_per_torque;
      r.counts[i] = to_counts(v(static_cast<Eigen::Index>(i)) * scale);
    }
    if (limit != 0 && generated >= limit) {
      streaming = false;
    }
    if (listed(o.drop, seq)) {
      return 0;
    }
    const auto bytes = encode_record(r);
    if (listed(o.reorder, seq) && !holding) {
      held = bytes;
      holding = true;
      return 0;
    }
    int n = udp.send_raw(bytes, client) ? 1 : 0;
    if (listed(o.duplicate, seq)) {
      n += udp.send_raw(bytes, client) ? 1 : 0;
    }
    if (holding) {
      holding = false;
      n += udp.send_raw(held, client) ? 1 : 0;
    }
    return n;
  }
};

Expected<std::unique_ptr<NetFtSimulator>> NetFtSimulator::start(NetFtSimulatorOptions options) {
  auto config = parse_netft_config(options.config_xml);
  if (!config) {
    return make_error(config.error().code, "Net F/T simulator: " + config.error().message);
  }
  if (!(options.max_duration > 0.0) || !std::isfinite(options.max_duration)) {
    return make_error(Errc::invalid_argument,
                      "Net F/T simulator: max_duration must be finite and > 0 s");
  }
  auto udp = UdpSocket::bind(SocketAddress::loopback_v4(options.rdt_port));
  if (!udp) {
    return udp.error();
  }
  auto local = udp->local_address();
  if (!local) {
    return local.error();
  }
  auto impl = std::make_unique<Impl>(std::move(options), *config, std::move(*udp));
  if (impl->o.serve_http) {
    auto http = HttpResponder::listen(SocketAddress::loopback_v4(impl->o.http_port),
                                      "/netftapi2.xml", impl->o.config_xml, "text/xml");
    if (!http) {
      return http.error();
    }
    impl->http.emplace(std::move(*http));
  }
  std::unique_ptr<NetFtSimulator> sim(new NetFtSimulator(std::move(impl)));
  sim->rdt_address_ = *local;
  sim->http_port_ = sim->impl_->http ? sim->impl_->http->port() : 0;
  sim->config_ = *config;
  sim->running_ = true;
  sim->thread_ = std::thread([s = sim.get()] { s->run(); });
  return sim;
}

NetFtSimulator::NetFtSimulator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

NetFtSimulator::~NetFtSimulator() {
  stop();
}

void NetFtSimulator::stop() noexcept {
  stop_ = true;
  if (thread_.joinable()) {
    thread_.join();
  }
}

void NetFtSimulator::run() noexcept {
  Impl& m = *impl_;
  const double started = monotonic_seconds();
  std::array<std::uint8_t, 64> buf{};
  std::uint64_t total = 0;
  while (!stop_) {
    const double now = monotonic_seconds();
    if (now - started > m.o.max_duration || total >= m.o.max_records) {
      break;
    }
    // Wake at least every millisecond while streaming (records go out in bursts of
    // rate/1000), every 5 ms otherwise.
    std::array<pollfd, 2> fds{pollfd{m.udp.fd(), POLLIN, 0},
                              pollfd{m.http ? m.http->fd() : -1, POLLIN, 0}};
    const timespec wait{0, m.streaming ? 1000000L : 5000000L};
    ::ppoll(fds.data(), m.http ? 2 : 1, &wait, nullptr);

    for (int k = 0; k < 64; ++k) {
      const Datagram d = m.udp.receive(buf);
      if (d.status != ReceiveStatus::datagram) {
        break;
      }
      if (d.size > buf.size()) {
        continue;  // a real sensor ignores what it cannot parse
      }
      const RequestParse p = parse_request(std::span<const std::uint8_t>(buf.data(), d.size));
      if (!p.ok()) {
        continue;
      }
      ++requests_;
      switch (p.request.command) {
        case RdtCommand::start_realtime:
        case RdtCommand::start_buffered:
          m.streaming = true;
          m.client = SocketAddress::from_native(d.from, d.from_len);
          m.t0 = monotonic_seconds();
          m.seq = 0;
          m.generated = 0;
          m.limit = p.request.sample_count;
          m.holding = false;
          break;
        case RdtCommand::stop_streaming:
          m.streaming = false;
          break;
        case RdtCommand::set_software_bias:
          m.bias = m.truth(m.stream_time());
          ++biases_;
          break;
        case RdtCommand::reset_threshold_latch:
          break;
      }
    }
    if (m.http && (fds[1].revents & POLLIN) != 0) {
      m.http->serve_one(0.5);
    }
    if (m.streaming) {
      const double t = monotonic_seconds() - m.t0;
      const auto due = static_cast<std::uint64_t>(std::floor(t * m.config.rdt_rate)) + 1;
      // Bounded burst: a stalled thread catches up over a few wake-ups, not in one flood.
      for (int k = 0; k < 2000 && m.streaming && m.generated < due; ++k) {
        if (m.o.silent_after != 0 && m.generated >= m.o.silent_after) {
          break;  // the device has gone quiet: nothing more is sent
        }
        sent_ += static_cast<std::uint64_t>(m.emit());
        ++total;
      }
    }
  }
  running_ = false;
}

}  // namespace forcesense::hardware::netft
