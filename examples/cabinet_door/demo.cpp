// The cabinet-door demonstration's core (see demo.hpp).
#include "demo.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <string>

#include <forcesense/isolation/external.hpp>
#include <forcesense/world/fitting.hpp>

namespace door_demo {

namespace fs = forcesense;
namespace sim = forcesense::sim;

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();

double centre_error(const Eigen::Vector2d& c, const Eigen::Vector2d& truth) {
  return (c - truth).norm();
}

}  // namespace

TrialResult run_trial(const TrialOptions& options) {
  TrialResult r;
  r.seed = options.seed;
  sim::Random rng(options.seed);
  sim::DoorRigConfig rig_config;
  // Null-space centring keeps the 7-DOF arm's redundancy away from its joint limits on the arc.
  rig_config.centring_gain = options.centring_gain;
  sim::CabinetParams door = sim::random_cabinet(rng);
  door.opens_away = options.push_doors;
  if (options.knob_latches) {
    sim::make_knob(door, rng);
  }
  // Planning, before the task runs: the path the task takes (the pull ends near 25 deg on these
  // doors, where the hinge fit's sd passes hinge_sd_limit; step 5 then turns the palm by a
  // fraction of the door's turn), and for each palm turn the placement; the plan keeps the turn
  // whose followed placement is deepest inside the arm's reach.
  const fs::DoorConfig task_defaults;
  sim::DoorPath path;
  path.open_angle = task_defaults.open_angle;
  path.ajar_angle = fs::units::from_deg(25.0);
  if (door.knob) {  // the knob's lever is turned to its end stop: the hand turns about its axis
    path.palm_roll = std::copysign(door.knob_max_turn, sim::knob_axis_right(door));
    path.roll_rise = std::abs(door.knob_offset) * std::sin(door.knob_max_turn);
  }
  constexpr std::array<double, 3> turns{0.5, 0.75, 1.0};
  const sim::DoorPlan plan = sim::plan_door(rig_config, door, path, turns);
  const sim::Placement& placement = plan.placement;
  r.palm_turn = plan.palm_turn;
  // The operator parks the base for the door (with its error); when the arm cannot reach the
  // start pose the camera gives, before any contact, the base is parked again.
  fs::Expected<sim::DoorRig> rig_made =
      fs::make_error(fs::Errc::not_converged, "door rig: not built");
  for (r.parkings = 1; r.parkings <= options.max_parkings; ++r.parkings) {
    r.cabinet = sim::parked(door, placement, rng, options.parking_error);
    const sim::Cabinet placed(r.cabinet);
    r.vision = sim::estimate_latch(placed, rng, options.vision_position, options.vision_angle);
    rig_config.hand_mass = 1.2 * rng.uniform(0.95, 1.05);  // truth; the controller uses 1.2 kg
    rig_made = sim::DoorRig::make(
        rig_config, sim::task_start_pose(r.vision.latch, r.vision.into_face, {}), rng.fork());
    if (rig_made) {
      break;
    }
  }
  sim::Cabinet cabinet(r.cabinet);
  r.true_hinge = Eigen::Vector2d(cabinet.hinge().x(), cabinet.hinge().y());
  if (!rig_made) {
    r.parkings = options.max_parkings;
    r.stop_step = "setup";
    r.reason = rig_made.error().message + " after " + std::to_string(r.parkings) + " parkings";
    return r;
  }
  sim::DoorRig& rig = *rig_made;

  // The controller's sensor model: the published hand mass, the assumed CoG.
  const auto wrist =
      *sim::DoorRig::Wrist::make(sim::DoorArm::flange, fs::Isometry3::Identity(),
                                 fs::ati_gamma_si_130_10, fs::ToolLoad{1.2, rig_config.hand_cog});
  fs::DoorConfig config;
  config.cycle_period = rig_config.cycle_period;
  config.tips = rig.tips_ee();
  config.tip_radius = rig_config.tip_radius;
  // The arc's scatter is not only sensor noise: the hook's compliance and the force loop bend
  // it by a fraction of a millimetre, so the fit takes 0.5 mm instead of estimating it.
  config.point_sd = 0.5e-3;
  config.open_turn = plan.palm_turn;
  config.swing = options.push_doors ? fs::DoorSwing::push : fs::DoorSwing::pull;
  config.direction_sd = fs::units::from_deg(1.0);
  fs::DoorVision vision;
  vision.latch = r.vision.latch;
  vision.into_face = r.vision.into_face;
  vision.position_error = options.vision_position;
  // The task with the cabinet's latch policy; the rest of the trial is the same for both.
  const auto drive = [&]<fs::DoorLatch Latch>(const Latch& latch) {
    auto made = fs::DoorOpening<sim::DoorArm, Latch>::make(wrist, config, vision, latch);
    if (!made) {
      r.stop_step = "setup";
      r.reason = made.error().message;
      return;
    }
    auto& task = *made;

    fs::ChainState<sim::DoorArm> state(rig.chain());
    const fs::Payload payload{};
    const double dt = rig_config.cycle_period;
    // Bias from the start pose (no contact): the mean of reading - model over 100 samples.
    fs::Vector6 bias = fs::Vector6::Zero();
    fs::Vector6 tare_sum = fs::Vector6::Zero();
    int tare_n = 0;
    double t = 0.0;
    for (int i = 0; i < 100; ++i, t += dt) {
      const auto s = rig.touch_and_sense(cabinet, t);
      (void)state.update(rig.measured_q());
      bias += (s.value - wrist.internal(state, payload)) / 100.0;
    }
    fs::Isometry3 command = rig.T_world_ee();
    fs::DoorStatus status;
    bool hooked_seen = false;
    int prev_step = 0;
    bool pull_captured = false;
    fs::Vector3 palm_open = fs::Vector3::UnitX();  // palm normal at step 5's start (true)
    double door_open = 0.0;                        // door angle there (true) [rad]
    sim::WrenchLink link(options.faults, options.pushes, rig.wrist().range());
    for (; t < options.max_time; t += dt) {
      rig.follow(command);
      const auto arrived = link.receive(rig.touch_and_sense(cabinet, t), t);
      if (!arrived) {
        continue;  // no sample this cycle, the watchdog not yet out: the command holds
      }
      const auto& sample = *arrived;
      (void)state.update(rig.measured_q());
      const auto iso = fs::isolate(wrist, state, sample, payload, bias);
      const auto out = task.step(iso, state, t);
      status = out.status;
      command = out.T_world_ee;
      rig.curl_pair(out.curl_pair);
      const int k = static_cast<int>(status.step);
      const double true_force = rig.contact().force.norm();
      if (k == static_cast<int>(fs::DoorStep::lift_latch)) {
        r.true_latch_turn = std::max(r.true_latch_turn, cabinet.turn());
      }
      r.max_true_force = std::max(r.max_true_force, true_force);
      r.max_true_force_step[static_cast<std::size_t>(k)] =
          std::max(r.max_true_force_step[static_cast<std::size_t>(k)], true_force);
      if (cabinet.hooked() && !hooked_seen && k == static_cast<int>(fs::DoorStep::pull_ajar)) {
        hooked_seen = true;
      }
      if (k == static_cast<int>(fs::DoorStep::pull_ajar) && prev_step != k) {
        const auto tips = rig.tips_world();
        r.true_radius = (Eigen::Vector2d(tips[2].x(), tips[2].y()) - r.true_hinge).norm();
      }
      if (k == static_cast<int>(fs::DoorStep::open) && !pull_captured) {
        pull_captured = true;
        r.pull_angle = status.findings.angle;
        r.pull_points = task.arc().size();
        r.hinge_error_pull =
            status.findings.hinge_found ? centre_error(status.findings.hinge, r.true_hinge) : nan;
        const auto arc = task.arc();
        const auto hyper = fs::fit_circle(arc, fs::CircleMethod::hyper);
        r.hyper_error_pull = hyper ? centre_error(hyper->centre, r.true_hinge) : inf;
        r.pull_hinge = status.findings.hinge;
        r.pull_radius = status.findings.radius;
        if (hyper) {
          r.hyper_hinge = hyper->centre;
          r.hyper_radius = hyper->radius;
        }
        palm_open = rig.T_world_ee().linear().col(2);
        door_open = cabinet.angle();
      }
      if (k == static_cast<int>(fs::DoorStep::open)) {
        if (rig.pair_inner() == rig_config.curled_inner) {  // curled: the palm may lag the door
          const auto& tip_force = rig.tip_forces();
          r.open_pair_force =
              std::max({r.open_pair_force, tip_force[0].norm(), tip_force[1].norm()});
        }
        const fs::Vector3 z = rig.T_world_ee().linear().col(2);
        r.open_palm_turn = std::abs(std::atan2(palm_open.cross(z).z(), palm_open.dot(z)));
        r.open_door_turn = cabinet.angle() - door_open;
      }
      prev_step = k;
      if (options.log) {
        r.log.push_back({t, k, status.force, true_force, cabinet.angle(),
                         rig.T_world_ee().translation(), command.translation()});
      }
      if (status.tare_request) {
        tare_sum += sample.value - wrist.internal(state, payload);
        if (++tare_n == 100) {
          bias = tare_sum / 100.0;
          task.tare_done();
        }
      }
      if (status.stopped || status.done) {
        break;
      }
      if (task.fit_due()) {
        (void)task.refit();
      }
    }
    // One last fit on the whole arc for the findings.
    if (task.arc().size() >= 6) {
      (void)task.refit();
      status.findings = task.status().findings;
    }
    r.status = status;
    r.sim_time = t;
    r.steps_reached = static_cast<int>(status.step) + 1;
    r.success = status.done && !status.stopped;
    if (!r.success) {
      r.stop_step = fs::to_string(status.step);
      r.reason = status.stopped ? status.reason : "simulated time limit reached";
      if (status.stopped && !link.cause().empty()) {
        r.reason += " (" + link.cause() + ")";
      }
    }
    const auto& f = status.findings;
    const fs::Vector3 into_true = cabinet.into_face();
    r.plane_angle_error =
        f.plane_found ? std::acos(std::clamp(f.plane_normal.dot(into_true), -1.0, 1.0)) : nan;
    r.latch_error = f.latch_found ? (f.latch_point - r.cabinet.latch).norm() : nan;
    r.hinge_error = f.hinge_found ? centre_error(f.hinge, r.true_hinge) : nan;
    r.radius_error = f.hinge_found ? f.radius - r.true_radius : nan;
    r.side_correct = f.hinge_found && ((f.side == fs::HingeSide::left) == r.cabinet.hinge_left);
    r.door_angle = cabinet.angle();
    for (std::size_t k = 0; k < fs::door_step_count; ++k) {
      r.overshoot = std::max(r.overshoot, status.max_force[k] - config.force_limit[k]);
    }
    r.arc.assign(task.arc().begin(), task.arc().end());
  };
  if (r.cabinet.knob) {
    // The knob's axis beside the lever's end as the operator sees it (8 cm toward the hinge or
    // away from it), in the task's terms: positive to the robot's right.
    fs::TurnKnob knob;
    knob.axis_offset = sim::knob_axis_right(r.cabinet);
    drive(knob);
  } else {
    drive(fs::LiftRelease{});
  }
  return r;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) {
    return nan;
  }
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  if (!std::isfinite(v[hi])) {
    return v[hi];
  }
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

MonteCarlo run_monte_carlo(std::uint64_t seed,
                           int trials,
                           const TrialOptions& base,
                           const std::function<void(int, int)>& progress) {
  MonteCarlo mc;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> hinge;
  std::vector<double> hyper;
  std::vector<double> final_hinge;
  int side_ok = 0;
  for (int i = 0; i < trials; ++i) {
    TrialOptions o = base;
    o.seed = seed + static_cast<std::uint64_t>(i);
    o.log = false;
    TrialResult r = run_trial(o);
    ++mc.trials;
    if (r.success) {
      ++mc.successes;
    } else {
      mc.failures.push_back({r.seed, r.stop_step, r.reason});
    }
    if (r.pull_points > 0) {
      hinge.push_back(std::isfinite(r.hinge_error_pull) ? r.hinge_error_pull : inf);
      hyper.push_back(r.hyper_error_pull);
    }
    if (r.status.findings.hinge_found) {
      final_hinge.push_back(r.hinge_error);
    }
    side_ok += r.side_correct ? 1 : 0;
    mc.reparked += r.parkings > 1 ? 1 : 0;
    for (const double m : r.status.max_force) {
      mc.max_force = std::max(mc.max_force, m);
    }
    mc.max_true_force = std::max(mc.max_true_force, r.max_true_force);
    mc.max_overshoot = std::max(mc.max_overshoot, r.overshoot);
    r.arc.clear();
    r.arc.shrink_to_fit();
    mc.results.push_back(std::move(r));
    if (progress) {
      progress(i + 1, trials);
    }
  }
  mc.success_rate = trials > 0 ? static_cast<double>(mc.successes) / trials : 0.0;
  mc.side_correct_rate = trials > 0 ? static_cast<double>(side_ok) / trials : 0.0;
  mc.hinge_median = quantile(hinge, 0.5);
  mc.hinge_p95 = quantile(hinge, 0.95);
  mc.hyper_median = quantile(hyper, 0.5);
  mc.hyper_p95 = quantile(hyper, 0.95);
  mc.final_hinge_median = quantile(final_hinge, 0.5);
  mc.final_hinge_p95 = quantile(final_hinge, 0.95);
  mc.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return mc;
}

}  // namespace door_demo
