/// \file
/// \brief `NetFtClient`: the ATI Net F/T RDT client. It owns the UDP socket, starts and stops
/// streaming, sends the software-bias command, and each control cycle drains the socket and
/// hands the newest sample (or the mean of the cycle's samples) to the six-axis policy as a
/// `SensorSample<Vector6>` with its flags set.
///
/// Why drain: the box streams at up to 7 kHz into a slower control loop. A client that reads
/// one datagram per cycle falls further behind every cycle (public drivers have been seen over
/// a second late). `poll` reads every queued datagram, hands over the newest, and reports how
/// many it skipped and how old the handed-over sample is (kernel arrival stamp).
///
/// Flags, per cycle (OR over every record the cycle read, so nothing is lost by skipping):
///   - the device status word through `netft_status_flags` (`device_fault`, `saturated`,
///     `monitor_latched`);
///   - `stale` when `StaleGuard` faulted a record (lost or repeated/older sequence numbers,
///     beyond `guard.max_lost`), or when no record arrived for `guard.max_time_gap` (the
///     receive time-out: a silent sensor is stale, never "ok");
/// Rejected datagrams (wrong length, wrong sender) are counted with their reason and never
/// become samples; a record lost inside a rejected datagram shows up as a sequence gap.
///
/// The client never biases by itself; call `bias()` when the sensor is unloaded.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/sensors/concepts.hpp>
#include <forcesense/signal/filters.hpp>

#include "common/udp.hpp"
#include "netft/config.hpp"
#include "netft/rdt.hpp"

namespace forcesense::hardware::netft {

/// \brief What `poll` hands over.
enum class Handover : std::uint8_t {
  newest,         ///< the newest in-order record of the cycle
  cycle_average,  ///< the mean of the cycle's in-order records (less noise, half a cycle late)
};

/// \brief Options of `NetFtClient::open`.
struct NetFtClientOptions {
  SocketAddress sensor;            ///< address and RDT port of the sensor (required)
  double counts_per_force = 0.0;   ///< counts per N, from the device's XML (> 0)
  double counts_per_torque = 0.0;  ///< counts per N·m, from the device's XML (> 0)
  /// Sequence and time checks. `max_time_gap` is the receive time-out [s]: no record arriving
  /// for that long makes the sample stale. Gaps are measured between kernel arrival stamps
  /// (mapped onto the caller's clock), so a late control cycle alone is not a fault; a
  /// backwards step of the system clock between two polls can be (fail-safe).
  StaleGuardConfig guard{0, 0.05};
  Handover handover = Handover::newest;       ///< what `poll` hands over
  std::size_t max_datagrams_per_poll = 4096;  ///< bound on one poll's work (>= 1)
  int receive_buffer_bytes = 1 << 20;         ///< SO_RCVBUF request
};

/// \brief What one `poll` read and handed over.
struct NetFtCycle {
  /// The handed-over sample [N, N·m, sensor frame]: stamp = the newest record's kernel arrival
  /// time on the caller's clock, sequence = its rdt_sequence, flags as in the file comment.
  /// When `fresh` is false it is the previous sample (flagged `stale` once the time-out has
  /// passed).
  SensorSample<Vector6> sample{};
  bool fresh = false;              ///< at least one in-order record was read this cycle
  std::uint32_t received = 0;      ///< records read this cycle (in order or not)
  std::uint32_t used = 0;          ///< records that went into `sample` (1, or n when averaging)
  std::uint32_t skipped = 0;       ///< in-order records read but not handed over
  std::uint32_t lost = 0;          ///< sequence numbers missing this cycle
  std::uint32_t out_of_order = 0;  ///< repeated or older records dropped this cycle
  std::uint32_t rejected = 0;      ///< datagrams rejected this cycle
  DatagramError last_rejection = DatagramError::none;  ///< reason of the last rejection
  StaleReason stale_reason = StaleReason::none;        ///< first guard fault of the cycle
  double lag = 0.0;      ///< age of the handed-over record: `now` - its arrival [s]
  bool backlog = false;  ///< the poll stopped at `max_datagrams_per_poll` with data queued
};

/// \brief Totals since `start_streaming`.
struct NetFtTotals {
  std::uint64_t records = 0;       ///< records read
  std::uint64_t skipped = 0;       ///< in-order records not handed over
  std::uint64_t lost = 0;          ///< sequence numbers missing
  std::uint64_t out_of_order = 0;  ///< repeated or older records
  std::uint64_t rejected = 0;      ///< datagrams rejected
  double max_lag = 0.0;            ///< largest `NetFtCycle::lag` [s]
};

/// \brief The RDT client (move-only).
///
/// Invariant: the socket is open and bound; counts scales are > 0.
class NetFtClient {
 public:
  /// \brief Opens a UDP socket on an ephemeral port: on loopback for a loopback sensor, else on
  /// the wildcard address of the sensor's family.
  /// \param[in] options sensor address and scaling
  /// \return the client, or `invalid_argument` / `io_error` with the reason
  static Expected<NetFtClient> open(const NetFtClientOptions& options);

  /// \brief Sends "start real-time streaming" (count 0: until stopped) and resets the guard
  /// (the device may restart its sequence).
  /// \param[in] sample_count records to send, 0 for no limit
  /// \return success, or `io_error`
  Status start_streaming(std::uint32_t sample_count = 0);

  /// \brief Sends "stop streaming".
  /// \return success, or `io_error`
  Status stop_streaming();

  /// \brief Sends "set software bias": the device subtracts its current reading from what it
  /// streams from then on. Records already in flight are unbiased: wait a few sample periods
  /// and drain before trusting the zero.
  /// \return success, or `io_error`
  Status bias();

  /// \brief Drains the socket and hands over a sample (see the file comment).
  /// \param[in] now the caller's time [s], a clock that runs at the rate of real time
  ///                (e.g. `monotonic_seconds()`); the sample's stamp is on this clock
  /// \return the cycle's sample and counters
  /// \note Real-time: noexcept, no allocation, bounded by `max_datagrams_per_poll`.
  NetFtCycle poll(double now) noexcept;

  /// \brief Waits until a datagram is queued, at most `timeout` [s].
  /// \param[in] timeout longest wait [s]
  /// \return true when a datagram is queued
  bool wait(double timeout) const noexcept { return socket_.wait_readable(timeout); }

  /// \brief Totals since `start_streaming`.
  [[nodiscard]] const NetFtTotals& totals() const noexcept { return totals_; }

  /// \brief The local address of the client's socket.
  [[nodiscard]] Expected<SocketAddress> local_address() const { return socket_.local_address(); }

  /// \brief Converts counts to [N, N·m] with this client's scaling.
  /// \param[in] counts Fx..Tz [counts]
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Vector6 to_si(const std::array<std::int32_t, 6>& counts) const noexcept;

 private:
  NetFtClient(const NetFtClientOptions& options, UdpSocket socket, StaleGuard guard) noexcept
      : options_(options), socket_(std::move(socket)), guard_(guard) {}

  Status send(RdtCommand command, std::uint32_t count);

  NetFtClientOptions options_;
  UdpSocket socket_;
  StaleGuard guard_;
  ArrivalClock arrival_clock_;
  SensorSample<Vector6> last_{};
  NetFtTotals totals_{};
  std::array<std::uint8_t, 64> buffer_{};  // > record_size, so oversized datagrams are seen
};

}  // namespace forcesense::hardware::netft
