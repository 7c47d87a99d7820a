/// \file
/// \brief The example programs' checks, kept minimal and in one place: a per-component limit
/// on an isolated wrench (stand-in for the library's threshold monitor) and the thesis'
/// block-averaged joint torque residual test (stand-in for its collision detector). Each takes
/// the sample's status, so a NaN, saturated, stale or faulted sample is a `sensor_fault`,
/// never "ok". These are the stateless minimum a bring-up tool needs; the library's full
/// versions, with hysteresis, latching, debounce and motion-grown bands, are
/// safety/threshold.hpp and safety/collision.hpp.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/safety/verdict.hpp>
#include <forcesense/sensors/concepts.hpp>
#include <forcesense/signal/filters.hpp>

namespace forcesense::hardware {

/// The library's verdict vocabulary (safety/verdict.hpp), used by the checks below.
using forcesense::Verdict;

/// \brief A verdict with the component that decided it.
struct CheckResult {
  Verdict verdict = Verdict::sensor_fault;  ///< fail-safe default
  int component = -1;  ///< 0-based component with the largest |value| / limit; -1 for a fault
  double ratio = 0.0;  ///< that component's |value| / limit
};

/// \brief Per-component limits on a measurement of N components.
/// \tparam N number of components
template <int N>
class ComponentLimits {
 public:
  /// One value per component.
  using Vector = Eigen::Matrix<double, N, 1>;

  /// \brief Checks the limits.
  /// \param[in] limit per-component limit, > 0 (+Inf: never exceeded)
  /// \return the check, or `invalid_argument` naming the first bad component (0-based)
  static Expected<ComponentLimits> make(const Vector& limit) {
    for (Eigen::Index i = 0; i < N; ++i) {
      if (!(limit(i) > 0.0)) {
        return make_error(Errc::invalid_argument, "limit of component " + std::to_string(i) +
                                                      " must be > 0 (+Inf: unchecked)");
      }
    }
    ComponentLimits c;
    c.limit_ = limit;
    return c;
  }

  /// \brief `sensor_fault` when the sample is not ok or `value` is not finite; `over` when a
  /// component's magnitude exceeds its limit; else `ok`.
  /// \param[in] value  the quantity to check (isolated wrench, torque residual)
  /// \param[in] sample_ok the sample's status was ok (`HealthFlags::ok()`)
  /// \param[in] over   the verdict for an exceeded limit (`contact` or `collision`)
  /// \return the verdict and the deciding component
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] CheckResult check(const Vector& value,
                                  bool sample_ok,
                                  Verdict over) const noexcept {
    CheckResult r;
    if (!sample_ok || !value.allFinite()) {
      return r;
    }
    Eigen::Index worst = 0;
    r.ratio = (value.cwiseAbs().array() / limit_.array()).maxCoeff(&worst);
    r.component = static_cast<int>(worst);
    r.verdict = r.ratio > 1.0 ? over : Verdict::ok;
    return r;
  }

  /// \brief The limits.
  [[nodiscard]] const Vector& limit() const noexcept { return limit_; }

 private:
  Vector limit_ = Vector::Constant(1.0);
};

/// \brief The thesis' collision test: residuals averaged over blocks of 10 samples, a collision
/// when any joint's mean |residual| exceeds its threshold (shared/data/thesis/
/// rrc_collision_demo.md). A block holding a bad sample is a `sensor_fault`.
/// \tparam N number of joints
template <int N>
class BlockResidualCheck {
 public:
  /// One value per joint.
  using Vector = Eigen::Matrix<double, N, 1>;
  /// Samples per data point (thesis: 10).
  static constexpr std::size_t block = 10;

  /// \brief Builds the check.
  /// \param[in] threshold per-joint threshold [N·m], > 0 (+Inf: joint not checked)
  /// \return the check, or the limits' error
  static Expected<BlockResidualCheck> make(const Vector& threshold) {
    auto limits = ComponentLimits<N>::make(threshold);
    if (!limits) {
      return limits.error();
    }
    return BlockResidualCheck(*limits);
  }

  /// \brief Adds one sample's residual; returns a verdict at the end of each block.
  /// \param[in] residual  measured - modelled joint torques [N·m]
  /// \param[in] sample_ok the sample's status was ok
  /// \return the block's verdict every `block` samples, else nullopt
  /// \note Real-time: noexcept, no allocation.
  std::optional<CheckResult> update(const Vector& residual, bool sample_ok) noexcept {
    const auto point = sample_ok ? average_.push(residual) : average_.push_fault();
    if (!point) {
      return std::nullopt;
    }
    return limits_.check(point->value, point->ok(), Verdict::collision);
  }

  /// \brief The thresholds.
  [[nodiscard]] const Vector& threshold() const noexcept { return limits_.limit(); }

 private:
  explicit BlockResidualCheck(const ComponentLimits<N>& l) noexcept : limits_(l) {}

  ComponentLimits<N> limits_;
  BlockAverage<Vector, block> average_{};
};

}  // namespace forcesense::hardware
