/// \file
/// \brief Schunk LWA3 modules ("Amtec M5 protocol", PowerCube electronics) on CAN: frame encoding
/// and decoding for homing, ramp moves and position/state queries; a CAN transport abstraction
/// with SocketCAN and a socketpair-backed bus; a blocking-with-timeout module client.
///
/// Sources (read for facts, no code taken), all in ipa320/schunk_modular_robotics:
/// - schunk_libm5api/src/Device/ProtocolCommands.h: 11-bit identifiers are a base plus the
///   module address: MSGID_SET 0x0E0 (host to module, commands and writes), MSGID_GET 0x0C0
///   (host to module, reads), MSGID_ACK 0x0A0 (module to host, replies), MSGID_STATE 0x060
///   (module to host, state messages), MSGID_ALL 0x100 (broadcast); command codes (byte 0)
///   CMDID_RESET 0x00, CMDID_HOME 0x01, CMDID_HALT 0x02, CMDID_SETPARAM 0x08,
///   CMDID_GETPARAM 0x0A, CMDID_SETMOVE 0x0B; parameter codes (byte 1) PARID_MOVE_FRAMP 0x04,
///   PARID_ACT_STATE 0x27, PARID_ACT_FPOS 0x3C, PARID_ACT_FRAMPVEL 0x4F,
///   PARID_ACT_FRAMPACC 0x50, PARID_ACT_FPOSSTATEDIO 0x62.
/// - schunk_libm5api/src/Device/ProtocolDevice.cpp: a read is [cmd, par] (DLC 2) on GET; a
///   float or long write is [cmd, par, 4 value bytes] (DLC 6) on SET; a bare command is [cmd]
///   (DLC 1) on SET; every one is answered on ACK with byte 0 = cmd and (except bare commands)
///   byte 1 = par echoed; a read reply carries the value in bytes 2..5, and the
///   position-state-dio reply adds the state byte (6) and the DIO byte (7). Values are copied
///   through a union on x86, so the bytes are little-endian IEEE 754 floats and integers.
///   getUnsignedLong reads a STATE message's bytes 0..3 as an unsigned long.
/// - schunk_libm5api/src/Device/Device.cpp: moveRamp = SETPARAM FRAMPVEL, SETPARAM FRAMPACC,
///   then SETMOVE FRAMP with the target; home = bare CMDID_HOME; module addresses 0..31
///   (m_iModuleCountMax); charStateToLongState maps the state byte's bits 0..7 to
///   ERROR, SWR, SW1, SW2, MOTION, RAMP_END, INPROGRESS, FULLBUFFER.
/// - schunk_libm5api/src/ComDef/ModuleErrors.h: the 32-bit STATEID_MOD_* bits.
/// - schunk_powercube_chain/common/src/PowerCubeCtrl.cpp: passes joint positions to
///   PCube_moveRamp and from PCube_getPos unconverted as ROS joint angles, hence the module
///   floats are radians for rotary modules (metres for linear ones); inferred, not stated there.
/// - Linux <linux/can.h> and <linux/can/error.h>: CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG and
///   the error classes in the identifier of an error frame.
///
/// Nothing here throws; every decoder rejects a malformed frame with a reason.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include <forcesense/core/status.hpp>

namespace forcesense::hardware::m5 {

/// \brief A classic CAN frame, laid out like Linux `struct can_frame` (identifier with the EFF,
/// RTR and ERR flags in its top bits, length, 8 data bytes).
struct CanFrame {
  std::uint32_t id = 0;  ///< identifier and flags (`eff_flag`, `rtr_flag`, `err_flag`)
  std::uint8_t dlc = 0;  ///< number of data bytes, 0..8
  std::array<std::uint8_t, 8> data{};  ///< payload; bytes at and beyond `dlc` are unused
};

inline constexpr std::uint32_t eff_flag = 0x80000000U;  ///< extended (29-bit) identifier
inline constexpr std::uint32_t rtr_flag = 0x40000000U;  ///< remote transmission request
inline constexpr std::uint32_t err_flag = 0x20000000U;  ///< error frame (SocketCAN)
inline constexpr std::uint32_t sff_mask = 0x000007FFU;  ///< 11-bit identifier

inline constexpr std::uint32_t msgid_state = 0x060;  ///< module to host: state message
inline constexpr std::uint32_t msgid_ack = 0x0A0;    ///< module to host: reply
inline constexpr std::uint32_t msgid_get = 0x0C0;    ///< host to module: read
inline constexpr std::uint32_t msgid_set = 0x0E0;    ///< host to module: command or write
inline constexpr int max_module_id = 31;             ///< module addresses are 0..31

inline constexpr std::uint8_t cmd_reset = 0x00;      ///< clear an error state
inline constexpr std::uint8_t cmd_home = 0x01;       ///< reference (homing) run
inline constexpr std::uint8_t cmd_halt = 0x02;       ///< stop and hold
inline constexpr std::uint8_t cmd_set_param = 0x08;  ///< write a parameter
inline constexpr std::uint8_t cmd_get_param = 0x0A;  ///< read a parameter
inline constexpr std::uint8_t cmd_set_move = 0x0B;   ///< start a motion

inline constexpr std::uint8_t par_move_ramp = 0x04;          ///< SETMOVE: ramp to a position
inline constexpr std::uint8_t par_state = 0x27;              ///< 32-bit state word
inline constexpr std::uint8_t par_position = 0x3C;           ///< position [rad or m], float
inline constexpr std::uint8_t par_ramp_velocity = 0x4F;      ///< ramp velocity [rad/s or m/s]
inline constexpr std::uint8_t par_ramp_acceleration = 0x50;  ///< ramp acceleration [rad/s^2, m/s^2]
inline constexpr std::uint8_t par_position_state_dio = 0x62;  ///< position, state byte, DIO byte

/// \name 32-bit module state bits (ModuleErrors.h, STATEID_MOD_*)
/// \{
inline constexpr std::uint32_t state_error = 0x00000001U;
inline constexpr std::uint32_t state_home = 0x00000002U;  ///< homed (referenced)
inline constexpr std::uint32_t state_halt = 0x00000004U;
inline constexpr std::uint32_t state_power_fault = 0x00000008U;
inline constexpr std::uint32_t state_tow_error = 0x00000010U;  ///< tracking (following) error
inline constexpr std::uint32_t state_comm_error = 0x00000020U;
inline constexpr std::uint32_t state_swr = 0x00000040U;
inline constexpr std::uint32_t state_sw1 = 0x00000080U;
inline constexpr std::uint32_t state_sw2 = 0x00000100U;
inline constexpr std::uint32_t state_brake_active = 0x00000200U;
inline constexpr std::uint32_t state_current_limit = 0x00000400U;
inline constexpr std::uint32_t state_motion = 0x00000800U;
inline constexpr std::uint32_t state_ramp_end = 0x00008000U;
inline constexpr std::uint32_t state_in_progress = 0x00010000U;
inline constexpr std::uint32_t state_full_buffer = 0x00020000U;
inline constexpr std::uint32_t state_power_voltage = 0x00040000U;
inline constexpr std::uint32_t state_power_fet_temp = 0x00080000U;
inline constexpr std::uint32_t state_power_winding_temp = 0x00100000U;
inline constexpr std::uint32_t state_power_short_current = 0x00200000U;
inline constexpr std::uint32_t state_power_hall = 0x00400000U;
inline constexpr std::uint32_t state_power_integral = 0x00800000U;
inline constexpr std::uint32_t state_cpu_overload = 0x01000000U;
inline constexpr std::uint32_t state_beyond_hard = 0x02000000U;
inline constexpr std::uint32_t state_beyond_soft = 0x04000000U;
/// \}

/// \brief State bits that mean the module cannot be trusted to follow commands (our choice of
/// the STATEID bits: error, halt and every power, tracking, communication and limit fault).
inline constexpr std::uint32_t state_fault_mask =
    state_error | state_halt | state_power_fault | state_tow_error | state_comm_error |
    state_power_voltage | state_power_fet_temp | state_power_winding_temp |
    state_power_short_current | state_power_hall | state_power_integral | state_cpu_overload |
    state_beyond_hard | state_beyond_soft;

/// \brief Expands the state byte of a position-state-dio reply to 32-bit state bits
/// (Device.cpp, charStateToLongState).
std::uint32_t expand_state_byte(std::uint8_t state_byte) noexcept;

/// \brief Short text for state bits, e.g. "error, halt".
std::string describe_state(std::uint32_t state);

/// \name Encoders (host to module). Each returns `invalid_argument` for a module address outside
/// 0..31 and `not_finite` / `out_of_range` for a value a float cannot carry.
/// \{
Expected<CanFrame> encode_reset(int module);  ///< [0x00] on SET
Expected<CanFrame> encode_home(int module);   ///< [0x01] on SET
Expected<CanFrame> encode_halt(int module);   ///< [0x02] on SET
/// \brief [0x08, 0x4F, f32] on SET. \param[in] velocity ramp velocity [rad/s], > 0.
Expected<CanFrame> encode_set_ramp_velocity(int module, double velocity);
/// \brief [0x08, 0x50, f32] on SET. \param[in] acceleration ramp acceleration [rad/s^2], > 0.
Expected<CanFrame> encode_set_ramp_acceleration(int module, double acceleration);
/// \brief [0x0B, 0x04, f32] on SET. \param[in] position target [rad].
Expected<CanFrame> encode_move_ramp(int module, double position);
Expected<CanFrame> encode_get_position(int module);        ///< [0x0A, 0x3C] on GET
Expected<CanFrame> encode_get_state(int module);           ///< [0x0A, 0x27] on GET
Expected<CanFrame> encode_get_position_state(int module);  ///< [0x0A, 0x62] on GET

/// \}

/// \brief What a SocketCAN error frame reports: its error class bits and payload.
struct BusError {
  std::uint32_t classes = 0;  ///< CAN_ERR_* class bits from the identifier
  std::string text;           ///< e.g. "bus off, no ACK"
};

/// \brief Decodes a SocketCAN error frame. \return `parse_error` when `frame` is not one.
Expected<BusError> decode_error_frame(const CanFrame& frame);

/// \brief Position, state and digital I/O from one reply.
struct PositionState {
  double position = 0.0;    ///< [rad] for a rotary module
  std::uint32_t state = 0;  ///< 32-bit state bits (expanded from the state byte)
  std::uint8_t dio = 0;     ///< digital I/O byte as sent
};

/// \name Decoders (module to host). Each checks, in this order: not an error, remote or extended
/// frame; identifier = ACK + `module`; length; command and parameter echo; then the value
/// (finite float). Failures are `io_error` for an error frame (the bus is at fault) and
/// `parse_error` otherwise, with the reason.
/// \{
/// \brief Reply to a bare command (reset, home, halt): [cmd].
Status decode_command_ack(const CanFrame& frame, int module, std::uint8_t command);
/// \brief Reply to a parameter write or move: [cmd, par, ...].
Status decode_write_ack(const CanFrame& frame,
                        int module,
                        std::uint8_t command,
                        std::uint8_t parameter);
/// \brief Reply to `encode_get_position`: [0x0A, 0x3C, f32]. \return position [rad].
Expected<double> decode_position(const CanFrame& frame, int module);
/// \brief Reply to `encode_get_state`: [0x0A, 0x27, u32]. \return state bits.
Expected<std::uint32_t> decode_state(const CanFrame& frame, int module);
/// \brief Reply to `encode_get_position_state`: [0x0A, 0x62, f32, state, dio].
Expected<PositionState> decode_position_state(const CanFrame& frame, int module);
/// \brief A module's STATE message (0x060 + module): bytes 0..3 as a little-endian word, as
/// libm5api reads it. Their meaning beyond "the module reports its state" is unconfirmed.
Expected<std::uint32_t> decode_state_message(const CanFrame& frame, int module);

/// \}

/// \brief A CAN bus endpoint: sends frames and receives them with a deadline.
class CanTransport {
 public:
  virtual ~CanTransport() = default;
  /// \brief Sends one frame. \return `io_error` when the bus refuses it.
  virtual Status send(const CanFrame& frame) = 0;
  /// \brief Waits up to `timeout` [s] for one frame. \return the frame, or `io_error` on timeout
  /// ("no frame within ...") or a closed bus.
  virtual Expected<CanFrame> receive(double timeout) = 0;

 protected:
  CanTransport() = default;
  CanTransport(const CanTransport&) = default;
  CanTransport& operator=(const CanTransport&) = default;
};

/// \brief A frame transport over a file descriptor it owns, carrying one 16-byte
/// `struct can_frame` per datagram: a PF_CAN raw socket or one end of a socketpair.
class FdCanTransport final : public CanTransport {
 public:
  /// \brief Takes ownership of `fd`.
  explicit FdCanTransport(int fd) noexcept : fd_(fd) {}

  ~FdCanTransport() override;

  FdCanTransport(FdCanTransport&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

  FdCanTransport& operator=(FdCanTransport&& other) noexcept;
  FdCanTransport(const FdCanTransport&) = delete;
  FdCanTransport& operator=(const FdCanTransport&) = delete;

  Status send(const CanFrame& frame) override;
  Expected<CanFrame> receive(double timeout) override;

 private:
  int fd_;
};

/// \brief True when the kernel has a network interface of that name (e.g. "vcan0").
bool can_interface_exists(const std::string& name);

/// \brief Opens a PF_CAN raw socket bound to `interface_name`, with error frames enabled.
/// \return the transport, or `io_error` (no such interface, no CAN support in the kernel).
Expected<std::unique_ptr<CanTransport>> open_socketcan(const std::string& interface_name);

/// \brief Two connected endpoints of a local socketpair (SOCK_SEQPACKET): what one sends the
/// other receives. Stands in for a CAN bus where the kernel has no vcan.
Expected<std::pair<std::unique_ptr<CanTransport>, std::unique_ptr<CanTransport>>>
make_socketpair_bus();

/// \brief One M5 module on a bus: blocking requests with a reply deadline.
///
/// Frames from other modules are skipped (at most `max_skipped_frames` per request); an error
/// frame, a STATE message from this module, a malformed reply or silence ends the request in an
/// error, never in a stale value.
class Module {
 public:
  /// \brief Frames from other identifiers skipped while waiting for one reply.
  static constexpr int max_skipped_frames = 64;

  /// \param[in] bus transport, not owned; must outlive the module.
  /// \param[in] module module address 0..31.
  /// \param[in] timeout reply deadline per request [s], > 0.
  Module(CanTransport& bus, int module, double timeout) noexcept
      : bus_(&bus), module_(module), timeout_(timeout) {}

  Status reset();  ///< clear an error state
  Status home();   ///< start the reference run
  Status halt();   ///< stop
  /// \brief Ramp move: sets ramp velocity and acceleration, then the target.
  /// \param[in] position target [rad]; \param[in] velocity [rad/s] > 0;
  /// \param[in] acceleration [rad/s^2] > 0.
  Status move_ramp(double position, double velocity, double acceleration);
  Expected<double> position();               ///< current position [rad]
  Expected<std::uint32_t> state();           ///< 32-bit state bits
  Expected<PositionState> position_state();  ///< position, state, DIO in one reply

 private:
  Expected<CanFrame> request(const Expected<CanFrame>& frame);

  CanTransport* bus_;
  int module_;
  double timeout_;
};

}  // namespace forcesense::hardware::m5
