// Fuzz target: the per-cycle chain of one detection cycle, on the RRC K1207i's joint torque
// sensors and on the LWA3's wrist sensor. Each input is a run of up to 64 cycles; per cycle the
// fuzzer gives the joint vector, the sample (value, stamp, sequence, status bits), the bias, the
// payload and the commanded q̇, q̈, all as raw bit patterns or ordinary values. Through
// `ChainState::update`, `isolate()`, `ThresholdMonitor::update` and `CollisionDetector::update`:
//   - a non-finite joint vector never gives a valid state;
//   - `isolate()` is ok only on finite inputs, then finite; when not ok its value is all NaN;
//   - no verdict is `ok` when any input of the cycle is not finite or not ok, and an `ok`
//     verdict comes with finite figures.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <forcesense/core/units.hpp>
#include <forcesense/isolation/external.hpp>
#include <forcesense/safety/collision.hpp>
#include <forcesense/safety/threshold.hpp>

#include "fuzz_input.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

namespace {

template <class V>
V read_vector(fs::fuzz::Input& in, bool raw, double scale) {
  V v;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    v(i) = raw ? in.any_double() : in.mixed_double(scale);
  }
  return v;
}

template <class D>
void check_decision(const D& d, bool inputs_finite) {
  if (d.ok()) {
    FORCESENSE_FUZZ_CHECK(inputs_finite);
    FORCESENSE_FUZZ_CHECK(d.health.ok());
    FORCESENSE_FUZZ_CHECK(std::isfinite(d.ratio) && std::isfinite(d.stamp));
  }
  if (!d.health.ok() && d.fresh) {
    FORCESENSE_FUZZ_CHECK(d.verdict == fs::Verdict::sensor_fault);
  }
}

template <class Sensor, class State, class Monitor, class Detector>
void run(
    fs::fuzz::Input& in, const Sensor& sensor, State& state, Monitor& monitor, Detector& detector) {
  using JV = typename State::JointVector;
  using M = typename Sensor::Measurement;
  for (int cycle = 0; cycle < 64 && !in.empty(); ++cycle) {
    const bool raw = in.boolean();
    const JV q = read_vector<JV>(in, raw, 3.2);
    const bool q_finite = q.allFinite();
    const bool valid = state.update(q);
    FORCESENSE_FUZZ_CHECK(valid == q_finite && state.valid() == q_finite);

    typename Sensor::Sample sample;
    sample.value = read_vector<M>(in, raw, 500.0);
    sample.stamp = raw ? in.any_double() : 0.001 * cycle;
    sample.sequence = static_cast<std::uint32_t>(cycle);
    if (in.byte() < 16) {
      sample.status.bits = static_cast<std::uint32_t>(in.in_range(0, 0x3FF));
    }
    const M bias = in.byte() < 16 ? read_vector<M>(in, true, 1.0) : M::Zero();
    fs::Payload payload;
    if (in.byte() < 16) {
      payload.mass = in.mixed_double(20.0);
      payload.cog_tool = read_vector<fs::Vector3>(in, false, 0.5);
    }
    const JV qd = in.byte() < 16 ? read_vector<JV>(in, raw, 4.0) : JV::Zero();
    const JV qdd = in.byte() < 16 ? read_vector<JV>(in, raw, 20.0) : JV::Zero();

    const bool inputs_finite = q_finite && sample.value.allFinite() &&
                               std::isfinite(sample.stamp) && bias.allFinite() &&
                               std::isfinite(payload.mass) && payload.cog_tool.allFinite();
    const auto external = fs::isolate(sensor, state, sample, payload, bias);
    if (external.ok()) {
      FORCESENSE_FUZZ_CHECK(inputs_finite && sample.status.ok());
      FORCESENSE_FUZZ_CHECK(external.value.allFinite());
    } else {
      FORCESENSE_FUZZ_CHECK(external.value.array().isNaN().all());
    }
    const auto t = monitor.update(external, sample.stamp);
    check_decision(t, inputs_finite && external.ok());
    if (t.ok()) {
      FORCESENSE_FUZZ_CHECK(!monitor.latched());
    }
    const auto c = detector.update(sensor, state, external, sample.stamp, payload, qd, qdd);
    check_decision(c, inputs_finite && external.ok() && qd.allFinite() && qdd.allFinite());
    if (detector.latched() && c.fresh) {
      FORCESENSE_FUZZ_CHECK(c.verdict == fs::Verdict::collision ||
                            c.verdict == fs::Verdict::sensor_fault);
    }
    if (in.byte() == 0xFF) {
      detector.reset();
      (void)monitor.acknowledge();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fs::fuzz::Input in(data, size);
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (in.boolean()) {
    using Joints = ft::K1207iJoints;
    using JV = ft::K1207i::JointVector;
    static const Joints sensor = ft::k1207i_joints();
    fs::ThresholdProfile<JV> p;
    p.lower = JV::Constant(20.0);
    p.upper = JV::Constant(60.0);
    p.hysteresis = 0.1;
    auto monitor = fs::ThresholdMonitor<Joints>::make(sensor, {p});
    fs::CollisionConfig<JV> config;
    config.threshold = JV::Constant(25.0);
    config.threshold(6) = inf;
    config.velocity_gain = JV::Constant(2.0);
    config.acceleration_gain = JV::Constant(0.5);
    config.average = in.in_range(1, 4);
    config.debounce_n = in.in_range(1, 4);
    config.debounce_m = in.in_range(1, config.debounce_n);
    auto detector = fs::CollisionDetector<Joints>::make(config);
    FORCESENSE_FUZZ_CHECK(monitor.has_value() && detector.has_value());
    ft::K1207iState state;
    run(in, sensor, state, *monitor, *detector);
  } else {
    using Wrist = ft::Lwa3Wrist;
    static const Wrist sensor = ft::lwa3_wrist();
    fs::ThresholdProfile<fs::Vector6> p;
    p.force_lower = 5.0;
    p.force_upper = 20.0;
    p.moment_lower = 1.0;
    p.moment_upper = 4.0;
    p.hysteresis = 0.1;
    p.point = fs::Vector3(in.mixed_double(0.3), in.mixed_double(0.3), in.mixed_double(0.3));
    if (!p.point.allFinite()) {
      p.point.setZero();
    }
    auto monitor = fs::ThresholdMonitor<Wrist>::make(sensor, {p});
    fs::CollisionConfig<fs::Vector6> config;
    config.threshold = fs::Vector6::Constant(8.0);
    config.average = in.in_range(1, 4);
    auto detector = fs::CollisionDetector<Wrist>::make(config);
    FORCESENSE_FUZZ_CHECK(monitor.has_value() && detector.has_value());
    ft::Lwa3State state(ft::lwa3_arm());
    run(in, sensor, state, *monitor, *detector);
  }
  return 0;
}
