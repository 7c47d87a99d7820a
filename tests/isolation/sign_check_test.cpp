// check_sign_convention: synthetic readings of a sensor with a known defect (a flipped force axis,
// swapped axes, a mounting turned 90 or 180 degrees, a sensor read in lbf) with the Gamma's noise
// and a bias; each must be found and named, and a correct sensor must be called consistent.
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <forcesense/core/units.hpp>
#include <forcesense/isolation/sign_check.hpp>

#include "support/catch.hpp"
#include "support/chain_samples.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;
using Catch::Matchers::WithinAbs;

namespace {

const fs::Payload kTool{2.0, fs::Vector3(0.03, 0.02, 0.08)};

struct Poses {
  std::vector<ft::Lwa3State> states;
  std::vector<ft::Lwa3Wrist::Sample> samples;
};

// Readings of the model's sensor in 8 random poses, passed through `F` (forces) and `N`
// (torques) as the defective driver would, plus a bias and the Gamma's noise.
Poses readings(const ft::Lwa3Wrist& wrist,
               const fs::Matrix3& F,
               const fs::Matrix3& N,
               unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nf(0.0, 0.05);
  std::normal_distribution<double> nt(0.0, 0.002);
  Poses p;
  for (int k = 0; k < 8; ++k) {
    ft::Lwa3State s(ft::lwa3_arm());
    REQUIRE(s.update(ft::random_joint_positions<ft::Lwa3>(rng)));
    const fs::Vector6 m = wrist.internal(s, kTool);
    ft::Lwa3Wrist::Sample smp;
    smp.value.head<3>() = F * m.head<3>() + fs::Vector3(1.0, -2.0, 3.0);
    smp.value.tail<3>() = N * m.tail<3>() + fs::Vector3(0.05, 0.02, -0.04);
    for (int i = 0; i < 3; ++i) {
      smp.value(i) += nf(rng);
      smp.value(i + 3) += nt(rng);
    }
    p.states.push_back(s);
    p.samples.push_back(smp);
  }
  return p;
}

fs::Expected<fs::SignCheck> run(const ft::Lwa3Wrist& wrist, const Poses& p) {
  return fs::check_sign_convention(wrist, std::span<const ft::Lwa3State>(p.states),
                                   std::span<const ft::Lwa3Wrist::Sample>(p.samples), kTool);
}

bool has(const std::string& s, const char* what) {
  return s.find(what) != std::string::npos;
}

}  // namespace

TEST_CASE("a sensor that matches its model is consistent", "[isolation][sign_check]") {
  const auto wrist = ft::lwa3_wrist();
  const auto r = run(wrist, readings(wrist, fs::Matrix3::Identity(), fs::Matrix3::Identity(), 1));
  REQUIRE(r.has_value());
  INFO(r->finding);
  CHECK(r->consistent);
  CHECK_FALSE(r->left_handed);
  CHECK_FALSE(r->rotated);
  CHECK_THAT(r->force_scale, WithinAbs(1.0, 0.01));
  CHECK((r->bias.head<3>() - fs::Vector3(1.0, -2.0, 3.0)).norm() < 0.2);
  CHECK(r->torque_axis_sign[0] == 1);
  CHECK(r->torque_axis_sign[1] == 1);
  CHECK(has(r->finding, "consistent"));
}

TEST_CASE("a flipped force axis is found and named", "[isolation][sign_check]") {
  const auto wrist = ft::lwa3_wrist();
  const fs::Matrix3 flip_y = fs::Vector3(1.0, -1.0, 1.0).asDiagonal();
  const auto r = run(wrist, readings(wrist, flip_y, fs::Matrix3::Identity(), 2));
  REQUIRE(r.has_value());
  INFO(r->finding);
  CHECK_FALSE(r->consistent);
  CHECK(r->left_handed);
  CHECK_FALSE(r->force_axis_flipped[0]);
  CHECK(r->force_axis_flipped[1]);
  CHECK_FALSE(r->force_axis_flipped[2]);
  CHECK(has(r->finding, "force axis y is flipped"));
  CHECK_FALSE(r->torque_follows_force_frame);  // the torques are still the model's
  CHECK(r->torque_axis_sign[0] == 1);

  SECTION("and a reversed force (all three axes)") {
    const auto all =
        run(wrist, readings(wrist, -fs::Matrix3::Identity(), fs::Matrix3::Identity(), 3));
    REQUIRE(all.has_value());
    CHECK(has(all->finding, "all three force axes are flipped"));
  }
  SECTION("and a flipped torque axis") {
    const fs::Matrix3 flip_nx = fs::Vector3(-1.0, 1.0, 1.0).asDiagonal();
    const auto t = run(wrist, readings(wrist, fs::Matrix3::Identity(), flip_nx, 4));
    REQUIRE(t.has_value());
    INFO(t->finding);
    CHECK_FALSE(t->left_handed);
    CHECK(t->torque_axis_sign[0] == -1);
    CHECK(has(t->finding, "torque axis x is flipped"));
  }
}

TEST_CASE("a left-handed sensor frame (swapped axes) is found", "[isolation][sign_check]") {
  const auto wrist = ft::lwa3_wrist();
  fs::Matrix3 swap;
  swap << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  const auto r = run(wrist, readings(wrist, swap, swap, 5));
  REQUIRE(r.has_value());
  INFO(r->finding);
  CHECK(r->left_handed);
  CHECK_FALSE(r->force_axis_flipped[0]);
  CHECK(has(r->finding, "left-handed"));
  CHECK(has(r->finding, "measured x = model +y"));
  CHECK(r->torque_follows_force_frame);
}

TEST_CASE("a wrong mounting rotation is found with its angle and axis", "[isolation][sign_check]") {
  const auto wrist = ft::lwa3_wrist();
  SECTION("90 degrees about z") {
    // The real sensor frame is the model's turned by +90 deg about z: readings in it are R^T f.
    const fs::Matrix3 R = Eigen::AngleAxisd(std::numbers::pi / 2.0, fs::Vector3::UnitZ())
                              .toRotationMatrix()
                              .transpose();
    const auto r = run(wrist, readings(wrist, R, R, 6));
    REQUIRE(r.has_value());
    INFO(r->finding);
    CHECK(r->rotated);
    CHECK_FALSE(r->left_handed);
    CHECK_THAT(fs::units::to_deg(r->rotation_angle), WithinAbs(90.0, 1.0));
    CHECK(std::abs(r->rotation_axis.z()) > 0.999);
    CHECK(r->torque_follows_force_frame);
    CHECK(has(r->finding, "mounting rotation differs"));
  }
  SECTION("180 degrees about z, the same as x and y flipped") {
    const fs::Matrix3 R = fs::Vector3(-1.0, -1.0, 1.0).asDiagonal();
    const auto r = run(wrist, readings(wrist, R, R, 7));
    REQUIRE(r.has_value());
    INFO(r->finding);
    CHECK(r->rotated);
    CHECK_THAT(fs::units::to_deg(r->rotation_angle), WithinAbs(180.0, 1.0));
    CHECK(has(r->finding, "other than z are flipped"));
    CHECK(r->torque_follows_force_frame);
    for (std::size_t i = 0; i < 3; ++i) {
      CHECK(r->torque_axis_sign[i] == (r->torque_axis_excited[i] ? 1 : 0));
    }
    CHECK_FALSE(has(r->finding, "torque axis x is flipped"));
  }
  SECTION("a 1 degree error is below the tolerance") {
    const fs::Matrix3 R =
        Eigen::AngleAxisd(fs::units::from_deg(1.0), fs::Vector3::UnitX()).toRotationMatrix();
    const auto r = run(wrist, readings(wrist, R, R, 8));
    REQUIRE(r.has_value());
    CHECK_FALSE(r->rotated);
  }
}

TEST_CASE("a sensor read in the wrong units is found by its scale", "[isolation][sign_check]") {
  const auto wrist = ft::lwa3_wrist();
  const double lbf = fs::units::from_lbf(1.0);
  const auto r =
      run(wrist, readings(wrist, fs::Matrix3::Identity() / lbf, fs::Matrix3::Identity(), 9));
  REQUIRE(r.has_value());
  INFO(r->finding);
  CHECK_THAT(r->force_scale, WithinAbs(1.0 / lbf, 0.005));
  CHECK(has(r->finding, "force scale"));
  CHECK_FALSE(r->consistent);
}

TEST_CASE("check_sign_convention refuses poses that do not turn the sensor",
          "[isolation][sign_check]") {
  const auto wrist = ft::lwa3_wrist();
  auto p = readings(wrist, fs::Matrix3::Identity(), fs::Matrix3::Identity(), 10);
  for (std::size_t k = 1; k < p.states.size(); ++k) {
    p.states[k] = p.states[0];
    p.samples[k] = p.samples[0];
  }
  CHECK(run(wrist, p).code() == fs::Errc::degenerate);
  p.states.resize(4);
  p.samples.resize(4);
  CHECK(run(wrist, p).code() == fs::Errc::too_few_samples);
}
