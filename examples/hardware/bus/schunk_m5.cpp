// M5 module protocol on CAN; the facts and their sources are listed in schunk_m5.hpp.
#include "schunk_m5.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace forcesense::hardware::m5 {

// Our frame mirrors the kernel's; the flags must be the kernel's own.
static_assert(eff_flag == CAN_EFF_FLAG && rtr_flag == CAN_RTR_FLAG && err_flag == CAN_ERR_FLAG);
static_assert(sff_mask == CAN_SFF_MASK && sizeof(can_frame) == 16);

namespace {

std::string hex(std::uint32_t v) {
  static constexpr char digits[] = "0123456789abcdef";
  std::string s;
  do {
    s.insert(s.begin(), digits[v & 0xFU]);
    v >>= 4U;
  } while (v != 0U);
  return "0x" + s;
}

std::string errno_text(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

Status check_module(int module) {
  if (module < 0 || module > max_module_id) {
    return make_error(Errc::invalid_argument,
                      "module address must be 0..31; got " + std::to_string(module));
  }
  return {};
}

void put_u32(CanFrame& f, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) {
    f.data[at + i] = static_cast<std::uint8_t>((v >> (8U * i)) & 0xFFU);
  }
}

std::uint32_t get_u32(const CanFrame& f, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    v |= static_cast<std::uint32_t>(f.data[at + i]) << (8U * i);
  }
  return v;
}

Expected<CanFrame> make_frame(int module,
                              std::uint32_t base,
                              std::initializer_list<std::uint8_t> bytes) {
  Status ok = check_module(module);
  if (!ok) {
    return ok.error();
  }
  CanFrame f;
  f.id = base + static_cast<std::uint32_t>(module);
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::copy(bytes.begin(), bytes.end(), f.data.begin());
  return f;
}

Expected<CanFrame> make_float_write(int module,
                                    std::uint8_t command,
                                    std::uint8_t parameter,
                                    double value,
                                    bool positive,
                                    const char* what) {
  if (!std::isfinite(value)) {
    return make_error(Errc::not_finite, std::string(what) + " is not finite");
  }
  if (std::abs(value) > static_cast<double>(std::numeric_limits<float>::max())) {
    return make_error(Errc::out_of_range, std::string(what) + " does not fit a float");
  }
  if (positive && !(value > 0.0)) {
    return make_error(Errc::out_of_range, std::string(what) + " must be > 0");
  }
  auto f = make_frame(module, msgid_set, {command, parameter});
  if (!f) {
    return f;
  }
  f->dlc = 6;
  put_u32(*f, 2, std::bit_cast<std::uint32_t>(static_cast<float>(value)));
  return f;
}

// Checks shared by every reply decoder: a data frame with an 11-bit identifier from `base`
// plus `module`, at least `min_dlc` bytes.
Status check_reply(const CanFrame& frame, int module, std::uint32_t base, std::uint8_t min_dlc) {
  Status ok = check_module(module);
  if (!ok) {
    return ok;
  }
  if ((frame.id & err_flag) != 0U) {
    auto e = decode_error_frame(frame);
    return make_error(Errc::io_error,
                      "CAN error frame instead of a reply: " + (e ? e->text : e.error().message));
  }
  if ((frame.id & rtr_flag) != 0U) {
    return make_error(Errc::parse_error, "remote frame " + hex(frame.id & sff_mask) +
                                             " carries no data; expected a module reply");
  }
  if ((frame.id & eff_flag) != 0U) {
    return make_error(Errc::parse_error, "extended identifier " + hex(frame.id & CAN_EFF_MASK) +
                                             "; M5 modules use 11-bit identifiers");
  }
  const std::uint32_t expected = base + static_cast<std::uint32_t>(module);
  if (frame.id != expected) {
    return make_error(Errc::parse_error, "identifier " + hex(frame.id) + ", expected " +
                                             hex(expected) + " (module " + std::to_string(module) +
                                             ")");
  }
  if (frame.dlc > 8) {
    return make_error(Errc::parse_error, "DLC " + std::to_string(frame.dlc) + " exceeds 8");
  }
  if (frame.dlc < min_dlc) {
    return make_error(Errc::parse_error, "reply has " + std::to_string(frame.dlc) +
                                             " bytes, expected at least " +
                                             std::to_string(min_dlc));
  }
  return {};
}

Status check_echo(const CanFrame& frame, std::uint8_t command, std::uint8_t parameter) {
  if (frame.data[0] != command) {
    return make_error(Errc::parse_error,
                      "reply echoes command " + hex(frame.data[0]) + ", expected " + hex(command));
  }
  if (frame.data[1] != parameter) {
    return make_error(Errc::parse_error, "reply echoes parameter " + hex(frame.data[1]) +
                                             ", expected " + hex(parameter));
  }
  return {};
}

Expected<double> get_float(const CanFrame& frame) {
  const float v = std::bit_cast<float>(get_u32(frame, 2));
  if (!std::isfinite(v)) {
    return make_error(Errc::parse_error, "reply value is not a finite float");
  }
  return static_cast<double>(v);
}

}  // namespace

std::uint32_t expand_state_byte(std::uint8_t b) noexcept {
  static constexpr std::array<std::uint32_t, 8> map{
      state_error,  state_swr,      state_sw1,         state_sw2,
      state_motion, state_ramp_end, state_in_progress, state_full_buffer};
  std::uint32_t state = 0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    if ((b & (1U << i)) != 0U) {
      state |= map[i];
    }
  }
  return state;
}

std::string describe_state(std::uint32_t state) {
  struct Bit {
    std::uint32_t value;
    const char* text;
  };

  static constexpr std::array<Bit, 24> bits{{{state_error, "error"},
                                             {state_home, "homed"},
                                             {state_halt, "halt"},
                                             {state_power_fault, "power fault"},
                                             {state_tow_error, "tracking error"},
                                             {state_comm_error, "communication error"},
                                             {state_swr, "reference switch"},
                                             {state_sw1, "limit switch 1"},
                                             {state_sw2, "limit switch 2"},
                                             {state_brake_active, "brake active"},
                                             {state_current_limit, "current limit"},
                                             {state_motion, "moving"},
                                             {state_ramp_end, "ramp end"},
                                             {state_in_progress, "in progress"},
                                             {state_full_buffer, "buffer full"},
                                             {state_power_voltage, "power voltage error"},
                                             {state_power_fet_temp, "FET overtemperature"},
                                             {state_power_winding_temp, "winding overtemperature"},
                                             {state_power_short_current, "short circuit"},
                                             {state_power_hall, "Hall sensor error"},
                                             {state_power_integral, "integral error"},
                                             {state_cpu_overload, "CPU overload"},
                                             {state_beyond_hard, "beyond hard limit"},
                                             {state_beyond_soft, "beyond soft limit"}}};
  std::string out;
  for (const Bit& b : bits) {
    if ((state & b.value) != 0U) {
      out += out.empty() ? "" : ", ";
      out += b.text;
    }
  }
  return out.empty() ? std::string("none") : out;
}

Expected<CanFrame> encode_reset(int module) {
  return make_frame(module, msgid_set, {cmd_reset});
}

Expected<CanFrame> encode_home(int module) {
  return make_frame(module, msgid_set, {cmd_home});
}

Expected<CanFrame> encode_halt(int module) {
  return make_frame(module, msgid_set, {cmd_halt});
}

Expected<CanFrame> encode_set_ramp_velocity(int module, double velocity) {
  return make_float_write(module, cmd_set_param, par_ramp_velocity, velocity, true,
                          "ramp velocity");
}

Expected<CanFrame> encode_set_ramp_acceleration(int module, double acceleration) {
  return make_float_write(module, cmd_set_param, par_ramp_acceleration, acceleration, true,
                          "ramp acceleration");
}

Expected<CanFrame> encode_move_ramp(int module, double position) {
  return make_float_write(module, cmd_set_move, par_move_ramp, position, false, "target position");
}

Expected<CanFrame> encode_get_position(int module) {
  return make_frame(module, msgid_get, {cmd_get_param, par_position});
}

Expected<CanFrame> encode_get_state(int module) {
  return make_frame(module, msgid_get, {cmd_get_param, par_state});
}

Expected<CanFrame> encode_get_position_state(int module) {
  return make_frame(module, msgid_get, {cmd_get_param, par_position_state_dio});
}

Expected<BusError> decode_error_frame(const CanFrame& frame) {
  if ((frame.id & err_flag) == 0U) {
    return make_error(Errc::parse_error, "frame " + hex(frame.id) + " is not an error frame");
  }
  if (frame.dlc != CAN_ERR_DLC) {
    return make_error(Errc::parse_error,
                      "error frame has DLC " + std::to_string(frame.dlc) + ", the kernel sends 8");
  }

  struct Class {
    std::uint32_t bit;
    const char* text;
  };

  static constexpr std::array<Class, 10> classes{{{CAN_ERR_TX_TIMEOUT, "TX timeout"},
                                                  {CAN_ERR_LOSTARB, "lost arbitration"},
                                                  {CAN_ERR_CRTL, "controller problem"},
                                                  {CAN_ERR_PROT, "protocol violation"},
                                                  {CAN_ERR_TRX, "transceiver problem"},
                                                  {CAN_ERR_ACK, "no ACK"},
                                                  {CAN_ERR_BUSOFF, "bus off"},
                                                  {CAN_ERR_BUSERROR, "bus error"},
                                                  {CAN_ERR_RESTARTED, "controller restarted"},
                                                  {CAN_ERR_CNT, "error counter"}}};
  BusError e;
  e.classes = frame.id & CAN_ERR_MASK;
  for (const Class& c : classes) {
    if ((e.classes & c.bit) != 0U) {
      e.text += e.text.empty() ? "" : ", ";
      e.text += c.text;
    }
  }
  if (e.text.empty()) {
    e.text = "unspecified error";
  }
  return e;
}

Status decode_command_ack(const CanFrame& frame, int module, std::uint8_t command) {
  Status ok = check_reply(frame, module, msgid_ack, 1);
  if (!ok) {
    return ok;
  }
  if (frame.data[0] != command) {
    return make_error(Errc::parse_error,
                      "reply echoes command " + hex(frame.data[0]) + ", expected " + hex(command));
  }
  return {};
}

Status decode_write_ack(const CanFrame& frame,
                        int module,
                        std::uint8_t command,
                        std::uint8_t parameter) {
  Status ok = check_reply(frame, module, msgid_ack, 2);
  if (!ok) {
    return ok;
  }
  return check_echo(frame, command, parameter);
}

Expected<double> decode_position(const CanFrame& frame, int module) {
  Status ok = check_reply(frame, module, msgid_ack, 6);
  if (ok) {
    ok = check_echo(frame, cmd_get_param, par_position);
  }
  if (!ok) {
    return ok.error();
  }
  return get_float(frame);
}

Expected<std::uint32_t> decode_state(const CanFrame& frame, int module) {
  Status ok = check_reply(frame, module, msgid_ack, 6);
  if (ok) {
    ok = check_echo(frame, cmd_get_param, par_state);
  }
  if (!ok) {
    return ok.error();
  }
  return get_u32(frame, 2);
}

Expected<PositionState> decode_position_state(const CanFrame& frame, int module) {
  Status ok = check_reply(frame, module, msgid_ack, 8);
  if (ok) {
    ok = check_echo(frame, cmd_get_param, par_position_state_dio);
  }
  if (!ok) {
    return ok.error();
  }
  auto position = get_float(frame);
  if (!position) {
    return position.error();
  }
  return PositionState{*position, expand_state_byte(frame.data[6]), frame.data[7]};
}

Expected<std::uint32_t> decode_state_message(const CanFrame& frame, int module) {
  Status ok = check_reply(frame, module, msgid_state, 4);
  if (!ok) {
    return ok.error();
  }
  return get_u32(frame, 0);
}

FdCanTransport::~FdCanTransport() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

FdCanTransport& FdCanTransport::operator=(FdCanTransport&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

Status FdCanTransport::send(const CanFrame& frame) {
  if (frame.dlc > 8) {
    return make_error(Errc::invalid_argument, "DLC must be 0..8");
  }
  can_frame raw{};
  raw.can_id = frame.id;
  raw.len = frame.dlc;
  std::copy(frame.data.begin(), frame.data.end(), raw.data);
  const ssize_t n = ::send(fd_, &raw, sizeof raw, MSG_NOSIGNAL);
  if (n != static_cast<ssize_t>(sizeof raw)) {
    return make_error(Errc::io_error, errno_text("sending CAN frame " + hex(frame.id)));
  }
  return {};
}

Expected<CanFrame> FdCanTransport::receive(double timeout) {
  if (!(timeout >= 0.0) || !std::isfinite(timeout)) {
    return make_error(Errc::invalid_argument, "receive timeout must be finite and >= 0 s");
  }
  pollfd p{fd_, POLLIN, 0};
  const int ready = ::poll(&p, 1, static_cast<int>(std::ceil(timeout * 1e3)));
  if (ready < 0) {
    return make_error(Errc::io_error, errno_text("waiting for a CAN frame"));
  }
  if (ready == 0) {
    return make_error(Errc::io_error, "no frame within " + std::to_string(timeout) + " s");
  }
  can_frame raw{};
  const ssize_t n = ::recv(fd_, &raw, sizeof raw, 0);
  if (n == 0) {
    return make_error(Errc::io_error, "the CAN endpoint closed");
  }
  if (n != static_cast<ssize_t>(sizeof raw)) {
    return make_error(Errc::io_error, n < 0 ? errno_text("receiving a CAN frame")
                                            : "short CAN frame of " + std::to_string(n) + " bytes");
  }
  CanFrame f;
  f.id = raw.can_id;
  f.dlc = raw.len;
  std::copy(std::begin(raw.data), std::end(raw.data), f.data.begin());
  return f;
}

bool can_interface_exists(const std::string& name) {
  return ::if_nametoindex(name.c_str()) != 0;
}

Expected<std::unique_ptr<CanTransport>> open_socketcan(const std::string& interface_name) {
  const unsigned index = ::if_nametoindex(interface_name.c_str());
  if (index == 0) {
    return make_error(Errc::io_error, "no network interface '" + interface_name +
                                          "' (for a virtual bus: ip link add dev " +
                                          interface_name + " type vcan)");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    return make_error(Errc::io_error, errno_text("opening a CAN_RAW socket"));
  }
  auto transport = std::make_unique<FdCanTransport>(fd);
  const can_err_mask_t all_errors = CAN_ERR_MASK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &all_errors, sizeof all_errors) != 0) {
    return make_error(Errc::io_error, errno_text("enabling CAN error frames"));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    return make_error(Errc::io_error, errno_text("binding to " + interface_name));
  }
  return std::unique_ptr<CanTransport>(std::move(transport));
}

Expected<std::pair<std::unique_ptr<CanTransport>, std::unique_ptr<CanTransport>>>
make_socketpair_bus() {
  int sv[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0) {
    return make_error(Errc::io_error, errno_text("socketpair"));
  }
  return std::pair<std::unique_ptr<CanTransport>, std::unique_ptr<CanTransport>>(
      std::make_unique<FdCanTransport>(sv[0]), std::make_unique<FdCanTransport>(sv[1]));
}

Expected<CanFrame> Module::request(const Expected<CanFrame>& frame) {
  using Clock = std::chrono::steady_clock;
  if (!frame) {
    return frame.error();
  }
  if (!(timeout_ > 0.0) || !std::isfinite(timeout_)) {
    return make_error(Errc::invalid_argument, "reply timeout must be finite and > 0 s");
  }
  Status sent = bus_->send(*frame);
  if (!sent) {
    return sent.error();
  }
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_));
  const auto module = static_cast<std::uint32_t>(module_);
  for (int skipped = 0; skipped <= max_skipped_frames; ++skipped) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    auto reply = bus_->receive(std::max(0.0, left));
    if (!reply) {
      return make_error(Errc::io_error, "module " + std::to_string(module_) + " did not reply to " +
                                            hex(frame->id) + " [" + hex(frame->data[0]) +
                                            "]: " + reply.error().message);
    }
    const CanFrame& f = *reply;
    if ((f.id & err_flag) != 0U) {
      auto e = decode_error_frame(f);
      return make_error(Errc::io_error, "CAN error frame while waiting for module " +
                                            std::to_string(module_) + ": " +
                                            (e ? e->text : e.error().message));
    }
    if (f.id == msgid_state + module) {
      auto s = decode_state_message(f, module_);
      return make_error(Errc::io_error,
                        "module " + std::to_string(module_) + " sent a state message " +
                            (s ? hex(*s) : s.error().message) + " instead of a reply");
    }
    if (f.id == msgid_ack + module) {
      return f;
    }
  }
  return make_error(Errc::io_error, "more than 64 unrelated frames while waiting for module " +
                                        std::to_string(module_));
}

Status Module::reset() {
  auto f = request(encode_reset(module_));
  return f ? decode_command_ack(*f, module_, cmd_reset) : Status(f.error());
}

Status Module::home() {
  auto f = request(encode_home(module_));
  return f ? decode_command_ack(*f, module_, cmd_home) : Status(f.error());
}

Status Module::halt() {
  auto f = request(encode_halt(module_));
  return f ? decode_command_ack(*f, module_, cmd_halt) : Status(f.error());
}

Status Module::move_ramp(double position, double velocity, double acceleration) {
  // Encode all three first, so that a bad argument sends nothing.
  const auto v = encode_set_ramp_velocity(module_, velocity);
  const auto a = encode_set_ramp_acceleration(module_, acceleration);
  const auto p = encode_move_ramp(module_, position);
  for (const auto* e : {&v, &a, &p}) {
    if (!*e) {
      return e->error();
    }
  }
  for (const auto* e : {&v, &a, &p}) {
    auto f = request(*e);
    if (!f) {
      return f.error();
    }
    Status ok = decode_write_ack(*f, module_, (**e).data[0], (**e).data[1]);
    if (!ok) {
      return ok;
    }
  }
  return {};
}

Expected<double> Module::position() {
  auto f = request(encode_get_position(module_));
  if (!f) {
    return f.error();
  }
  return decode_position(*f, module_);
}

Expected<std::uint32_t> Module::state() {
  auto f = request(encode_get_state(module_));
  if (!f) {
    return f.error();
  }
  return decode_state(*f, module_);
}

Expected<PositionState> Module::position_state() {
  auto f = request(encode_get_position_state(module_));
  if (!f) {
    return f.error();
  }
  return decode_position_state(*f, module_);
}

}  // namespace forcesense::hardware::m5
