// Six-axis calibration: the 6x6 counts-to-wrench fit recovers a synthetic calibration matrix
// with cross-talk from noisy, quantised counts; the per-axis line fit recovers a diagonal one;
// load sets that do not excite every axis are refused with a message that states the measure.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/sensors/calibration.hpp>

#include "support/catch.hpp"
#include "support/compiled_fits.hpp"

namespace {

namespace fs = forcesense;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

// Synthetic sensor: counts = round(S * [f; n] + bias + noise), with S (wrench -> counts) a
// diagonal of 1000 counts/N and 20000 counts/(N m) plus cross-talk of up to `crosstalk` of the
// diagonal scale. The true calibration is C = S^-1, offset = -C bias.
struct SyntheticSensor {
  fs::Matrix6 S;
  fs::Vector6 bias;
  double noise = 2.0;  // counts, 1 sigma

  SyntheticSensor(std::mt19937& rng, double crosstalk) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    fs::Vector6 diag;
    diag << 1000.0, 1100.0, 900.0, 20000.0, 21000.0, 19000.0;
    S = diag.asDiagonal();
    for (Eigen::Index r = 0; r < 6; ++r) {
      for (Eigen::Index c = 0; c < 6; ++c) {
        if (r != c) {
          S(r, c) = crosstalk * u(rng) * std::sqrt(diag(r) * diag(c));
        }
      }
    }
    for (Eigen::Index i = 0; i < 6; ++i) {
      bias(i) = 5000.0 * u(rng);
    }
  }

  [[nodiscard]] fs::Matrix6 C() const { return S.inverse(); }

  [[nodiscard]] fs::Vector6 offset() const { return -C() * bias; }

  fs::Vector6 counts(const fs::Wrench& w, std::mt19937& rng) const {
    std::normal_distribution<double> n(0.0, noise);
    fs::Vector6 c = S * w.to_vector_fn() + bias;
    for (Eigen::Index i = 0; i < 6; ++i) {
      c(i) = std::round(c(i) + n(rng));
    }
    return c;
  }
};

// Masses hung at points around the sensor with the sensor in random orientations.
std::vector<fs::Wrench> hanging_loads(std::mt19937& rng, int orientations) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<fs::Wrench> loads;
  for (int k = 0; k < orientations; ++k) {
    Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    q.normalize();
    const fs::Vector3 g_sensor =
        q.toRotationMatrix().transpose() * fs::Vector3(0.0, 0.0, -fs::units::standard_gravity);
    for (const double mass : {0.5, 2.0, 5.0}) {
      const fs::Vector3 cog = 0.15 * fs::Vector3(u(rng), u(rng), u(rng));
      loads.push_back(fs::weight_wrench(mass, g_sensor, cog));
    }
  }
  loads.push_back(fs::Wrench{});  // unloaded
  return loads;
}

std::vector<fs::SixAxisLoadSample> readings(const SyntheticSensor& sensor,
                                            const std::vector<fs::Wrench>& loads,
                                            std::mt19937& rng) {
  std::vector<fs::SixAxisLoadSample> out;
  for (const auto& w : loads) {
    out.push_back({sensor.counts(w, rng), w});
  }
  return out;
}

}  // namespace

TEST_CASE("weight_wrench is the weight at its CoG moved to the sensor origin (hand calculation)",
          "[sensors][calibration]") {
  // 1 kg at (0, 0, 0.1) m with gravity along -y: f = (0, -9.80665, 0) N and
  // n = r x f = (0 - 0.1 * (-9.80665), 0, 0) = (0.980665, 0, 0) N m.
  const fs::Wrench w = fs::weight_wrench(1.0, fs::Vector3(0.0, -fs::units::standard_gravity, 0.0),
                                         fs::Vector3(0.0, 0.0, 0.1));
  CHECK_THAT((w.force - fs::Vector3(0.0, -9.80665, 0.0)).norm(), WithinAbs(0.0, 1e-15));
  CHECK_THAT((w.torque - fs::Vector3(0.980665, 0.0, 0.0)).norm(), WithinAbs(0.0, 1e-15));
}

TEST_CASE(
    "the 6x6 fit recovers a synthetic calibration matrix with cross-talk from noisy, "
    "quantised counts",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(Catch::rngSeed());
  const SyntheticSensor sensor(rng, 0.03);
  const auto loads = hanging_loads(rng, 24);
  const auto fit = fs::fit_six_axis(readings(sensor, loads, rng));
  REQUIRE(fit.has_value());
  CHECK(fit->samples == static_cast<int>(loads.size()));
  CHECK(fit->condition_number >= 1.0);
  CHECK(fit->condition_number < 100.0);  // 24 orientations excite every axis well
  const fs::Matrix6 C = sensor.C();
  // Noise of ~2 counts on spreads of 10^4 counts: the matrix is recovered to far better than
  // the 3 % cross-talk (a diagonal-only fit would be off by that much).
  const double scale = C.cwiseAbs().maxCoeff();
  CHECK_THAT((fit->calibration.counts_to_wrench - C).cwiseAbs().maxCoeff() / scale,
             WithinAbs(0.0, 1e-3));
  for (Eigen::Index r = 0; r < 6; ++r) {
    CHECK_THAT(fit->calibration.counts_to_wrench(r, r), WithinRel(C(r, r), 1e-3));
  }
  // Offsets: compare through predictions on fresh loads (N and N m).
  const auto fresh = hanging_loads(rng, 10);
  for (const auto& w : fresh) {
    const fs::Wrench got = fit->calibration.wrench(sensor.counts(w, rng));
    CHECK_THAT((got.force - w.force).norm(), WithinAbs(0.0, 0.02));
    CHECK_THAT((got.torque - w.torque).norm(), WithinAbs(0.0, 0.002));
  }
  // Residuals reflect the noise: 2 counts / 1000 counts/N = 0.002 N, 1e-4 N m.
  for (Eigen::Index i = 0; i < 3; ++i) {
    CHECK(fit->residual_rms(i) < 0.01);
    CHECK(fit->residual_rms(i + 3) < 5e-4);
    CHECK(fit->residual_max(i) >= fit->residual_rms(i));
  }
}

TEST_CASE(
    "the per-axis line fit recovers a diagonal calibration and shows cross-talk in its "
    "residuals",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(Catch::rngSeed());
  const auto loads = hanging_loads(rng, 12);
  SECTION("no cross-talk: slopes and offsets recovered") {
    const SyntheticSensor sensor(rng, 0.0);
    const auto fit = fs::fit_six_axis_per_axis(readings(sensor, loads, rng));
    REQUIRE(fit.has_value());
    const fs::Matrix6 C = sensor.C();
    for (Eigen::Index i = 0; i < 6; ++i) {
      CHECK_THAT(fit->calibration.counts_to_wrench(i, i), WithinRel(C(i, i), 1e-3));
      CHECK_THAT(fit->calibration.offset(i), WithinAbs(sensor.offset()(i), i < 3 ? 0.02 : 0.002));
    }
    CHECK(fit->calibration.counts_to_wrench.isDiagonal());
  }
  SECTION("with 3 % cross-talk the 6x6 fit explains the data and the line fit does not") {
    const SyntheticSensor sensor(rng, 0.03);
    const auto data = readings(sensor, loads, rng);
    const auto line = fs::fit_six_axis_per_axis(data);
    const auto full = fs::fit_six_axis(data);
    REQUIRE(line.has_value());
    REQUIRE(full.has_value());
    CHECK(line->residual_rms.head<3>().maxCoeff() > 10.0 * full->residual_rms.head<3>().maxCoeff());
  }
}

TEST_CASE("six-axis fits refuse load sets that do not excite every axis, stating the measure",
          "[sensors][calibration][six_axis]") {
  std::mt19937 rng(Catch::rngSeed());
  const SyntheticSensor sensor(rng, 0.03);
  SECTION("too few loads") {
    const auto loads = hanging_loads(rng, 1);  // 4 loads
    const auto fit = fs::fit_six_axis(readings(sensor, loads, rng));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::too_few_samples);
  }
  SECTION("masses on the sensor's z axis, sensor upright: only fz varies") {
    std::vector<fs::Wrench> loads;
    for (const double m : {0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0}) {
      loads.push_back(fs::weight_wrench(m, fs::Vector3(0.0, 0.0, -fs::units::standard_gravity),
                                        fs::Vector3(0.0, 0.0, 0.05)));
    }
    const auto data = readings(sensor, loads, rng);
    for (const auto& result : {fs::fit_six_axis(data), fs::fit_six_axis_per_axis(data)}) {
      REQUIRE_FALSE(result.has_value());
      CHECK(result.code() == fs::Errc::degenerate);
      CHECK(result.error().message.find("fx") != std::string::npos);
    }
  }
  SECTION("loads with fx always equal to fy: rank 5, refused with the condition number") {
    auto loads = hanging_loads(rng, 8);
    for (auto& w : loads) {
      w.force.y() = w.force.x();
    }
    const auto fit = fs::fit_six_axis(readings(sensor, loads, rng));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::ill_conditioned);
    CHECK(fit.error().message.find("condition number") != std::string::npos);
    // The per-axis fit cannot see the coupling, but it still needs each axis loaded: it is.
    CHECK(fs::fit_six_axis_per_axis(readings(sensor, loads, rng)).has_value());
  }
  SECTION("nearly collinear loads beyond the condition limit") {
    auto loads = hanging_loads(rng, 8);
    std::normal_distribution<double> tiny(0.0, 1e-9);
    for (auto& w : loads) {
      w.torque.z() = 0.01 * w.force.x() + tiny(rng);
    }
    const auto fit = fs::fit_six_axis(readings(sensor, loads, rng));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::ill_conditioned);
  }
  SECTION("a dead count channel") {
    auto data = readings(sensor, hanging_loads(rng, 8), rng);
    for (auto& d : data) {
      d.counts(3) = 1234.0;
    }
    const auto fit = fs::fit_six_axis(data);
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::degenerate);
    CHECK(fit.error().message.find("channel 3") != std::string::npos);
    CHECK(fs::fit_six_axis_per_axis(data).code() == fs::Errc::degenerate);
  }
  SECTION("a NaN reading") {
    auto data = readings(sensor, hanging_loads(rng, 8), rng);
    data[5].counts(2) = std::numeric_limits<double>::quiet_NaN();
    CHECK(fs::fit_six_axis(data).code() == fs::Errc::not_finite);
    CHECK(fs::fit_six_axis_per_axis(data).code() == fs::Errc::not_finite);
  }
}
