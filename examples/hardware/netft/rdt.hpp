/// \file
/// \brief ATI Net F/T Raw Data Transfer (RDT): the request and record formats as pure
/// functions, with no I/O, so that each is tested byte by byte.
///
/// Protocol (shared/data/sensors/ati_netft_rdt.md; checked against the public driver
/// ros-drivers/ati_netft_ros_driver, netft_rdt_driver/src/netft_rdt_driver.cpp, and ATI's Java
/// demo class NetFTRDTCommand): UDP, sensor port 49152, every field big-endian.
///   - Request, 8 bytes: uint16 header 0x1234, uint16 command, uint32 sample count (0: until
///     stopped). The count is a true 32-bit field here; one public driver writes its low 16
///     bits twice, which is right only for 0.
///   - Record, 36 bytes: uint32 rdt_sequence, uint32 ft_sequence, uint32 status, then int32
///     counts Fx, Fy, Fz, Tx, Ty, Tz.
/// Commands 0x0000 (stop) and 0x0002 (start real-time streaming) are used by the public
/// drivers; 0x0042 (set software bias) is in the data notes; 0x0003 (buffered streaming) and
/// 0x0041 (reset threshold latch) are unconfirmed and only parsed, never sent by the client.
///
/// A record carries no checksum or header, so any 36 bytes decode; what decodes is judged
/// downstream: the status word (`netft_status_flags`), the sequence (`StaleGuard`) and the
/// counts (the policy's range check). Datagrams of any other length are rejected with a reason.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace forcesense::hardware::netft {

/// \brief UDP port of the RDT server on the sensor.
inline constexpr std::uint16_t rdt_port = 49152;

/// \brief First field of every request.
inline constexpr std::uint16_t request_header = 0x1234;

/// \brief Size of a request [bytes].
inline constexpr std::size_t request_size = 8;

/// \brief Size of one RDT record [bytes].
inline constexpr std::size_t record_size = 36;

/// \brief RDT commands.
enum class RdtCommand : std::uint16_t {
  stop_streaming = 0x0000,         ///< stop sending records
  start_realtime = 0x0002,         ///< start real-time streaming, one record per datagram
  start_buffered = 0x0003,         ///< buffered streaming (unconfirmed; not sent by the client)
  reset_threshold_latch = 0x0041,  ///< clear a latched monitor condition (unconfirmed)
  set_software_bias = 0x0042,      ///< tare: the device subtracts its current reading
};

/// \brief One request.
struct RdtRequest {
  RdtCommand command = RdtCommand::stop_streaming;  ///< what to do
  std::uint32_t sample_count = 0;                   ///< records to send; 0: until stopped
};

/// \brief One record, fields in host byte order.
struct RdtRecord {
  std::uint32_t rdt_sequence = 0;        ///< one per RDT datagram: detects loss and reordering
  std::uint32_t ft_sequence = 0;         ///< the device's internal sample counter
  std::uint32_t status = 0;              ///< status word, 0 = healthy (`netft_status_flags`)
  std::array<std::int32_t, 6> counts{};  ///< Fx, Fy, Fz, Tx, Ty, Tz [counts]
};

/// \brief Why a datagram was rejected.
enum class DatagramError : std::uint8_t {
  none,             ///< accepted
  truncated,        ///< shorter than the format
  oversized,        ///< longer than the format
  bad_header,       ///< a request whose first field is not 0x1234
  unknown_command,  ///< a request with a command this file does not list
  foreign_source,   ///< sent from an address other than the sensor's (client check)
  receive_failed,   ///< the socket reported an error (client check)
};

/// \brief Short name of a rejection reason, for messages and logs.
/// \param[in] e the reason
/// \note Real-time: noexcept, no allocation.
std::string_view to_string(DatagramError e) noexcept;

/// \brief A record, or why the datagram is not one.
struct RecordParse {
  RdtRecord record{};                              ///< valid when `error == none`
  DatagramError error = DatagramError::truncated;  ///< `none` when parsed

  /// \brief True when a record was parsed.
  [[nodiscard]] bool ok() const noexcept { return error == DatagramError::none; }
};

/// \brief A request, or why the datagram is not one.
struct RequestParse {
  RdtRequest request{};                            ///< valid when `error == none`
  DatagramError error = DatagramError::truncated;  ///< `none` when parsed

  /// \brief True when a request was parsed.
  [[nodiscard]] bool ok() const noexcept { return error == DatagramError::none; }
};

/// \brief Packs a request (big-endian, 32-bit sample count).
/// \param[in] request the request
/// \return its 8 bytes
/// \note Real-time: noexcept, no allocation.
std::array<std::uint8_t, request_size> encode_request(const RdtRequest& request) noexcept;

/// \brief Parses a request datagram (the simulator's side).
/// \param[in] datagram the received bytes, exactly as long as the datagram
/// \return the request, or `truncated` / `oversized` / `bad_header` / `unknown_command`
/// \note Real-time: noexcept, no allocation.
RequestParse parse_request(std::span<const std::uint8_t> datagram) noexcept;

/// \brief Packs a record (the simulator's side).
/// \param[in] record the record
/// \return its 36 bytes
/// \note Real-time: noexcept, no allocation.
std::array<std::uint8_t, record_size> encode_record(const RdtRecord& record) noexcept;

/// \brief Parses a record datagram.
/// \param[in] datagram the received bytes, exactly as long as the datagram
/// \return the record, or `truncated` / `oversized`
/// \note Real-time: noexcept, no allocation.
RecordParse parse_record(std::span<const std::uint8_t> datagram) noexcept;

}  // namespace forcesense::hardware::netft
