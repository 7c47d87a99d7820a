// Sensors for the isolation tests and benchmarks (test/bench support only): the Schunk LWA3 with an
// ATI Gamma SI-130-10 on its flange, the RRC K1207i's joint torque sensors, and a 100-taxel skin
// on the K1207i. The tool, the sensor offset and the taxel layout are test values, not robot data.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>

#include <Eigen/Geometry>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>
#include <forcesense/sensors/contact_skin.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>
#include <forcesense/sensors/six_axis.hpp>

namespace forcesense::test {

using Lwa3 = Chain<robots::SchunkLwa3>;
using K1207i = Chain<robots::RrcK1207i>;
using Lwa3State = ChainState<Lwa3>;
using K1207iState = ChainState<K1207i>;
using Lwa3Wrist = SixAxisWrist<Lwa3>;
using K1207iJoints = JointTorqueSensors<K1207i>;
constexpr int skin_taxels = 100;
using K1207iSkin = TaxelSkin<K1207i, skin_taxels>;

/// The LWA3 with a 0.12 m tool (hand) beyond the flange.
inline Lwa3 lwa3_arm() {
  Lwa3 arm;
  arm.T_flange_tool.translation() = Vector3(0.0, 0.0, 0.12);
  return arm;
}

/// An ATI Gamma SI-130-10 on the LWA3's flange, 20 mm out and turned 30 degrees about z, carrying
/// a 0.9 kg hand with its CoG 60 mm along the sensor's z axis.
inline Lwa3Wrist lwa3_wrist(double tool_mass = 0.9) {
  Isometry3 T = Isometry3::Identity();
  T.translate(Vector3(0.0, 0.0, 0.02));
  T.rotate(Eigen::AngleAxisd(std::numbers::pi / 6.0, Vector3::UnitZ()));
  return *Lwa3Wrist::make(Lwa3::flange, T, ati_gamma_si_130_10,
                          {tool_mass, Vector3(0.002, -0.001, 0.06)});
}

/// The K1207i's joint torque sensors with a 600 N m range on every joint.
inline K1207iJoints k1207i_joints() {
  return *K1207iJoints::make(K1207i::JointVector::Constant(600.0));
}

/// 100 taxels of 1 cm^2 on links 3 to 7 of the K1207i (20 per link, in rings of 4 around the
/// link's z axis at 5 heights), 80 N range.
inline K1207iSkin k1207i_skin() {
  std::array<Taxel, skin_taxels> taxels{};
  for (std::size_t i = 0; i < taxels.size(); ++i) {
    const double a = std::numbers::pi / 2.0 * static_cast<double>(i % 4);
    const double h = 0.03 * static_cast<double>((i / 4) % 5);
    const Vector3 n(std::cos(a), std::sin(a), 0.0);
    taxels[i] = {3 + static_cast<int>(i / 20), 0.06 * n + Vector3(0.0, 0.0, h), n, 1e-4};
  }
  return *K1207iSkin::make(taxels, 80.0);
}

}  // namespace forcesense::test
