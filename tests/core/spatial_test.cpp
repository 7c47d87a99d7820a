#include <limits>
#include <numbers>
#include <random>

#include <forcesense/core/spatial.hpp>

#include "support/catch.hpp"

using Catch::Matchers::WithinAbs;
using forcesense::Isometry3;
using forcesense::Twist;
using forcesense::Vector3;
using forcesense::Vector6;
using forcesense::Wrench;

namespace {
// A random rigid transform from a seeded generator (Catch's --rng-seed fixes the sequence index).
Isometry3 random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  Isometry3 T = Isometry3::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Vector3(u(rng), u(rng), u(rng));
  return T;
}

Vector3 random_vector(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  return {u(rng), u(rng), u(rng)};
}

void check_near(const Vector3& a, const Vector3& b, double tol) {
  CHECK_THAT((a - b).norm(), WithinAbs(0.0, tol));
}
}  // namespace

TEST_CASE("skew(v) * x equals v x x", "[core][spatial]") {
  const Vector3 v(1.0, -2.0, 3.0);
  const Vector3 x(0.5, 4.0, -1.0);
  check_near(forcesense::skew(v) * x, v.cross(x), 1e-15);
  CHECK((forcesense::skew(v) + forcesense::skew(v).transpose()).norm() == 0.0);
}

TEST_CASE("transform_wrench moves the moment as r x f computed by hand", "[core][spatial]") {
  // 10 N along -z in frame b, whose origin is at (0.3, 0, 0) in a, axes rotated 90 deg about z.
  Isometry3 T_a_b = Isometry3::Identity();
  T_a_b.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3::UnitZ()).toRotationMatrix();
  T_a_b.translation() = Vector3(0.3, 0.0, 0.0);
  const Wrench w_b{Vector3(0.0, 0.0, -10.0), Vector3(1.0, 0.0, 0.0)};
  const Wrench w_a = forcesense::transform_wrench(T_a_b, w_b);
  check_near(w_a.force, Vector3(0.0, 0.0, -10.0), 1e-14);
  // moment: R n_b = (0, 1, 0); r x f = (0.3,0,0) x (0,0,-10) = (0, 3, 0).
  check_near(w_a.torque, Vector3(0.0, 4.0, 0.0), 1e-14);
}

TEST_CASE("wrench and twist transforms round-trip, compose and preserve power",
          "[core][spatial][property]") {
  std::mt19937 rng(Catch::rngSeed());
  for (int trial = 0; trial < 200; ++trial) {
    const Isometry3 T_a_b = random_pose(rng);
    const Isometry3 T_b_c = random_pose(rng);
    const Wrench w_c{random_vector(rng), random_vector(rng)};
    const Twist t_c{random_vector(rng), random_vector(rng)};

    // Round trip: T_a_b then T_b_a.
    const Wrench w_back =
        forcesense::transform_wrench(T_a_b.inverse(), forcesense::transform_wrench(T_a_b, w_c));
    check_near(w_back.force, w_c.force, 1e-12);
    check_near(w_back.torque, w_c.torque, 1e-12);

    // Composition: T_a_c = T_a_b T_b_c gives the same wrench either way.
    const Wrench w_a1 = forcesense::transform_wrench(T_a_b * T_b_c, w_c);
    const Wrench w_a2 =
        forcesense::transform_wrench(T_a_b, forcesense::transform_wrench(T_b_c, w_c));
    check_near(w_a1.force, w_a2.force, 1e-12);
    check_near(w_a1.torque, w_a2.torque, 1e-12);
    const Twist t_a1 = forcesense::transform_twist(T_a_b * T_b_c, t_c);
    const Twist t_a2 = forcesense::transform_twist(T_a_b, forcesense::transform_twist(T_b_c, t_c));
    check_near(t_a1.linear, t_a2.linear, 1e-12);
    check_near(t_a1.angular, t_a2.angular, 1e-12);

    // Power invariance: twist . wrench is the same in every frame.
    const Isometry3 T_a_c = T_a_b * T_b_c;
    CHECK_THAT(forcesense::power(forcesense::transform_twist(T_a_c, t_c),
                                 forcesense::transform_wrench(T_a_c, w_c)),
               WithinAbs(forcesense::power(t_c, w_c), 1e-10));
  }
}

TEST_CASE("the 6x6 adjoints match the transforms in both orderings", "[core][spatial][property]") {
  std::mt19937 rng(Catch::rngSeed() + 1);
  for (int trial = 0; trial < 100; ++trial) {
    const Isometry3 T = random_pose(rng);
    const Wrench w{random_vector(rng), random_vector(rng)};
    const Twist t{random_vector(rng), random_vector(rng)};
    const Wrench w_a = forcesense::transform_wrench(T, w);
    const Twist t_a = forcesense::transform_twist(T, t);
    CHECK((forcesense::wrench_adjoint_fn(T) * w.to_vector_fn() - w_a.to_vector_fn()).norm() <
          1e-12);
    CHECK((forcesense::wrench_adjoint_nf(T) * w.to_vector_nf() - w_a.to_vector_nf()).norm() <
          1e-12);
    CHECK((forcesense::twist_adjoint_vw(T) * t.to_vector_vw() - t_a.to_vector_vw()).norm() < 1e-12);
    CHECK((forcesense::twist_adjoint_wv(T) * t.to_vector_wv() - t_a.to_vector_wv()).norm() < 1e-12);
    // Duality (power invariance): the wrench adjoint is the inverse transpose of the twist's.
    CHECK((forcesense::wrench_adjoint_fn(T).transpose() * forcesense::twist_adjoint_vw(T) -
           forcesense::Matrix6::Identity())
              .norm() < 1e-12);
  }
}

TEST_CASE("six-vector conversions keep names and orders apart", "[core][spatial]") {
  const Wrench w{Vector3(1, 2, 3), Vector3(4, 5, 6)};
  Vector6 fn;
  fn << 1, 2, 3, 4, 5, 6;
  Vector6 nf;
  nf << 4, 5, 6, 1, 2, 3;
  CHECK(w.to_vector_fn() == fn);
  CHECK(w.to_vector_nf() == nf);
  CHECK(Wrench::from_vector_fn(fn).torque == w.torque);
  CHECK(Wrench::from_vector_nf(nf).force == w.force);
  const Twist t{Vector3(1, 2, 3), Vector3(4, 5, 6)};
  CHECK(t.to_vector_vw() == fn);
  CHECK(t.to_vector_wv() == nf);
  CHECK(Twist::from_vector_wv(nf).linear == t.linear);
  CHECK(Twist::from_vector_vw(fn).angular == t.angular);
}

TEST_CASE("wrench arithmetic and finiteness", "[core][spatial]") {
  const Wrench a{Vector3(1, 0, 0), Vector3(0, 1, 0)};
  const Wrench b{Vector3(0, 2, 0), Vector3(0, 0, 3)};
  const Wrench s = a + b;
  CHECK(s.force == Vector3(1, 2, 0));
  CHECK((s - b).torque == a.torque);
  CHECK((2.0 * a).force.x() == 2.0);
  CHECK((-a).torque.y() == -1.0);
  CHECK(s.all_finite());
  Wrench bad = a;
  bad.torque.z() = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(bad.all_finite());
  bad = a;
  bad.force.x() = std::numeric_limits<double>::infinity();
  CHECK_FALSE(bad.all_finite());
}
