// Real-time rules for signal/filters.hpp: every per-sample call is noexcept and, across thousands
// of cycles with valid, NaN, Inf and rejected samples, resets and re-initialisations, makes no
// heap allocation (allocation counter plus Eigen's malloc guard), for every sample type.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/signal.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

namespace {
using forcesense::Wrench;
using Vector7 = Eigen::Matrix<double, 7, 1>;
using Matrix23 = Eigen::Matrix<double, 2, 3>;

template <class T>
T make_sample(double v) {
  if constexpr (std::is_same_v<T, double>) {
    return v;
  } else if constexpr (std::is_same_v<T, Wrench>) {
    return Wrench{forcesense::Vector3(v, -v, 2.0 * v), forcesense::Vector3(-v, 0.5 * v, v)};
  } else {
    return T::Constant(v);
  }
}

// Samples cycled through: mostly valid, with a NaN and an Inf now and then.
template <class T>
std::array<T, 37> make_inputs() {
  std::array<T, 37> in{};
  for (std::size_t k = 0; k < in.size(); ++k) {
    in[k] = make_sample<T>(std::sin(0.3 * static_cast<double>(k)));
  }
  in[11] = make_sample<T>(std::numeric_limits<double>::quiet_NaN());
  in[29] = make_sample<T>(std::numeric_limits<double>::infinity());
  return in;
}

template <class T>
double first_component(const T& x) {
  if constexpr (std::is_same_v<T, double>) {
    return x;
  } else if constexpr (std::is_same_v<T, Wrench>) {
    return x.force.x();
  } else {
    return x(0);
  }
}
}  // namespace

TEMPLATE_TEST_CASE("every filter's per-sample calls are noexcept",
                   "[realtime][signal][filters]",
                   double,
                   forcesense::Vector3,
                   forcesense::Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  using forcesense::BlockAverage;
  using forcesense::LowPass;
  using forcesense::RunningAverage;
  using forcesense::SpikeGuard;
  BlockAverage<T, 10> b;
  RunningAverage<T, 10> r;
  LowPass<T> l = *LowPass<T>::from_alpha(0.5);
  SpikeGuard<T, 5> s;
  const T x{};
  STATIC_REQUIRE(noexcept(b.push(x)));
  STATIC_REQUIRE(noexcept(b.push_fault()));
  STATIC_REQUIRE(noexcept(b.output()));
  STATIC_REQUIRE(noexcept(b.filled()));
  STATIC_REQUIRE(noexcept(b.reset()));
  STATIC_REQUIRE(noexcept(r.push(x)));
  STATIC_REQUIRE(noexcept(r.push_fault()));
  STATIC_REQUIRE(noexcept(r.output()));
  STATIC_REQUIRE(noexcept(r.reset()));
  STATIC_REQUIRE(noexcept(l.push(x)));
  STATIC_REQUIRE(noexcept(l.push_fault()));
  STATIC_REQUIRE(noexcept(l.reset_to(x)));
  STATIC_REQUIRE(noexcept(l.reset()));
  STATIC_REQUIRE(noexcept(l.output()));
  STATIC_REQUIRE(noexcept(l.alpha()));
  STATIC_REQUIRE(noexcept(l.settle_samples()));
  STATIC_REQUIRE(noexcept(s.push(x)));
  STATIC_REQUIRE(noexcept(s.push_fault()));
  STATIC_REQUIRE(noexcept(s.output()));
  STATIC_REQUIRE(noexcept(s.reset()));
  STATIC_REQUIRE(noexcept(b.output().ok()));
  STATIC_REQUIRE(noexcept(forcesense::to_string(forcesense::Health::ok)));
}

TEST_CASE("the stale guard's per-sample calls are noexcept", "[realtime][signal][stale]") {
  forcesense::StaleGuard g = *forcesense::StaleGuard::make({});
  STATIC_REQUIRE(noexcept(g.check(std::uint32_t{1}, 0.0)));
  STATIC_REQUIRE(noexcept(g.is_stale(0.0)));
  STATIC_REQUIRE(noexcept(g.lost_total()));
  STATIC_REQUIRE(noexcept(g.rejected_total()));
  STATIC_REQUIRE(noexcept(g.reset()));
  STATIC_REQUIRE(noexcept(g.check(1, 0.0).ok()));
  STATIC_REQUIRE(noexcept(forcesense::to_string(forcesense::StaleReason::none)));
}

TEMPLATE_TEST_CASE("every filter runs thousands of samples without allocating",
                   "[realtime][signal][filters]",
                   double,
                   forcesense::Vector3,
                   forcesense::Vector6,
                   Vector7,
                   Matrix23,
                   Wrench) {
  using T = TestType;
  // Setup (may allocate): filters, guard, inputs.
  const std::array<T, 37> inputs = make_inputs<T>();
  forcesense::BlockAverage<T, 10> block;
  forcesense::RunningAverage<T, 10> running;
  auto made = forcesense::LowPass<T>::from_time_constant(0.05, 0.01);
  REQUIRE(made.has_value());
  forcesense::LowPass<T> low_pass = *made;
  forcesense::SpikeGuard<T, 5> spike;
  auto guard_made = forcesense::StaleGuard::make({1, 0.25});
  REQUIRE(guard_made.has_value());
  forcesense::StaleGuard guard = *guard_made;

  std::size_t ok_count = 0;
  std::size_t fault_count = 0;
  double checksum = 0.0;
  std::size_t nan_rule_broken = 0;
  std::size_t gaps = 0;
  std::size_t reorders = 0;
  const auto tally = [&](const forcesense::Filtered<T>& out) {
    ok_count += out.ok() ? 1 : 0;
    fault_count += out.status == forcesense::Health::fault ? 1 : 0;
    // The per-cycle rule: an ok output is finite, any other is NaN (and stays out of the sum).
    nan_rule_broken += out.ok() == std::isnan(first_component(out.value)) ? 1 : 0;
    checksum += out.ok() ? first_component(out.value) : 0.0;
  };

  const forcesense::test::AllocationCounter counter;
  Eigen::internal::set_is_malloc_allowed(false);
  for (std::uint32_t k = 0; k < 20000; ++k) {
    const T& x = inputs[k % inputs.size()];
    // Every 101st sample skips a sequence number twice (a gap beyond max_lost = 1), every
    // 307th repeats one (out of order).
    const std::uint32_t seq = k + 2 * (k / 101) - (k % 307 == 0 ? 1 : 0);
    const forcesense::StaleCheck check = guard.check(seq, 0.01 * static_cast<double>(k));
    const bool fresh = check.ok();
    gaps += check.reason == forcesense::StaleReason::sequence_gap ? 1 : 0;
    reorders += check.reason == forcesense::StaleReason::out_of_order ? 1 : 0;
    if (const auto point = fresh ? block.push(x) : block.push_fault()) {
      tally(*point);
    }
    tally(fresh ? running.push(x) : running.push_fault());
    tally(fresh ? low_pass.push(x) : low_pass.push_fault());
    tally(fresh ? spike.push(x) : spike.push_fault());
    checksum += guard.is_stale(0.01 * static_cast<double>(k) + 0.1) ? 1.0 : 0.0;
    if (k % 997 == 0) {
      block.reset();
      running.reset();
      spike.reset();
      tally(low_pass.reset_to(x));
    }
    if (k % 4999 == 0) {
      low_pass.reset();
      guard.reset();
    }
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(counter.count() == 0);
  // The loop did real work: outputs of both kinds, all finite.
  CHECK(ok_count > 1000);
  CHECK(fault_count > 100);
  CHECK(std::isfinite(checksum));
  CHECK(nan_rule_broken == 0);
  CHECK(gaps > 100);
  CHECK(reorders > 10);
}
