// Barrett BH8-262 supervisory protocol: builders and parsers byte by byte, and the client
// against a fake hand on a pseudo-terminal that answers like the real one (echo of every
// character but CR, "\n\r" line ends, "ERR n" replies, the "=> " prompt; see barrett_bh8.hpp).
#include <array>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fcntl.h>
#include <limits>
#include <mutex>
#include <numbers>
#include <poll.h>
#include <pty.h>
#include <string>
#include <string_view>
#include <thread>
#include <unistd.h>
#include <utility>

#include <forcesense/core/units.hpp>

#include "barrett_bh8.hpp"
#include "support/catch.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using forcesense::Errc;
namespace bh8 = forcesense::hardware::bh8;

namespace {

// How the fake hand behaves.
enum class Mode {
  normal,             // answers every command
  silent,             // reads everything, never writes
  no_prompt,          // echoes and answers but never sends the prompt
  bad_echo,           // echoes a different character first
  delay_first_reply,  // answers the first command 300 ms late, the rest at once
};

// A fake BH8-262 on the master side of a pty, in a thread that ends when the fake is destroyed
// or after `lifetime` at the latest. Which status code it sends for which condition is our
// choice (4 "motor not initialised" for motion before HI, 32 for an unknown command, 128 for a
// value out of range); the reply format is the hand's.
class FakeHand {
 public:
  FakeHand(int master, Mode mode, std::chrono::milliseconds lifetime = std::chrono::seconds(5))
      : master_(master), mode_(mode), deadline_(std::chrono::steady_clock::now() + lifetime) {
    thread_ = std::thread([this] { run(); });
  }

  FakeHand(const FakeHand&) = delete;
  FakeHand& operator=(const FakeHand&) = delete;

  ~FakeHand() {
    stop_ = true;
    thread_.join();
  }

  void set_positions(const std::array<long, 4>& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    position_ = p;
  }

  int commands_seen() const { return commands_seen_; }

 private:
  void write_all(const std::string& s) const {
    std::size_t done = 0;
    for (int tries = 0; done < s.size() && tries < 100; ++tries) {
      const ssize_t n = ::write(master_, s.data() + done, s.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      }
    }
  }

  std::string answer(const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto number_after = [&](std::size_t at, long& value) {
      const char* first = line.data() + at;
      const char* last = line.data() + line.size();
      const auto [end, ec] = std::from_chars(first, last, value);
      return ec == std::errc() && end == last;
    };
    if (line == "HI") {
      initialised_ = true;
      return "";
    }
    if (line == "FGET P") {
      return std::to_string(position_[0]) + " " + std::to_string(position_[1]) + " " +
             std::to_string(position_[2]) + " " + std::to_string(position_[3]);
    }
    const bool motion = line == "GC" || line == "GO" || line == "M" || line.rfind("SM ", 0) == 0;
    if (motion && !initialised_) {
      return "ERR 4";
    }
    if (line == "GC" || line == "GO") {
      const long p = line == "GC" ? 17500 : 0;
      position_[0] = position_[1] = position_[2] = p;
      return "";
    }
    if (line == "M") {
      position_ = default_;
      return "";
    }
    long value = 0;
    if (line.rfind("SM ", 0) == 0 && number_after(3, value)) {
      if (value < 0 || value > 3150) {
        return "ERR 128";
      }
      position_[3] = value;
      return "";
    }
    if (line.size() > 8 && line.substr(1, 8) == "FSET DP " && number_after(9, value)) {
      const std::size_t motor = std::string_view("123S").find(line[0]);
      if (motor == std::string_view::npos) {
        return "ERR 4096";  // not a single-motor prefix
      }
      default_[motor] = value;
      return "";
    }
    return "ERR 32";
  }

  void run() {
    std::string line;
    while (!stop_ && std::chrono::steady_clock::now() < deadline_) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0 || (p.revents & POLLIN) == 0) {
        continue;
      }
      char buf[64];
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) {
        return;
      }
      for (ssize_t i = 0; i < n; ++i) {
        const char c = buf[i];
        if (mode_ == Mode::silent) {
          continue;
        }
        if (c != '\r') {
          line += c;
          write_all(std::string(1, (mode_ == Mode::bad_echo && line.size() == 1) ? '#' : c));
          continue;
        }
        ++commands_seen_;
        const std::string body = answer(line);
        line.clear();
        if (mode_ == Mode::delay_first_reply && commands_seen_ == 1) {
          std::this_thread::sleep_for(std::chrono::milliseconds(300));
        }
        std::string out = "\n\r";
        if (!body.empty()) {
          out += body + "\n\r";
        }
        if (mode_ != Mode::no_prompt) {
          out += "=> ";
        }
        write_all(out);
      }
    }
  }

  int master_;
  Mode mode_;
  std::chrono::steady_clock::time_point deadline_;
  std::atomic<bool> stop_{false};
  std::atomic<int> commands_seen_{0};
  std::mutex mutex_;
  bool initialised_ = false;
  std::array<long, 4> position_{0, 0, 0, 0};
  std::array<long, 4> default_{0, 0, 0, 0};
  std::thread thread_;
};

// A pty pair: the client's end configured as the hand's tty would be.
struct Pty {
  int master = -1;
  int slave = -1;

  Pty() {
    REQUIRE(::openpty(&master, &slave, nullptr, nullptr, nullptr) == 0);
    REQUIRE(bh8::configure_tty(slave, bh8::default_baud).ok());
  }

  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  ~Pty() {
    if (master >= 0) {
      ::close(master);
    }
    if (slave >= 0) {
      ::close(slave);
    }
  }

  // Hands the client's end to a `Client`, which then owns it.
  int take_slave() { return std::exchange(slave, -1); }
};

constexpr bh8::Timeouts short_timeouts{0.3, 0.3, 0.3};

}  // namespace

TEST_CASE("BH8 command builders produce the hand's commands byte by byte", "[hardware][bh8]") {
  CHECK(bh8::initialise_command() == "HI\r");
  CHECK(bh8::close_fingers_command() == "GC\r");
  CHECK(bh8::open_fingers_command() == "GO\r");
  CHECK(bh8::move_to_default_command() == "M\r");
  CHECK(bh8::get_positions_command() == "FGET P\r");

  auto half = bh8::spread_command(std::numbers::pi / 2.0);
  REQUIRE(half);
  CHECK(*half == "SM 1575\r");
  auto full = bh8::set_default_position_command(1, 140.0 * forcesense::units::degree);
  REQUIRE(full);
  CHECK(*full == "1FSET DP 17500\r");
  auto spread = bh8::set_default_position_command(4, 0.0);
  REQUIRE(spread);
  CHECK(*spread == "SFSET DP 0\r");
}

TEST_CASE("BH8 command builders reject bad motors and angles", "[hardware][bh8]") {
  CHECK(bh8::spread_command(std::nan("")).code() == Errc::not_finite);
  CHECK(bh8::spread_command(-0.1).code() == Errc::out_of_range);
  CHECK(bh8::spread_command(std::numbers::pi + 0.01).code() == Errc::out_of_range);
  CHECK(bh8::set_default_position_command(0, 0.0).code() == Errc::invalid_argument);
  CHECK(bh8::set_default_position_command(5, 0.0).code() == Errc::invalid_argument);
  CHECK(bh8::set_default_position_command(2, 2.5).code() == Errc::out_of_range);
  CHECK(bh8::set_default_position_command(3, std::numeric_limits<double>::infinity()).code() ==
        Errc::not_finite);
}

TEST_CASE("BH8 motor prefixes follow Barrett's toMotorChar", "[hardware][bh8]") {
  CHECK(bh8::motor_prefix(bh8::all_motors).value().empty());
  CHECK(bh8::motor_prefix(bh8::all_fingers).value() == "G");
  CHECK(bh8::motor_prefix(bh8::finger1).value() == "1");
  CHECK(bh8::motor_prefix(bh8::finger1 | bh8::finger3).value() == "13");
  CHECK(bh8::motor_prefix(bh8::spread).value() == "S");
  CHECK(bh8::motor_prefix(bh8::finger2 | bh8::spread).value() == "2S");
  CHECK(bh8::motor_prefix(bh8::all_fingers).value() == "G");
  CHECK(bh8::motor_prefix(0).code() == Errc::invalid_argument);
  CHECK(bh8::motor_prefix(16).code() == Errc::invalid_argument);
}

TEST_CASE("BH8 exchange parser accepts echo, reply text and prompt", "[hardware][bh8]") {
  auto ok = bh8::parse_exchange("GC\r", "GC\n\r=> ");
  REQUIRE(ok);
  CHECK(ok->text.empty());
  CHECK(ok->status_code == 0);

  auto positions = bh8::parse_exchange("FGET P", "FGET P\n\r1 2 3 4\n\r=> ");
  REQUIRE(positions);
  CHECK(positions->text == "1 2 3 4");

  auto error = bh8::parse_exchange("HI\r", "HI\n\rERR 4\n\r=> ");
  REQUIRE(error);
  CHECK(error->status_code == 4);
  CHECK(error->text.empty());
}

TEST_CASE("BH8 exchange parser rejects malformed replies with reasons", "[hardware][bh8]") {
  SECTION("no prompt") {
    auto r = bh8::parse_exchange("GC\r", "GC\n\r");
    CHECK(r.code() == Errc::parse_error);
    CHECK_THAT(r.error().message, Contains("prompt"));
  }
  SECTION("prompt without its space") {
    CHECK(!bh8::parse_exchange("GC\r", "GC\n\r=>"));
  }
  SECTION("echo differs") {
    auto r = bh8::parse_exchange("GC\r", "GO\n\r=> ");
    CHECK(r.code() == Errc::parse_error);
    CHECK_THAT(r.error().message, Contains("echo"));
  }
  SECTION("truncated echo") {
    CHECK(!bh8::parse_exchange("FGET P\r", "FGE"));
  }
  SECTION("two prompts") {
    auto r = bh8::parse_exchange("GC\r", "GC\n\r=> \n\r=> ");
    CHECK(r.code() == Errc::parse_error);
    CHECK_THAT(r.error().message, Contains("more than one prompt"));
  }
  SECTION("error replies without a valid code") {
    CHECK(bh8::parse_exchange("GC\r", "GC\n\rERR\n\r=> ").code() == Errc::parse_error);
    CHECK(bh8::parse_exchange("GC\r", "GC\n\rERR x\n\r=> ").code() == Errc::parse_error);
    CHECK(bh8::parse_exchange("GC\r", "GC\n\rERR 0\n\r=> ").code() == Errc::parse_error);
    CHECK(bh8::parse_exchange("GC\r", "GC\n\rERR 4x\n\r=> ").code() == Errc::parse_error);
    CHECK(bh8::parse_exchange("GC\r", "GC\n\rERR -4\n\r=> ").code() == Errc::parse_error);
    CHECK(bh8::parse_exchange("GC\r", "GC\n\rERR4\n\r=> ").code() == Errc::parse_error);
  }
}

TEST_CASE("BH8 status codes are described bit by bit", "[hardware][bh8]") {
  CHECK_THAT(bh8::describe_status(32), Contains("unknown command"));
  const std::string both = bh8::describe_status(36);
  CHECK_THAT(both, Contains("unknown command"));
  CHECK_THAT(both, Contains("motor not initialised"));
  CHECK_THAT(bh8::describe_status(8), Contains("unlisted"));
}

TEST_CASE("BH8 position replies convert counts to radians", "[hardware][bh8]") {
  auto p = bh8::parse_positions("17500 8750 0 3150");
  REQUIRE(p);
  CHECK_THAT((*p)[0], WithinAbs(140.0 * forcesense::units::degree, 1e-12));
  CHECK_THAT((*p)[1], WithinAbs(70.0 * forcesense::units::degree, 1e-12));
  CHECK_THAT((*p)[2], WithinAbs(0.0, 1e-12));
  CHECK_THAT((*p)[3], WithinAbs(std::numbers::pi, 1e-12));
  CHECK(bh8::parse_positions("  1 2 3 4  ").has_value());
}

TEST_CASE("BH8 position replies with the wrong shape or range are rejected", "[hardware][bh8]") {
  CHECK(bh8::parse_positions("1 2 3").code() == Errc::parse_error);
  CHECK(bh8::parse_positions("1 2 3 4 5").code() == Errc::parse_error);
  CHECK(bh8::parse_positions("").code() == Errc::parse_error);
  CHECK(bh8::parse_positions("1 2 x 4").code() == Errc::parse_error);
  CHECK(bh8::parse_positions("12a 0 0 0").code() == Errc::parse_error);
  CHECK(bh8::parse_positions("99999 0 0 0").code() == Errc::out_of_range);
  CHECK(bh8::parse_positions("0 0 0 9999").code() == Errc::out_of_range);
  CHECK(bh8::parse_positions("-600 0 0 0").code() == Errc::out_of_range);
}

TEST_CASE("BH8 client runs the cabinet demo's commands against a fake hand", "[hardware][bh8]") {
  Pty pty;
  FakeHand hand(pty.master, Mode::normal);
  bh8::Client client(pty.take_slave(), short_timeouts);

  REQUIRE(client.initialise().ok());
  REQUIRE(client.spread_to(std::numbers::pi / 2.0).ok());
  REQUIRE(client.close_fingers().ok());
  auto closed = client.read_positions();
  REQUIRE(closed);
  CHECK_THAT((*closed)[0], WithinAbs(bh8::finger_range, 1e-12));
  CHECK_THAT((*closed)[3], WithinAbs(std::numbers::pi / 2.0, 1e-12));

  REQUIRE(client.open_fingers().ok());
  const std::array<double, 4> target{0.5, 1.0, 1.5, 2.0};
  REQUIRE(client.move_to(target).ok());
  auto moved = client.read_positions();
  REQUIRE(moved);
  for (std::size_t i = 0; i < 4; ++i) {
    const double per_count =
        1.0 / (i == 3 ? bh8::spread_counts_per_rad : bh8::finger_counts_per_rad);
    CHECK_THAT((*moved)[i], WithinAbs(target[i], per_count));  // rounded to whole counts
  }
}

TEST_CASE("BH8 client reports the hand's ERR replies as failures", "[hardware][bh8]") {
  Pty pty;
  FakeHand hand(pty.master, Mode::normal);
  bh8::Client client(pty.take_slave(), short_timeouts);

  forcesense::Status closed = client.close_fingers();  // before HI
  REQUIRE_FALSE(closed.ok());
  CHECK_THAT(closed.error().message, Contains("ERR 4"));
  CHECK_THAT(closed.error().message, Contains("motor not initialised"));

  auto unknown = client.transact("XYZ\r", 0.3);
  REQUIRE(unknown);
  CHECK(unknown->status_code == 32);

  REQUIRE(client.initialise().ok());
  auto too_far = client.transact("SM 9000\r", 0.3);
  REQUIRE(too_far);
  CHECK(too_far->status_code == 128);
}

TEST_CASE("BH8 client against a silent hand ends in a timeout fault", "[hardware][bh8]") {
  Pty pty;
  FakeHand hand(pty.master, Mode::silent);
  bh8::Client client(pty.take_slave(), {0.1, 0.1, 0.1});

  const auto start = std::chrono::steady_clock::now();
  forcesense::Status init = client.initialise();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE_FALSE(init.ok());
  CHECK(init.code() == Errc::io_error);
  CHECK_THAT(init.error().message, Contains("no reply within"));
  CHECK(waited >= 0.09);
  CHECK(waited < 1.0);

  auto positions = client.read_positions();
  REQUIRE_FALSE(positions);
  CHECK(positions.code() == Errc::io_error);
  CHECK_FALSE(client.close_fingers().ok());
}

TEST_CASE("BH8 client never reads a late reply as the answer to a new command", "[hardware][bh8]") {
  Pty pty;
  FakeHand hand(pty.master, Mode::delay_first_reply);
  bh8::Client client(pty.take_slave(), {0.1, 0.1, 0.1});

  // The first query times out; its reply (all zeros) arrives later and waits in the tty.
  REQUIRE_FALSE(client.read_positions().has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  hand.set_positions({1000, 2000, 3000, 1500});

  auto fresh = client.read_positions();
  REQUIRE(fresh);
  CHECK_THAT((*fresh)[0], WithinAbs(1000.0 / bh8::finger_counts_per_rad, 1e-12));
  CHECK_THAT((*fresh)[3], WithinAbs(1500.0 / bh8::spread_counts_per_rad, 1e-12));
}

TEST_CASE("BH8 client rejects a hand without prompt or with a wrong echo", "[hardware][bh8]") {
  SECTION("no prompt") {
    Pty pty;
    FakeHand hand(pty.master, Mode::no_prompt);
    bh8::Client client(pty.take_slave(), {0.1, 0.1, 0.1});
    forcesense::Status s = client.initialise();
    CHECK(s.code() == Errc::io_error);
    CHECK_THAT(s.error().message, Contains("no reply within"));
  }
  SECTION("wrong echo") {
    Pty pty;
    FakeHand hand(pty.master, Mode::bad_echo);
    bh8::Client client(pty.take_slave(), {0.3, 0.3, 0.3});
    CHECK(client.initialise().code() == Errc::parse_error);
  }
}

TEST_CASE("BH8 client fails cleanly on a closed line and on bad arguments", "[hardware][bh8]") {
  Pty pty;
  ::close(pty.master);
  pty.master = -1;
  bh8::Client client(pty.take_slave(), {0.2, 0.2, 0.2});
  forcesense::Status s = client.initialise();
  CHECK(s.code() == Errc::io_error);

  CHECK(client.transact("HI\r", 0.0).code() == Errc::invalid_argument);
  CHECK(client.transact("HI\r", std::nan("")).code() == Errc::invalid_argument);
  CHECK(client.transact("HI", 0.1).code() == Errc::invalid_argument);
  CHECK(client.spread_to(-1.0).code() == Errc::out_of_range);
  CHECK(client.move_to({0.0, 0.0, 0.0, 4.0}).code() == Errc::out_of_range);
}

TEST_CASE("BH8 tty setup rejects non-ttys, unknown speeds and missing devices", "[hardware][bh8]") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  CHECK(bh8::configure_tty(fds[0], 9600).code() == Errc::io_error);
  ::close(fds[0]);
  ::close(fds[1]);

  Pty pty;
  CHECK(bh8::configure_tty(pty.slave, 115200).code() == Errc::invalid_argument);
  CHECK(bh8::configure_tty(pty.slave, 38400).ok());
  CHECK(bh8::open_tty("/nonexistent/ttyBH8").code() == Errc::io_error);
  CHECK(bh8::Client::open("/nonexistent/ttyBH8").code() == Errc::io_error);
}

TEST_CASE("BH8 client opens a tty by path and owns it", "[hardware][bh8]") {
  int master = -1;
  int slave = -1;
  char name[128] = {};
  REQUIRE(::openpty(&master, &slave, name, nullptr, nullptr) == 0);
  {
    auto client = bh8::Client::open(name, bh8::default_baud, short_timeouts);
    REQUIRE(client);
    FakeHand hand(master, Mode::normal);
    CHECK(client->initialise().ok());
    bh8::Client moved = std::move(*client);
    CHECK(moved.close_fingers().ok());
  }
  ::close(slave);
  ::close(master);
}
