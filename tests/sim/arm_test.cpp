// The simulated RRC K1207i (examples/sim): the integrator's energy balance, the sensors' torque
// against the library's dynamics at rest, the contacts' torque against J^T F, the trajectories
// and the determinism of a run per seed.
#include "forcesense_sim/arm.hpp"

#include <cmath>
#include <vector>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>

#include "forcesense_sim/scenario.hpp"
#include "forcesense_sim/sensor.hpp"
#include "forcesense_sim/trajectory.hpp"
#include "support/catch.hpp"

namespace {

namespace fs = forcesense;
namespace sim = forcesense::sim;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

sim::JointVector deg(double a, double b, double c, double d, double e, double f, double g) {
  sim::JointVector q;
  q << a, b, c, d, e, f, g;
  return q * fs::units::degree;
}

// Holding torques of the library's point-mass model, with optional point forces.
sim::JointVector library_holding(const sim::JointVector& q) {
  fs::ChainState<sim::ModelArm> s;
  REQUIRE(s.update(q));
  sim::JointVector tau;
  REQUIRE(fs::gravity_torques(s, tau));
  return tau;
}

}  // namespace

namespace {

struct Swing {
  double drift = 0.0;      // largest |E - E0| [J]
  double exchanged = 0.0;  // potential turned into kinetic energy by the end [J]
};

// A free swing (no actuator torque, no friction) from rest for `duration` with step `dt`.
Swing free_swing(double dt, double duration) {
  sim::ArmConfig cfg;
  cfg.dt = dt;
  cfg.friction.coulomb.setZero();
  cfg.friction.viscous.setZero();
  sim::ArmSim arm(deg(30, 60, 20, -70, 40, 50, 10), cfg);
  const double e0 = arm.energy();
  Swing out;
  const auto n = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < n; ++k) {
    (void)arm.step_torque(sim::JointVector::Zero(), {});
    out.drift = std::max(out.drift, std::abs(arm.energy() - e0));
  }
  sim::ArmSim at_rest(arm.q(), cfg);  // the final pose's potential energy
  out.exchanged = e0 - at_rest.energy();
  return out;
}

}  // namespace

TEST_CASE("a free swing keeps its energy within 0.5 % at 1 ms, the error first order in the step",
          "[sim][arm][energy]") {
  // 0.3 s of free fall: over 100 J change from potential to kinetic, wrist speeds up to 8 rad/s
  // (ten times the demo's); the error of semi-implicit Euler is bounded and first order.
  const Swing a = free_swing(1e-3, 0.3);
  const Swing b = free_swing(5e-4, 0.3);
  INFO("drift " << a.drift << " J at 1 ms, " << b.drift << " J at 0.5 ms, exchanged " << a.exchanged
                << " J");
  REQUIRE(a.exchanged > 50.0);
  CHECK(a.drift < 0.005 * a.exchanged);
  CHECK(b.drift / a.drift > 0.4);
  CHECK(b.drift / a.drift < 0.6);
}

TEST_CASE("with friction the energy lost equals the friction's work (power balance)",
          "[sim][arm][energy]") {
  sim::ArmConfig cfg;  // default friction
  sim::ArmSim arm(deg(30, 60, 20, -70, 40, 50, 10), cfg);
  const double e0 = arm.energy();
  double work = 0.0;
  const sim::JointVector zero = sim::JointVector::Zero();
  for (int k = 0; k < 1000; ++k) {
    const sim::JointVector qd0 = arm.qd();
    (void)arm.step_torque(zero, {});
    // The friction is evaluated at the start of the step, the motion uses the new speed.
    work += cfg.dt * arm.qd().dot(cfg.friction.torque(qd0));
  }
  const double lost = e0 - arm.energy();
  INFO("energy lost " << lost << " J, friction work " << work << " J");
  REQUIRE(work > 1.0);
  CHECK_THAT(lost, WithinRel(work, 0.02));
}

TEST_CASE("at rest the transmitted torque equals the library's gravity torques",
          "[sim][arm][sensor]") {
  const sim::JointVector q = deg(-90, 90, 0, -90, 0, -90, 0);
  sim::ArmSim arm(q, {});
  sim::Reference hold;
  hold.q = q;
  sim::StepRecord r;
  for (int k = 0; k < 500; ++k) {
    r = arm.step(hold, {});
  }
  const sim::JointVector g = library_holding(q);
  for (Eigen::Index i = 0; i < 7; ++i) {
    CHECK_THAT(r.tau(i), WithinAbs(g(i), 1e-9));
  }
  // The counts give the torque back through Table 6-1 within the noise and one count.
  sim::Random rng(1);
  const sim::SensorConfig sensor;
  const auto readings = sim::readings_at_rest(q, {}, sensor, 2000, rng);
  sim::JointVector mean = sim::JointVector::Zero();
  for (const auto& c : readings) {
    mean += c;
  }
  mean /= static_cast<double>(readings.size());
  const sim::JointVector torque = sensor.gain.cwiseProduct(mean) + sensor.offset;
  for (Eigen::Index i = 0; i < 7; ++i) {
    CHECK_THAT(torque(i), WithinAbs(g(i), 0.05 * std::abs(sensor.gain(i))));
  }
}

TEST_CASE("a settled contact changes the transmitted torque by -J^T F", "[sim][arm][contact]") {
  const sim::JointVector q = deg(20, 70, -30, -80, 45, 60, 0);
  const std::vector<sim::PointForce> push{
      {5, fs::Vector3(0.05, 0.0, -0.3), fs::Vector3(20.0, -35.0, 10.0)}};
  sim::ArmSim arm(q, {});
  sim::Reference hold;
  hold.q = q;
  sim::StepRecord r;
  for (int k = 0; k < 3000; ++k) {  // 3 s: the 10 Hz loop has settled
    r = arm.step(hold, push);
  }
  REQUIRE(arm.qd().norm() < 1e-9);
  // The arm gave way a little; at the settled pose the torque is gravity minus J^T F.
  fs::ChainState<sim::ModelArm> s;
  REQUIRE(s.update(r.q));
  const fs::JointTorqueSensors<sim::ModelArm> sensors;
  const sim::JointVector expected =
      sensors.internal(s, fs::Payload{}) + sensors.contact_map(s, 5, push[0].point) * push[0].force;
  for (Eigen::Index i = 0; i < 7; ++i) {
    CHECK_THAT(r.tau(i), WithinAbs(expected(i), 1e-6));
  }
  CHECK((r.tau_contact + sensors.contact_map(s, 5, push[0].point) * push[0].force).norm() < 1e-9);
  CHECK(std::abs(r.tau_contact(5)) == 0.0);  // joints beyond link 5 feel nothing
  CHECK(r.tau_contact.head<5>().norm() > 1.0);
}

TEST_CASE("the contact-free fast path equals the full forward dynamics", "[sim][arm]") {
  const sim::JointVector q0 = deg(20, 70, -30, -80, 45, 60, 10);
  sim::ArmSim fast(q0, {});
  sim::ArmSim full(q0, {});
  sim::Reference ref;
  ref.q = deg(21, 69, -29, -81, 46, 59, 11);
  ref.qd = deg(5, -5, 5, -5, 5, -5, 5);
  ref.qdd = deg(20, 10, -10, 5, 30, -20, 10);
  // A zero force makes the force list non-empty: the full path (mass matrix and solve).
  const std::vector<sim::PointForce> nothing{{5, fs::Vector3::Zero(), fs::Vector3::Zero()}};
  for (int k = 0; k < 200; ++k) {
    const sim::StepRecord a = fast.step(ref, {});
    const sim::StepRecord b = full.step(ref, nothing);
    CHECK((a.tau - b.tau).norm() < 1e-8);
    CHECK((a.qdd - b.qdd).norm() < 1e-8);
  }
  CHECK((fast.q() - full.q()).norm() < 1e-10);
  CHECK((fast.qd() - full.qd()).norm() < 1e-9);
}

TEST_CASE("quintic moves start and end at rest and keep to their speed limit",
          "[sim][trajectory]") {
  sim::Random rng(7);
  sim::Trajectory traj(deg(0, 60, 0, -60, 0, 30, 0));
  sim::MoveOptions o;
  traj.add_random_moves(rng, 5, o);
  REQUIRE(traj.segments().size() == 10);
  double vmax = 0.0;
  double amax = 0.0;
  for (double t = 0.0; t < traj.duration(); t += 0.005) {
    const sim::Reference r = traj.at(t);
    vmax = std::max(vmax, r.qd.cwiseAbs().maxCoeff());
    amax = std::max(amax, r.qdd.cwiseAbs().maxCoeff());
    for (Eigen::Index i = 0; i < 7; ++i) {
      const auto& lim = sim::RrcK1207iTruth::limits[static_cast<std::size_t>(i)];
      CHECK(r.q(i) >= lim.lower);
      CHECK(r.q(i) <= lim.upper);
    }
  }
  CHECK(vmax <= o.max_speed * 1.0001);
  CHECK(amax <= o.max_acceleration * 1.0001);
  CHECK(vmax > 0.5 * o.max_speed);
  for (const auto& seg : traj.segments()) {
    CHECK(traj.at(seg.t0).qd.norm() < 1e-12);
  }
}

TEST_CASE("the same seed gives the same run and another seed a different one",
          "[sim][scenario][determinism]") {
  const auto run = [](std::uint64_t seed) {
    sim::Random rng(seed);
    sim::Trajectory traj(deg(0, 60, 0, -60, 0, 30, 0));
    traj.add_random_moves(rng, 1, {});
    const auto hits =
        sim::random_collisions(rng, 0.0, traj.duration(), {0.5, 40.0, 0.1, 0.3, 0.2, 0.5});
    return sim::simulate(traj, hits, {}, {}, rng);
  };
  const auto a = run(11);
  const auto b = run(11);
  const auto c = run(12);
  REQUIRE(a.size() == b.size());
  REQUIRE(!a.empty());
  bool same = true;
  for (std::size_t k = 0; k < a.size(); ++k) {
    same = same && a[k].counts == b[k].counts && a[k].q == b[k].q && a[k].stamp == b[k].stamp;
  }
  CHECK(same);
  bool differs = a.size() != c.size();
  for (std::size_t k = 0; !differs && k < a.size(); ++k) {
    differs = a[k].counts != c[k].counts;
  }
  CHECK(differs);
}

TEST_CASE("injected faults drop, poison, spike, freeze and saturate the stream as stated",
          "[sim][sensor][faults]") {
  std::vector<sim::RawSample> clean(100);
  for (std::size_t k = 0; k < clean.size(); ++k) {
    clean[k].stamp = 0.02 * static_cast<double>(k);
    clean[k].sequence = static_cast<std::uint32_t>(k);
    clean[k].counts.setConstant(static_cast<double>(k));
  }
  const sim::SensorConfig cfg;
  const std::vector<sim::Fault> faults{{sim::FaultKind::dropout, 0.1, 0.15, 1, 0.0},
                                       {sim::FaultKind::nan, 0.3, 0.32, 2, 0.0},
                                       {sim::FaultKind::spike, 0.5, 0.6, 3, 1000.0},
                                       {sim::FaultKind::stuck, 0.8, 1.0, 4, 0.0},
                                       {sim::FaultKind::saturation, 1.2, 1.3, 5, -1.0}};
  const auto out = sim::inject_faults(clean, faults, cfg);
  CHECK(out.size() == clean.size() - 3);  // 0.10, 0.12, 0.14 lost
  CHECK(out[5].sequence == 8);
  CHECK(std::isnan(out[15 - 3].counts(1)));
  CHECK(out[25 - 3].counts(2) == 1025.0);
  CHECK(out[26 - 3].counts(2) == 26.0);
  CHECK(out[26 - 3].fault == -1);  // the spike altered one sample only
  CHECK(out[45 - 3].counts(3) == 40.0);
  CHECK(out[45 - 3].counts(2) == 45.0);
  CHECK(out[60 - 3].counts(4) == -cfg.full_scale);
  CHECK(out[60 - 3].fault == 4);
  CHECK(out[70 - 3].fault == -1);
}

TEST_CASE(
    "an injected bias drift ramps the channel and late samples arrive after those that "
    "overtake them",
    "[sim][sensor][faults]") {
  std::vector<sim::RawSample> clean(50);
  for (std::size_t k = 0; k < clean.size(); ++k) {
    clean[k].stamp = 0.02 * static_cast<double>(k);
    clean[k].sequence = static_cast<std::uint32_t>(k);
    clean[k].counts.setConstant(100.0);
  }
  const sim::SensorConfig cfg;
  const std::vector<sim::Fault> faults{{sim::FaultKind::bias_drift, 0.1, 0.3, 2, 500.0},
                                       {sim::FaultKind::late, 0.5, 0.555, 1, 0.065}};
  const auto out = sim::inject_faults(clean, faults, cfg);
  REQUIRE(out.size() == clean.size());
  CHECK(out[5].counts(1) == 100.0);  // 0.10 s: the drift starts from zero
  CHECK_THAT(out[10].counts(1), WithinAbs(100.0 + 500.0 * 0.1, 1e-9));
  CHECK(out[10].fault == 0);
  CHECK(out[15].counts(1) == 100.0);  // 0.30 s: the window is over
  CHECK(out[15].fault == -1);
  // Samples 25..27 (0.50-0.54 s) arrive 0.065 s late: each after the next on-time sample.
  std::vector<std::uint32_t> order;
  for (std::size_t k = 25; k < 31; ++k) {
    order.push_back(out[k].sequence);
  }
  CHECK(order == std::vector<std::uint32_t>{28, 25, 29, 26, 30, 27});
  CHECK_THAT(out[26].delay, WithinAbs(0.065, 1e-12));
  CHECK(out[26].fault == 1);
  CHECK(out[25].delay == 0.0);
  CHECK(out[25].fault == -1);
}

TEST_CASE("the fault injector saturates and clamps a wrench at its per-axis rails",
          "[sim][sensor][faults]") {
  forcesense::Vector6 rail;
  rail << 130.0, 130.0, 400.0, 10.0, 10.0, 10.0;
  sim::FaultInjector<forcesense::Vector6> inj(
      {{sim::FaultKind::saturation, 0.0, 0.1, 4, -1.0}, {sim::FaultKind::spike, 0.2, 0.3, 3, 1e4}},
      rail);
  forcesense::Vector6 w = forcesense::Vector6::Constant(1.0);
  auto e = inj.apply(0.05, w);
  CHECK(w(3) == -10.0);
  CHECK(e.fault == 0);
  CHECK(!e.drop);
  w.setConstant(1.0);
  e = inj.apply(0.2, w);
  CHECK(w(2) == 400.0);  // the spike reads the rail
  CHECK(e.fault == 1);
  w.setConstant(1.0);
  e = inj.apply(0.25, w);
  CHECK(w(2) == 1.0);  // once
  CHECK(e.fault == -1);
}
