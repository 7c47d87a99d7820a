// The fits are compiled once for all tests, in compiled_fits.cpp (explicit instantiation), and
// every test file that includes this header links to that copy instead of compiling its own.
// fit_circle alone costs about a minute of GCC -O2 -g time per translation unit (Eigen's SVD,
// eigen-solver and QR); a user project with several callers can do the same.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include <forcesense/sensors/calibration.hpp>
#include <forcesense/world/fitting.hpp>
#include <forcesense/world/frames.hpp>

#define FORCESENSE_TEST_FITS(EXTERN)                                                               \
  EXTERN template Expected<Line2Fit> fit_line<>(std::span<const Eigen::Vector2d>,                  \
                                                std::span<const double>, const FitOptions&);       \
  EXTERN template Expected<Line3Fit> fit_line<>(std::span<const Eigen::Vector3d>,                  \
                                                std::span<const double>, const FitOptions&);       \
  EXTERN template Expected<PlaneFit> fit_plane<>(std::span<const Eigen::Vector3d>,                 \
                                                 std::span<const double>, const FitOptions&);      \
  EXTERN template Expected<CircleFit> fit_circle<>(std::span<const Eigen::Vector2d>, CircleMethod, \
                                                   const CircleFitOptions&);                       \
  EXTERN template Expected<Circle3Fit> fit_circle<>(std::span<const Eigen::Vector3d>,              \
                                                    CircleMethod, const CircleFitOptions&);        \
  EXTERN template Expected<PriorCircleFit> fit_circle_with_prior<>(                                \
      std::span<const Eigen::Vector2d>, const CirclePrior&, const CircleFitOptions&);              \
  EXTERN template Expected<PolynomialFit> fit_polynomial<>(std::span<const double>,                \
                                                           std::span<const double>, int);          \
  EXTERN template Expected<PolynomialFit> fit_polynomial_escalating<>(                             \
      std::span<const double>, std::span<const double>, const PolynomialOptions&);                 \
  EXTERN template Expected<VisionFrame> vision_frame<>(const Vector3&, std::span<const Vector3>,   \
                                                       const VisionFrameOptions&);                 \
  EXTERN template Expected<SixAxisFit> fit_six_axis<>(const std::vector<SixAxisLoadSample>&,       \
                                                      const SixAxisFitOptions&);                   \
  EXTERN template Expected<SixAxisFit> fit_six_axis_per_axis<>(                                    \
      const std::vector<SixAxisLoadSample>&, const SixAxisFitOptions&);

namespace forcesense {
FORCESENSE_TEST_FITS(extern)
}  // namespace forcesense
