// Isolation of one cycle per sensor policy (isolation/external.hpp): the RRC K1207i's joint
// torque sensors, an ATI Gamma on the Schunk LWA3's wrist and a 100-taxel skin on the K1207i.
//
// Names: BM_Isolate/<policy>/<robot> times isolate() alone on an already updated ChainState
// (check of the sample, internal model, subtraction, finiteness); BM_IsolateCycle/<policy>/<robot>
// adds the ChainState::update of the cycle's joint vector. BM_IsolateMotion/<policy>/<robot> times
// the in-motion isolate() (random q, qd, qdd; the joint torques with a JointFriction model) on an
// updated ChainState. Every iteration takes the next of 64
// precomputed random configurations (joint limits) and samples; the result goes through
// benchmark::DoNotOptimize; nothing allocates inside the timing loop.
//
// BM_IsolateCollision/JointTorque/K1207i/<spacing> times isolate_collision() (which link was hit,
// where, with what force) on the K1207i's joint torques: a 30 N contact on links 3 to 7 plus
// 0.2 N m noise per joint, against the capsule candidates of every link (radius 6 cm, an
// assumption: no link diameters are published) at a 2 cm spacing (2395 candidates, the spacing
// the Monte Carlo test uses) and a 4 cm spacing (690 candidates); the counter `candidates` says
// how many. Cost is linear in the candidate count.
//
// Run: forcesense_bench_isolation_bench --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <cstddef>
#include <random>
#include <vector>

#include <forcesense/isolation/bias.hpp>
#include <forcesense/isolation/collision.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/isolation/link_geometry.hpp>

#include <benchmark/benchmark.h>

#include "../tests/support/chain_samples.hpp"
#include "../tests/support/isolation_fixtures.hpp"

namespace {

namespace fs = forcesense;
namespace ft = forcesense::test;

constexpr std::size_t kStates = 64;

template <class Sensor, class ChainT>
struct Workload {
  Workload(const Sensor& s, const ChainT& chain) : sensor(s) {
    std::mt19937 rng(20261215);
    for (std::size_t k = 0; k < kStates; ++k) {
      fs::ChainState<ChainT> st(chain);
      const auto q = ft::random_joint_positions<ChainT>(rng);
      (void)st.update(q);
      typename Sensor::Sample smp;
      smp.value = sensor.internal(st, payload) + Sensor::Measurement::Constant(0.1);
      smp.stamp = 0.001 * static_cast<double>(k);
      qs.push_back(q);
      states.push_back(st);
      samples.push_back(smp);
      fs::Motion<ChainT::dof> m;
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (int i = 0; i < ChainT::dof; ++i) {
        m.qd(i) = 2.0 * u(rng);
        m.qdd(i) = 5.0 * u(rng);
      }
      motions.push_back(m);
    }
    friction.coulomb.setConstant(2.0);
    friction.viscous.setConstant(0.5);
    payload.inertia_cog = fs::Matrix3::Identity() * 2e-3;
  }

  Sensor sensor;
  fs::Payload payload{1.0, fs::Vector3(0.01, 0.0, 0.05)};
  typename Sensor::Measurement bias = Sensor::Measurement::Constant(0.1);
  std::vector<typename ChainT::JointVector> qs;
  std::vector<fs::ChainState<ChainT>> states;
  std::vector<typename Sensor::Sample> samples;
  std::vector<fs::Motion<ChainT::dof>> motions;
  fs::JointFriction<ChainT::dof> friction;
};

template <class Sensor, class ChainT>
void isolate_motion(benchmark::State& bs, const Workload<Sensor, ChainT>& w) {
  std::size_t k = 0;
  for (auto _ : bs) {
    if constexpr (fs::JointTorqueArray<Sensor, fs::ChainState<ChainT>>) {
      auto r = fs::isolate(w.sensor, w.states[k], w.motions[k], w.samples[k], w.payload, w.bias,
                           w.friction);
      benchmark::DoNotOptimize(r);
    } else {
      auto r = fs::isolate(w.sensor, w.states[k], w.motions[k], w.samples[k], w.payload, w.bias);
      benchmark::DoNotOptimize(r);
    }
    k = (k + 1) % kStates;
  }
}

template <class Sensor, class ChainT>
void isolate_only(benchmark::State& bs, const Workload<Sensor, ChainT>& w) {
  std::size_t k = 0;
  for (auto _ : bs) {
    auto r = fs::isolate(w.sensor, w.states[k], w.samples[k], w.payload, w.bias);
    benchmark::DoNotOptimize(r);
    k = (k + 1) % kStates;
  }
}

template <class Sensor, class ChainT>
void isolate_cycle(benchmark::State& bs, const Workload<Sensor, ChainT>& w, const ChainT& chain) {
  fs::ChainState<ChainT> st(chain);
  std::size_t k = 0;
  for (auto _ : bs) {
    const bool ok = st.update(w.qs[k]);
    benchmark::DoNotOptimize(ok);
    auto r = fs::isolate(w.sensor, st, w.samples[k], w.payload, w.bias);
    benchmark::DoNotOptimize(r);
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

const auto& joints_workload() {
  static const Workload<ft::K1207iJoints, ft::K1207i> w(ft::k1207i_joints(), k1207i());
  return w;
}

const auto& wrist_workload() {
  static const Workload<ft::Lwa3Wrist, ft::Lwa3> w(ft::lwa3_wrist(), lwa3());
  return w;
}

const auto& skin_workload() {
  static const Workload<ft::K1207iSkin, ft::K1207i> w(ft::k1207i_skin(), k1207i());
  return w;
}

void BM_Isolate_JointTorque_K1207i(benchmark::State& s) {
  isolate_only(s, joints_workload());
}

void BM_Isolate_SixAxis_Lwa3(benchmark::State& s) {
  isolate_only(s, wrist_workload());
}

void BM_Isolate_Skin100_K1207i(benchmark::State& s) {
  isolate_only(s, skin_workload());
}

void BM_IsolateCycle_JointTorque_K1207i(benchmark::State& s) {
  isolate_cycle(s, joints_workload(), k1207i());
}

void BM_IsolateCycle_SixAxis_Lwa3(benchmark::State& s) {
  isolate_cycle(s, wrist_workload(), lwa3());
}

void BM_IsolateCycle_Skin100_K1207i(benchmark::State& s) {
  isolate_cycle(s, skin_workload(), k1207i());
}

// Residuals of a 30 N push at random surface candidates of links 3 to 7, with noise.
struct CollisionWorkload {
  explicit CollisionWorkload(double spacing) {
    // 6 cm radius for every link: an assumption (see the file comment), as in the tests.
    const auto caps =
        fs::dh_link_capsules(ft::K1207i{}, {0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.06});
    candidates = *fs::capsule_candidates(*caps, spacing);
    options.noise_sigma.setConstant(0.2);
    std::mt19937 rng(20261215);
    std::normal_distribution<double> noise(0.0, 0.2);
    std::uniform_int_distribution<std::size_t> pick(0, candidates.size() - 1);
    for (std::size_t k = 0; k < kStates; ++k) {
      ft::K1207iState st;
      (void)st.update(ft::random_joint_positions<ft::K1207i>(rng));
      fs::ContactCandidate c = candidates[pick(rng)];
      while (c.body < 3) {
        c = candidates[pick(rng)];
      }
      const fs::Vector3 n = st.T_base_body(c.body).linear() * c.n_body;
      ft::K1207i::JointVector r = joints.contact_map(st, c.body, c.p_body) * (-30.0 * n);
      for (int i = 0; i < 7; ++i) {
        r(i) += noise(rng);
      }
      states.push_back(st);
      residuals.push_back(r);
    }
  }

  ft::K1207iJoints joints = ft::k1207i_joints();
  std::vector<fs::ContactCandidate> candidates;
  fs::CollisionOptions<7> options;
  std::vector<ft::K1207iState> states;
  std::vector<ft::K1207i::JointVector> residuals;
};

void isolate_collision_bench(benchmark::State& bs, const CollisionWorkload& w) {
  std::size_t k = 0;
  for (auto _ : bs) {
    auto r = fs::isolate_collision(w.joints, w.states[k], w.residuals[k], w.candidates, w.options);
    benchmark::DoNotOptimize(r);
    k = (k + 1) % kStates;
  }
  bs.counters["candidates"] = static_cast<double>(w.candidates.size());
}

void BM_IsolateCollision_K1207i_2cm(benchmark::State& s) {
  static const CollisionWorkload w(0.02);
  isolate_collision_bench(s, w);
}

void BM_IsolateCollision_K1207i_4cm(benchmark::State& s) {
  static const CollisionWorkload w(0.04);
  isolate_collision_bench(s, w);
}

void BM_IsolateMotion_JointTorque_K1207i(benchmark::State& s) {
  isolate_motion(s, joints_workload());
}

void BM_IsolateMotion_SixAxis_Lwa3(benchmark::State& s) {
  isolate_motion(s, wrist_workload());
}

}  // namespace

BENCHMARK(BM_IsolateCollision_K1207i_2cm)->Name("BM_IsolateCollision/JointTorque/K1207i/2cm");
BENCHMARK(BM_IsolateCollision_K1207i_4cm)->Name("BM_IsolateCollision/JointTorque/K1207i/4cm");
BENCHMARK(BM_Isolate_JointTorque_K1207i)->Name("BM_Isolate/JointTorque/K1207i");
BENCHMARK(BM_Isolate_SixAxis_Lwa3)->Name("BM_Isolate/SixAxis/Lwa3");
BENCHMARK(BM_Isolate_Skin100_K1207i)->Name("BM_Isolate/Skin100/K1207i");
BENCHMARK(BM_IsolateCycle_JointTorque_K1207i)->Name("BM_IsolateCycle/JointTorque/K1207i");
BENCHMARK(BM_IsolateCycle_SixAxis_Lwa3)->Name("BM_IsolateCycle/SixAxis/Lwa3");
BENCHMARK(BM_IsolateCycle_Skin100_K1207i)->Name("BM_IsolateCycle/Skin100/K1207i");
BENCHMARK(BM_IsolateMotion_JointTorque_K1207i)->Name("BM_IsolateMotion/JointTorque/K1207i");
BENCHMARK(BM_IsolateMotion_SixAxis_Lwa3)->Name("BM_IsolateMotion/SixAxis/Lwa3");

BENCHMARK_MAIN();
