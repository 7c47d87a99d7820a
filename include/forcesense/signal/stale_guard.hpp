/// \file
/// \brief `StaleGuard`: flags samples that are out of order, follow lost samples, or arrive
/// late, with the reason (`StaleReason`).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include <forcesense/core/health.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>

namespace forcesense {

/// \brief Why `StaleGuard::check` flagged a sample.
enum class StaleReason : std::uint8_t {
  none,             ///< not flagged
  out_of_order,     ///< `int32(seq - last) < 1`: a repeated or older sequence number
  sequence_gap,     ///< more than `max_lost` sequence numbers were skipped
  time_gap,         ///< more than `max_time_gap` since the last accepted sample
  time_backwards,   ///< the time stamp is earlier than the last accepted one
  time_not_finite,  ///< the time stamp is NaN or Inf
};

/// \brief Short name of a reason, for messages and logs.
/// \note Real-time: noexcept, no allocation.
constexpr std::string_view to_string(StaleReason reason) noexcept {
  switch (reason) {
    case StaleReason::none:
      return "none";
    case StaleReason::out_of_order:
      return "out_of_order";
    case StaleReason::sequence_gap:
      return "sequence_gap";
    case StaleReason::time_gap:
      return "time_gap";
    case StaleReason::time_backwards:
      return "time_backwards";
    case StaleReason::time_not_finite:
      return "time_not_finite";
  }
  return "unknown";
}

/// \brief Verdict of `StaleGuard::check` on one sample.
struct StaleCheck {
  Health status = Health::ok;              ///< `ok` or `fault` (never `warming_up`)
  StaleReason reason = StaleReason::none;  ///< why it is `fault`; `none` when `ok`
  std::uint32_t lost = 0;  ///< sequence numbers skipped before this sample [samples]

  /// \brief True when the sample may be used.
  [[nodiscard]] bool ok() const noexcept { return status == Health::ok; }
};

/// \brief Limits of a `StaleGuard`.
struct StaleGuardConfig {
  /// Sequence numbers that may be skipped between two accepted samples before the later one is
  /// flagged [samples]; 0 flags any loss.
  std::uint32_t max_lost = 0;
  /// Largest time between two accepted samples [s], > 0; +Inf disables the time check.
  double max_time_gap = std::numeric_limits<double>::infinity();
};

/// \brief Flags samples that are out of order, follow lost samples, or arrive late.
///
/// Sequence numbers are uint32 and wrap around; as in the ATI Net F/T RDT drivers
/// (shared/data/sensors/ati_netft_rdt.md), `d = int32(seq - last)` decides: `d < 1` is out of
/// order (a repeat or an older packet) and `d - 1` samples were lost. The wrap from 0xFFFFFFFF
/// to 0 is therefore d = 1, in order.
///
/// Failure behaviour, per sample:
/// - time stamp NaN/Inf: `fault` (`time_not_finite`), the sample is not accepted;
/// - `d < 1`: `fault` (`out_of_order`), not accepted (the reference stays the newest sample);
/// - otherwise the sample is accepted as the new reference and is `fault` when its time stamp is
///   earlier than the previous one (`time_backwards`), when more than `max_time_gap` passed
///   (`time_gap`), or when more than `max_lost` samples were lost (`sequence_gap`); else `ok`.
///   Equal time stamps are allowed (packets read in one poll).
/// The first sample after construction or `reset()` is accepted and `ok` if its time is finite.
/// A sensor that restarts its sequence from 0 looks out of order: call `reset()` when it
/// reconnects. Feed a flagged sample to a filter as `push_fault()`.
///
/// Invariant: when `has_last_`, `last_seq_` and `last_time_` (finite) are those of the newest
/// accepted sample; `lost_total_` and `rejected_total_` count lost sequence numbers and samples
/// not accepted since construction or `reset()`.
class StaleGuard {
 public:
  /// \brief A guard with the given limits.
  /// \param[in] config limits; `max_time_gap` must be > 0 (NaN rejected, +Inf allowed)
  /// \return the guard, or `Errc::invalid_argument` with a message
  static Expected<StaleGuard> make(const StaleGuardConfig& config) {
    if (!(config.max_time_gap > 0.0)) {
      return make_error(Errc::invalid_argument,
                        "StaleGuard: max_time_gap must be > 0 s (use +Inf to disable the time "
                        "check); got " +
                            detail::format_number<6>(config.max_time_gap) + " s");
    }
    return StaleGuard(config);
  }

  /// \brief Checks one sample's sequence number and time stamp, and accepts it when in order.
  /// \param[in] seq sequence number of the sample (for ATI RDT: `rdt_sequence`)
  /// \param[in] time time stamp of the sample [s], any epoch, the same clock for every sample
  /// \return `ok`, or `fault` with the reason (see the class comment)
  /// \note Real-time: noexcept, no allocation.
  StaleCheck check(std::uint32_t seq, double time) noexcept {
    if (!std::isfinite(time)) {
      ++rejected_total_;
      return {Health::fault, StaleReason::time_not_finite, 0};
    }
    if (!has_last_) {
      accept(seq, time);
      return {};
    }
    const auto d = static_cast<std::int32_t>(seq - last_seq_);
    if (d < 1) {
      ++rejected_total_;
      return {Health::fault, StaleReason::out_of_order, 0};
    }
    const auto lost = static_cast<std::uint32_t>(d - 1);
    const double gap = time - last_time_;
    accept(seq, time);
    lost_total_ += lost;
    StaleReason reason = StaleReason::none;
    if (gap < 0.0) {
      reason = StaleReason::time_backwards;
    } else if (gap > config_.max_time_gap) {
      reason = StaleReason::time_gap;
    } else if (lost > config_.max_lost) {
      reason = StaleReason::sequence_gap;
    }
    return {reason == StaleReason::none ? Health::ok : Health::fault, reason, lost};
  }

  /// \brief Watchdog: true when no sample has been accepted, when `now` is not finite (NaN or
  /// +-Inf: a broken clock proves nothing fresh), or when the newest accepted sample is more than
  /// `max_time_gap` older than `now`. Call it when no sample arrived.
  /// \param[in] now current time on the samples' clock [s]
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool is_stale(double now) const noexcept {
    return !has_last_ || !std::isfinite(now) || !(now - last_time_ <= config_.max_time_gap);
  }

  /// \brief Sequence numbers lost since construction or `reset()` [samples].
  [[nodiscard]] std::uint64_t lost_total() const noexcept { return lost_total_; }

  /// \brief Samples not accepted (out of order, bad time stamp) since construction or `reset()`.
  [[nodiscard]] std::uint64_t rejected_total() const noexcept { return rejected_total_; }

  /// \brief The limits.
  [[nodiscard]] const StaleGuardConfig& config() const noexcept { return config_; }

  /// \brief Forgets the last sample and the counters, as after construction (use on reconnect).
  void reset() noexcept {
    has_last_ = false;
    last_seq_ = 0;
    last_time_ = 0.0;
    lost_total_ = 0;
    rejected_total_ = 0;
  }

 private:
  explicit StaleGuard(const StaleGuardConfig& config) noexcept : config_(config) {}

  void accept(std::uint32_t seq, double time) noexcept {
    has_last_ = true;
    last_seq_ = seq;
    last_time_ = time;
  }

  StaleGuardConfig config_;
  bool has_last_ = false;
  std::uint32_t last_seq_ = 0;
  double last_time_ = 0.0;
  std::uint64_t lost_total_ = 0;
  std::uint64_t rejected_total_ = 0;
};

}  // namespace forcesense
