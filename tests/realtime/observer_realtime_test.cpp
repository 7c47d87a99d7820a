// Real-time rules for the momentum observer and its kernels: mass_matrix, C^T qd and
// MomentumObserver::update (both integration rules, the latch, reset, every fault path) are
// noexcept and allocate nothing per cycle (counted global allocator and Eigen's malloc guard).
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include <forcesense/chain/mass_matrix.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/safety/observer.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

namespace {

template <class ChainT>
void check_observer_allocates_nothing(fs::ObserverIntegration rule) {
  using Vec = typename ChainT::JointVector;
  // Setup (may allocate).
  ChainT chain;
  chain.T_flange_tool.translation() = fs::Vector3(0.0, 0.0, 0.1);
  fs::ObserverConfig<ChainT> config;
  config.gain = Vec::Constant(50.0);
  config.threshold = Vec::Constant(3.0);
  config.integration = rule;
  config.max_period = 1.5e-3;
  config.payload = fs::Payload{0.8, fs::Vector3(0.0, 0.0, 0.04)};
  auto observer = fs::MomentumObserver<ChainT>::make(chain, config);
  REQUIRE(observer.has_value());
  fs::ChainState<ChainT> s(chain);
  fs::MassMatrix<ChainT> M;
  Vec out;
  Vec tau;
  const fs::Payload payload = config.payload;
  static_assert(noexcept(fs::mass_matrix(s, payload, M)));
  static_assert(noexcept(fs::mass_matrix(s, M)));
  static_assert(noexcept(fs::coriolis_transpose_times_qd(s, tau, payload, out)));
  static_assert(noexcept(observer->update(tau, tau, tau, 0.0, fs::HealthFlags{})));
  static_assert(noexcept(observer->reset()));

  double sink = 0.0;
  unsigned faults = 0;
  unsigned collisions = 0;
  bool all_ok = true;
  constexpr int cycles = 1000;
  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  for (int k = 0; k < cycles; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    Vec q = Vec::Constant(std::sin(t));
    const Vec qd = Vec::Constant(0.3 * std::cos(t));
    if (k % 100 == 99) {
      q(1) = std::numeric_limits<double>::quiet_NaN();  // the fail-safe paths run too
    }
    const bool updated = s.update(q);
    all_ok = (fs::mass_matrix(s, payload, M) == updated) && all_ok;
    all_ok = (fs::coriolis_transpose_times_qd(s, qd, payload, out) == updated) && all_ok;
    all_ok = (fs::gravity_torques(s, config.gravity, payload, tau) == updated) && all_ok;
    sink += M.sum() + out.sum();
    tau(0) += k % 300 > 200 ? 20.0 : 0.0;  // a push now and then
    fs::HealthFlags status;
    if (k % 150 == 149) {
      status.set(fs::HealthFlag::stale);
    }
    const auto d = observer->update(q, qd, tau, k % 170 == 169 ? t - 1e-3 : t, status);
    faults += d.verdict == fs::Verdict::sensor_fault ? 1U : 0U;
    collisions += d.verdict == fs::Verdict::collision ? 1U : 0U;
    sink += d.ratio + observer->residual().sum();
    if (k % 400 == 399) {
      observer->reset();
    }
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(all_ok);
  CHECK(faults > 0);      // the NaN, stale and out-of-order cycles faulted
  CHECK(collisions > 0);  // and the pushes were seen
  CHECK(std::isnan(sink));
}

}  // namespace

TEST_CASE("the momentum observer and its kernels allocate nothing per cycle",
          "[realtime][safety][observer]") {
  check_observer_allocates_nothing<fs::Chain<fs::robots::FrankaPanda>>(
      fs::ObserverIntegration::trapezoidal);
  check_observer_allocates_nothing<fs::Chain<fs::robots::FrankaPanda>>(
      fs::ObserverIntegration::euler);
  check_observer_allocates_nothing<fs::Chain<fs::robots::RrcK1207i>>(
      fs::ObserverIntegration::trapezoidal);
}
