// Six-axis calibration: the 6x6 counts-to-wrench fit recovers a synthetic calibration matrix
// with cross-talk from noisy, quantised counts; the per-axis line fit recovers a diagonal one;
// load sets that do not excite every axis are refused with a message that states the measure.
// On a simulated ATI Gamma-like sensor (support/ft_probe.hpp): good hung-mass sets are trusted
// and within 1 % of full scale; weak, unredundant, dead-channel, clipped, collinear,
// outlier-laden and mislabelled sets are refused or untrusted with a reason; trusted fits are
// within the accuracy in a Monte Carlo run; the gains have no attenuation bias.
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
#include "support/ft_probe.hpp"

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
  SECTION("values near 1e150 are refused as an overflow, not as an axis that never varies") {
    auto data = readings(sensor, hanging_loads(rng, 8), rng);
    for (auto& r : data) {
      r.counts *= 1e150;
      r.load = r.load * 1e150;
    }
    for (const auto& result : {fs::fit_six_axis(data), fs::fit_six_axis_per_axis(data)}) {
      REQUIRE_FALSE(result.has_value());
      CHECK(result.code() == fs::Errc::out_of_range);
      CHECK(result.error().message.find("overflow") != std::string::npos);
      CHECK(result.error().message.find("never varies") == std::string::npos);
    }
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
    // The per-axis fit cannot see the coupling either, so it refuses these loads too.
    const auto line = fs::fit_six_axis_per_axis(readings(sensor, loads, rng));
    REQUIRE_FALSE(line.has_value());
    CHECK(line.error().message.find("cross-talk") != std::string::npos);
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

namespace {

using fs::test::GammaSensor;

fs::SixAxisFitOptions gamma_options(const GammaSensor& sensor) {
  fs::SixAxisFitOptions o;
  o.full_scale = sensor.full_scale;
  return o;
}

bool has(const std::string& text, const char* part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE(
    "good hung-mass load sets on 50 simulated Gamma sensors are trusted and within 1 % of full "
    "scale",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(20261215);
  double worst = 0.0;
  double worst_predicted = 0.0;
  for (int t = 0; t < 50; ++t) {
    const GammaSensor sensor(rng);
    const auto data = sensor.readings(fs::test::hung_masses(rng, 90, fs::test::good_points()), rng);
    const auto fit = fs::fit_six_axis(data, gamma_options(sensor));
    REQUIRE(fit.has_value());
    INFO("sensor " << t << ": " << fit->message);
    CHECK(fit->trusted);
    CHECK(fit->message.empty());
    CHECK(fit->outliers.empty());
    CHECK(fit->residual_dof == 270 - 7);
    const double err = sensor.error(fit->calibration);
    CHECK(err < 0.01);
    // The prediction is an upper bound of the kind the error can reach, not a loose one.
    CHECK(err < fit->predicted_worst_error);
    CHECK(fit->predicted_worst_error < 0.01);
    CHECK(fit->condition_number < fit->max_trusted_condition);
    // The matrix's own uncertainty covers its error (4 sigma on every entry).
    const fs::Matrix6 dC = (fit->calibration.counts_to_wrench - sensor.C()).cwiseAbs();
    CHECK((dC.array() <= 4.0 * fit->counts_to_wrench_std.array()).all());
    CHECK(((fit->calibration.offset - (-sensor.C() * sensor.offsets)).cwiseAbs().array() <=
           4.0 * fit->offset_std.array())
              .all());
    // Noise estimated from the residuals: 2 counts plus rounding, sqrt(4 + 1/12).
    CHECK((fit->noise_counts.array() > 1.7).all());
    CHECK((fit->noise_counts.array() < 2.4).all());
    worst = std::max(worst, err);
    worst_predicted = std::max(worst_predicted, fit->predicted_worst_error);
  }
  CHECK(worst < 0.002);
  CHECK(worst_predicted < 0.005);
}

TEST_CASE(
    "weakly excited load sets, the third CoG point 1 to 0.01 mm beside the second, are not "
    "trusted and say which direction lacks excitation",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(31);
  const GammaSensor sensor(rng);
  for (const double off : {1e-3, 3e-4, 1e-4, 1e-5}) {
    const auto data =
        sensor.readings(fs::test::hung_masses(rng, 90, fs::test::three_points(off)), rng);
    const auto fit = fs::fit_six_axis(data, gamma_options(sensor));
    INFO("third point " << off * 1e3 << " mm off the line");
    if (!fit.has_value()) {
      CHECK(fit.code() == fs::Errc::ill_conditioned);
      continue;
    }
    // The case is bad (the simulator's error is above 1 % FS) and the fit says so.
    CHECK(sensor.error(fit->calibration) > 0.01);
    CHECK_FALSE(fit->trusted);
    CHECK(has(fit->message, "predicted error"));
    CHECK(has(fit->message, "least-excited load direction"));
    CHECK(fit->predicted_worst_error > 0.01);
    CHECK(fit->condition_number > fit->max_trusted_condition);
    // Residuals at the noise level: only the covariance reveals the problem.
    CHECK(fit->noise_counts.maxCoeff() < 2.5);
  }
  // 20 mm off is a good set again.
  const auto data =
      sensor.readings(fs::test::hung_masses(rng, 90, fs::test::three_points(0.02)), rng);
  const auto fit = fs::fit_six_axis(data, gamma_options(sensor));
  REQUIRE(fit.has_value());
  CHECK(fit->trusted);
  CHECK(sensor.error(fit->calibration) < 0.01);
}

TEST_CASE("7 or 8 readings are not trusted: too few residual degrees of freedom to know the noise",
          "[sensors][calibration][six_axis]") {
  std::mt19937 rng(47);
  const GammaSensor sensor(rng);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const int n : {7, 8, 36}) {
    std::vector<fs::Wrench> loads;
    for (int k = 0; k < n; ++k) {
      // Each reading in its own orientation, at a random CoG point.
      const fs::Vector3 p(0.07 * u(rng), 0.07 * u(rng), 0.04);
      const auto one = fs::test::hung_masses(rng, 1, {p});
      loads.push_back(one.front());
    }
    const auto fit = fs::fit_six_axis(sensor.readings(loads, rng), gamma_options(sensor));
    REQUIRE(fit.has_value());
    CHECK(fit->residual_dof == n - 7);
    CHECK_FALSE(fit->trusted);
    CHECK(has(fit->message, "residual degrees of freedom"));
  }
}

TEST_CASE(
    "a dead, stuck or clipped count channel is refused, naming the channel, even when it is "
    "not exactly constant",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(53);
  const GammaSensor sensor(rng);
  const auto good = sensor.readings(fs::test::hung_masses(rng, 90, fs::test::good_points()), rng);
  SECTION("a channel of pure noise") {
    auto data = good;
    std::normal_distribution<double> noise(0.0, 2.0);
    for (auto& d : data) {
      d.counts(2) = std::round(300.0 + noise(rng));
    }
    const auto fit = fs::fit_six_axis(data, gamma_options(sensor));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::degenerate);
    CHECK(has(fit.error().message, "channel 2"));
    CHECK_FALSE(fs::fit_six_axis_per_axis(data, gamma_options(sensor)).has_value());
  }
  SECTION("a constant channel with one reading one count off") {
    auto data = good;
    for (auto& d : data) {
      d.counts(4) = 1234.0;
    }
    data[10].counts(4) = 1235.0;
    const auto fit = fs::fit_six_axis(data, gamma_options(sensor));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::degenerate);
    CHECK(has(fit.error().message, "channel 4"));
    CHECK(has(fit.error().message, "stuck"));
  }
  SECTION("a channel clipped at 2000 counts") {
    auto data = good;
    for (auto& d : data) {
      d.counts(0) = std::min(d.counts(0), 2000.0);
    }
    const auto fit = fs::fit_six_axis(data, gamma_options(sensor));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::out_of_range);
    CHECK(has(fit.error().message, "channel 0"));
    CHECK(has(fit.error().message, "clips"));
    CHECK(fs::fit_six_axis_per_axis(data, gamma_options(sensor)).code() == fs::Errc::out_of_range);
  }
}

TEST_CASE("the per-axis line fit refuses collinear loads and reports the cross-talk it ignores",
          "[sensors][calibration][six_axis]") {
  std::mt19937 rng(59);
  SECTION("all loads proportional to one wrench: refused") {
    const GammaSensor sensor(rng);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const fs::Wrench w0{fs::Vector3(30.0, 20.0, 50.0), fs::Vector3(1.0, 2.0, -1.0)};
    std::vector<fs::Wrench> loads;
    for (int k = 0; k < 270; ++k) {
      const double a = u(rng);
      loads.push_back({a * w0.force, a * w0.torque});
    }
    const auto fit = fs::fit_six_axis_per_axis(sensor.readings(loads, rng), gamma_options(sensor));
    REQUIRE_FALSE(fit.has_value());
    CHECK(fit.code() == fs::Errc::ill_conditioned);
    CHECK(has(fit.error().message, "cross-talk"));
  }
  SECTION("3 % cross-talk: untrusted, with the error it causes") {
    const GammaSensor sensor(rng, 0.03);
    const auto data = sensor.readings(fs::test::hung_masses(rng, 90, fs::test::good_points()), rng);
    const auto fit = fs::fit_six_axis_per_axis(data, gamma_options(sensor));
    REQUIRE(fit.has_value());
    CHECK_FALSE(fit->crosstalk_modelled);
    CHECK(sensor.error(fit->calibration) > 0.01);
    CHECK_FALSE(fit->trusted);
    CHECK(has(fit->message, "cross-talk"));
    CHECK(fit->crosstalk_error.maxCoeff() > 0.01);
    // The ignored cross-talk explains the error: the reported figure is close to it.
    CHECK_THAT(fit->crosstalk_error.maxCoeff(), WithinRel(sensor.error(fit->calibration), 0.5));
  }
  SECTION("no cross-talk: trusted and within 1 % of full scale") {
    const GammaSensor sensor(rng, 0.0);
    const auto data = sensor.readings(fs::test::hung_masses(rng, 90, fs::test::good_points()), rng);
    const auto fit = fs::fit_six_axis_per_axis(data, gamma_options(sensor));
    REQUIRE(fit.has_value());
    INFO(fit->message);
    CHECK(fit->trusted);
    CHECK(sensor.error(fit->calibration) < 0.01);
    CHECK(fit->crosstalk_error.maxCoeff() < 0.005);
  }
}

TEST_CASE(
    "an outlier reading is flagged by index and a refit without it is trusted, mislabelled "
    "loads are not trusted",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(61);
  const GammaSensor sensor(rng);
  const auto good = sensor.readings(fs::test::hung_masses(rng, 90, fs::test::good_points()), rng);
  SECTION("one channel of one reading off by 5000 counts") {
    auto data = good;
    data[17].counts(3) += 5000.0;
    auto options = gamma_options(sensor);
    const auto fit = fs::fit_six_axis(data, options);
    REQUIRE(fit.has_value());
    CHECK(sensor.error(fit->calibration) > 0.01);
    CHECK_FALSE(fit->trusted);
    CHECK(fit->outliers == std::vector<int>{17});
    CHECK(fit->rejected.empty());
    CHECK(has(fit->message, "outlier reading(s) 17"));
    options.reject_outliers = true;
    const auto robust = fs::fit_six_axis(data, options);
    REQUIRE(robust.has_value());
    INFO(robust->message);
    CHECK(robust->trusted);
    CHECK(robust->outliers == std::vector<int>{17});
    CHECK(robust->rejected == std::vector<int>{17});
    CHECK(robust->samples == static_cast<int>(data.size()) - 1);
    CHECK(sensor.error(robust->calibration) < 0.01);
  }
  SECTION("fx and fy labels swapped in every other load") {
    auto data = good;
    for (std::size_t k = 1; k < data.size(); k += 2) {
      std::swap(data[k].load.force.x(), data[k].load.force.y());
    }
    for (const bool reject : {false, true}) {
      auto options = gamma_options(sensor);
      options.reject_outliers = reject;
      const auto fit = fs::fit_six_axis(data, options);
      if (fit.has_value()) {
        CHECK(sensor.error(fit->calibration) > 0.01);
        CHECK_FALSE(fit->trusted);
        CHECK(has(fit->message, "does not reproduce its own readings"));
        CHECK(fit->rejected.empty());
      } else {
        CHECK(has(fit.error().message, "load labels"));
      }
    }
  }
}

TEST_CASE(
    "Monte Carlo over load sets from weak to good: fits that are trusted are within 1 % of full "
    "scale",
    "[sensors][calibration][six_axis]") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int fits = 0;
  int trusted = 0;
  int trusted_within = 0;
  int untrusted = 0;
  for (int t = 0; t < 300; ++t) {
    const double off = 1e-4 * std::pow(700.0, u(rng));  // 0.1 to 70 mm
    const int orientations = 5 + static_cast<int>(85.0 * u(rng));
    const double noise = 2.0 * std::pow(10.0, u(rng));  // 2 to 20 counts
    const GammaSensor sensor(rng, 0.03, noise);
    const auto fit = fs::fit_six_axis(
        sensor.readings(fs::test::hung_masses(rng, orientations, fs::test::three_points(off)), rng),
        gamma_options(sensor));
    if (!fit.has_value()) {
      continue;
    }
    ++fits;
    if (fit->trusted) {
      ++trusted;
      trusted_within += sensor.error(fit->calibration) <= 0.01 ? 1 : 0;
    } else {
      ++untrusted;
    }
  }
  INFO(fits << " fits, " << trusted << " trusted, " << trusted_within << " of them within 1 %");
  CHECK(fits > 250);
  CHECK(trusted >= 40);
  CHECK(untrusted >= 100);
  CHECK(trusted_within == trusted);
}

TEST_CASE("six-axis gains have no attenuation bias at a count noise of 1 % of full scale",
          "[sensors][calibration][six_axis]") {
  // Regressing loads on noisy counts would shrink the gains by about var(noise) / var(counts):
  // here 1 % to 11 % per axis. Fitting counts on the known loads does not.
  std::mt19937 rng(5);
  fs::Vector6 bias = fs::Vector6::Zero();
  const int sensors = 20;
  for (int t = 0; t < sensors; ++t) {
    const GammaSensor sensor(rng, 0.03, 100.0);
    const auto data =
        sensor.readings(fs::test::hung_masses(rng, 300, fs::test::good_points(), 2.0), rng);
    const auto fit = fs::fit_six_axis(data);
    REQUIRE(fit.has_value());
    bias += fit->calibration.counts_to_wrench.diagonal().cwiseQuotient(sensor.C().diagonal()) -
            fs::Vector6::Ones();
  }
  bias /= sensors;
  for (Eigen::Index j = 0; j < 6; ++j) {
    INFO("axis " << j << ": mean relative gain error " << bias(j));
    CHECK_THAT(bias(j), WithinAbs(0.0, 0.005));
  }
}
