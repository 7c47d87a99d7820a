// One detection cycle per sensor policy (safety/collision.hpp): the RRC K1207i's joint torque
// sensors and an ATI Gamma on the Schunk LWA3's wrist.
//
// BM_DetectionCycle/<policy>/<robot> times one whole cycle, sample to verdict: the ChainState
// update of the cycle's joint vector, isolate() with the bias, the 10-sample block average, the
// bands grown by the commanded speed and acceleration, the debounce and the verdict (and, once per
// 10 samples, the payload-shape fit, which evaluates a contact map). Every iteration takes the next
// of 64 precomputed random configurations (joint limits) and samples; the verdict goes through
// benchmark::DoNotOptimize; nothing allocates inside the timing loop.
//
// BM_DetectionCycle/joint_torque/synthetic<n>: the same cycle with joint torque sensors on the
// synthetic robots of 6 to 48 links (support/synthetic_robots.hpp), for the growth with n;
// BM_DetectionCycle/contact_skin/taxels1000: a 1000-taxel skin on the K1207i (200 taxels on each
// of links 3 to 7), for the growth with the measurement size.
//
// BM_Observer/franka_panda: one cycle of the generalised-momentum observer (safety/observer.hpp),
// sample to verdict: the state update, M(q), C^T qd, g(q), the trapezoidal step and the band
// test, 1 ms apart.
//
// Run: forcesense_bench_safety_bench --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <array>
#include <cstddef>
#include <numbers>
#include <random>
#include <vector>

#include <forcesense/isolation/bias.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/observer.hpp>

#include <benchmark/benchmark.h>

#include "../tests/support/chain_samples.hpp"
#include "../tests/support/isolation_fixtures.hpp"
#include "../tests/support/synthetic_robots.hpp"

namespace {

namespace fs = forcesense;
namespace ft = forcesense::test;

constexpr std::size_t kStates = 64;

template <class Sensor, class ChainT>
struct Workload {
  using M = typename Sensor::Measurement;

  Workload(const Sensor& s, const ChainT& chain) : sensor(s) {
    std::mt19937 rng(20261215);
    for (std::size_t k = 0; k < kStates; ++k) {
      fs::ChainState<ChainT> st(chain);
      const auto q = ft::random_joint_positions<ChainT>(rng);
      (void)st.update(q);
      typename Sensor::Sample smp;
      smp.value = sensor.internal(st, payload) + M::Constant(0.1);
      smp.stamp = 0.02 * static_cast<double>(k);
      qs.push_back(q);
      qds.push_back(ft::random_joint_vector<ChainT>(rng, 0.5));
      samples.push_back(smp);
    }
    fs::BiasState<M> tared;
    tared.bias = M::Constant(0.1);
    tared.noise = M::Constant(0.01);
    tared.gravity_reference = fs::Vector3(0.0, 0.0, -1.0);
    tared.stamp = 0.0;
    tared.samples = 64;
    (void)bias.set(tared, 0.0);
    config.threshold = M::Constant(1e6);  // never latched: every cycle runs the whole test
    config.velocity_gain = M::Constant(1.0);
    config.acceleration_gain = M::Constant(0.5);
    config.average = 10;
    config.debounce_m = 2;
    config.debounce_n = 3;
  }

  Sensor sensor;
  fs::Payload payload{1.0, fs::Vector3(0.01, 0.0, 0.05)};
  fs::Bias<M> bias{0.0};
  fs::CollisionConfig<M> config;
  std::vector<typename ChainT::JointVector> qs;
  std::vector<typename ChainT::JointVector> qds;
  std::vector<typename Sensor::Sample> samples;
};

template <class Sensor, class ChainT>
void detection_cycle(benchmark::State& bs, const Workload<Sensor, ChainT>& w, const ChainT& chain) {
  fs::ChainState<ChainT> st(chain);
  auto det = *fs::CollisionDetector<Sensor>::make(w.config);
  std::size_t k = 0;
  for (auto _ : bs) {
    const bool ok = st.update(w.qs[k]);
    benchmark::DoNotOptimize(ok);
    auto d = det.update(w.sensor, st, w.samples[k], w.payload, w.bias, w.qds[k], w.qds[k]);
    benchmark::DoNotOptimize(d);
    k = (k + 1) % kStates;
  }
}

const ft::K1207i& k1207i() {
  static const ft::K1207i arm;
  return arm;
}

const ft::Lwa3& lwa3() {
  static const ft::Lwa3 arm = ft::lwa3_arm();
  return arm;
}

void BM_DetectionCycle_JointTorque(benchmark::State& s) {
  static const Workload<ft::K1207iJoints, ft::K1207i> w(ft::k1207i_joints(), k1207i());
  detection_cycle(s, w, k1207i());
}

void BM_DetectionCycle_SixAxis(benchmark::State& s) {
  static const Workload<ft::Lwa3Wrist, ft::Lwa3> w(ft::lwa3_wrist(), lwa3());
  detection_cycle(s, w, lwa3());
}

template <std::size_t N>
void BM_DetectionCycle_Synthetic(benchmark::State& s) {
  using Arm = fs::Chain<ft::SyntheticRobot<N>>;
  using Joints = fs::JointTorqueSensors<Arm>;
  static const Arm chain{};
  static const Workload<Joints, Arm> w(*Joints::make(Arm::JointVector::Constant(600.0)), chain);
  detection_cycle(s, w, chain);
}

constexpr int kTaxels = 1000;
using K1207iSkin1000 = fs::TaxelSkin<ft::K1207i, kTaxels>;

/// 1000 taxels of 1 cm^2 on links 3 to 7 of the K1207i, 200 per link in rings of 8 around the
/// link's z axis at 25 heights, 80 N range.
K1207iSkin1000 skin1000() {
  std::array<fs::Taxel, kTaxels> taxels{};
  for (std::size_t i = 0; i < taxels.size(); ++i) {
    const double a = std::numbers::pi / 4.0 * static_cast<double>(i % 8);
    const double h = 0.01 * static_cast<double>((i / 8) % 25);
    const fs::Vector3 n(std::cos(a), std::sin(a), 0.0);
    taxels[i] = {3 + static_cast<int>(i / 200), 0.06 * n + fs::Vector3(0.0, 0.0, h), n, 1e-4};
  }
  return *K1207iSkin1000::make(taxels, 80.0);
}

void BM_DetectionCycle_Skin1000(benchmark::State& s) {
  static const Workload<K1207iSkin1000, ft::K1207i> w(skin1000(), k1207i());
  detection_cycle(s, w, k1207i());
}

void BM_Observer_Panda(benchmark::State& bs) {
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  fs::ObserverConfig<Arm> config;
  config.gain = Arm::JointVector::Constant(50.0);
  config.threshold = Arm::JointVector::Constant(1e6);  // never latched: every cycle tests all
  config.integration = fs::ObserverIntegration::trapezoidal;
  config.max_period = 1.5e-3;
  config.payload = fs::Payload{1.0, fs::Vector3(0.01, 0.0, 0.05)};
  auto observer = *fs::MomentumObserver<Arm>::make(Arm{}, config);
  std::mt19937 rng(20261215);
  std::vector<Arm::JointVector> qs;
  std::vector<Arm::JointVector> qds;
  std::vector<Arm::JointVector> taus;
  for (std::size_t k = 0; k < kStates; ++k) {
    qs.push_back(ft::random_joint_positions<Arm>(rng));
    qds.push_back(ft::random_joint_vector<Arm>(rng, 1.0));
    taus.push_back(ft::random_joint_vector<Arm>(rng, 20.0));
  }
  std::size_t k = 0;
  double t = 0.0;
  for (auto _ : bs) {
    t += 1e-3;
    auto d = observer.update(qs[k], qds[k], taus[k], t);
    benchmark::DoNotOptimize(d);
    k = (k + 1) % kStates;
  }
}

}  // namespace

BENCHMARK(BM_DetectionCycle_JointTorque)->Name("BM_DetectionCycle/joint_torque/rrc_k1207i");
BENCHMARK(BM_DetectionCycle_SixAxis)->Name("BM_DetectionCycle/six_axis/schunk_lwa3");
BENCHMARK(BM_DetectionCycle_Synthetic<6>)->Name("BM_DetectionCycle/joint_torque/synthetic6");
BENCHMARK(BM_DetectionCycle_Synthetic<12>)->Name("BM_DetectionCycle/joint_torque/synthetic12");
BENCHMARK(BM_DetectionCycle_Synthetic<24>)->Name("BM_DetectionCycle/joint_torque/synthetic24");
BENCHMARK(BM_DetectionCycle_Synthetic<48>)->Name("BM_DetectionCycle/joint_torque/synthetic48");
BENCHMARK(BM_DetectionCycle_Skin1000)->Name("BM_DetectionCycle/contact_skin/taxels1000");
BENCHMARK(BM_Observer_Panda)->Name("BM_Observer/franka_panda");

BENCHMARK_MAIN();
