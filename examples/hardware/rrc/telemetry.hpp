/// \file
/// \brief RRC K1207i telemetry: a documented line-based feed that a user's bridge to the
/// controller produces (the controller's own protocol is not public), its parser, and the
/// decoder that turns a line into the joint torque policy's sample.
///
/// Feed format "forcesense-rrc-telemetry v1", one sample per line (ASCII, '\n' or "\r\n"):
///
///     <seq> <t> <q1> ... <q7> <c1> ... <c7> [<status>]
///
///   - fields separated by one or more spaces or tabs;
///   - `seq`: sample counter, decimal uint32, +1 per sample and wrapping (gaps and repeats are
///     judged by `StaleGuard`);
///   - `t`: acquisition time [s] on the bridge's monotonic clock;
///   - `q1..q7`: joint angles [rad], the library's D-H convention (robots/rrc_k1207i.hpp);
///   - `c1..c7`: raw torque sensor readings [counts], integers with |c| < 2^31; the decoder
///     applies `torque = gain * counts + offset` (thesis eq. 5-1, Table 6-1);
///   - `status` (optional): the bridge's health word for this sample, decimal or 0x-hex uint32;
///     0 = healthy, anything else marks the sample `device_fault`;
///   - lines that are empty or start with '#' are comments (a file may start with
///     "# forcesense-rrc-telemetry v1"); a line is at most `max_line_length` characters.
/// Over UDP, each datagram holds one line. The same lines work through a file or a pipe.
///
/// Every malformed line is reported with a reason and the 1-based field; it is never a sample,
/// and the monitor treats it as a missing sample (fault), never as "no load".
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include <Eigen/Core>

#include <forcesense/core/status.hpp>
#include <forcesense/sensors/calibration.hpp>
#include <forcesense/sensors/concepts.hpp>
#include <forcesense/signal/filters.hpp>

#include "common/udp.hpp"

namespace forcesense::hardware::rrc {

/// \brief Joints of the RRC K1207i.
inline constexpr int joints = 7;

/// \brief One value per joint.
using JointVector = Eigen::Matrix<double, joints, 1>;

/// \brief Longest line accepted [characters, without the line end].
inline constexpr std::size_t max_line_length = 512;

/// \brief One parsed line.
struct TelemetryLine {
  std::uint32_t sequence = 0;                ///< sample counter
  double stamp = 0.0;                        ///< [s], bridge clock
  JointVector q = JointVector::Zero();       ///< joint angles [rad]
  JointVector counts = JointVector::Zero();  ///< raw torque readings [counts], integral values
  std::uint32_t status = 0;                  ///< bridge health word, 0 = healthy
};

/// \brief Why a line is not a sample.
enum class LineError : std::uint8_t {
  none,                ///< a sample
  comment,             ///< empty or '#': skip, not an error
  too_long,            ///< longer than `max_line_length`
  too_few_fields,      ///< fewer than 16 fields
  too_many_fields,     ///< more than 17 fields
  bad_sequence,        ///< field 1 is not a decimal uint32
  not_a_number,        ///< a field is not a number
  not_finite,          ///< a time or angle is NaN or Inf
  count_not_integer,   ///< a count has a fractional part
  count_out_of_range,  ///< |count| >= 2^31
  bad_status,          ///< field 17 is not a uint32 (decimal or 0x-hex)
};

/// \brief Short name of a line error, for messages and logs.
/// \param[in] e the error
/// \note Real-time: noexcept, no allocation.
std::string_view to_string(LineError e) noexcept;

/// \brief A parsed line, or why not.
struct LineParse {
  TelemetryLine line{};                  ///< valid when `error == none`
  LineError error = LineError::comment;  ///< `none` for a sample
  int field = 0;                         ///< 1-based field at fault (0: the whole line)

  /// \brief True for a sample.
  [[nodiscard]] bool ok() const noexcept { return error == LineError::none; }
};

/// \brief Parses one line (without or with its "\n" / "\r\n").
/// \param[in] text the line
/// \return the sample, `comment`, or the error and field
/// \note Real-time: noexcept, no allocation.
LineParse parse_line(std::string_view text) noexcept;

/// \brief Formats a line in the v1 format (the bridge's side; the recording generator uses it).
/// \param[in]  line the sample
/// \param[out] out  buffer of at least `max_line_length + 2` characters
/// \return characters written, without the terminating NUL (the line ends in '\n'); 0 if the
///         buffer is too short
std::size_t format_line(const TelemetryLine& line, std::span<char> out) noexcept;

/// \brief Joint torque sensor calibration of the thesis (Table 6-1, eq. 5-1) in SI:
/// shared/data/thesis/rrc_k1207i_torque_sensor_calibration.csv. Joint 7 was not calibrated
/// there (placeholder gain -1 in·lbf/count, offset 0).
/// \return gains [N·m per count] and offsets [N·m]
JointTorqueCalibration<joints> thesis_calibration() noexcept;

/// \brief One decoded sample: the joint torque policy's sample and the angles it goes with.
struct RrcSample {
  SensorSample<JointVector> torque{};   ///< holding torques [N·m], stamp, sequence, flags
  JointVector q = JointVector::Zero();  ///< joint angles [rad]
};

/// \brief Turns parsed lines into samples: calibration, `StaleGuard` and the status word.
class TelemetryDecoder {
 public:
  /// \brief A decoder with a calibration and stale limits.
  /// \param[in] calibration counts -> torque per joint
  /// \param[in] guard       sequence and time limits (stamps are the lines' `t`)
  /// \return the decoder, or the guard's configuration error
  static Expected<TelemetryDecoder> make(const JointTorqueCalibration<joints>& calibration,
                                         const StaleGuardConfig& guard);

  /// \brief Decodes one parsed line.
  /// \param[in] line a line that parsed (`LineParse::ok()`)
  /// \return the sample; `stale` when the guard faulted it, `device_fault` for a nonzero status
  /// \note Real-time: noexcept, no allocation.
  RrcSample decode(const TelemetryLine& line) noexcept;

  /// \brief The sample that stands for a line that did not parse: all NaN, `device_fault`.
  /// \param[in] stamp the caller's time for it [s]
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] static RrcSample bad_line(double stamp) noexcept;

  /// \brief Watchdog: true when no line has arrived within the guard's `max_time_gap` of `now`.
  /// \param[in] now time on the lines' clock [s]
  [[nodiscard]] bool is_stale(double now) const noexcept { return guard_.is_stale(now); }

  /// \brief The guard (totals of lost and rejected samples).
  [[nodiscard]] const StaleGuard& guard() const noexcept { return guard_; }

  /// \brief The last guard verdict.
  [[nodiscard]] const StaleCheck& last_check() const noexcept { return last_; }

 private:
  TelemetryDecoder(const JointTorqueCalibration<joints>& c, StaleGuard g) noexcept
      : calibration_(c), guard_(g) {}

  JointTorqueCalibration<joints> calibration_;
  StaleGuard guard_;
  StaleCheck last_{};
};

/// \brief Reads lines from a FILE (a file or a pipe) into a fixed buffer.
class LineReader {
 public:
  /// \brief Reads from `file` (not owned).
  /// \param[in] file an open FILE
  explicit LineReader(std::FILE* file) noexcept : file_(file) {}

  /// \brief The next line, without its line end; a line longer than `max_line_length` is
  /// returned cut to `max_line_length + 1` characters (so it parses as `too_long`) and the rest
  /// is skipped.
  /// \param[out] eof true when the input ended (the returned line is then empty)
  /// \return the line (valid until the next call)
  std::string_view next(bool& eof) noexcept;

  /// \brief Lines read so far.
  [[nodiscard]] std::size_t line_number() const noexcept { return line_number_; }

 private:
  std::FILE* file_;
  std::array<char, max_line_length + 2> buffer_{};
  std::size_t line_number_ = 0;
};

/// \brief Receives feed lines as UDP datagrams (one line each) on a bound socket.
class UdpLineReceiver {
 public:
  /// \brief Binds `local` (use 127.0.0.1; port 0: ephemeral, read it back).
  /// \param[in] local address to listen on
  /// \return the receiver, or `io_error`
  static Expected<UdpLineReceiver> bind(const SocketAddress& local);

  /// \brief The next queued line, if any, without blocking.
  /// \param[out] line the datagram's text (valid until the next call); a datagram longer than
  ///                  `max_line_length` is returned cut so that it parses as `too_long`
  /// \return true when a datagram was read
  /// \note Real-time: noexcept, no allocation.
  bool next(std::string_view& line) noexcept;

  /// \brief Waits up to `timeout` [s] for a datagram.
  /// \param[in] timeout longest wait [s]
  bool wait(double timeout) const noexcept { return socket_.wait_readable(timeout); }

  /// \brief The bound address.
  [[nodiscard]] Expected<SocketAddress> local_address() const { return socket_.local_address(); }

 private:
  explicit UdpLineReceiver(UdpSocket s) noexcept : socket_(std::move(s)) {}

  UdpSocket socket_;
  std::array<std::uint8_t, max_line_length + 2> buffer_{};
};

}  // namespace forcesense::hardware::rrc
