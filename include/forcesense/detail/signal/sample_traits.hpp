/// \file
/// \brief The arithmetic the filters need from a sample type, one specialisation per kind of
/// sample (double, fixed-size Eigen matrix of double, Wrench), so that each filter is written
/// once for all of them.
#pragma once

#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>

#include <Eigen/Core>

#include <forcesense/config.hpp>
#include <forcesense/core/spatial.hpp>

namespace forcesense::detail {

/// Element-wise arithmetic on a sample: `zero`, `add`, `sub`, `scale` by a double, `all_finite`,
/// `abs` (per component), `all_at_most(a, b)` (true when every component of `a` is <= the same
/// component of `b`, so false when one is NaN), and component access (`dim` components, read with
/// `get`, written with `set`) for the component-wise median. Undefined for types that are not
/// samples.
template <class T>
struct SampleTraits;

template <>
struct SampleTraits<double> {
  static constexpr std::size_t dim = 1;

  static double zero() noexcept { return 0.0; }

  static double add(double a, double b) noexcept { return a + b; }

  static double sub(double a, double b) noexcept { return a - b; }

  static double scale(double a, double s) noexcept { return a * s; }

  static bool all_finite(double a) noexcept { return std::isfinite(a); }

  static double abs(double a) noexcept { return std::fabs(a); }

  static bool all_at_most(double a, double b) noexcept { return a <= b; }

  static double get(double a, std::size_t /*i*/) noexcept { return a; }

  static void set(double& a, std::size_t /*i*/, double v) noexcept { a = v; }
};

// Fixed-size matrices only: a dynamic size would allocate.
template <int Rows, int Cols, int Options, int MaxRows, int MaxCols>
  requires(Rows != Eigen::Dynamic && Cols != Eigen::Dynamic)

struct SampleTraits<Eigen::Matrix<double, Rows, Cols, Options, MaxRows, MaxCols>> {
  using Type = Eigen::Matrix<double, Rows, Cols, Options, MaxRows, MaxCols>;
  static constexpr std::size_t dim =
      static_cast<std::size_t>(Rows) * static_cast<std::size_t>(Cols);

  static Type zero() noexcept { return Type::Zero(); }

  static Type add(const Type& a, const Type& b) noexcept { return a + b; }

  static Type sub(const Type& a, const Type& b) noexcept { return a - b; }

  static Type scale(const Type& a, double s) noexcept { return a * s; }

  static bool all_finite(const Type& a) noexcept { return a.allFinite(); }

  static Type abs(const Type& a) noexcept { return a.cwiseAbs(); }

  static bool all_at_most(const Type& a, const Type& b) noexcept {
    return (a.array() <= b.array()).all();
  }

  static double get(const Type& a, std::size_t i) noexcept {
    return a.coeff(static_cast<Eigen::Index>(i));
  }

  static void set(Type& a, std::size_t i, double v) noexcept {
    a.coeffRef(static_cast<Eigen::Index>(i)) = v;
  }
};

// Components 0..2 are the force, 3..5 the torque.
template <>
struct SampleTraits<Wrench> {
  static constexpr std::size_t dim = 6;

  static Wrench zero() noexcept { return Wrench::Zero(); }

  static Wrench add(const Wrench& a, const Wrench& b) noexcept { return a + b; }

  static Wrench sub(const Wrench& a, const Wrench& b) noexcept { return a - b; }

  static Wrench scale(const Wrench& a, double s) noexcept { return a * s; }

  static bool all_finite(const Wrench& a) noexcept { return a.all_finite(); }

  static Wrench abs(const Wrench& a) noexcept {
    return Wrench{a.force.cwiseAbs(), a.torque.cwiseAbs()};
  }

  static bool all_at_most(const Wrench& a, const Wrench& b) noexcept {
    return (a.force.array() <= b.force.array()).all() &&
           (a.torque.array() <= b.torque.array()).all();
  }

  static double get(const Wrench& a, std::size_t i) noexcept {
    return i < 3 ? a.force.coeff(static_cast<Eigen::Index>(i))
                 : a.torque.coeff(static_cast<Eigen::Index>(i - 3));
  }

  static void set(Wrench& a, std::size_t i, double v) noexcept {
    if (i < 3) {
      a.force.coeffRef(static_cast<Eigen::Index>(i)) = v;
    } else {
      a.torque.coeffRef(static_cast<Eigen::Index>(i - 3)) = v;
    }
  }
};

/// A type the filters accept: `SampleTraits<T>` is defined and every operation is noexcept.
template <class T>
concept FilterSample = std::copyable<T> && requires(const T& a, T& m, double s, std::size_t i) {
  { SampleTraits<T>::dim } -> std::convertible_to<std::size_t>;
  { SampleTraits<T>::zero() } -> std::same_as<T>;
  { SampleTraits<T>::add(a, a) } -> std::same_as<T>;
  { SampleTraits<T>::sub(a, a) } -> std::same_as<T>;
  { SampleTraits<T>::scale(a, s) } -> std::same_as<T>;
  { SampleTraits<T>::all_finite(a) } -> std::same_as<bool>;
  { SampleTraits<T>::abs(a) } -> std::same_as<T>;
  { SampleTraits<T>::all_at_most(a, a) } -> std::same_as<bool>;
  { SampleTraits<T>::get(a, i) } -> std::same_as<double>;
  SampleTraits<T>::set(m, i, s);
  requires noexcept(SampleTraits<T>::zero());
  requires noexcept(SampleTraits<T>::add(a, a));
  requires noexcept(SampleTraits<T>::sub(a, a));
  requires noexcept(SampleTraits<T>::scale(a, s));
  requires noexcept(SampleTraits<T>::all_finite(a));
  requires noexcept(SampleTraits<T>::abs(a));
  requires noexcept(SampleTraits<T>::all_at_most(a, a));
  requires noexcept(SampleTraits<T>::get(a, i));
  requires noexcept(SampleTraits<T>::set(m, i, s));
};

/// An all-NaN sample: what a per-cycle output holds when it cannot be trusted.
template <FilterSample T>
T nan_sample() noexcept {
  return SampleTraits<T>::scale(SampleTraits<T>::zero(), std::numeric_limits<double>::quiet_NaN());
}

}  // namespace forcesense::detail
