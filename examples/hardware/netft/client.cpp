#include "netft/client.hpp"

#include <cmath>
#include <limits>
#include <utility>

namespace forcesense::hardware::netft {

Expected<NetFtClient> NetFtClient::open(const NetFtClientOptions& options) {
  if (options.sensor.size() == 0 || options.sensor.port() == 0) {
    return make_error(Errc::invalid_argument, "Net F/T client: no sensor address and port");
  }
  if (!(options.counts_per_force > 0.0) || !(options.counts_per_torque > 0.0) ||
      !std::isfinite(options.counts_per_force) || !std::isfinite(options.counts_per_torque)) {
    return make_error(Errc::invalid_argument,
                      "Net F/T client: counts per force and per torque must be finite and > 0; "
                      "read them from the device's netftapi2.xml (cfgcpf, cfgcpt)");
  }
  if (options.max_datagrams_per_poll < 1) {
    return make_error(Errc::invalid_argument,
                      "Net F/T client: max_datagrams_per_poll must be >= 1");
  }
  auto guard = StaleGuard::make(options.guard);
  if (!guard) {
    return guard.error();
  }
  // A sensor on loopback (the simulator) is answered from loopback only; a real one from any
  // interface, since the route decides which one reaches it.
  SocketAddress local = SocketAddress::any_like(options.sensor);
  if (options.sensor.is_loopback()) {
    local = options.sensor.family() == AF_INET6 ? *SocketAddress::parse("::1", 0)
                                                : SocketAddress::loopback_v4(0);
  }
  auto socket = UdpSocket::bind(local, options.receive_buffer_bytes);
  if (!socket) {
    return socket.error();
  }
  return NetFtClient(options, std::move(*socket), *guard);
}

Status NetFtClient::send(RdtCommand command, std::uint32_t count) {
  const auto bytes = encode_request({command, count});
  return socket_.send_to(bytes, options_.sensor);
}

Status NetFtClient::start_streaming(std::uint32_t sample_count) {
  guard_.reset();
  totals_ = {};
  last_ = {};
  return send(RdtCommand::start_realtime, sample_count);
}

Status NetFtClient::stop_streaming() {
  return send(RdtCommand::stop_streaming, 0);
}

Status NetFtClient::bias() {
  return send(RdtCommand::set_software_bias, 0);
}

Vector6 NetFtClient::to_si(const std::array<std::int32_t, 6>& counts) const noexcept {
  Vector6 v;
  for (Eigen::Index i = 0; i < 6; ++i) {
    const double scale = i < 3 ? options_.counts_per_force : options_.counts_per_torque;
    v(i) = static_cast<double>(counts[static_cast<std::size_t>(i)]) / scale;
  }
  return v;
}

NetFtCycle NetFtClient::poll(double now) noexcept {
  NetFtCycle c;
  // Kernel arrival stamps (CLOCK_REALTIME) mapped onto the caller's clock, so that gaps are
  // judged between arrivals: a late control cycle does not make a streaming sensor look silent.
  const double to_caller = arrival_clock_.update(now, realtime_seconds());
  HealthFlags flags;
  Vector6 sum = Vector6::Zero();
  Vector6 newest = Vector6::Zero();
  std::uint32_t newest_seq = 0;
  double newest_stamp = now;
  bool drained = false;
  for (std::size_t k = 0; k < options_.max_datagrams_per_poll; ++k) {
    const Datagram d = socket_.receive(buffer_);
    if (d.status == ReceiveStatus::empty) {
      drained = true;
      break;
    }
    if (d.status == ReceiveStatus::error) {
      ++c.rejected;
      c.last_rejection = DatagramError::receive_failed;
      continue;
    }
    if (!options_.sensor.same_endpoint(d.from, d.from_len)) {
      ++c.rejected;
      c.last_rejection = DatagramError::foreign_source;
      continue;
    }
    if (d.size > buffer_.size()) {
      ++c.rejected;
      c.last_rejection = DatagramError::oversized;
      continue;
    }
    const RecordParse p = parse_record(std::span<const std::uint8_t>(buffer_.data(), d.size));
    if (!p.ok()) {
      ++c.rejected;
      c.last_rejection = p.error;
      continue;
    }
    ++c.received;
    const HealthFlags device = netft_status_flags(p.record.status);
    flags.bits |= device.bits;
    double stamp = d.arrival_realtime + to_caller;
    stamp = stamp < now ? stamp : now;
    const StaleCheck check = guard_.check(p.record.rdt_sequence, stamp);
    c.lost += check.lost;
    if (!check.ok()) {
      flags.set(HealthFlag::stale);
      if (c.stale_reason == StaleReason::none) {
        c.stale_reason = check.reason;
      }
    }
    if (check.reason == StaleReason::out_of_order) {
      ++c.out_of_order;
      continue;  // an older or repeated record: never handed over
    }
    newest = to_si(p.record.counts);
    sum += newest;
    newest_seq = p.record.rdt_sequence;
    newest_stamp = stamp;
    ++c.used;
  }
  c.backlog = !drained && socket_.wait_readable(0.0);

  if (c.used > 0) {
    c.fresh = true;
    last_.value = options_.handover == Handover::cycle_average
                      ? Vector6(sum / static_cast<double>(c.used))
                      : newest;
    c.skipped = options_.handover == Handover::cycle_average ? 0 : c.used - 1;
    if (options_.handover == Handover::newest) {
      c.used = 1;
    }
    last_.sequence = newest_seq;
    last_.stamp = newest_stamp;
    c.lag = now - newest_stamp;
  }
  // Flags describe this cycle only; a silent cycle past the time-out is stale.
  last_.status = flags;
  if (!c.fresh && guard_.is_stale(now)) {
    last_.status.set(HealthFlag::stale);
    if (c.stale_reason == StaleReason::none) {
      c.stale_reason = StaleReason::time_gap;
    }
  }
  c.sample = last_;

  totals_.records += c.received;
  totals_.skipped += c.skipped;
  totals_.lost += c.lost;
  totals_.out_of_order += c.out_of_order;
  totals_.rejected += c.rejected;
  totals_.max_lag = c.lag > totals_.max_lag ? c.lag : totals_.max_lag;
  return c;
}

}  // namespace forcesense::hardware::netft
