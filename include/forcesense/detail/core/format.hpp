/// \file
/// \brief Internals: a number for an error message, with a fixed count of significant digits.
/// Setup code only (allocates).
#pragma once

#include <array>
#include <cstdio>
#include <string>

#include <forcesense/config.hpp>

namespace forcesense::detail {

/// `v` in printf's "%.<Digits>g" form ("1.23e-07", "nan", "inf"): short enough for a message,
/// exact enough to act on.
/// \tparam Digits significant digits, 1 to 17
template <int Digits>
std::string format_number(double v) {
  static_assert(Digits >= 1 && Digits <= 17, "a double has at most 17 significant digits");
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*g", Digits, v);
  return std::string(buf.data());
}

}  // namespace forcesense::detail
