/// \file
/// \brief Internals of sensors/calibration.hpp: number formatting for error messages. Setup code
/// only (allocates).
#pragma once

#include <array>
#include <cstdio>
#include <string>

#include <forcesense/config.hpp>

namespace forcesense::detail {

/// A number for a message, four significant digits.
inline std::string cal_num(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.4g", v);
  return std::string(buf.data());
}

}  // namespace forcesense::detail
