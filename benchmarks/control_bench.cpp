// One control cycle on the Schunk LWA3 with an ATI Gamma at the wrist (control/, chain/ik.hpp).
//
// Names: BM_ControlCycle/schunk_lwa3 times the whole cycle after the joint angles and the wrist
// sample arrive: ChainState::update, isolate() of the reading, the threshold monitor, the task
// measurement (wrench and tool pose in the task frame), the hybrid force/position law (two
// position axes, a force axis with its online stiffness estimate), the tool increment and one
// damped least-squares IK step in pose mode (SVD, null-space centring, limits).
// BM_IkStep/pose/schunk_lwa3 and BM_IkStep/position/schunk_lwa3 time the IK step alone on an
// updated state. Every iteration takes the next of 64 precomputed random configurations (inside
// the joint limits) and samples; results go through benchmark::DoNotOptimize; nothing allocates
// inside the timing loop.
//
// Run: forcesense_bench_control_bench --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <cstddef>
#include <random>
#include <vector>

#include <forcesense/chain/ik.hpp>
#include <forcesense/control/force_to_position.hpp>
#include <forcesense/control/task.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/threshold.hpp>

#include <benchmark/benchmark.h>

#include "../tests/support/chain_samples.hpp"
#include "../tests/support/isolation_fixtures.hpp"

namespace {

namespace fs = forcesense;
namespace ft = forcesense::test;

constexpr std::size_t kStates = 64;

struct Workload {
  Workload() {
    std::mt19937 rng(20261215);
    for (std::size_t k = 0; k < kStates; ++k) {
      ft::Lwa3State st(arm);
      const auto q = ft::random_joint_positions<ft::Lwa3>(rng);
      (void)st.update(q);
      ft::Lwa3Wrist::Sample smp;
      smp.value = wrist.internal(st, payload) + bias;
      smp.value(2) -= 2.0 + 0.01 * static_cast<double>(k);  // a contact of about 2 N
      smp.stamp = 0.01 * static_cast<double>(k);
      smp.sequence = static_cast<std::uint32_t>(k);
      qs.push_back(q);
      states.push_back(st);
      samples.push_back(smp);
    }
  }

  ft::Lwa3 arm = ft::lwa3_arm();
  ft::Lwa3Wrist wrist = ft::lwa3_wrist();
  fs::Payload payload{0.5, fs::Vector3(0.0, 0.0, 0.02)};
  fs::Vector6 bias = fs::Vector6::Constant(0.1);
  std::vector<ft::Lwa3::JointVector> qs;
  std::vector<ft::Lwa3State> states;
  std::vector<ft::Lwa3Wrist::Sample> samples;
};

const Workload& workload() {
  static const Workload w;
  return w;
}

fs::DifferentialIk<ft::Lwa3> make_ik() {
  fs::IkOptions o;
  o.centring_gain = 0.05;
  o.cycle_period = 0.01;
  return *fs::DifferentialIk<ft::Lwa3>::make(o);
}

void BM_ControlCycle_Lwa3(benchmark::State& bs) {
  const Workload& w = workload();
  fs::ThresholdProfile<fs::Vector6> profile;
  profile.force_lower = fs::units::from_lbf(1.0);
  profile.force_upper = fs::units::from_lbf(4.0);
  auto monitor = *fs::ThresholdMonitor<ft::Lwa3Wrist>::make(w.wrist, {profile});
  fs::HybridConfig hc;
  hc.axes[0] = fs::position_axis(2e-3);
  hc.axes[1] = fs::position_axis(2e-3);
  hc.axes[2] = fs::force_axis(1e-5, 1e-3);
  auto law = *fs::HybridForceController::make(hc);
  (void)law.set_force_target(
      {fs::Vector3(0.0, 0.0, fs::units::from_lbf(0.7)), fs::Vector3::Zero()});
  const auto ik = make_ik();
  ft::Lwa3State st(w.arm);
  std::size_t k = 0;
  for (auto _ : bs) {
    (void)st.update(w.qs[k]);
    const auto ext = fs::isolate(w.wrist, st, w.samples[k], w.payload, w.bias);
    const auto d = monitor.update(ext, w.samples[k].stamp);
    const fs::Isometry3& T_base_task = st.T_base_body(ft::Lwa3::tool);
    const auto m = fs::task_measurement(w.wrist, st, ext, T_base_task);
    const auto cmd = law.update(m, d);
    const auto step =
        ik.solve(st, fs::tool_increment(cmd.increment, T_base_task, T_base_task.translation()),
                 fs::IkMode::pose);
    benchmark::DoNotOptimize(step);
    k = (k + 1) % kStates;
  }
}

void ik_only(benchmark::State& bs, fs::IkMode mode) {
  const Workload& w = workload();
  const auto ik = make_ik();
  fs::Vector6 dx;
  dx << 1e-3, -2e-3, 1e-3, 0.01, 0.0, -0.01;
  std::size_t k = 0;
  for (auto _ : bs) {
    const auto step = ik.solve(w.states[k], dx, mode);
    benchmark::DoNotOptimize(step);
    k = (k + 1) % kStates;
  }
}

void BM_IkStep_Pose_Lwa3(benchmark::State& s) {
  ik_only(s, fs::IkMode::pose);
}

void BM_IkStep_Position_Lwa3(benchmark::State& s) {
  ik_only(s, fs::IkMode::position);
}

}  // namespace

BENCHMARK(BM_ControlCycle_Lwa3)->Name("BM_ControlCycle/schunk_lwa3");
BENCHMARK(BM_IkStep_Pose_Lwa3)->Name("BM_IkStep/pose/schunk_lwa3");
BENCHMARK(BM_IkStep_Position_Lwa3)->Name("BM_IkStep/position/schunk_lwa3");

BENCHMARK_MAIN();
