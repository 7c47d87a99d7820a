// Chain<Robot>: the description concept, body indices, fixed sizes and gravity accessors.
#include <array>
#include <string_view>
#include <type_traits>

#include <forcesense/chain.hpp>
#include <forcesense/robots.hpp>

#include "support/catch.hpp"
#include "support/chain_reference.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

// A named namespace: Clang flags unused members of internal-linkage classes.
namespace chain_test_fixtures {

struct MissingFlange {
  static constexpr std::string_view name = "x";
  static constexpr std::array<fs::DhLink, 2> links{};
  static constexpr std::array<fs::LinkMass, 2> masses{};
  static constexpr std::array<fs::JointLimits, 2> limits{};
  static constexpr std::array<double, 3> gravity{};
};

struct MismatchedSizes {
  static constexpr std::string_view name = "x";
  static constexpr std::array<fs::DhLink, 2> links{};
  static constexpr std::array<fs::LinkMass, 3> masses{};
  static constexpr std::array<fs::JointLimits, 2> limits{};
  static constexpr fs::DhLink flange{};
  static constexpr std::array<double, 3> gravity{};
};

struct WrongElementType {
  static constexpr std::string_view name = "x";
  static constexpr std::array<double, 2> links{};
  static constexpr std::array<fs::LinkMass, 2> masses{};
  static constexpr std::array<fs::JointLimits, 2> limits{};
  static constexpr fs::DhLink flange{};
  static constexpr std::array<double, 3> gravity{};
};

struct NoJoints {
  static constexpr std::string_view name = "x";
  static constexpr std::array<fs::DhLink, 0> links{};
  static constexpr std::array<fs::LinkMass, 0> masses{};
  static constexpr std::array<fs::JointLimits, 0> limits{};
  static constexpr fs::DhLink flange{};
  static constexpr std::array<double, 3> gravity{};
};

}  // namespace chain_test_fixtures

using chain_test_fixtures::MismatchedSizes;
using chain_test_fixtures::MissingFlange;
using chain_test_fixtures::NoJoints;
using chain_test_fixtures::WrongElementType;

TEST_CASE("the RobotDescription concept accepts the robots and rejects malformed descriptions",
          "[chain][concept]") {
  static_assert(fs::RobotDescription<fs::robots::RrcK1207i>);
  static_assert(fs::RobotDescription<fs::robots::SchunkLwa3>);
  static_assert(fs::RobotDescription<fs::robots::FrankaPanda>);
  static_assert(fs::RobotDescription<fs::robots::BarrettBh8Finger<1>>);
  static_assert(fs::RobotDescription<fs::robots::BarrettBh8Finger<2>>);
  static_assert(fs::RobotDescription<fs::robots::BarrettBh8Finger<3>>);
  static_assert(fs::RobotDescription<ft::Planar2>);
  static_assert(fs::RobotDescription<ft::MixedChain>);
  static_assert(!fs::RobotDescription<MissingFlange>);
  static_assert(!fs::RobotDescription<MismatchedSizes>);
  static_assert(!fs::RobotDescription<WrongElementType>);
  static_assert(!fs::RobotDescription<NoJoints>);
  static_assert(!fs::RobotDescription<int>);
  SUCCEED("checked at compile time");
}

TEST_CASE("body indices and fixed sizes follow the agreed layout", "[chain]") {
  using Arm = fs::Chain<fs::robots::FrankaPanda>;
  static_assert(Arm::dof == 7 && Arm::base == 0 && Arm::flange == 8 && Arm::tool == 9);
  static_assert(Arm::body_count == 10);
  static_assert(Arm::JointVector::RowsAtCompileTime == 7);
  static_assert(Arm::Jacobian::RowsAtCompileTime == 6 && Arm::Jacobian::ColsAtCompileTime == 7);
  using F3 = fs::Chain<fs::robots::BarrettBh8Finger<3>>;
  static_assert(F3::dof == 2 && F3::flange == 3 && F3::tool == 4);
  static_assert(fs::Chain<ft::MixedChain>::joint_type(2) == fs::JointType::prismatic);
  static_assert(fs::Chain<ft::MixedChain>::joint_type(3) == fs::JointType::revolute);
  SUCCEED("checked at compile time");
}

TEST_CASE("gravity_base returns the description's gravity and gravity_world rotates it",
          "[chain]") {
  using Arm = fs::Chain<fs::robots::RrcK1207i>;
  Arm arm;
  CHECK(Arm::gravity_base() == fs::Vector3(-9.80665, 0.0, 0.0));
  CHECK(arm.T_world_base.isApprox(fs::Isometry3::Identity()));
  CHECK(arm.T_flange_tool.isApprox(fs::Isometry3::Identity()));
  // The thesis mounting: base x0 up (world z), y0 = world y, z0 = world -x (columns of R are
  // the base axes in the world). Gravity -x0 must then be world -z.
  arm.T_world_base.linear() << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  CHECK(arm.gravity_world().isApprox(fs::Vector3(0.0, 0.0, -9.80665), 1e-15));
}
