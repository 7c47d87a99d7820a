/// \file
/// \brief Build guards and the few macros of forcesense, reached by every header: the refusal of
/// `-ffast-math`, `FORCESENSE_ASSERT`, forced inlining of chain kernels, and the switch between
/// header-only and compiled setup code.
///
/// Setup code (fits, calibration) is header-only by default: its functions are templates over the
/// range that holds their data (core/ranges.hpp), compiled only in the translation units that call
/// them. A project that calls them from many translation units can link the compiled library
/// `forcesense::setup` as well, which defines `FORCESENSE_COMPILED_SETUP` for its users: the
/// headers then declare their instantiations `extern` and the library holds the one compiled copy
/// (Pinocchio's explicit-instantiation pattern; fmt's `FMT_HEADER_ONLY` switch). Per-cycle code is
/// always header-only.
#pragma once

#include <cstdio>
#include <cstdlib>

// The fail-safe rules (NaN/Inf in, sensor_fault out) are built on std::isfinite, which
// -ffast-math and -ffinite-math-only allow the compiler to fold to "true"; the compensated sums
// of the filters also rely on IEEE evaluation order, which -ffast-math reassociates.
#if defined(__FAST_MATH__)
#error \
    "forcesense must not be built with -ffast-math: it removes the NaN/Inf checks the fail-safe rules rely on"
#endif
#if defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__
#error \
    "forcesense must not be built with -ffinite-math-only: it removes the NaN/Inf checks the fail-safe rules rely on"
#endif

/// \brief Precondition check that stays on in release builds; prints the place and aborts.
/// Used only for programming errors (such as reading the value of an empty `Expected`), never
/// for bad data, which is reported through return values.
#define FORCESENSE_ASSERT(cond, msg)                                                        \
  do {                                                                                      \
    if (!(cond)) {                                                                          \
      std::fprintf(stderr, "forcesense: %s:%d: %s (%s)\n", __FILE__, __LINE__, msg, #cond); \
      std::abort();                                                                         \
    }                                                                                       \
  } while (false)

/// Forces inlining of the per-link steps: GCC's early inliner otherwise leaves the unrolled
/// lambdas as calls in larger callers, which costs a factor of two on a 7-joint update.
#if defined(__GNUC__) || defined(__clang__)
#define FORCESENSE_DETAIL_INLINE __attribute__((always_inline))
#else
#define FORCESENSE_DETAIL_INLINE
#endif

/// \brief 1 when the setup templates are compiled in the translation units that call them (the
/// default), 0 when their instantiations for `std::span` come from `forcesense::setup`.
#if defined(FORCESENSE_COMPILED_SETUP) && !defined(FORCESENSE_BUILDING_SETUP)
#define FORCESENSE_SETUP_HEADER_ONLY 0
#else
#define FORCESENSE_SETUP_HEADER_ONLY 1
#endif

/// \brief Names one instantiation of a setup function template (the one that takes
/// `std::span<const T>`, see core/ranges.hpp), written after its definition. In the build of
/// `forcesense::setup` it is an explicit instantiation definition, compiled there once; for the
/// library's users an explicit instantiation declaration (`extern template`), so their
/// translation units link to that copy instead of compiling their own; header-only, nothing.
#if defined(FORCESENSE_BUILDING_SETUP)
#define FORCESENSE_SETUP_INSTANCE(...) template __VA_ARGS__;
#elif defined(FORCESENSE_COMPILED_SETUP)
#define FORCESENSE_SETUP_INSTANCE(...) extern template __VA_ARGS__;
#else
#define FORCESENSE_SETUP_INSTANCE(...)
#endif
