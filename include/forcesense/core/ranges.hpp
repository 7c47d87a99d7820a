/// \file
/// \brief `ContiguousRangeOf<R, T>`: the input data of setup functions (fits, calibration) as
/// any contiguous range, viewed as a `std::span<const T>`.
#pragma once

#include <concepts>
#include <span>

#include <forcesense/config.hpp>

namespace forcesense {

/// \brief A range that `std::span<const T>` can view: `std::vector<T>`, `std::array<T, N>`,
/// `std::span<T>` or `std::span<const T>`, a C array of `T`.
///
/// Setup functions take their data as such a range and forward every range type to the one
/// instantiation that takes `std::span<const T>` itself: that one holds the algorithm, so a
/// translation unit compiles it at most once, and it is the one that the compiled library
/// `forcesense::setup` provides (`FORCESENSE_SETUP_INSTANCE`, config.hpp).
template <class R, class T>
concept ContiguousRangeOf = std::constructible_from < std::span<const T>,
const R& > ;

}  // namespace forcesense
