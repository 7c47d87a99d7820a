/// \file
/// \brief Per-sample filters and guards for force/torque data: block average, running average,
/// exponential low-pass, median-of-N spike guard and stale-sample guard.
///
/// Source: the thesis applies an averaging filter to every F/T sample (section 5.2.4, used in the
/// cabinet-door demonstration) and, for collision detection on the RRC arm, averages every 10
/// samples into one data point (shared/data/thesis/rrc_collision_demo.md). `BlockAverage<T, 10>`
/// is that 10-sample averaging; `RunningAverage<T, N>` is the running-sum form of the averaging
/// filter, one output per input.
///
/// Every filter is templated on the sample type `T`: `double`, a fixed-size
/// `Eigen::Matrix<double, R, C>` (for example `Vector6` or a vector of joint torques) or `Wrench`;
/// operations are element-wise. Every filter follows the same rules:
/// - `push(x)` is noexcept and allocation-free and returns a `Filtered<T>` (see
///   signal/filtered.hpp): `ok`, `warming_up` or `fault`, with an all-NaN value whenever the
///   status is not ok (the per-cycle failure rule of core/health.hpp).
/// - A sample with any NaN or Inf component never enters the filter's state. It, or a call to
///   `push_fault()` (for a sample a guard rejected: stale, saturated), makes the output `fault`
///   until the window holds only valid samples again; the exact rule is documented per filter.
/// - `reset()` returns the filter to its state after construction.
///
/// \code
/// namespace fs = forcesense;
/// fs::StaleGuard guard = *fs::StaleGuard::make({.max_lost = 0, .max_time_gap = 0.03});
/// fs::BlockAverage<fs::Wrench, 10> average;
/// // per sample:
/// const bool fresh = guard.check(packet.rdt_sequence, t_now).ok();
/// if (const auto point = fresh ? average.push(w_s) : average.push_fault()) {
///   if (!point->ok()) { stop_arm(); }        // fault: treat as sensor_fault
///   else { use(point->value); }              // one data point per 10 samples
/// }
/// \endcode
#pragma once

#include <forcesense/signal/average.hpp>
#include <forcesense/signal/filtered.hpp>
#include <forcesense/signal/low_pass.hpp>
#include <forcesense/signal/spike_guard.hpp>
#include <forcesense/signal/stale_guard.hpp>
