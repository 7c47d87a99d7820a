// identify_friction on synthetic free-motion logs of the RRC K1207i: torques from the chain's
// inverse dynamics with a payload, plus known Coulomb and viscous friction, plus Gaussian noise.
// The estimates must lie within their stated standard deviations (one log, and a 200-trial Monte
// Carlo with a fixed seed), the noise must be estimated from the residuals, and logs that do not
// excite both terms must be refused with the joint and the reason named.
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/isolation/friction.hpp>
#include <forcesense/isolation/friction_fit.hpp>

#include "support/catch.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinRel;

namespace {

using JV = ft::K1207i::JointVector;
using Sample = fs::FrictionLogSample<7>;
constexpr int samples = 1000;
constexpr double dt = 0.02;  // [s]

fs::JointFriction<7> true_friction() {
  fs::JointFriction<7> f;
  f.coulomb << 3.0, 2.5, 2.0, 1.5, 1.0, 0.6, 0.4;
  f.viscous << 1.2, 1.0, 0.8, 0.6, 0.4, 0.3, 0.2;
  f.v_smooth.setConstant(0.02);
  return f;
}

const fs::Payload kPayload{2.0, fs::Vector3(0.01, 0.0, 0.08)};

/// q, qd, qdd of joint i at time t: two sines, so that the velocity changes sign and speed.
void excite(int i, double t, double& q, double& qd, double& qdd) {
  const double w = 0.8 + 0.13 * i;
  const double a = 0.4;
  const double b = 0.15;
  const double phi = 0.7 * i;
  q = 0.2 * i - 0.5 + a * std::sin(w * t) + b * std::sin(2.7 * w * t + phi);
  qd = a * w * std::cos(w * t) + 2.7 * b * w * std::cos(2.7 * w * t + phi);
  qdd = -a * w * w * std::sin(w * t) - 7.29 * b * w * w * std::sin(2.7 * w * t + phi);
}

/// A log whose torques are the rigid-body model, `friction` and noise of `sigma` [N m].
template <class Rng>
std::vector<Sample> make_log(const std::vector<Sample>& motion,
                             const fs::JointFriction<7>& friction,
                             const JV& sigma,
                             Rng& rng) {
  std::vector<Sample> log = motion;
  ft::K1207iState state;
  std::normal_distribution<double> noise(0.0, 1.0);
  for (auto& s : log) {
    REQUIRE(state.update(s.q));
    JV tau;
    REQUIRE(fs::inverse_dynamics(state, s.qd, s.qdd, ft::K1207i::gravity_base(), kPayload, tau));
    for (int i = 0; i < 7; ++i) {
      tau(i) += sigma(i) * noise(rng);
    }
    s.tau = tau + friction.torque(s.qd);
  }
  return log;
}

std::vector<Sample> exciting_motion() {
  std::vector<Sample> m(samples);
  for (int k = 0; k < samples; ++k) {
    for (int i = 0; i < 7; ++i) {
      excite(i, dt * k, m[static_cast<std::size_t>(k)].q(i), m[static_cast<std::size_t>(k)].qd(i),
             m[static_cast<std::size_t>(k)].qdd(i));
    }
  }
  return m;
}

const JV sigma = (JV() << 0.2, 0.2, 0.15, 0.1, 0.1, 0.05, 0.05).finished();

}  // namespace

TEST_CASE(
    "identify_friction recovers known friction within its stated sigmas and estimates the "
    "noise from the residuals",
    "[isolation][friction][fit]") {
  std::mt19937 rng(7U);
  const fs::JointFriction<7> truth = true_friction();
  const auto log = make_log(exciting_motion(), truth, sigma, rng);
  const auto fit =
      fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), truth.v_smooth, kPayload);
  REQUIRE(fit.has_value());
  CHECK(fit->samples == samples);
  for (int i = 0; i < 7; ++i) {
    INFO("joint " << i + 1 << ": Fc " << fit->model.coulomb(i) << " +- " << fit->coulomb_sd(i)
                  << ", Fv " << fit->model.viscous(i) << " +- " << fit->viscous_sd(i) << ", noise "
                  << fit->noise(i) << ", condition " << fit->condition(i));
    CHECK(std::abs(fit->model.coulomb(i) - truth.coulomb(i)) < 3.0 * fit->coulomb_sd(i));
    CHECK(std::abs(fit->model.viscous(i) - truth.viscous(i)) < 3.0 * fit->viscous_sd(i));
    CHECK(fit->coulomb_sd(i) > 0.0);
    CHECK(fit->viscous_sd(i) > 0.0);
    CHECK_THAT(fit->noise(i), WithinRel(sigma(i), 0.1));  // estimated, not given
    CHECK_THAT(fit->rms(i), WithinRel(sigma(i), 0.1));
    CHECK(fit->model.v_smooth(i) == truth.v_smooth(i));
  }
  CHECK(fit->model.valid());
}

TEST_CASE("identify_friction's sigmas hold in a 200-trial Monte Carlo",
          "[isolation][friction][fit][montecarlo]") {
  std::mt19937 rng(20261215U);
  const fs::JointFriction<7> truth = true_friction();
  const auto motion = exciting_motion();
  constexpr int trials = 200;
  Eigen::Matrix<int, 7, 2> within = Eigen::Matrix<int, 7, 2>::Zero();
  for (int t = 0; t < trials; ++t) {
    const auto log = make_log(motion, truth, sigma, rng);
    const auto fit =
        fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), truth.v_smooth, kPayload);
    REQUIRE(fit.has_value());
    for (int i = 0; i < 7; ++i) {
      within(i, 0) += std::abs(fit->model.coulomb(i) - truth.coulomb(i)) < 2.0 * fit->coulomb_sd(i);
      within(i, 1) += std::abs(fit->model.viscous(i) - truth.viscous(i)) < 2.0 * fit->viscous_sd(i);
    }
  }
  const Eigen::Vector2d pooled = within.cast<double>().colwise().sum() / (7.0 * trials);
  INFO("fraction of trials with |error| < 2 sigma, per joint (Fc, Fv):\n"
       << within.cast<double>() / trials << "\npooled " << pooled.transpose());
  CHECK(pooled(0) > 0.90);
  CHECK(pooled(0) < 0.99);
  CHECK(pooled(1) > 0.90);
  CHECK(pooled(1) < 0.99);
  CHECK(within.minCoeff() >= static_cast<int>(0.85 * trials));
}

TEST_CASE("identify_friction refuses logs that do not excite both terms, naming the joint",
          "[isolation][friction][fit]") {
  std::mt19937 rng(3U);
  const fs::JointFriction<7> truth = true_friction();
  auto motion = exciting_motion();

  SECTION("one direction of motion only") {
    for (int k = 0; k < samples; ++k) {
      const double t = dt * k;
      auto& s = motion[static_cast<std::size_t>(k)];
      s.q(2) = 0.5 * t + 0.2 * std::sin(t);
      s.qd(2) = 0.5 + 0.2 * std::cos(t);  // always > 0, speed varies
      s.qdd(2) = -0.2 * std::sin(t);
    }
    const auto log = make_log(motion, truth, sigma, rng);
    const auto fit =
        fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), truth.v_smooth, kPayload);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::degenerate);
    CHECK(fit.error().message.find("joint 3") != std::string::npos);
    CHECK(fit.error().message.find("one direction") != std::string::npos);
  }
  SECTION("a nearly constant speed") {
    double q = 0.0;
    for (int k = 0; k < samples; ++k) {
      auto& s = motion[static_cast<std::size_t>(k)];
      const double v = ((k / 100) % 2 == 0) ? 0.6 : -0.6;  // back and forth at 0.6 rad/s
      s.q(1) = q;
      s.qd(1) = v;
      s.qdd(1) = 0.0;
      q += v * dt;
    }
    const auto log = make_log(motion, truth, sigma, rng);
    const auto fit =
        fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), truth.v_smooth, kPayload);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::degenerate);
    CHECK(fit.error().message.find("joint 2") != std::string::npos);
    CHECK(fit.error().message.find("nearly constant") != std::string::npos);
  }
  SECTION("too few samples") {
    motion.resize(9);
    const auto log = make_log(motion, truth, sigma, rng);
    const auto fit =
        fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), truth.v_smooth, kPayload);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::too_few_samples);
  }
  SECTION("a non-finite sample") {
    auto log = make_log(motion, truth, sigma, rng);
    log[17].tau(4) = std::numeric_limits<double>::quiet_NaN();
    const auto fit =
        fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), truth.v_smooth, kPayload);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::not_finite);
    CHECK(fit.error().message.find("sample 17") != std::string::npos);
  }
  SECTION("a smoothing velocity that is not > 0") {
    const auto log = make_log(motion, truth, sigma, rng);
    JV vs = truth.v_smooth;
    vs(5) = 0.0;
    const auto fit =
        fs::identify_friction(ft::K1207i{}, std::span<const Sample>(log), vs, kPayload);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::invalid_argument);
    CHECK(fit.error().message.find("joint 6") != std::string::npos);
  }
}
