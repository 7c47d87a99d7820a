// Fuzz target: the world fits (world/fitting.hpp). The first byte picks the fit; then come a
// point count, a shape (raw doubles, or points near a line or a circle with a fuzzed noise, so
// that the iterative fits run) and the points. A fit either returns an error with a message or a
// result whose every figure is finite: never a crash, a hang or a NaN reported as success.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include <forcesense/world/fitting.hpp>

#include "fuzz_input.hpp"

namespace fs = forcesense;

namespace {

template <class T>
bool finite(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return std::isfinite(x);
  } else {
    return x.allFinite();
  }
}

template <class E>
void check_error(const E& e) {
  if (!e.has_value()) {
    FORCESENSE_FUZZ_CHECK(!e.error().message.empty());
  }
}

void check_circle(const fs::CircleFit& c) {
  FORCESENSE_FUZZ_CHECK(finite(c.centre) && finite(c.radius) && c.radius > 0.0);
  FORCESENSE_FUZZ_CHECK(finite(c.rms) && finite(c.sigma) && finite(c.covariance));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fs::fuzz::Input in(data, size);
  const int which = in.in_range(0, 7);
  const int n = in.in_range(0, 40);
  const int shape = in.in_range(0, 2);
  const double scale = std::pow(10.0, in.in_range(-12, 12));
  const double noise = std::abs(in.mixed_double(1.0)) * scale;
  std::vector<Eigen::Vector3d> p3(static_cast<std::size_t>(n));
  for (auto& p : p3) {
    if (shape == 0) {
      p = Eigen::Vector3d(in.mixed_double(scale), in.mixed_double(scale), in.mixed_double(scale));
    } else if (shape == 1) {  // near a line
      const double t = in.mixed_double(scale);
      p = Eigen::Vector3d(t, 0.5 * t, -t) +
          noise * Eigen::Vector3d(in.mixed_double(1.0), in.mixed_double(1.0), in.mixed_double(1.0));
    } else {  // near a circle of radius `scale` in the x-y plane, on an arc the fuzzer chooses
      const double a = in.mixed_double(3.2);
      p = Eigen::Vector3d(scale * std::cos(a), scale * std::sin(a), 0.0) +
          noise * Eigen::Vector3d(in.mixed_double(1.0), in.mixed_double(1.0), 0.0);
    }
  }
  std::vector<Eigen::Vector2d> p2;
  std::vector<double> x;
  std::vector<double> y;
  for (const auto& p : p3) {
    p2.emplace_back(p.x(), p.y());
    x.push_back(p.x());
    y.push_back(p.y());
  }
  std::vector<double> weights;
  if (in.boolean()) {
    for (int i = 0; i < n; ++i) {
      weights.push_back(in.mixed_double(2.0));
    }
  }
  const std::span<const Eigen::Vector3d> s3(p3);
  const std::span<const Eigen::Vector2d> s2(p2);
  switch (which) {
    case 0: {
      const auto f = fs::fit_line(s2, weights);
      check_error(f);
      if (f) {
        FORCESENSE_FUZZ_CHECK(finite(f->point) && finite(f->direction) && finite(f->normal));
        FORCESENSE_FUZZ_CHECK(finite(f->rms) && finite(f->sigma) && finite(f->covariance));
      }
      break;
    }
    case 1: {
      const auto f = fs::fit_line(s3, weights);
      check_error(f);
      if (f) {
        FORCESENSE_FUZZ_CHECK(finite(f->point) && finite(f->direction) && finite(f->basis));
        FORCESENSE_FUZZ_CHECK(finite(f->rms) && finite(f->sigma) && finite(f->covariance));
      }
      break;
    }
    case 2: {
      const auto f = fs::fit_plane(s3, weights);
      check_error(f);
      if (f) {
        FORCESENSE_FUZZ_CHECK(finite(f->point) && finite(f->normal) && finite(f->basis));
        FORCESENSE_FUZZ_CHECK(finite(f->rms) && finite(f->sigma) && finite(f->covariance));
      }
      break;
    }
    case 3: {
      const auto method = static_cast<fs::CircleMethod>(in.in_range(0, 4));
      const auto f = fs::fit_circle(s2, method);
      check_error(f);
      if (f) {
        check_circle(*f);
      }
      break;
    }
    case 4: {
      const auto method = static_cast<fs::CircleMethod>(in.in_range(0, 4));
      const auto f = fs::fit_circle(s3, method);
      check_error(f);
      if (f) {
        FORCESENSE_FUZZ_CHECK(finite(f->centre) && finite(f->normal) && finite(f->radius));
        FORCESENSE_FUZZ_CHECK(finite(f->rms) && finite(f->centre_covariance));
      }
      break;
    }
    case 5: {
      fs::CirclePrior prior;
      prior.point = Eigen::Vector2d(in.mixed_double(scale), in.mixed_double(scale));
      prior.point_sd = in.mixed_double(scale);
      prior.direction = Eigen::Vector2d(in.mixed_double(1.0), in.mixed_double(1.0));
      prior.direction_sd = in.mixed_double(1.0);
      prior.facing = Eigen::Vector2d(in.mixed_double(1.0), in.mixed_double(1.0));
      const auto f = fs::fit_circle_with_prior(s2, prior);
      check_error(f);
      if (f) {
        check_circle(f->circle);
        FORCESENSE_FUZZ_CHECK(finite(f->signed_radius) && finite(f->angle) && finite(f->point));
        FORCESENSE_FUZZ_CHECK(finite(f->side_sigmas) && finite(f->prior_residual));
      }
      break;
    }
    case 6: {
      const auto f = fs::fit_polynomial(x, y, in.in_range(-1, 8));
      check_error(f);
      if (f) {
        FORCESENSE_FUZZ_CHECK(finite(f->coefficients) && finite(f->rms) && finite(f->sigma));
        FORCESENSE_FUZZ_CHECK(finite(f->covariance) && finite(f->x_offset) && f->x_scale > 0.0);
        FORCESENSE_FUZZ_CHECK(std::isfinite(f->x_scale));
      }
      break;
    }
    default: {
      fs::PolynomialOptions o;
      o.max_order = in.in_range(0, 8);
      const auto f = fs::fit_polynomial_escalating(x, y, o);
      check_error(f);
      if (f) {
        FORCESENSE_FUZZ_CHECK(finite(f->coefficients) && finite(f->rms) && finite(f->sigma));
        FORCESENSE_FUZZ_CHECK(finite(f->covariance) && std::isfinite(f->x_scale));
      }
      break;
    }
  }
  return 0;
}
