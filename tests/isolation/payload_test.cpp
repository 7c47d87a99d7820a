// Payload identification and the pose proposer: exact recovery without noise (wrist with its
// bias, joint torques), the regressor against a closed form written from the wrench geometry,
// the refusals (rotations about gravity only, a skin that does not see the payload, bad samples),
// and D-optimality of the proposal against brute force over every subset.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Cholesky>

#include <forcesense/chain/axis_link.hpp>
#include <forcesense/chain/chain.hpp>
#include <forcesense/isolation/payload.hpp>
#include <forcesense/isolation/pose_proposal.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

// The K1207i stood upright (gravity along -z0): turning joint 1 turns the arm about gravity.
struct UprightK1207i : fs::robots::RrcK1207i {
  static constexpr std::string_view name = "rrc_k1207i_upright";
  static constexpr std::array<double, 3> gravity{0.0, 0.0, -9.80665};
};

using Upright = fs::Chain<UprightK1207i>;

const fs::Payload kPayload{1.0, fs::Vector3(0.012, -0.018, 0.07)};

fs::Vector6 wrist_bias() {
  fs::Vector6 b;
  b << 3.0, -2.0, 5.5, 0.12, -0.07, 0.04;
  return b;
}

// Regressor rows of one pose from the wrench geometry: force m g_s, moment about the sensor
// origin (p_s + R_s_t c) x m g_s = m (p_s x g_s) - [g_s]x R_s_t (m c); bias adds the identity.
Eigen::Matrix<double, 6, 10> wrist_rows(const ft::Lwa3Wrist& wrist, const ft::Lwa3State& state) {
  const fs::Isometry3 T_s_b = wrist.T_base_sensor(state).inverse();
  const fs::Vector3 g_s = T_s_b.linear() * state.chain().gravity_base();
  const fs::Isometry3 T_s_t = T_s_b * state.T_base_body(ft::Lwa3::tool);
  Eigen::Matrix<double, 6, 10> A = Eigen::Matrix<double, 6, 10>::Zero();
  A.block<3, 1>(0, 0) = g_s;
  A.block<3, 1>(3, 0) = T_s_t.translation().cross(g_s);
  A.block<3, 3>(3, 1) = -fs::skew(g_s) * T_s_t.linear();
  A.block<6, 6>(0, 4).setIdentity();
  return A;
}

}  // namespace

TEST_CASE("the payload regressor read from internal() matches the wrench geometry",
          "[isolation][payload]") {
  std::mt19937 rng(21);
  const auto wrist = ft::lwa3_wrist();
  ft::Lwa3State state(ft::lwa3_arm());
  for (int k = 0; k < 20; ++k) {
    REQUIRE(state.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    fs::Vector6 base;
    const auto Phi = fs::detail::payload_regressor(wrist, state, base);
    CHECK((Phi - wrist_rows(wrist, state).leftCols<4>()).norm() < 1e-12);
    CHECK((base - wrist.internal(state, fs::Payload{})).norm() == 0.0);
  }
}

TEST_CASE("identify_payload recovers mass, CoG and bias of the wrist exactly without noise",
          "[isolation][payload]") {
  std::mt19937 rng(22);
  const auto wrist = ft::lwa3_wrist();
  std::vector<ft::Lwa3State> states;
  std::vector<ft::Lwa3Wrist::Sample> samples;
  for (int k = 0; k < 5; ++k) {
    ft::Lwa3State s(ft::lwa3_arm());
    REQUIRE(s.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    ft::Lwa3Wrist::Sample smp;
    smp.value = wrist.internal(s, kPayload) + wrist_bias();
    states.push_back(s);
    samples.push_back(smp);
  }
  const auto est = fs::identify_payload(wrist, std::span<const ft::Lwa3State>(states),
                                        std::span<const ft::Lwa3Wrist::Sample>(samples));
  REQUIRE(est.has_value());
  CHECK(est->bias_estimated);
  CHECK_THAT(est->payload.mass, WithinAbs(kPayload.mass, 1e-9));
  CHECK((est->payload.cog_tool - kPayload.cog_tool).norm() < 1e-9);
  CHECK((est->bias - wrist_bias()).norm() < 1e-9);
  CHECK(est->residual_rms.norm() < 1e-9);
  CHECK(est->condition > 1.0);
  CHECK(est->condition < 1e3);
  CHECK(est->samples == 5);
}

TEST_CASE("identify_payload recovers a payload from the joint torque sensors exactly",
          "[isolation][payload]") {
  std::mt19937 rng(23);
  const auto joints = ft::k1207i_joints();
  const fs::Payload payload{5.0, fs::Vector3(0.03, 0.02, 0.1)};
  std::vector<ft::K1207iState> states(4);
  std::vector<ft::K1207iJoints::Sample> samples(4);
  for (std::size_t k = 0; k < 4; ++k) {
    REQUIRE(states[k].update(ft::random_joint_positions<ft::K1207i>(rng)));
    ft::K1207i::JointVector tau;
    REQUIRE(fs::gravity_torques(states[k], ft::K1207i::gravity_base(), payload, tau));
    samples[k].value = tau;  // the chain's own model as the reference
  }
  const auto est = fs::identify_payload(joints, std::span<const ft::K1207iState>(states),
                                        std::span<const ft::K1207iJoints::Sample>(samples));
  REQUIRE(est.has_value());
  CHECK_FALSE(est->bias_estimated);
  CHECK_THAT(est->payload.mass, WithinAbs(5.0, 1e-9));
  CHECK((est->payload.cog_tool - payload.cog_tool).norm() < 1e-9);

  SECTION("and with per-joint offsets estimated too") {
    std::vector<ft::K1207iState> more(12);
    std::vector<ft::K1207iJoints::Sample> more_samples(12);
    const ft::K1207i::JointVector offset = ft::K1207i::JointVector::LinSpaced(-2.0, 2.0);
    for (std::size_t k = 0; k < more.size(); ++k) {
      REQUIRE(more[k].update(ft::random_joint_positions<ft::K1207i>(rng)));
      more_samples[k].value = joints.internal(more[k], payload) + offset;
    }
    const auto with = fs::identify_payload(joints, std::span<const ft::K1207iState>(more),
                                           std::span<const ft::K1207iJoints::Sample>(more_samples),
                                           fs::PayloadOptions{1, 1e6});
    REQUIRE(with.has_value());
    CHECK(with->bias_estimated);
    CHECK_THAT(with->payload.mass, WithinAbs(5.0, 1e-8));
    CHECK((with->bias - offset).norm() < 1e-7);
  }
}

TEST_CASE("identify_payload refuses poses that differ only by a rotation about gravity",
          "[isolation][payload]") {
  std::mt19937 rng(24);
  const auto wrist = *fs::SixAxisWrist<Upright>::make(Upright::flange, fs::Isometry3::Identity(),
                                                      fs::ati_gamma_si_130_10);
  const fs::JointTorqueSensors<Upright> joints;
  fs::ChainState<Upright> s0;
  REQUIRE(s0.update(ft::random_joint_positions<Upright>(rng)));
  std::vector<fs::ChainState<Upright>> states;
  std::vector<fs::SixAxisWrist<Upright>::Sample> ws;
  std::vector<fs::JointTorqueSensors<Upright>::Sample> js;
  for (int k = 0; k < 6; ++k) {
    Upright::JointVector q = s0.q();
    q(0) += 0.9 * k;  // joint 1 is vertical: a rotation about gravity
    fs::ChainState<Upright> s;
    REQUIRE(s.update(q));
    states.push_back(s);
    fs::SixAxisWrist<Upright>::Sample a;
    a.value = wrist.internal(s, kPayload);
    ws.push_back(a);
    fs::JointTorqueSensors<Upright>::Sample b;
    b.value = joints.internal(s, kPayload);
    js.push_back(b);
  }
  const std::span<const fs::ChainState<Upright>> st(states);
  const auto w =
      fs::identify_payload(wrist, st, std::span<const fs::SixAxisWrist<Upright>::Sample>(ws));
  REQUIRE_FALSE(w.has_value());
  CHECK(w.code() == fs::Errc::degenerate);
  CHECK(w.error().message.find("do not excite") != std::string::npos);
  CHECK(w.error().message.find("mass") != std::string::npos);
  const auto j = fs::identify_payload(joints, st,
                                      std::span<const fs::JointTorqueSensors<Upright>::Sample>(js));
  REQUIRE_FALSE(j.has_value());
  CHECK(j.code() == fs::Errc::degenerate);
  // The CoG along gravity never makes a moment: that is what cannot be told apart here.
  CHECK(j.error().message.find("mass*cog_") != std::string::npos);
}

TEST_CASE("identify_payload refuses bad input, naming it", "[isolation][payload]") {
  std::mt19937 rng(25);
  const auto wrist = ft::lwa3_wrist();
  std::vector<ft::Lwa3State> states(4, ft::Lwa3State(ft::lwa3_arm()));
  std::vector<ft::Lwa3Wrist::Sample> samples(4);
  for (std::size_t k = 0; k < 4; ++k) {
    REQUIRE(states[k].update(ft::random_joint_positions<ft::Lwa3>(rng)));
    samples[k].value = wrist.internal(states[k], kPayload);
  }
  using SS = std::span<const ft::Lwa3State>;
  using WS = std::span<const ft::Lwa3Wrist::Sample>;
  SECTION("too few samples") {
    const auto e = fs::identify_payload(wrist, SS(states).first(2), WS(samples).first(2));
    CHECK(e.code() == fs::Errc::too_few_samples);
  }
  SECTION("different counts") {
    CHECK(fs::identify_payload(wrist, SS(states), WS(samples).first(3)).code() ==
          fs::Errc::invalid_argument);
  }
  SECTION("a NaN sample") {
    samples[2].value(1) = std::numeric_limits<double>::quiet_NaN();
    const auto e = fs::identify_payload(wrist, SS(states), WS(samples));
    CHECK(e.code() == fs::Errc::not_finite);
    CHECK(e.error().message.find("sample 2") != std::string::npos);
  }
  SECTION("an invalid state") {
    REQUIRE_FALSE(
        states[1].update(ft::Lwa3::JointVector::Constant(std::numeric_limits<double>::infinity())));
    const auto e = fs::identify_payload(wrist, SS(states), WS(samples));
    CHECK(e.code() == fs::Errc::not_finite);
    CHECK(e.error().message.find("state 1") != std::string::npos);
  }
  SECTION("nearly the same pose four times") {
    for (std::size_t k = 1; k < 4; ++k) {
      ft::Lwa3::JointVector q = states[0].q();
      q(5) += 1e-4 * static_cast<double>(k);
      REQUIRE(states[k].update(q));
      samples[k].value = wrist.internal(states[k], kPayload);
    }
    const auto e = fs::identify_payload(wrist, SS(states), WS(samples));
    REQUIRE_FALSE(e.has_value());
    CHECK((e.code() == fs::Errc::ill_conditioned || e.code() == fs::Errc::degenerate));
  }
  SECTION("poses a hair apart on the joint torque sensors (a fuzzer's input)") {
    // Nine K1207i poses at zero, one of them turned by 4e-155 rad: scaled to unit norm the
    // columns looked independent (condition 3.5) and the CoG came out at 5e138 m with an
    // infinite standard deviation, reported as success.
    const auto joints = ft::k1207i_joints();
    std::vector<ft::K1207iState> ks(9);
    std::vector<ft::K1207iJoints::Sample> kss(9);
    for (auto& st : ks) {
      REQUIRE(st.update(ft::K1207i::JointVector::Zero()));
    }
    ft::K1207i::JointVector q = ft::K1207i::JointVector::Zero();
    q(0) = -4.0719e-155;
    q(1) = 1.39457e-306;
    REQUIRE(ks[0].update(q));
    for (auto& smp : kss) {
      smp.value.setZero();
    }
    const auto e = fs::identify_payload(joints, std::span<const ft::K1207iState>(ks),
                                        std::span<const ft::K1207iJoints::Sample>(kss));
    REQUIRE_FALSE(e.has_value());
    CHECK((e.code() == fs::Errc::degenerate || e.code() == fs::Errc::ill_conditioned));
    CHECK(e.error().message.find("excite") != std::string::npos);
  }
  SECTION("a skin does not see the payload") {
    const auto skin = ft::k1207i_skin();
    std::vector<ft::K1207iState> ks(3);
    std::vector<ft::K1207iSkin::Sample> kss(3);
    for (auto& s : ks) {
      REQUIRE(s.update(ft::random_joint_positions<ft::K1207i>(rng)));
    }
    const auto e = fs::identify_payload(skin, std::span<const ft::K1207iState>(ks),
                                        std::span<const ft::K1207iSkin::Sample>(kss));
    CHECK(e.code() == fs::Errc::degenerate);
    CHECK(e.error().message.find("does not see") != std::string::npos);
  }
}

TEST_CASE("propose_poses finds the D-optimal subset that brute force finds",
          "[isolation][payload]") {
  const auto wrist = ft::lwa3_wrist();
  const auto arm = ft::lwa3_arm();
  const auto candidates = fs::random_configurations<ft::Lwa3>(12, 31U, 0.1);
  const auto prop =
      fs::propose_poses(wrist, arm, std::span<const ft::Lwa3::JointVector>(candidates), 4);
  REQUIRE(prop.has_value());
  REQUIRE(prop->indices.size() == 4);
  // Brute force over all 495 subsets, information from the closed-form rows.
  std::vector<Eigen::Matrix<double, 10, 10>> info;
  ft::Lwa3State state(arm);
  for (const auto& q : candidates) {
    REQUIRE(state.update(q));
    const auto A = wrist_rows(wrist, state);
    info.emplace_back(A.transpose() * A);
  }
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < 12; ++a) {
    for (std::size_t b = a + 1; b < 12; ++b) {
      for (std::size_t c = b + 1; c < 12; ++c) {
        for (std::size_t d = c + 1; d < 12; ++d) {
          const Eigen::Matrix<double, 10, 10> F = info[a] + info[b] + info[c] + info[d];
          const Eigen::LLT<Eigen::Matrix<double, 10, 10>> llt(F);
          if (llt.info() == Eigen::Success) {
            const Eigen::Matrix<double, 10, 10> L = llt.matrixL();
            best = std::max(best, 2.0 * L.diagonal().array().log().sum());
          }
        }
      }
    }
  }
  Eigen::Matrix<double, 10, 10> F = Eigen::Matrix<double, 10, 10>::Zero();
  for (const auto i : prop->indices) {
    F += info[i];
  }
  const Eigen::Matrix<double, 10, 10> L = Eigen::LLT<Eigen::Matrix<double, 10, 10>>(F).matrixL();
  const double chosen = 2.0 * L.diagonal().array().log().sum();
  CHECK_THAT(chosen, WithinAbs(best, 1e-6));
  CHECK_THAT(prop->log_det, WithinAbs(best, 1e-6));

  // The exchange search (used when the subsets are too many to try) on the same problem: a local
  // optimum; here its determinant is 3.7 % below the optimum's (log det 0.037 lower).
  fs::PoseProposalOptions local;
  local.exhaustive_limit = 0;
  const auto ex =
      fs::propose_poses(wrist, arm, std::span<const ft::Lwa3::JointVector>(candidates), 4, local);
  REQUIRE(ex.has_value());
  CHECK(ex->log_det <= best + 1e-9);
  CHECK(ex->log_det > best - std::log(1.05));
  local.restarts = 0;  // the greedy start alone: no better than with the restarts
  const auto greedy =
      fs::propose_poses(wrist, arm, std::span<const ft::Lwa3::JointVector>(candidates), 4, local);
  REQUIRE(greedy.has_value());
  CHECK(greedy->log_det <= ex->log_det + 1e-9);

  CHECK(
      fs::propose_poses(wrist, arm, std::span<const ft::Lwa3::JointVector>(candidates), 2).code() ==
      fs::Errc::invalid_argument);
  CHECK(fs::propose_poses(wrist, arm, std::span<const ft::Lwa3::JointVector>(candidates), 13)
            .code() == fs::Errc::invalid_argument);
}

namespace payload_test_fixtures {

// Joint 1 has no position limits (a URDF continuous joint, infinite limits), joint 2 has.
struct ContinuousFirst {
  static constexpr std::string_view name = "continuous_first";
  static constexpr std::array<fs::AxisLink, 2> links{
      fs::axis_link_rpy({0.0, 0.0, 0.1}, {0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}),
      fs::axis_link_rpy({0.2, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 1.0, 0.0})};
  static constexpr std::array<fs::LinkMass, 2> masses{};
  static constexpr std::array<fs::JointLimits, 2> limits{
      fs::joint_limits(-std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity(),
                       0.0,
                       0.0),
      fs::joint_limits(-1.0, 1.0, 0.0, 0.0)};
  static constexpr fs::FixedTransform flange{};
  static constexpr std::array<double, 3> gravity{0.0, 0.0, -9.81};
};

}  // namespace payload_test_fixtures

TEST_CASE("random_configurations draws a joint without position limits from one turn",
          "[isolation][payload]") {
  using Arm = fs::Chain<payload_test_fixtures::ContinuousFirst>;
  const auto candidates = fs::random_configurations<Arm>(200, 7U, 0.1);
  REQUIRE(candidates.size() == 200);
  for (const auto& q : candidates) {
    REQUIRE(q.allFinite());
    CHECK(std::abs(q(0)) <= std::numbers::pi - 0.1);
    CHECK(std::abs(q(1)) <= 0.9);
  }
}
