#include "common/udp.hpp"

#include <arpa/inet.h>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>
#include <utility>

namespace forcesense::hardware {

namespace {

double seconds_of(clockid_t clock) noexcept {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Network byte order without htons (a macro with casts that trips -Wold-style-cast).
std::uint16_t to_network16(std::uint16_t v) noexcept {
  const std::array<std::uint8_t, 2> b{static_cast<std::uint8_t>(v >> 8U),
                                      static_cast<std::uint8_t>(v & 0xFFU)};
  std::uint16_t out = 0;
  std::memcpy(&out, b.data(), 2);
  return out;
}

std::uint16_t from_network16(std::uint16_t v) noexcept {
  std::array<std::uint8_t, 2> b{};
  std::memcpy(b.data(), &v, 2);
  return static_cast<std::uint16_t>((static_cast<unsigned>(b[0]) << 8U) | b[1]);
}

}  // namespace

double monotonic_seconds() noexcept {
  return seconds_of(CLOCK_MONOTONIC);
}

double realtime_seconds() noexcept {
  return seconds_of(CLOCK_REALTIME);
}

std::string system_message(std::string_view what, int errnum) {
  std::string s(what);
  s += ": ";
  s += std::strerror(errnum);
  return s;
}

// ---- SocketAddress -------------------------------------------------------------------------

Expected<SocketAddress> SocketAddress::parse(std::string_view host, std::uint16_t port) {
  const std::string text(host);
  SocketAddress a;
  sockaddr_in v4{};
  if (inet_pton(AF_INET, text.c_str(), &v4.sin_addr) == 1) {
    v4.sin_family = AF_INET;
    v4.sin_port = to_network16(port);
    std::memcpy(&a.storage_, &v4, sizeof v4);
    a.len_ = sizeof v4;
    return a;
  }
  sockaddr_in6 v6{};
  if (inet_pton(AF_INET6, text.c_str(), &v6.sin6_addr) == 1) {
    v6.sin6_family = AF_INET6;
    v6.sin6_port = to_network16(port);
    std::memcpy(&a.storage_, &v6, sizeof v6);
    a.len_ = sizeof v6;
    return a;
  }
  return make_error(
      Errc::invalid_argument,
      "'" + text + "' is not a numeric IPv4 or IPv6 address (host names are not looked up)");
}

SocketAddress SocketAddress::loopback_v4(std::uint16_t port) noexcept {
  SocketAddress a;
  sockaddr_in v4{};
  v4.sin_family = AF_INET;
  v4.sin_port = to_network16(port);
  const std::array<std::uint8_t, 4> lo{127, 0, 0, 1};
  std::memcpy(&v4.sin_addr, lo.data(), 4);
  std::memcpy(&a.storage_, &v4, sizeof v4);
  a.len_ = sizeof v4;
  return a;
}

SocketAddress SocketAddress::any_like(const SocketAddress& other) noexcept {
  SocketAddress a;
  if (other.family() == AF_INET6) {
    sockaddr_in6 v6{};
    v6.sin6_family = AF_INET6;
    std::memcpy(&a.storage_, &v6, sizeof v6);
    a.len_ = sizeof v6;
  } else {
    sockaddr_in v4{};
    v4.sin_family = AF_INET;
    std::memcpy(&a.storage_, &v4, sizeof v4);
    a.len_ = sizeof v4;
  }
  return a;
}

SocketAddress SocketAddress::from_native(const sockaddr_storage& addr, socklen_t len) noexcept {
  SocketAddress a;
  if (len > 0 && static_cast<std::size_t>(len) <= sizeof(sockaddr_storage) &&
      (addr.ss_family == AF_INET || addr.ss_family == AF_INET6)) {
    std::memcpy(&a.storage_, &addr, static_cast<std::size_t>(len));
    a.len_ = len;
  }
  return a;
}

int SocketAddress::family() const noexcept {
  return len_ == 0 ? AF_UNSPEC : storage_.ss_family;
}

bool SocketAddress::is_loopback() const noexcept {
  if (family() == AF_INET) {
    sockaddr_in v4{};
    std::memcpy(&v4, &storage_, sizeof v4);
    std::array<std::uint8_t, 4> b{};
    std::memcpy(b.data(), &v4.sin_addr, 4);
    return b[0] == 127;
  }
  if (family() == AF_INET6) {
    sockaddr_in6 v6{};
    std::memcpy(&v6, &storage_, sizeof v6);
    std::array<std::uint8_t, 16> b{};
    std::memcpy(b.data(), &v6.sin6_addr, 16);
    for (std::size_t i = 0; i < 15; ++i) {
      if (b[i] != 0) {
        return false;
      }
    }
    return b[15] == 1;
  }
  return false;
}

std::uint16_t SocketAddress::port() const noexcept {
  if (family() == AF_INET) {
    sockaddr_in v4{};
    std::memcpy(&v4, &storage_, sizeof v4);
    return from_network16(v4.sin_port);
  }
  if (family() == AF_INET6) {
    sockaddr_in6 v6{};
    std::memcpy(&v6, &storage_, sizeof v6);
    return from_network16(v6.sin6_port);
  }
  return 0;
}

std::string SocketAddress::to_string() const {
  std::array<char, INET6_ADDRSTRLEN> text{};
  if (family() == AF_INET) {
    sockaddr_in v4{};
    std::memcpy(&v4, &storage_, sizeof v4);
    inet_ntop(AF_INET, &v4.sin_addr, text.data(), static_cast<socklen_t>(text.size()));
    return std::string(text.data()) + ":" + std::to_string(port());
  }
  if (family() == AF_INET6) {
    sockaddr_in6 v6{};
    std::memcpy(&v6, &storage_, sizeof v6);
    inet_ntop(AF_INET6, &v6.sin6_addr, text.data(), static_cast<socklen_t>(text.size()));
    // Appended piece by piece: GCC 12 at -O3 reports a false -Wrestrict inside libstdc++ for
    // `"literal" + std::string&&` (GCC bug 105329).
    std::string out = "[";
    out += text.data();
    out += "]:";
    out += std::to_string(port());
    return out;
  }
  return "(no address)";
}

bool SocketAddress::same_endpoint(const sockaddr_storage& addr, socklen_t len) const noexcept {
  if (len_ == 0 || addr.ss_family != storage_.ss_family) {
    return false;
  }
  if (family() == AF_INET && static_cast<std::size_t>(len) >= sizeof(sockaddr_in)) {
    sockaddr_in a{};
    sockaddr_in b{};
    std::memcpy(&a, &storage_, sizeof a);
    std::memcpy(&b, &addr, sizeof b);
    return a.sin_port == b.sin_port && std::memcmp(&a.sin_addr, &b.sin_addr, 4) == 0;
  }
  if (family() == AF_INET6 && static_cast<std::size_t>(len) >= sizeof(sockaddr_in6)) {
    sockaddr_in6 a{};
    sockaddr_in6 b{};
    std::memcpy(&a, &storage_, sizeof a);
    std::memcpy(&b, &addr, sizeof b);
    return a.sin6_port == b.sin6_port && std::memcmp(&a.sin6_addr, &b.sin6_addr, 16) == 0;
  }
  return false;
}

const sockaddr* SocketAddress::native() const noexcept {
  // sockaddr_storage is the POSIX type meant to be viewed as a sockaddr.
  return reinterpret_cast<const sockaddr*>(&storage_);
}

// ---- UdpSocket -----------------------------------------------------------------------------

Expected<UdpSocket> UdpSocket::bind(const SocketAddress& local, int receive_buffer_bytes) {
  if (local.size() == 0) {
    return make_error(Errc::invalid_argument, "UDP socket: no local address to bind");
  }
  const int fd = ::socket(local.family(), SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return make_error(Errc::io_error, system_message("UDP socket: socket()", errno));
  }
  UdpSocket s(fd);
  const int on = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    return make_error(Errc::io_error, system_message("UDP socket: SO_TIMESTAMPNS", errno));
  }
  if (receive_buffer_bytes > 0) {
    // The kernel caps the request at net.core.rmem_max; a smaller buffer only drops earlier.
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  }
  if (::bind(fd, local.native(), local.size()) != 0) {
    return make_error(Errc::io_error,
                      system_message("UDP socket: bind to " + local.to_string(), errno));
  }
  return s;
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

Expected<SocketAddress> UdpSocket::local_address() const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  // getsockname takes the storage as a sockaddr, as POSIX intends.
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    return make_error(Errc::io_error, system_message("UDP socket: getsockname", errno));
  }
  return SocketAddress::from_native(addr, len);
}

Status UdpSocket::send_to(std::span<const std::uint8_t> bytes, const SocketAddress& to) const {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0, to.native(), to.size());
  if (n < 0) {
    return make_error(Errc::io_error, system_message("UDP send to " + to.to_string(), errno));
  }
  if (static_cast<std::size_t>(n) != bytes.size()) {
    return make_error(Errc::io_error, "UDP send to " + to.to_string() + ": datagram cut short");
  }
  return {};
}

bool UdpSocket::send_raw(std::span<const std::uint8_t> bytes,
                         const SocketAddress& to) const noexcept {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0, to.native(), to.size());
  return n >= 0 && static_cast<std::size_t>(n) == bytes.size();
}

// The cmsg macros expand to C casts; they are the documented way to walk control messages.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wcast-qual"
#if defined(__clang__)
#pragma GCC diagnostic ignored "-Wcast-align"
#endif
Datagram UdpSocket::receive(std::span<std::uint8_t> buffer) const noexcept {
  Datagram d;
  iovec iov{buffer.data(), buffer.size()};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec))> control{};
  msghdr msg{};
  msg.msg_name = &d.from;
  msg.msg_namelen = sizeof d.from;
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control.data();
  msg.msg_controllen = control.size();
  // MSG_TRUNC: return the datagram's real length even when the buffer is shorter (Linux, UDP).
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      d.status = ReceiveStatus::empty;
    } else {
      d.status = ReceiveStatus::error;
      d.error_number = errno;
    }
    return d;
  }
  d.status = ReceiveStatus::datagram;
  d.size = static_cast<std::size_t>(n);
  d.stored = d.size < buffer.size() ? d.size : buffer.size();
  d.from_len = msg.msg_namelen;
  d.arrival_realtime = -1.0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      d.arrival_realtime = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
  }
  if (d.arrival_realtime < 0.0) {
    d.arrival_realtime = realtime_seconds();
  }
  return d;
}

#pragma GCC diagnostic pop

bool UdpSocket::wait_readable(double timeout) const noexcept {
  pollfd p{fd_, POLLIN, 0};
  int ms = 0;
  if (timeout > 0.0 && std::isfinite(timeout)) {
    ms = static_cast<int>(std::ceil(timeout * 1000.0));
  }
  return ::poll(&p, 1, ms) > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace forcesense::hardware
