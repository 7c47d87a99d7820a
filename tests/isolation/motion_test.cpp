// The in-motion isolate() and the policies' internal(state, motion, payload), checked against
// orocos KDL's recursive Newton-Euler solver on augmented chains: the payload (and, for the
// wrist, the tool load) as extra rigid bodies with inertia, and for the wrist six virtual joints
// (three prismatic, three revolute, at zero displacement) at the sensor frame, whose torques are
// the force and moment the chain transmits across the sensor. RRC K1207i, Franka Panda and
// Schunk LWA3 at random q, qd, qdd; JointFriction by its closed form; every fault path.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/motion.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>
#include <forcesense/sensors/contact_skin.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>
#include <forcesense/sensors/six_axis.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

using forcesense::test::inf;
using forcesense::test::kNaN;

template <class S, class State>
concept IsolatesInMotion = requires(const S& s,
                                    const State& state,
                                    const fs::Motion<State::dof>& motion,
                                    const typename S::Sample& sample,
                                    const fs::Payload& payload,
                                    const typename S::Measurement& bias) {
  fs::isolate(s, state, motion, sample, payload, bias);
};

template <class S, class State>
concept IsolatesWithFriction = requires(const S& s,
                                        const State& state,
                                        const fs::Motion<State::dof>& motion,
                                        const typename S::Sample& sample,
                                        const fs::Payload& payload,
                                        const typename S::Measurement& bias,
                                        const fs::JointFriction<State::dof>& friction) {
  fs::isolate(s, state, motion, sample, payload, bias, friction);
};

}  // namespace

static_assert(fs::ModelsMotion<ft::K1207iJoints, ft::K1207iState>);
static_assert(fs::ModelsMotion<ft::Lwa3Wrist, ft::Lwa3State>);
static_assert(!fs::ModelsMotion<ft::K1207iSkin, ft::K1207iState>,
              "the skin does not model motion, so the in-motion isolate() must not compile for it");
static_assert(IsolatesInMotion<ft::K1207iJoints, ft::K1207iState>);
static_assert(IsolatesInMotion<ft::Lwa3Wrist, ft::Lwa3State>);
static_assert(!IsolatesInMotion<ft::K1207iSkin, ft::K1207iState>);
static_assert(IsolatesWithFriction<ft::K1207iJoints, ft::K1207iState>);
static_assert(!IsolatesWithFriction<ft::Lwa3Wrist, ft::Lwa3State>,
              "joint friction is for joint torque sensors only");
static_assert(!IsolatesWithFriction<ft::K1207iSkin, ft::K1207iState>);

#if FORCESENSE_HAVE_KDL
#include "support/kdl_reference.hpp"

namespace {

using Panda = fs::Chain<fs::robots::FrankaPanda>;
constexpr int configurations = 200;

/// |x - x_ref| relative to max(|x_ref|, 1).
template <class A, class B>
double relative_error(const A& x, const B& x_ref) {
  return (x - x_ref).norm() / std::max(x_ref.norm(), 1.0);
}

template <class Rng>
fs::Matrix3 random_inertia(Rng& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  fs::Matrix3 A;
  for (int i = 0; i < 9; ++i) {
    A.data()[i] = u(rng);
  }
  return scale * (A * A.transpose() + 0.1 * fs::Matrix3::Identity());
}

template <class Rng>
fs::Payload random_payload(Rng& rng) {
  fs::Payload p;
  p.mass = std::uniform_real_distribution<double>(0.2, 3.0)(rng);
  p.cog_tool = ft::random_vec3(rng, 0.1);
  p.inertia_cog = random_inertia(rng, 0.01);
  return p;
}

template <class ChainT, class Rng>
fs::Motion<ChainT::dof> random_motion(Rng& rng) {
  return {ft::random_vector<ChainT>(rng, 2.0), ft::random_vector<ChainT>(rng, 5.0)};
}

/// A chain with a tool 0.1 m out and turned, so that the tool and flange frames differ.
template <class ChainT>
ChainT arm_with_tool() {
  ChainT arm;
  arm.T_flange_tool.translate(fs::Vector3(0.01, -0.02, 0.1));
  arm.T_flange_tool.rotate(Eigen::AngleAxisd(0.4, fs::Vector3(1.0, 2.0, 0.5).normalized()));
  return arm;
}

/// KDL's wrist reading: the split-layout KDL chain up to the sensor's mounting body, the sensor
/// frame, six virtual joints (TransX, TransY, TransZ, RotX, RotY, RotZ) at the sensor origin
/// whose last segment carries the tool load, back to the mounting body, the rest of the chain and
/// the payload as a rigid body at the tool frame. The virtual joints' torques at zero
/// displacement, velocity and acceleration are the force and moment the upstream side transmits
/// to the downstream side, in sensor axes about the sensor origin; the sensor reads their
/// negative (what the downstream side exerts on it).
template <class ChainT>
class KdlWrist {
 public:
  static constexpr int dof = ChainT::dof;
  static constexpr int virtual_joints = 6;

  KdlWrist(const ChainT& arm,
           const fs::SixAxisWrist<ChainT>& wrist,
           const fs::Payload& payload,
           const fs::Vector3& g_base)
      : before_(std::min(wrist.mount_body(), dof)) {
    const ft::KdlModel base = ft::make_kdl_model(arm, fs::Payload{}, ft::KdlLayout::split);
    const auto split =
        static_cast<unsigned>(base.segments[static_cast<std::size_t>(wrist.mount_body())]);
    const KDL::Joint fixed(KDL::Joint::Fixed);
    for (unsigned i = 0; i < split; ++i) {
      chain_.addSegment(base.chain.getSegment(i));
    }
    chain_.addSegment(KDL::Segment(fixed, ft::to_kdl(wrist.T_body_sensor())));
    const KDL::Joint::JointType axes[virtual_joints] = {KDL::Joint::TransX, KDL::Joint::TransY,
                                                        KDL::Joint::TransZ, KDL::Joint::RotX,
                                                        KDL::Joint::RotY,   KDL::Joint::RotZ};
    for (int i = 0; i < virtual_joints; ++i) {
      KDL::RigidBodyInertia inertia = KDL::RigidBodyInertia::Zero();
      if (i == virtual_joints - 1) {
        const fs::ToolLoad& t = wrist.tool();
        const fs::Matrix3& I = t.inertia_cog;
        inertia = KDL::RigidBodyInertia(
            t.mass, ft::to_kdl(t.cog_sensor),
            KDL::RotationalInertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)));
      }
      chain_.addSegment(KDL::Segment(KDL::Joint(axes[i]), KDL::Frame::Identity(), inertia));
    }
    chain_.addSegment(KDL::Segment(fixed, ft::to_kdl(wrist.T_body_sensor().inverse())));
    for (unsigned i = split; i < base.chain.getNrOfSegments(); ++i) {
      chain_.addSegment(base.chain.getSegment(i));
    }
    const fs::Matrix3& I = payload.inertia_cog;
    chain_.addSegment(KDL::Segment(
        fixed, KDL::Frame::Identity(),
        KDL::RigidBodyInertia(
            payload.mass, ft::to_kdl(payload.cog_tool),
            KDL::RotationalInertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)))));
    g_ = ft::to_kdl(g_base);
  }

  fs::Vector6 reading(const typename ChainT::JointVector& q,
                      const typename ChainT::JointVector& qd,
                      const typename ChainT::JointVector& qdd) const {
    const unsigned nj = chain_.getNrOfJoints();
    KDL::JntArray kq(nj);
    KDL::JntArray kqd(nj);
    KDL::JntArray kqdd(nj);
    for (int i = 0; i < dof; ++i) {
      const auto j = static_cast<unsigned>(i < before_ ? i : i + virtual_joints);
      kq(j) = q(i);
      kqd(j) = qd(i);
      kqdd(j) = qdd(i);
    }
    KDL::ChainIdSolver_RNE rne(chain_, g_);
    KDL::Wrenches f_ext(chain_.getNrOfSegments(), KDL::Wrench::Zero());
    KDL::JntArray tau(nj);
    REQUIRE(rne.CartToJnt(kq, kqd, kqdd, f_ext, tau) >= 0);
    fs::Vector6 out;
    for (int i = 0; i < virtual_joints; ++i) {
      out(i) = -tau(static_cast<unsigned>(before_ + i));
    }
    return out;
  }

 private:
  KDL::Chain chain_;
  KDL::Vector g_;
  int before_;
};

/// Joint torques: internal(state, motion, payload) against KDL's RNEA of the chain with the
/// payload as an extra rigid body; also the in-motion isolate() of a sample built from KDL's
/// torques, a contact and a bias.
template <class ChainT>
void check_joint_torques(unsigned seed) {
  std::mt19937 rng(seed);
  const ChainT arm = arm_with_tool<ChainT>();
  const fs::JointTorqueSensors<ChainT> sensors;
  fs::ChainState<ChainT> state(arm);
  double worst = 0.0;
  double worst_isolated = 0.0;
  for (int c = 0; c < configurations; ++c) {
    const fs::Payload payload = random_payload(rng);
    ft::KdlReference<ChainT> kdl(arm, arm.gravity_base(), payload);
    const auto q = ft::random_q<ChainT>(rng);
    const auto motion = random_motion<ChainT>(rng);
    REQUIRE(state.update(q));
    const auto ref = kdl.inverse_dynamics(q, motion.qd, motion.qdd);
    const auto tau = sensors.internal(state, motion, payload);
    worst = std::max(worst, relative_error(tau, ref));

    const fs::Vector3 f = ft::random_vec3(rng, 20.0);
    const fs::Vector3 p = ft::random_vec3(rng, 0.05);
    const typename ChainT::JointVector bias = ft::random_vector<ChainT>(rng, 0.5);
    const typename ChainT::JointVector contact =
        -kdl.jacobian(q, ChainT::dof, p).template topRows<3>().transpose() * f;
    typename fs::JointTorqueSensors<ChainT>::Sample sample;
    sample.value = ref + contact + bias;
    const auto ext = fs::isolate(sensors, state, motion, sample, payload, bias);
    REQUIRE(ext.ok());
    worst_isolated = std::max(worst_isolated, relative_error(ext.value, contact));
  }
  INFO("worst relative error of internal() " << worst << ", of isolate() " << worst_isolated);
  CHECK(worst < 1e-9);
  CHECK(worst_isolated < 1e-9);
}

/// Wrist: internal(state, motion, payload) against the wrench KDL's RNEA of the augmented chain
/// transmits across the sensor; at rest, also against the quasi-static internal().
template <class ChainT>
void check_wrist(int mount_body, unsigned seed) {
  std::mt19937 rng(seed);
  const ChainT arm = arm_with_tool<ChainT>();
  fs::ChainState<ChainT> state(arm);
  double worst = 0.0;
  double worst_rest = 0.0;
  double worst_isolated = 0.0;
  double largest_motion_part = 0.0;
  for (int c = 0; c < configurations / 4; ++c) {
    fs::ToolLoad tool;
    tool.mass = std::uniform_real_distribution<double>(0.3, 2.0)(rng);
    tool.cog_sensor = ft::random_vec3(rng, 0.08);
    tool.inertia_cog = random_inertia(rng, 0.005);
    const fs::SixAxisRange unbounded{{inf, inf, inf, inf, inf, inf}};  // no saturation here
    const auto wrist =
        fs::SixAxisWrist<ChainT>::make(mount_body, ft::random_pose(rng, 0.05), unbounded, tool);
    REQUIRE(wrist.has_value());
    const fs::Payload payload = random_payload(rng);
    const KdlWrist<ChainT> kdl(arm, *wrist, payload, arm.gravity_base());
    for (int k = 0; k < 4; ++k) {
      const auto q = ft::random_q<ChainT>(rng);
      const auto motion = random_motion<ChainT>(rng);
      REQUIRE(state.update(q));
      const fs::Vector6 ref = kdl.reading(q, motion.qd, motion.qdd);
      const fs::Vector6 got = wrist->internal(state, motion, payload);
      worst = std::max(worst, relative_error(got, ref));
      const fs::Vector6 rest = wrist->internal(state, payload);
      const typename ChainT::JointVector zero = ChainT::JointVector::Zero();
      worst_rest = std::max(worst_rest, relative_error(rest, kdl.reading(q, zero, zero)));
      largest_motion_part = std::max(largest_motion_part, (ref - rest).norm());

      const fs::Vector6 bias = fs::Vector6::Constant(0.3);
      typename fs::SixAxisWrist<ChainT>::Sample sample;
      const fs::Vector3 f = ft::random_vec3(rng, 20.0);
      const fs::Vector3 p = ft::random_vec3(rng, 0.05);
      const fs::Vector6 contact = wrist->contact_map(state, ChainT::tool, p) * f;
      sample.value = ref + contact + bias;
      const auto ext = fs::isolate(*wrist, state, motion, sample, payload, bias);
      REQUIRE(ext.ok());
      worst_isolated = std::max(worst_isolated, relative_error(ext.value, contact));
    }
  }
  INFO("mount body " << mount_body << ": worst relative error " << worst << ", at rest "
                     << worst_rest << ", isolate " << worst_isolated
                     << ", largest motion part [N, N m] " << largest_motion_part);
  CHECK(worst < 1e-9);
  CHECK(worst_rest < 1e-9);
  CHECK(worst_isolated < 1e-9);
  CHECK(largest_motion_part > 1.0);  // the motion terms are not negligible in this test
}

}  // namespace

TEST_CASE("Joint torque internal() in motion equals KDL's RNEA with the payload as a rigid body",
          "[isolation][motion][kdl]") {
  SECTION("RRC K1207i") {
    check_joint_torques<ft::K1207i>(11U);
  }
  SECTION("Franka Panda") {
    check_joint_torques<Panda>(12U);
  }
  SECTION("Schunk LWA3") {
    check_joint_torques<ft::Lwa3>(13U);
  }
}

TEST_CASE("Wrist internal() in motion equals the wrench KDL's RNEA transmits across the sensor",
          "[isolation][motion][kdl]") {
  SECTION("RRC K1207i, sensor on the flange") {
    check_wrist<ft::K1207i>(ft::K1207i::flange, 21U);
  }
  SECTION("Franka Panda, sensor on the flange") {
    check_wrist<Panda>(Panda::flange, 22U);
  }
  SECTION("Schunk LWA3, sensor on the flange") {
    check_wrist<ft::Lwa3>(ft::Lwa3::flange, 23U);
  }
  SECTION("Franka Panda, sensor on link 5 with links downstream") {
    check_wrist<Panda>(5, 24U);
  }
  SECTION("Schunk LWA3, sensor on link 7") {
    check_wrist<ft::Lwa3>(7, 25U);
  }
  SECTION("RRC K1207i, sensor on the base") {
    check_wrist<ft::K1207i>(0, 26U);
  }
}

TEST_CASE(
    "In-motion isolate() with friction removes the friction torque, and at rest equals the "
    "quasi-static isolate()",
    "[isolation][motion][friction]") {
  std::mt19937 rng(31U);
  const ft::K1207iJoints joints;  // unbounded range: no saturation here
  const ft::K1207i arm = arm_with_tool<ft::K1207i>();
  ft::K1207iState state(arm);
  fs::JointFriction<7> fr;
  fr.coulomb = ft::random_vector<ft::K1207i>(rng, 3.0).cwiseAbs();
  fr.viscous = ft::random_vector<ft::K1207i>(rng, 2.0).cwiseAbs();
  fr.v_smooth.setConstant(0.05);
  for (int c = 0; c < 50; ++c) {
    const fs::Payload payload = random_payload(rng);
    ft::KdlReference<ft::K1207i> kdl(arm, arm.gravity_base(), payload);
    const auto q = ft::random_q<ft::K1207i>(rng);
    const auto motion = random_motion<ft::K1207i>(rng);
    REQUIRE(state.update(q));
    ft::K1207i::JointVector friction;
    for (int i = 0; i < 7; ++i) {
      friction(i) = fr.coulomb(i) * std::tanh(motion.qd(i) / 0.05) + fr.viscous(i) * motion.qd(i);
    }
    const ft::K1207i::JointVector bias = ft::random_vector<ft::K1207i>(rng, 0.5);
    const ft::K1207i::JointVector contact = ft::random_vector<ft::K1207i>(rng, 5.0);
    ft::K1207iJoints::Sample sample;
    sample.value = kdl.inverse_dynamics(q, motion.qd, motion.qdd) + friction + contact + bias;
    const auto ext = fs::isolate(joints, state, motion, sample, payload, bias, fr);
    REQUIRE(ext.ok());
    CHECK(relative_error(ext.value, contact) < 1e-9);
    // Without the friction model the friction torque stays in the result.
    const auto no_friction = fs::isolate(joints, state, motion, sample, payload, bias);
    REQUIRE(no_friction.ok());
    CHECK(relative_error(no_friction.value, contact + friction) < 1e-9);
    // At rest, the in-motion form equals the quasi-static one.
    const fs::Motion<7> rest{};
    const auto moving = fs::isolate(joints, state, rest, sample, payload, bias, fr);
    const auto still = fs::isolate(joints, state, sample, payload, bias);
    REQUIRE(moving.ok());
    REQUIRE(still.ok());
    CHECK(relative_error(moving.value, still.value) < 1e-12);
  }
}

#endif  // FORCESENSE_HAVE_KDL

TEST_CASE("JointFriction is Coulomb with a tanh sign plus viscous, by its closed form",
          "[isolation][motion][friction]") {
  fs::JointFriction<3> fr;
  fr.coulomb << 2.0, 0.5, 0.0;
  fr.viscous << 0.5, 0.0, 1.5;
  fr.v_smooth << 0.1, 0.02, 0.05;
  REQUIRE(fr.valid());
  const Eigen::Vector3d tau = fr.torque(Eigen::Vector3d(0.1, -0.04, 2.0));
  // 2 tanh(1) + 0.05, 0.5 tanh(-2), 3
  CHECK_THAT(tau(0), WithinAbs(1.5731883119115297, 1e-15));
  CHECK_THAT(tau(1), WithinAbs(-0.48201379003790845, 1e-15));
  CHECK_THAT(tau(2), WithinAbs(3.0, 1e-15));
  // Zero at rest, odd in the velocity, the full Coulomb level far from zero.
  CHECK(fr.torque(Eigen::Vector3d::Zero()).isZero(0.0));
  const Eigen::Vector3d v(0.013, -0.2, 0.7);
  CHECK((fr.torque(v) + fr.torque(-v)).isZero(1e-15));
  CHECK_THAT(fr.torque(Eigen::Vector3d(10.0, 0.0, 0.0))(0), WithinAbs(2.0 + 5.0, 1e-12));

  fs::JointFriction<3> bad = fr;
  bad.v_smooth(1) = 0.0;
  CHECK_FALSE(bad.valid());
  CHECK(bad.torque(v).array().isNaN().all());
  bad = fr;
  bad.coulomb(2) = kNaN;
  CHECK_FALSE(bad.valid());
  CHECK(fr.torque(Eigen::Vector3d(0.0, kNaN, 0.0)).array().isNaN().all());
}

TEST_CASE("In-motion isolate() fails safe on bad motion, payload inertia, friction or state",
          "[isolation][motion][failsafe]") {
  const auto joints = ft::k1207i_joints();
  const auto wrist = ft::lwa3_wrist();
  ft::K1207iState js;
  ft::Lwa3State ws(ft::lwa3_arm());
  REQUIRE(js.update(ft::K1207i::JointVector::Constant(0.3)));
  REQUIRE(ws.update(ft::Lwa3::JointVector::Constant(0.3)));
  const fs::Payload payload{1.0, fs::Vector3(0.0, 0.0, 0.05)};
  ft::K1207iJoints::Sample jsample;
  ft::Lwa3Wrist::Sample wsample;
  const ft::K1207i::JointVector jbias = ft::K1207i::JointVector::Zero();
  const fs::Vector6 wbias = fs::Vector6::Zero();
  const fs::JointFriction<7> fr;
  fs::Motion<7> jm;
  fs::Motion<ft::Lwa3::dof> wm;
  REQUIRE(fs::isolate(joints, js, jm, jsample, payload, jbias, fr).ok());
  REQUIRE(fs::isolate(wrist, ws, wm, wsample, payload, wbias).ok());

  const auto expect_invalid_input = [](const auto& r) {
    CHECK_FALSE(r.ok());
    CHECK(r.health.has(fs::HealthFlag::invalid_input));
    CHECK(r.value.array().isNaN().all());
  };
  SECTION("a non-finite velocity or acceleration") {
    jm.qd(3) = kNaN;
    wm.qdd(2) = std::numeric_limits<double>::infinity();
    expect_invalid_input(fs::isolate(joints, js, jm, jsample, payload, jbias, fr));
    expect_invalid_input(fs::isolate(joints, js, jm, jsample, payload, jbias));
    expect_invalid_input(fs::isolate(wrist, ws, wm, wsample, payload, wbias));
    CHECK(joints.internal(js, jm, payload).array().isNaN().all());
    CHECK(wrist.internal(ws, wm, payload).array().isNaN().all());
  }
  SECTION("a non-finite payload inertia") {
    fs::Payload p = payload;
    p.inertia_cog(1, 2) = kNaN;
    expect_invalid_input(fs::isolate(joints, js, jm, jsample, p, jbias, fr));
    expect_invalid_input(fs::isolate(wrist, ws, wm, wsample, p, wbias));
    CHECK(joints.internal(js, jm, p).array().isNaN().all());
    CHECK(wrist.internal(ws, wm, p).array().isNaN().all());
  }
  SECTION("an invalid friction model") {
    fs::JointFriction<7> bad;
    bad.v_smooth(6) = -1.0;
    expect_invalid_input(fs::isolate(joints, js, jm, jsample, payload, jbias, bad));
  }
  SECTION("an invalid state") {
    REQUIRE_FALSE(js.update(ft::K1207i::JointVector::Constant(kNaN)));
    REQUIRE_FALSE(ws.update(ft::Lwa3::JointVector::Constant(kNaN)));
    const auto j = fs::isolate(joints, js, jm, jsample, payload, jbias, fr);
    const auto w = fs::isolate(wrist, ws, wm, wsample, payload, wbias);
    CHECK(j.health.has(fs::HealthFlag::invalid_state));
    CHECK(w.health.has(fs::HealthFlag::invalid_state));
    CHECK(j.value.array().isNaN().all());
    CHECK(w.value.array().isNaN().all());
    CHECK(joints.internal(js, jm, payload).array().isNaN().all());
    CHECK(wrist.internal(ws, wm, payload).array().isNaN().all());
  }
  SECTION("a saturated sample") {
    jsample.value(0) = 1e4;
    const auto j = fs::isolate(joints, js, jm, jsample, payload, jbias, fr);
    CHECK(j.health.has(fs::HealthFlag::saturated));
    CHECK(j.value.array().isNaN().all());
  }
}

TEST_CASE("SixAxisWrist::make refuses a non-finite or asymmetric tool inertia",
          "[isolation][motion][failsafe]") {
  fs::ToolLoad tool{0.5, fs::Vector3(0.0, 0.0, 0.05)};
  tool.inertia_cog(0, 1) = 1e-3;  // asymmetric
  const auto asym = ft::Lwa3Wrist::make(ft::Lwa3::flange, fs::Isometry3::Identity(),
                                        fs::ati_gamma_si_130_10, tool);
  REQUIRE_FALSE(asym.has_value());
  CHECK(asym.error().message.find("inertia") != std::string::npos);
  tool.inertia_cog = fs::Matrix3::Identity() * kNaN;
  CHECK_FALSE(ft::Lwa3Wrist::make(ft::Lwa3::flange, fs::Isometry3::Identity(),
                                  fs::ati_gamma_si_130_10, tool)
                  .has_value());
}
