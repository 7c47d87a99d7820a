/// \file
/// \brief POSIX UDP sockets for the hardware bindings: numeric socket addresses (no name lookup),
/// a non-blocking datagram socket that reports each datagram's true length, its sender and its
/// kernel arrival time, and a monotonic clock.
///
/// Setup calls return `Status` / `Expected<T>`; the receive path (`receive`, `wait_readable`) is
/// `noexcept` and allocation-free, so a binding can drain a socket every control cycle.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <sys/socket.h>

#include <forcesense/core/status.hpp>

namespace forcesense::hardware {

/// \brief Seconds on CLOCK_MONOTONIC (the clock the bindings stamp samples with).
/// \note Real-time: noexcept, no allocation.
double monotonic_seconds() noexcept;

/// \brief Seconds on CLOCK_REALTIME (the clock of the kernel's datagram arrival stamps).
/// \note Real-time: noexcept, no allocation.
double realtime_seconds() noexcept;

/// \brief Maps CLOCK_REALTIME arrival stamps onto a caller's clock (`now`, e.g. monotonic).
///
/// Each `update` measures the offset as `now - realtime`. Because the caller read `now` before
/// this call, the measurement falls short of the true offset by whatever ran in between (under
/// load, milliseconds), so the largest measurement so far is kept: stamps mapped in successive
/// cycles then never step back by the caller's scheduling delay. A measurement `step` [s] or more
/// below the kept offset is a step of the realtime clock (NTP, settimeofday) and is taken at once.
/// \note Real-time: noexcept, no allocation.
class ArrivalClock {
 public:
  /// \brief Updates the offset from one measurement.
  /// \param[in] now      the caller's time [s]
  /// \param[in] realtime CLOCK_REALTIME read after `now` [s]
  /// \param[in] step     a drop that counts as a clock step [s]
  /// \return the offset to add to realtime stamps [s]
  double update(double now, double realtime, double step = 0.5) noexcept {
    const double m = now - realtime;
    if (!started_ || m > offset_ || m <= offset_ - step) {
      offset_ = m;
      started_ = true;
    }
    return offset_;
  }

 private:
  double offset_ = 0.0;
  bool started_ = false;
};

/// \brief An IPv4 or IPv6 address and port, parsed from a numeric literal only (no DNS).
///
/// Invariant: holds a valid `sockaddr_in` or `sockaddr_in6` (`size() > 0`), or is empty.
class SocketAddress {
 public:
  /// \brief An empty address (`size() == 0`); use `parse` or `loopback_v4`.
  SocketAddress() noexcept = default;

  /// \brief Parses a numeric IPv4 ("127.0.0.1") or IPv6 ("::1") address.
  /// \param[in] host numeric address; host names are refused (no name lookup)
  /// \param[in] port UDP/TCP port (0: any, for binding)
  /// \return the address, or `invalid_argument` naming the text
  static Expected<SocketAddress> parse(std::string_view host, std::uint16_t port);

  /// \brief 127.0.0.1 at `port`.
  /// \param[in] port port (0: any, for binding)
  static SocketAddress loopback_v4(std::uint16_t port) noexcept;

  /// \brief The wildcard address of the same family as `other` (0.0.0.0 or ::), port 0.
  /// \param[in] other address whose family to use
  static SocketAddress any_like(const SocketAddress& other) noexcept;

  /// \brief Wraps an address returned by the kernel (recvfrom, getsockname).
  /// \param[in] addr address storage
  /// \param[in] len  its length [bytes]
  static SocketAddress from_native(const sockaddr_storage& addr, socklen_t len) noexcept;

  /// \brief True for 127.0.0.0/8 and ::1.
  [[nodiscard]] bool is_loopback() const noexcept;

  /// \brief The port (host byte order).
  [[nodiscard]] std::uint16_t port() const noexcept;

  /// \brief AF_INET or AF_INET6; AF_UNSPEC when empty.
  [[nodiscard]] int family() const noexcept;

  /// \brief "127.0.0.1:49152" or "[::1]:49152".
  [[nodiscard]] std::string to_string() const;

  /// \brief True when `addr` is the same address and port.
  /// \param[in] addr address from the kernel
  /// \param[in] len  its length
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool same_endpoint(const sockaddr_storage& addr, socklen_t len) const noexcept;

  /// \brief The native address, for the socket calls.
  [[nodiscard]] const sockaddr* native() const noexcept;

  /// \brief Length of the native address; 0 when empty.
  [[nodiscard]] socklen_t size() const noexcept { return len_; }

 private:
  sockaddr_storage storage_{};
  socklen_t len_ = 0;
};

/// \brief Outcome of one `UdpSocket::receive`.
enum class ReceiveStatus : std::uint8_t {
  datagram,  ///< a datagram was read
  empty,     ///< nothing queued (the socket is non-blocking)
  error,     ///< the call failed (errno in `Datagram::error_number`)
};

/// \brief What `UdpSocket::receive` read.
struct Datagram {
  ReceiveStatus status = ReceiveStatus::empty;  ///< outcome
  std::size_t size = 0;           ///< true length of the datagram [bytes], even if cut off
  std::size_t stored = 0;         ///< bytes stored in the buffer: min(size, buffer size)
  sockaddr_storage from{};        ///< sender
  socklen_t from_len = 0;         ///< length of `from`
  double arrival_realtime = 0.0;  ///< kernel arrival time, CLOCK_REALTIME [s]
  int error_number = 0;           ///< errno when `status == error`
};

/// \brief A non-blocking UDP socket (move-only; closes on destruction).
class UdpSocket {
 public:
  /// \brief Opens a socket bound to `local` (port 0: an ephemeral port, read it back with
  /// `local_address`), non-blocking, with kernel arrival stamps (SO_TIMESTAMPNS) on.
  /// \param[in] local                address to bind
  /// \param[in] receive_buffer_bytes SO_RCVBUF request (0: keep the system default)
  /// \return the socket, or `io_error` with the system's reason
  static Expected<UdpSocket> bind(const SocketAddress& local, int receive_buffer_bytes = 0);

  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  ~UdpSocket();

  /// \brief The bound address (with the kernel-chosen port when bound to port 0).
  /// \return the address, or `io_error`
  [[nodiscard]] Expected<SocketAddress> local_address() const;

  /// \brief Sends one datagram.
  /// \param[in] bytes payload
  /// \param[in] to    destination
  /// \return success, or `io_error` with the system's reason
  Status send_to(std::span<const std::uint8_t> bytes, const SocketAddress& to) const;

  /// \brief Sends one datagram without building an error message.
  /// \param[in] bytes payload
  /// \param[in] to    destination
  /// \return true when the whole datagram was handed to the kernel
  /// \note Real-time: noexcept, no allocation.
  bool send_raw(std::span<const std::uint8_t> bytes, const SocketAddress& to) const noexcept;

  /// \brief Reads one queued datagram, if any, without blocking.
  /// \param[out] buffer receives the first `buffer.size()` bytes; the true length is reported
  /// \return the datagram's length, sender and arrival time, or `empty` / `error`
  /// \note Real-time: noexcept, no allocation.
  Datagram receive(std::span<std::uint8_t> buffer) const noexcept;

  /// \brief Waits until a datagram is queued or `timeout` passes.
  /// \param[in] timeout longest wait [s] (<= 0: just check)
  /// \return true when a datagram is queued
  /// \note noexcept, no allocation; blocks the caller up to `timeout`.
  bool wait_readable(double timeout) const noexcept;

  /// \brief The file descriptor (for poll()).
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  explicit UdpSocket(int fd) noexcept : fd_(fd) {}

  int fd_ = -1;
};

/// \brief "what: strerror(errno)", for setup messages.
/// \param[in] what   the failed call and its object
/// \param[in] errnum errno value
std::string system_message(std::string_view what, int errnum);

}  // namespace forcesense::hardware
