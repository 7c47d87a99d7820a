#include "netft/rdt.hpp"

namespace forcesense::hardware::netft {

namespace {

void store_be16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 8U);
  p[1] = static_cast<std::uint8_t>(v & 0xFFU);
}

void store_be32(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 24U);
  p[1] = static_cast<std::uint8_t>((v >> 16U) & 0xFFU);
  p[2] = static_cast<std::uint8_t>((v >> 8U) & 0xFFU);
  p[3] = static_cast<std::uint8_t>(v & 0xFFU);
}

std::uint16_t load_be16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>((static_cast<unsigned>(p[0]) << 8U) | p[1]);
}

std::uint32_t load_be32(const std::uint8_t* p) noexcept {
  return (static_cast<std::uint32_t>(p[0]) << 24U) | (static_cast<std::uint32_t>(p[1]) << 16U) |
         (static_cast<std::uint32_t>(p[2]) << 8U) | static_cast<std::uint32_t>(p[3]);
}

// Two's complement reinterpretation, well defined in C++20.
std::int32_t to_signed(std::uint32_t v) noexcept {
  return static_cast<std::int32_t>(v);
}

std::uint32_t to_unsigned(std::int32_t v) noexcept {
  return static_cast<std::uint32_t>(v);
}

bool known_command(std::uint16_t c) noexcept {
  switch (static_cast<RdtCommand>(c)) {
    case RdtCommand::stop_streaming:
    case RdtCommand::start_realtime:
    case RdtCommand::start_buffered:
    case RdtCommand::reset_threshold_latch:
    case RdtCommand::set_software_bias:
      return true;
  }
  return false;
}

}  // namespace

std::string_view to_string(DatagramError e) noexcept {
  switch (e) {
    case DatagramError::none:
      return "none";
    case DatagramError::truncated:
      return "truncated";
    case DatagramError::oversized:
      return "oversized";
    case DatagramError::bad_header:
      return "bad_header";
    case DatagramError::unknown_command:
      return "unknown_command";
    case DatagramError::foreign_source:
      return "foreign_source";
    case DatagramError::receive_failed:
      return "receive_failed";
  }
  return "unknown";
}

std::array<std::uint8_t, request_size> encode_request(const RdtRequest& request) noexcept {
  std::array<std::uint8_t, request_size> out{};
  store_be16(out.data(), request_header);
  store_be16(out.data() + 2, static_cast<std::uint16_t>(request.command));
  store_be32(out.data() + 4, request.sample_count);
  return out;
}

RequestParse parse_request(std::span<const std::uint8_t> datagram) noexcept {
  RequestParse r;
  if (datagram.size() < request_size) {
    r.error = DatagramError::truncated;
    return r;
  }
  if (datagram.size() > request_size) {
    r.error = DatagramError::oversized;
    return r;
  }
  if (load_be16(datagram.data()) != request_header) {
    r.error = DatagramError::bad_header;
    return r;
  }
  const std::uint16_t command = load_be16(datagram.data() + 2);
  if (!known_command(command)) {
    r.error = DatagramError::unknown_command;
    return r;
  }
  r.request.command = static_cast<RdtCommand>(command);
  r.request.sample_count = load_be32(datagram.data() + 4);
  r.error = DatagramError::none;
  return r;
}

std::array<std::uint8_t, record_size> encode_record(const RdtRecord& record) noexcept {
  std::array<std::uint8_t, record_size> out{};
  store_be32(out.data(), record.rdt_sequence);
  store_be32(out.data() + 4, record.ft_sequence);
  store_be32(out.data() + 8, record.status);
  for (std::size_t i = 0; i < 6; ++i) {
    store_be32(out.data() + 12 + 4 * i, to_unsigned(record.counts[i]));
  }
  return out;
}

RecordParse parse_record(std::span<const std::uint8_t> datagram) noexcept {
  RecordParse r;
  if (datagram.size() < record_size) {
    r.error = DatagramError::truncated;
    return r;
  }
  if (datagram.size() > record_size) {
    r.error = DatagramError::oversized;
    return r;
  }
  const std::uint8_t* p = datagram.data();
  r.record.rdt_sequence = load_be32(p);
  r.record.ft_sequence = load_be32(p + 4);
  r.record.status = load_be32(p + 8);
  for (std::size_t i = 0; i < 6; ++i) {
    r.record.counts[i] = to_signed(load_be32(p + 12 + 4 * i));
  }
  r.error = DatagramError::none;
  return r;
}

}  // namespace forcesense::hardware::netft
