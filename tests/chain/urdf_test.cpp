// Axis rows (chain/axis_link.hpp) and robots generated from URDF by urdf_to_header: the
// generated Panda and LWA3 agree with the hand-written D-H chains, the synthetic URDF with KDL
// built straight from the URDF (urdfdom), and hand-written axis rows of every fold with KDL.
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain.hpp>
#include <forcesense/robots.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"

#if FORCESENSE_HAVE_KDL
#include "support/kdl_reference.hpp"
#endif

#if FORCESENSE_HAVE_URDF_ROBOTS
#include <urdf_franka_panda.hpp>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <urdf_schunk_lwa3.hpp>
#include <urdf_synthetic.hpp>
#endif

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace urdf_test_fixtures {

// Every fold of an axis row: axes along -x, +y, -z, +x, a general axis; prismatic along +z, -y
// and a general axis; identity, 90-degree and general origin rotations.
struct EveryFold {
  static constexpr std::string_view name = "every_fold";
  static constexpr std::array<fs::AxisLink, 8> links{
      fs::axis_link_rpy({0.0, 0.0, 0.2}, {0.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}),
      fs::axis_link_rpy({0.1, 0.0, 0.0}, {std::numbers::pi / 2, 0.0, 0.0}, {0.0, 1.0, 0.0}),
      fs::axis_link_rpy({0.0, -0.3, 0.05},
                        {0.0, -std::numbers::pi / 2, 0.0},
                        {0.0, 0.0, 1.0},
                        fs::JointType::prismatic),
      fs::axis_link_rpy({0.02, 0.0, 0.1}, {0.3, -0.2, 0.9}, {0.0, 0.0, -1.0}),
      fs::axis_link_rpy({0.0, 0.0, 0.0},
                        {0.0, 0.0, std::numbers::pi},
                        {0.0, -1.0, 0.0},
                        fs::JointType::prismatic),
      fs::axis_link_rpy({0.05, 0.01, 0.0}, {-0.7, 0.4, 0.1}, {0.48, 0.6, 0.64}),
      fs::axis_link_rpy({0.0, 0.08, 0.0},
                        {0.0, 0.0, -std::numbers::pi / 2},
                        {0.36, -0.48, 0.8},
                        fs::JointType::prismatic),
      fs::axis_link_rpy({0.1, 0.0, 0.03}, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}),
  };
  static constexpr std::array<fs::LinkMass, 8> masses{
      fs::rigid_link(2.0, {0.01, 0.0, 0.1}, {0.02, 0.02, 0.01, 0.001, 0.0, -0.002}),
      fs::point_mass(1.5, {0.0, 0.05, 0.0}),
      fs::rigid_link(1.2, {0.0, 0.0, 0.0}, {0.01, 0.012, 0.008, 0.0, 0.0, 0.0}),
      fs::rigid_link(0.9, {0.03, -0.02, 0.01}, {0.004, 0.005, 0.003, 0.0002, -0.0001, 0.0003}),
      fs::point_mass(0.0, {0.0, 0.0, 0.0}),
      fs::rigid_link(0.7, {-0.01, 0.02, 0.04}, {0.002, 0.0015, 0.001, 0.0, 0.0001, 0.0}),
      fs::rigid_link(0.5, {0.02, 0.0, 0.0}, {0.001, 0.001, 0.0005, 0.0, 0.0, 0.0}),
      fs::rigid_link(0.3, {0.0, 0.0, 0.02}, {0.0003, 0.0003, 0.0002, 0.0, 0.0, 0.0}),
  };
  static constexpr std::array<fs::JointLimits, 8> limits{
      fs::joint_limits(-2.5, 2.5, 0.0, 0.0),   fs::joint_limits(-2.0, 2.0, 0.0, 0.0),
      fs::joint_limits(-0.2, 0.3, 0.0, 0.0),   fs::joint_limits(-3.0, 3.0, 0.0, 0.0),
      fs::joint_limits(-0.1, 0.1, 0.0, 0.0),   fs::joint_limits(-3.0, 3.0, 0.0, 0.0),
      fs::joint_limits(-0.05, 0.15, 0.0, 0.0), fs::joint_limits(-3.0, 3.0, 0.0, 0.0),
  };
  static constexpr fs::FixedTransform flange =
      fs::fixed_transform_rpy({0.0, 0.01, 0.07}, {0.2, 0.0, -0.4});
  static constexpr std::array<double, 3> gravity{0.3, -0.2, -9.8};
};

}  // namespace urdf_test_fixtures

namespace {

constexpr int configurations = 1000;
constexpr double tol = 1e-9;

/// Largest absolute difference seen, and where.
struct Worst {
  double error = 0.0;
  int configuration = -1;
  int body = -1;

  template <class A, class B>
  void add(const A& ours, const B& reference, int c, int b) {
    const double e = (ours - reference).cwiseAbs().maxCoeff();
    if (!(e <= error)) {  // NaN counts as the worst
      error = std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
      configuration = c;
      body = b;
    }
  }
};

#define FORCESENSE_CHECK_WORST(w)                                                                \
  do {                                                                                           \
    INFO(#w << ": worst " << (w).error << " at configuration " << (w).configuration << ", body " \
            << (w).body);                                                                        \
    CHECK((w).error <= tol);                                                                     \
  } while (false)

}  // namespace

TEST_CASE("rotation_rpy is URDF's Rz(yaw) Ry(pitch) Rx(roll) with right angles exact",
          "[chain][urdf]") {
  constexpr std::array<double, 3> rpy{0.3, -1.1, 2.4};
  const fs::Isometry3 T = fs::to_isometry(fs::fixed_transform_rpy({0.0, 0.0, 0.0}, rpy));
  const fs::Matrix3 R = (Eigen::AngleAxisd(rpy[2], fs::Vector3::UnitZ()) *
                         Eigen::AngleAxisd(rpy[1], fs::Vector3::UnitY()) *
                         Eigen::AngleAxisd(rpy[0], fs::Vector3::UnitX()))
                            .toRotationMatrix();
  CHECK(((T.linear() - R).cwiseAbs().maxCoeff()) < 1e-15);
  constexpr std::array<double, 9> quarter = fs::rotation_rpy({std::numbers::pi / 2, 0.0, 0.0});
  static_assert(quarter[4] == 0.0 && quarter[5] == -1.0 && quarter[7] == 1.0 && quarter[8] == 0.0,
                "RotX(pi/2) folds to exact entries");
  CHECK(quarter[0] == 1.0);
}

TEST_CASE("axis rows fold each axis kind to the plain product of their transforms",
          "[chain][urdf]") {
  using Robot = urdf_test_fixtures::EveryFold;
  using Arm = fs::Chain<Robot>;
  static_assert(fs::RobotDescription<Robot>);
  static_assert(fs::detail::LinkRow<Robot, 0>::axis_index == 0 &&
                fs::detail::LinkRow<Robot, 0>::axis_sign == -1.0);
  static_assert(fs::detail::LinkRow<Robot, 5>::axis_index == 3);
  std::mt19937 rng(Catch::rngSeed());
  fs::ChainState<Arm> s;
  Worst pose;
  Worst axis;
  for (int c = 0; c < configurations; ++c) {
    const Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    REQUIRE(s.update(q));
    fs::Isometry3 T = fs::Isometry3::Identity();
    for (int i = 1; i <= Arm::dof; ++i) {
      const fs::AxisLink& row = Robot::links[static_cast<std::size_t>(i - 1)];
      T = T * fs::axis_transform(row, q(i - 1));
      pose.add(s.T_base_body(i).matrix(), T.matrix(), c, i);
      axis.add(s.axis_base(i), T.linear() * fs::Vector3(row.axis[0], row.axis[1], row.axis[2]), c,
               i);
    }
    T = T * fs::to_isometry(Robot::flange);
    pose.add(s.T_base_body(Arm::flange).matrix(), T.matrix(), c, Arm::flange);
  }
  FORCESENSE_CHECK_WORST(pose);
  FORCESENSE_CHECK_WORST(axis);
}

TEST_CASE("the mass matrix and C^T qd on hand-written axis rows match inverse dynamics",
          "[chain][urdf][dynamics]") {
  // Independent of the CRBA and the momentum recursion: M's columns are inverse_dynamics with
  // qd = 0, qdd = e_k, g = 0, and C^T qd = dM/dt qd - C qd with C qd = inverse_dynamics(q, qd, 0)
  // at g = 0 and dM/dt qd from central differences of M along qd.
  using Robot = urdf_test_fixtures::EveryFold;
  using Arm = fs::Chain<Robot>;
  constexpr int n = Arm::dof;
  std::mt19937 rng(Catch::rngSeed());
  Arm chain;
  chain.T_flange_tool = ft::random_isometry(rng, 0.1);
  const fs::Payload payload = ft::random_payload(rng);
  const fs::Vector3 zero_g = fs::Vector3::Zero();
  fs::ChainState<Arm> s(chain);
  fs::ChainState<Arm> sp(chain);
  fs::ChainState<Arm> sm(chain);
  double worst_m = 0.0;
  double worst_c = 0.0;
  for (int c = 0; c < 200; ++c) {
    const Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    const Arm::JointVector qd = ft::random_joint_vector<Arm>(rng, 2.0);
    REQUIRE(s.update(q));
    fs::MassMatrix<Arm> M;
    REQUIRE(fs::mass_matrix(s, payload, M));
    for (int k = 0; k < n; ++k) {
      Arm::JointVector col;
      REQUIRE(fs::inverse_dynamics(s, Arm::JointVector::Zero(), Arm::JointVector::Unit(k), zero_g,
                                   payload, col));
      worst_m = std::max(worst_m, (M.col(k) - col).cwiseAbs().maxCoeff() / (1.0 + col.norm()));
    }
    const double h = 1e-6;
    REQUIRE(sp.update(Arm::JointVector(q + h * qd)));
    REQUIRE(sm.update(Arm::JointVector(q - h * qd)));
    fs::MassMatrix<Arm> Mp;
    fs::MassMatrix<Arm> Mm;
    REQUIRE(fs::mass_matrix(sp, payload, Mp));
    REQUIRE(fs::mass_matrix(sm, payload, Mm));
    const Arm::JointVector mdot_qd = (Mp - Mm) * qd / (2.0 * h);
    Arm::JointVector c_qd;
    REQUIRE(fs::inverse_dynamics(s, qd, Arm::JointVector::Zero(), zero_g, payload, c_qd));
    Arm::JointVector ct_qd;
    REQUIRE(fs::coriolis_transpose_times_qd(s, qd, payload, ct_qd));
    const Arm::JointVector expected = mdot_qd - c_qd;
    worst_c = std::max(worst_c, (ct_qd - expected).cwiseAbs().maxCoeff() / (1.0 + expected.norm()));
  }
  INFO("worst relative M column error " << worst_m << ", C^T qd error " << worst_c);
  CHECK(worst_m < 1e-12);
  CHECK(worst_c < 1e-6);
}

#if FORCESENSE_HAVE_KDL
TEST_CASE("every kernel on hand-written axis rows agrees with KDL built from the same rows",
          "[chain][urdf][kdl]") {
  using Robot = urdf_test_fixtures::EveryFold;
  using Arm = fs::Chain<Robot>;
  std::mt19937 rng(Catch::rngSeed());
  Arm chain;
  chain.T_flange_tool = ft::random_isometry(rng, 0.1);
  const fs::Payload payload = ft::random_payload(rng);
  const fs::Vector3 g = Arm::gravity_base();
  ft::KdlReference<Arm> kdl(chain, g, payload);
  fs::ChainState<Arm> s(chain);
  Worst pose;
  Worst jac;
  Worst grav;
  Worst rnea;
  Worst jtw;
  for (int c = 0; c < configurations; ++c) {
    const Arm::JointVector q = ft::random_joint_positions<Arm>(rng);
    const Arm::JointVector qd = ft::random_joint_vector<Arm>(rng, 2.0);
    const Arm::JointVector qdd = ft::random_joint_vector<Arm>(rng, 5.0);
    REQUIRE(s.update(q));
    for (int b = 1; b < Arm::body_count; ++b) {
      pose.add(s.T_base_body(b).matrix(), kdl.pose(q, b).matrix(), c, b);
    }
    const int body = 1 + c % (Arm::body_count - 1);
    const fs::Vector3 p = ft::random_point(rng, 0.1);
    Arm::Jacobian J;
    REQUIRE(fs::jacobian(s, body, p, J));
    const Arm::Jacobian J_kdl = kdl.jacobian(q, body, p);
    jac.add(J, J_kdl, c, body);
    const fs::Wrench w{ft::random_point(rng, 20.0), ft::random_point(rng, 2.0)};
    Arm::JointVector tau;
    REQUIRE(fs::joint_torques_from_wrench(s, body, p, w, tau));
    jtw.add(tau, Arm::JointVector(J_kdl.transpose() * w.to_vector_fn()), c, body);
    REQUIRE(fs::gravity_torques(s, g, payload, tau));
    grav.add(tau, kdl.gravity_torques(q), c, 0);
    REQUIRE(fs::inverse_dynamics(s, qd, qdd, g, payload, tau));
    rnea.add(tau, kdl.inverse_dynamics(q, qd, qdd), c, 0);
  }
  FORCESENSE_CHECK_WORST(pose);
  FORCESENSE_CHECK_WORST(jac);
  FORCESENSE_CHECK_WORST(jtw);
  FORCESENSE_CHECK_WORST(grav);
  FORCESENSE_CHECK_WORST(rnea);
}
#endif

#if FORCESENSE_HAVE_URDF_ROBOTS

TEST_CASE("the Panda generated from its URDF agrees with the D-H Panda to 1e-9", "[chain][urdf]") {
  // franka_ros' link frames are the D-H frames and panda_link8 is the D-H flange (107 mm along
  // z7): the two chains share base, link and flange frames, so no constant transform enters.
  using Dh = fs::Chain<fs::robots::FrankaPanda>;
  using Urdf = fs::Chain<fs::urdf_test::FrankaPandaUrdf>;
  static_assert(Urdf::dof == Dh::dof);
  std::mt19937 rng(Catch::rngSeed());
  Dh dh_chain;
  Urdf urdf_chain;
  dh_chain.T_flange_tool = ft::random_isometry(rng, 0.1);
  urdf_chain.T_flange_tool = dh_chain.T_flange_tool;
  fs::ChainState<Dh> a(dh_chain);
  fs::ChainState<Urdf> b(urdf_chain);
  const fs::Payload payload = ft::random_payload(rng);
  const fs::Vector3 g = Dh::gravity_base();
  CHECK((Urdf::gravity_base() - g).norm() == 0.0);
  Worst pose;
  Worst jac;
  Worst grav;
  Worst rnea;
  for (int c = 0; c < configurations; ++c) {
    const Dh::JointVector q = ft::random_joint_positions<Dh>(rng);
    const Dh::JointVector qd = ft::random_joint_vector<Dh>(rng, 2.0);
    const Dh::JointVector qdd = ft::random_joint_vector<Dh>(rng, 5.0);
    REQUIRE(a.update(q));
    REQUIRE(b.update(q));
    for (int body = 0; body < Dh::body_count; ++body) {
      pose.add(b.T_base_body(body).matrix(), a.T_base_body(body).matrix(), c, body);
    }
    const int body = 1 + c % (Dh::body_count - 1);
    const fs::Vector3 p = ft::random_point(rng, 0.1);
    Dh::Jacobian Ja;
    Urdf::Jacobian Jb;
    REQUIRE(fs::jacobian(a, body, p, Ja));
    REQUIRE(fs::jacobian(b, body, p, Jb));
    jac.add(Jb, Ja, c, body);
    Dh::JointVector ta;
    Urdf::JointVector tb;
    REQUIRE(fs::gravity_torques(a, g, payload, ta));
    REQUIRE(fs::gravity_torques(b, g, payload, tb));
    grav.add(tb, ta, c, 0);
    REQUIRE(fs::inverse_dynamics(a, qd, qdd, g, payload, ta));
    REQUIRE(fs::inverse_dynamics(b, qd, qdd, g, payload, tb));
    rnea.add(tb, ta, c, 0);
  }
  FORCESENSE_CHECK_WORST(pose);
  FORCESENSE_CHECK_WORST(jac);
  FORCESENSE_CHECK_WORST(grav);
  FORCESENSE_CHECK_WORST(rnea);
}

namespace urdf_test_fixtures {

// The D-H LWA3 with the URDF's placeholder masses (xacro:default_inertial: 0.01 kg and
// 0.001 kg m^2 about each link origin), so that gravity and inverse dynamics can be compared.
struct Lwa3WithUrdfMasses {
  using Dh = fs::robots::SchunkLwa3;
  static constexpr std::string_view name = "schunk_lwa3_urdf_masses";
  static constexpr auto links = Dh::links;
  static constexpr fs::LinkMass placeholder =
      fs::rigid_link(0.01, {0.0, 0.0, 0.0}, {0.001, 0.001, 0.001, 0.0, 0.0, 0.0});
  static constexpr std::array<fs::LinkMass, 7> masses{
      placeholder, placeholder, placeholder, placeholder, placeholder, placeholder, placeholder};
  static constexpr auto limits = Dh::limits;
  static constexpr auto flange = Dh::flange;
  static constexpr auto gravity = Dh::gravity;
};

}  // namespace urdf_test_fixtures

TEST_CASE("the LWA3 generated from its URDF agrees with the D-H LWA3 through the mount transform",
          "[chain][urdf]") {
  // Frames: the generated chain's base is the URDF's base_link, the D-H chain's base is D-H
  // frame 0 = lwa_1_link at q1 = 0, so T_urdfbase_body = T_M0 * T_0_body for every link and the
  // flange, with T_M0 = TransZ(-250 mm) RotZ(180 deg) (SchunkLwa3::T_mount_base(), the URDF's
  // lwa_1_joint origin). Jacobians: both row blocks turned by R_M0; gravity: g_urdf = R_M0 g_0.
  // The URDF writes 1.5708 and 3.1415926 for pi/2 and pi: the header is generated with
  // --snap-angles 1e-5 (tests/CMakeLists.txt), which rounds them to the right angles.
  using Dh = fs::Chain<urdf_test_fixtures::Lwa3WithUrdfMasses>;
  using Urdf = fs::Chain<fs::urdf_test::SchunkLwa3Urdf>;
  const fs::Isometry3 T_M0 = fs::robots::SchunkLwa3::T_mount_base();
  const fs::Matrix3 R = T_M0.linear();
  std::mt19937 rng(Catch::rngSeed());
  fs::ChainState<Dh> a;
  fs::ChainState<Urdf> b;
  const fs::Vector3 g0 = Dh::gravity_base();
  const fs::Vector3 gM = R * g0;
  const fs::Payload payload = ft::random_payload(rng);
  Worst pose;
  Worst jac;
  Worst grav;
  Worst rnea;
  for (int c = 0; c < configurations; ++c) {
    const Dh::JointVector q = ft::random_joint_positions<Dh>(rng);
    const Dh::JointVector qd = ft::random_joint_vector<Dh>(rng, 2.0);
    const Dh::JointVector qdd = ft::random_joint_vector<Dh>(rng, 5.0);
    REQUIRE(a.update(q));
    REQUIRE(b.update(q));
    for (int body = 1; body < Dh::body_count; ++body) {
      pose.add(b.T_base_body(body).matrix(), (T_M0 * a.T_base_body(body)).matrix(), c, body);
    }
    const int body = 1 + c % (Dh::body_count - 1);
    const fs::Vector3 p = ft::random_point(rng, 0.1);
    Dh::Jacobian Ja;
    Urdf::Jacobian Jb;
    REQUIRE(fs::jacobian(a, body, p, Ja));
    REQUIRE(fs::jacobian(b, body, p, Jb));
    Dh::Jacobian Ja_M;
    Ja_M.topRows<3>() = R * Ja.topRows<3>();
    Ja_M.bottomRows<3>() = R * Ja.bottomRows<3>();
    jac.add(Jb, Ja_M, c, body);
    Dh::JointVector ta;
    Urdf::JointVector tb;
    REQUIRE(fs::gravity_torques(a, g0, payload, ta));
    REQUIRE(fs::gravity_torques(b, gM, payload, tb));
    grav.add(tb, ta, c, 0);
    REQUIRE(fs::inverse_dynamics(a, qd, qdd, g0, payload, ta));
    REQUIRE(fs::inverse_dynamics(b, qd, qdd, gM, payload, tb));
    rnea.add(tb, ta, c, 0);
  }
  FORCESENSE_CHECK_WORST(pose);
  FORCESENSE_CHECK_WORST(jac);
  FORCESENSE_CHECK_WORST(grav);
  FORCESENSE_CHECK_WORST(rnea);
}

TEST_CASE("generated headers carry the URDF's limits, masses and flange", "[chain][urdf]") {
  using Panda = fs::urdf_test::FrankaPandaUrdf;
  CHECK(Panda::name == "franka_panda_urdf");
  CHECK(Panda::limits[3].lower == -3.1416);
  CHECK(Panda::limits[3].upper == 0.0);
  CHECK(Panda::limits[3].velocity == 2.175);
  CHECK(Panda::limits[4].effort == 12.0);
  CHECK(Panda::masses[0].mass == fs::robots::FrankaPanda::masses[0].mass);
  CHECK(Panda::flange.xyz[2] == 0.107);
  using Lwa = fs::urdf_test::SchunkLwa3Urdf;
  CHECK(Lwa::limits[1].upper == 1.97);
  CHECK(Lwa::limits[6].effort == 9.6);
  CHECK(Lwa::masses[0].mass == 0.01);  // lwa_base_link's 0.01 kg is fixed to the base: dropped
  using Syn = fs::urdf_test::SyntheticArm;
  // j4 is continuous: no position limits.
  CHECK(Syn::limits[3].lower == -std::numeric_limits<double>::infinity());
  CHECK(Syn::limits[3].upper == std::numeric_limits<double>::infinity());
  CHECK(Syn::limits[3].velocity == 3.0);
  CHECK(Syn::limits[2].lower == -0.1);
  CHECK(fs::Chain<Syn>::joint_type(3) == fs::JointType::prismatic);
  // l2 (2.4 kg) and the bracket on its fixed joint (0.8 kg) are one body; the pedestal (10 kg,
  // before the first moving joint) is not in the chain.
  CHECK_THAT(Syn::masses[1].mass, WithinAbs(3.2, 1e-15));
  CHECK_THAT(Syn::masses[4].mass, WithinAbs(0.8, 1e-15));  // l5 + sensor + tool0
  double total = 0.0;
  for (const auto& m : Syn::masses) {
    total += m.mass;
  }
  CHECK_THAT(total, WithinAbs(3.2 + 3.2 + 1.6 + 0.9 + 0.8, 1e-12));
  CHECK(fs::Chain<Syn>::gravity_base() == fs::Vector3(0.5, -1.0, -9.7));
}

#if FORCESENSE_HAVE_KDL
namespace {

KDL::Frame to_kdl(const urdf::Pose& pose) {
  return KDL::Frame(
      KDL::Rotation::Quaternion(pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w),
      KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

/// A link's inertia in its own frame, the way kdl_parser builds it: the URDF tensor turned from
/// the inertial origin's axes into the link's, about the CoG at the inertial origin.
KDL::RigidBodyInertia to_kdl(const urdf::Link& link) {
  if (!link.inertial) {
    return KDL::RigidBodyInertia::Zero();
  }
  const urdf::Inertial& in = *link.inertial;
  const KDL::Frame origin = to_kdl(in.origin);
  const KDL::RotationalInertia I(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
  const KDL::RigidBodyInertia turned =
      origin.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), I);
  return KDL::RigidBodyInertia(in.mass, origin.p, turned.getRotationalInertia());
}

/// A KDL chain straight from the URDF, one segment per URDF joint origin and one per moving
/// joint, every link's own inertia on its own segment (no folding, no merging): the independent
/// reference for what urdf_to_header folds and merges. Body i is the tip of moving joint i's
/// segment; the flange is the tip link.
ft::KdlModel kdl_from_urdf(const std::string& path,
                           const std::string& base,
                           const std::string& tip,
                           int dof) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  REQUIRE(model);
  std::vector<urdf::JointConstSharedPtr> joints;
  for (urdf::LinkConstSharedPtr l = model->getLink(tip); l->name != base;
       l = model->getLink(l->parent_joint->parent_link_name)) {
    joints.insert(joints.begin(), l->parent_joint);
  }
  ft::KdlModel m;
  m.segments.assign(static_cast<std::size_t>(dof + 3), 0);
  m.T_tip_body.assign(static_cast<std::size_t>(dof + 3), KDL::Frame::Identity());
  std::size_t body = 0;
  for (const auto& j : joints) {
    const urdf::Link& child = *model->getLink(j->child_link_name);
    if (j->type == urdf::Joint::FIXED) {
      m.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed),
                                      to_kdl(j->parent_to_joint_origin_transform), to_kdl(child)));
      continue;
    }
    m.chain.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::Fixed), to_kdl(j->parent_to_joint_origin_transform)));
    const KDL::Vector axis(j->axis.x, j->axis.y, j->axis.z);
    const auto type =
        j->type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis : KDL::Joint::RotAxis;
    m.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Vector::Zero(), axis / axis.Norm(), type),
                                    KDL::Frame::Identity(), to_kdl(child)));
    m.segments[++body] = static_cast<int>(m.chain.getNrOfSegments());
  }
  REQUIRE(body == static_cast<std::size_t>(dof));
  m.segments[body + 1] = static_cast<int>(m.chain.getNrOfSegments());
  m.segments[body + 2] = m.segments[body + 1];
  return m;
}

}  // namespace

TEST_CASE("the synthetic URDF's generated chain agrees with KDL built from the URDF itself",
          "[chain][urdf][kdl]") {
  using Robot = fs::urdf_test::SyntheticArm;
  using Arm = fs::Chain<Robot>;
  const fs::Vector3 g = Arm::gravity_base();
  ft::KdlReference<Arm> kdl(kdl_from_urdf(std::string(FORCESENSE_URDF_DIR) + "/synthetic.urdf",
                                          "world", "tool0", Arm::dof),
                            g);
  std::mt19937 rng(Catch::rngSeed());
  fs::ChainState<Arm> s;
  Worst pose;
  Worst jac;
  Worst jtf;
  Worst jtw;
  Worst grav;
  Worst rnea;
  for (int c = 0; c < configurations; ++c) {
    Arm::JointVector q;
    for (int i = 0; i < Arm::dof; ++i) {
      const auto& l = Robot::limits[static_cast<std::size_t>(i)];
      const double lo = std::isfinite(l.lower) ? l.lower : -4.0;  // continuous: several turns
      const double hi = std::isfinite(l.upper) ? l.upper : 4.0;
      q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    const Arm::JointVector qd = ft::random_joint_vector<Arm>(rng, 2.0);
    const Arm::JointVector qdd = ft::random_joint_vector<Arm>(rng, 5.0);
    REQUIRE(s.update(q));
    for (int b = 1; b < Arm::body_count; ++b) {
      pose.add(s.T_base_body(b).matrix(), kdl.pose(q, b).matrix(), c, b);
    }
    const int body = 1 + c % (Arm::body_count - 1);
    const fs::Vector3 p = ft::random_point(rng, 0.1);
    Arm::Jacobian J;
    REQUIRE(fs::jacobian(s, body, p, J));
    const Arm::Jacobian J_kdl = kdl.jacobian(q, body, p);
    jac.add(J, J_kdl, c, body);
    const fs::Wrench w{ft::random_point(rng, 20.0), ft::random_point(rng, 2.0)};
    Arm::JointVector tau;
    REQUIRE(fs::joint_torques_from_force(s, body, p, w.force, tau));
    jtf.add(tau, Arm::JointVector(J_kdl.topRows<3>().transpose() * w.force), c, body);
    REQUIRE(fs::joint_torques_from_wrench(s, body, p, w, tau));
    jtw.add(tau, Arm::JointVector(J_kdl.transpose() * w.to_vector_fn()), c, body);
    REQUIRE(fs::gravity_torques(s, tau));
    grav.add(tau, kdl.gravity_torques(q), c, 0);
    REQUIRE(fs::inverse_dynamics(s, qd, qdd, g, fs::Payload{}, tau));
    rnea.add(tau, kdl.inverse_dynamics(q, qd, qdd), c, 0);
  }
  FORCESENSE_CHECK_WORST(pose);
  FORCESENSE_CHECK_WORST(jac);
  FORCESENSE_CHECK_WORST(jtf);
  FORCESENSE_CHECK_WORST(jtw);
  FORCESENSE_CHECK_WORST(grav);
  FORCESENSE_CHECK_WORST(rnea);
}
#endif  // FORCESENSE_HAVE_KDL

#endif  // FORCESENSE_HAVE_URDF_ROBOTS
