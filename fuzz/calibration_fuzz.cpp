// Fuzz target: the sensor calibration fits (sensors/calibration.hpp): the six-axis 6x6 and
// per-axis fits and the joint offset from a full or partial sweep. Inputs are either raw doubles
// or readings built from a fuzzed model with fuzzed noise (so the fits get past their checks).
// A fit either returns an error with a message, or a result whose figures are finite and whose
// `trusted` flag comes with an empty message: never a crash, a hang or a NaN reported as success.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include <forcesense/sensors/calibration.hpp>

#include "fuzz_input.hpp"

namespace fs = forcesense;

namespace {

void check_six_axis(const fs::Expected<fs::SixAxisFit>& f) {
  if (!f) {
    FORCESENSE_FUZZ_CHECK(!f.error().message.empty());
    return;
  }
  FORCESENSE_FUZZ_CHECK(f->calibration.counts_to_wrench.allFinite());
  FORCESENSE_FUZZ_CHECK(f->calibration.offset.allFinite());
  FORCESENSE_FUZZ_CHECK(f->residual_rms.allFinite() && f->noise_counts.allFinite());
  if (f->trusted) {
    FORCESENSE_FUZZ_CHECK(f->message.empty());
    FORCESENSE_FUZZ_CHECK(f->counts_to_wrench_std.allFinite() && f->offset_std.allFinite());
    FORCESENSE_FUZZ_CHECK(f->predicted_error.allFinite() &&
                          std::isfinite(f->predicted_worst_error));
  } else {
    FORCESENSE_FUZZ_CHECK(!f->message.empty());
  }
}

void check_sweep(const fs::Expected<fs::SweepOffset>& f) {
  if (!f) {
    FORCESENSE_FUZZ_CHECK(!f.error().message.empty());
    return;
  }
  FORCESENSE_FUZZ_CHECK(std::isfinite(f->offset) && std::isfinite(f->zero_torque_counts));
  if (f->trusted) {
    FORCESENSE_FUZZ_CHECK(f->message.empty() && std::isfinite(f->offset_std));
  } else {
    FORCESENSE_FUZZ_CHECK(!f->message.empty());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fs::fuzz::Input in(data, size);
  const int which = in.in_range(0, 3);
  const bool raw = in.boolean();
  const double noise = std::abs(in.mixed_double(10.0));
  if (which < 2) {
    const int n = in.in_range(0, 80);
    fs::Matrix6 C = fs::Matrix6::Identity() * 100.0;
    for (int k = 0; k < 6; ++k) {
      C(in.in_range(0, 5), in.in_range(0, 5)) += in.mixed_double(50.0);
    }
    std::vector<fs::SixAxisLoadSample> samples(static_cast<std::size_t>(n));
    for (auto& s : samples) {
      fs::Vector6 load;
      for (int i = 0; i < 6; ++i) {
        load(i) = raw ? in.any_double() : in.mixed_double(100.0);
      }
      s.load = fs::Wrench::from_vector_fn(load);
      s.counts = C * load;
      for (int i = 0; i < 6; ++i) {
        s.counts(i) =
            raw ? in.any_double() : std::round(s.counts(i) + noise * in.mixed_double(1.0));
      }
    }
    fs::SixAxisFitOptions options;
    options.reject_outliers = in.boolean();
    options.min_residual_dof = in.in_range(0, 40);
    check_six_axis(which == 0 ? fs::fit_six_axis(samples, options)
                              : fs::fit_six_axis_per_axis(samples, options));
    return 0;
  }
  constexpr int dof = 3;
  using V = Eigen::Matrix<double, dof, 1>;
  const int n = in.in_range(0, 200);
  const int joint = in.in_range(0, dof + 1);
  const double gain = in.mixed_double(1.0);
  const double span = in.mixed_double(8.0);
  const double start = in.mixed_double(3.2);
  const double level = in.mixed_double(1e4);
  const double amplitude = in.mixed_double(1e4);
  std::vector<V> q(static_cast<std::size_t>(n));
  std::vector<V> counts(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double t = n > 1 ? static_cast<double>(k) / static_cast<double>(n - 1) : 0.0;
    const double angle = raw ? in.any_double() : start + span * t;
    q[static_cast<std::size_t>(k)] = V::Constant(0.1);
    counts[static_cast<std::size_t>(k)] = V::Constant(level);
    const int j = std::clamp(joint, 1, dof) - 1;
    q[static_cast<std::size_t>(k)](j) = angle;
    counts[static_cast<std::size_t>(k)](j) =
        raw ? in.any_double()
            : std::round(level + amplitude * std::sin(angle) + noise * in.mixed_double(1.0));
  }
  check_sweep(which == 2 ? fs::offset_from_full_sweep<dof>(q, counts, joint, gain)
                         : fs::offset_from_extremum<dof>(q, counts, joint, gain));
  return 0;
}
