// A simulated wrist force/torque sensor in the manner of an ATI Gamma, with the load sets a
// calibration is judged on: counts = G (I + E) diag(1/FS) w + offsets + noise, rounded to whole
// counts, with cross-talk E (off-diagonal, within ±3 %), FS = 65, 65, 200 N and 5, 5, 5 N m and
// G = 10000 counts at full scale. "Error" of a calibration is the worst error over random
// wrenches with every component within ± full scale, per axis as a fraction of that axis's
// full scale, of the wrench it reads from the sensor's noise-free counts.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/sensors/calibration.hpp>

namespace forcesense::test {

struct GammaSensor {
  Vector6 full_scale = (Vector6() << 65.0, 65.0, 200.0, 5.0, 5.0, 5.0).finished();
  double counts_at_full_scale = 10000.0;
  Matrix6 S = Matrix6::Identity();    // counts per unit wrench
  Vector6 offsets = Vector6::Zero();  // counts at zero load
  double noise = 2.0;                 // counts, 1 sigma

  GammaSensor(std::mt19937& rng, double crosstalk = 0.03, double noise_counts = 2.0)
      : noise(noise_counts) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Matrix6 E = Matrix6::Zero();
    for (Eigen::Index r = 0; r < 6; ++r) {
      for (Eigen::Index c = 0; c < 6; ++c) {
        if (r != c) {
          E(r, c) = crosstalk * u(rng);
        }
      }
      offsets(r) = 1000.0 * u(rng);
    }
    S = counts_at_full_scale * (Matrix6::Identity() + E) * full_scale.cwiseInverse().asDiagonal();
  }

  [[nodiscard]] Matrix6 C() const { return S.inverse(); }

  [[nodiscard]] Vector6 exact_counts(const Wrench& w) const {
    return S * w.to_vector_fn() + offsets;
  }

  Vector6 counts(const Wrench& w, std::mt19937& rng) const {
    std::normal_distribution<double> n(0.0, noise);
    Vector6 c = exact_counts(w);
    for (Eigen::Index i = 0; i < 6; ++i) {
      c(i) = std::round(c(i) + n(rng));
    }
    return c;
  }

  [[nodiscard]] std::vector<SixAxisLoadSample> readings(const std::vector<Wrench>& loads,
                                                        std::mt19937& rng) const {
    std::vector<SixAxisLoadSample> out;
    for (const auto& w : loads) {
      out.push_back({counts(w, rng), w});
    }
    return out;
  }

  // Worst error of `cal` over `wrenches` random wrenches within ± full scale, as a fraction of
  // full scale (largest over the six axes). The test wrenches come from a fixed seed.
  [[nodiscard]] double error(const SixAxisCalibration& cal, int wrenches = 2000) const {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double worst = 0.0;
    for (int k = 0; k < wrenches; ++k) {
      Vector6 w;
      for (Eigen::Index j = 0; j < 6; ++j) {
        w(j) = full_scale(j) * u(rng);
      }
      const Vector6 e = cal.measurement(S * w + offsets) - w;
      worst = std::max(worst, e.cwiseQuotient(full_scale).cwiseAbs().maxCoeff());
    }
    return worst;
  }
};

// A mass hung at each of `cogs` with the sensor in `orientations` random orientations.
inline std::vector<Wrench> hung_masses(std::mt19937& rng,
                                       int orientations,
                                       const std::vector<Vector3>& cogs,
                                       double mass = 5.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Wrench> loads;
  for (int k = 0; k < orientations; ++k) {
    Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    q.normalize();
    const Vector3 g =
        q.toRotationMatrix().transpose() * Vector3(0.0, 0.0, -units::standard_gravity);
    for (const auto& p : cogs) {
      loads.push_back(weight_wrench(mass, g, p));
    }
  }
  return loads;
}

// Three CoG points, the third `third_off` [m] off the line through the first two (beside the
// second): with `third_off` = 0 one torque direction is never excited.
inline std::vector<Vector3> three_points(double third_off) {
  return {Vector3(0.0, 0.0, 0.04), Vector3(0.07, 0.0, 0.04), Vector3(0.07, third_off, 0.04)};
}

// A well-spread set: three points far from one line.
inline std::vector<Vector3> good_points() {
  return {Vector3(0.0, 0.0, 0.04), Vector3(0.07, 0.0, 0.04), Vector3(0.0, 0.07, 0.04)};
}

}  // namespace forcesense::test
