// Detectability (safety/sensitivity.hpp, force_limits.hpp): the exact worst case against a
// brute-force search over a dense direction grid (with local refinement) on random configurations
// of every robot in include/forcesense/robots, a hand-computed two-component case, rank-deficient
// maps, NaN inputs, the thesis' end-effector check on the RRC K1207i, the detectability map and the
// ISO/TS 15066 table.
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/barrett_bh8.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/safety/force_limits.hpp>
#include <forcesense/safety/sensitivity.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"
#include "support/numbers.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

namespace {

using forcesense::test::inf;

// Thesis Table 6-4 (shared/data/thesis/rrc_k1207i_thresholds.csv) [in lbf]; joint 7 unused.
ft::K1207i::JointVector table_6_4_thresholds() {
  ft::K1207i::JointVector t;
  t << 200, 100, 60, 90, 10, 10, inf;
  return t.unaryExpr([](double v) { return fs::units::from_inlbf(v); });
}

// F(u) written out independently of the header: min over monitored rows of factor thr / |a.u|.
template <int N>
double along_reference(const Eigen::Matrix<double, N, 3>& A,
                       const Eigen::Matrix<double, N, 1>& thr,
                       const fs::Vector3& u,
                       double factor) {
  double best = inf;
  for (int i = 0; i < N; ++i) {
    const double s = std::abs(A.row(i).dot(u.normalized()));
    if (std::isfinite(thr(i)) && s > 0.0) {
      best = std::min(best, factor * thr(i) / s);
    }
  }
  return best;
}

// Brute force: the best of a Fibonacci grid of `count` directions, then a shrinking random local
// search from the best grid points. Returns the largest F(u) found.
template <int N>
double brute_force_worst(const Eigen::Matrix<double, N, 3>& A,
                         const Eigen::Matrix<double, N, 1>& thr,
                         double factor,
                         double exact,
                         std::mt19937& rng) {
  constexpr int count = 20000;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  std::vector<std::pair<double, fs::Vector3>> grid;
  grid.reserve(count);
  for (int k = 0; k < count; ++k) {
    const double z = 1.0 - 2.0 * (static_cast<double>(k) + 0.5) / count;
    const double r = std::sqrt(1.0 - z * z);
    const double phi = golden * static_cast<double>(k);
    const fs::Vector3 u(r * std::cos(phi), r * std::sin(phi), z);
    const double f = along_reference<N>(A, thr, u, factor);
    // No direction may exceed the exact maximum.
    REQUIRE(f <= exact * (1.0 + 1e-9));
    grid.emplace_back(f, u);
  }
  std::partial_sort(grid.begin(), grid.begin() + 8, grid.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  double best = grid.front().first;
  std::normal_distribution<double> n(0.0, 1.0);
  for (int start = 0; start < 8; ++start) {
    fs::Vector3 u = grid[static_cast<std::size_t>(start)].second;
    double fu = grid[static_cast<std::size_t>(start)].first;
    for (double step = 0.03; step > 1e-9; step *= 0.7) {
      for (int t = 0; t < 30; ++t) {
        const fs::Vector3 v = (u + step * fs::Vector3(n(rng), n(rng), n(rng))).normalized();
        const double fv = along_reference<N>(A, thr, v, factor);
        REQUIRE(fv <= exact * (1.0 + 1e-9));
        if (fv > fu) {
          fu = fv;
          u = v;
        }
      }
    }
    best = std::max(best, fu);
  }
  return best;
}

template <class Sensor, class State, class Rng>
void check_against_brute_force(const Sensor& sensor,
                               State& state,
                               const typename Sensor::Measurement& thr,
                               int body,
                               int configurations,
                               Rng& rng) {
  using ChainT = typename State::ChainType;
  int compared = 0;
  for (int c = 0; c < configurations; ++c) {
    REQUIRE(state.update(ft::random_joint_positions<ChainT>(rng)));
    const fs::Vector3 p = ft::random_point(rng, 0.05);
    const auto A = sensor.contact_map(state, body, p);
    const Eigen::Matrix<double, Sensor::size, 1> t = thr;
    const auto w = fs::worst_undetected_force(sensor, state, body, p, thr);
    INFO("configuration " << c << ", body " << body << ", " << w.reason);
    if (!w.detectable) {
      // Rank < 3: the reported direction gives no reading on any monitored component.
      CHECK(w.force_n == inf);
      CHECK(std::isinf(along_reference<Sensor::size>(A, t, w.direction, 2.0)));
      continue;
    }
    REQUIRE(std::isfinite(w.force_n));
    CHECK_THAT(w.direction.norm(), Catch::Matchers::WithinAbs(1.0, 1e-12));
    CHECK_THAT(along_reference<Sensor::size>(A, t, w.direction, 2.0),
               Catch::Matchers::WithinRel(w.force_n, 1e-9));
    const double brute = brute_force_worst<Sensor::size>(A, t, 2.0, w.force_n, rng);
    CHECK(w.force_n >= brute * (1.0 - 1e-12));
    CHECK(brute >= 0.99 * w.force_n);
    ++compared;
  }
  CHECK(compared > 0);
}

}  // namespace

TEST_CASE("the along-direction figure equals a hand calculation on a two-component map",
          "[safety][sensitivity]") {
  Eigen::Matrix<double, 2, 3> A;
  A << 1.0, 0.0, 0.0,  //
      0.0, 2.0, 0.0;
  const Eigen::Vector2d thr(3.0, 5.0);
  const fs::Vector3 u(1.0, 1.0, 0.0);  // normalised inside: readings 1/sqrt2 and 2/sqrt2
  // Component 0: 2 * 3 / (1/sqrt2) = 6 sqrt2 = 8.485; component 1: 2 * 5 / (2/sqrt2) = 5 sqrt2.
  const auto r = fs::undetected_force_along<2>(A, thr, u);
  CHECK(r.detectable);
  CHECK(r.component == 1);
  CHECK_THAT(r.force_n, Catch::Matchers::WithinRel(5.0 * std::sqrt(2.0), 1e-14));
  CHECK_THAT(r.direction.x(), Catch::Matchers::WithinAbs(1.0 / std::sqrt(2.0), 1e-15));
  const auto strict = fs::undetected_force_along<2>(A, thr, u, 1.0);
  CHECK_THAT(strict.force_n, Catch::Matchers::WithinRel(2.5 * std::sqrt(2.0), 1e-14));
  // Component 1 not monitored: component 0 limits.
  const auto one = fs::undetected_force_along<2>(A, Eigen::Vector2d(3.0, inf), u);
  CHECK(one.component == 0);
  CHECK_THAT(one.force_n, Catch::Matchers::WithinRel(6.0 * std::sqrt(2.0), 1e-14));
  // Along z neither component reads anything.
  const auto z = fs::undetected_force_along<2>(A, thr, fs::Vector3::UnitZ());
  CHECK_FALSE(z.detectable);
  CHECK(z.force_n == inf);
  CHECK(z.component == -1);
  CHECK(std::string(z.reason).find("no monitored component") != std::string::npos);
}

TEST_CASE("a map of rank below 3 over the monitored components is reported as not detectable",
          "[safety][sensitivity]") {
  SECTION("rank 2: two components") {
    Eigen::Matrix<double, 2, 3> A;
    A << 1.0, 0.0, 0.0,  //
        0.0, 2.0, 0.0;
    const auto w = fs::worst_undetected_force<2>(A, Eigen::Vector2d(3.0, 5.0));
    CHECK_FALSE(w.detectable);
    CHECK(w.force_n == inf);
    CHECK(std::string(w.reason).find("rank 2") != std::string::npos);
    CHECK_THAT(std::abs(w.direction.z()), Catch::Matchers::WithinAbs(1.0, 1e-15));
  }
  SECTION("rank 1: parallel rows") {
    Eigen::Matrix<double, 3, 3> A;
    A << 1.0, 2.0, 3.0,    //
        -2.0, -4.0, -6.0,  //
        0.5, 1.0, 1.5;
    const auto w = fs::worst_undetected_force<3>(A, fs::Vector3(1.0, 1.0, 1.0));
    CHECK_FALSE(w.detectable);
    CHECK(std::string(w.reason).find("rank 1") != std::string::npos);
    CHECK_THAT((A * w.direction).norm(), Catch::Matchers::WithinAbs(0.0, 1e-14));
  }
  SECTION("rank 3 only with an unmonitored component") {
    Eigen::Matrix<double, 3, 3> A = Eigen::Matrix3d::Identity();
    CHECK(fs::worst_undetected_force<3>(A, fs::Vector3(1.0, 1.0, 1.0)).detectable);
    const auto w = fs::worst_undetected_force<3>(A, fs::Vector3(1.0, 1.0, inf));
    CHECK_FALSE(w.detectable);
    CHECK_THAT(std::abs(w.direction.z()), Catch::Matchers::WithinAbs(1.0, 1e-15));
  }
  SECTION("nothing monitored") {
    const auto w =
        fs::worst_undetected_force<3>(Eigen::Matrix3d::Identity(), fs::Vector3::Constant(inf));
    CHECK_FALSE(w.detectable);
    CHECK(w.force_n == inf);
  }
  SECTION("a 100-taxel skin reads only the normal force at a taxel") {
    const auto skin = ft::k1207i_skin();
    ft::K1207iState s;
    REQUIRE(s.update(ft::K1207i::JointVector::Constant(0.3)));
    const auto& taxel = skin.taxel(0);
    const ft::K1207iSkin::Measurement thr = ft::K1207iSkin::Measurement::Constant(1.5);
    const auto w = fs::worst_undetected_force(skin, s, taxel.body, taxel.position, thr);
    CHECK_FALSE(w.detectable);
    CHECK(w.force_n == inf);
    CHECK(std::string(w.reason).find("rank 1") != std::string::npos);
    // Along the inward normal the taxel reads the full force: 2 x 1.5 N.
    const fs::Vector3 n_base = s.T_base_body(taxel.body).linear() * taxel.normal;
    CHECK_THAT(std::abs(w.direction.dot(n_base)), Catch::Matchers::WithinAbs(0.0, 1e-12));
    const auto a = fs::undetected_force_along(skin, s, taxel.body, taxel.position, thr, -n_base);
    CHECK(a.detectable);
    CHECK(a.component == 0);
    CHECK_THAT(a.force_n, Catch::Matchers::WithinRel(3.0, 1e-12));
  }
  SECTION("a real chain: the Barrett hand's two-joint finger 3 never senses every direction") {
    using F3 = fs::Chain<fs::robots::BarrettBh8Finger<3>>;
    const fs::JointTorqueSensors<F3> joints;
    fs::ChainState<F3> s;
    std::mt19937 rng(7);
    for (int c = 0; c < 20; ++c) {
      REQUIRE(s.update(ft::random_joint_positions<F3>(rng)));
      const auto w = fs::worst_undetected_force(joints, s, F3::flange, fs::Vector3::Zero(),
                                                F3::JointVector::Constant(0.05));
      CHECK_FALSE(w.detectable);
      CHECK(w.force_n == inf);
    }
  }
}

TEST_CASE("a NaN input is never reported as a small undetected force", "[safety][sensitivity]") {
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  const fs::Vector3 thr(1.0, 1.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto expect_nan = [](const fs::UndetectedForce& r) {
    CHECK(std::isnan(r.force_n));
    CHECK_FALSE(r.detectable);
    CHECK_FALSE(r.force_n <= 1e300);  // no comparison makes it read as small
    CHECK(std::string(r.reason).size() > 0);
    const auto c = fs::check_force_limit(r, *fs::find_body_region("chest"));
    CHECK_FALSE(c.within);
  };
  Eigen::Matrix3d bad = A;
  bad(1, 2) = nan;
  expect_nan(fs::worst_undetected_force<3>(bad, thr));
  expect_nan(fs::undetected_force_along<3>(bad, thr, fs::Vector3::UnitX()));
  CHECK(std::string(fs::worst_undetected_force<3>(bad, thr).reason).find("not a number") !=
        std::string::npos);
  expect_nan(fs::worst_undetected_force<3>(A, fs::Vector3(1.0, nan, 1.0)));
  expect_nan(fs::undetected_force_along<3>(A, thr, fs::Vector3(nan, 0.0, 0.0)));
  expect_nan(fs::undetected_force_along<3>(A, thr, fs::Vector3::Zero()));
  expect_nan(fs::worst_undetected_force<3>(A, thr, nan));
  expect_nan(fs::worst_undetected_force<3>(A, fs::Vector3(1.0, 0.0, 1.0)));  // threshold 0
  bad = A;
  bad(0, 0) = inf;
  expect_nan(fs::worst_undetected_force<3>(bad, thr));
  // Invalid kinematics through the policy: the contact map is NaN.
  const auto joints = ft::k1207i_joints();
  ft::K1207iState s;
  ft::K1207i::JointVector q = ft::K1207i::JointVector::Zero();
  q(3) = nan;
  CHECK_FALSE(s.update(q));
  expect_nan(fs::worst_undetected_force(joints, s, ft::K1207i::flange, fs::Vector3::Zero(),
                                        table_6_4_thresholds()));
  expect_nan(fs::undetected_force_along(joints, s, ft::K1207i::flange, fs::Vector3::Zero(),
                                        table_6_4_thresholds(), fs::Vector3::UnitX()));
  for (const auto& p : fs::detectability_map(joints, s, table_6_4_thresholds())) {
    CHECK(std::isnan(p.worst.force_n));
  }
}

TEST_CASE(
    "the exact worst case bounds a dense direction grid and is within 1 percent of it, "
    "on every robot",
    "[safety][sensitivity]") {
  std::mt19937 rng(20261215);
  SECTION("RRC K1207i joint torque sensors, Table 6-4 thresholds") {
    const auto joints = ft::k1207i_joints();
    ft::K1207iState s;
    for (const int body : {5, 6, 7, ft::K1207i::flange, ft::K1207i::tool}) {
      check_against_brute_force(joints, s, table_6_4_thresholds(), body, 4, rng);
    }
  }
  SECTION("Schunk LWA3 with a six-axis wrist sensor, contacts on the tool") {
    const auto wrist = ft::lwa3_wrist();
    ft::Lwa3State s(ft::lwa3_arm());
    fs::Vector6 thr;
    thr << 3.0, 3.0, 5.0, 0.3, 0.3, 0.2;  // test values [N, N m]
    check_against_brute_force(wrist, s, thr, ft::Lwa3::tool, 8, rng);
    // Forces only: the three force rows alone have rank 3 and the bound is their limit.
    thr.tail<3>().setConstant(inf);
    check_against_brute_force(wrist, s, thr, ft::Lwa3::tool, 2, rng);
  }
  SECTION("Franka Panda joint torques") {
    using Panda = fs::Chain<fs::robots::FrankaPanda>;
    const fs::JointTorqueSensors<Panda> joints;
    fs::ChainState<Panda> s;
    const Panda::JointVector thr = Panda::JointVector::Constant(2.0);  // test values [N m]
    for (const int body : {5, 7, Panda::flange}) {
      check_against_brute_force(joints, s, thr, body, 4, rng);
    }
  }
  SECTION("Barrett hand finger 1 joint torques") {
    using F1 = fs::Chain<fs::robots::BarrettBh8Finger<1>>;
    const fs::JointTorqueSensors<F1> joints;
    fs::ChainState<F1> s;
    check_against_brute_force(joints, s, F1::JointVector::Constant(0.05), F1::flange, 6, rng);
  }
}

TEST_CASE(
    "the RRC K1207i's end effector at the thesis' calibration configurations, Table 6-4 "
    "thresholds, against a finite-difference Jacobian",
    "[safety][sensitivity][thesis]") {
  const auto joints = ft::k1207i_joints();
  const ft::K1207i::JointVector thr = table_6_4_thresholds();
  const auto pose = [](std::initializer_list<double> deg) {
    ft::K1207i::JointVector q;
    int i = 0;
    for (const double d : deg) {
      q(i++) = fs::units::from_deg(d);
    }
    return q;
  };
  const std::vector<ft::K1207i::JointVector> poses{pose({-90, 90, 0, -90, 0, -90, 0}),
                                                   pose({0, 90, 0, -90, 0, 0, 0})};
  for (std::size_t k = 0; k < poses.size(); ++k) {
    ft::K1207iState s;
    REQUIRE(s.update(poses[k]));
    // Independent map: d(flange origin)/dq_i by central differences; joint torque = -dp/dq . f.
    Eigen::Matrix<double, 7, 3> A;
    const double h = 1e-6;
    for (int i = 0; i < 7; ++i) {
      ft::K1207i::JointVector qp = poses[k];
      ft::K1207i::JointVector qm = poses[k];
      qp(i) += h;
      qm(i) -= h;
      ft::K1207iState sp;
      ft::K1207iState sm;
      REQUIRE(sp.update(qp));
      REQUIRE(sm.update(qm));
      const fs::Vector3 d = (sp.T_base_body(ft::K1207i::flange).translation() -
                             sm.T_base_body(ft::K1207i::flange).translation()) /
                            (2.0 * h);
      A.row(i) = -d.transpose();
    }
    const auto w =
        fs::worst_undetected_force(joints, s, ft::K1207i::flange, fs::Vector3::Zero(), thr);
    REQUIRE(w.detectable);
    double principal[3];
    for (int axis = 0; axis < 3; ++axis) {
      const fs::Vector3 e = fs::Vector3::Unit(axis);
      const auto a =
          fs::undetected_force_along(joints, s, ft::K1207i::flange, fs::Vector3::Zero(), thr, e);
      principal[axis] = a.force_n;
      const double ref = along_reference<7>(A, thr, e, 2.0);
      CHECK_THAT(a.force_n, Catch::Matchers::WithinRel(ref, 1e-6));
      CHECK(a.force_n <= w.force_n * (1.0 + 1e-12));
    }
    std::mt19937 rng(3);
    CHECK(brute_force_worst<7>(A, thr, 2.0, w.force_n * (1.0 + 1e-6), rng) >= 0.99 * w.force_n);
    INFO("calibration configuration "
         << k
         << ": end effector, largest force that might go "
            "undetected (twice the Table 6-4 thresholds): x "
         << principal[0] << " N (" << fs::units::to_lbf(principal[0]) << " lbf), y " << principal[1]
         << " N (" << fs::units::to_lbf(principal[1]) << " lbf), z " << principal[2] << " N ("
         << fs::units::to_lbf(principal[2]) << " lbf); worst over all directions " << w.force_n
         << " N (" << fs::units::to_lbf(w.force_n) << " lbf) along [" << w.direction.transpose()
         << "], limited by joint " << w.component + 1);
    CHECK(w.force_n > 0.0);
  }
}

TEST_CASE(
    "the detectability map samples every link and the tool and checks the ISO/TS 15066 "
    "limits",
    "[safety][sensitivity]") {
  const auto joints = ft::k1207i_joints();
  ft::K1207iState s;
  REQUIRE(s.update(ft::K1207i::JointVector::Constant(0.4)));
  const auto map = fs::detectability_map(joints, s, table_6_4_thresholds(), 4);
  // 7 links x 4 points, and the tool coincides with the flange (no tool): one point.
  REQUIRE(map.size() == 7U * 4U + 1U);
  for (const auto& p : map) {
    // Each entry is the policy-level worst case at that point, and the point lies on its body.
    const auto w = fs::worst_undetected_force(joints, s, p.body, p.point, table_6_4_thresholds());
    CHECK((w.force_n == p.worst.force_n || (std::isnan(w.force_n) && std::isnan(p.worst.force_n))));
    CHECK_THAT((s.T_base_body(p.body) * p.point - p.point_base).norm(),
               Catch::Matchers::WithinAbs(0.0, 1e-12));
  }
  // Ends of link 3's segment: frame 3's and frame 4's origins.
  CHECK_THAT((map[8].point_base - s.T_base_body(3).translation()).norm(),
             Catch::Matchers::WithinAbs(0.0, 1e-12));
  CHECK_THAT((map[11].point_base - s.T_base_body(4).translation()).norm(),
             Catch::Matchers::WithinAbs(0.0, 1e-12));
  // Link 1 is sensed by joint 1 only: undetectable, so the map fails any region's limit.
  CHECK_FALSE(map[0].worst.detectable);
  const auto* chest = fs::find_body_region("chest");
  REQUIRE(chest != nullptr);
  const auto c = fs::check_force_limit(map, *chest);
  CHECK_FALSE(c.within);
  CHECK_FALSE(map[c.point].worst.detectable);
  // The table is the CSV's: 12 rows, the face at 65 N without a transient figure.
  CHECK(fs::iso_ts_15066_force_limits.size() == 12U);
  const auto* face = fs::find_body_region("face");
  REQUIRE(face != nullptr);
  CHECK(face->quasi_static_n == 65.0);
  CHECK(std::isnan(face->transient_n));
  CHECK(chest->quasi_static_n == 140.0);
  CHECK(chest->transient_n == 280.0);
  CHECK(fs::find_body_region("elbow") == nullptr);
  // Single-force checks: quasi-static and transient limits.
  fs::UndetectedForce f;
  f.force_n = 200.0;
  f.detectable = true;
  f.reason = "";
  CHECK_FALSE(fs::check_force_limit(f, *chest).within);
  CHECK(fs::check_force_limit(f, *chest, true).within);
  CHECK(fs::check_force_limit(f, *chest, true).limit_n == 280.0);
  CHECK_FALSE(fs::check_force_limit(f, *face, true).within);  // no transient figure: 65 N
}
