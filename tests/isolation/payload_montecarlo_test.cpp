// Monte-Carlo of payload identification on proposed poses (fixed seed), against synthetic ground
// truth with noise:
//   - wrist: Schunk LWA3 + ATI Gamma SI-130-10, 1.0 kg payload, 6 proposed poses, noise 0.05 N and
//     0.002 N m per averaged sample, force and torque bias estimated jointly (random per trial);
//   - joint torques: RRC K1207i, 5 kg payload, 10 proposed poses, 0.2 N m per joint.
// Asked for: mass within 0.5 % / 1 % and CoG within 1 mm / 5 mm in >= 95 % of trials, and honest
// standard deviations: |error| < 2 sigma in 90-99 % of trials for every parameter. The measured
// figures are printed (WARN) and quoted in payload.hpp.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <forcesense/isolation/payload.hpp>
#include <forcesense/isolation/pose_proposal.hpp>

#include "support/budget.hpp"
#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

namespace {

// 1000 trials: a coverage share of 0.95 then has a standard error of 0.007, small against the
// 0.90-0.99 band. Slow builds (sanitizers, Debug; ~10x slower) run 250.
constexpr int kTrials = forcesense::test::trials(1000, 250);
constexpr unsigned kSeed = 20261215U;
constexpr std::size_t kCandidates = 400;

struct Tally {
  int mass_ok = 0;
  int cog_ok = 0;
  std::vector<int> covered;  // per parameter: |error| < 2 sigma
  int failures = 0;
  double worst_mass = 0.0;
  double worst_cog = 0.0;
};

std::string pct(int count) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * count / kTrials);
  return buf;
}

void report(const char* name, const Tally& t, const std::vector<std::string>& params) {
  std::string s = std::string(name) + ": " + std::to_string(kTrials) + " trials, mass ok " +
                  pct(t.mass_ok) + ", CoG ok " + pct(t.cog_ok) + ", failures " +
                  std::to_string(t.failures) + ", worst mass error " +
                  std::to_string(t.worst_mass) + " kg, worst CoG error " +
                  std::to_string(t.worst_cog) + " m\n  |err| < 2 sigma:";
  for (std::size_t j = 0; j < params.size(); ++j) {
    s += " " + params[j] + " " + pct(t.covered[j]);
  }
  WARN(s);
}

void check_coverage(const Tally& t) {
  for (const int c : t.covered) {
    const double share = static_cast<double>(c) / kTrials;
    CHECK(share >= 0.90);
    CHECK(share <= 0.99);
  }
}

}  // namespace

TEST_CASE("wrist payload identification meets its accuracy on 6 proposed poses",
          "[isolation][payload][montecarlo]") {
  std::mt19937 rng(kSeed);
  const auto wrist = ft::lwa3_wrist();
  const auto arm = ft::lwa3_arm();
  const auto candidates = fs::random_configurations<ft::Lwa3>(kCandidates, kSeed, 0.1);
  const auto prop =
      fs::propose_poses(wrist, arm, std::span<const ft::Lwa3::JointVector>(candidates), 6);
  REQUIRE(prop.has_value());
  std::vector<ft::Lwa3State> states;
  for (const auto i : prop->indices) {
    ft::Lwa3State s(arm);
    REQUIRE(s.update(candidates[i]));
    states.push_back(s);
  }
  const fs::Payload truth{1.0, fs::Vector3(0.01, -0.015, 0.07)};
  std::normal_distribution<double> nf(0.0, 0.05);
  std::normal_distribution<double> nt(0.0, 0.002);
  std::uniform_real_distribution<double> bf(-5.0, 5.0);
  std::uniform_real_distribution<double> bt(-0.2, 0.2);
  Tally t;
  t.covered.assign(10, 0);
  std::vector<ft::Lwa3Wrist::Sample> samples(states.size());
  for (int trial = 0; trial < kTrials; ++trial) {
    fs::Vector6 bias;
    bias << bf(rng), bf(rng), bf(rng), bt(rng), bt(rng), bt(rng);
    for (std::size_t k = 0; k < states.size(); ++k) {
      fs::Vector6 e;
      e << nf(rng), nf(rng), nf(rng), nt(rng), nt(rng), nt(rng);
      samples[k].value = wrist.internal(states[k], truth) + bias + e;
    }
    const auto est = fs::identify_payload(wrist, std::span<const ft::Lwa3State>(states),
                                          std::span<const ft::Lwa3Wrist::Sample>(samples));
    if (!est) {
      ++t.failures;
      continue;
    }
    const double dm = est->payload.mass - truth.mass;
    const fs::Vector3 dc = est->payload.cog_tool - truth.cog_tool;
    t.mass_ok += std::abs(dm) <= 0.005 * truth.mass ? 1 : 0;
    t.cog_ok += dc.norm() <= 1e-3 ? 1 : 0;
    t.worst_mass = std::max(t.worst_mass, std::abs(dm));
    t.worst_cog = std::max(t.worst_cog, dc.norm());
    t.covered[0] += std::abs(dm) < 2.0 * est->mass_sd ? 1 : 0;
    for (int j = 0; j < 3; ++j) {
      t.covered[static_cast<std::size_t>(1 + j)] += std::abs(dc(j)) < 2.0 * est->cog_sd(j) ? 1 : 0;
    }
    for (int j = 0; j < 6; ++j) {
      t.covered[static_cast<std::size_t>(4 + j)] +=
          std::abs(est->bias(j) - bias(j)) < 2.0 * est->bias_sd(j) ? 1 : 0;
    }
  }
  report("wrist (LWA3 + Gamma, 1 kg, 6 poses)", t,
         {"m", "cx", "cy", "cz", "Fbx", "Fby", "Fbz", "Tbx", "Tby", "Tbz"});
  CHECK(t.failures == 0);
  CHECK(t.mass_ok >= 0.95 * kTrials);
  CHECK(t.cog_ok >= 0.95 * kTrials);
  check_coverage(t);
}

TEST_CASE("joint torque payload identification meets its accuracy on 10 proposed poses",
          "[isolation][payload][montecarlo]") {
  std::mt19937 rng(kSeed + 1U);
  const ft::K1207iJoints joints;  // unbounded range: the link weights alone reach ~10^2 N m
  const ft::K1207i arm;
  const auto candidates = fs::random_configurations<ft::K1207i>(kCandidates, kSeed + 2U, 0.1);
  const auto prop =
      fs::propose_poses(joints, arm, std::span<const ft::K1207i::JointVector>(candidates), 10);
  REQUIRE(prop.has_value());
  std::vector<ft::K1207iState> states;
  for (const auto i : prop->indices) {
    ft::K1207iState s(arm);
    REQUIRE(s.update(candidates[i]));
    states.push_back(s);
  }
  const fs::Payload truth{5.0, fs::Vector3(0.03, 0.02, 0.1)};
  std::normal_distribution<double> nj(0.0, 0.2);
  Tally t;
  t.covered.assign(4, 0);
  std::vector<ft::K1207iJoints::Sample> samples(states.size());
  for (int trial = 0; trial < kTrials; ++trial) {
    for (std::size_t k = 0; k < states.size(); ++k) {
      ft::K1207i::JointVector e;
      for (int i = 0; i < ft::K1207i::dof; ++i) {
        e(i) = nj(rng);
      }
      samples[k].value = joints.internal(states[k], truth) + e;
    }
    const auto est = fs::identify_payload(joints, std::span<const ft::K1207iState>(states),
                                          std::span<const ft::K1207iJoints::Sample>(samples));
    if (!est) {
      ++t.failures;
      continue;
    }
    const double dm = est->payload.mass - truth.mass;
    const fs::Vector3 dc = est->payload.cog_tool - truth.cog_tool;
    t.mass_ok += std::abs(dm) <= 0.01 * truth.mass ? 1 : 0;
    t.cog_ok += dc.norm() <= 5e-3 ? 1 : 0;
    t.worst_mass = std::max(t.worst_mass, std::abs(dm));
    t.worst_cog = std::max(t.worst_cog, dc.norm());
    t.covered[0] += std::abs(dm) < 2.0 * est->mass_sd ? 1 : 0;
    for (int j = 0; j < 3; ++j) {
      t.covered[static_cast<std::size_t>(1 + j)] += std::abs(dc(j)) < 2.0 * est->cog_sd(j) ? 1 : 0;
    }
  }
  report("joint torques (K1207i, 5 kg, 10 poses)", t, {"m", "cx", "cy", "cz"});
  CHECK(t.failures == 0);
  CHECK(t.mass_ok >= 0.95 * kTrials);
  CHECK(t.cog_ok >= 0.95 * kTrials);
  check_coverage(t);
}
