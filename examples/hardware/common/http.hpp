/// \file
/// \brief The two ends of a tiny HTTP/1.0 exchange: a GET client (a Net F/T serves its
/// configuration as XML pages over HTTP) and a one-page responder for the loopback simulator.
/// Setup code only: it may allocate and block up to its time limit.
#pragma once

#include <string>
#include <string_view>

#include <forcesense/core/status.hpp>

#include "common/udp.hpp"

namespace forcesense::hardware {

/// \brief Fetches `path` from an HTTP server with one HTTP/1.0 GET.
/// \param[in] server  numeric address and TCP port of the server
/// \param[in] path    request path, starting with '/'
/// \param[in] timeout time limit for the whole exchange [s], > 0
/// \param[in] max_bytes largest response accepted [bytes]
/// \return the response body when the status is 200, else `io_error` (connection, time-out,
///         size) or `parse_error` (not HTTP, or another status) with the reason
Expected<std::string> http_get(const SocketAddress& server,
                               std::string_view path,
                               double timeout,
                               std::size_t max_bytes = 65536);

/// \brief A listening TCP socket that answers GET requests for one path with one body.
///
/// Serves one connection per `serve_one` call (the simulator calls it when the socket is
/// readable); other paths get 404. Move-only; closes on destruction.
class HttpResponder {
 public:
  /// \brief Listens on `local` (port 0: an ephemeral port).
  /// \param[in] local        address to listen on
  /// \param[in] path_prefix  request paths starting with this are served (query strings allowed)
  /// \param[in] body         response body
  /// \param[in] content_type value of the Content-Type header
  /// \return the responder, or `io_error`
  static Expected<HttpResponder> listen(const SocketAddress& local,
                                        std::string path_prefix,
                                        std::string body,
                                        std::string content_type);

  HttpResponder(HttpResponder&& other) noexcept;
  HttpResponder& operator=(HttpResponder&& other) noexcept;
  HttpResponder(const HttpResponder&) = delete;
  HttpResponder& operator=(const HttpResponder&) = delete;
  ~HttpResponder();

  /// \brief Accepts one pending connection and answers it, within `timeout`.
  /// \param[in] timeout time limit for reading the request and writing the answer [s]
  /// \return true when a request was answered (200 or 404)
  bool serve_one(double timeout);

  /// \brief The TCP port listened on.
  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }

  /// \brief The listening descriptor (for poll()).
  [[nodiscard]] int fd() const noexcept { return fd_; }

  /// \brief Requests answered so far (200 and 404).
  [[nodiscard]] int served() const noexcept { return served_; }

 private:
  HttpResponder() = default;

  int fd_ = -1;
  std::uint16_t port_ = 0;
  int served_ = 0;
  std::string prefix_;
  std::string body_;
  std::string content_type_;
};

}  // namespace forcesense::hardware
