// Joint torque sensor calibration on synthetic data made with the RRC K1207i model and the
// gains and offsets of thesis Table 6-1, with sensor noise and integer counts: the known-load
// gain (eq. 5-4), the full-turn and partial-range offsets, and the joint least-squares fit each
// recover gain within 1 % and offset within 2 in lbf, and their reports say when a sweep is too
// short to trust.
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/calibration.hpp>

#include "support/budget.hpp"
#include "support/catch.hpp"

namespace {

namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using Arm = fs::Chain<fs::robots::RrcK1207i>;
using State = fs::ChainState<Arm>;
using JointVector = Arm::JointVector;
using Calibration = fs::JointTorqueCalibration<Arm::dof>;

Calibration thesis_calibration() {
  Calibration c;
  for (std::size_t i = 0; i < 7; ++i) {
    c.gain(static_cast<Eigen::Index>(i)) =
        fs::units::from_inlbf(fs::robots::RrcK1207iThesis::table_6_1[i].gain_inlbf_per_count);
    c.offset(static_cast<Eigen::Index>(i)) =
        fs::units::from_inlbf(fs::robots::RrcK1207iThesis::table_6_1[i].offset_inlbf);
  }
  return c;
}

JointVector from_deg(const std::array<double, 7>& d) {
  JointVector q;
  for (std::size_t i = 0; i < 7; ++i) {
    q(static_cast<Eigen::Index>(i)) = fs::units::from_deg(d[i]);
  }
  return q;
}

// Thesis configurations (rrc_collision_demo.md): joints 1, 3, 5 and joints 2, 4, 6.
const JointVector q_odd = from_deg({-90, 90, 0, -90, 0, -90, 0});
const JointVector q_even = from_deg({0, 90, 0, -90, 0, 0, 0});

// Where the bottle hangs: on link 6, 4.8 in from joint 6's axis along y6. In the even
// configuration this is a horizontal lever of 4.8 in about joint 6 (our reading of the thesis'
// "4.8 inches from joint 6").
const fs::Vector3 bottle_point(0.0, fs::units::from_in(4.8), 0.0);
constexpr int bottle_body = 6;

const double gain_tol = 0.01;                          // 1 %
const double offset_tol = fs::units::from_inlbf(2.0);  // 2 in lbf

// Synthetic RRC joint torque sensors: counts = round((tau - offset) / gain + noise).
struct SyntheticRrc {
  Calibration truth = thesis_calibration();
  double noise = 1.0;  // counts, 1 sigma
  std::mt19937 rng;

  explicit SyntheticRrc(unsigned seed) : rng(seed) {}

  // Holding torque of gravity with the chain model [N m].
  static JointVector gravity(const JointVector& q) {
    State s;
    REQUIRE(s.update(q));
    JointVector tau;
    REQUIRE(fs::gravity_torques(s, Arm::gravity_base(), fs::Payload{}, tau));
    return tau;
  }

  // Holding torque of a mass m hanging at a body point, independently of the chain's dynamics:
  // the derivative of its potential energy -m g . p(q) by central finite differences of
  // point_position (h = 1e-6 rad: truncation ~1e-12, rounding ~1e-10 of the torque).
  static JointVector hanging_torque(const JointVector& q,
                                    int body,
                                    const fs::Vector3& p,
                                    double m) {
    const double h = 1e-6;
    JointVector tau;
    for (Eigen::Index i = 0; i < Arm::dof; ++i) {
      JointVector qp = q;
      JointVector qm = q;
      qp(i) += h;
      qm(i) -= h;
      State sp;
      State sm;
      REQUIRE(sp.update(qp));
      REQUIRE(sm.update(qm));
      const fs::Vector3 dp =
          (fs::point_position(sp, body, p) - fs::point_position(sm, body, p)) / (2.0 * h);
      tau(i) = -m * Arm::gravity_base().dot(dp);
    }
    return tau;
  }

  JointVector counts(const JointVector& tau) {
    std::normal_distribution<double> n(0.0, noise);
    JointVector c;
    for (Eigen::Index i = 0; i < Arm::dof; ++i) {
      c(i) = std::round((tau(i) - truth.offset(i)) / truth.gain(i) + n(rng));
    }
    return c;
  }

  std::vector<JointVector> readings(const JointVector& tau, int n) {
    std::vector<JointVector> out;
    for (int k = 0; k < n; ++k) {
      out.push_back(counts(tau));
    }
    return out;
  }

  // Sweep of one joint from `from` to `to` [rad] in n samples, the others at q0.
  void sweep(const JointVector& q0,
             int joint,
             double from,
             double to,
             int n,
             std::vector<JointVector>& q,
             std::vector<JointVector>& c) {
    q.clear();
    c.clear();
    for (int k = 0; k < n; ++k) {
      JointVector x = q0;
      x(joint - 1) = from + (to - from) * static_cast<double>(k) / static_cast<double>(n - 1);
      q.push_back(x);
      c.push_back(counts(gravity(x)));
    }
  }
};

// The known-load procedure of the thesis: empty bottle, then full (1 kg more), in each
// configuration; returns the gains of joints 1..6.
struct KnownLoadRun {
  std::vector<fs::KnownLoadGain> odd;
  std::vector<fs::KnownLoadGain> even;
};

KnownLoadRun run_known_load(SyntheticRrc& rrc, int samples) {
  const double bottle = 0.05;  // empty bottle [kg] (test value; it cancels)
  const double water = 1.0;    // thesis: 1 kg
  KnownLoadRun run;
  for (const bool odd : {true, false}) {
    const JointVector& q = odd ? q_odd : q_even;
    const JointVector g = SyntheticRrc::gravity(q);
    const JointVector empty =
        g + SyntheticRrc::hanging_torque(q, bottle_body, bottle_point, bottle);
    const JointVector full =
        g + SyntheticRrc::hanging_torque(q, bottle_body, bottle_point, bottle + water);
    const auto before = rrc.readings(empty, samples);
    const auto loaded = rrc.readings(full, samples);
    State s;
    REQUIRE(s.update(q));
    auto r =
        fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, water}, before, loaded,
                                 odd ? std::vector<int>{1, 3, 5} : std::vector<int>{2, 4, 6});
    REQUIRE(r.has_value());
    (odd ? run.odd : run.even) = *r;
  }
  return run;
}

}  // namespace

TEST_CASE(
    "known-load gains (eq. 5-4) recover Table 6-1 within 1 % with the empty bottle "
    "cancelled",
    "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  rrc.noise = 0.5;
  // 200 s per reading at 50 Hz: joint 5 sees only ~3.5 counts of load, so its gain's 1-sigma
  // uncertainty is ~0.33 % after 100 s, right at the trust limit (3 sigma <= 1 %); with twice the
  // samples it is ~0.24 %, clear of the limit for any seed.
  const KnownLoadRun run = run_known_load(rrc, 10000);
  for (const auto* group : {&run.odd, &run.even}) {
    REQUIRE(group->size() == 3);
    for (const auto& r : *group) {
      INFO("joint " << r.joint << ": gain " << r.gain << ", model torque " << r.model_torque
                    << " N m, delta counts " << r.delta_counts << " +- " << r.delta_counts_std);
      CHECK_THAT(r.gain, WithinRel(rrc.truth.gain(r.joint - 1), gain_tol));
      CHECK(r.trusted);
      CHECK(r.message.empty());
      CHECK(3.0 * r.relative_uncertainty <= gain_tol);
    }
  }
  // Joint 6's lever in the even configuration is the full 4.8 in: 1 kg * g * 4.8 in.
  CHECK_THAT(std::abs(run.even[2].model_torque),
             WithinRel(fs::units::standard_gravity * fs::units::from_in(4.8), 1e-9));
}

TEST_CASE("known-load gains from few noisy readings are flagged as not trusted",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  rrc.noise = 2.0;
  const KnownLoadRun run = run_known_load(rrc, 50);
  // Joint 5 (odd configuration) sees only ~0.6 N m: 3.5 counts, against 2 counts of noise.
  const auto& j5 = run.odd[2];
  REQUIRE(j5.joint == 5);
  CHECK_FALSE(j5.trusted);
  CHECK(j5.message.find("uncertain") != std::string::npos);
  // Whatever is trusted is within tolerance.
  for (const auto* group : {&run.odd, &run.even}) {
    for (const auto& r : *group) {
      if (r.trusted) {
        CHECK_THAT(r.gain, WithinRel(rrc.truth.gain(r.joint - 1), gain_tol));
      }
    }
  }
}

TEST_CASE("known-load gain refuses a joint the load cannot turn and a load that changed nothing",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  State s;
  REQUIRE(s.update(q_odd));
  const JointVector g = SyntheticRrc::gravity(q_odd);
  const auto before = rrc.readings(g, 100);
  const auto loaded =
      rrc.readings(g + SyntheticRrc::hanging_torque(q_odd, bottle_body, bottle_point, 1.0), 100);
  SECTION("joint 6 in the odd configuration: no lever") {
    auto r = fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, 1.0}, before,
                                      loaded, {6});
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == fs::Errc::degenerate);
    CHECK(r.error().message.find("lever") != std::string::npos);
  }
  SECTION("no change in counts") {
    auto r = fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, 1.0}, before,
                                      before, {1});
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == fs::Errc::degenerate);
    CHECK(r.error().message.find("is the load hanging") != std::string::npos);
  }
  SECTION("bad arguments") {
    CHECK(fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, 0.0}, before, loaded,
                                   {1})
              .code() == fs::Errc::invalid_argument);
    CHECK(fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, 1.0}, before, loaded,
                                   {8})
              .code() == fs::Errc::invalid_argument);
    CHECK(
        fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, 1.0}, {}, loaded, {1})
            .code() == fs::Errc::too_few_samples);
    State invalid;
    CHECK(fs::gain_from_known_load(invalid, fs::KnownLoad{bottle_body, bottle_point, 1.0}, before,
                                   loaded, {1})
              .code() == fs::Errc::invalid_argument);
  }
}

TEST_CASE("full-turn sweeps of joints 1, 3, 5 recover the offsets within 2 in lbf",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  for (const int j : {1, 3, 5}) {
    rrc.sweep(q_odd, j, -std::numbers::pi, std::numbers::pi, 3601, q, c);  // 0.1 deg steps
    const auto r = fs::offset_from_full_sweep(q, c, j, rrc.truth.gain(j - 1));
    REQUIRE(r.has_value());
    INFO("joint " << j << ": " << r->message);
    CHECK_THAT(r->offset, WithinAbs(rrc.truth.offset(j - 1), offset_tol));
    CHECK(r->trusted);
    CHECK(3.0 * r->offset_std <= 0.1);
    CHECK_THAT(r->coverage, WithinAbs(2.0 * std::numbers::pi, 1e-9));
    // The amplitude is the model's gravity-torque amplitude in counts.
    double amp = 0.0;
    for (const auto& x : q) {
      amp = std::max(amp, std::abs(SyntheticRrc::gravity(x)(j - 1)));
    }
    CHECK_THAT(r->amplitude, WithinRel(amp / std::abs(rrc.truth.gain(j - 1)), 0.01));
  }
}

TEST_CASE("a full-turn sweep that is too short is reported as not trusted",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  rrc.sweep(q_odd, 3, fs::units::from_deg(-60.0), fs::units::from_deg(60.0), 1201, q, c);
  const auto r = fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2));
  REQUIRE(r.has_value());
  CHECK_FALSE(r->trusted);
  CHECK(r->message.find("too short to trust") != std::string::npos);
  SECTION("another joint moving during the sweep is refused") {
    q[100](1) += fs::units::from_deg(2.0);
    const auto bad = fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2));
    REQUIRE_FALSE(bad.has_value());
    CHECK(bad.error().message.find("joint 2 moved") != std::string::npos);
  }
  SECTION("a joint that hardly moved cannot be fitted") {
    rrc.sweep(q_odd, 3, 0.0, 1e-9, 50, q, c);
    CHECK(fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2)).code() ==
          fs::Errc::ill_conditioned);
  }
}

TEST_CASE(
    "the partial-range method (extremum, 90 deg step, slope check) recovers the offsets "
    "of joints 2, 4, 6 within their +-120 deg limits",
    "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  for (const int j : {2, 4, 6}) {
    rrc.sweep(q_even, j, fs::units::from_deg(-120.0), fs::units::from_deg(120.0), 4801, q, c);
    const auto r = fs::offset_from_extremum(q, c, j, rrc.truth.gain(j - 1));
    REQUIRE(r.has_value());
    INFO("joint " << j << ": extremum " << fs::units::to_deg(r->q_extremum) << " deg, zero "
                  << fs::units::to_deg(r->q_zero) << " deg, " << r->message);
    CHECK_THAT(r->offset, WithinAbs(rrc.truth.offset(j - 1), offset_tol));
    CHECK(r->trusted);
    CHECK_THAT(r->slope_ratio, WithinAbs(1.0, fs::SweepOptions{}.slope_tolerance));
    CHECK_THAT(std::abs(std::abs(r->q_zero - r->q_extremum) - std::numbers::pi / 2.0),
               WithinAbs(0.0, 1e-12));
    // At q_zero the model's gravity torque about the joint is zero (within the angle error).
    JointVector x = q_even;
    x(j - 1) = r->q_zero;
    const double tau0 = SyntheticRrc::gravity(x)(j - 1);
    CHECK_THAT(tau0, WithinAbs(0.0, offset_tol));
  }
}

TEST_CASE(
    "the partial-range method refuses sweeps without an interior extremum or the 90 deg "
    "point, and flags a curve that is not one cycle per turn",
    "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  // Joint 2's gravity torque peaks at about +34 deg in the even configuration.
  SECTION("monotonic part only") {
    rrc.sweep(q_even, 2, fs::units::from_deg(-120.0), fs::units::from_deg(0.0), 1201, q, c);
    const auto r = fs::offset_from_extremum(q, c, 2, rrc.truth.gain(1));
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().message.find("no interior extremum") != std::string::npos);
  }
  SECTION("extremum inside, but 90 deg from it out of reach") {
    rrc.sweep(q_even, 2, fs::units::from_deg(-20.0), fs::units::from_deg(100.0), 1201, q, c);
    const auto r = fs::offset_from_extremum(q, c, 2, rrc.truth.gain(1));
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().message.find("does not reach 90 deg") != std::string::npos);
  }
  SECTION("two cycles per turn: the slope check fails") {
    rrc.sweep(q_even, 2, fs::units::from_deg(-120.0), fs::units::from_deg(120.0), 4801, q, c);
    for (std::size_t k = 0; k < q.size(); ++k) {
      c[k](1) = std::round(500.0 * std::cos(2.0 * q[k](1)));
    }
    const auto r = fs::offset_from_extremum(q, c, 2, rrc.truth.gain(1));
    REQUIRE(r.has_value());
    CHECK_FALSE(r->trusted);
    CHECK(r->message.find("not one cycle per turn") != std::string::npos);
  }
}

TEST_CASE("the thesis procedure end to end: known-load gains, then sweep offsets with those gains",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  rrc.noise = 0.5;
  const KnownLoadRun run = run_known_load(rrc, 5000);
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  for (const auto* group : {&run.odd, &run.even}) {
    for (const auto& g : *group) {
      const int j = g.joint;
      const bool odd = j % 2 == 1;
      if (odd) {
        rrc.sweep(q_odd, j, -std::numbers::pi, std::numbers::pi, 3601, q, c);
      } else {
        rrc.sweep(q_even, j, fs::units::from_deg(-120.0), fs::units::from_deg(120.0), 4801, q, c);
      }
      const auto r = odd ? fs::offset_from_full_sweep(q, c, j, g.gain)
                         : fs::offset_from_extremum(q, c, j, g.gain);
      REQUIRE(r.has_value());
      INFO("joint " << j);
      CHECK_THAT(g.gain, WithinRel(rrc.truth.gain(j - 1), gain_tol));
      CHECK_THAT(r->offset, WithinAbs(rrc.truth.offset(j - 1), offset_tol));
    }
  }
}

namespace {

// A slow motion through the workspace: every joint oscillates about the even configuration
// with its own amplitude, frequency and phase (inside the +-120 / +-180 deg working limits).
void slow_motion(SyntheticRrc& rrc,
                 double amplitude_deg,
                 int n,
                 std::vector<JointVector>& q,
                 std::vector<JointVector>& c) {
  q.clear();
  c.clear();
  const std::array<double, 7> freq{0.011, 0.017, 0.013, 0.019, 0.023, 0.029, 0.031};  // Hz
  const std::array<double, 7> phase{0.3, 1.1, 2.0, 0.7, 1.9, 2.7, 0.1};
  const std::array<double, 7> scale{1.0, 0.5, 1.0, 0.5, 1.0, 0.5, 1.0};
  for (int k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / 50.0;  // 50 Hz
    JointVector x = q_even;
    for (std::size_t i = 0; i < 7; ++i) {
      x(static_cast<Eigen::Index>(i)) += fs::units::from_deg(amplitude_deg * scale[i]) *
                                         std::sin(2.0 * std::numbers::pi * freq[i] * t + phase[i]);
    }
    q.push_back(x);
    c.push_back(rrc.counts(SyntheticRrc::gravity(x)));
  }
}

}  // namespace

TEST_CASE("the joint least-squares fit recovers every calibrated joint from one slow motion",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  slow_motion(rrc, 150.0, 6000, q, c);  // two minutes at 50 Hz
  const auto rep = fs::fit_joint_gains_offsets(Arm{}, q, c);
  REQUIRE(rep.has_value());
  CHECK(rep->samples == 6000);
  for (int j = 1; j <= 6; ++j) {
    const fs::JointFit& f = rep->joints[static_cast<std::size_t>(j - 1)];
    INFO("joint " << j << ": " << f.message << " excitation " << f.excitation << " N m, ratio "
                  << f.excitation_ratio << ", cond " << f.condition_number);
    CHECK(f.identifiable);
    CHECK(f.trusted);
    CHECK_THAT(f.gain, WithinRel(rrc.truth.gain(j - 1), gain_tol));
    CHECK_THAT(f.offset, WithinAbs(rrc.truth.offset(j - 1), offset_tol));
    CHECK(rep->calibration.gain(j - 1) == f.gain);
    CHECK(rep->calibration.offset(j - 1) == f.offset);
    // Residual: 1 count of noise plus quantisation, in N m.
    CHECK(f.residual_rms < 1.5 * std::abs(rrc.truth.gain(j - 1)));
    CHECK(f.condition_number >= 1.0);
  }
  // Joint 7 carries no gravity torque (link 7's CoG is on its axis, no tool): not identifiable,
  // the prior is kept and the report says so.
  const fs::JointFit& j7 = rep->joints[6];
  CHECK_FALSE(j7.identifiable);
  CHECK_FALSE(j7.trusted);
  CHECK(j7.message.find("not identifiable") != std::string::npos);
  CHECK(rep->calibration.gain(6) == 1.0);
  CHECK_FALSE(rep->all_trusted());
}

TEST_CASE(
    "the joint least-squares fit says when a motion is too short to trust, and what it "
    "trusts is right",
    "[sensors][calibration][joint]") {
  SyntheticRrc rrc(Catch::rngSeed());
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  SECTION("a 0.5 deg wiggle") {
    slow_motion(rrc, 0.5, 500, q, c);
    const auto rep = fs::fit_joint_gains_offsets(Arm{}, q, c);
    REQUIRE(rep.has_value());
    for (int j = 1; j <= 6; ++j) {
      const fs::JointFit& f = rep->joints[static_cast<std::size_t>(j - 1)];
      INFO(f.message);
      CHECK_FALSE(f.trusted);
      CHECK(f.message.find("too short") != std::string::npos);
    }
  }
  SECTION("whatever any motion length trusts is within tolerance") {
    int trusted = 0;
    int untrusted = 0;
    for (const double amp : {0.5, 2.0, 5.0, 15.0, 40.0, 90.0}) {
      slow_motion(rrc, amp, 2000, q, c);
      const auto rep = fs::fit_joint_gains_offsets(Arm{}, q, c);
      REQUIRE(rep.has_value());
      for (int j = 1; j <= 6; ++j) {
        const fs::JointFit& f = rep->joints[static_cast<std::size_t>(j - 1)];
        if (!f.trusted) {
          ++untrusted;
          CHECK_FALSE(f.message.empty());
          continue;
        }
        ++trusted;
        INFO("amplitude " << amp << " deg, joint " << j);
        CHECK_THAT(f.gain, WithinRel(rrc.truth.gain(j - 1), gain_tol));
        CHECK_THAT(f.offset, WithinAbs(rrc.truth.offset(j - 1), offset_tol));
      }
    }
    CHECK(trusted > 0);
    CHECK(untrusted > 0);
  }
  SECTION("mismatched and non-finite input is refused") {
    slow_motion(rrc, 10.0, 100, q, c);
    c.pop_back();
    CHECK(fs::fit_joint_gains_offsets(Arm{}, q, c).code() == fs::Errc::invalid_argument);
    c.push_back(c.back());
    c[3](2) = std::nan("");
    CHECK(fs::fit_joint_gains_offsets(Arm{}, q, c).code() == fs::Errc::not_finite);
  }
}

TEST_CASE("joint torque calibration applies torque = gain * counts + offset (eq. 5-1)",
          "[sensors][calibration][joint]") {
  const Calibration cal = thesis_calibration();
  JointVector counts;
  counts << 100, -50, 0, 10, 20, -30, 5;
  const JointVector tau = cal.torque(counts);
  // Joint 1 by hand: -1.3 * 100 - 150 = -280 in lbf.
  CHECK_THAT(tau(0), WithinAbs(fs::units::from_inlbf(-280.0), 1e-12));
  // Joint 2: -1.23 * -50 + 120 = 181.5 in lbf.
  CHECK_THAT(tau(1), WithinAbs(fs::units::from_inlbf(181.5), 1e-12));
}

// ==== probe cases: dead sensors, few samples, local disturbances ================================

namespace {

// Monte-Carlo trials: slow builds (sanitizers, Debug) run several times slower, so they use a
// quarter of the trials (enough for the large effects; they exist to catch memory and UB
// errors). Fixed seeds, independent of Catch's --rng-seed, so the figures quoted in the test
// names and comments are reproducible.
constexpr int mc_scale = forcesense::test::trials(1, 4);

// Counts of a sweep from precomputed gravity torques, with noise and integer quantisation.
std::vector<JointVector> noisy_counts(SyntheticRrc& rrc, const std::vector<JointVector>& tau) {
  std::vector<JointVector> c;
  c.reserve(tau.size());
  for (const auto& t : tau) {
    c.push_back(rrc.counts(t));
  }
  return c;
}

// Joint samples of a sweep of one joint and the model gravity torques along it.
void sweep_torques(const JointVector& q0,
                   int joint,
                   double from,
                   double to,
                   int n,
                   std::vector<JointVector>& q,
                   std::vector<JointVector>& tau) {
  q.clear();
  tau.clear();
  for (int k = 0; k < n; ++k) {
    JointVector x = q0;
    x(joint - 1) = from + (to - from) * static_cast<double>(k) / static_cast<double>(n - 1);
    q.push_back(x);
    tau.push_back(SyntheticRrc::gravity(x));
  }
}

// Angles in [-180, 180) deg where the model's gravity torque about `joint` changes sign.
std::vector<double> zero_torque_angles(const JointVector& q0, int joint) {
  std::vector<double> zeros;
  JointVector x = q0;
  double prev_q = -std::numbers::pi;
  x(joint - 1) = prev_q;
  double prev = SyntheticRrc::gravity(x)(joint - 1);
  for (int k = 1; k <= 3600; ++k) {
    const double qk = -std::numbers::pi + 2.0 * std::numbers::pi * k / 3600.0;
    x(joint - 1) = qk;
    const double t = SyntheticRrc::gravity(x)(joint - 1);
    if ((prev < 0.0) != (t < 0.0)) {
      zeros.push_back(prev_q + (qk - prev_q) * prev / (prev - t));
    }
    prev = t;
    prev_q = qk;
  }
  return zeros;
}

}  // namespace

TEST_CASE("a sweep offset that overflows the double range is refused by both sweep methods",
          "[sensors][calibration][joint][probe]") {
  // Found by the calibration fuzz target: a gain of 7.7e262 N m per count and a sinusoid of
  // 1.5e65 counts pass every check, and -gain x zero-torque counts is -Inf. Counts and gain
  // are finite, so only the product shows the overflow.
  SyntheticRrc rrc(20261215U);
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  const double gain = 7.65e262;
  SECTION("full turn") {
    rrc.sweep(q_odd, 3, -std::numbers::pi, std::numbers::pi, 3601, q, c);
    for (std::size_t k = 0; k < q.size(); ++k) {
      c[k](2) = 1e60 + 1.5e65 * std::sin(q[k](2));
    }
    const auto r = fs::offset_from_full_sweep(q, c, 3, gain);
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == fs::Errc::not_finite);
    CHECK(r.error().message.find("overflow") != std::string::npos);
    // The same sweep with a sane gain is a result with finite figures.
    const auto sane = fs::offset_from_full_sweep(q, c, 3, 1e-250);
    REQUIRE(sane.has_value());
    CHECK(std::isfinite(sane->offset));
  }
  SECTION("partial range") {
    rrc.sweep(q_even, 2, fs::units::from_deg(-120.0), fs::units::from_deg(120.0), 4801, q, c);
    for (std::size_t k = 0; k < q.size(); ++k) {
      c[k](1) = 1e60 + 1.5e65 * std::cos(q[k](1));
    }
    const auto r = fs::offset_from_extremum(q, c, 2, gain);
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == fs::Errc::not_finite);
    CHECK(r.error().message.find("overflow") != std::string::npos);
  }
}

TEST_CASE("a dead sensor (constant counts over the sweep) is refused by both sweep methods",
          "[sensors][calibration][joint][probe]") {
  SyntheticRrc rrc(20261215U);
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  SECTION("full turn, exactly constant") {
    rrc.sweep(q_odd, 3, -std::numbers::pi, std::numbers::pi, 3601, q, c);
    for (auto& x : c) {
      x(2) = 417.0;
    }
    const auto r = fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2));
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == fs::Errc::degenerate);
    CHECK(r.error().message.find("no gravity sinusoid") != std::string::npos);
  }
  SECTION("partial range, exactly constant") {
    rrc.sweep(q_even, 2, fs::units::from_deg(-120.0), fs::units::from_deg(120.0), 4801, q, c);
    for (auto& x : c) {
      x(1) = -93.0;
    }
    const auto r = fs::offset_from_extremum(q, c, 2, rrc.truth.gain(1));
    REQUIRE_FALSE(r.has_value());
    CHECK(r.code() == fs::Errc::degenerate);
  }
  SECTION("a dead sensor with 2 counts of noise is never trusted") {
    std::mt19937 rng(7U);
    std::normal_distribution<double> noise(0.0, 2.0);
    int refused = 0;
    for (int trial = 0; trial < 20; ++trial) {
      rrc.sweep(q_odd, 3, -std::numbers::pi, std::numbers::pi, 3601, q, c);
      for (auto& x : c) {
        x(2) = std::round(417.0 + noise(rng));
      }
      const auto full = fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2));
      refused += full.has_value() ? 0 : 1;
      if (full.has_value()) {
        CHECK_FALSE(full->trusted);
        CHECK(full->message.find("amplitude") != std::string::npos);
      }
      std::vector<JointVector> qp;
      std::vector<JointVector> cp;
      for (std::size_t k = 0; k < q.size(); ++k) {
        if (std::abs(q[k](2)) <= fs::units::from_deg(120.0)) {
          qp.push_back(q[k]);
          cp.push_back(c[k]);
        }
      }
      const auto part = fs::offset_from_extremum(qp, cp, 3, rrc.truth.gain(2));
      if (part.has_value()) {
        CHECK_FALSE(part->trusted);
      }
    }
    CHECK(refused > 0);
  }
}

namespace {

struct KnownLoadStats {
  int trials = 0;
  int trusted = 0;
  int trusted_off = 0;  // trusted and more than 1 % off
  int off = 0;          // more than 1 % off, trusted or not
  int with_reason = 0;  // untrusted with a message
};

// The probe's known-load case: 5 kg at the bottle point, even configuration, joint 2, 2 counts
// of noise, `samples` samples per reading.
KnownLoadStats known_load_monte_carlo(int samples, int trials, double stated_noise) {
  SyntheticRrc rrc(20261215U + static_cast<unsigned>(samples));
  rrc.noise = 2.0;
  const double mass = 5.0;
  const JointVector g = SyntheticRrc::gravity(q_even);
  const JointVector loaded_tau =
      g + SyntheticRrc::hanging_torque(q_even, bottle_body, bottle_point, mass);
  State s;
  REQUIRE(s.update(q_even));
  fs::KnownLoadOptions opt;
  opt.noise_sd = stated_noise;
  KnownLoadStats st;
  for (int t = 0; t < trials; ++t) {
    const auto before = rrc.readings(g, samples);
    const auto loaded = rrc.readings(loaded_tau, samples);
    const auto r = fs::gain_from_known_load(s, fs::KnownLoad{bottle_body, bottle_point, mass},
                                            before, loaded, {2}, opt);
    REQUIRE(r.has_value());
    const fs::KnownLoadGain& k = r->front();
    const bool off = std::abs(k.gain / rrc.truth.gain(1) - 1.0) > gain_tol;
    ++st.trials;
    st.off += off ? 1 : 0;
    if (k.trusted) {
      ++st.trusted;
      st.trusted_off += off ? 1 : 0;
    } else if (!k.message.empty()) {
      ++st.with_reason;
    }
  }
  return st;
}

}  // namespace

TEST_CASE(
    "known-load gains from 1, 2 or 3 samples per reading are not trusted unless they are right "
    "(5 kg on joint 2, 2 counts of noise)",
    "[sensors][calibration][joint][probe]") {
  const int trials = 2000 / mc_scale;
  SECTION("one sample per reading, no stated noise: never trusted, and says why") {
    const KnownLoadStats st = known_load_monte_carlo(1, trials, 0.0);
    CHECK(st.trusted == 0);
    CHECK(st.with_reason == st.trials);
    // The probe's figure: about a quarter of these gains are more than 1 % off.
    CHECK(st.off > trials / 8);
  }
  // With 2 or 3 samples per reading the gain's true 3 sigma is 4-5 % here: nothing may be
  // trusted (2000 trials: none are). From 5 to 20 samples the true 3 sigma falls from 2.6 % to
  // 0.95 %, where some trusted results are expected; among them at most 1 % may be off.
  for (const int samples : {2, 3, 5, 10, 20}) {
    DYNAMIC_SECTION(samples << " samples per reading: trusted results are within 1 %") {
      const KnownLoadStats st = known_load_monte_carlo(samples, trials, 0.0);
      INFO(st.trusted << " of " << st.trials << " trusted, " << st.trusted_off
                      << " of them more than 1 % off; " << st.off << " off in all");
      CHECK(st.trusted_off * 100 <= st.trusted);
      CHECK(st.trusted + st.with_reason == st.trials);
      if (samples <= 3) {
        CHECK(st.trusted == 0);
        CHECK(st.off > 0);  // the case is a hard one: many estimates are off
      }
    }
  }
  SECTION("one sample per reading with the noise stated: trusted only when precise enough") {
    const KnownLoadStats st = known_load_monte_carlo(1, trials, 2.0);
    INFO(st.trusted << " of " << st.trials << " trusted, " << st.trusted_off << " off");
    CHECK(st.trusted == 0);  // 3 sigma is ~4 % here: the stated noise says so
  }
  SECTION("enough samples per reading are trusted and right") {
    const KnownLoadStats st = known_load_monte_carlo(50, trials / 4, 0.0);
    INFO(st.trusted << " of " << st.trials << " trusted, " << st.trusted_off << " off");
    CHECK(st.trusted * 10 >= st.trials * 9);
    CHECK(st.trusted_off * 100 <= st.trusted);
  }
}

TEST_CASE(
    "a +50-count plateau at both zero-torque angles is never trusted by the partial-range "
    "method, while clean sweeps are",
    "[sensors][calibration][joint][probe]") {
  constexpr int joint = 2;
  const int trials = 50 / mc_scale;
  SyntheticRrc rrc(20261216U);
  rrc.noise = 2.0;
  const double truth = rrc.truth.offset(joint - 1);
  int plateau_trusted = 0;
  int clean_trusted = 0;
  double clean_worst = 0.0;
  // The even configuration, and the arm stretched (joint 4 at 0): a larger gravity amplitude,
  // against which the plateau's edges no longer stand out in the slope check.
  for (const JointVector& q0 : {q_even, from_deg({0, 90, 0, 0, 0, 0, 0})}) {
    std::vector<JointVector> q;
    std::vector<JointVector> tau;
    sweep_torques(q0, joint, fs::units::from_deg(-120.0), fs::units::from_deg(120.0), 9601, q, tau);
    const std::vector<double> zeros = zero_torque_angles(q0, joint);
    REQUIRE(zeros.size() == 2);
    for (int t = 0; t < trials; ++t) {
      std::vector<JointVector> c = noisy_counts(rrc, tau);
      const auto clean = fs::offset_from_extremum(q, c, joint, rrc.truth.gain(joint - 1));
      REQUIRE(clean.has_value());
      if (clean->trusted) {
        ++clean_trusted;
        clean_worst = std::max(clean_worst, std::abs(clean->offset - truth));
      }
      // Half-widths of 10 deg (the line fit's window lies inside the plateau) and 5 deg (its
      // edges fall inside the window).
      for (const double half_width : {10.0, 5.0}) {
        std::vector<JointVector> cp = c;
        for (std::size_t k = 0; k < q.size(); ++k) {
          for (const double z : zeros) {
            if (std::abs(q[k](joint - 1) - z) <= fs::units::from_deg(half_width)) {
              cp[k](joint - 1) += 50.0;
            }
          }
        }
        const auto r = fs::offset_from_extremum(q, cp, joint, rrc.truth.gain(joint - 1));
        REQUIRE(r.has_value());
        INFO("trial " << t << ", half-width " << half_width << " deg: offset error "
                      << fs::units::to_inlbf(r->offset - truth) << " in lbf, " << r->message);
        // The plateau shifts the zero-torque reading by its full height: ~61 in lbf.
        CHECK(std::abs(r->offset - truth) > fs::units::from_inlbf(30.0));
        CHECK_FALSE(r->trusted);
        CHECK(r->message.find("deviate from the gravity sinusoid") != std::string::npos);
        plateau_trusted += r->trusted ? 1 : 0;
      }
    }
  }
  CHECK(plateau_trusted == 0);
  INFO(clean_trusted << " of " << 2 * trials << " clean sweeps trusted, worst error "
                     << fs::units::to_inlbf(clean_worst) << " in lbf");
  CHECK(clean_trusted * 10 >= 2 * trials * 9);
  CHECK(clean_worst <= offset_tol);
}

TEST_CASE("a local disturbance in a full-turn sweep is not trusted",
          "[sensors][calibration][joint]") {
  SyntheticRrc rrc(20261217U);
  rrc.noise = 2.0;
  std::vector<JointVector> q;
  std::vector<JointVector> c;
  rrc.sweep(q_odd, 3, -std::numbers::pi, std::numbers::pi, 3601, q, c);
  const auto clean = fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2));
  REQUIRE(clean.has_value());
  INFO(clean->message);
  CHECK(clean->trusted);
  CHECK_THAT(clean->residual_ratio, WithinAbs(1.0, 0.2));
  CHECK_THAT(clean->noise_sd, WithinRel(std::sqrt(4.0 + 1.0 / 12.0), 0.1));
  for (std::size_t k = 0; k < q.size(); ++k) {
    if (std::abs(q[k](2) - fs::units::from_deg(40.0)) <= fs::units::from_deg(10.0)) {
      c[k](2) += 50.0;
    }
  }
  const auto r = fs::offset_from_full_sweep(q, c, 3, rrc.truth.gain(2));
  REQUIRE(r.has_value());
  CHECK_FALSE(r->trusted);
  CHECK(r->message.find("deviate from the gravity sinusoid") != std::string::npos);
  CHECK_THAT(fs::units::to_deg(r->q_max_deviation), WithinAbs(40.0, 10.0));
}
