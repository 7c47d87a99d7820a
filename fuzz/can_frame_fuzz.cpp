// Fuzz target: Schunk M5 CAN frames (bus/schunk_m5.hpp). Bytes become a frame (any identifier,
// flags and length, dlc beyond 8 included) and a module address; every decoder runs on it. A
// value that decodes must be finite, a frame with the error flag must never decode as a reply,
// and the encoders must refuse non-finite values and bad addresses.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "schunk_m5.hpp"

namespace m5 = forcesense::hardware::m5;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  forcesense::fuzz::Input in(data, size);
  m5::CanFrame frame;
  frame.id =
      static_cast<std::uint32_t>(in.in_range(0, 0x7FFFFFFF)) | (in.boolean() ? 0x80000000U : 0U);
  frame.dlc = in.byte();
  for (auto& b : frame.data) {
    b = in.byte();
  }
  const int module = in.in_range(-3, 40);
  const std::uint8_t command = in.byte();
  const std::uint8_t parameter = in.byte();
  const double value = in.any_double();
  const bool error_frame = (frame.id & m5::err_flag) != 0U;

  const auto bus_error = m5::decode_error_frame(frame);
  FORCESENSE_FUZZ_CHECK(!bus_error.has_value() || error_frame);
  const forcesense::Status ack = m5::decode_command_ack(frame, module, command);
  const forcesense::Status write = m5::decode_write_ack(frame, module, command, parameter);
  const auto position = m5::decode_position(frame, module);
  const auto state = m5::decode_state(frame, module);
  const auto position_state = m5::decode_position_state(frame, module);
  const auto state_message = m5::decode_state_message(frame, module);
  if (error_frame || frame.dlc > 8) {
    FORCESENSE_FUZZ_CHECK(!ack.ok() && !write.ok() && !position.has_value());
    FORCESENSE_FUZZ_CHECK(!state.has_value() && !position_state.has_value());
    FORCESENSE_FUZZ_CHECK(!state_message.has_value());
  }
  if (position.has_value()) {
    FORCESENSE_FUZZ_CHECK(std::isfinite(*position));
  }
  if (position_state.has_value()) {
    FORCESENSE_FUZZ_CHECK(std::isfinite(position_state->position));
  }
  FORCESENSE_FUZZ_CHECK(!m5::describe_state(m5::expand_state_byte(command)).empty() ||
                        m5::expand_state_byte(command) == 0U);

  const auto move = m5::encode_move_ramp(module, value);
  const auto velocity = m5::encode_set_ramp_velocity(module, value);
  const auto accel = m5::encode_set_ramp_acceleration(module, value);
  const bool address_ok = module >= 0 && module <= 31;
  if (!std::isfinite(value) || !address_ok) {
    FORCESENSE_FUZZ_CHECK(!move.has_value() && !velocity.has_value() && !accel.has_value());
  }
  if (!address_ok) {
    FORCESENSE_FUZZ_CHECK(!m5::encode_get_position(module).has_value());
  }
  if (move.has_value()) {
    FORCESENSE_FUZZ_CHECK(move->dlc <= 8);
    const auto back = m5::decode_position(*move, module);
    (void)back;
  }
  return 0;
}
