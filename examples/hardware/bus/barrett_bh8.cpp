// BH8-262 supervisory protocol; the facts and their sources are listed in barrett_bh8.hpp.
#include "barrett_bh8.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>
#include <utility>

namespace forcesense::hardware::bh8 {
namespace {

constexpr std::size_t max_reply_bytes = 4096;  // a position reply is < 40 bytes
constexpr int max_drain_reads = 64;            // bound on discarding stale input

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) {
    s.remove_prefix(1);
  }
  while (!s.empty() && is_space(s.back())) {
    s.remove_suffix(1);
  }
  return s;
}

std::string_view strip_cr(std::string_view command) {
  if (!command.empty() && command.back() == '\r') {
    command.remove_suffix(1);
  }
  return command;
}

std::string errno_text(const char* what) {
  std::string s(what);
  s += ": ";
  s += std::strerror(errno);
  return s;
}

// Printable form of received bytes for messages: CR and LF spelled out.
std::string printable(std::string_view bytes) {
  std::string out;
  for (const char c : bytes.substr(0, 80)) {
    if (c == '\r') {
      out += "\\r";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c >= 0x20 && c < 0x7f) {
      out += c;
    } else {
      out += '?';
    }
  }
  return out;
}

// Angle [rad] to encoder counts, with the joint's range checked.
Expected<long> to_counts(double angle, double range, double counts_per_rad, const char* joint) {
  if (!std::isfinite(angle)) {
    return make_error(Errc::not_finite, std::string(joint) + " angle is not finite");
  }
  constexpr double tolerance = 1e-9;  // rad; absorbs rounding of a value computed as range
  if (angle < -tolerance || angle > range + tolerance) {
    return make_error(Errc::out_of_range, std::string(joint) + " angle " + std::to_string(angle) +
                                              " rad is outside [0, " + std::to_string(range) +
                                              "] rad");
  }
  return std::lround(std::clamp(angle, 0.0, range) * counts_per_rad);
}

}  // namespace

Expected<std::string> motor_prefix(unsigned motors) {
  if (motors == 0 || motors > all_motors) {
    return make_error(Errc::invalid_argument,
                      "motor mask must name at least one of F1, F2, F3, spread (1..15); got " +
                          std::to_string(motors));
  }
  if (motors == all_motors) {
    return std::string();
  }
  std::string prefix;
  if ((motors & all_fingers) == all_fingers) {
    prefix += 'G';
  } else {
    if ((motors & finger1) != 0U) {
      prefix += '1';
    }
    if ((motors & finger2) != 0U) {
      prefix += '2';
    }
    if ((motors & finger3) != 0U) {
      prefix += '3';
    }
  }
  if ((motors & spread) != 0U) {
    prefix += 'S';
  }
  return prefix;
}

std::string initialise_command() {
  return "HI\r";
}

std::string close_fingers_command() {
  return "GC\r";
}

std::string open_fingers_command() {
  return "GO\r";
}

std::string move_to_default_command() {
  return "M\r";
}

std::string get_positions_command() {
  return "FGET P\r";
}

Expected<std::string> spread_command(double angle) {
  auto counts = to_counts(angle, spread_range, spread_counts_per_rad, "spread");
  if (!counts) {
    return counts.error();
  }
  return "SM " + std::to_string(*counts) + "\r";
}

Expected<std::string> set_default_position_command(int motor, double angle) {
  if (motor < 1 || motor > 4) {
    return make_error(
        Errc::invalid_argument,
        "motor number must be 1..3 (fingers) or 4 (spread); got " + std::to_string(motor));
  }
  const bool is_spread = motor == 4;
  auto counts = is_spread ? to_counts(angle, spread_range, spread_counts_per_rad, "spread")
                          : to_counts(angle, finger_range, finger_counts_per_rad, "finger");
  if (!counts) {
    return counts.error();
  }
  // The prefix of one motor: "1", "2", "3" or, for the spread, "S" (toMotorChar of 1 << (m-1)).
  auto prefix = motor_prefix(1U << static_cast<unsigned>(motor - 1));
  if (!prefix) {
    return prefix.error();
  }
  return *prefix + "FSET DP " + std::to_string(*counts) + "\r";
}

Expected<Reply> parse_exchange(std::string_view command, std::string_view received) {
  const std::string_view echo = strip_cr(command);
  if (received.substr(0, echo.size()) != echo) {
    return make_error(Errc::parse_error, "the hand's echo '" + printable(received) +
                                             "' does not start with the command '" +
                                             printable(echo) + "'");
  }
  std::string_view rest = received.substr(echo.size());
  if (rest.size() < prompt.size() || rest.substr(rest.size() - prompt.size()) != prompt) {
    return make_error(Errc::parse_error,
                      "reply '" + printable(rest) + "' does not end with the prompt '=> '");
  }
  rest.remove_suffix(prompt.size());
  if (rest.find(prompt) != std::string_view::npos) {
    return make_error(Errc::parse_error,
                      "reply '" + printable(rest) + "' holds more than one prompt (out of step)");
  }
  const std::string_view body = trim(rest);
  Reply reply;
  if (body.substr(0, 3) == "ERR") {
    const std::string_view code_text = body.substr(3);
    if (code_text.size() < 2 || code_text.front() != ' ') {
      return make_error(Errc::parse_error,
                        "error reply '" + printable(body) + "' has no status code");
    }
    const char* first = code_text.data() + 1;
    const char* last = code_text.data() + code_text.size();
    int code = 0;
    const auto [end, ec] = std::from_chars(first, last, code);
    if (ec != std::errc() || end != last || code <= 0) {
      return make_error(Errc::parse_error,
                        "error reply '" + printable(body) + "' has no positive decimal code");
    }
    reply.status_code = code;
    return reply;
  }
  reply.text = std::string(body);
  return reply;
}

std::string describe_status(int status_code) {
  struct Bit {
    int value;
    const char* text;
  };

  static constexpr std::array<Bit, 13> bits{{{1, "no motor board found"},
                                             {2, "no motor found"},
                                             {4, "motor not initialised"},
                                             {16, "could not reach position"},
                                             {32, "unknown command"},
                                             {64, "unknown parameter name"},
                                             {128, "invalid value"},
                                             {256, "write to a read-only parameter"},
                                             {1024, "too many arguments"},
                                             {2048, "invalid real-time control block header"},
                                             {4096, "command cannot take a motor prefix"},
                                             {8192, "overtemperature fault"},
                                             {16384, "aborted by Ctrl-C"}}};
  std::string out;
  int known = 0;
  for (const Bit& b : bits) {
    if ((status_code & b.value) != 0) {
      if (!out.empty()) {
        out += ", ";
      }
      out += b.text;
      known |= b.value;
    }
  }
  if ((status_code & ~known) != 0) {
    if (!out.empty()) {
      out += ", ";
    }
    out += "unlisted bits";
  }
  return out + " (" + std::to_string(status_code) + ")";
}

Expected<std::array<double, 4>> parse_positions(std::string_view reply_text) {
  std::array<double, 4> angles{};
  std::size_t count = 0;
  std::string_view rest = trim(reply_text);
  while (!rest.empty()) {
    if (count == angles.size()) {
      return make_error(Errc::parse_error,
                        "position reply '" + printable(reply_text) + "' has more than 4 values");
    }
    long counts = 0;
    const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), counts);
    const std::size_t used = static_cast<std::size_t>(end - rest.data());
    if (ec != std::errc() || (used < rest.size() && !is_space(rest[used]))) {
      return make_error(Errc::parse_error, "position reply '" + printable(reply_text) +
                                               "' holds a value that is not an integer");
    }
    const bool is_spread = count == 3;
    const double full = is_spread ? spread_counts_full_scale : finger_counts_full_scale;
    const auto c = static_cast<double>(counts);
    if (c < -position_slack_counts || c > full + position_slack_counts) {
      return make_error(Errc::out_of_range, "position " + std::to_string(counts) + " counts of " +
                                                (is_spread ? "the spread" : "a finger") +
                                                " is outside its travel");
    }
    angles[count] = c / (is_spread ? spread_counts_per_rad : finger_counts_per_rad);
    ++count;
    rest = trim(rest.substr(used));
  }
  if (count != angles.size()) {
    return make_error(Errc::parse_error, "position reply '" + printable(reply_text) + "' has " +
                                             std::to_string(count) + " values, expected 4");
  }
  return angles;
}

Status configure_tty(int fd, int baud) {
  speed_t speed = B9600;
  switch (baud) {
    case 9600:
      speed = B9600;
      break;
    case 19200:
      speed = B19200;
      break;
    case 38400:
      speed = B38400;
      break;
    default:
      return make_error(Errc::invalid_argument,
                        "baud must be 9600, 19200 or 38400; got " + std::to_string(baud));
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    return make_error(Errc::io_error, errno_text("tcgetattr on the hand's tty"));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    return make_error(Errc::io_error, errno_text("setting the hand's tty to raw 8N1"));
  }
  return {};
}

Expected<int> open_tty(const std::string& path, int baud) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    return make_error(Errc::io_error, errno_text(("opening " + path).c_str()));
  }
  Status s = configure_tty(fd, baud);
  if (!s) {
    ::close(fd);
    return s.error();
  }
  return fd;
}

Expected<Client> Client::open(const std::string& path, int baud, Timeouts timeouts) {
  auto fd = open_tty(path, baud);
  if (!fd) {
    return fd.error();
  }
  return Client(*fd, timeouts);
}

Client::~Client() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

Client::Client(Client&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), timeouts_(other.timeouts_) {}

Client& Client::operator=(Client&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = std::exchange(other.fd_, -1);
    timeouts_ = other.timeouts_;
  }
  return *this;
}

Expected<Reply> Client::transact(std::string_view command, double timeout) {
  using Clock = std::chrono::steady_clock;
  if (!(timeout > 0.0) || !std::isfinite(timeout)) {
    return make_error(Errc::invalid_argument, "reply timeout must be finite and > 0 s");
  }
  if (command.empty() || command.back() != '\r') {
    return make_error(Errc::invalid_argument, "a command must end with CR");
  }
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout));
  auto remaining_ms = [&]() {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    return static_cast<int>(std::max<long long>(0, left.count()));
  };

  // Discard stale input, such as a late reply to a command that timed out.
  char scratch[256];
  for (int i = 0; i < max_drain_reads; ++i) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) {
      break;
    }
    if (::read(fd_, scratch, sizeof scratch) <= 0) {
      break;
    }
  }

  std::size_t written = 0;
  while (written < command.size()) {
    const ssize_t n = ::write(fd_, command.data() + written, command.size() - written);
    if (n > 0) {
      written += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      return make_error(Errc::io_error, errno_text("writing to the hand"));
    }
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, remaining_ms()) == 0 || remaining_ms() == 0) {
      return make_error(Errc::io_error,
                        "timeout writing '" + printable(strip_cr(command)) + "' to the hand");
    }
  }

  const std::size_t echo_size = strip_cr(command).size();
  std::string received;
  while (true) {
    if (received.size() >= echo_size + prompt.size() &&
        std::string_view(received).substr(received.size() - prompt.size()) == prompt) {
      break;
    }
    if (received.size() > max_reply_bytes) {
      return make_error(Errc::parse_error, "reply to '" + printable(strip_cr(command)) +
                                               "' is longer than 4096 bytes without a prompt");
    }
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, remaining_ms());
    if (ready < 0 && errno == EINTR) {
      continue;
    }
    if (ready < 0) {
      return make_error(Errc::io_error, errno_text("waiting for the hand"));
    }
    if (ready == 0) {
      return make_error(Errc::io_error, "no reply within " + std::to_string(timeout) + " s to '" +
                                            printable(strip_cr(command)) + "' (received '" +
                                            printable(received) +
                                            "'); check the cable, power and baud rate");
    }
    const ssize_t n = ::read(fd_, scratch, sizeof scratch);
    if (n == 0 || (n < 0 && errno == EIO)) {
      return make_error(Errc::io_error, "the hand's line closed while waiting for a reply");
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      return make_error(Errc::io_error, errno_text("reading from the hand"));
    }
    if (n > 0) {
      received.append(scratch, static_cast<std::size_t>(n));
    }
  }
  return parse_exchange(command, received);
}

Status Client::command_ok(std::string_view command, double timeout) {
  auto reply = transact(command, timeout);
  if (!reply) {
    return reply.error();
  }
  if (reply->status_code != 0) {
    return make_error(Errc::io_error, "the hand answered '" + printable(strip_cr(command)) +
                                          "' with ERR " + std::to_string(reply->status_code) +
                                          ": " + describe_status(reply->status_code));
  }
  return {};
}

Status Client::initialise() {
  return command_ok(initialise_command(), timeouts_.init);
}

Status Client::close_fingers() {
  return command_ok(close_fingers_command(), timeouts_.motion);
}

Status Client::open_fingers() {
  return command_ok(open_fingers_command(), timeouts_.motion);
}

Status Client::spread_to(double angle) {
  auto command = spread_command(angle);
  if (!command) {
    return command.error();
  }
  return command_ok(*command, timeouts_.motion);
}

Status Client::move_to(const std::array<double, 4>& angles) {
  // Build every command first so that a bad angle moves nothing.
  std::array<std::string, 4> commands;
  for (int m = 1; m <= 4; ++m) {
    auto c = set_default_position_command(m, angles[static_cast<std::size_t>(m - 1)]);
    if (!c) {
      return c.error();
    }
    commands[static_cast<std::size_t>(m - 1)] = std::move(*c);
  }
  for (const std::string& c : commands) {
    Status s = command_ok(c, timeouts_.query);
    if (!s) {
      return s;
    }
  }
  return command_ok(move_to_default_command(), timeouts_.motion);
}

Expected<std::array<double, 4>> Client::read_positions() {
  auto reply = transact(get_positions_command(), timeouts_.query);
  if (!reply) {
    return reply.error();
  }
  if (reply->status_code != 0) {
    return make_error(Errc::io_error, "the hand answered 'FGET P' with ERR " +
                                          std::to_string(reply->status_code) + ": " +
                                          describe_status(reply->status_code));
  }
  return parse_positions(reply->text);
}

}  // namespace forcesense::hardware::bh8
