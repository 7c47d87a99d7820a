#include "common/http.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <utility>

namespace forcesense::hardware {

namespace {

int remaining_ms(double deadline) noexcept {
  const double left = deadline - monotonic_seconds();
  return left <= 0.0 ? 0 : static_cast<int>(std::ceil(left * 1000.0));
}

// Waits for `events` on fd until the deadline; false on time-out or error.
bool wait_for(int fd, short events, double deadline) noexcept {
  for (;;) {
    pollfd p{fd, events, 0};
    const int ms = remaining_ms(deadline);
    const int r = ::poll(&p, 1, ms);
    if (r > 0) {
      return true;
    }
    if (r == 0 || errno != EINTR) {
      return false;
    }
  }
}

class FdGuard {
 public:
  explicit FdGuard(int fd) noexcept : fd_(fd) {}

  FdGuard(const FdGuard&) = delete;
  FdGuard& operator=(const FdGuard&) = delete;

  ~FdGuard() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }

  [[nodiscard]] int get() const noexcept { return fd_; }

 private:
  int fd_;
};

bool send_all(int fd, std::string_view data, double deadline) noexcept {
  std::size_t sent = 0;
  while (sent < data.size()) {
    if (!wait_for(fd, POLLOUT, deadline)) {
      return false;
    }
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) {
        continue;
      }
      return false;
    }
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

Expected<std::string> http_get(const SocketAddress& server,
                               std::string_view path,
                               double timeout,
                               std::size_t max_bytes) {
  if (!(timeout > 0.0) || path.empty() || path.front() != '/') {
    return make_error(Errc::invalid_argument,
                      "HTTP GET: path must start with '/' and the time limit must be > 0 s");
  }
  const std::string where = "HTTP GET http://" + server.to_string() + std::string(path);
  const double deadline = monotonic_seconds() + timeout;
  const FdGuard fd(::socket(server.family(), SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) {
    return make_error(Errc::io_error, system_message(where + ": socket()", errno));
  }
  if (::connect(fd.get(), server.native(), server.size()) != 0 && errno != EINPROGRESS) {
    return make_error(Errc::io_error, system_message(where + ": connect", errno));
  }
  if (!wait_for(fd.get(), POLLOUT, deadline)) {
    return make_error(Errc::io_error, where + ": no connection within " + std::to_string(timeout) +
                                          " s; check the address");
  }
  int so_error = 0;
  socklen_t len = sizeof so_error;
  getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &so_error, &len);
  if (so_error != 0) {
    return make_error(Errc::io_error, system_message(where + ": connect", so_error));
  }
  std::string request = "GET ";
  request += path;
  request += " HTTP/1.0\r\nHost: " + server.to_string() + "\r\nConnection: close\r\n\r\n";
  if (!send_all(fd.get(), request, deadline)) {
    return make_error(Errc::io_error, where + ": could not send the request");
  }
  std::string response;
  std::array<char, 4096> chunk{};
  for (;;) {
    if (!wait_for(fd.get(), POLLIN, deadline)) {
      return make_error(Errc::io_error,
                        where + ": no complete answer within " + std::to_string(timeout) + " s");
    }
    const ssize_t n = ::recv(fd.get(), chunk.data(), chunk.size(), 0);
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) {
        continue;
      }
      return make_error(Errc::io_error, system_message(where + ": recv", errno));
    }
    if (n == 0) {
      break;
    }
    response.append(chunk.data(), static_cast<std::size_t>(n));
    if (response.size() > max_bytes) {
      return make_error(Errc::io_error,
                        where + ": answer longer than " + std::to_string(max_bytes) + " bytes");
    }
  }
  // Status line "HTTP/1.x 200 ...", headers, blank line, body.
  if (response.rfind("HTTP/1.", 0) != 0 || response.size() < 12) {
    return make_error(Errc::parse_error, where + ": the answer is not HTTP");
  }
  const std::string code = response.substr(9, 3);
  if (code != "200") {
    return make_error(Errc::parse_error, where + ": HTTP status " + code);
  }
  const std::size_t body = response.find("\r\n\r\n");
  if (body == std::string::npos) {
    return make_error(Errc::parse_error, where + ": no end of headers");
  }
  return response.substr(body + 4);
}

Expected<HttpResponder> HttpResponder::listen(const SocketAddress& local,
                                              std::string path_prefix,
                                              std::string body,
                                              std::string content_type) {
  HttpResponder r;
  r.fd_ = ::socket(local.family(), SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (r.fd_ < 0) {
    return make_error(Errc::io_error, system_message("HTTP responder: socket()", errno));
  }
  const int on = 1;
  setsockopt(r.fd_, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  if (::bind(r.fd_, local.native(), local.size()) != 0 || ::listen(r.fd_, 4) != 0) {
    return make_error(Errc::io_error,
                      system_message("HTTP responder: listen on " + local.to_string(), errno));
  }
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  // getsockname takes the storage as a sockaddr, as POSIX intends.
  getsockname(r.fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  r.port_ = SocketAddress::from_native(addr, len).port();
  r.prefix_ = std::move(path_prefix);
  r.body_ = std::move(body);
  r.content_type_ = std::move(content_type);
  return r;
}

HttpResponder::HttpResponder(HttpResponder&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      port_(other.port_),
      served_(other.served_),
      prefix_(std::move(other.prefix_)),
      body_(std::move(other.body_)),
      content_type_(std::move(other.content_type_)) {}

HttpResponder& HttpResponder::operator=(HttpResponder&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) {
      ::close(fd_);
    }
    fd_ = std::exchange(other.fd_, -1);
    port_ = other.port_;
    served_ = other.served_;
    prefix_ = std::move(other.prefix_);
    body_ = std::move(other.body_);
    content_type_ = std::move(other.content_type_);
  }
  return *this;
}

HttpResponder::~HttpResponder() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

bool HttpResponder::serve_one(double timeout) {
  const double deadline = monotonic_seconds() + timeout;
  const FdGuard conn(::accept4(fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
  if (conn.get() < 0) {
    return false;
  }
  std::string request;
  std::array<char, 1024> chunk{};
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 8192) {
    if (!wait_for(conn.get(), POLLIN, deadline)) {
      return false;
    }
    const ssize_t n = ::recv(conn.get(), chunk.data(), chunk.size(), 0);
    if (n <= 0) {
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
        continue;
      }
      return false;
    }
    request.append(chunk.data(), static_cast<std::size_t>(n));
  }
  std::string path;
  if (request.rfind("GET ", 0) == 0) {
    const std::size_t end = request.find(' ', 4);
    path = request.substr(4, end == std::string::npos ? std::string::npos : end - 4);
  }
  std::string answer;
  if (!path.empty() && path.rfind(prefix_, 0) == 0) {
    answer = "HTTP/1.0 200 OK\r\nContent-Type: " + content_type_ +
             "\r\nContent-Length: " + std::to_string(body_.size()) + "\r\n\r\n" + body_;
  } else {
    answer = "HTTP/1.0 404 Not Found\r\nContent-Length: 0\r\n\r\n";
  }
  ++served_;
  return send_all(conn.get(), answer, deadline);
}

}  // namespace forcesense::hardware
