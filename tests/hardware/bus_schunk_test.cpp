// Schunk M5 module protocol: every frame kind encoded and decoded byte by byte, malformed and
// error frames rejected, and the module client against a fake module on a socketpair bus (and
// on SocketCAN's vcan0 when the kernel has it).
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <linux/can/error.h>
#include <thread>

#include "schunk_m5.hpp"
#include "support/catch.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using forcesense::Errc;
namespace m5 = forcesense::hardware::m5;

namespace {

using Bytes = std::array<std::uint8_t, 8>;

m5::CanFrame frame(std::uint32_t id, std::uint8_t dlc, Bytes data) {
  m5::CanFrame f;
  f.id = id;
  f.dlc = dlc;
  f.data = data;
  return f;
}

// Little-endian bytes of a float, as the modules send it.
std::array<std::uint8_t, 4> le(float v) {
  const auto u = std::bit_cast<std::uint32_t>(v);
  return {static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(u >> 8U),
          static_cast<std::uint8_t>(u >> 16U), static_cast<std::uint8_t>(u >> 24U)};
}

void check_bytes(const m5::CanFrame& f, std::uint32_t id, std::initializer_list<std::uint8_t> b) {
  CHECK(f.id == id);
  REQUIRE(f.dlc == b.size());
  std::size_t i = 0;
  for (const std::uint8_t v : b) {
    CHECK(static_cast<int>(f.data[i]) == static_cast<int>(v));
    ++i;
  }
}

enum class Mode {
  normal,         // answers like a module
  silent,         // receives, never answers
  error_frame,    // answers with a bus-off error frame
  state_message,  // answers with a STATE message (error bit set)
  wrong_param,    // echoes a different parameter
  chatter,        // sends frames of other modules before each answer
  flood,          // sends 100 frames of another module and no answer
};

// A fake M5 module at `address` on the other end of a bus, in a thread that ends when the
// fake is destroyed or after 5 s. It keeps a position and the homed bit and answers
// reads, writes, moves and bare commands in the reply format of ProtocolDevice.cpp.
class FakeModule {
 public:
  FakeModule(m5::CanTransport& bus, int address, Mode mode)
      : bus_(bus),
        address_(static_cast<std::uint32_t>(address)),
        mode_(mode),
        deadline_(std::chrono::steady_clock::now() + std::chrono::seconds(5)) {
    thread_ = std::thread([this] { run(); });
  }

  FakeModule(const FakeModule&) = delete;
  FakeModule& operator=(const FakeModule&) = delete;

  ~FakeModule() {
    stop_ = true;
    thread_.join();
  }

  int frames_seen() const { return frames_seen_; }

 private:
  void reply(m5::CanFrame f) {
    if (mode_ == Mode::chatter) {
      (void)bus_.send(frame(m5::msgid_ack + ((address_ + 1) & 31U), 2, {0x0A, 0x3C}));
      (void)bus_.send(frame(m5::msgid_get + address_, 2, {0x0A, 0x3C}));
    }
    if (mode_ == Mode::wrong_param && f.dlc >= 2) {
      f.data[1] = static_cast<std::uint8_t>(f.data[1] + 1);
    }
    (void)bus_.send(f);
  }

  void handle(const m5::CanFrame& in) {
    const std::uint32_t ack = m5::msgid_ack + address_;
    if (mode_ == Mode::error_frame) {
      (void)bus_.send(frame(m5::err_flag | CAN_ERR_BUSOFF, 8, {}));
      return;
    }
    if (mode_ == Mode::state_message) {
      (void)bus_.send(frame(m5::msgid_state + address_, 4, {0x01, 0, 0, 0}));
      return;
    }
    if (mode_ == Mode::flood) {
      for (int i = 0; i < 100; ++i) {
        (void)bus_.send(frame(m5::msgid_ack + ((address_ + 1) & 31U), 1, {0x01}));
      }
      return;
    }
    if (in.id == m5::msgid_set + address_ && in.dlc == 1) {
      if (in.data[0] == m5::cmd_home) {
        state_ |= m5::state_home;
      }
      reply(frame(ack, 1, {in.data[0]}));
    } else if (in.id == m5::msgid_set + address_ && in.dlc == 6) {
      std::uint32_t u = 0;
      std::memcpy(&u, &in.data[2], 4);  // little-endian host, as the modules' x86 peers
      if (in.data[0] == m5::cmd_set_move && in.data[1] == m5::par_move_ramp) {
        position_ = std::bit_cast<float>(u);
      }
      reply(frame(ack, 2, {in.data[0], in.data[1]}));
    } else if (in.id == m5::msgid_get + address_ && in.dlc == 2) {
      const auto p = le(position_);
      if (in.data[1] == m5::par_position) {
        reply(frame(ack, 6, {m5::cmd_get_param, m5::par_position, p[0], p[1], p[2], p[3]}));
      } else if (in.data[1] == m5::par_state) {
        reply(frame(ack, 6,
                    {m5::cmd_get_param, m5::par_state, static_cast<std::uint8_t>(state_),
                     static_cast<std::uint8_t>(state_ >> 8U), 0, 0}));
      } else if (in.data[1] == m5::par_position_state_dio) {
        // state byte: bit 5 ramp end; DIO byte 0x5A
        reply(frame(
            ack, 8,
            {m5::cmd_get_param, m5::par_position_state_dio, p[0], p[1], p[2], p[3], 0x20, 0x5A}));
      }
    }
  }

  void run() {
    while (!stop_ && std::chrono::steady_clock::now() < deadline_) {
      auto in = bus_.receive(0.01);
      if (!in) {
        continue;
      }
      ++frames_seen_;
      if (mode_ != Mode::silent) {
        handle(*in);
      }
    }
  }

  m5::CanTransport& bus_;
  std::uint32_t address_;
  Mode mode_;
  std::chrono::steady_clock::time_point deadline_;
  std::atomic<bool> stop_{false};
  std::atomic<int> frames_seen_{0};
  float position_ = 0.0F;
  std::uint32_t state_ = 0;
  std::thread thread_;
};

}  // namespace

TEST_CASE("M5 encoders produce every host frame byte by byte", "[hardware][m5]") {
  check_bytes(m5::encode_reset(3).value(), 0x0E3, {0x00});
  check_bytes(m5::encode_home(3).value(), 0x0E3, {0x01});
  check_bytes(m5::encode_halt(31).value(), 0x0FF, {0x02});
  // 1.0f = 0x3F800000, 0.5f = 0x3F000000, 2.0f = 0x40000000, -0.5f = 0xBF000000 (IEEE 754)
  check_bytes(m5::encode_move_ramp(5, 1.0).value(), 0x0E5, {0x0B, 0x04, 0x00, 0x00, 0x80, 0x3F});
  check_bytes(m5::encode_move_ramp(5, -0.5).value(), 0x0E5, {0x0B, 0x04, 0x00, 0x00, 0x00, 0xBF});
  check_bytes(m5::encode_set_ramp_velocity(5, 0.5).value(), 0x0E5,
              {0x08, 0x4F, 0x00, 0x00, 0x00, 0x3F});
  check_bytes(m5::encode_set_ramp_acceleration(5, 2.0).value(), 0x0E5,
              {0x08, 0x50, 0x00, 0x00, 0x00, 0x40});
  check_bytes(m5::encode_get_position(7).value(), 0x0C7, {0x0A, 0x3C});
  check_bytes(m5::encode_get_state(0).value(), 0x0C0, {0x0A, 0x27});
  check_bytes(m5::encode_get_position_state(12).value(), 0x0CC, {0x0A, 0x62});
}

TEST_CASE("M5 encoders reject bad addresses and values", "[hardware][m5]") {
  CHECK(m5::encode_home(-1).code() == Errc::invalid_argument);
  CHECK(m5::encode_home(32).code() == Errc::invalid_argument);
  CHECK(m5::encode_get_position(40).code() == Errc::invalid_argument);
  CHECK(m5::encode_move_ramp(32, 0.0).code() == Errc::invalid_argument);
  CHECK(m5::encode_move_ramp(1, std::nan("")).code() == Errc::not_finite);
  CHECK(m5::encode_move_ramp(1, std::numeric_limits<double>::infinity()).code() ==
        Errc::not_finite);
  CHECK(m5::encode_move_ramp(1, 1e39).code() == Errc::out_of_range);
  CHECK(m5::encode_set_ramp_velocity(1, 0.0).code() == Errc::out_of_range);
  CHECK(m5::encode_set_ramp_velocity(1, -1.0).code() == Errc::out_of_range);
  CHECK(m5::encode_set_ramp_acceleration(1, 0.0).code() == Errc::out_of_range);
}

TEST_CASE("M5 reply decoders read every module frame kind", "[hardware][m5]") {
  const auto p = le(-0.5F);
  auto pos = m5::decode_position(frame(0x0A5, 6, {0x0A, 0x3C, p[0], p[1], p[2], p[3]}), 5);
  REQUIRE(pos);
  CHECK_THAT(*pos, WithinAbs(-0.5, 0.0));

  auto state = m5::decode_state(frame(0x0A5, 6, {0x0A, 0x27, 0x03, 0x08, 0x00, 0x02}), 5);
  REQUIRE(state);
  CHECK(*state == 0x02000803U);

  const auto q = le(1.25F);
  auto ps = m5::decode_position_state(
      frame(0x0A5, 8, {0x0A, 0x62, q[0], q[1], q[2], q[3], 0x11, 0x5A}), 5);
  REQUIRE(ps);
  CHECK_THAT(ps->position, WithinAbs(1.25, 0.0));
  CHECK(ps->state == (m5::state_error | m5::state_motion));
  CHECK(ps->dio == 0x5A);

  CHECK(m5::decode_command_ack(frame(0x0A5, 1, {0x01}), 5, m5::cmd_home).ok());
  CHECK(m5::decode_write_ack(frame(0x0A5, 2, {0x0B, 0x04}), 5, m5::cmd_set_move, m5::par_move_ramp)
            .ok());
  auto sm = m5::decode_state_message(frame(0x065, 4, {0x01, 0x00, 0x00, 0x04}), 5);
  REQUIRE(sm);
  CHECK(*sm == 0x04000001U);
}

TEST_CASE("M5 state byte expands to the 32-bit state bits", "[hardware][m5]") {
  CHECK(m5::expand_state_byte(0x00) == 0U);
  CHECK(m5::expand_state_byte(0x01) == m5::state_error);
  CHECK(m5::expand_state_byte(0x02) == m5::state_swr);
  CHECK(m5::expand_state_byte(0x04) == m5::state_sw1);
  CHECK(m5::expand_state_byte(0x08) == m5::state_sw2);
  CHECK(m5::expand_state_byte(0x10) == m5::state_motion);
  CHECK(m5::expand_state_byte(0x20) == m5::state_ramp_end);
  CHECK(m5::expand_state_byte(0x40) == m5::state_in_progress);
  CHECK(m5::expand_state_byte(0x80) == m5::state_full_buffer);
  CHECK((m5::state_fault_mask & m5::state_error) != 0U);
  CHECK((m5::state_fault_mask & m5::state_home) == 0U);
  CHECK_THAT(m5::describe_state(m5::state_error | m5::state_halt), Contains("halt"));
  CHECK(m5::describe_state(0) == "none");
}

TEST_CASE("M5 reply decoders reject malformed frames with reasons", "[hardware][m5]") {
  const auto p = le(0.25F);
  const Bytes good{0x0A, 0x3C, p[0], p[1], p[2], p[3], 0, 0};
  SECTION("another module") {
    auto r = m5::decode_position(frame(0x0A6, 6, good), 5);
    CHECK(r.code() == Errc::parse_error);
    CHECK_THAT(r.error().message, Contains("expected 0xa5"));
  }
  SECTION("a request, not a reply") {
    CHECK(m5::decode_position(frame(0x0C5, 6, good), 5).code() == Errc::parse_error);
  }
  SECTION("too short") {
    auto r = m5::decode_position(frame(0x0A5, 5, good), 5);
    CHECK_THAT(r.error().message, Contains("at least 6"));
  }
  SECTION("DLC beyond 8") {
    CHECK(m5::decode_position(frame(0x0A5, 9, good), 5).code() == Errc::parse_error);
  }
  SECTION("wrong command or parameter echo") {
    CHECK(m5::decode_position(frame(0x0A5, 6, {0x0B, 0x3C, p[0], p[1], p[2], p[3]}), 5).code() ==
          Errc::parse_error);
    auto r = m5::decode_position(frame(0x0A5, 6, {0x0A, 0x27, p[0], p[1], p[2], p[3]}), 5);
    CHECK_THAT(r.error().message, Contains("parameter"));
    CHECK_FALSE(m5::decode_state(frame(0x0A5, 6, good), 5).has_value());
    CHECK_FALSE(m5::decode_command_ack(frame(0x0A5, 1, {0x02}), 5, m5::cmd_home).ok());
    CHECK_FALSE(m5::decode_command_ack(frame(0x0A5, 0, {}), 5, m5::cmd_home).ok());
    CHECK_FALSE(
        m5::decode_write_ack(frame(0x0A5, 1, {0x0B}), 5, m5::cmd_set_move, m5::par_move_ramp).ok());
    CHECK_FALSE(m5::decode_position_state(frame(0x0A5, 7, {0x0A, 0x62}), 5).has_value());
  }
  SECTION("a value that is not a finite float") {
    auto r = m5::decode_position(frame(0x0A5, 6, {0x0A, 0x3C, 0x00, 0x00, 0xC0, 0x7F}), 5);
    CHECK(r.code() == Errc::parse_error);
    CHECK_FALSE(m5::decode_position(frame(0x0A5, 6, {0x0A, 0x3C, 0x00, 0x00, 0x80, 0x7F}), 5));
  }
  SECTION("remote and extended frames") {
    CHECK(m5::decode_position(frame(m5::rtr_flag | 0x0A5, 6, good), 5).code() == Errc::parse_error);
    CHECK(m5::decode_position(frame(m5::eff_flag | 0x0A5, 6, good), 5).code() == Errc::parse_error);
  }
  SECTION("bad module address") {
    CHECK(m5::decode_position(frame(0x0A5, 6, good), 33).code() == Errc::invalid_argument);
  }
  SECTION("state message of another module or too short") {
    CHECK_FALSE(m5::decode_state_message(frame(0x066, 4, {}), 5).has_value());
    CHECK_FALSE(m5::decode_state_message(frame(0x065, 3, {}), 5).has_value());
  }
}

TEST_CASE("M5 error frames are decoded and never pass as a reply", "[hardware][m5]") {
  const m5::CanFrame bus_off = frame(m5::err_flag | CAN_ERR_BUSOFF | CAN_ERR_ACK, 8, {});
  auto e = m5::decode_error_frame(bus_off);
  REQUIRE(e);
  CHECK(e->classes == (CAN_ERR_BUSOFF | CAN_ERR_ACK));
  CHECK_THAT(e->text, Contains("bus off"));
  CHECK_THAT(e->text, Contains("no ACK"));
  CHECK_THAT(m5::decode_error_frame(frame(m5::err_flag, 8, {})).value().text,
             Contains("unspecified"));

  CHECK(m5::decode_error_frame(frame(0x0A5, 8, {})).code() == Errc::parse_error);
  CHECK(m5::decode_error_frame(frame(m5::err_flag | CAN_ERR_BUSOFF, 4, {})).code() ==
        Errc::parse_error);

  // An error frame whose low bits happen to equal a reply identifier is still an error.
  const m5::CanFrame disguised = frame(m5::err_flag | 0x0A5, 8, {0x0A, 0x3C});
  auto r = m5::decode_position(disguised, 5);
  CHECK(r.code() == Errc::io_error);
  CHECK_THAT(r.error().message, Contains("error frame"));
  CHECK(m5::decode_command_ack(frame(m5::err_flag | 0x0A5, 8, {0x01}), 5, m5::cmd_home).code() ==
        Errc::io_error);
}

TEST_CASE("M5 module client homes, moves and reads a fake module over a socketpair bus",
          "[hardware][m5]") {
  auto bus = m5::make_socketpair_bus();
  REQUIRE(bus);
  FakeModule fake(*bus->second, 4, Mode::normal);
  m5::Module module(*bus->first, 4, 0.3);

  REQUIRE(module.home().ok());
  REQUIRE(module.reset().ok());
  REQUIRE(module.move_ramp(0.75, 1.0, 2.0).ok());
  auto pos = module.position();
  REQUIRE(pos);
  CHECK_THAT(*pos, WithinAbs(0.75, 0.0));
  auto state = module.state();
  REQUIRE(state);
  CHECK((*state & m5::state_home) != 0U);
  auto ps = module.position_state();
  REQUIRE(ps);
  CHECK_THAT(ps->position, WithinAbs(0.75, 0.0));
  CHECK(ps->state == m5::state_ramp_end);
  CHECK(ps->dio == 0x5A);
  REQUIRE(module.halt().ok());
}

TEST_CASE("M5 module client against a silent module ends in a fault", "[hardware][m5]") {
  auto bus = m5::make_socketpair_bus();
  REQUIRE(bus);
  FakeModule fake(*bus->second, 4, Mode::silent);
  m5::Module module(*bus->first, 4, 0.1);

  const auto start = std::chrono::steady_clock::now();
  auto pos = module.position();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE_FALSE(pos);
  CHECK(pos.code() == Errc::io_error);
  CHECK_THAT(pos.error().message, Contains("did not reply"));
  CHECK(waited >= 0.09);
  CHECK(waited < 1.0);
  CHECK_FALSE(module.home().ok());
  CHECK_FALSE(module.move_ramp(0.1, 1.0, 1.0).ok());
}

TEST_CASE("M5 module client turns error frames, state messages and bad echoes into faults",
          "[hardware][m5]") {
  auto bus = m5::make_socketpair_bus();
  REQUIRE(bus);
  SECTION("bus-off error frame") {
    FakeModule fake(*bus->second, 4, Mode::error_frame);
    m5::Module module(*bus->first, 4, 0.3);
    auto pos = module.position();
    CHECK(pos.code() == Errc::io_error);
    CHECK_THAT(pos.error().message, Contains("bus off"));
  }
  SECTION("state message") {
    FakeModule fake(*bus->second, 4, Mode::state_message);
    m5::Module module(*bus->first, 4, 0.3);
    auto s = module.home();
    CHECK(s.code() == Errc::io_error);
    CHECK_THAT(s.error().message, Contains("state message"));
  }
  SECTION("wrong parameter echo") {
    FakeModule fake(*bus->second, 4, Mode::wrong_param);
    m5::Module module(*bus->first, 4, 0.3);
    CHECK(module.position().code() == Errc::parse_error);
    CHECK(module.move_ramp(0.1, 1.0, 1.0).code() == Errc::parse_error);
  }
}

TEST_CASE("M5 module client skips other modules' frames, but only a bounded number",
          "[hardware][m5]") {
  auto bus = m5::make_socketpair_bus();
  REQUIRE(bus);
  SECTION("chatter") {
    FakeModule fake(*bus->second, 4, Mode::chatter);
    m5::Module module(*bus->first, 4, 0.3);
    REQUIRE(module.move_ramp(-0.25, 1.0, 1.0).ok());
    CHECK_THAT(module.position().value(), WithinAbs(-0.25, 0.0));
  }
  SECTION("flood") {
    FakeModule fake(*bus->second, 4, Mode::flood);
    m5::Module module(*bus->first, 4, 1.0);
    auto pos = module.position();
    CHECK(pos.code() == Errc::io_error);
    CHECK_THAT(pos.error().message, Contains("unrelated frames"));
  }
}

TEST_CASE("M5 module client sends nothing for a bad move", "[hardware][m5]") {
  auto bus = m5::make_socketpair_bus();
  REQUIRE(bus);
  int seen = -1;
  {
    FakeModule fake(*bus->second, 4, Mode::normal);
    m5::Module module(*bus->first, 4, 0.2);
    CHECK(module.move_ramp(0.5, 1.0, std::nan("")).code() == Errc::not_finite);
    CHECK(module.move_ramp(0.5, 0.0, 1.0).code() == Errc::out_of_range);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    seen = fake.frames_seen();
  }
  CHECK(seen == 0);
  m5::Module bad_address(*bus->first, 40, 0.2);
  CHECK(bad_address.home().code() == Errc::invalid_argument);
}

TEST_CASE("M5 transports report a closed peer and refuse bad frames", "[hardware][m5]") {
  auto bus = m5::make_socketpair_bus();
  REQUIRE(bus);
  m5::CanFrame too_long;
  too_long.dlc = 9;
  CHECK(bus->first->send(too_long).code() == Errc::invalid_argument);
  CHECK(bus->first->receive(-1.0).code() == Errc::invalid_argument);
  auto nothing = bus->first->receive(0.02);
  CHECK(nothing.code() == Errc::io_error);
  CHECK_THAT(nothing.error().message, Contains("no frame within"));
  bus->second.reset();
  CHECK(bus->first->receive(0.1).code() == Errc::io_error);
  CHECK(bus->first->send(m5::encode_home(1).value()).code() == Errc::io_error);
}

TEST_CASE("M5 over SocketCAN vcan0 when the kernel offers it", "[hardware][m5][socketcan]") {
  CHECK(m5::open_socketcan("fsnoiface0").code() == Errc::io_error);
  if (!m5::can_interface_exists("vcan0")) {
    auto r = m5::open_socketcan("vcan0");
    CHECK(r.code() == Errc::io_error);
    CHECK_THAT(r.error().message, Contains("type vcan"));
    WARN("no vcan0 interface: SocketCAN transport not exercised (the socketpair bus was)");
    return;
  }
  auto host = m5::open_socketcan("vcan0");
  auto device = m5::open_socketcan("vcan0");
  REQUIRE(host);
  REQUIRE(device);
  FakeModule fake(**device, 9, Mode::normal);
  m5::Module module(**host, 9, 0.3);
  REQUIRE(module.home().ok());
  REQUIRE(module.move_ramp(0.5, 1.0, 1.0).ok());
  CHECK_THAT(module.position().value(), WithinAbs(0.5, 0.0));
}
