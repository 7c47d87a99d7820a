// Monte Carlo sizes per build. Optimised builds run a test's full count. Slow builds run a
// reduced one: sanitizers, and Debug (no optimisation), where the code runs about 10x slower.
// The slow builds exist to catch memory, UB and logic errors, not to refine statistics; each
// test's bounds hold at both counts (its comment says why).
#pragma once

namespace forcesense::test {

#if defined(FORCESENSE_SANITIZED) || !defined(__OPTIMIZE__)
inline constexpr bool slow_build = true;  ///< sanitizers, or no optimisation
#else
inline constexpr bool slow_build = false;  ///< optimised, no sanitizers
#endif

/// \brief `full` in an optimised build, `reduced` in a slow one (`slow_build`).
template <class T>
constexpr T trials(T full, T reduced) noexcept {
  return slow_build ? reduced : full;
}

}  // namespace forcesense::test
