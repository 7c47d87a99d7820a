// Helpers shared by the fuzz targets: reading typed values from libFuzzer's bytes, and a check
// that aborts with a message (libFuzzer then saves the input as a crash).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace forcesense::fuzz {

/// Reads values from the fuzzer's bytes, front to back; past the end every value is zero.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}

  /// Any bit pattern: NaN, Inf, subnormals and huge values included.
  double any_double() noexcept {
    std::uint64_t bits = 0;
    take(&bits, sizeof bits);
    double d = 0.0;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }

  /// A double that is mostly ordinary: one byte picks a special value, a raw bit pattern, or a
  /// value in [-scale, scale].
  double mixed_double(double scale) noexcept {
    const std::uint8_t kind = byte();
    if (kind < 16) {
      return any_double();
    }
    if (kind < 24) {
      constexpr double specials[] = {0.0, -0.0, 1e-300, -1e300, 1e300, 1.0, -1.0, 5e-324};
      return specials[kind - 16];
    }
    std::uint32_t bits = 0;
    take(&bits, sizeof bits);
    return scale * (2.0 * static_cast<double>(bits) / 4294967295.0 - 1.0);
  }

  /// An integer in [lo, hi].
  int in_range(int lo, int hi) noexcept {
    std::uint32_t bits = 0;
    take(&bits, sizeof bits);
    const auto span = static_cast<std::uint32_t>(hi - lo) + 1U;
    return lo + static_cast<int>(span == 0U ? bits : bits % span);
  }

  std::uint8_t byte() noexcept {
    std::uint8_t b = 0;
    take(&b, 1);
    return b;
  }

  bool boolean() noexcept { return (byte() & 1U) != 0U; }

  /// The bytes not read yet.
  std::string_view rest() noexcept {
    std::string_view s(reinterpret_cast<const char*>(data_ + pos_), size_ - pos_);
    pos_ = size_;
    return s;
  }

  [[nodiscard]] bool empty() const noexcept { return pos_ >= size_; }

 private:
  void take(void* out, std::size_t n) noexcept {
    const std::size_t k = std::min(n, size_ - pos_);
    if (k > 0) {
      std::memcpy(out, data_ + pos_, k);
    }
    pos_ += k;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace forcesense::fuzz

/// Aborts with the condition's text when it is false.
#define FORCESENSE_FUZZ_CHECK(cond)                                                      \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "%s:%d: fuzz check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                      \
    }                                                                                    \
  } while (false)
