/// \file
/// \brief Command-line helpers shared by the hardware example programs: strict number and list
/// parsing with messages that name the option and the bad text.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace forcesense::hardware::cli {

/// \brief A finite number, the whole text; nullopt otherwise.
/// \param[in] text the text
inline std::optional<double> number(std::string_view text) noexcept {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

/// \brief An unsigned integer in [0, max] (decimal, or hex with 0x), the whole text.
/// \param[in] text the text
/// \param[in] max  largest accepted value
inline std::optional<std::uint64_t> unsigned_number(std::string_view text,
                                                    std::uint64_t max) noexcept {
  int base = 10;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    text.remove_prefix(2);
    base = 16;
  }
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v, base);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || v > max) {
    return std::nullopt;
  }
  return v;
}

/// \brief Comma-separated finite numbers; on failure `error` names the bad field.
/// \param[in]  text  the list
/// \param[out] error message when the result is empty
inline std::vector<double> list(std::string_view text, std::string& error) {
  std::vector<double> out;
  for (;;) {
    const std::size_t cut = text.find(',');
    const std::string_view field = text.substr(0, cut);
    const auto v = number(field);
    if (!v) {
      // Appended piece by piece: GCC 12 at -O3 flags `"'" + std::string&&` with a false
      // -Wrestrict inside libstdc++ (GCC bug 105329).
      error = "'";
      error += field;
      error += "' is not a finite number";
      return {};
    }
    out.push_back(*v);
    if (cut == std::string_view::npos) {
      return out;
    }
    text.remove_prefix(cut + 1);
  }
}

}  // namespace forcesense::hardware::cli
