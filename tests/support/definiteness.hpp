// Definiteness checks for tests: a Cholesky factorisation instead of an eigen-solver gives the
// same verdict at a fraction of the compile time (an eigen-solver costs GCC ~15 s per size).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace forcesense::test {

/// True when every eigenvalue of the symmetric part of the square matrix M exceeds `floor`:
/// the Cholesky factor of sym(M) - floor I exists. `floor` 0 asks for positive definiteness.
template <class Derived>
bool eigenvalues_above(const Eigen::MatrixBase<Derived>& M, double floor) {
  using Mat = typename Derived::PlainObject;
  const Mat shifted = 0.5 * (M + M.transpose()) - floor * Mat::Identity(M.rows(), M.cols());
  return Eigen::LLT<Mat>(shifted).info() == Eigen::Success;
}

}  // namespace forcesense::test
