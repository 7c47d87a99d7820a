/// \file
/// \brief `NetFtSimulator`: a loopback stand-in for an ATI Net F/T. It answers RDT requests on
/// 127.0.0.1 (start, stop, software bias), streams a scripted wrench with noise at the
/// configured RDT rate, serves its `netftapi2.xml` over a tiny HTTP responder, and can drop,
/// reorder and duplicate records, raise status bits and fall silent, so that the client and
/// the example programs are tested against every fault they must report.
///
/// It binds to loopback only (ephemeral ports by default, read them back) and stops by itself
/// after `max_duration` or `max_records`, so no test can leave it running or reach a network.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>

#include "common/udp.hpp"
#include "netft/config.hpp"

namespace forcesense::hardware::netft {

/// \brief A constant wrench added while the stream time is in [start, end) [s].
struct WrenchSegment {
  double start = 0.0;                ///< [s] since streaming started
  double end = 0.0;                  ///< [s] since streaming started
  Vector6 wrench = Vector6::Zero();  ///< [N, N·m], sensor frame
};

/// \brief Status word `status` on records with rdt_sequence in [first, last].
struct StatusWindow {
  std::uint32_t first = 0;   ///< first rdt_sequence
  std::uint32_t last = 0;    ///< last rdt_sequence
  std::uint32_t status = 0;  ///< status word sent
};

/// \brief What the simulated sensor reads and how the simulated link misbehaves.
struct NetFtSimulatorOptions {
  /// netftapi2.xml served over HTTP; its cfgcpf, cfgcpt, units and comrdtrate set the stream.
  std::string config_xml;
  bool serve_http = true;       ///< run the HTTP responder (port from `http_port()`)
  std::uint16_t rdt_port = 0;   ///< UDP port on 127.0.0.1 (0: ephemeral)
  std::uint16_t http_port = 0;  ///< TCP port on 127.0.0.1 (0: ephemeral)

  Vector6 offset = Vector6::Zero();     ///< the sensor's zero offset [N, N·m] (a bias removes it)
  Vector6 load = Vector6::Zero();       ///< a constant load, e.g. the tool's weight [N, N·m]
  std::vector<WrenchSegment> segments;  ///< scripted contacts
  double force_noise = 0.0;             ///< standard deviation of the force noise [N]
  double torque_noise = 0.0;            ///< standard deviation of the torque noise [N·m]
  std::uint32_t seed = 1;               ///< noise seed

  std::vector<std::uint32_t> drop;       ///< rdt_sequence numbers never sent
  std::vector<std::uint32_t> duplicate;  ///< rdt_sequence numbers sent twice
  std::vector<std::uint32_t> reorder;    ///< rdt_sequence numbers sent after their successor
  std::vector<StatusWindow> status;      ///< status words raised
  std::uint32_t silent_after = 0;        ///< stop sending after this many records (0: never)

  double max_duration = 10.0;           ///< the simulator stops by itself after this [s]
  std::uint64_t max_records = 1000000;  ///< and after this many records
};

/// \brief The loopback Net F/T simulator; runs on its own thread from `start` until `stop`,
/// destruction, `max_duration` or `max_records`.
class NetFtSimulator {
 public:
  /// \brief Binds the ports on 127.0.0.1 and starts the thread.
  /// \param[in] options the script
  /// \return the running simulator, or the configuration / socket error
  static Expected<std::unique_ptr<NetFtSimulator>> start(NetFtSimulatorOptions options);

  NetFtSimulator(const NetFtSimulator&) = delete;
  NetFtSimulator& operator=(const NetFtSimulator&) = delete;
  ~NetFtSimulator();

  /// \brief Stops the thread and waits for it.
  void stop() noexcept;

  /// \brief Address of the RDT port (127.0.0.1).
  [[nodiscard]] const SocketAddress& rdt_address() const noexcept { return rdt_address_; }

  /// \brief TCP port of the HTTP responder (0 when not serving).
  [[nodiscard]] std::uint16_t http_port() const noexcept { return http_port_; }

  /// \brief The configuration it streams with (parsed from its XML).
  [[nodiscard]] const NetFtConfig& config() const noexcept { return config_; }

  /// \brief Records sent so far.
  [[nodiscard]] std::uint64_t records_sent() const noexcept { return sent_.load(); }

  /// \brief Valid requests received so far.
  [[nodiscard]] std::uint64_t requests() const noexcept { return requests_.load(); }

  /// \brief Bias commands received so far.
  [[nodiscard]] std::uint64_t bias_requests() const noexcept { return biases_.load(); }

  /// \brief True while the thread runs.
  [[nodiscard]] bool running() const noexcept { return running_.load(); }

 private:
  struct Impl;
  explicit NetFtSimulator(std::unique_ptr<Impl> impl);
  void run() noexcept;

  std::unique_ptr<Impl> impl_;
  SocketAddress rdt_address_;
  std::uint16_t http_port_ = 0;
  NetFtConfig config_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> sent_{0};
  std::atomic<std::uint64_t> requests_{0};
  std::atomic<std::uint64_t> biases_{0};
  std::thread thread_;
};

}  // namespace forcesense::hardware::netft
