// Constants the test files share. They are declared here once so that a unity build of a test
// area (FORCESENSE_UNITY_TESTS), which puts several test files into one translation unit, sees a
// single definition; a test file brings the ones it uses in with a using-declaration.
#pragma once

#include <limits>
#include <numbers>

namespace forcesense::test {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();  ///< a quiet NaN
inline constexpr double inf = std::numeric_limits<double>::infinity();    ///< +infinity
inline constexpr double deg = std::numbers::pi / 180.0;                   ///< one degree [rad]

}  // namespace forcesense::test
