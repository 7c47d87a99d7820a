// Real-time rules for the cabinet-door task: `DoorOpening::step` allocates nothing per cycle
// (counted global allocator and Eigen's malloc guard) over the steps it passes on the simulated
// cabinet, and on the stop paths. `refit()` is setup-class and runs outside the counted calls.
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include <forcesense/isolation/external.hpp>
#include <forcesense/tasks/door_opening.hpp>

#include "forcesense_sim/cabinet.hpp"
#include "forcesense_sim/door_rig.hpp"
#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

namespace fs = forcesense;
namespace sim = forcesense::sim;
namespace ft = forcesense::test;

TEMPLATE_TEST_CASE("the door-opening task allocates nothing per cycle",
                   "[realtime][tasks]",
                   fs::LiftRelease,
                   fs::TurnKnob) {
  // Setup (may allocate): a knob for the knob policy, its axis 8 cm right of the lever's end.
  sim::CabinetParams params;
  params.latch = fs::Vector3(1.0, 0.43, 0.68);
  params.knob = std::is_same_v<TestType, fs::TurnKnob>;
  sim::Cabinet cabinet(params);
  fs::Isometry3 start = fs::Isometry3::Identity();
  start.linear().col(2) = fs::Vector3::UnitX();
  start.linear().col(0) = fs::Vector3::UnitZ();
  start.linear().col(1) = fs::Vector3::UnitX().cross(fs::Vector3::UnitZ());
  start.translation() = params.latch - fs::Vector3(0.25, 0.0, 0.05);
  auto rig = sim::DoorRig::make(sim::DoorRigConfig{}, start, 3);
  REQUIRE(rig.has_value());
  fs::DoorConfig config;
  config.tips = rig->tips_ee();
  config.point_sd = 0.5e-3;
  fs::DoorVision vision;
  vision.latch = params.latch;
  vision.into_face = cabinet.into_face();
  auto task = fs::DoorOpening<sim::DoorArm, TestType>::make(rig->wrist(), config, vision);
  REQUIRE(task.has_value());
  fs::ChainState<sim::DoorArm> state(rig->chain());
  fs::Isometry3 command = rig->T_world_ee();
  std::size_t allocations = 0;
  int steps_seen = 0;
  int last_step = -1;
  double sink = 0.0;
  const fs::Payload payload{};
  for (int k = 0; k < 12000; ++k) {
    const double t = 0.002 * static_cast<double>(k);
    rig->follow(command);
    const auto sample = rig->touch_and_sense(cabinet, t);
    (void)state.update(rig->q());
    const auto iso = fs::isolate(rig->wrist(), state, sample, payload, fs::Vector6::Zero());
    Eigen::internal::set_is_malloc_allowed(false);
    const ft::AllocationCounter counter;
    const auto out = task->step(iso, state, t);
    allocations += counter.count();
    Eigen::internal::set_is_malloc_allowed(true);
    command = out.T_world_ee;
    rig->curl_pair(out.curl_pair);
    sink += out.status.force;
    if (static_cast<int>(out.status.step) != last_step) {
      last_step = static_cast<int>(out.status.step);
      ++steps_seen;
    }
    if (out.status.tare_request) {
      task->tare_done();
    }
    if (task->fit_due()) {
      (void)task->refit();  // outside the counted call: setup-class
    }
    if (out.status.stopped || out.status.done) {
      break;
    }
  }
  CHECK(allocations == 0);
  CHECK(steps_seen >= 4);  // vision, touch, the latch and the pull at least
  // The stop path: a NaN wrench.
  fs::Isolated<fs::Vector6> bad;
  Eigen::internal::set_is_malloc_allowed(false);
  const ft::AllocationCounter counter;
  const auto out = task->step(bad, state, 100.0);
  const std::size_t stop_allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(stop_allocations == 0);
  CHECK(out.status.stopped);
  CHECK(std::isfinite(sink));
}
