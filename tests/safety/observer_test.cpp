// The generalised-momentum observer on a simulated Franka Panda: the true dynamics integrated in
// the test (M from the columns of inverse dynamics, RK4 at a fixed 1 ms step, computed-torque
// tracking of a sinusoid), the observer fed the applied joint torques. Checks:
// a constant external torque is followed as a first-order lag of gain K (fitted time constant
// within 2 % of 1 / K, both integration rules), no contact keeps the residual within the noise,
// no start-up peak when started mid-motion, the latch, and every fault input -> sensor_fault.
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <forcesense/chain/dynamics.hpp>
#include <forcesense/robots/franka_panda.hpp>
#include <forcesense/safety/observer.hpp>

#include "support/catch.hpp"

namespace fs = forcesense;
using Catch::Matchers::WithinAbs;

namespace {

using Arm = fs::Chain<fs::robots::FrankaPanda>;
using Vec = Arm::JointVector;
using Mat = Eigen::Matrix<double, 7, 7>;

constexpr double dt = 1e-3;  // simulation step and sample period [s]

/// The Panda's true dynamics, M qdd + C qd + g = tau + tau_ext, with M from inverse-dynamics
/// columns (no use of the mass-matrix kernel under test), integrated by RK4; the joint torque
/// tau(t, q, qd) is a continuous-time control law evaluated at every RK4 stage (as a joint torque
/// sensor would see it), tau_ext is held over the step.
class PandaSim {
 public:
  PandaSim(const Vec& q0, const Vec& qd0) : q_(q0), qd_(qd0) {}

  template <class Torque>
  void step(double t, Torque&& torque) {
    const auto [k1q, k1v] = derivative(q_, qd_, torque(t, q_, qd_));
    const Vec q2 = q_ + 0.5 * dt * k1q;
    const Vec v2 = qd_ + 0.5 * dt * k1v;
    const auto [k2q, k2v] = derivative(q2, v2, torque(t + 0.5 * dt, q2, v2));
    const Vec q3 = q_ + 0.5 * dt * k2q;
    const Vec v3 = qd_ + 0.5 * dt * k2v;
    const auto [k3q, k3v] = derivative(q3, v3, torque(t + 0.5 * dt, q3, v3));
    const Vec q4 = q_ + dt * k3q;
    const Vec v4 = qd_ + dt * k3v;
    const auto [k4q, k4v] = derivative(q4, v4, torque(t + dt, q4, v4));
    q_ += dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    qd_ += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }

  [[nodiscard]] const Vec& q() const { return q_; }

  [[nodiscard]] const Vec& qd() const { return qd_; }

  /// M(q) qd, the momentum, from inverse-dynamics columns.
  [[nodiscard]] Vec momentum() { return mass(q_) * qd_; }

  Vec tau_ext = Vec::Zero();

 private:
  Mat mass(const Vec& q) {
    REQUIRE(s_.update(q));
    Mat M;
    Vec col;
    for (int k = 0; k < 7; ++k) {
      REQUIRE(fs::inverse_dynamics(s_, Vec::Zero(), Vec::Unit(k), fs::Vector3::Zero(),
                                   fs::Payload{}, col));
      M.col(k) = col;
    }
    return M;
  }

  std::pair<Vec, Vec> derivative(const Vec& q, const Vec& qd, const Vec& tau) {
    const Mat M = mass(q);
    Vec bias;  // C qd + g
    REQUIRE(fs::inverse_dynamics(s_, qd, Vec::Zero(), Arm::gravity_base(), fs::Payload{}, bias));
    const Vec qdd = M.ldlt().solve(tau + tau_ext - bias);
    return {qd, qdd};
  }

  fs::ChainState<Arm> s_;
  Vec q_;
  Vec qd_;
};

/// The reference trajectory: q0 + A sin(w t + phase) per joint.
struct Trajectory {
  Vec q0 = (Vec() << 0.0, -0.4, 0.1, -2.0, 0.2, 1.6, 0.5).finished();
  Vec amplitude = (Vec() << 0.4, 0.3, 0.4, 0.3, 0.5, 0.4, 0.6).finished();
  Vec omega = (Vec() << 1.5, 2.0, 1.7, 2.3, 2.9, 2.6, 3.1).finished();
  double phase = 0.0;

  [[nodiscard]] Vec q(double t) const {
    return q0 + amplitude.cwiseProduct(((omega * t).array() + phase).sin().matrix());
  }

  [[nodiscard]] Vec qd(double t) const {
    return amplitude.cwiseProduct(omega).cwiseProduct(((omega * t).array() + phase).cos().matrix());
  }

  [[nodiscard]] Vec qdd(double t) const {
    return -amplitude.cwiseProduct(omega).cwiseProduct(omega).cwiseProduct(
        ((omega * t).array() + phase).sin().matrix());
  }
};

/// Computed-torque tracking (inverse dynamics of the reference acceleration plus PD terms, so
/// that the error dynamics e'' + 20 e' + 100 e = M^-1 tau_ext are well damped at the 1 ms step):
/// the torque applied and given to the observer.
Vec controller(
    fs::ChainState<Arm>& s, const Trajectory& traj, double t, const Vec& q, const Vec& qd) {
  REQUIRE(s.update(q));
  const Vec a = traj.qdd(t) + 100.0 * (traj.q(t) - q) + 20.0 * (traj.qd(t) - qd);
  Vec tau;
  REQUIRE(fs::inverse_dynamics(s, qd, a, Arm::gravity_base(), fs::Payload{}, tau));
  return tau;
}

struct Run {
  std::vector<double> t;
  std::vector<Vec> r;
  std::vector<fs::Decision<7>> decisions;
};

/// Simulates `seconds` from the trajectory's start, the external torque `tau_ext` switched on at
/// `t_on`; the observer gets the applied torque plus Gaussian noise of `noise` [N m].
Run simulate(fs::MomentumObserver<Arm>& observer,
             const Trajectory& traj,
             double seconds,
             const Vec& tau_ext,
             double t_on,
             double noise,
             unsigned seed = 7U) {
  PandaSim sim(traj.q(0.0), traj.qd(0.0));
  fs::ChainState<Arm> cs;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Run run;
  const auto steps = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k <= steps; ++k) {
    const double t = dt * static_cast<double>(k);
    const Vec tau = controller(cs, traj, t, sim.q(), sim.qd());
    Vec measured = tau;
    if (noise > 0.0) {
      for (int i = 0; i < 7; ++i) {
        measured(i) += noise * n(rng);
      }
    }
    sim.tau_ext = t >= t_on - 1e-12 ? tau_ext : Vec::Zero();
    const auto d = observer.update(sim.q(), sim.qd(), measured, t);
    run.t.push_back(t);
    run.r.push_back(observer.residual());
    run.decisions.push_back(d);
    sim.step(t, [&](double ts, const Vec& qs, const Vec& qds) {
      return controller(cs, traj, ts, qs, qds);
    });
  }
  return run;
}

fs::ObserverConfig<Arm> config(const Vec& gain, fs::ObserverIntegration rule) {
  fs::ObserverConfig<Arm> c;
  c.gain = gain;
  c.threshold = Vec::Constant(1e3);
  c.integration = rule;
  c.max_period = 1.5 * dt;
  return c;
}

/// Least-squares slope of log(1 - r_i / tau_i) against t over [t_on + T/5, t_on + 3T], T = 1/K_i:
/// -1 / (fitted time constant).
double fitted_time_constant(const Run& run, int joint, double tau, double t_on, double T) {
  double sx = 0.0;
  double sy = 0.0;
  double sxx = 0.0;
  double sxy = 0.0;
  double count = 0.0;
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    const double x = run.t[k] - t_on;
    if (x < 0.2 * T || x > 3.0 * T) {
      continue;
    }
    const double y = std::log(1.0 - run.r[k](joint) / tau);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    count += 1.0;
  }
  REQUIRE(count > 10.0);
  const double slope = (count * sxy - sx * sy) / (count * sxx - sx * sx);
  return -1.0 / slope;
}

const Vec external = (Vec() << 6.0, -8.0, 5.0, 7.0, -3.0, 2.5, -1.5).finished();  // [N m]

}  // namespace

TEST_CASE("a constant external torque is followed as a first-order lag of time constant 1/K",
          "[safety][observer]") {
  const double t_on = 0.3;
  SECTION("trapezoidal integration") {
    const Vec gain = (Vec() << 40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0).finished();
    auto observer =
        fs::MomentumObserver<Arm>::make(Arm{}, config(gain, fs::ObserverIntegration::trapezoidal));
    REQUIRE(observer.has_value());
    const Run run = simulate(*observer, Trajectory{}, t_on + 0.2, external, t_on, 0.0);
    for (int i = 0; i < 7; ++i) {
      const double T = fitted_time_constant(run, i, external(i), t_on, 1.0 / gain(i));
      INFO("joint " << i + 1 << ": fitted time constant " << T << " s, 1/K " << 1.0 / gain(i));
      CHECK_THAT(T * gain(i), WithinAbs(1.0, 0.02));
      // and settles on the external torque
      CHECK_THAT(run.r.back()(i), WithinAbs(external(i), 0.01 * std::abs(external(i))));
    }
  }
  SECTION("Euler integration") {
    const Vec gain = (Vec() << 10.0, 12.0, 14.0, 15.0, 13.0, 11.0, 15.0).finished();
    auto observer =
        fs::MomentumObserver<Arm>::make(Arm{}, config(gain, fs::ObserverIntegration::euler));
    REQUIRE(observer.has_value());
    const Run run = simulate(*observer, Trajectory{}, t_on + 0.6, external, t_on, 0.0);
    for (int i = 0; i < 7; ++i) {
      const double T = fitted_time_constant(run, i, external(i), t_on, 1.0 / gain(i));
      INFO("joint " << i + 1 << ": fitted time constant " << T << " s, 1/K " << 1.0 / gain(i));
      CHECK_THAT(T * gain(i), WithinAbs(1.0, 0.02));
      CHECK_THAT(run.r.back()(i), WithinAbs(external(i), 0.01 * std::abs(external(i))));
    }
  }
}

TEST_CASE("without contact the residual stays within the torque noise", "[safety][observer]") {
  const Vec gain = Vec::Constant(50.0);
  const double sigma = 0.2;  // [N m]
  auto clean =
      fs::MomentumObserver<Arm>::make(Arm{}, config(gain, fs::ObserverIntegration::trapezoidal));
  auto noisy = clean;
  REQUIRE(clean.has_value());
  const Run a = simulate(*clean, Trajectory{}, 3.0, Vec::Zero(), 0.0, 0.0);
  const Run b = simulate(*noisy, Trajectory{}, 3.0, Vec::Zero(), 0.0, sigma);
  // Noise-free: only the model and discretisation error remain, far below the noise.
  double model_error = 0.0;
  for (const Vec& r : a.r) {
    model_error = std::max(model_error, r.cwiseAbs().maxCoeff());
  }
  INFO("largest noise-free residual " << model_error << " N m");
  CHECK(model_error < 0.01);
  // Noisy: the residual is the noise through the lag, std sigma sqrt(K dt / 2) for K dt << 1.
  const double expected_std = sigma * std::sqrt(50.0 * dt / 2.0);
  for (int i = 0; i < 7; ++i) {
    double sum = 0.0;
    double sum2 = 0.0;
    double largest = 0.0;
    for (std::size_t k = 1; k < b.r.size(); ++k) {
      sum += b.r[k](i);
      sum2 += b.r[k](i) * b.r[k](i);
      largest = std::max(largest, std::abs(b.r[k](i)));
    }
    const double count = static_cast<double>(b.r.size() - 1);
    const double std_dev = std::sqrt(sum2 / count - (sum / count) * (sum / count));
    INFO("joint " << i + 1 << ": std " << std_dev << ", expected " << expected_std << ", largest "
                  << largest);
    CHECK_THAT(std_dev / expected_std, WithinAbs(1.0, 0.15));
    CHECK(largest < 5.0 * expected_std);
  }
  // With bands at 6 sigma the verdict stays ok: no false alarm, no latch.
  auto banded = fs::MomentumObserver<Arm>::make(Arm{}, [&] {
    auto c = config(gain, fs::ObserverIntegration::trapezoidal);
    c.threshold = Vec::Constant(6.0 * expected_std);
    return c;
  }());
  REQUIRE(banded.has_value());
  const Run c = simulate(*banded, Trajectory{}, 3.0, Vec::Zero(), 0.0, sigma);
  int ok = 0;
  for (std::size_t k = 1; k < c.decisions.size(); ++k) {
    ok += c.decisions[k].ok() ? 1 : 0;
  }
  CHECK(ok == static_cast<int>(c.decisions.size()) - 1);
  CHECK_FALSE(banded->latched());
}

TEST_CASE("an observer started mid-motion has no start-up peak", "[safety][observer]") {
  Trajectory traj;
  traj.phase = 1.2;  // large joint speeds at t = 0
  const Vec gain = Vec::Constant(50.0);
  auto observer =
      fs::MomentumObserver<Arm>::make(Arm{}, config(gain, fs::ObserverIntegration::trapezoidal));
  REQUIRE(observer.has_value());
  const Run run = simulate(*observer, traj, 0.1, Vec::Zero(), 1.0, 0.0);
  CHECK(run.decisions.front().verdict == fs::Verdict::sensor_fault);
  CHECK(run.decisions.front().health.has(fs::HealthFlag::warming_up));
  CHECK(run.decisions.front().health.health() == fs::Health::warming_up);
  double largest = 0.0;
  for (const Vec& r : run.r) {
    largest = std::max(largest, r.cwiseAbs().maxCoeff());
  }
  // An observer started from p = 0 would read K p(0) at once: many N m here.
  PandaSim sim(traj.q(0.0), traj.qd(0.0));
  const double naive_peak = (gain.cwiseProduct(sim.momentum())).cwiseAbs().maxCoeff();
  INFO("largest residual " << largest << " N m; K p(0) " << naive_peak << " N m");
  CHECK(naive_peak > 5.0);
  CHECK(largest < 0.01);
  CHECK(run.decisions[1].ok());
  CHECK(run.decisions.back().ok());
}

TEST_CASE("a residual beyond its band latches a collision until reset", "[safety][observer]") {
  auto c = config(Vec::Constant(50.0), fs::ObserverIntegration::trapezoidal);
  c.threshold = Vec::Constant(4.0);
  c.threshold(6) = std::numeric_limits<double>::infinity();  // joint 7 not monitored
  auto observer = fs::MomentumObserver<Arm>::make(Arm{}, c);
  REQUIRE(observer.has_value());
  Vec push = Vec::Zero();
  push(3) = 6.0;
  push(6) = 50.0;
  const Run run = simulate(*observer, Trajectory{}, 0.3, push, 0.1, 0.0);
  std::size_t first = run.decisions.size();
  for (std::size_t k = 0; k < run.decisions.size(); ++k) {
    if (run.decisions[k].verdict == fs::Verdict::collision) {
      first = k;
      break;
    }
  }
  REQUIRE(first < run.decisions.size());
  // Before the push every verdict after the first is ok; the latch comes after the push, once
  // 6 (1 - exp(-K t)) passes 4: t = ln 3 / 50 = 22 ms.
  for (std::size_t k = 1; k < first; ++k) {
    CHECK(run.decisions[k].ok());
  }
  CHECK_THAT(run.t[first] - 0.1, WithinAbs(std::log(3.0) / 50.0, 2.5e-3));
  CHECK(run.decisions[first].fired.test(3));
  CHECK_FALSE(run.decisions[first].fired.test(6));  // +Inf band never fires
  CHECK(observer->latched());
  CHECK(observer->latched_fired().test(3));
  CHECK(run.decisions.back().verdict == fs::Verdict::collision);
  CHECK(run.decisions.back().stop());
  observer->reset();
  CHECK_FALSE(observer->latched());
  CHECK_FALSE(observer->started());
}

TEST_CASE("non-finite, stale and out-of-order samples give sensor_fault and restart the observer",
          "[safety][observer][failsafe]") {
  auto observer = fs::MomentumObserver<Arm>::make(
      Arm{}, config(Vec::Constant(50.0), fs::ObserverIntegration::trapezoidal));
  REQUIRE(observer.has_value());
  const Vec q = Trajectory{}.q(0.0);
  const Vec qd = Vec::Constant(0.2);
  fs::ChainState<Arm> s;
  REQUIRE(s.update(q));
  Vec tau;
  REQUIRE(fs::gravity_torques(s, tau));
  double t = 0.0;
  const auto good = [&] {
    t += dt;
    return observer->update(q, qd, tau, t);
  };
  const auto bad_nan = [](Vec v, int i) {
    v(i) = std::numeric_limits<double>::quiet_NaN();
    return v;
  };
  CHECK(good().health.has(fs::HealthFlag::warming_up));
  CHECK(good().ok());
  // One bad input of each kind: sensor_fault, then a restart (warming_up), then ok again.
  const auto expect_fault_then_restart = [&](const fs::Decision<7>& d, fs::HealthFlag flag) {
    CHECK(d.verdict == fs::Verdict::sensor_fault);
    CHECK(d.health.has(flag));
    CHECK(d.health.health() == fs::Health::fault);
    CHECK(std::isnan(d.ratio));
    CHECK(observer->residual().array().isNaN().all());
    CHECK_FALSE(observer->started());
    const auto restart = good();
    CHECK(restart.verdict == fs::Verdict::sensor_fault);
    CHECK(restart.health.health() == fs::Health::warming_up);
    CHECK(good().ok());
  };
  t += dt;
  expect_fault_then_restart(observer->update(bad_nan(q, 2), qd, tau, t),
                            fs::HealthFlag::not_finite);
  t += dt;
  expect_fault_then_restart(observer->update(q, bad_nan(qd, 0), tau, t),
                            fs::HealthFlag::not_finite);
  t += dt;
  Vec tau_inf = tau;
  tau_inf(5) = std::numeric_limits<double>::infinity();
  expect_fault_then_restart(observer->update(q, qd, tau_inf, t), fs::HealthFlag::not_finite);
  t += dt;
  expect_fault_then_restart(observer->update(q, qd, tau, std::numeric_limits<double>::quiet_NaN()),
                            fs::HealthFlag::not_finite);
  fs::HealthFlags stale;
  stale.set(fs::HealthFlag::stale);
  t += dt;
  expect_fault_then_restart(observer->update(q, qd, tau, t, stale), fs::HealthFlag::stale);
  fs::HealthFlags saturated;
  saturated.set(fs::HealthFlag::saturated, 4);
  t += dt;
  expect_fault_then_restart(observer->update(q, qd, tau, t, saturated), fs::HealthFlag::saturated);
  // The same stamp twice, a stamp going back, a gap beyond max_period: stale.
  expect_fault_then_restart(observer->update(q, qd, tau, t), fs::HealthFlag::stale);
  expect_fault_then_restart(observer->update(q, qd, tau, t - 0.5 * dt), fs::HealthFlag::stale);
  t += 3.0 * dt;
  expect_fault_then_restart(observer->update(q, qd, tau, t), fs::HealthFlag::stale);
  // The informational monitor bit alone is not a fault.
  fs::HealthFlags info;
  info.set(fs::HealthFlag::monitor_latched);
  t += dt;
  CHECK(observer->update(q, qd, tau, t, info).ok());
}

TEST_CASE("a latched collision survives a sensor fault", "[safety][observer][failsafe]") {
  auto c = config(Vec::Constant(50.0), fs::ObserverIntegration::trapezoidal);
  c.threshold = Vec::Constant(0.5);
  auto observer = fs::MomentumObserver<Arm>::make(Arm{}, c);
  REQUIRE(observer.has_value());
  const Vec q = Trajectory{}.q(0.0);
  fs::ChainState<Arm> s;
  REQUIRE(s.update(q));
  Vec tau;
  REQUIRE(fs::gravity_torques(s, tau));
  // At rest with 2 N m less than the holding torque on joint 2, something else holds the arm: the
  // residual reads tau_ext = g - tau = +2 N m there (an unmodelled load): collision.
  Vec short_tau = tau;
  short_tau(1) -= 2.0;
  double t = 0.0;
  (void)observer->update(q, Vec::Zero(), short_tau, t);
  fs::Decision<7> d;
  for (int k = 0; k < 200; ++k) {
    t += dt;
    d = observer->update(q, Vec::Zero(), short_tau, t);
  }
  CHECK(d.verdict == fs::Verdict::collision);
  CHECK_THAT(observer->residual()(1), WithinAbs(2.0, 1e-3));
  Vec nan_q = q;
  nan_q(0) = std::numeric_limits<double>::quiet_NaN();
  t += dt;
  CHECK(observer->update(nan_q, Vec::Zero(), tau, t).verdict == fs::Verdict::sensor_fault);
  CHECK(observer->latched());
  t += dt;
  (void)observer->update(q, Vec::Zero(), tau, t);
  t += dt;
  CHECK(observer->update(q, Vec::Zero(), tau, t).verdict == fs::Verdict::collision);
  observer->reset();
  t += dt;
  (void)observer->update(q, Vec::Zero(), tau, t);
  t += dt;
  CHECK(observer->update(q, Vec::Zero(), tau, t).ok());
}

TEST_CASE("make() refuses gains, bands, periods and payloads it cannot use",
          "[safety][observer][setup]") {
  const auto base = config(Vec::Constant(50.0), fs::ObserverIntegration::trapezoidal);
  CHECK(fs::MomentumObserver<Arm>::make(Arm{}, base).has_value());
  const auto refused = [](const fs::ObserverConfig<Arm>& c) {
    const auto o = fs::MomentumObserver<Arm>::make(Arm{}, c);
    return !o.has_value() && !o.error().message.empty();
  };
  auto c = base;
  c.gain(2) = 0.0;
  CHECK(refused(c));
  c = base;
  c.gain(0) = std::numeric_limits<double>::quiet_NaN();
  CHECK(refused(c));
  c = base;
  c.gain(4) = std::numeric_limits<double>::infinity();
  CHECK(refused(c));
  c = base;
  c.threshold(3) = -1.0;
  CHECK(refused(c));
  c = base;
  c.threshold(3) = std::numeric_limits<double>::quiet_NaN();
  CHECK(refused(c));
  c = base;
  c.threshold = Vec::Constant(std::numeric_limits<double>::infinity());
  CHECK(refused(c));
  c = base;
  c.max_period = 0.0;
  CHECK(refused(c));
  c = base;
  c.max_period = std::numeric_limits<double>::quiet_NaN();
  CHECK(refused(c));
  c = base;
  c.payload.mass = std::numeric_limits<double>::quiet_NaN();
  CHECK(refused(c));
  c = base;
  c.payload.mass = -1.0;
  CHECK(refused(c));
  c = base;
  c.gravity(2) = std::numeric_limits<double>::infinity();
  CHECK(refused(c));
  // Euler: K max_period <= 0.5.
  c = base;
  c.integration = fs::ObserverIntegration::euler;
  c.gain = Vec::Constant(400.0);  // 400 * 1.5 ms = 0.6
  CHECK(refused(c));
  c.gain = Vec::Constant(300.0);  // 0.45
  CHECK(fs::MomentumObserver<Arm>::make(Arm{}, c).has_value());
  c.integration = fs::ObserverIntegration::trapezoidal;
  c.gain = Vec::Constant(400.0);
  CHECK(fs::MomentumObserver<Arm>::make(Arm{}, c).has_value());
}

TEST_CASE("finite inputs whose momentum or torque balance overflows give sensor_fault and never ok",
          "[safety][observer][failsafe]") {
  // Velocities of 1e200 rad/s are finite, but the momentum M qd and C^T qd overflow: the
  // residual would be NaN or Inf, and a NaN residual fires no band.
  for (const auto rule : {fs::ObserverIntegration::trapezoidal, fs::ObserverIntegration::euler}) {
    for (const double speed : {1e200, 1e160, std::numeric_limits<double>::max()}) {
      auto observer = fs::MomentumObserver<Arm>::make(Arm{}, config(Vec::Constant(50.0), rule));
      REQUIRE(observer.has_value());
      const Vec q = Trajectory{}.q(0.0);
      double t = 0.0;
      for (int k = 0; k < 4; ++k) {
        Vec qd = Vec::Constant(0.2);
        qd(k % 7) = speed;
        const auto d = observer->update(q, qd, Vec::Zero(), t);
        t += dt;
        INFO("speed " << speed << ", cycle " << k);
        CHECK_FALSE(d.ok());
        if (!d.ok() && d.verdict != fs::Verdict::sensor_fault) {
          CHECK(observer->residual().allFinite());
        }
      }
    }
  }
}
