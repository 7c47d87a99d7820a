// Chain kernels, forcesense against orocos KDL in one binary (issue 3): state update, forward
// kinematics, flange Jacobian, gravity torques, recursive Newton-Euler, J^T w and the mass
// matrix (forcesense's composite-rigid-body algorithm, KDL's ChainDynParam::JntToMass), per
// robot; and, for the growth with the number of links, Update, Jacobian, Gravity, RNEA and
// MassMatrix on synthetic robots of 6, 12, 24 and 48 revolute links (support/synthetic_robots.hpp,
// BM_<Kernel>/<library>/synthetic<n>). The 24- and 48-link sets are built only with
// -DFORCESENSE_BENCH_LONG_CHAINS=ON: fully unrolled, they cost minutes of compile time.
//
// Names: BM_<Kernel>/<library>/<robot>, e.g. BM_Gravity/forcesense/franka_panda and
// BM_Gravity/kdl/franka_panda. Each forcesense kernel starts from q and includes the
// ChainState::update it needs, as KDL's solvers do; BM_<Kernel>Cached/forcesense/<robot> reads an
// already updated state. KDL's "Update" twin is ChainFkSolverPos_recursive filling every segment
// frame, the closest KDL has to a state update.
//
// Fairness: every iteration takes the next of 1024 precomputed random configurations (joint
// limits of the robot; random velocities and accelerations for RNEA), outputs go through
// benchmark::DoNotOptimize, nothing allocates inside the timing loops (KDL solvers, joint arrays,
// Jacobians and frame vectors are built beforehand), and KDL gets its fastest chain: one segment
// per joint with RotZ joints (support/kdl_reference.hpp, KdlLayout::compact), no extra fixed
// segments. Both sides use the robot's documented gravity and the same payload (2 kg, CoG 5 cm
// along the tool z axis). This target is built without -march=native (KDL is baseline x86-64).
//
// With urdfdom, the Panda generated from its URDF (axis rows, robot name franka_panda_urdf) runs
// next to the D-H Panda: same arm, same masses, same samples (the limits differ slightly: the
// URDF's hard limits instead of the D-H description's).
//
// Run: forcesense_bench_chain --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cstddef>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/mass_matrix.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>

#include <benchmark/benchmark.h>

#if FORCESENSE_HAVE_URDF_PANDA
#include <urdf_franka_panda.hpp>  // generated from tests/data/urdf/franka_panda.urdf
#endif

#include "../tests/support/chain_samples.hpp"
#include "../tests/support/synthetic_robots.hpp"
#if FORCESENSE_HAVE_KDL
#include "../tests/support/kdl_reference.hpp"
#endif

namespace {

namespace fs = forcesense;
namespace ft = forcesense::test;

constexpr std::size_t samples = 1024;      // configurations cycled through by every benchmark
constexpr std::size_t cached_states = 64;  // updated states for the *Cached runs (fit in L2)

#if FORCESENSE_HAVE_KDL
/// KDL's solvers and preallocated inputs and outputs for one chain.
struct KdlWorkload {
  KdlWorkload(ft::KdlModel m, const fs::Vector3& g)
      : model(std::move(m)),
        fk(model.chain),
        jac(model.chain),
        dyn(model.chain, ft::to_kdl(g)),
        rne(model.chain, ft::to_kdl(g)),
        frames(model.chain.getNrOfSegments()),
        J(model.chain.getNrOfJoints()),
        H(static_cast<int>(model.chain.getNrOfJoints())),
        tau(model.chain.getNrOfJoints()),
        f_ext(model.chain.getNrOfSegments(), KDL::Wrench::Zero()) {}

  KdlWorkload(const KdlWorkload&) = delete;
  KdlWorkload& operator=(const KdlWorkload&) = delete;
  KdlWorkload(KdlWorkload&&) = delete;
  KdlWorkload& operator=(KdlWorkload&&) = delete;
  ~KdlWorkload() = default;

  ft::KdlModel model;  // the solvers keep references to model.chain
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
  std::vector<KDL::JntArray> q, qd, qdd;
  std::vector<KDL::Frame> frames;
  KDL::Frame T;
  KDL::Jacobian J;
  KDL::JntSpaceInertiaMatrix H;
  KDL::JntArray tau;
  KDL::Wrenches f_ext;
  Eigen::Matrix<double, 6, 1> w;  // [f; n] at the flange origin, base frame
};
#endif

/// Inputs and outputs of one robot's benchmarks, shared by all of them.
template <class Robot>
struct Workload {
  using Arm = fs::Chain<Robot>;
  using State = fs::ChainState<Arm>;
  using JointVector = typename Arm::JointVector;

  Workload() {
    std::mt19937 rng(20261212);
    for (std::size_t i = 0; i < samples; ++i) {
      q.push_back(ft::random_joint_positions<Arm>(rng));
      qd.push_back(ft::random_joint_vector<Arm>(rng, 2.0));
      qdd.push_back(ft::random_joint_vector<Arm>(rng, 10.0));
    }
    for (std::size_t i = 0; i < cached_states; ++i) {
      cached.emplace_back(chain);
      if (!cached.back().update(q[i])) {
        throw std::runtime_error("benchmark setup: non-finite joint sample");
      }
    }
#if FORCESENSE_HAVE_KDL
    kdl = std::make_unique<KdlWorkload>(ft::make_kdl_model(chain, payload, ft::KdlLayout::compact),
                                        g);
    for (std::size_t i = 0; i < samples; ++i) {
      kdl->q.push_back(ft::to_kdl_joints(q[i]));
      kdl->qd.push_back(ft::to_kdl_joints(qd[i]));
      kdl->qdd.push_back(ft::to_kdl_joints(qdd[i]));
    }
    kdl->w = wrench.to_vector_fn();
#endif
  }

  Arm chain{};
  fs::Vector3 g = Arm::gravity_base();
  fs::Payload payload{2.0, fs::Vector3(0.0, 0.0, 0.05)};
  fs::Wrench wrench{fs::Vector3(10.0, -20.0, 30.0), fs::Vector3(1.0, 2.0, -3.0)};  // N, N m
  std::vector<JointVector> q, qd, qdd;
  std::vector<State> cached;
  State state{chain};
  fs::Isometry3 T = fs::Isometry3::Identity();
  typename Arm::Jacobian J = Arm::Jacobian::Zero();
  fs::MassMatrix<Arm> M = fs::MassMatrix<Arm>::Zero();
  JointVector tau = JointVector::Zero();
#if FORCESENSE_HAVE_KDL
  std::unique_ptr<KdlWorkload> kdl;
#endif
};

// ---- forcesense kernels: each reads an updated state ------------------------------------------

struct UpdateOnly {
  template <class W>
  static void run(const typename W::State& s, W&, std::size_t) {
    benchmark::DoNotOptimize(s);
  }
};

struct FkKernel {
  template <class W>
  static void run(const typename W::State& s, W& w, std::size_t) {
    w.T = fs::forward_kinematics(s, W::Arm::flange);
    benchmark::DoNotOptimize(w.T);
  }
};

struct JacobianKernel {
  template <class W>
  static void run(const typename W::State& s, W& w, std::size_t) {
    const bool ok = fs::jacobian(s, W::Arm::flange, fs::Vector3::Zero(), w.J);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(w.J);
  }
};

struct GravityKernel {
  template <class W>
  static void run(const typename W::State& s, W& w, std::size_t) {
    const bool ok = fs::gravity_torques(s, w.g, w.payload, w.tau);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(w.tau);
  }
};

struct RneaKernel {
  template <class W>
  static void run(const typename W::State& s, W& w, std::size_t i) {
    const bool ok = fs::inverse_dynamics(s, w.qd[i], w.qdd[i], w.g, w.payload, w.tau);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(w.tau);
  }
};

struct MassMatrixKernel {
  template <class W>
  static void run(const typename W::State& s, W& w, std::size_t) {
    const bool ok = fs::mass_matrix(s, w.payload, w.M);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(w.M);
  }
};

struct JtFKernel {
  template <class W>
  static void run(const typename W::State& s, W& w, std::size_t) {
    const bool ok =
        fs::joint_torques_from_wrench(s, W::Arm::flange, fs::Vector3::Zero(), w.wrench, w.tau);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(w.tau);
  }
};

template <class Kernel, class W>
void forcesense_from_q(benchmark::State& bench, W& w) {
  std::size_t i = 0;
  for (auto _ : bench) {
    const bool ok = w.state.update(w.q[i]);
    benchmark::DoNotOptimize(ok);
    Kernel::run(w.state, w, i);
    i = (i + 1) % samples;
  }
}

template <class Kernel, class W>
void forcesense_cached(benchmark::State& bench, W& w) {
  std::size_t i = 0;
  for (auto _ : bench) {
    Kernel::run(w.cached[i % cached_states], w, i);
    i = (i + 1) % samples;
  }
}

// ---- KDL twins -----------------------------------------------------------------------------

#if FORCESENSE_HAVE_KDL
struct KdlUpdate {
  static void run(KdlWorkload& k, std::size_t i) {
    k.fk.JntToCart(k.q[i], k.frames);
    benchmark::DoNotOptimize(k.frames.data());
    benchmark::ClobberMemory();
  }
};

struct KdlFk {
  static void run(KdlWorkload& k, std::size_t i) {
    k.fk.JntToCart(k.q[i], k.T);
    benchmark::DoNotOptimize(k.T);
  }
};

struct KdlJacobian {
  static void run(KdlWorkload& k, std::size_t i) {
    k.jac.JntToJac(k.q[i], k.J);
    benchmark::DoNotOptimize(k.J.data.data());
    benchmark::ClobberMemory();
  }
};

struct KdlGravity {
  static void run(KdlWorkload& k, std::size_t i) {
    k.dyn.JntToGravity(k.q[i], k.tau);
    benchmark::DoNotOptimize(k.tau.data.data());
    benchmark::ClobberMemory();
  }
};

struct KdlRnea {
  static void run(KdlWorkload& k, std::size_t i) {
    k.rne.CartToJnt(k.q[i], k.qd[i], k.qdd[i], k.f_ext, k.tau);
    benchmark::DoNotOptimize(k.tau.data.data());
    benchmark::ClobberMemory();
  }
};

struct KdlMassMatrix {
  static void run(KdlWorkload& k, std::size_t i) {
    k.dyn.JntToMass(k.q[i], k.H);
    benchmark::DoNotOptimize(k.H.data.data());
    benchmark::ClobberMemory();
  }
};

struct KdlJtF {
  static void run(KdlWorkload& k, std::size_t i) {
    k.jac.JntToJac(k.q[i], k.J);
    k.tau.data.noalias() = k.J.data.transpose() * k.w;
    benchmark::DoNotOptimize(k.tau.data.data());
    benchmark::ClobberMemory();
  }
};

template <class Kernel>
void kdl_from_q(benchmark::State& bench, KdlWorkload& k) {
  std::size_t i = 0;
  for (auto _ : bench) {
    Kernel::run(k, i);
    i = (i + 1) % samples;
  }
}
#else
struct KdlUpdate {};

using KdlFk = KdlUpdate;
using KdlJacobian = KdlUpdate;
using KdlGravity = KdlUpdate;
using KdlRnea = KdlUpdate;
using KdlJtF = KdlUpdate;
using KdlMassMatrix = KdlUpdate;
#endif

// ---- registration: one generic piece for every robot -----------------------------------------

/// Registers BM_<name>/forcesense, BM_<name>Cached/forcesense (except for Update) and, with KDL,
/// BM_<name>/kdl for one robot.
template <class Kernel, class KdlKernel, class W>
void register_kernel(const std::string& name,
                     const std::shared_ptr<W>& w,
                     const std::string& robot,
                     bool cached) {
  benchmark::RegisterBenchmark(
      ("BM_" + name + "/forcesense/" + robot).c_str(),
      [w](benchmark::State& bench) { forcesense_from_q<Kernel>(bench, *w); });
  if (cached) {
    benchmark::RegisterBenchmark(
        ("BM_" + name + "Cached/forcesense/" + robot).c_str(),
        [w](benchmark::State& bench) { forcesense_cached<Kernel>(bench, *w); });
  }
#if FORCESENSE_HAVE_KDL
  benchmark::RegisterBenchmark(
      ("BM_" + name + "/kdl/" + robot).c_str(),
      [w](benchmark::State& bench) { kdl_from_q<KdlKernel>(bench, *w->kdl); });
#endif
}

template <class Robot>
void register_robot() {
  const auto w = std::make_shared<Workload<Robot>>();
  const std::string robot(Robot::name);
  register_kernel<UpdateOnly, KdlUpdate>("Update", w, robot, false);
  register_kernel<FkKernel, KdlFk>("FK", w, robot, true);
  register_kernel<JacobianKernel, KdlJacobian>("Jacobian", w, robot, true);
  register_kernel<GravityKernel, KdlGravity>("Gravity", w, robot, true);
  register_kernel<RneaKernel, KdlRnea>("RNEA", w, robot, true);
  register_kernel<JtFKernel, KdlJtF>("JtF", w, robot, true);
  register_kernel<MassMatrixKernel, KdlMassMatrix>("MassMatrix", w, robot, true);
}

/// The scaling set on a synthetic robot: the kernels the observer and detectors use.
template <std::size_t N>
void register_synthetic() {
  using Robot = ft::SyntheticRobot<N>;
  const auto w = std::make_shared<Workload<Robot>>();
  const std::string robot(Robot::name);
  register_kernel<UpdateOnly, KdlUpdate>("Update", w, robot, false);
  register_kernel<JacobianKernel, KdlJacobian>("Jacobian", w, robot, false);
  register_kernel<GravityKernel, KdlGravity>("Gravity", w, robot, false);
  register_kernel<RneaKernel, KdlRnea>("RNEA", w, robot, false);
  register_kernel<MassMatrixKernel, KdlMassMatrix>("MassMatrix", w, robot, false);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  register_robot<fs::robots::RrcK1207i>();
  register_robot<fs::robots::SchunkLwa3>();
  register_robot<fs::robots::FrankaPanda>();
  register_synthetic<6>();
  register_synthetic<12>();
#if defined(FORCESENSE_BENCH_LONG_CHAINS)
  register_synthetic<24>();
  register_synthetic<48>();
#endif
#if FORCESENSE_HAVE_URDF_PANDA
  register_robot<fs::urdf_bench::FrankaPandaUrdf>();  // the same arm as axis rows from its URDF
#endif
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
