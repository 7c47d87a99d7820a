// isolate_collision on the RRC K1207i's joint torque sensors: exact recovery without noise,
// agreement with a brute-force search, the fail-safe paths, ambiguity, and a Monte Carlo run with
// sensor noise whose confident answers name the right link.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>

#include <forcesense/isolation/collision.hpp>

#include "support/budget.hpp"
#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// ASSUMPTION, not robot data: shared/data publishes no link diameters for the K1207i. 6 cm is
// a round figure at the wrist's smallest pitch offset (59 mm, rrc_k1207i_dh.csv), used for
// every link; the algorithm's figures below are for this model, not the real arm's covers.
constexpr std::array<double, 7> kRadius{0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.06};
constexpr double kSpacing = 0.02;  // 2 cm between candidates

const std::vector<fs::LinkCapsule>& capsules() {
  static const std::vector<fs::LinkCapsule> c = *fs::dh_link_capsules(ft::K1207i{}, kRadius);
  return c;
}

const std::vector<fs::ContactCandidate>& candidates() {
  static const std::vector<fs::ContactCandidate> c = *fs::capsule_candidates(capsules(), kSpacing);
  return c;
}

fs::CollisionOptions<7> options(double sigma) {
  fs::CollisionOptions<7> o;
  o.noise_sigma.setConstant(sigma);
  return o;
}

// A force of `magnitude` pushing into the surface (outward normal n, base axes), at most
// `max_angle` from the inward normal.
template <class Rng>
fs::Vector3 pushing_force(Rng& rng, const fs::Vector3& n, double magnitude, double max_angle) {
  fs::Vector3 u = ft::random_unit_vector(rng);
  u -= u.dot(n) * n;
  const double a = std::uniform_real_distribution<double>(0.0, max_angle)(rng);
  return magnitude * (-std::cos(a) * n + std::sin(a) * u.normalized());
}

// A point uniformly distributed over a capsule's surface, with its outward normal.
template <class Rng>
fs::ContactCandidate random_surface_point(Rng& rng, const fs::LinkCapsule& c) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const fs::Vector3 d = c.b_body - c.a_body;
  const double len = d.norm();
  const double side = 2.0 * std::numbers::pi * c.radius * len;
  const double sphere = 4.0 * std::numbers::pi * c.radius * c.radius;
  fs::ContactCandidate out;
  out.body = c.body;
  if (u01(rng) * (side + sphere) < side) {
    const fs::Vector3 axis = d / len;
    fs::Vector3 n = ft::random_unit_vector(rng);
    n = (n - n.dot(axis) * axis).normalized();
    out.n_body = n;
    out.p_body = c.a_body + u01(rng) * d + c.radius * n;
  } else {
    const fs::Vector3 n = ft::random_unit_vector(rng);
    const bool at_b = len > 0.0 && n.dot(d) > 0.0;
    out.n_body = n;
    out.p_body = (at_b ? c.b_body : c.a_body) + c.radius * n;
  }
  return out;
}

// Reference fit of one candidate, by a different route: Eigen's complete orthogonal
// decomposition (minimum norm) for the free fit, then the same on the tangent plane when the free
// force pulls. Returns the whitened chi2.
double reference_chi2(const ft::K1207iJoints& joints,
                      const ft::K1207iState& state,
                      const ft::K1207i::JointVector& r,
                      const fs::ContactCandidate& c,
                      double sigma,
                      bool push_only) {
  const Eigen::Matrix<double, 7, 3> A = joints.contact_map(state, c.body, c.p_body) / sigma;
  const ft::K1207i::JointVector rw = r / sigma;
  const Eigen::CompleteOrthogonalDecomposition<Eigen::Matrix<double, 7, 3>> cod(A);
  fs::Vector3 f = cod.solve(rw);
  const fs::Vector3 n = state.T_base_body(c.body).linear() * c.n_body;
  if (push_only && f.dot(n) > 0.0) {
    // Basis of the plane from a QR of n.
    const Eigen::HouseholderQR<fs::Vector3> qr(n);
    const fs::Matrix3 Q = qr.householderQ();
    const Eigen::Matrix<double, 3, 2> T = Q.rightCols<2>();
    const Eigen::Matrix<double, 7, 2> AT = A * T;
    const Eigen::CompleteOrthogonalDecomposition<Eigen::Matrix<double, 7, 2>> cod2(AT);
    f = T * cod2.solve(rw);
  }
  return (A * f - rw).squaredNorm();
}

}  // namespace

TEST_CASE("without noise the true candidate, its link and its force are recovered",
          "[isolation][collision]") {
  // Joint torques locate a contact on link k through k equations for 5 unknowns (the force's
  // line of action and its magnitude; the point is where the line enters the surface). On links
  // 5 to 7 the true candidate is the only exact fit; on links 3 and 4 many points fit exactly,
  // so only the fit (not the point) is checked there, and a wrong link must not be confident.
  const auto joints = ft::k1207i_joints();
  const auto& cand = candidates();
  std::mt19937 rng(11);
  ft::K1207iState state;
  std::array<int, 8> tested{};
  for (int trial = 0; trial < 400; ++trial) {
    REQUIRE(state.update(ft::random_joint_positions<ft::K1207i>(rng)));
    const auto k = std::uniform_int_distribution<std::size_t>(0, cand.size() - 1)(rng);
    const fs::ContactCandidate& c = cand[k];
    if (c.body < 3) {
      continue;  // links 1 and 2: rank < 3, the force is not fully observable
    }
    const fs::Vector3 n = state.T_base_body(c.body).linear() * c.n_body;
    const fs::Vector3 f = pushing_force(rng, n, 30.0, 1.0);
    const ft::K1207i::JointVector r = joints.contact_map(state, c.body, c.p_body) * f;
    const auto hit = fs::isolate_collision(joints, state, r, cand, options(0.2));
    REQUIRE(hit.ok());
    ++tested[static_cast<std::size_t>(c.body)];
    CHECK_THAT(hit.chi2, WithinAbs(0.0, 1e-16));
    CHECK(hit.detected);
    CHECK(hit.fit_ok);
    CHECK(hit.chi2_second >= hit.chi2);
    CHECK(hit.confident == !hit.ambiguous);
    if (hit.confident) {
      CHECK(hit.body == c.body);
    }
    if (c.body >= 5) {
      CHECK(hit.body == c.body);
      CHECK(hit.candidate == static_cast<int>(k));
      CHECK_THAT((hit.point_body - c.p_body).norm(), WithinAbs(0.0, 0.0));
      CHECK_THAT((hit.point_base - state.T_base_body(c.body) * c.p_body).norm(),
                 WithinAbs(0.0, 1e-12));
      CHECK_THAT((hit.force - f).norm(), WithinAbs(0.0, 1e-6));
      CHECK(hit.force_rank == 3);
    }
  }
  for (int b = 3; b <= 7; ++b) {
    CHECK(tested[static_cast<std::size_t>(b)] >= 15);
  }
}

TEST_CASE("the search agrees with a brute-force fit of every candidate", "[isolation][collision]") {
  const auto joints = ft::k1207i_joints();
  const auto& cand = candidates();
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 0.2);
  ft::K1207iState state;
  for (const bool push_only : {true, false}) {
    for (int trial = 0; trial < 10; ++trial) {
      REQUIRE(state.update(ft::random_joint_positions<ft::K1207i>(rng)));
      const auto truth = random_surface_point(
          rng, capsules()[std::uniform_int_distribution<std::size_t>(2, 6)(rng)]);
      const fs::Vector3 n = state.T_base_body(truth.body).linear() * truth.n_body;
      ft::K1207i::JointVector r =
          joints.contact_map(state, truth.body, truth.p_body) * pushing_force(rng, n, 30.0, 1.2);
      for (int i = 0; i < 7; ++i) {
        r(i) += noise(rng);
      }
      auto opt = options(0.2);
      opt.push_only = push_only;
      const auto hit = fs::isolate_collision(joints, state, r, cand, opt);
      REQUIRE(hit.ok());
      // Brute force: every candidate's fit, best overall and best of every other body.
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_k = 0;
      std::array<double, 10> per_body{};
      per_body.fill(std::numeric_limits<double>::infinity());
      for (std::size_t k = 0; k < cand.size(); ++k) {
        const double x = reference_chi2(joints, state, r, cand[k], 0.2, push_only);
        auto& slot = per_body[static_cast<std::size_t>(cand[k].body)];
        slot = std::min(slot, x);
        if (x < best) {
          best = x;
          best_k = k;
        }
      }
      double second = std::numeric_limits<double>::infinity();
      for (int b = 0; b < 10; ++b) {
        if (b != cand[best_k].body) {
          second = std::min(second, per_body[static_cast<std::size_t>(b)]);
        }
      }
      CHECK_THAT(hit.chi2, WithinRel(best, 1e-6));
      CHECK_THAT(hit.chi2_second, WithinRel(second, 1e-6));
      CHECK(hit.body == cand[best_k].body);
      CHECK_THAT(hit.chi2_null, WithinRel((r / 0.2).squaredNorm(), 1e-12));
    }
  }
}

TEST_CASE("a pull is not a contact: the push-only fit tells the two sides of a link apart",
          "[isolation][collision]") {
  const auto joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Constant(0.4)));
  // Two candidates on opposite sides of link 4, a contact pressing on the first.
  const fs::Vector3 mid = 0.5 * capsules()[3].b_body;
  const fs::Vector3 side = capsules()[3].b_body.cross(fs::Vector3::UnitZ()).normalized();
  const std::vector<fs::ContactCandidate> two{{4, mid + 0.06 * side, side},
                                              {4, mid - 0.06 * side, -side}};
  const fs::Vector3 n = state.T_base_body(4).linear() * side;
  const ft::K1207i::JointVector r = joints.contact_map(state, 4, two[0].p_body) * (-30.0 * n);
  const auto pushed = fs::isolate_collision(joints, state, r, two, options(0.2));
  REQUIRE(pushed.ok());
  CHECK(pushed.candidate == 0);
  CHECK_THAT((pushed.force + 30.0 * n).norm(), WithinAbs(0.0, 1e-6));
  auto free = options(0.2);
  free.push_only = false;
  // Without the constraint, a pull on the far side fits exactly as well (the map differs only
  // by the 12 cm shift along the force's line of action): both reach chi2 = 0.
  const std::vector<fs::ContactCandidate> far{two[1]};
  const auto pulled = fs::isolate_collision(joints, state, r, far, free);
  REQUIRE(pulled.ok());
  CHECK_THAT(pulled.chi2, WithinAbs(0.0, 1e-9));
  CHECK(pulled.force.dot(n) < 0.0);  // the force pulls outward from the far side
  const auto constrained = fs::isolate_collision(joints, state, r, far, options(0.2));
  REQUIRE(constrained.ok());
  CHECK(constrained.chi2 > 100.0);
  CHECK(constrained.force.dot(-n) <= 1e-9);  // pushes into (or along) the far side
}

TEST_CASE("links that differ only in a joint left out are reported ambiguous",
          "[isolation][collision]") {
  const auto joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Constant(0.3)));
  // The same base point as a point of link 7 and of link 6; joint 7's sensor left out (+Inf),
  // as in the thesis' experiments. Only joint 7 could tell the two apart.
  const fs::Vector3 p7(0.05, 0.0, -0.02);
  const fs::Vector3 p6 = state.T_base_body(6).inverse() * (state.T_base_body(7) * p7);
  const fs::Vector3 n7 = fs::Vector3::UnitX();
  const fs::Vector3 n6 =
      state.T_base_body(6).linear().transpose() * (state.T_base_body(7).linear() * n7);
  const std::vector<fs::ContactCandidate> two{{7, p7, n7}, {6, p6, n6}};
  // Pushing, with a tangential part that joint 7 feels (0.05 m x 18 N = 0.9 N m).
  const fs::Vector3 f = -30.0 * (state.T_base_body(7).linear() * fs::Vector3(0.8, 0.6, 0.0));
  const ft::K1207i::JointVector r = joints.contact_map(state, 7, p7) * f;
  auto opt = options(0.2);
  opt.noise_sigma(6) = std::numeric_limits<double>::infinity();
  const auto hit = fs::isolate_collision(joints, state, r, two, opt);
  REQUIRE(hit.ok());
  CHECK(hit.components == 6);
  CHECK(hit.detected);
  CHECK(hit.ambiguous);
  CHECK_FALSE(hit.confident);
  CHECK_THAT(hit.likelihood_ratio, WithinAbs(1.0, 1e-6));
  CHECK(std::string(hit.reason).find("ambiguous") != std::string::npos);
  // With joint 7 read, the same residual names link 7.
  const auto seen = fs::isolate_collision(joints, state, r, two, options(0.2));
  REQUIRE(seen.ok());
  CHECK(seen.body == 7);
  CHECK(seen.confident);
}

TEST_CASE("a residual within the noise is not a confident contact", "[isolation][collision]") {
  const auto joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Constant(0.2)));
  std::mt19937 rng(13);
  std::normal_distribution<double> noise(0.0, 0.2);
  int confident = 0;
  for (int trial = 0; trial < 50; ++trial) {
    ft::K1207i::JointVector r;
    for (int i = 0; i < 7; ++i) {
      r(i) = noise(rng);
    }
    const auto hit = fs::isolate_collision(joints, state, r, candidates(), options(0.2));
    REQUIRE(hit.ok());
    confident += hit.confident ? 1 : 0;
    if (!hit.detected) {
      CHECK(std::string(hit.reason).find("noise") != std::string::npos);
    }
  }
  CHECK(confident == 0);
}

TEST_CASE("bad input gives NaN and a fault, never a contact", "[isolation][collision]") {
  const auto joints = ft::k1207i_joints();
  ft::K1207iState state;
  REQUIRE(state.update(ft::K1207i::JointVector::Constant(0.2)));
  const ft::K1207i::JointVector r = ft::K1207i::JointVector::Constant(1.0);
  const auto expect_fault = [](const fs::CollisionEstimate& e, fs::HealthFlag flag) {
    CHECK_FALSE(e.ok());
    CHECK(e.health.has(flag));
    CHECK_FALSE(e.confident);
    CHECK(e.body == -1);
    CHECK(e.force.hasNaN());
    CHECK(e.point_base.hasNaN());
    CHECK(std::isnan(e.chi2));
    CHECK(std::isnan(e.likelihood_ratio));
  };
  ft::K1207i::JointVector bad = r;
  bad(2) = std::nan("");
  const auto nan_res = fs::isolate_collision(joints, state, bad, candidates(), options(0.2));
  expect_fault(nan_res, fs::HealthFlag::not_finite);
  CHECK(nan_res.health.component == 2);
  bad(2) = std::numeric_limits<double>::infinity();
  expect_fault(fs::isolate_collision(joints, state, bad, candidates(), options(0.2)),
               fs::HealthFlag::not_finite);
  // Finite but huge (found by the million-case property, tests/reliability): the whitened
  // square overflowed, every fit was Inf, no candidate was chosen, and the result read the
  // candidate at index -1 and came back ok.
  bad(2) = 1e300;
  expect_fault(fs::isolate_collision(joints, state, bad, candidates(), options(0.2)),
               fs::HealthFlag::not_finite);
  expect_fault(fs::isolate_collision(joints, state, r, candidates(), fs::CollisionOptions<7>{}),
               fs::HealthFlag::invalid_input);  // noise not set
  expect_fault(fs::isolate_collision(joints, state, r, candidates(), options(-0.1)),
               fs::HealthFlag::invalid_input);
  expect_fault(fs::isolate_collision(joints, state, r, candidates(),
                                     options(std::numeric_limits<double>::infinity())),
               fs::HealthFlag::invalid_input);
  auto nan_gap = options(0.2);
  nan_gap.min_gap_chi2 = std::nan("");
  expect_fault(fs::isolate_collision(joints, state, r, candidates(), nan_gap),
               fs::HealthFlag::invalid_input);
  expect_fault(fs::isolate_collision(joints, state, r, std::span<const fs::ContactCandidate>{},
                                     options(0.2)),
               fs::HealthFlag::invalid_input);
  std::vector<fs::ContactCandidate> broken{candidates().front()};
  broken[0].body = 10;
  expect_fault(fs::isolate_collision(joints, state, r, broken, options(0.2)),
               fs::HealthFlag::invalid_input);
  broken[0].body = 4;
  broken[0].p_body(1) = std::nan("");
  expect_fault(fs::isolate_collision(joints, state, r, broken, options(0.2)),
               fs::HealthFlag::invalid_input);
  ft::K1207iState invalid;
  ft::K1207i::JointVector q = ft::K1207i::JointVector::Zero();
  q(3) = std::nan("");
  CHECK_FALSE(invalid.update(q));
  expect_fault(fs::isolate_collision(joints, invalid, r, candidates(), options(0.2)),
               fs::HealthFlag::invalid_state);
}

TEST_CASE("Monte Carlo on the K1207i: confident answers name the right link",
          "[isolation][collision][montecarlo]") {
  // Random points on the capsule surfaces of links 3 to 7 (not on the candidate grid), a 30 N
  // force in a random direction pushing into the surface, joint torque noise sigma 0.2 N m per
  // joint, random configurations inside the working limits. The noise level the isolation uses
  // is estimated from noise-only residuals, not taken from the simulation.
  const auto joints = ft::k1207i_joints();
  const auto& cand = candidates();
  std::mt19937 rng(14);
  std::normal_distribution<double> noise(0.0, 0.2);
  const auto noisy = [&](ft::K1207i::JointVector r) {
    for (int i = 0; i < 7; ++i) {
      r(i) += noise(rng);
    }
    return r;
  };
  // Noise estimate: 2000 residuals at rest without contact.
  ft::K1207i::JointVector sum = ft::K1207i::JointVector::Zero();
  ft::K1207i::JointVector sum2 = ft::K1207i::JointVector::Zero();
  constexpr int rest = 2000;
  for (int k = 0; k < rest; ++k) {
    const ft::K1207i::JointVector r = noisy(ft::K1207i::JointVector::Zero());
    sum += r;
    sum2 += r.cwiseProduct(r);
  }
  fs::CollisionOptions<7> opt;
  opt.noise_sigma = ((sum2 - sum.cwiseProduct(sum) / rest) / (rest - 1)).cwiseSqrt();
  REQUIRE(opt.noise_sigma.minCoeff() > 0.18);
  REQUIRE(opt.noise_sigma.maxCoeff() < 0.22);

  // Slow builds run a third: memory and UB checks, not statistics.
  constexpr int trials_per_link = forcesense::test::trials(300, 100);
  std::array<int, 8> best_right{};
  std::array<int, 8> confident{};
  std::array<int, 8> confident_right{};
  ft::K1207iState state;
  for (int link = 3; link <= 7; ++link) {
    for (int t = 0; t < trials_per_link; ++t) {
      REQUIRE(state.update(ft::random_joint_positions<ft::K1207i>(rng)));
      const auto truth = random_surface_point(rng, capsules()[static_cast<std::size_t>(link - 1)]);
      const fs::Vector3 n = state.T_base_body(link).linear() * truth.n_body;
      fs::Vector3 f = 30.0 * ft::random_unit_vector(rng);
      if (f.dot(n) > 0.0) {
        f = -f;  // a contact pushes
      }
      const auto r = noisy(joints.contact_map(state, link, truth.p_body) * f);
      const auto hit = fs::isolate_collision(joints, state, r, cand, opt);
      REQUIRE(hit.ok());
      const auto l = static_cast<std::size_t>(link);
      best_right[l] += hit.body == link ? 1 : 0;
      confident[l] += hit.confident ? 1 : 0;
      confident_right[l] += (hit.confident && hit.body == link) ? 1 : 0;
    }
  }
  int all_conf = 0;
  int all_right = 0;
  std::printf(
      "collision isolation, K1207i, %zu candidates, %d trials per link, 30 N, "
      "sigma 0.2 N m:\n",
      cand.size(), trials_per_link);
  std::printf("link  best right  confident  right of confident\n");
  for (int link = 3; link <= 7; ++link) {
    const auto l = static_cast<std::size_t>(link);
    std::printf("%4d  %9.1f%%  %8.1f%%  %17.1f%%\n", link, 100.0 * best_right[l] / trials_per_link,
                100.0 * confident[l] / trials_per_link,
                confident[l] > 0 ? 100.0 * confident_right[l] / confident[l] : 0.0);
    all_conf += confident[l];
    all_right += confident_right[l];
  }
  std::printf("all   confident %.1f%%, right of confident %.2f%%\n",
              100.0 * all_conf / (5 * trials_per_link), 100.0 * all_right / std::max(all_conf, 1));
  // The promise: of the answers given as confident, at least 98 % name the right link. Not
  // vacuous: links 4, 6 and 7 get a confident answer for at least a quarter of the contacts.
  // Links 3 and 5 are short roll links with the next pitch axis inside their capsule: a line of
  // action through them nearly always passes close to that axis, so the next link explains the
  // residual as well and the answer is (rightly) "ambiguous".
  CHECK(all_right >= 0.98 * all_conf);
  CHECK(confident[4] >= trials_per_link / 4);
  CHECK(confident[6] >= trials_per_link / 4);
  CHECK(confident[7] >= trials_per_link / 4);
}

TEST_CASE("the 3x3 Cholesky solve matches a pivoted LU and gives the exact 1-norm condition",
          "[isolation][collision]") {
  // Reference: Eigen's full-pivoting LU for the solution and the explicit inverse for the
  // reciprocal condition number 1 / (|H|_1 |H^-1|_1), on random symmetric positive definite
  // matrices with condition numbers from 1 to 1e12 and scales from 1e-6 to 1e6.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> expo(0.0, 12.0);
  std::uniform_real_distribution<double> scale(-6.0, 6.0);
  for (int t = 0; t < 2000; ++t) {
    const fs::Matrix3 Q = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    const double s = std::pow(10.0, scale(rng));
    const fs::Vector3 lam(s, s * std::pow(10.0, -expo(rng) * 0.5), s * std::pow(10.0, -expo(rng)));
    const fs::Matrix3 H = Q * lam.asDiagonal() * Q.transpose();
    const fs::Matrix3 Hs = 0.5 * (H + H.transpose());
    const fs::Vector3 g(u(rng), u(rng), u(rng));
    fs::Vector3 x = fs::Vector3::Constant(std::numeric_limits<double>::quiet_NaN());
    const double rc = fs::detail::cholesky_solve3(Hs, g, x);
    const Eigen::FullPivLU<fs::Matrix3> lu(Hs);
    const double rc_ref = 1.0 / (Hs.cwiseAbs().colwise().sum().maxCoeff() *
                                 lu.inverse().cwiseAbs().colwise().sum().maxCoeff());
    INFO("trial " << t << ", rcond " << rc_ref);
    if (rc_ref < 1e-15) {
      continue;  // not numerically positive definite: either answer is allowed
    }
    REQUIRE(rc > 0.0);
    CHECK_THAT(rc, WithinRel(rc_ref, 1e-9 + 1e-13 / rc_ref));  // rounding grows as 1/rcond
    const fs::Vector3 x_ref = lu.solve(g);
    CHECK((x - x_ref).norm() <= 1e-14 / rc_ref * x_ref.norm() + 1e-300);
  }
  // Not positive definite, or not finite: 0 and the output untouched.
  const fs::Vector3 g(1.0, 2.0, 3.0);
  for (const fs::Matrix3& H :
       {fs::Matrix3(fs::Matrix3::Zero()), fs::Matrix3(fs::Vector3(1.0, -1.0, 1.0).asDiagonal()),
        fs::Matrix3(fs::Vector3(1.0, 1.0, 0.0).asDiagonal()),
        fs::Matrix3(fs::Matrix3::Constant(std::numeric_limits<double>::quiet_NaN())),
        fs::Matrix3(fs::Matrix3::Identity() * std::numeric_limits<double>::infinity())}) {
    fs::Vector3 x = fs::Vector3::Constant(7.0);
    CHECK(fs::detail::cholesky_solve3(H, g, x) == 0.0);
    CHECK(x == fs::Vector3::Constant(7.0));
  }
  fs::Vector3 x;
  CHECK_THAT(fs::detail::cholesky_solve3(fs::Matrix3::Identity() * 4.0, g, x),
             WithinRel(1.0, 1e-15));
  CHECK((x - g / 4.0).norm() < 1e-15);
}
