// Workpiece frames: the three-point frame against hand-computed frames, refusal of degenerate
// input with the measure in the message, the plane-edge-corner refinement on a synthetic table,
// and the cabinet's vision frame.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <forcesense/world/fit_features.hpp>
#include <forcesense/world/frames.hpp>
#include <forcesense/world/model.hpp>

#include "support/catch.hpp"
#include "support/checks.hpp"
#include "support/definiteness.hpp"
#include "support/numbers.hpp"

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using forcesense::Errc;
using forcesense::FrameBuilder;
using forcesense::Isometry3;
using forcesense::Matrix3;
using forcesense::Vector3;

namespace {

using forcesense::test::inf;
// Checks that an error message names what it should (works with Catch2 v2 and v3).
using forcesense::test::check_contains;

void check_near(const Vector3& a, const Vector3& b, double tol) {
  CHECK_THAT((a - b).norm(), WithinAbs(0.0, tol));
}

// Angle of the rotation between two frames [rad].
double rotation_error(const Isometry3& a, const Isometry3& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

double position_error(const Isometry3& a, const Isometry3& b) {
  return (a.translation() - b.translation()).norm();
}

Vector3 gaussian_offset(std::mt19937& rng, double sd) {
  std::normal_distribution<double> n(0.0, sd);
  return {n(rng), n(rng), n(rng)};
}

Isometry3 random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  Isometry3 T = Isometry3::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Vector3(u(rng), u(rng), u(rng));
  return T;
}

}  // namespace

TEST_CASE("the three-point frame matches hand-computed frames (equations 5-23 to 5-26)",
          "[world][frames]") {
  SECTION("axis-aligned points give the identity rotation at p1") {
    auto T = forcesense::frame_from_three_points({0, 0, 0}, {2, 0, 0}, {1, 3, 0});
    REQUIRE(T.has_value());
    CHECK_THAT((T->linear() - Matrix3::Identity()).norm(), WithinAbs(0.0, 1e-15));
    check_near(T->translation(), Vector3::Zero(), 1e-15);
  }
  SECTION("x along world z, p3 along world -y") {
    // x = (0,0,1); v = (0,-2,0); x × v = (2,0,0) so z = (1,0,0); y = z × x = (0,-1,0).
    auto T = forcesense::frame_from_three_points({1, 2, 3}, {1, 2, 5}, {1, 0, 3});
    REQUIRE(T.has_value());
    check_near(T->linear().col(0), Vector3(0, 0, 1), 1e-15);
    check_near(T->linear().col(1), Vector3(0, -1, 0), 1e-15);
    check_near(T->linear().col(2), Vector3(1, 0, 0), 1e-15);
    check_near(T->translation(), Vector3(1, 2, 3), 1e-15);
  }
  SECTION("a skew triangle") {
    // x = (1,1,0)/√2; v = (0,1,1); x × v = (1,-1,1)/√2 so z = (1,-1,1)/√3;
    // y = z × x = (-1,1,2)/√6.
    auto T = forcesense::frame_from_three_points({0, 0, 0}, {1, 1, 0}, {0, 1, 1});
    REQUIRE(T.has_value());
    check_near(T->linear().col(0), Vector3(1, 1, 0) / std::sqrt(2.0), 1e-15);
    check_near(T->linear().col(1), Vector3(-1, 1, 2) / std::sqrt(6.0), 1e-15);
    check_near(T->linear().col(2), Vector3(1, -1, 1) / std::sqrt(3.0), 1e-15);
  }
  SECTION("random points: orthonormal, right-handed, p2 on +x, p3 in the x-y plane at +y") {
    std::mt19937 rng(Catch::rngSeed());
    for (int i = 0; i < 200; ++i) {
      const Vector3 p1 = gaussian_offset(rng, 1.0);
      const Vector3 p2 = gaussian_offset(rng, 1.0);
      const Vector3 p3 = gaussian_offset(rng, 1.0);
      auto T = forcesense::frame_from_three_points(p1, p2, p3);
      if (!T) {
        CHECK(T.code() == Errc::degenerate);
        continue;
      }
      const Matrix3 R = T->linear();
      CHECK_THAT((R.transpose() * R - Matrix3::Identity()).norm(), WithinAbs(0.0, 1e-12));
      CHECK_THAT(R.determinant(), WithinAbs(1.0, 1e-12));
      const Vector3 q2 = T->inverse() * p2;
      const Vector3 q3 = T->inverse() * p3;
      CHECK_THAT(q2.y(), WithinAbs(0.0, 1e-12));
      CHECK_THAT(q2.z(), WithinAbs(0.0, 1e-12));
      CHECK(q2.x() > 0.0);
      CHECK_THAT(q3.z(), WithinAbs(0.0, 1e-12));
      CHECK(q3.y() > 0.0);
    }
  }
}

TEST_CASE("the three-point frame refuses collinear, coincident and non-finite points",
          "[world][frames]") {
  SECTION("nearly collinear: 0.3 degrees between the edges, sine 0.00524 < 0.01") {
    const double a = 0.3 * std::numbers::pi / 180.0;
    auto T =
        forcesense::frame_from_three_points({0, 0, 0}, {1, 0, 0}, {std::cos(a), std::sin(a), 0.0});
    REQUIRE_FALSE(T.has_value());
    CHECK(T.code() == Errc::degenerate);
    check_contains(T.error().message, "sine of the angle");
    check_contains(T.error().message, "|x × v| / (|x| |v|)");
    check_contains(T.error().message, "0.00524");
    check_contains(T.error().message, "min_sine = 0.01");
  }
  SECTION("1 degree between the edges passes the default threshold") {
    const double a = 1.0 * std::numbers::pi / 180.0;
    CHECK(forcesense::frame_from_three_points({0, 0, 0}, {1, 0, 0}, {std::cos(a), std::sin(a), 0})
              .has_value());
  }
  SECTION("a stricter threshold refuses 1 degree") {
    const double a = 1.0 * std::numbers::pi / 180.0;
    auto T = forcesense::frame_from_three_points({0, 0, 0}, {1, 0, 0},
                                                 {std::cos(a), std::sin(a), 0}, {0.05, 1e-6});
    REQUIRE_FALSE(T.has_value());
    check_contains(T.error().message, "min_sine = 0.05");
  }
  SECTION("exactly collinear") {
    auto T = forcesense::frame_from_three_points({0, 0, 0}, {1, 1, 1}, {3, 3, 3});
    REQUIRE_FALSE(T.has_value());
    CHECK(T.code() == Errc::degenerate);
    check_contains(T.error().message, "collinear");
  }
  SECTION("coincident p1 and p2") {
    auto T = forcesense::frame_from_three_points({1, 2, 3}, {1, 2, 3}, {0, 0, 0});
    REQUIRE_FALSE(T.has_value());
    CHECK(T.code() == Errc::degenerate);
    check_contains(T.error().message, "p1 and p2 coincide");
    check_contains(T.error().message, "min_length");
  }
  SECTION("coincident p1 and p3") {
    auto T = forcesense::frame_from_three_points({1, 2, 3}, {0, 0, 0}, {1, 2, 3 + 1e-9});
    REQUIRE_FALSE(T.has_value());
    check_contains(T.error().message, "p1 and p3 coincide");
  }
  SECTION("NaN and Inf") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK(forcesense::frame_from_three_points({nan, 0, 0}, {1, 0, 0}, {0, 1, 0}).code() ==
          Errc::not_finite);
    CHECK(forcesense::frame_from_three_points({0, 0, 0}, {1, inf, 0}, {0, 1, 0}).code() ==
          Errc::not_finite);
    CHECK(forcesense::frame_from_three_points({0, 0, 0}, {1, 0, 0}, {0, 1, -inf}).code() ==
          Errc::not_finite);
  }
}

TEST_CASE("plane, edge and corner touches recover a synthetic table frame step by step",
          "[world][frames]") {
  // A table top 0.6 m x 0.4 m; workpiece frame at the front-left corner of the top, x along the
  // front edge, z up out of the top. Touches are in workpiece coordinates, mapped to the world
  // with the true pose and given 0.2 mm of isotropic noise (a synthetic figure for touch
  // repeatability). Tolerances: a normal from touches L = 0.3 m apart has an angular error of
  // about sqrt(2) σ / L ≈ 1e-3 rad; 5e-3 rad and 1.5 mm are several sigma.
  std::mt19937 rng(Catch::rngSeed());
  const double sd = 0.2e-3;
  for (int trial = 0; trial < 200; ++trial) {
    const Isometry3 T_true = random_pose(rng);
    auto touch = [&](double x, double y, double z) {
      return Vector3(T_true * Vector3(x, y, z) + gaussian_offset(rng, sd));
    };
    // A vision guess off by 6 degrees about the workpiece x axis and 8 about z, and by
    // (3, -4, 5) cm: every step below has something to correct.
    Isometry3 T_guess = T_true;
    T_guess.linear() = T_true.linear() *
                       Eigen::AngleAxisd(6.0 * std::numbers::pi / 180.0, Vector3::UnitX()) *
                       Eigen::AngleAxisd(8.0 * std::numbers::pi / 180.0, Vector3::UnitZ());
    T_guess.translation() = T_true * Vector3(0.03, -0.04, 0.05);
    FrameBuilder b(T_guess);
    CHECK(b.fixed().total() == 0);
    const double rot0 = rotation_error(b.frame(), T_true);
    const double pos0 = position_error(b.frame(), T_true);

    REQUIRE(b.add_plane(touch(0.1, 0.1, 0), touch(0.5, 0.1, 0), touch(0.3, 0.35, 0)).ok());
    CHECK(b.fixed().rotation == 2);
    CHECK(b.fixed().translation == 1);
    const Isometry3 T1 = b.frame();
    CHECK(std::acos(std::min(1.0, T1.linear().col(2).dot(T_true.linear().col(2)))) < 5e-3);
    const Vector3 o1 = T_true.inverse() * T1.translation();
    CHECK(std::abs(o1.z()) < 1.5e-3);  // on the top
    const double rot1 = rotation_error(T1, T_true);
    const double pos1 = position_error(T1, T_true);
    CHECK(rot1 < rot0);
    CHECK(pos1 < pos0);

    // Two touches on the front face (y = 0, perpendicular to the top), 2 cm below the top.
    REQUIRE(b.add_edge(touch(0.1, 0, -0.02), touch(0.5, 0, -0.02)).ok());
    CHECK(b.fixed().rotation == 3);
    CHECK(b.fixed().translation == 2);
    const Isometry3 T2 = b.frame();
    const double rot2 = rotation_error(T2, T_true);
    const double pos2 = position_error(T2, T_true);
    CHECK(rot2 < 5e-3);
    const Vector3 o2 = T_true.inverse() * T2.translation();
    CHECK(std::abs(o2.y()) < 1.5e-3);  // on the edge
    CHECK(std::abs(o2.z()) < 1.5e-3);
    CHECK(rot2 < rot1);
    CHECK(pos2 < pos1);

    // One touch on the left end face (x = 0).
    REQUIRE(b.add_corner(touch(0, 0.1, -0.02)).ok());
    CHECK(b.fixed().complete());
    const Isometry3 T3 = b.frame();
    CHECK(position_error(T3, T_true) < 1.5e-3);
    CHECK(rotation_error(T3, T_true) < 5e-3);
    CHECK(position_error(T3, T_true) < pos2);
  }
}

TEST_CASE("the frame builder takes fitted planes and lines and keeps their signs sensible",
          "[world][frames]") {
  // Exact data: a top z = 0.8 (normal given downward, which the builder flips to agree with the
  // guess' +z) and an edge along world y through (0.2, 0.5, 0.8), given as -y.
  FrameBuilder b;
  REQUIRE(b.add_plane(Vector3(0, 0, -2), -1.6).ok());
  check_near(b.frame().linear().col(2), Vector3::UnitZ(), 1e-15);
  CHECK_THAT(b.frame().translation().z(), WithinAbs(0.8, 1e-15));
  REQUIRE(b.add_edge_line(Vector3(0.2, 0.5, 0.8), Vector3(0.1, -1.0, 0.0)).ok());
  // The guess' x (world x) is perpendicular to the edge, so the line's sign stays.
  const Vector3 x = b.frame().linear().col(0);
  check_near(x, Vector3(0.1, -1.0, 0.0).normalized(), 1e-15);
  // The guess' origin (world origin) projected onto the edge line in the plane.
  const Vector3 q(0.2, 0.5, 0.8);
  check_near(b.frame().translation(), q + x * x.dot(Vector3(0, 0, 0.8) - q), 1e-15);
  REQUIRE(b.add_corner(Vector3(0.3, -0.5, 0.7)).ok());
  check_near(b.frame().translation(), q + x * x.dot(Vector3(0.3, -0.5, 0.7) - q), 1e-15);

  SECTION("a fitted line's sign follows the current x") {
    FrameBuilder c;
    REQUIRE(c.add_plane(Vector3::UnitZ(), 0.0).ok());
    REQUIRE(c.add_edge_line(Vector3::Zero(), Vector3(-1.0, 0.05, 0.3)).ok());
    CHECK(c.frame().linear().col(0).x() > 0.0);
    CHECK_THAT(c.frame().linear().col(0).z(), WithinAbs(0.0, 1e-15));
  }
  SECTION("adding the plane again re-projects the edge and corner") {
    REQUIRE(b.add_plane(Vector3::UnitZ(), 0.9).ok());
    CHECK(b.fixed().complete());
    CHECK_THAT(b.frame().translation().z(), WithinAbs(0.9, 1e-15));
  }
}

TEST_CASE("the frame builder refuses steps out of order and degenerate edges", "[world][frames]") {
  FrameBuilder b;
  auto s = b.add_edge(Vector3::Zero(), Vector3::UnitX());
  CHECK(s.code() == Errc::invalid_argument);
  check_contains(s.error().message, "add_plane first");
  s = b.add_corner(Vector3::Zero());
  CHECK(s.code() == Errc::invalid_argument);
  check_contains(s.error().message, "add_edge");
  CHECK(b.fixed().total() == 0);

  REQUIRE(b.add_plane(Vector3(0, 0, 0), Vector3(1, 0, 0), Vector3(0, 1, 0)).ok());
  const Isometry3 before = b.frame();
  SECTION("an edge along the normal") {
    s = b.add_edge(Vector3(0, 0, 0), Vector3(0.001, 0, 1));
    CHECK(s.code() == Errc::degenerate);
    check_contains(s.error().message, "|d × n| / (|d| |n|)");
    check_contains(s.error().message, "min_sine = 0.01");
  }
  SECTION("coincident edge touches") {
    s = b.add_edge(Vector3(0.1, 0, 0), Vector3(0.1, 0, 0));
    CHECK(s.code() == Errc::degenerate);
    check_contains(s.error().message, "coincide");
  }
  SECTION("collinear plane touches") {
    s = b.add_plane(Vector3(0, 0, 0), Vector3(1, 0, 0), Vector3(2, 0, 0));
    CHECK(s.code() == Errc::degenerate);
    check_contains(s.error().message, "add_plane");
    check_contains(s.error().message, "sine of the angle");
  }
  SECTION("a NaN corner") {
    REQUIRE(b.add_edge(Vector3(0, 0, 0), Vector3(1, 0, 0)).ok());
    const Isometry3 with_edge = b.frame();
    s = b.add_corner(Vector3(std::numeric_limits<double>::quiet_NaN(), 0, 0));
    CHECK(s.code() == Errc::not_finite);
    CHECK(b.frame().isApprox(with_edge));
    CHECK(b.fixed().translation == 2);
  }
  SECTION("a zero plane normal") {
    s = b.add_plane(Vector3::Zero(), 1.0);
    CHECK(s.code() == Errc::degenerate);
  }
  CHECK(b.fixed().rotation >= 2);
  if (b.fixed().rotation == 2) {
    CHECK(b.frame().isApprox(before));
  }
}

TEST_CASE("the vision frame: x horizontal along the latch line, z Global z, origin at the latch",
          "[world][frames][cabinet]") {
  const Vector3 latch(0.9, -0.1, 0.75);
  SECTION("a tilted line is made horizontal and points along the hint") {
    const Vector3 d = Vector3(0.0, -1.0, 0.0) + 0.1 * Vector3::UnitZ();  // 5.7 degrees tilt
    auto f = forcesense::vision_frame(latch, d, Vector3(0, 1, 0));
    REQUIRE(f.has_value());
    check_near(f->T_world_workpiece.linear().col(0), Vector3(0, 1, 0), 1e-15);
    check_near(f->T_world_workpiece.linear().col(2), Vector3::UnitZ(), 1e-15);
    check_near(f->T_world_workpiece.linear().col(1), Vector3(-1, 0, 0), 1e-15);
    check_near(f->T_world_workpiece.translation(), latch, 0.0);
    CHECK_THAT(f->line_tilt, WithinAbs(std::atan(0.1), 1e-15));
  }
  SECTION("a nearly vertical line is refused with its sine in the message") {
    // 5 degrees from vertical: sine 0.0872 < 0.2.
    const double a = 5.0 * std::numbers::pi / 180.0;
    auto f =
        forcesense::vision_frame(latch, Vector3(std::sin(a), 0, std::cos(a)), Vector3::UnitX());
    REQUIRE_FALSE(f.has_value());
    CHECK(f.code() == Errc::degenerate);
    check_contains(f.error().message, "nearly vertical");
    check_contains(f.error().message, "0.0872");
    check_contains(f.error().message, "min_sine_to_vertical = 0.2");
  }
  SECTION("an exactly vertical line and a NaN are refused") {
    CHECK(forcesense::vision_frame(latch, Vector3::UnitZ(), Vector3::UnitX()).code() ==
          Errc::degenerate);
    CHECK(forcesense::vision_frame(latch, Vector3(std::numeric_limits<double>::quiet_NaN(), 0, 0),
                                   Vector3::UnitX())
              .code() == Errc::not_finite);
  }
  SECTION("a non-default up vector") {
    forcesense::VisionFrameOptions o;
    o.up = Vector3(0, 0, -3);
    auto f = forcesense::vision_frame(latch, Vector3(1, 0, 0), Vector3(1, 0, 0), o);
    REQUIRE(f.has_value());
    check_near(f->T_world_workpiece.linear().col(2), Vector3(0, 0, -1), 1e-15);
    check_near(f->T_world_workpiece.linear().col(1), Vector3(0, -1, 0), 1e-15);
  }
  SECTION("the heading standard deviation propagates the line's tilt covariance") {
    // A hand-made fit result: direction along world -y tilted 30 degrees up, basis across it,
    // tilt standard deviations 0.01 (toward col 0) and 0.02 rad (toward col 1). Monte Carlo on
    // the horizontal heading gives the reference.
    const double a = 30.0 * std::numbers::pi / 180.0;
    forcesense::Line3Fit line;
    line.direction = Vector3(0.0, -std::cos(a), std::sin(a));
    line.basis.col(0) = Vector3::UnitX();
    line.basis.col(1) = line.direction.cross(Vector3::UnitX());
    line.covariance.setZero();
    line.covariance(2, 2) = 1e-4;
    line.covariance(3, 3) = 4e-4;
    auto f = forcesense::vision_frame(latch, line, Vector3(0, -1, 0));
    REQUIRE(f.has_value());
    std::mt19937 rng(Catch::rngSeed());
    std::normal_distribution<double> n(0.0, 1.0);
    double sum2 = 0.0;
    const int count = 20000;
    for (int i = 0; i < count; ++i) {
      const Vector3 d =
          line.direction + 0.01 * n(rng) * line.basis.col(0) + 0.02 * n(rng) * line.basis.col(1);
      const double heading = std::atan2(d.x(), -d.y());  // 0 along -y
      sum2 += heading * heading;
    }
    const double mc_sd = std::sqrt(sum2 / count);
    // Only col 0 (world x) changes the heading: 0.01 / cos 30° = 0.01155 rad.
    CHECK_THAT(f->yaw_sd, WithinAbs(0.01 / std::cos(a), 1e-12));
    CHECK_THAT(f->yaw_sd, WithinRel(mc_sd, 0.03));  // 20000 samples: ~0.5% sampling error
    CHECK_THAT(f->covariance(5, 5), WithinRel(f->yaw_sd * f->yaw_sd, 1e-12));
  }
}

TEST_CASE("the vision frame from 20 noisy cloud points beside the latch",
          "[world][frames][cabinet]") {
  // Cabinet demonstration step 1: the operator clicks the latch; 20 equally spaced cloud points
  // left and right of it (10 each side, 1 cm apart from 2 cm out) are fitted with a line. The
  // door face is yawed, the latch line is horizontal; the cloud has a synthetic 2 mm of noise
  // per coordinate. The reported heading sd must cover the heading error like a Gaussian:
  // within 3 sd in >= 99% of 1000 trials (99.73% expected) and a mean squared z-score within
  // 15% of 1 (sd of the mean for 1000 trials: 4.5%).
  std::mt19937 rng(Catch::rngSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double sd = 2e-3;
  forcesense::VisionFrameOptions options;
  options.cloud_point_sd = sd;
  options.latch_covariance = Matrix3::Identity() * 25e-6;
  options.vertical_sd = 0.5 * std::numbers::pi / 180.0;
  SECTION("1000 trials: frame axes, origin and a consistent heading sd") {
    int inside = 0;
    double z2 = 0.0;
    const int trials = 1000;
    for (int trial = 0; trial < trials; ++trial) {
      const double yaw = std::numbers::pi / 2.0 + 0.5 * u(rng);
      const Vector3 x_true(std::cos(yaw), std::sin(yaw), 0.0);
      const Vector3 latch(0.9 + 0.05 * u(rng), -0.1 + 0.05 * u(rng), 0.75);
      std::vector<Vector3> cloud;
      for (int k = -11; k <= 11; ++k) {
        if (k >= -1 && k <= 1) {
          continue;  // the latch itself
        }
        cloud.push_back(latch + 0.01 * k * x_true + gaussian_offset(rng, sd));
      }
      REQUIRE(cloud.size() == 20);
      auto f = forcesense::vision_frame(latch, cloud, options);
      REQUIRE(f.has_value());
      const Matrix3 R = f->T_world_workpiece.linear();
      check_near(R.col(2), Vector3::UnitZ(), 1e-12);
      check_near(f->T_world_workpiece.translation(), latch, 0.0);
      CHECK(R.col(0).dot(x_true) > 0.99);  // first point to last: along +x_true
      CHECK_THAT(R.col(0).z(), WithinAbs(0.0, 1e-12));
      CHECK_THAT((R.transpose() * R - Matrix3::Identity()).norm(), WithinAbs(0.0, 1e-12));
      const double heading_error = std::atan2(x_true.cross(R.col(0)).z(), x_true.dot(R.col(0)));
      REQUIRE(f->yaw_sd > 0.0);
      inside += std::abs(heading_error) <= 3.0 * f->yaw_sd ? 1 : 0;
      z2 += (heading_error / f->yaw_sd) * (heading_error / f->yaw_sd);
      if (trial == 0) {
        // The covariance of the frame: latch block, heading about z, vertical_sd about x and y.
        CHECK((f->covariance.topLeftCorner<3, 3>() - options.latch_covariance).norm() == 0.0);
        CHECK_THAT(f->covariance(3, 3),
                   WithinRel(options.vertical_sd * options.vertical_sd, 1e-12));
        CHECK_THAT(f->covariance(5, 5), WithinRel(f->yaw_sd * f->yaw_sd, 1e-12));
        // Independent reference for the heading sd: sigma / sqrt(sum of squared spacings).
        double s2 = 0.0;
        for (int k = 2; k <= 11; ++k) {
          s2 += 2.0 * (0.01 * k) * (0.01 * k);
        }
        CHECK_THAT(f->yaw_sd, WithinRel(sd / std::sqrt(s2), 0.05));
      }
    }
    INFO(inside << " of 1000 within 3 sd; mean z^2 " << z2 / trials);
    CHECK(inside >= 990);
    CHECK_THAT(z2 / trials, WithinRel(1.0, 0.15));
  }

  SECTION("cloud points above and below the latch (a vertical line) are refused") {
    std::vector<Vector3> cloud;
    for (int k = 2; k <= 21; ++k) {
      cloud.push_back(Vector3(0.9, -0.1, 0.75 + 0.01 * k) + gaussian_offset(rng, sd));
    }
    auto f = forcesense::vision_frame(Vector3(0.9, -0.1, 0.75), cloud, options);
    REQUIRE_FALSE(f.has_value());
    CHECK(f.code() == Errc::degenerate);
    check_contains(f.error().message, "nearly vertical");
  }
  SECTION("too few or coincident cloud points are refused with the fit's message") {
    const std::vector<Vector3> one{Vector3(0.9, -0.1, 0.75)};
    auto f = forcesense::vision_frame(Vector3(0.9, -0.1, 0.75), one, options);
    REQUIRE_FALSE(f.has_value());
    check_contains(f.error().message, "vision_frame: ");
    const std::vector<Vector3> same(20, Vector3(0.9, -0.1, 0.75));
    f = forcesense::vision_frame(Vector3(0.9, -0.1, 0.75), same, options);
    REQUIRE_FALSE(f.has_value());
    CHECK(f.code() == Errc::degenerate);
  }
}

TEST_CASE("a plane fitted to many touches fixes z better than three touches", "[world][frames]") {
  // Same synthetic table as above, 0.2 mm touch noise. Mean normal error over 300 trials: 12
  // touches over the top (fit_plane) against 3. The fitted edge (fit_line over 6 side touches)
  // then fixes x, and the corner the origin.
  std::mt19937 rng(Catch::rngSeed());
  const double sd = 0.2e-3;
  double err3 = 0.0;
  double err12 = 0.0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    const Isometry3 T_true = random_pose(rng);
    auto touch = [&](double x, double y, double z) {
      return Vector3(T_true * Vector3(x, y, z) + gaussian_offset(rng, sd));
    };
    const Vector3 z_true = T_true.linear().col(2);
    FrameBuilder three(T_true);
    REQUIRE(three.add_plane(touch(0.1, 0.1, 0), touch(0.5, 0.1, 0), touch(0.3, 0.35, 0)).ok());
    err3 += std::acos(std::min(1.0, three.frame().linear().col(2).dot(z_true)));

    std::vector<Vector3> top;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 3; ++j) {
        top.push_back(touch(0.1 + 0.133 * i, 0.1 + 0.125 * j, 0.0));
      }
    }
    auto plane = forcesense::fit_plane(top);
    REQUIRE(plane.has_value());
    FrameBuilder many(T_true);
    REQUIRE(many.add_plane(*plane).ok());
    err12 += std::acos(std::min(1.0, many.frame().linear().col(2).dot(z_true)));

    std::vector<Vector3> side;
    for (int i = 0; i < 6; ++i) {
      side.push_back(touch(0.05 + 0.1 * i, 0.0, -0.02));
    }
    auto edge = forcesense::fit_line(side);
    REQUIRE(edge.has_value());
    REQUIRE(many.add_edge(*edge).ok());
    REQUIRE(many.add_corner(touch(0.0, 0.1, -0.02)).ok());
    CHECK(many.fixed().complete());
    CHECK(rotation_error(many.frame(), T_true) < 5e-3);
    CHECK(position_error(many.frame(), T_true) < 1.5e-3);
  }
  INFO("mean normal error: 3 touches " << err3 / trials << " rad, 12 touches " << err12 / trials);
  CHECK(err12 < 0.75 * err3);  // observed about 0.6
}

TEST_CASE(
    "the three-point frame reports its conditioning and an orientation covariance that "
    "matches Monte Carlo",
    "[world][frames][quality]") {
  // 0.1 m edges, 0.1 mm touch noise per coordinate. "thin": p3 at sine 0.0102 from p2 - p1,
  // just above the default min_sine of 0.01 (z errors of several degrees); "good": a right
  // triangle.
  constexpr double sd = 1e-4;
  const forcesense::FrameTolerances tol;
  const double a = std::asin(0.0102);

  struct Case {
    const char* name;
    Vector3 p3;
    double max_z_sd;  // [rad]: expected order of the z-axis error
  };

  const Case cases[] = {{"thin", Vector3(0.1 * std::cos(a), 0.1 * std::sin(a), 0.0), 0.5},
                        {"good", Vector3(0.0, 0.1, 0.0), 0.01}};
  const Vector3 p1(0.4, -0.1, 0.8);
  const Vector3 p2 = p1 + Vector3(0.1, 0.0, 0.0);
  for (const Case& c : cases) {
    INFO("case " << c.name);
    const Vector3 p3 = p1 + c.p3;
    const auto T = forcesense::frame_from_three_points(p1, p2, p3, tol, sd);
    REQUIRE(T);
    // Smallest height = twice the area over the longest edge.
    const double area2 = 0.1 * c.p3.y();
    const double longest = std::max({0.1, c.p3.norm(), (c.p3 - Vector3(0.1, 0, 0)).norm()});
    CHECK_THAT(T->conditioning, WithinRel(area2 / (longest * longest), 1e-9));
    CHECK(T->touch_sd == sd);
    // Monte Carlo: sd of each rotation-vector component (world axes) of Exp(φ) = R_noisy Rᵀ.
    std::mt19937 rng(Catch::rngSeed());
    std::normal_distribution<double> n(0.0, sd);
    Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
    double z_sq = 0.0;
    int used = 0;
    constexpr int trials = 4000;
    for (int i = 0; i < trials; ++i) {
      const Vector3 q1 = p1 + Vector3(n(rng), n(rng), n(rng));
      const Vector3 q2 = p2 + Vector3(n(rng), n(rng), n(rng));
      const Vector3 q3 = p3 + Vector3(n(rng), n(rng), n(rng));
      forcesense::FrameTolerances loose;
      loose.min_sine = 1e-9;
      const auto Ti = forcesense::frame_from_three_points(q1, q2, q3, loose);
      REQUIRE(Ti);
      const Eigen::AngleAxisd aa(Ti->linear() * T->linear().transpose());
      sum_sq += (aa.angle() * aa.axis()).cwiseAbs2();
      const double cz = std::clamp(Ti->linear().col(2).dot(T->linear().col(2)), -1.0, 1.0);
      z_sq += std::acos(cz) * std::acos(cz);
      ++used;
    }
    const Eigen::Vector3d empirical = (sum_sq / used).cwiseSqrt();
    const Eigen::Vector3d predicted = T->orientation_covariance.diagonal().cwiseSqrt();
    INFO("predicted sd " << predicted.transpose() << " rad, empirical " << empirical.transpose());
    INFO("z axis: predicted " << T->z_axis_sd() << " rad, empirical " << std::sqrt(z_sq / used));
    // Components above a tenth of the largest (the others are ~0 and dominated by second order).
    for (int k = 0; k < 3; ++k) {
      if (predicted(k) > 0.1 * predicted.maxCoeff()) {
        CHECK_THAT(empirical(k), WithinRel(predicted(k), 0.2));
      }
    }
    CHECK_THAT(std::sqrt(z_sq / used), WithinRel(T->z_axis_sd(), 0.2));
    CHECK(T->z_axis_sd() < c.max_z_sd);
    CHECK(forcesense::test::eigenvalues_above(
        T->covariance + 1e-18 * forcesense::Matrix6::Identity(), 0.0));
  }
  SECTION("without a stated touch noise the covariance is zero and the quality still given") {
    const auto T = forcesense::frame_from_three_points({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
    REQUIRE(T);
    CHECK(T->orientation_covariance.isZero(0.0));
    CHECK_THAT(T->conditioning, WithinRel(1.0 / 2.0, 1e-12));  // height 1/sqrt2 over sqrt2
    CHECK_THAT(T->sine, WithinRel(1.0, 1e-12));
    const Isometry3 plain = *T;  // existing callers use it as an Isometry3
    CHECK(plain.isApprox(Isometry3::Identity()));
  }
}

TEST_CASE(
    "frame tolerances that are not positive and a frame builder with a NaN guess are "
    "refused",
    "[world][frames]") {
  for (const double bad : {0.0, -0.01}) {
    forcesense::FrameTolerances tol;
    tol.min_sine = bad;
    // Exactly collinear points: a zero threshold used to give an "ok" frame with det 0.
    const auto T = forcesense::frame_from_three_points({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, tol);
    REQUIRE_FALSE(T);
    CHECK(T.code() == Errc::invalid_argument);
    check_contains(T.error().message, "min_sine");
    forcesense::FrameTolerances len;
    len.min_length = bad;
    const auto U = forcesense::frame_from_three_points({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, len);
    REQUIRE_FALSE(U);
    CHECK(U.code() == Errc::invalid_argument);
    FrameBuilder b(Isometry3::Identity(), tol);
    CHECK(b.add_plane(Vector3::UnitZ(), 0.5).code() == Errc::invalid_argument);
    CHECK(b.status().code() == Errc::invalid_argument);
  }
  Isometry3 guess = Isometry3::Identity();
  guess.translation().x() = std::numeric_limits<double>::quiet_NaN();
  FrameBuilder b(guess);
  CHECK(b.status().code() == Errc::not_finite);
  const auto s = b.add_plane({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  REQUIRE_FALSE(s);
  CHECK(s.code() == Errc::not_finite);
  check_contains(s.error().message, "initial guess");
  CHECK(b.fixed().total() == 0);
  Isometry3 sheared = Isometry3::Identity();
  sheared.linear()(0, 1) = 0.5;
  FrameBuilder c(sheared);
  CHECK(c.add_plane(Vector3::UnitZ(), 0.0).code() == Errc::invalid_argument);
  CHECK(FrameBuilder().status());
}

TEST_CASE("add_edge refuses touches closer than min_length once projected onto the plane",
          "[world][frames]") {
  FrameBuilder b;
  REQUIRE(b.add_plane(Vector3::UnitZ(), 0.0));
  // 3 µm apart, but 0.5 µm across the plane: below the default min_length of 1 µm.
  const auto s = b.add_edge(Vector3(0.2, 0.1, 0.0), Vector3(0.2 + 0.5e-6, 0.1, 2.96e-6));
  REQUIRE_FALSE(s);
  CHECK(s.code() == Errc::degenerate);
  check_contains(s.error().message, "projected");
  CHECK(b.fixed().total() == 3);
  CHECK(b.add_edge(Vector3(0.2, 0.1, 0.0), Vector3(0.3, 0.1, 1e-3)));
  CHECK(b.fixed().total() == 5);
}

TEST_CASE(
    "the direction form of the vision frame carries a heading variance and enters a world "
    "model",
    "[world][frames][vision]") {
  forcesense::VisionFrameOptions options;
  options.latch_covariance = Matrix3::Identity() * 1e-6;
  options.vertical_sd = 0.01;
  options.direction_sd = 0.02;
  const Vector3 d = Vector3(1.0, 0.0, 0.5).normalized();  // horizontal part 0.894
  const auto f = forcesense::vision_frame(Vector3(0.8, 0.1, 0.9), d, Vector3::UnitX(), options);
  REQUIRE(f);
  CHECK_THAT(f->yaw_sd, WithinRel(0.02 / (2.0 / std::sqrt(5.0)), 1e-12));
  CHECK_THAT(f->covariance(5, 5), WithinRel(f->yaw_sd * f->yaw_sd, 1e-12));
  forcesense::WorldModel model;
  CHECK(model.add("workpiece", forcesense::frame_feature(*f), forcesense::Source::vision, 0.0));
  options.direction_sd = -1.0;
  CHECK(forcesense::vision_frame(Vector3::Zero(), d, Vector3::UnitX(), options).code() ==
        Errc::invalid_argument);
}
