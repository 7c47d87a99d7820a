// RRC telemetry feed (examples/hardware/rrc/telemetry.hpp), the simulated recording
// (rrc/recording.hpp) and the example checks (monitor_checks.hpp).
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <forcesense/core/units.hpp>

#include "monitor_checks.hpp"
#include "rrc/recording.hpp"
#include "rrc/telemetry.hpp"
#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

namespace hw = forcesense::hardware;
namespace rrc = forcesense::hardware::rrc;
namespace units = forcesense::units;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using forcesense::HealthFlag;
using rrc::LineError;

namespace {
const std::string good =
    "42 1.250000 0.1 -0.2 0.3 -0.4 0.5 -0.6 0.7 100 -200 300 -400 500 -600 0\n";

void bad(const std::string& line, LineError e, int field) {
  const auto p = rrc::parse_line(line);
  INFO(line);
  CHECK_FALSE(p.ok());
  CHECK(p.error == e);
  CHECK(p.field == field);
}
}  // namespace

TEST_CASE("a telemetry line parses into sequence, time, angles and counts",
          "[hardware][rrc][telemetry]") {
  const auto p = rrc::parse_line(good);
  REQUIRE(p.ok());
  CHECK(p.line.sequence == 42);
  CHECK(p.line.stamp == 1.25);
  CHECK(p.line.q(0) == 0.1);
  CHECK(p.line.q(6) == 0.7);
  CHECK(p.line.counts(0) == 100.0);
  CHECK(p.line.counts(5) == -600.0);
  CHECK(p.line.status == 0);
  // Tabs, several blanks, CRLF and an optional status word.
  const auto q = rrc::parse_line("\t7\t0.5  0 0 0 0 0 0 0   1 2 3 4 5 6 2147483647 0x80000001\r\n");
  REQUIRE(q.ok());
  CHECK(q.line.counts(6) == 2147483647.0);
  CHECK(q.line.status == 0x80000001U);
  CHECK(rrc::parse_line("1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 -2147483647 17").line.status == 17);
}

TEST_CASE("comments and blank lines are not samples", "[hardware][rrc][telemetry]") {
  CHECK(rrc::parse_line("").error == LineError::comment);
  CHECK(rrc::parse_line("   \r\n").error == LineError::comment);
  CHECK(rrc::parse_line("# forcesense-rrc-telemetry v1").error == LineError::comment);
  CHECK(rrc::parse_line("  # indented comment").error == LineError::comment);
}

TEST_CASE("bad telemetry lines are rejected with the reason and field",
          "[hardware][rrc][telemetry]") {
  bad("42 1.25 0.1 -0.2 0.3 -0.4 0.5 -0.6 0.7 100 -200 300 -400 500 -600",
      LineError::too_few_fields, 15);
  bad("42 1.25", LineError::too_few_fields, 2);
  bad(good.substr(0, good.size() - 1) + " 0 0", LineError::too_many_fields, 18);
  bad(good.substr(0, good.size() - 1) + " 0 0 0", LineError::too_many_fields, 18);
  bad(good.substr(0, good.size() - 1) + " 0 0 0 0 0", LineError::too_many_fields, 18);
  bad("x42 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 7", LineError::bad_sequence, 1);
  bad("-1 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 7", LineError::bad_sequence, 1);
  bad("4294967296 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 7", LineError::bad_sequence, 1);
  bad("1 1.25s 0 0 0 0 0 0 0 1 2 3 4 5 6 7", LineError::not_a_number, 2);
  bad("1 1.25 0 0 oops 0 0 0 0 1 2 3 4 5 6 7", LineError::not_a_number, 5);
  bad("1 1.25 0 0 0 0 0 0 1,5 1 2 3 4 5 6 7", LineError::not_a_number, 9);
  bad("1 nan 0 0 0 0 0 0 0 1 2 3 4 5 6 7", LineError::not_finite, 2);
  bad("1 1.25 0 0 0 inf 0 0 0 1 2 3 4 5 6 7", LineError::not_finite, 6);
  bad("1 1.25 0 0 0 0 0 0 0 1 2.5 3 4 5 6 7", LineError::count_not_integer, 11);
  bad("1 1.25 0 0 0 0 0 0 0 1 2 3 nan 5 6 7", LineError::count_not_integer, 13);
  bad("1 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 2147483648", LineError::count_out_of_range, 16);
  bad("1 1.25 0 0 0 0 0 0 0 -2147483648 2 3 4 5 6 7", LineError::count_out_of_range, 10);
  bad("1 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 99999999999999999999999", LineError::count_out_of_range,
      16);
  bad("1 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 abc", LineError::not_a_number, 16);
  bad("1 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 7 0xZZ", LineError::bad_status, 17);
  bad("1 1.25 0 0 0 0 0 0 0 1 2 3 4 5 6 7 -1", LineError::bad_status, 17);
  bad(std::string(600, '1'), LineError::too_long, 0);
  CHECK(rrc::to_string(LineError::count_not_integer) == "count_not_integer");
}

TEST_CASE("format_line writes what parse_line reads back", "[hardware][rrc][telemetry]") {
  rrc::TelemetryLine l;
  l.sequence = 4294967295U;
  l.stamp = 12.345678;
  l.q << 0.1, -1.2, 2.3, -3.1, 0.0, 1.5, -0.25;
  l.counts << 1, -2, 300000, -2147483647, 0, 17, 99;
  l.status = 0x00000100U;
  std::array<char, rrc::max_line_length + 2> text{};
  const std::size_t n = rrc::format_line(l, text);
  REQUIRE(n > 0);
  const auto p = rrc::parse_line(std::string_view(text.data(), n));
  REQUIRE(p.ok());
  CHECK(p.line.sequence == l.sequence);
  CHECK_THAT(p.line.stamp, WithinAbs(l.stamp, 1e-6));
  CHECK((p.line.q - l.q).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(p.line.counts == l.counts);
  CHECK(p.line.status == l.status);
  std::array<char, 20> tiny{};
  CHECK(rrc::format_line(l, tiny) == 0);
}

TEST_CASE("the thesis calibration turns counts into SI torques", "[hardware][rrc][telemetry]") {
  const auto c = rrc::thesis_calibration();
  // Table 6-1, joint 2: gain -1.23 in·lbf per count, offset 120 in·lbf.
  CHECK_THAT(c.gain(1), WithinRel(units::from_inlbf(-1.23), 1e-12));
  CHECK_THAT(c.offset(1), WithinRel(units::from_inlbf(120.0), 1e-12));
  rrc::JointVector counts = rrc::JointVector::Zero();
  counts(1) = 100.0;
  CHECK_THAT(c.torque(counts)(1), WithinRel(units::from_inlbf(-123.0 + 120.0), 1e-12));
}

TEST_CASE("the decoder flags lost, repeated and late samples and a status word",
          "[hardware][rrc][telemetry]") {
  auto d = rrc::TelemetryDecoder::make(rrc::thesis_calibration(), {0, 0.1});
  REQUIRE(d);
  const auto line = [](std::uint32_t seq, double t, std::uint32_t status = 0) {
    rrc::TelemetryLine l;
    l.sequence = seq;
    l.stamp = t;
    l.status = status;
    return l;
  };
  CHECK(d->decode(line(1, 0.00)).torque.status.ok());
  const auto s2 = d->decode(line(2, 0.02));
  CHECK(s2.torque.status.ok());
  CHECK(s2.torque.sequence == 2);
  CHECK(s2.torque.stamp == 0.02);
  CHECK_THAT(s2.torque.value(0), WithinRel(units::from_inlbf(-150.0), 1e-12));  // offset only
  CHECK(d->decode(line(4, 0.06)).torque.status.has(HealthFlag::stale));         // 3 lost
  CHECK(d->decode(line(4, 0.08)).torque.status.has(HealthFlag::stale));         // repeated
  CHECK(d->decode(line(5, 0.30)).torque.status.has(HealthFlag::stale));         // 0.24 s late
  CHECK(d->decode(line(6, 0.32)).torque.status.ok());
  const auto faulted = d->decode(line(7, 0.34, 0x2));
  CHECK(faulted.torque.status.has(HealthFlag::device_fault));
  CHECK_FALSE(faulted.torque.status.ok());
  CHECK(d->guard().lost_total() == 1);
  CHECK(d->is_stale(0.5));
  const auto b = rrc::TelemetryDecoder::bad_line(1.0);
  CHECK_FALSE(b.torque.status.ok());
  CHECK(std::isnan(b.torque.value(0)));
}

TEST_CASE("the decoder allocates nothing per line", "[hardware][rrc][telemetry][realtime]") {
  auto d = rrc::TelemetryDecoder::make(rrc::thesis_calibration(), {0, 0.1});
  REQUIRE(d);
  const std::string text = good;
  const forcesense::test::AllocationCounter counter;
  double sum = 0.0;
  for (std::uint32_t k = 0; k < 1000; ++k) {
    auto p = rrc::parse_line(text);
    p.line.sequence = k;
    p.line.stamp = 0.02 * k;
    sum += d->decode(p.line).torque.value(0);
  }
  CHECK(counter.count() == 0);
  CHECK(std::isfinite(sum));
}

TEST_CASE("the line reader reads a file line by line and cuts long lines",
          "[hardware][rrc][telemetry]") {
  std::FILE* f = std::tmpfile();
  REQUIRE(f != nullptr);
  const std::string long_line(700, '7');
  std::fputs(("# header\n" + good + long_line + "\n" + "last").c_str(), f);
  std::rewind(f);
  rrc::LineReader r(f);
  bool eof = false;
  CHECK(rrc::parse_line(r.next(eof)).error == LineError::comment);
  CHECK(rrc::parse_line(r.next(eof)).ok());
  CHECK(rrc::parse_line(r.next(eof)).error == LineError::too_long);
  CHECK(r.next(eof) == "last");
  CHECK_FALSE(eof);
  CHECK(r.next(eof).empty());
  CHECK(eof);
  CHECK(r.line_number() == 4);
  std::fclose(f);
}

TEST_CASE("feed lines arrive over UDP on loopback, one per datagram",
          "[hardware][rrc][telemetry]") {
  auto rx = rrc::UdpLineReceiver::bind(hw::SocketAddress::loopback_v4(0));
  REQUIRE(rx);
  auto tx = hw::UdpSocket::bind(hw::SocketAddress::loopback_v4(0));
  REQUIRE(tx);
  const auto to = *rx->local_address();
  REQUIRE(to.is_loopback());
  const std::string huge(1000, '1');
  REQUIRE(tx->send_to(std::span<const std::uint8_t>(
                          reinterpret_cast<const std::uint8_t*>(good.data()), good.size()),
                      to));
  REQUIRE(tx->send_to(std::span<const std::uint8_t>(
                          reinterpret_cast<const std::uint8_t*>(huge.data()), huge.size()),
                      to));
  REQUIRE(rx->wait(1.0));
  std::string_view line;
  REQUIRE(rx->next(line));
  CHECK(rrc::parse_line(line).ok());
  REQUIRE(rx->wait(1.0));
  REQUIRE(rx->next(line));
  CHECK(rrc::parse_line(line).error == LineError::too_long);
  CHECK_FALSE(rx->next(line));
}

TEST_CASE("the simulated recording detects its push and nothing else",
          "[hardware][rrc][recording]") {
  std::FILE* f = std::tmpfile();
  REQUIRE(f != nullptr);
  rrc::RecordingOptions o;
  REQUIRE(rrc::write_recording(f, o));
  std::rewind(f);
  auto d = rrc::TelemetryDecoder::make(rrc::thesis_calibration(), {0, 0.1});
  auto check = hw::BlockResidualCheck<rrc::joints>::make(rrc::thesis_thresholds());
  REQUIRE(d);
  REQUIRE(check);
  rrc::LineReader reader(f);
  int samples = 0;
  int collisions_in_push = 0;
  int collisions_outside = 0;
  int faults = 0;
  double max_free_ratio = 0.0;
  for (bool eof = false;;) {
    const auto p = rrc::parse_line(reader.next(eof));
    if (eof) {
      break;
    }
    if (p.error == LineError::comment) {
      continue;
    }
    REQUIRE(p.ok());
    ++samples;
    const auto s = d->decode(p.line);
    rrc::JointVector q_ref;
    rrc::JointVector tau;
    rrc::recording_pose(p.line.stamp, q_ref, tau);
    CHECK((s.q - q_ref).cwiseAbs().maxCoeff() < 1e-8);  // angles written to 1e-9 rad
    const auto r = check->update(s.torque.value - tau, s.torque.status.ok());
    if (!r) {
      continue;
    }
    const bool in_push = p.line.stamp >= o.push_start && p.line.stamp < o.push_end + 0.2;
    if (r->verdict == hw::Verdict::sensor_fault) {
      ++faults;
    } else if (r->verdict == hw::Verdict::collision) {
      (in_push ? collisions_in_push : collisions_outside) += 1;
    } else if (!in_push) {
      max_free_ratio = std::max(max_free_ratio, r->ratio);
    }
  }
  std::fclose(f);
  INFO("largest free-motion residual: " << max_free_ratio << " x threshold");
  CHECK(samples == 600);
  CHECK(faults == 0);
  CHECK(collisions_outside == 0);
  CHECK(collisions_in_push >= 4);  // 1 s of push = 5 blocks of 10 samples at 50 Hz
  CHECK(max_free_ratio < 0.5);
}

TEST_CASE("a bad sample never yields ok in the example checks", "[hardware][checks]") {
  forcesense::Vector6 limit;
  limit << 5, 5, 5, 0.5, 0.5, 0.5;
  const auto c = hw::ComponentLimits<6>::make(limit);
  REQUIRE(c);
  const forcesense::Vector6 small = forcesense::Vector6::Constant(0.1);
  CHECK(c->check(small, true, hw::Verdict::contact).verdict == hw::Verdict::ok);
  CHECK(c->check(small, false, hw::Verdict::contact).verdict == hw::Verdict::sensor_fault);
  forcesense::Vector6 nan = small;
  nan(4) = std::numeric_limits<double>::quiet_NaN();
  CHECK(c->check(nan, true, hw::Verdict::contact).verdict == hw::Verdict::sensor_fault);
  forcesense::Vector6 push = small;
  push(3) = -0.6;
  const auto r = c->check(push, true, hw::Verdict::contact);
  CHECK(r.verdict == hw::Verdict::contact);
  CHECK(r.component == 3);
  CHECK_THAT(r.ratio, WithinRel(1.2, 1e-12));
  CHECK_FALSE(hw::ComponentLimits<6>::make(forcesense::Vector6::Zero()));

  auto block = hw::BlockResidualCheck<2>::make(Eigen::Vector2d(1.0, 1.0));
  REQUIRE(block);
  for (int k = 0; k < 9; ++k) {
    CHECK_FALSE(block->update(Eigen::Vector2d(0.1, 0.1), true));
  }
  CHECK(block->update(Eigen::Vector2d(0.1, 0.1), true)->verdict == hw::Verdict::ok);
  for (int k = 0; k < 9; ++k) {
    CHECK_FALSE(block->update(Eigen::Vector2d(0.1, 0.1), k != 4));  // one stale sample
  }
  CHECK(block->update(Eigen::Vector2d(0.1, 0.1), true)->verdict == hw::Verdict::sensor_fault);
  for (int k = 0; k < 9; ++k) {
    (void)block->update(Eigen::Vector2d(0.1, 2.0), true);
  }
  const auto hit = block->update(Eigen::Vector2d(0.1, 2.0), true);
  CHECK(hit->verdict == hw::Verdict::collision);
  CHECK(hit->component == 1);
}
