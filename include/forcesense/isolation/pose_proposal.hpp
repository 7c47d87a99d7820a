/// \file
/// \brief Poses for payload identification (isolation/payload.hpp): `propose_poses`, a D-optimal
/// choice among candidate joint configurations, and `random_poses`, candidates drawn inside the
/// chain's joint limits. Setup code (allocates, returns `Expected`).
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <forcesense/chain/state.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/least_squares.hpp>
#include <forcesense/isolation/payload.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Options of `propose_poses`.
struct PoseProposalOptions {
  /// Bias estimated with the payload (as `PayloadOptions::estimate_bias`).
  int estimate_bias = -1;
  /// Search every subset when there are at most this many (the result is then the optimum).
  long exhaustive_limit = 20000;
  /// Otherwise: passes of the exchange step (each tries every swap once) ...
  int exchange_passes = 20;
  /// ... from a greedy start and this many random starts; the best local optimum is kept.
  int restarts = 8;
  /// Seed of the random starts (fixed: the proposal is reproducible).
  unsigned seed = 20261215U;
};

/// \brief Chosen poses and the information they carry.
struct PoseProposal {
  std::vector<std::size_t> indices;  ///< into the candidates, in the order chosen
  double log_det = 0.0;              ///< log det of the information matrix (unit noise)
  double condition = 0.0;            ///< condition number of the column-scaled regressor
};

/// \brief Chooses `count` of the candidate joint configurations that maximise the information
/// about the payload (and bias) parameters: D-optimal (maximum det of the information matrix
/// `sum_k A_k^T A_k`, A_k the pose's regressor rows of `identify_payload`).
///
/// Why D-optimal: its choice does not change when the parameters are rescaled or recombined
/// (kilograms against newton biases, a CoG against its first moment), so no unit weighting has
/// to be invented; E-optimality (largest smallest eigenvalue) depends on those scalings. It
/// minimises the volume of the confidence ellipsoid of all parameters together. Row weights are
/// one (noise unknown before measuring): they scale the force rows against the torque rows of a
/// six-axis sensor, which matters only through the coupling of the mass into the torque rows.
/// Method: every subset when there are at most `options.exhaustive_limit` (the optimum);
/// otherwise Fedorov exchange (swap a chosen pose for an unchosen one while the determinant
/// grows) from a greedy start and from `options.restarts` random starts, keeping the best local
/// optimum (not guaranteed global).
/// Refuses: `invalid_argument` (count < 3 or more than the candidates), `not_finite` (a
/// candidate is not finite), `degenerate` (the best set still does not excite the parameters).
/// \param[in] sensor     the sensor policy
/// \param[in] chain      the chain (mount and tool) the poses are for
/// \param[in] candidates joint configurations to choose from (a grid or random set within limits)
/// \param[in] count      poses wanted, >= 3
/// \param[in] options    bias estimation, exchange passes
/// \return the chosen indices, their log det and condition number
/// \note Setup code: allocates.
template <class S, class ChainT>

  requires ForceSensor<S, ChainState<ChainT>> Expected<PoseProposal> propose_poses(
      const S& sensor,
      const ChainT& chain,
      std::span<const typename ChainT::JointVector> candidates,
      int count,
      const PoseProposalOptions& options = {}) {
    using State = ChainState<ChainT>;
    constexpr Eigen::Index n = S::size;
    const auto N = candidates.size();
    if (count < 3 || static_cast<std::size_t>(count) > N) {
      return make_error(Errc::invalid_argument, "propose_poses: asked for " +
                                                    std::to_string(count) + " poses out of " +
                                                    std::to_string(N) +
                                                    " candidates; ask for 3 or more, at most the "
                                                    "number of candidates");
    }
    const bool with_bias = detail::payload_bias_default<S, State>(options.estimate_bias);
    const Eigen::Index p = 4 + (with_bias ? n : 0);
    std::vector<Eigen::MatrixXd> rows(N);
    std::vector<Eigen::MatrixXd> info(N);
    State state(chain);
    Eigen::VectorXd col_norm2 = Eigen::VectorXd::Zero(p);
    for (std::size_t c = 0; c < N; ++c) {
      if (!state.update(candidates[c])) {
        return make_error(Errc::not_finite,
                          "propose_poses: candidate " + std::to_string(c) + " is not finite");
      }
      rows[c] = Eigen::MatrixXd::Zero(n, p);
      typename S::Measurement base;
      detail::payload_rows(sensor, state, with_bias, 0, rows[c], base);
      info[c] = rows[c].transpose() * rows[c];
      col_norm2 += info[c].diagonal();
    }
    // Parameter scaling for the numerics only (D-optimality does not depend on it).
    Eigen::VectorXd scale(p);
    for (Eigen::Index j = 0; j < p; ++j) {
      scale(j) = col_norm2(j) > 0.0 ? 1.0 / std::sqrt(col_norm2(j)) : 1.0;
    }
    for (auto& F : info) {
      F = scale.asDiagonal() * F * scale.asDiagonal();
    }
    // A small ridge lets the greedy start compare sets that are still singular.
    const double ridge = 1e-9;
    const auto log_det = [&](const Eigen::MatrixXd& F) {
      const Eigen::LLT<Eigen::MatrixXd> llt(F + ridge * Eigen::MatrixXd::Identity(p, p));
      if (llt.info() != Eigen::Success) {
        return -std::numeric_limits<double>::infinity();
      }
      return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
    };
    const auto K = static_cast<std::size_t>(count);
    std::vector<std::size_t> pick;
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(p, p);
    double current = -std::numeric_limits<double>::infinity();
    // Exhaustive search when the subsets are few enough; the result is then the optimum.
    double subsets = 1.0;
    for (std::size_t k = 0; k < K; ++k) {
      subsets *= static_cast<double>(N - k) / static_cast<double>(k + 1);
    }
    if (subsets <= static_cast<double>(options.exhaustive_limit)) {
      std::vector<std::size_t> idx(K);
      for (std::size_t k = 0; k < K; ++k) {
        idx[k] = k;
      }
      while (true) {
        Eigen::MatrixXd G = Eigen::MatrixXd::Zero(p, p);
        for (const auto i : idx) {
          G += info[i];
        }
        const double v = log_det(G);
        if (v > current) {
          current = v;
          pick = idx;
          F = G;
        }
        // Next combination in lexicographic order.
        std::size_t k = K;
        while (k > 0 && idx[k - 1] == N - K + k - 1) {
          --k;
        }
        if (k == 0) {
          break;
        }
        ++idx[k - 1];
        for (std::size_t j = k; j < K; ++j) {
          idx[j] = idx[j - 1] + 1;
        }
      }
    } else {
      // Fedorov exchange: swap a chosen pose for an unchosen one while the determinant grows.
      const auto exchange = [&](std::vector<std::size_t>& set, Eigen::MatrixXd& G, double& value) {
        std::vector<char> in(N, 0);
        for (const auto i : set) {
          in[i] = 1;
        }
        for (int pass = 0; pass < options.exchange_passes; ++pass) {
          bool improved = false;
          for (auto& slot : set) {
            const Eigen::MatrixXd without = G - info[slot];
            std::size_t best_c = slot;
            double best = value;
            for (std::size_t c = 0; c < N; ++c) {
              if (in[c] != 0) {
                continue;
              }
              const double v = log_det(without + info[c]);
              if (v > best + 1e-12 * std::abs(best)) {
                best = v;
                best_c = c;
              }
            }
            if (best_c != slot) {
              in[slot] = 0;
              in[best_c] = 1;
              G = without + info[best_c];
              slot = best_c;
              value = best;
              improved = true;
            }
          }
          if (!improved) {
            break;
          }
        }
      };
      // Greedy start, then restarts from random subsets (fixed seed): keep the best local optimum.
      std::mt19937 rng(options.seed);
      for (int start = 0; start <= options.restarts; ++start) {
        std::vector<std::size_t> set;
        Eigen::MatrixXd G = Eigen::MatrixXd::Zero(p, p);
        std::vector<char> in(N, 0);
        for (std::size_t k = 0; k < K; ++k) {
          std::size_t c_pick = N;
          if (start == 0) {
            double best = -std::numeric_limits<double>::infinity();
            for (std::size_t c = 0; c < N; ++c) {
              if (in[c] != 0) {
                continue;
              }
              const double v = log_det(G + info[c]);
              if (v > best || c_pick == N) {
                best = v;
                c_pick = c;
              }
            }
          } else {
            do {
              c_pick = std::uniform_int_distribution<std::size_t>(0, N - 1)(rng);
            } while (in[c_pick] != 0);
          }
          in[c_pick] = 1;
          set.push_back(c_pick);
          G += info[c_pick];
        }
        double value = log_det(G);
        exchange(set, G, value);
        if (value > current) {
          current = value;
          pick = set;
          F = G;
        }
      }
    }
    Eigen::MatrixXd A(static_cast<Eigen::Index>(pick.size()) * n, p);
    for (std::size_t k = 0; k < pick.size(); ++k) {
      A.middleRows(static_cast<Eigen::Index>(k) * n, n) = rows[pick[k]];
    }
    const auto ls =
        detail::least_squares(A, Eigen::VectorXd::Zero(A.rows()), Eigen::VectorXd::Ones(A.rows()));
    if (!(ls.condition < 1e8)) {
      return make_error(Errc::degenerate,
                        "propose_poses: no set of " + std::to_string(count) +
                            " candidates excites the parameters (" +
                            detail::payload_weakest<S, State>(ls.weakest) +
                            " cannot be told apart); give candidates that turn the tool relative "
                            "to gravity");
    }
    PoseProposal out;
    out.indices = pick;
    // Undo the numerical scaling: log det F_unscaled = log det F_scaled - 2 sum log scale.
    out.log_det = log_det(F) - 2.0 * scale.array().log().sum();
    out.condition = ls.condition;
    return out;
  }

/// \brief `count` joint configurations drawn uniformly inside the chain's joint limits, each
/// shrunk by `margin` from both ends: candidates for `propose_poses`. A joint without position
/// limits (a non-finite limit, as a URDF continuous joint has) is drawn from one turn, [-pi, pi].
/// \param[in] count  configurations wanted
/// \param[in] seed   seed of the generator (fixed seed: reproducible)
/// \param[in] margin distance kept from each limit [rad or m], >= 0
/// \return the configurations
/// \note Setup code: allocates.
template <class ChainT>
std::vector<typename ChainT::JointVector> random_configurations(std::size_t count,
                                                                unsigned seed,
                                                                double margin = 0.0) {
  std::mt19937 rng(seed);
  std::vector<typename ChainT::JointVector> out(count);
  for (auto& q : out) {
    for (int i = 0; i < ChainT::dof; ++i) {
      const auto& lim = ChainT::RobotType::limits[static_cast<std::size_t>(i)];
      const double lower = std::isfinite(lim.lower) ? lim.lower : -std::numbers::pi;
      const double upper = std::isfinite(lim.upper) ? lim.upper : std::numbers::pi;
      double lo = lower + margin;
      double hi = upper - margin;
      if (!(hi > lo)) {
        lo = hi = 0.5 * (lower + upper);
      }
      q(i) = std::uniform_real_distribution<double>(lo, std::nextafter(hi, hi + 1.0))(rng);
    }
  }
  return out;
}

}  // namespace forcesense
