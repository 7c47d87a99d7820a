/// \file
/// \brief Barrett Hand BH8-262 supervisory-mode serial protocol: command builders, reply parser,
/// encoder-count conversions and a blocking-with-timeout client over a POSIX file descriptor.
///
/// Sources (read for facts, no code taken):
/// - Barrett Technology, BarrettHand API 4.4.3 ("BHControl"), BHandSerialDriver.cpp: commands
///   are ASCII terminated by CR ("\r"); the hand echoes the command (the driver discards as
///   many echo bytes as the command has before its CR, then skips white space, so whether and
///   how the CR itself is echoed does not matter and is not settled there); a reply ends with
///   the prompt "=> "; leading and trailing white space around the reply text is not part of it; a
///   reply that starts with "ERR" carries a positive decimal status code after one space; the motor
///   prefix is built by toMotorChar (bhand_motors.cpp): "1", "2", "3" for fingers F1..F3, "G" when
///   all three fingers are addressed, "S" for the spread, and no prefix when all four motors are
///   addressed; commands used: "HI" (initialise), "C"/"O" (close/open), "M n" (move to n encoder
///   counts), "FSET DP n" then "M" (move several motors to different positions together,
///   HandGoToDifferentPositionsHand), "FGET P" (read positions, one integer per addressed motor);
///   default baud rate 9600 (defBaud).
/// - Same file, real-time path: an error is sent as "\n\rERR <code>" followed by "\n\r=> ",
///   which fixes the line ending as LF CR.
/// - BarrettHand API documentation (BHand mainpage, "Status and Error Codes"): status codes from
///   the firmware are positive and several may be summed (bit mask).
/// - Bit meanings of the status codes, as listed by a public BH8-262 serial driver
///   (namespace gripper::barrett, BarrettHandError): 1 no motor board, 2 no motor, 4 motor not
///   initialised, 16 could not reach position, 32 unknown command, 64 unknown parameter name,
///   128 invalid value, 256 write to a read-only parameter, 1024 too many arguments, 2048 invalid
///   real-time header, 4096 invalid motor prefix, 8192 overtemperature, 16384 Ctrl-C abort.
///   Unconfirmed against Barrett's own BH8-262 manual (not available to us).
///
/// Nothing here throws; failures come back as `Status`/`Expected` with a message to act on.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense::hardware::bh8 {

/// \brief Motors of the hand as the bit mask the Barrett API uses (F1 = 1, F2 = 2, F3 = 4,
/// spread = 8; bhand_motors.cpp, toBHMotors).
enum MotorBits : std::uint8_t {
  finger1 = 1,
  finger2 = 2,
  finger3 = 4,
  spread = 8,
  all_fingers = finger1 | finger2 | finger3,
  all_motors = all_fingers | spread,
};

/// \brief Full-scale travel of a finger's inner joint in encoder counts (0 = open).
/// Source: a public BH8-262 driver's constants (ENCODER_FINGER_MAX = 17500 for 140 degrees);
/// unconfirmed against Barrett's manual.
inline constexpr double finger_counts_full_scale = 17500.0;
/// \brief Full-scale travel of the spread in encoder counts (same source, ENCODER_SPREAD_MAX).
inline constexpr double spread_counts_full_scale = 3150.0;
/// \brief Inner finger joint range [rad]: 0 to 140 degrees (BH8-262 manual Table 10, as quoted in
/// /work/shared/data/robots/barrett_bh8.md).
inline constexpr double finger_range = 140.0 * units::degree;
/// \brief Spread range [rad]: 0 to 180 degrees (same table).
inline constexpr double spread_range = 180.0 * units::degree;
/// \brief Encoder counts per radian of the inner finger joint.
inline constexpr double finger_counts_per_rad = finger_counts_full_scale / finger_range;
/// \brief Encoder counts per radian of the spread.
inline constexpr double spread_counts_per_rad = spread_counts_full_scale / spread_range;
/// \brief Slack [counts] accepted beyond the nominal travel when reading positions: encoders of
/// a real hand overshoot their nominal end stops by a little. Our choice, not a vendor figure.
inline constexpr double position_slack_counts = 500.0;

/// \brief Default serial speed of the hand [bit/s] (BHandSerialDriver::defBaud).
inline constexpr int default_baud = 9600;

/// \brief The prompt that ends every reply.
inline constexpr std::string_view prompt = "=> ";

/// \brief Motor prefix for a set of motors, as Barrett's toMotorChar builds it: "" for all four,
/// "G" for the three fingers, else the finger digits, then "S" for the spread.
/// \param[in] motors bit mask of `MotorBits`; must be non-zero and <= 15.
/// \return the prefix, or `invalid_argument` for an empty or out-of-range mask.
Expected<std::string> motor_prefix(unsigned motors);

/// \brief "HI\r": initialise all motors (find the encoder index of each).
std::string initialise_command();
/// \brief "GC\r": close the three fingers.
std::string close_fingers_command();
/// \brief "GO\r": open the three fingers.
std::string open_fingers_command();
/// \brief "SM <counts>\r": move the spread to an angle.
/// \param[in] angle spread angle [rad], in [0, spread_range].
/// \return the command, or `not_finite` / `out_of_range`.
Expected<std::string> spread_command(double angle);
/// \brief "<p>FSET DP <counts>\r" with prefix p = "1", "2", "3" (fingers) or "S" (spread): set
/// the position that a following "M" moves to.
/// \param[in] motor motor number 1..3 (finger) or 4 (spread).
/// \param[in] angle joint angle [rad], inner finger joint for 1..3, spread for 4.
/// \return the command, or `invalid_argument` / `not_finite` / `out_of_range`.
Expected<std::string> set_default_position_command(int motor, double angle);
/// \brief "M\r": move all motors to their default positions (set by FSET DP).
std::string move_to_default_command();
/// \brief "FGET P\r": read the positions of all four motors (F1, F2, F3, spread).
std::string get_positions_command();

/// \brief A hand's reply, split from the echo and the prompt.
struct Reply {
  std::string text;     ///< reply text with surrounding white space removed ("" for none)
  int status_code = 0;  ///< positive firmware status from an "ERR n" reply, 0 when none
};

/// \brief Parses everything the hand sent back for one command: the echo of `command` (without
/// its CR), then the reply text, then the prompt "=> ".
/// \param[in] command the command sent, with or without its trailing CR.
/// \param[in] received every byte read back, in order.
/// \return the reply; `parse_error` when the echo differs from the command, the prompt is missing
/// or not at the end, or an "ERR" reply has no valid positive code.
Expected<Reply> parse_exchange(std::string_view command, std::string_view received);

/// \brief Human text for a status bit mask, e.g. "unknown command (32)".
std::string describe_status(int status_code);

/// \brief Parses the reply to "FGET P" for all four motors and converts counts to radians.
/// \param[in] reply_text reply text: four decimal integers separated by white space.
/// \return angles [rad] of F1, F2, F3 inner joints and the spread (this order is inferred from
/// the motor numbering; the driver only reads "as many values as present"); `parse_error` for
/// anything but exactly four integers, `out_of_range` for counts outside the travel plus
/// `position_slack_counts`.
Expected<std::array<double, 4>> parse_positions(std::string_view reply_text);

/// \brief Configures a tty for the hand: raw 8N1, no flow control, the given speed.
/// \param[in] fd an open tty (a serial port or a pseudo-terminal).
/// \param[in] baud 9600, 19200 or 38400 (the speeds the Barrett API accepts for a BH8-262).
/// \return `io_error` with errno text when termios refuses, `invalid_argument` for another speed.
Status configure_tty(int fd, int baud);

/// \brief Opens a serial device for the hand and configures it (`configure_tty`).
/// \param[in] path device path such as "/dev/ttyUSB0".
/// \param[in] baud serial speed [bit/s].
/// \return an owned file descriptor (close it with `::close`), or `io_error`.
Expected<int> open_tty(const std::string& path, int baud = default_baud);

/// \brief Timeouts of the client [s]. Initialisation and moves reply only when the motion ends.
struct Timeouts {
  double query = 1.0;    ///< "FGET" and "FSET" [s]
  double motion = 10.0;  ///< "GC", "GO", "SM", "M" [s]
  double init = 30.0;    ///< "HI" [s]
};

/// \brief Blocking-with-timeout BH8-262 client; owns the file descriptor of the hand's tty.
///
/// Invariant: at most one command is in flight; before each command, stale input is discarded,
/// so a late reply to an earlier, timed-out command is not read as the answer to a new one
/// (the protocol has no sequence numbers: a reply that arrives after the discard but before the
/// new echo is caught by the echo and single-prompt checks of `parse_exchange`). A silent or
/// garbled hand yields an error, never a stale "ok".
class Client {
 public:
  /// \brief Opens the hand's serial device (`open_tty`) and owns it.
  /// \param[in] path device path such as "/dev/ttyUSB0".
  /// \param[in] baud serial speed [bit/s].
  /// \param[in] timeouts reply deadlines [s].
  /// \return the client, or `io_error` / `invalid_argument` from `open_tty`.
  static Expected<Client> open(const std::string& path,
                               int baud = default_baud,
                               Timeouts timeouts = {});

  /// \brief Takes ownership of `fd`, already configured (e.g. by `configure_tty`).
  /// \param[in] fd file descriptor of the hand's tty; closed by the destructor.
  /// \param[in] timeouts reply deadlines [s].
  explicit Client(int fd, Timeouts timeouts = {}) noexcept : fd_(fd), timeouts_(timeouts) {}

  ~Client();
  Client(Client&& other) noexcept;
  Client& operator=(Client&& other) noexcept;
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// \brief Sends one command and waits for its prompt.
  /// \param[in] command command with its trailing CR (the builders above add it).
  /// \param[in] timeout deadline for the whole reply [s], > 0.
  /// \return the parsed reply (an "ERR n" reply is a value with `status_code` n); `io_error` on a
  /// write failure, a closed line or no prompt before the deadline ("no reply within ..."),
  /// `parse_error` for a garbled reply, `invalid_argument` for a bad timeout.
  Expected<Reply> transact(std::string_view command, double timeout);

  /// \brief "HI": initialise the hand. Fails on any "ERR" reply or timeout.
  Status initialise();
  /// \brief "GC": close the fingers.
  Status close_fingers();
  /// \brief "GO": open the fingers.
  Status open_fingers();
  /// \brief "SM": move the spread.
  /// \param[in] angle spread angle [rad] in [0, spread_range].
  Status spread_to(double angle);
  /// \brief Moves all four motors together: "FSET DP" for each, then "M".
  /// \param[in] angles F1, F2, F3 inner joints and spread [rad].
  Status move_to(const std::array<double, 4>& angles);
  /// \brief "FGET P": current angles [rad] of F1, F2, F3 inner joints and the spread.
  Expected<std::array<double, 4>> read_positions();

 private:
  Status command_ok(std::string_view command, double timeout);

  int fd_;
  Timeouts timeouts_;
};

}  // namespace forcesense::hardware::bh8
