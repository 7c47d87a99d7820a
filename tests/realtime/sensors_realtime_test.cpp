// Real-time rules for the sensor policies: internal(), contact_map(), check() and the other
// per-cycle members of every policy, and applying a calibration, allocate nothing (counted
// global allocator and Eigen's malloc guard) over many cycles.
#include <array>
#include <cmath>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

namespace {

namespace fs = forcesense;
using Arm = fs::Chain<fs::robots::RrcK1207i>;
using State = fs::ChainState<Arm>;
constexpr int cycles = 1000;

}  // namespace

TEST_CASE("sensor policies allocate nothing per cycle", "[realtime][sensors]") {
  // Setup (may allocate).
  Arm arm;
  arm.T_flange_tool.translation() = fs::Vector3(0.0, 0.0, 0.1);
  State state(arm);
  auto wrist = fs::SixAxisWrist<Arm>::make(Arm::flange, fs::Isometry3::Identity(),
                                           fs::ati_gamma_si_130_10, {1.2, fs::Vector3(0, 0, 0.05)});
  REQUIRE(wrist.has_value());
  auto joints = fs::JointTorqueSensors<Arm>::make(Arm::JointVector::Constant(200.0));
  REQUIRE(joints.has_value());
  std::array<fs::Taxel, 32> taxels{};
  for (std::size_t i = 0; i < taxels.size(); ++i) {
    taxels[i] = {static_cast<int>(1 + i % 7), fs::Vector3(0.01 * static_cast<double>(i), 0, 0),
                 fs::Vector3::UnitZ(), 1e-4};
  }
  auto skin = fs::TaxelSkin<Arm, 32>::make(taxels, 50.0);
  REQUIRE(skin.has_value());
  const fs::SixAxisCalibration six_cal{};
  const fs::JointTorqueCalibration<Arm::dof> joint_cal{};
  const fs::Payload payload{0.5, fs::Vector3(0.0, 0.0, 0.02)};
  fs::SixAxisWrist<Arm>::Sample ws;
  fs::JointTorqueSensors<Arm>::Sample js;
  fs::TaxelSkin<Arm, 32>::Sample ss;
  const fs::Vector3 f(1.0, -2.0, 3.0);
  double sink = 0.0;
  unsigned bad = 0;

  Eigen::internal::set_is_malloc_allowed(false);
  const forcesense::test::AllocationCounter counter;
  for (int k = 0; k < cycles; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    Arm::JointVector q = Arm::JointVector::Constant(std::sin(t));
    if (k % 100 == 99) {
      q(2) = std::nan("");  // the fail-safe path runs too
    }
    const bool ok = state.update(q);
    const int body = k % (Arm::tool + 1);
    const fs::Vector3 p(0.01 * std::cos(t), 0.02, 0.0);

    ws.value = wrist->internal(state, payload) + wrist->contact_map(state, body, p) * f;
    ws.stamp = t;
    ws.sequence = static_cast<std::uint32_t>(k);
    ws.status = fs::netft_status_flags(k % 50 == 0 ? 0x00020000U : 0U);
    bad += wrist->check(ws).ok() ? 0U : 1U;
    sink += wrist->to_wrench(six_cal.measurement(ws.value)).force.x();
    sink += six_cal.wrench(ws.value).torque.z();
    sink += wrist->T_base_sensor(state).translation().z();

    js.value = joints->internal(state, payload) + joints->contact_map(state, body, p) * f;
    js.stamp = t;
    bad += joints->check(js).ok() ? 0U : 1U;
    sink += joint_cal.torque(js.value).sum();

    ss.value = skin->internal(state, payload) + skin->contact_map(state, body, p) * f;
    ss.stamp = t;
    bad += skin->check(ss).ok() ? 0U : 1U;
    sink += static_cast<double>(skin->covering_taxel(body, p)) + skin->taxel(k % 32).area;
    sink += ok ? 0.0 : 1.0;
  }
  const auto allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(bad > 0);            // the NaN and saturated cycles were flagged
  CHECK(bad < 3U * cycles);  // and the others were not
  CHECK(std::isnan(sink));   // NaN predictions of the invalid states propagated
}
