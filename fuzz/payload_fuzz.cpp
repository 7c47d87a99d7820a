// Fuzz target: payload identification (isolation/payload.hpp) on the LWA3's wrist sensor and on
// the RRC K1207i's joint torque sensors. The fuzzer gives the poses (raw bit patterns, or angles),
// the true payload, the noise and the samples (raw, or the model's reading plus noise). An
// estimate that is returned must be finite throughout (mass, CoG, standard deviations, noise,
// covariance, condition): never a crash, a hang or a NaN reported as success.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <forcesense/isolation/payload.hpp>

#include "fuzz_input.hpp"
#include "support/isolation_fixtures.hpp"

namespace fs = forcesense;
namespace ft = forcesense::test;

namespace {

template <class Sensor, class State>
void run(fs::fuzz::Input& in, const Sensor& sensor, const State& prototype) {
  using JV = typename State::JointVector;
  using M = typename Sensor::Measurement;
  const bool raw = in.boolean();
  const int k = in.in_range(0, 12);
  fs::Payload truth;
  truth.mass = in.mixed_double(5.0);
  truth.cog_tool = fs::Vector3(in.mixed_double(0.2), in.mixed_double(0.2), in.mixed_double(0.2));
  const double noise = std::abs(in.mixed_double(1.0));
  std::vector<State> states(static_cast<std::size_t>(k), prototype);
  std::vector<typename Sensor::Sample> samples(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    JV q;
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      q(j) = raw ? in.any_double() : in.mixed_double(3.2);
    }
    auto& s = states[static_cast<std::size_t>(i)];
    (void)s.update(q);
    auto& sample = samples[static_cast<std::size_t>(i)];
    sample.stamp = 0.1 * i;
    sample.sequence = static_cast<std::uint32_t>(i);
    const M model = s.valid() ? M(sensor.internal(s, truth)) : M(M::Zero());
    for (Eigen::Index j = 0; j < model.size(); ++j) {
      sample.value(j) = raw ? in.any_double() : model(j) + noise * in.mixed_double(1.0);
    }
  }
  fs::PayloadOptions options;
  options.estimate_bias = in.in_range(-1, 1);
  const auto e = fs::identify_payload(sensor, std::span<const State>(states),
                                      std::span<const typename Sensor::Sample>(samples), options);
  if (!e) {
    FORCESENSE_FUZZ_CHECK(!e.error().message.empty());
    return;
  }
  FORCESENSE_FUZZ_CHECK(std::isfinite(e->payload.mass) && e->payload.cog_tool.allFinite());
  FORCESENSE_FUZZ_CHECK(std::isfinite(e->mass_sd) && e->cog_sd.allFinite());
  FORCESENSE_FUZZ_CHECK(e->bias.allFinite() && e->bias_sd.allFinite());
  FORCESENSE_FUZZ_CHECK(e->noise.allFinite() && e->residual_rms.allFinite());
  FORCESENSE_FUZZ_CHECK(e->covariance.allFinite() && std::isfinite(e->condition));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fs::fuzz::Input in(data, size);
  if (in.boolean()) {
    static const ft::Lwa3Wrist wrist = ft::lwa3_wrist();
    run(in, wrist, ft::Lwa3State(ft::lwa3_arm()));
  } else {
    static const ft::K1207iJoints joints = ft::k1207i_joints();
    run(in, joints, ft::K1207iState());
  }
  return 0;
}
