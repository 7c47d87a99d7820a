// The wrench at a known tool point from the Panda's joint torques, forcesense against orocos KDL
// with Eigen in one binary.
//
// BM_WrenchEstimate/forcesense/franka_panda: ChainState::update of the cycle's joint vector,
// isolate() (sample check, gravity torques, subtraction), estimate_wrench() (Jacobian of the
// point, weighted normal matrix, fixed-size LDL^T, inverse for the covariance, condition number).
// BM_WrenchEstimate/kdl/franka_panda: the same computation with KDL's solvers and Eigen's LLT:
// ChainFkSolverPos_recursive (tool pose, for the point), ChainJntToJacSolver and
// Jacobian::changeRefPoint (Jacobian of the point), ChainDynParam::JntToGravity, the residual, the
// weighted normal matrix J W J^T (fixed-size 6x6), Eigen::LLT, the solve and the inverse for the
// covariance. KDL gets its fastest chain (support/kdl_reference.hpp, KdlLayout::compact), nothing
// allocates inside the timing loops, every iteration takes the next of 1024 random configurations
// (joint limits), results go through benchmark::DoNotOptimize. Built without -march=native.
//
// Run: forcesense_bench_wrench_estimate_bench --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <cstddef>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/wrench_estimate.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>

#include <benchmark/benchmark.h>

#include "../tests/support/chain_samples.hpp"
#if FORCESENSE_HAVE_KDL
#include "../tests/support/kdl_reference.hpp"
#endif

namespace {

namespace fs = forcesense;
namespace ft = forcesense::test;

using Panda = fs::Chain<fs::robots::FrankaPanda>;
using Sensors = fs::JointTorqueSensors<Panda>;
constexpr std::size_t kSamples = 1024;

struct Workload {
  Workload() {
    std::mt19937 rng(20261215);
    fs::ChainState<Panda> s(chain);
    const fs::Wrench w{fs::Vector3(5.0, -10.0, 15.0), fs::Vector3(0.5, 1.0, -0.5)};
    for (std::size_t i = 0; i < kSamples; ++i) {
      q.push_back(ft::random_joint_positions<Panda>(rng));
      (void)s.update(q.back());
      Panda::JointVector tau;
      (void)fs::joint_torques_from_wrench(s, Panda::tool, p, w, tau);
      Sensors::Sample smp;
      smp.value = sensors.internal(s, payload) - tau;
      smp.stamp = 0.001 * static_cast<double>(i);
      samples.push_back(smp);
    }
    options.part = fs::WrenchPart::wrench;
  }

  Panda chain{};
  Sensors sensors{};
  fs::Payload payload{};
  fs::Vector3 p{0.0, 0.0, 0.1};  // tool point [m]
  Panda::JointVector noise_sd = Panda::JointVector::Constant(0.1);
  Panda::JointVector bias = Panda::JointVector::Zero();
  fs::WrenchEstimateOptions options{};
  std::vector<Panda::JointVector> q;
  std::vector<Sensors::Sample> samples;
};

const Workload& workload() {
  static const Workload w;
  return w;
}

void BM_WrenchEstimate_forcesense(benchmark::State& bench) {
  const Workload& w = workload();
  fs::ChainState<Panda> s(w.chain);
  std::size_t i = 0;
  for (auto _ : bench) {
    const bool ok = s.update(w.q[i]);
    benchmark::DoNotOptimize(ok);
    const auto r = fs::isolate(w.sensors, s, w.samples[i], w.payload, w.bias);
    const fs::WrenchEstimate e =
        fs::estimate_wrench(w.sensors, s, r, Panda::tool, w.p, w.noise_sd, w.options);
    benchmark::DoNotOptimize(e);
    i = (i + 1) % kSamples;
  }
}

// Breakdown of the forcesense cycle: update and isolation alone, then with the map of the point.
void BM_WrenchEstimateIsolate_forcesense(benchmark::State& bench) {
  const Workload& w = workload();
  fs::ChainState<Panda> s(w.chain);
  std::size_t i = 0;
  for (auto _ : bench) {
    const bool ok = s.update(w.q[i]);
    benchmark::DoNotOptimize(ok);
    const auto r = fs::isolate(w.sensors, s, w.samples[i], w.payload, w.bias);
    benchmark::DoNotOptimize(r);
    i = (i + 1) % kSamples;
  }
}

void BM_WrenchEstimateMap_forcesense(benchmark::State& bench) {
  const Workload& w = workload();
  fs::ChainState<Panda> s(w.chain);
  std::size_t i = 0;
  for (auto _ : bench) {
    const bool ok = s.update(w.q[i]);
    benchmark::DoNotOptimize(ok);
    const auto r = fs::isolate(w.sensors, s, w.samples[i], w.payload, w.bias);
    benchmark::DoNotOptimize(r);
    const auto M = w.sensors.wrench_map(s, Panda::tool, w.p);
    benchmark::DoNotOptimize(M);
    i = (i + 1) % kSamples;
  }
}

#if FORCESENSE_HAVE_KDL
struct KdlWorkload {
  KdlWorkload()
      : model(ft::make_kdl_model(workload().chain, workload().payload, ft::KdlLayout::compact)),
        fk(model.chain),
        jac(model.chain),
        dyn(model.chain, ft::to_kdl(Panda::gravity_base())),
        J(model.chain.getNrOfJoints()),
        g(model.chain.getNrOfJoints()) {
    for (const auto& qi : workload().q) {
      q.push_back(ft::to_kdl_joints(qi));
    }
    const Panda::JointVector sd = workload().noise_sd;
    weight = sd.cwiseInverse().cwiseAbs2();
  }

  KdlWorkload(const KdlWorkload&) = delete;
  KdlWorkload& operator=(const KdlWorkload&) = delete;
  KdlWorkload(KdlWorkload&&) = delete;
  KdlWorkload& operator=(KdlWorkload&&) = delete;
  ~KdlWorkload() = default;

  ft::KdlModel model;  // the solvers keep references to model.chain
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainDynParam dyn;
  std::vector<KDL::JntArray> q;
  KDL::Frame T;
  KDL::Jacobian J;
  KDL::JntArray g;
  Panda::JointVector weight;
};

void BM_WrenchEstimate_kdl(benchmark::State& bench) {
  const Workload& w = workload();
  static KdlWorkload k;
  std::size_t i = 0;
  for (auto _ : bench) {
    k.fk.JntToCart(k.q[i], k.T);
    k.jac.JntToJac(k.q[i], k.J);
    k.J.changeRefPoint(k.T.M * ft::to_kdl(w.p));
    k.dyn.JntToGravity(k.q[i], k.g);
    const Panda::JointVector r = w.samples[i].value - w.bias - k.g.data;
    const Eigen::Matrix<double, 6, Panda::dof> Jf = k.J.data;
    const Eigen::Matrix<double, 6, Panda::dof> JW = Jf * k.weight.asDiagonal();
    const fs::Matrix6 G = JW * Jf.transpose();
    const fs::Vector6 b = -(JW * r);
    const Eigen::LLT<fs::Matrix6> llt(G);
    const fs::Vector6 x = llt.solve(b);
    const fs::Matrix6 cov = llt.solve(fs::Matrix6::Identity());
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(cov);
    i = (i + 1) % kSamples;
  }
}
#endif

}  // namespace

BENCHMARK(BM_WrenchEstimate_forcesense)->Name("BM_WrenchEstimate/forcesense/franka_panda");
BENCHMARK(BM_WrenchEstimateIsolate_forcesense)
    ->Name("BM_WrenchEstimateParts/update_isolate/forcesense/franka_panda");
BENCHMARK(BM_WrenchEstimateMap_forcesense)
    ->Name("BM_WrenchEstimateParts/update_isolate_map/forcesense/franka_panda");
#if FORCESENSE_HAVE_KDL
BENCHMARK(BM_WrenchEstimate_kdl)->Name("BM_WrenchEstimate/kdl/franka_panda");
#endif

BENCHMARK_MAIN();
