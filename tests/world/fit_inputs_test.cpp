// The fits take their points as any contiguous range (core/ranges.hpp) and forward every range
// type, with every argument, to the one instantiation for std::span<const T>: the same points
// given as a vector, an array, a span or a C array must give bit-identical results, and options
// and weights must arrive (a result that ignored them would equal the default one).
#include <array>
#include <cmath>
#include <list>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include <Eigen/Core>

#include <forcesense/core/ranges.hpp>
#include <forcesense/world/fitting.hpp>
#include <forcesense/world/frames.hpp>

#include "support/catch.hpp"

namespace fs = forcesense;
using Eigen::Vector2d;
using Eigen::Vector3d;

static_assert(fs::ContiguousRangeOf<std::vector<Vector3d>, Vector3d>);
static_assert(fs::ContiguousRangeOf<std::array<Vector3d, 4>, Vector3d>);
static_assert(fs::ContiguousRangeOf<std::span<Vector3d>, Vector3d>);
static_assert(fs::ContiguousRangeOf<std::span<const Vector3d, 4>, Vector3d>);
static_assert(fs::ContiguousRangeOf<Vector3d[4], Vector3d>);
static_assert(!fs::ContiguousRangeOf<std::list<Vector3d>, Vector3d>);  // not contiguous
static_assert(!fs::ContiguousRangeOf<std::vector<Eigen::Vector3f>, Vector3d>);
static_assert(!fs::ContiguousRangeOf<std::vector<Vector2d>, Vector3d>);
static_assert(!fs::ContiguousRangeOf<Vector3d, double>);  // a vector is not a range of points
// The 2-D and 3-D overloads are told apart by the point type alone.
static_assert(
    std::same_as<decltype(fs::fit_line(std::vector<Vector2d>{})), fs::Expected<fs::Line2Fit>>);
static_assert(
    std::same_as<decltype(fs::fit_line(std::vector<Vector3d>{})), fs::Expected<fs::Line3Fit>>);
static_assert(std::same_as<decltype(fs::fit_circle(std::array<Vector3d, 3>{})),
                           fs::Expected<fs::Circle3Fit>>);

namespace fit_inputs {

constexpr std::size_t kPoints = 12;

// Noisy points on an arc of radius 0.45 m about (0.4, 0.1, 0.2), tilted out of the xy plane.
std::array<Vector3d, kPoints> arc(std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1e-3);
  std::array<Vector3d, kPoints> p;
  for (std::size_t k = 0; k < kPoints; ++k) {
    const double a = std::numbers::pi * (0.1 + 0.05 * static_cast<double>(k));
    p[k] = Vector3d(0.4 + 0.45 * std::cos(a), 0.1 + 0.45 * std::sin(a), 0.2 + 0.1 * std::cos(a)) +
           Vector3d(noise(rng), noise(rng), noise(rng));
  }
  return p;
}

template <class Fit>
void check_same(const fs::Expected<Fit>& a, const fs::Expected<Fit>& b) {
  REQUIRE(a.has_value());
  REQUIRE(b.has_value());
  CHECK(a->rms == b->rms);
  CHECK(a->covariance == b->covariance);
}

}  // namespace fit_inputs

TEST_CASE("a fit gives the same answer from a vector, an array, a span or a C array of points",
          "[world][fitting][inputs]") {
  std::mt19937 rng(Catch::rngSeed());
  const std::array<Vector3d, fit_inputs::kPoints> array3 = fit_inputs::arc(rng);
  const std::vector<Vector3d> vector3(array3.begin(), array3.end());
  std::vector<Vector3d> mutable3 = vector3;
  const std::span<Vector3d> span3(mutable3);  // a span of non-const points
  Vector3d c_array3[fit_inputs::kPoints];
  std::copy(array3.begin(), array3.end(), c_array3);
  std::array<Vector2d, fit_inputs::kPoints> array2;
  for (std::size_t k = 0; k < array2.size(); ++k) {
    array2[k] = array3[k].head<2>();
  }
  const std::vector<Vector2d> vector2(array2.begin(), array2.end());

  SECTION("lines, planes and circles") {
    const auto plane = fs::fit_plane(vector3);
    fit_inputs::check_same(plane, fs::fit_plane(array3));
    fit_inputs::check_same(plane, fs::fit_plane(span3));
    fit_inputs::check_same(plane, fs::fit_plane(c_array3));
    CHECK(plane->normal == fs::fit_plane(c_array3)->normal);
    fit_inputs::check_same(fs::fit_line(vector3), fs::fit_line(array3));
    fit_inputs::check_same(fs::fit_line(vector2), fs::fit_line(array2));
    const auto circle3 = fs::fit_circle(vector3);
    REQUIRE(circle3.has_value());
    CHECK(circle3->centre == fs::fit_circle(c_array3)->centre);
    CHECK(circle3->centre_covariance == fs::fit_circle(c_array3)->centre_covariance);
    const auto circle = fs::fit_circle(vector2, fs::CircleMethod::pratt);
    fit_inputs::check_same(circle, fs::fit_circle(array2, fs::CircleMethod::pratt));
    CHECK(circle->centre == fs::fit_circle(array2, fs::CircleMethod::pratt)->centre);
    // The method arrives: Pratt's centre is not the geometric one on noisy points.
    CHECK(circle->centre != fs::fit_circle(array2)->centre);
  }
  SECTION("weights and options arrive through the forwarding") {
    std::array<double, fit_inputs::kPoints> weights;
    weights.fill(1.0);
    weights[0] = 4.0;
    fs::FitOptions known;
    known.point_sd = 0.002;
    const auto weighted = fs::fit_plane(vector3, weights, known);
    fit_inputs::check_same(weighted, fs::fit_plane(array3, weights, known));
    CHECK(weighted->sigma == 0.002);  // the known noise, not an estimate
    CHECK(weighted->normal != fs::fit_plane(array3, {}, known)->normal);
    fit_inputs::check_same(
        fs::fit_line(array2, weights, known),
        fs::fit_line(vector2, std::vector<double>(weights.begin(), weights.end()), known));
  }
  SECTION("the circle with a prior and the vision frame") {
    fs::CirclePrior prior;
    prior.point = array2.front();
    prior.point_sd = 0.001;
    prior.direction = (Vector2d(0.4, 0.1) - prior.point).normalized();  // toward the centre
    prior.direction_sd = 0.05;
    const auto from_vector = fs::fit_circle_with_prior(vector2, prior);
    const auto from_array = fs::fit_circle_with_prior(array2, prior);
    REQUIRE(from_vector.has_value());
    REQUIRE(from_array.has_value());
    CHECK(from_vector->circle.centre == from_array->circle.centre);
    CHECK(from_vector->circle.radius == from_array->circle.radius);

    const auto frame_vector = fs::vision_frame(vector3.front(), vector3);
    const auto frame_array = fs::vision_frame(array3.front(), array3);
    REQUIRE(frame_vector.has_value());
    REQUIRE(frame_array.has_value());
    CHECK(frame_vector->T_world_workpiece.matrix() == frame_array->T_world_workpiece.matrix());
    CHECK(frame_vector->yaw_sd == frame_array->yaw_sd);
  }
  SECTION("polynomials take x and y as any ranges of doubles, mixed") {
    std::vector<double> x;
    std::array<double, fit_inputs::kPoints> y;
    for (std::size_t k = 0; k < fit_inputs::kPoints; ++k) {
      x.push_back(array3[k].x());
      y[k] = array3[k].y();
    }
    const std::vector<double> y_vector(y.begin(), y.end());
    const auto fixed = fs::fit_polynomial(x, y, 2);
    const auto same = fs::fit_polynomial(std::span<const double>(x), y_vector, 2);
    REQUIRE(fixed.has_value());
    REQUIRE(same.has_value());
    CHECK(fixed->coefficients == same->coefficients);
    CHECK(fixed->coefficients.size() == 3);  // the order arrives
    fs::PolynomialOptions options;
    options.max_order = 3;
    const auto escalated = fs::fit_polynomial_escalating(x, y, options);
    const auto escalated_vector = fs::fit_polynomial_escalating(x, y_vector, options);
    REQUIRE(escalated.has_value());
    REQUIRE(escalated_vector.has_value());
    CHECK(escalated->coefficients == escalated_vector->coefficients);
    CHECK(escalated->coefficients.size() <= 4);  // max_order arrives
  }
}
