/// \file
/// \brief Error codes, `Status` and `Expected<T>` for setup code (fits, identification, parsing).
///
/// Per-cycle code never uses these: it returns a verdict or a flag. Setup code returns an
/// `Expected<T>` whose error carries a code to branch on and a message a user can act on.
/// Nothing here throws; the headers compile with `-fno-exceptions`.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include <forcesense/config.hpp>

namespace forcesense {

/// \brief What went wrong in setup code. `ok` is never stored in an `Error`.
enum class Errc {
  ok = 0,
  invalid_argument,  ///< an argument is outside its documented domain
  not_finite,        ///< an input holds NaN or Inf
  too_few_samples,   ///< fewer samples than the estimate needs
  degenerate,        ///< geometry or data that does not determine the answer (collinear, ...)
  ill_conditioned,   ///< determined in theory, but too poorly conditioned to trust
  not_converged,     ///< an iterative method stopped before meeting its tolerance
  out_of_range,      ///< a value beyond a physical or configured range
  parse_error,       ///< text that does not parse
  io_error,          ///< a transport or file failed (examples and hardware bindings only)
};

/// \brief Short name of an error code, for messages and logs.
constexpr std::string_view to_string(Errc code) noexcept {
  switch (code) {
    case Errc::ok:
      return "ok";
    case Errc::invalid_argument:
      return "invalid_argument";
    case Errc::not_finite:
      return "not_finite";
    case Errc::too_few_samples:
      return "too_few_samples";
    case Errc::degenerate:
      return "degenerate";
    case Errc::ill_conditioned:
      return "ill_conditioned";
    case Errc::not_converged:
      return "not_converged";
    case Errc::out_of_range:
      return "out_of_range";
    case Errc::parse_error:
      return "parse_error";
    case Errc::io_error:
      return "io_error";
  }
  return "unknown";
}

/// \brief An error: a code to branch on and a message for a person.
struct Error {
  Errc code = Errc::invalid_argument;  ///< never `Errc::ok`
  std::string message;                 ///< what failed and, where possible, what to do

  /// \brief "code: message", for printing.
  [[nodiscard]] std::string what() const {
    std::string s(to_string(code));
    s += ": ";
    s += message;
    return s;
  }
};

/// \brief Makes an `Error`; reads well at a return site: `return make_error(Errc::degenerate,
/// "...")`.
inline Error make_error(Errc code, std::string message) {
  return Error{code, std::move(message)};
}

/// \brief Success, or an `Error`. An ok status holds no string and costs one byte plus padding.
class [[nodiscard]] Status {
 public:
  /// \brief Success.
  Status() = default;

  /// \brief Failure with the given error.
  Status(Error e) : error_(std::move(e)), ok_(false) {}  // NOLINT(google-explicit-constructor)

  /// \brief True on success.
  [[nodiscard]] bool ok() const noexcept { return ok_; }

  /// \brief True on success.
  explicit operator bool() const noexcept { return ok_; }

  /// \brief The error code, `Errc::ok` on success.
  [[nodiscard]] Errc code() const noexcept { return ok_ ? Errc::ok : error_.code; }

  /// \brief The error. Precondition: `!ok()`.
  [[nodiscard]] const Error& error() const noexcept {
    FORCESENSE_ASSERT(!ok_, "Status::error() called on success");
    return error_;
  }

 private:
  Error error_{};
  bool ok_ = true;
};

/// \brief A value of type `T`, or an `Error` saying why there is none (like C++23 `std::expected`).
///
/// Invariant: holds exactly one of a `T` or an `Error`. Reading the absent one is a programming
/// error and aborts with a message (the headers never throw).
template <class T>
class [[nodiscard]] Expected {
  static_assert(!std::is_reference_v<T> && !std::is_same_v<std::remove_cv_t<T>, Error>,
                "Expected<T> holds a value type other than Error");

 public:
  /// \brief Holds a value.
  Expected(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT

  /// \brief Holds an error.
  Expected(Error e) : v_(std::in_place_index<1>, std::move(e)) {}  // NOLINT

  /// \brief True when a value is held.
  [[nodiscard]] bool has_value() const noexcept { return v_.index() == 0; }

  /// \brief True when a value is held.
  explicit operator bool() const noexcept { return has_value(); }

  /// \brief The value. Precondition: `has_value()`.
  [[nodiscard]] T& value() & noexcept {
    FORCESENSE_ASSERT(has_value(), "Expected::value() called on an error");
    return *std::get_if<0>(&v_);
  }

  /// \copydoc value()
  [[nodiscard]] const T& value() const& noexcept {
    FORCESENSE_ASSERT(has_value(), "Expected::value() called on an error");
    return *std::get_if<0>(&v_);
  }

  /// \copydoc value()
  [[nodiscard]] T&& value() && noexcept {
    FORCESENSE_ASSERT(has_value(), "Expected::value() called on an error");
    return std::move(*std::get_if<0>(&v_));
  }

  /// \brief The value, or `fallback` when an error is held.
  [[nodiscard]] T value_or(T fallback) const& {
    return has_value() ? *std::get_if<0>(&v_) : std::move(fallback);
  }

  T& operator*() & noexcept { return value(); }

  const T& operator*() const& noexcept { return value(); }

  T&& operator*() && noexcept { return std::move(*this).value(); }

  T* operator->() noexcept { return &value(); }

  const T* operator->() const noexcept { return &value(); }

  /// \brief The error. Precondition: `!has_value()`.
  [[nodiscard]] const Error& error() const noexcept {
    FORCESENSE_ASSERT(!has_value(), "Expected::error() called on a value");
    return *std::get_if<1>(&v_);
  }

  /// \brief The error code, `Errc::ok` when a value is held.
  [[nodiscard]] Errc code() const noexcept { return has_value() ? Errc::ok : error().code; }

  /// \brief Success or the held error, dropping the value.
  [[nodiscard]] Status status() const { return has_value() ? Status{} : Status{error()}; }

 private:
  std::variant<T, Error> v_;
};

}  // namespace forcesense
