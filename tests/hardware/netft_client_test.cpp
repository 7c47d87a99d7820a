// The Net F/T RDT client (examples/hardware/netft/client.hpp): against a scripted sender for
// exact checks, and against the loopback simulator (netft/simulator.hpp) end to end. Loopback
// only, ephemeral ports, every wait bounded.
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include "common/http.hpp"
#include "common/udp.hpp"
#include "netft/client.hpp"
#include "netft/config.hpp"
#include "netft/rdt.hpp"
#include "netft/simulator.hpp"
#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

namespace hw = forcesense::hardware;
namespace netft = forcesense::hardware::netft;
using Catch::Matchers::WithinAbs;
using forcesense::HealthFlag;
using forcesense::StaleReason;
using forcesense::Vector6;

namespace {

// A fake sensor: a socket on 127.0.0.1 that sends records to the client.
struct FakeSensor {
  hw::UdpSocket socket = std::move(*hw::UdpSocket::bind(hw::SocketAddress::loopback_v4(0)));
  hw::SocketAddress address = *socket.local_address();
};

netft::NetFtClient make_client(const hw::SocketAddress& sensor,
                               netft::Handover handover = netft::Handover::newest,
                               double timeout = 1.0) {
  netft::NetFtClientOptions o;
  o.sensor = sensor;
  o.counts_per_force = 1e6;
  o.counts_per_torque = 1e6;
  o.guard = {0, timeout};
  o.handover = handover;
  auto c = netft::NetFtClient::open(o);
  REQUIRE(c);
  return std::move(*c);
}

hw::SocketAddress client_address(const netft::NetFtClient& c) {
  return hw::SocketAddress::loopback_v4(c.local_address()->port());
}

void send_record(const hw::UdpSocket& from,
                 const hw::SocketAddress& to,
                 std::uint32_t seq,
                 std::int32_t fx = 0,
                 std::uint32_t status = 0) {
  netft::RdtRecord r;
  r.rdt_sequence = seq;
  r.ft_sequence = seq;
  r.status = status;
  r.counts = {fx, 2000000, -3000000, 1000, -2000, 500};
  REQUIRE(from.send_to(netft::encode_record(r), to));
}

std::string sim_xml() {
  return netft::make_netft_config_xml(1e6, 1e6, "N", "Nm", {130, 130, 400, 10, 10, 10}, 7000.0);
}

}  // namespace

TEST_CASE("the client sends start, bias and stop requests byte for byte",
          "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  CHECK(client.local_address()->is_loopback());  // a loopback sensor is answered from loopback
  REQUIRE(client.start_streaming(0x00012345U));
  REQUIRE(client.bias());
  REQUIRE(client.stop_streaming());
  std::array<std::uint8_t, 64> buf{};
  const std::array<netft::RdtRequest, 3> expected{
      netft::RdtRequest{netft::RdtCommand::start_realtime, 0x00012345U},
      netft::RdtRequest{netft::RdtCommand::set_software_bias, 0},
      netft::RdtRequest{netft::RdtCommand::stop_streaming, 0}};
  for (const auto& want : expected) {
    REQUIRE(sensor.socket.wait_readable(1.0));
    const hw::Datagram d = sensor.socket.receive(buf);
    REQUIRE(d.status == hw::ReceiveStatus::datagram);
    REQUIRE(d.size == netft::request_size);
    const auto bytes = netft::encode_request(want);
    CHECK(std::equal(bytes.begin(), bytes.end(), buf.begin()));
  }
}

TEST_CASE("the client never biases by itself", "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  REQUIRE(client.start_streaming());
  const auto to = client_address(client);
  for (std::uint32_t s = 1; s <= 20; ++s) {
    send_record(sensor.socket, to, s);
    (void)client.wait(1.0);
    (void)client.poll(0.001 * s);
  }
  std::array<std::uint8_t, 64> buf{};
  REQUIRE(sensor.socket.wait_readable(1.0));
  const hw::Datagram d = sensor.socket.receive(buf);
  REQUIRE(d.size == netft::request_size);
  CHECK(netft::parse_request(std::span<const std::uint8_t>(buf.data(), d.size)).request.command ==
        netft::RdtCommand::start_realtime);
  CHECK_FALSE(sensor.socket.wait_readable(0.05));  // nothing else: no bias, no stop
}

TEST_CASE("the client drains a burst and hands over the newest record",
          "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  const auto to = client_address(client);
  for (std::uint32_t s = 1; s <= 50; ++s) {
    send_record(sensor.socket, to, s, static_cast<std::int32_t>(1000 * s));
  }
  REQUIRE(client.wait(1.0));
  const double now = hw::monotonic_seconds();
  const netft::NetFtCycle c = client.poll(now);
  INFO("stale reason " << forcesense::to_string(c.stale_reason) << ", flags 0x" << std::hex
                       << c.sample.status.bits << std::dec << ", lag " << c.lag << " s");
  CHECK(c.fresh);
  CHECK(c.received == 50);
  CHECK(c.skipped == 49);
  CHECK(c.used == 1);
  CHECK(c.lost == 0);
  CHECK(c.sample.status.ok());
  CHECK(c.sample.sequence == 50);
  CHECK(c.sample.stamp <= now);  // the arrival time on the caller's clock
  CHECK(c.sample.stamp > now - 1.0);
  CHECK_THAT(c.lag, WithinAbs(now - c.sample.stamp, 1e-12));
  CHECK_THAT(c.sample.value(0), WithinAbs(0.05, 1e-15));  // 50000 counts / 1e6 counts per N
  CHECK_THAT(c.sample.value(1), WithinAbs(2.0, 1e-15));
  CHECK_THAT(c.sample.value(2), WithinAbs(-3.0, 1e-15));
  CHECK_THAT(c.sample.value(3), WithinAbs(0.001, 1e-15));
  CHECK(c.lag >= 0.0);
  CHECK(c.lag < 1.0);
  CHECK_FALSE(c.backlog);
  CHECK(client.totals().skipped == 49);
}

TEST_CASE("the client can hand over the mean of a cycle's records", "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address, netft::Handover::cycle_average);
  const auto to = client_address(client);
  for (std::uint32_t s = 1; s <= 4; ++s) {
    send_record(sensor.socket, to, s, static_cast<std::int32_t>(1000 * s));
  }
  REQUIRE(client.wait(1.0));
  const netft::NetFtCycle c = client.poll(hw::monotonic_seconds());
  CHECK(c.used == 4);
  CHECK(c.skipped == 0);
  CHECK_THAT(c.sample.value(0), WithinAbs(0.0025, 1e-15));  // mean of 1..4 thousand counts
  CHECK(c.sample.sequence == 4);
}

TEST_CASE("a lost record makes the cycle's sample stale and is counted",
          "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  const auto to = client_address(client);
  send_record(sensor.socket, to, 1);
  send_record(sensor.socket, to, 2);
  REQUIRE(client.wait(1.0));
  CHECK(client.poll(hw::monotonic_seconds()).sample.status.ok());
  send_record(sensor.socket, to, 4);  // 3 lost
  REQUIRE(client.wait(1.0));
  const auto c = client.poll(hw::monotonic_seconds());
  CHECK(c.fresh);
  CHECK_FALSE(c.sample.status.ok());
  CHECK(c.sample.status.has(HealthFlag::stale));
  CHECK(c.stale_reason == StaleReason::sequence_gap);
  CHECK(c.lost == 1);
  send_record(sensor.socket, to, 5);
  REQUIRE(client.wait(1.0));
  CHECK(client.poll(hw::monotonic_seconds())
            .sample.status.ok());  // the next in-order record is fine again
  CHECK(client.totals().lost == 1);
}

TEST_CASE("repeated and older records are dropped, counted and flag the cycle",
          "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  const auto to = client_address(client);
  send_record(sensor.socket, to, 1, 1000);
  send_record(sensor.socket, to, 2, 2000);
  send_record(sensor.socket, to, 3, 3000);
  send_record(sensor.socket, to, 3, 9000);  // duplicate
  send_record(sensor.socket, to, 2, 9000);  // reordered
  REQUIRE(client.wait(1.0));
  const auto c = client.poll(hw::monotonic_seconds());
  CHECK(c.received == 5);
  CHECK(c.out_of_order == 2);
  CHECK(c.sample.sequence == 3);
  CHECK_THAT(c.sample.value(0), WithinAbs(0.003, 1e-15));  // never the stale 9000
  CHECK(c.sample.status.has(HealthFlag::stale));
  CHECK(c.stale_reason == StaleReason::out_of_order);
}

TEST_CASE("the device status word sets the sample flags", "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  const auto to = client_address(client);
  send_record(sensor.socket, to, 1, 0, 0x80020000U);  // error summary + saturation
  REQUIRE(client.wait(1.0));
  const auto bad = client.poll(hw::monotonic_seconds());
  CHECK_FALSE(bad.sample.status.ok());
  CHECK(bad.sample.status.has(HealthFlag::device_fault));
  CHECK(bad.sample.status.has(HealthFlag::saturated));
  send_record(sensor.socket, to, 2, 0, 0x00010000U);  // latched monitor only: informational
  REQUIRE(client.wait(1.0));
  const auto latched = client.poll(hw::monotonic_seconds());
  CHECK(latched.sample.status.ok());
  CHECK(latched.sample.status.has(HealthFlag::monitor_latched));
  // A fault on a skipped record of the cycle still flags the handed-over sample.
  send_record(sensor.socket, to, 3, 0, 0x00004000U);
  send_record(sensor.socket, to, 4, 0, 0);
  REQUIRE(client.wait(1.0));
  const auto skipped = client.poll(hw::monotonic_seconds());
  CHECK(skipped.sample.sequence == 4);
  CHECK(skipped.sample.status.has(HealthFlag::device_fault));
}

TEST_CASE("a silent sensor is stale after the receive time-out, never ok",
          "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address, netft::Handover::newest, 0.5);
  // Nothing received yet: stale from the first cycle.
  const auto none = client.poll(0.0);
  CHECK_FALSE(none.fresh);
  CHECK(none.sample.status.has(HealthFlag::stale));
  send_record(sensor.socket, client_address(client), 1);
  REQUIRE(client.wait(1.0));
  CHECK(client.poll(1.0).sample.status.ok());
  const auto within = client.poll(1.25);  // within the 0.5 s time-out: old but not yet stale
  CHECK_FALSE(within.fresh);
  CHECK(within.sample.status.ok());
  const auto late = client.poll(1.6);
  CHECK_FALSE(late.fresh);
  CHECK_FALSE(late.sample.status.ok());
  CHECK(late.sample.status.has(HealthFlag::stale));
  CHECK(late.stale_reason == StaleReason::time_gap);
}

TEST_CASE("truncated, oversized and foreign datagrams are rejected with a reason",
          "[hardware][netft][client]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  const auto to = client_address(client);
  const std::vector<std::uint8_t> short_one(10, 0xAB);
  const std::vector<std::uint8_t> long_one(37, 0xAB);
  const std::vector<std::uint8_t> huge(2000, 0xAB);
  REQUIRE(sensor.socket.send_to(short_one, to));
  REQUIRE(client.wait(1.0));
  auto c = client.poll(hw::monotonic_seconds());
  CHECK(c.rejected == 1);
  CHECK(c.last_rejection == netft::DatagramError::truncated);
  CHECK_FALSE(c.fresh);
  CHECK_FALSE(c.sample.status.ok());  // nothing valid ever arrived
  REQUIRE(sensor.socket.send_to(long_one, to));
  REQUIRE(sensor.socket.send_to(huge, to));
  REQUIRE(client.wait(1.0));
  c = client.poll(hw::monotonic_seconds());
  CHECK(c.rejected == 2);
  CHECK(c.last_rejection == netft::DatagramError::oversized);
  CHECK(c.received == 0);
  // A well-formed record from another sender is not the sensor's.
  FakeSensor other;
  send_record(other.socket, to, 1);
  REQUIRE(client.wait(1.0));
  c = client.poll(hw::monotonic_seconds());
  CHECK(c.rejected == 1);
  CHECK(c.last_rejection == netft::DatagramError::foreign_source);
  CHECK_FALSE(c.fresh);
  CHECK(client.totals().rejected == 4);
}

TEST_CASE("the client's poll allocates nothing", "[hardware][netft][client][realtime]") {
  FakeSensor sensor;
  auto client = make_client(sensor.address);
  const auto to = client_address(client);
  std::vector<std::array<std::uint8_t, 36>> records;
  for (std::uint32_t s = 1; s <= 400; ++s) {
    netft::RdtRecord r;
    r.rdt_sequence = s;
    r.status = s % 50 == 0 ? 0x80000000U : 0U;
    records.push_back(netft::encode_record(r));
  }
  const std::vector<std::uint8_t> junk(5, 0);
  double t = 0.0;
  (void)client.poll(t);  // warm-up
  const forcesense::test::AllocationCounter counter;
  std::size_t used = 0;
  for (std::size_t k = 0; k < records.size(); k += 4) {
    for (std::size_t j = k; j < k + 4; ++j) {
      (void)sensor.socket.send_raw(records[j == k + 2 ? k : j], to);  // a duplicate each cycle
    }
    (void)sensor.socket.send_raw(junk, to);
    (void)client.wait(1.0);
    t += 0.01;
    const auto c = client.poll(t);
    used += c.used;
    forcesense::test::escape(&c);
  }
  CHECK(counter.count() == 0);
  CHECK(used > 50);
}

TEST_CASE("the client reads the simulator's scripted wrench after fetching its XML over HTTP",
          "[hardware][netft][client][simulator]") {
  netft::NetFtSimulatorOptions o;
  o.config_xml = sim_xml();
  o.offset << 1.0, -2.0, 3.0, 0.1, -0.2, 0.3;
  o.load << 0.0, 0.0, -11.8, 0.5, 0.0, 0.0;
  o.max_duration = 5.0;
  auto sim = netft::NetFtSimulator::start(o);
  REQUIRE(sim);
  REQUIRE((*sim)->rdt_address().is_loopback());
  const auto page =
      hw::http_get(hw::SocketAddress::loopback_v4((*sim)->http_port()), "/netftapi2.xml", 2.0);
  REQUIRE(page);
  CHECK(netft::active_configuration(*page) == 0);
  // The active configuration's page (?index=0), as a real sensor is read.
  const auto config =
      netft::fetch_netft_config(hw::SocketAddress::loopback_v4((*sim)->http_port()), 2.0);
  REQUIRE(config);
  CHECK(config->rdt_rate == 7000.0);
  const auto missing =
      hw::http_get(hw::SocketAddress::loopback_v4((*sim)->http_port()), "/other.xml", 2.0);
  CHECK_FALSE(missing);

  netft::NetFtClientOptions co;
  co.sensor = (*sim)->rdt_address();
  co.counts_per_force = config->counts_per_force;
  co.counts_per_torque = config->counts_per_torque;
  co.guard = {0, 1.0};
  auto client = netft::NetFtClient::open(co);
  REQUIRE(client);
  REQUIRE(client->start_streaming());
  REQUIRE(client->wait(2.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto c = client->poll(hw::monotonic_seconds());
  REQUIRE(c.fresh);
  CHECK(c.sample.status.ok());
  const Vector6 expected = o.offset + o.load;
  for (Eigen::Index i = 0; i < 6; ++i) {
    CHECK_THAT(c.sample.value(i), WithinAbs(expected(i), 1e-6));  // 1 count, no noise
  }
  // Software bias: the device subtracts its reading from then on; the client never does.
  REQUIRE(client->bias());
  // Records in flight when the command arrives are still unbiased: poll until the zero shows
  // (within a second; the simulator handles the command within a few milliseconds).
  netft::NetFtCycle biased;
  for (const double t_end = hw::monotonic_seconds() + 1.0; hw::monotonic_seconds() < t_end;) {
    (void)client->wait(0.1);
    biased = client->poll(hw::monotonic_seconds());
    if (biased.fresh && biased.sample.value.cwiseAbs().maxCoeff() < 1e-5) {
      break;
    }
  }
  REQUIRE(biased.fresh);
  CHECK(biased.sample.status.ok());
  CHECK(biased.sample.value.cwiseAbs().maxCoeff() < 1e-5);
  CHECK((*sim)->bias_requests() == 1);
  REQUIRE(client->stop_streaming());
}

namespace {
// Polls the simulator every 5 ms until `done(cycle)` or the time limit; returns the match.
template <class Done>
std::optional<netft::NetFtCycle> poll_until(netft::NetFtClient& client, double limit, Done done) {
  const double t_end = hw::monotonic_seconds() + limit;
  while (hw::monotonic_seconds() < t_end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto c = client.poll(hw::monotonic_seconds());
    if (done(c)) {
      return c;
    }
  }
  return std::nullopt;
}

std::unique_ptr<netft::NetFtSimulator> start_sim(netft::NetFtSimulatorOptions o) {
  o.config_xml = sim_xml();
  o.force_noise = 0.05;
  o.torque_noise = 0.002;
  o.max_duration = 5.0;
  auto sim = netft::NetFtSimulator::start(std::move(o));
  REQUIRE(sim);
  return std::move(*sim);
}

netft::NetFtClient connect(const netft::NetFtSimulator& sim,
                           double timeout,
                           std::size_t max_per_poll = 4096) {
  netft::NetFtClientOptions co;
  co.sensor = sim.rdt_address();
  co.counts_per_force = sim.config().counts_per_force;
  co.counts_per_torque = sim.config().counts_per_torque;
  co.guard = {0, timeout};
  co.max_datagrams_per_poll = max_per_poll;
  auto c = netft::NetFtClient::open(co);
  REQUIRE(c);
  REQUIRE(c->start_streaming());
  REQUIRE(c->wait(2.0));
  return std::move(*c);
}
}  // namespace

TEST_CASE("a packet the simulator drops ends in a reported fault, never a stale ok",
          "[hardware][netft][client][simulator]") {
  netft::NetFtSimulatorOptions o;
  o.drop = {700};
  auto sim = start_sim(o);
  auto client = connect(*sim, 1.0);
  const auto fault =
      poll_until(client, 3.0, [](const netft::NetFtCycle& c) { return !c.sample.status.ok(); });
  REQUIRE(fault);
  CHECK(fault->sample.status.has(HealthFlag::stale));
  CHECK(fault->stale_reason == StaleReason::sequence_gap);
  CHECK(fault->lost == 1);
  CHECK(client.totals().lost == 1);
}

TEST_CASE("arrival stamps mapped in later cycles never step back by the caller's delay",
          "[hardware][netft][client]") {
  // The caller's clock runs 100 s ahead of the realtime clock. Each cycle reads `now`, then,
  // `delay` later, the realtime clock; one datagram arrived 1 ms before `now`.
  const double true_offset = 100.0;
  hw::ArrivalClock clock;
  double naive_last = -1e300;
  double mapped_last = -1e300;
  bool naive_went_back = false;
  const std::array<double, 6> delay{0.0, 0.004, 0.0001, 0.010, 0.0, 0.002};
  for (std::size_t k = 0; k < delay.size(); ++k) {
    const double now = true_offset + 1.0 + 0.002 * static_cast<double>(k);
    const double realtime = now - true_offset + delay[k];
    const double arrival = now - true_offset - 0.001;
    const double offset = clock.update(now, realtime);
    // Every measurement falls short by its delay; the largest (delay 0) is the true offset.
    CHECK_THAT(offset, WithinAbs(true_offset, 1e-9));
    const double mapped = arrival + offset;
    CHECK(mapped >= mapped_last);
    CHECK_THAT(mapped, WithinAbs(now - 0.001, 1e-9));
    mapped_last = mapped;
    const double naive = arrival + (now - realtime);  // the per-cycle measurement alone
    naive_went_back = naive_went_back || naive < naive_last;
    naive_last = naive;
  }
  CHECK(naive_went_back);  // what made a loaded machine report "time went backwards"
  // A realtime clock stepped 2 s forward (NTP) shrinks the offset: taken at once.
  CHECK_THAT(clock.update(true_offset + 2.0, 4.0), WithinAbs(true_offset - 2.0, 1e-9));
  CHECK_THAT(clock.update(true_offset + 2.1, 4.1 + 0.003), WithinAbs(true_offset - 2.0, 1e-9));
}

TEST_CASE("a silent simulator ends in a stale fault after the time-out",
          "[hardware][netft][client][simulator]") {
  netft::NetFtSimulatorOptions o;
  o.silent_after = 300;
  auto sim = start_sim(o);
  auto client = connect(*sim, 0.1);
  const auto fault =
      poll_until(client, 3.0, [](const netft::NetFtCycle& c) { return !c.sample.status.ok(); });
  REQUIRE(fault);
  CHECK_FALSE(fault->fresh);
  CHECK(fault->sample.status.has(HealthFlag::stale));
  CHECK(fault->stale_reason == StaleReason::time_gap);
  CHECK(fault->sample.sequence == 300);  // the last record the simulator sent
}

TEST_CASE("reordered and duplicated simulator packets are counted and flagged",
          "[hardware][netft][client][simulator]") {
  netft::NetFtSimulatorOptions o;
  o.reorder = {500};
  o.duplicate = {900};
  auto sim = start_sim(o);
  auto client = connect(*sim, 1.0);
  std::size_t faults = 0;
  (void)poll_until(client, 3.0, [&](const netft::NetFtCycle& c) {
    faults += c.sample.status.ok() ? 0 : 1;
    return client.totals().out_of_order >= 2 && c.sample.sequence > 1000;
  });
  CHECK(client.totals().out_of_order == 2);  // the late 500 and the second 900
  CHECK(faults >= 1);
}

TEST_CASE("status bits raised by the simulator reach the sample as a device fault",
          "[hardware][netft][client][simulator]") {
  netft::NetFtSimulatorOptions o;
  o.status = {{400, 410, 0x80020000U}};
  auto sim = start_sim(o);
  auto client = connect(*sim, 1.0);
  const auto fault =
      poll_until(client, 3.0, [](const netft::NetFtCycle& c) { return !c.sample.status.ok(); });
  REQUIRE(fault);
  CHECK(fault->sample.status.has(HealthFlag::device_fault));
  CHECK(fault->sample.status.has(HealthFlag::saturated));
}

TEST_CASE("draining keeps up with 7 kHz where one datagram per cycle falls behind",
          "[hardware][netft][client][simulator]") {
  auto sim_drain = start_sim({});
  auto sim_single = start_sim({});
  auto drain = connect(*sim_drain, 1.0);
  auto single = connect(*sim_single, 1.0, 1);
  const double t_end = hw::monotonic_seconds() + 0.4;
  netft::NetFtCycle last_single;
  netft::NetFtCycle last_drain;
  while (hw::monotonic_seconds() < t_end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    last_drain = drain.poll(hw::monotonic_seconds());
    last_single = single.poll(hw::monotonic_seconds());
  }
  INFO("drain lag " << last_drain.lag << " s, single lag " << last_single.lag << " s");
  CHECK(drain.totals().skipped > 100);
  CHECK(last_drain.lag < 0.05);
  CHECK(last_single.backlog);
  CHECK(last_single.lag > 0.1);  // about the run time: it reads samples from the start
}
