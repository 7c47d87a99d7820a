// ATI Net F/T RDT packing and parsing (examples/hardware/netft/rdt.hpp), byte by byte.
#include <array>
#include <cstdint>
#include <vector>

#include "netft/rdt.hpp"
#include "support/catch.hpp"

namespace netft = forcesense::hardware::netft;
using netft::DatagramError;
using netft::RdtCommand;

TEST_CASE("an RDT request packs big-endian with a true 32-bit sample count",
          "[hardware][netft][rdt]") {
  const auto start = netft::encode_request({RdtCommand::start_realtime, 0});
  CHECK(start == std::array<std::uint8_t, 8>{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00});

  // 0x00012345: a driver that writes the low 16 bits twice would send 23 45 23 45.
  const auto counted = netft::encode_request({RdtCommand::start_realtime, 0x00012345U});
  CHECK(counted == std::array<std::uint8_t, 8>{0x12, 0x34, 0x00, 0x02, 0x00, 0x01, 0x23, 0x45});

  const auto bias = netft::encode_request({RdtCommand::set_software_bias, 0xDEADBEEFU});
  CHECK(bias == std::array<std::uint8_t, 8>{0x12, 0x34, 0x00, 0x42, 0xDE, 0xAD, 0xBE, 0xEF});

  const auto stop = netft::encode_request({RdtCommand::stop_streaming, 0});
  CHECK(stop == std::array<std::uint8_t, 8>{0x12, 0x34, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});
}

TEST_CASE("an RDT request round-trips through parse_request", "[hardware][netft][rdt]") {
  for (const RdtCommand c :
       {RdtCommand::stop_streaming, RdtCommand::start_realtime, RdtCommand::start_buffered,
        RdtCommand::reset_threshold_latch, RdtCommand::set_software_bias}) {
    const auto bytes = netft::encode_request({c, 0xFFFFFFFFU});
    const auto p = netft::parse_request(bytes);
    REQUIRE(p.ok());
    CHECK(p.request.command == c);
    CHECK(p.request.sample_count == 0xFFFFFFFFU);
  }
}

TEST_CASE("bad RDT requests are rejected with a reason", "[hardware][netft][rdt]") {
  const std::vector<std::uint8_t> short_one{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00};
  CHECK(netft::parse_request(short_one).error == DatagramError::truncated);
  CHECK(netft::parse_request({}).error == DatagramError::truncated);
  const std::vector<std::uint8_t> long_one{0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0, 0};
  CHECK(netft::parse_request(long_one).error == DatagramError::oversized);
  const std::vector<std::uint8_t> header{0x34, 0x12, 0x00, 0x02, 0, 0, 0, 0};
  CHECK(netft::parse_request(header).error == DatagramError::bad_header);
  const std::vector<std::uint8_t> command{0x12, 0x34, 0x00, 0x07, 0, 0, 0, 0};
  CHECK(netft::parse_request(command).error == DatagramError::unknown_command);
  CHECK_FALSE(netft::parse_request(command).ok());
}

TEST_CASE("an RDT record parses big-endian fields and signed counts", "[hardware][netft][rdt]") {
  // rdt_sequence 0x01020304, ft_sequence 0xA0B0C0D0, status 0x80020000,
  // Fx = 1, Fy = -1, Fz = 0x7FFFFFFF, Tx = INT32_MIN, Ty = 1000000, Tz = -2.
  const std::array<std::uint8_t, 36> bytes{0x01, 0x02, 0x03, 0x04, 0xA0, 0xB0, 0xC0, 0xD0, 0x80,
                                           0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0xFF, 0xFF,
                                           0xFF, 0xFF, 0x7F, 0xFF, 0xFF, 0xFF, 0x80, 0x00, 0x00,
                                           0x00, 0x00, 0x0F, 0x42, 0x40, 0xFF, 0xFF, 0xFF, 0xFE};
  const auto p = netft::parse_record(bytes);
  REQUIRE(p.ok());
  CHECK(p.record.rdt_sequence == 0x01020304U);
  CHECK(p.record.ft_sequence == 0xA0B0C0D0U);
  CHECK(p.record.status == 0x80020000U);
  CHECK(p.record.counts ==
        std::array<std::int32_t, 6>{1, -1, 2147483647, -2147483647 - 1, 1000000, -2});
  // And back, byte for byte.
  CHECK(netft::encode_record(p.record) == bytes);
}

TEST_CASE("truncated, oversized and garbage datagrams never become a record",
          "[hardware][netft][rdt]") {
  netft::RdtRecord r;
  r.rdt_sequence = 7;
  r.counts = {1, 2, 3, 4, 5, 6};
  const auto good = netft::encode_record(r);
  for (std::size_t n = 0; n < 36; ++n) {
    const auto p = netft::parse_record(std::span<const std::uint8_t>(good.data(), n));
    CHECK_FALSE(p.ok());
    CHECK(p.error == DatagramError::truncated);
  }
  std::vector<std::uint8_t> longer(good.begin(), good.end());
  longer.push_back(0);
  CHECK(netft::parse_record(longer).error == DatagramError::oversized);
  // Two records in one datagram (buffered mode) are refused: the client asks for one each.
  std::vector<std::uint8_t> two(good.begin(), good.end());
  two.insert(two.end(), good.begin(), good.end());
  CHECK(netft::parse_record(two).error == DatagramError::oversized);
  // A request echoed back, or an HTTP answer, is not a record.
  const auto request = netft::encode_request({RdtCommand::start_realtime, 0});
  CHECK(netft::parse_record(request).error == DatagramError::truncated);
  const std::string http = "HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\n\r\n<netft></netft>";
  CHECK(netft::parse_record(std::span<const std::uint8_t>(
                                reinterpret_cast<const std::uint8_t*>(http.data()), http.size()))
            .error == DatagramError::oversized);
  CHECK(netft::to_string(DatagramError::truncated) == "truncated");
  CHECK(netft::to_string(DatagramError::foreign_source) == "foreign_source");
}
