/// \file
/// \brief `TaxelSkin`: a contact skin of taxels on the bodies of a chain, each measuring the
/// normal (pressing) force on it; models `ContactSkin`.
///
/// Model. Taxel i sits on body `taxel(i).body` at `position` with outward unit `normal` and
/// sensing `area`, all in the body frame. It reads the pressing force `-n . f` [N] of a contact
/// force `f` applied to the robot inside its disc (positive when the contact pushes the surface
/// inward). Covering rule: a contact at a body point is sensed by the nearest taxel on the same
/// body whose centre lies within the taxel's radius `sqrt(area / pi)` of the point (Euclidean
/// distance; ties go to the lower index); no taxel senses a point farther than that from every
/// taxel centre. Taxels should not overlap; where they do, the nearest one takes the contact.
///
/// Limits of the linear model: a real taxel cannot pull, so a force pointing outward gives a
/// negative prediction where the device reads zero, and a contact spread over several taxels is
/// modelled as a point on one. Weights of links and payload do not press on taxels: `internal()`
/// is zero (an object resting on the skin is a contact, not an internal source).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <string>

#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief A skin of `N` taxels on chain `ChainT`; models `ContactSkin`.
///
/// Invariants (checked by `make()`): every taxel is on a body in [0, dof+2], has a finite
/// position, a unit outward normal (normalised by `make`) and a finite area > 0; the range is
/// > 0 (+Inf: no saturation check). Measurement and contact map are fixed-size (`N x 1`,
/// `N x 3`) and live on the stack: keep `N` to a few thousand.
/// \tparam ChainT a `Chain<Robot>`
/// \tparam N      number of taxels, > 0
template <class ChainT, int N>
class TaxelSkin {
  static_assert(N > 0, "a skin has at least one taxel");

 public:
  /// Pressing force on each taxel [N] (positive inward).
  using Measurement = Eigen::Matrix<double, N, 1>;
  /// Number of taxels.
  static constexpr int size = N;
  /// Measurement with time stamp, sequence and status.
  using Sample = SensorSample<Measurement>;
  /// Map from a force [N, base axes] to the taxel readings (dimensionless).
  using ContactMap = Eigen::Matrix<double, N, 3>;
  /// The chain state read by the per-cycle members.
  using State = ChainState<ChainT>;

  /// \brief Builds a skin, checking and normalising its taxels.
  /// \param[in] taxels geometry of each taxel (body frame); normals are normalised here
  /// \param[in] range  pressing force at which a taxel's reading is flagged saturated [N], > 0
  /// \return the skin, or `invalid_argument` / `not_finite` naming the first bad taxel (0-based)
  static Expected<TaxelSkin> make(const std::array<Taxel, N>& taxels,
                                  double range = std::numeric_limits<double>::infinity()) {
    if (!(range > 0.0)) {
      return make_error(Errc::invalid_argument, "contact skin: range must be > 0 [N]");
    }
    TaxelSkin skin;
    skin.range_ = range;
    for (std::size_t i = 0; i < taxels.size(); ++i) {
      Taxel t = taxels[i];
      const std::string which = "contact skin: taxel " + std::to_string(i) + ": ";
      if (t.body < 0 || t.body > ChainT::tool) {
        return make_error(Errc::invalid_argument, which + "body " + std::to_string(t.body) +
                                                      " is not on the chain (0 .. " +
                                                      std::to_string(ChainT::tool) + ")");
      }
      if (!t.position.allFinite() || !t.normal.allFinite() || !std::isfinite(t.area)) {
        return make_error(Errc::not_finite, which + "position, normal or area holds NaN or Inf");
      }
      const double n = t.normal.norm();
      if (!(n > 1e-9)) {
        return make_error(Errc::invalid_argument, which + "normal has zero length");
      }
      if (!(t.area > 0.0)) {
        return make_error(Errc::invalid_argument, which + "area must be > 0 [m^2]");
      }
      t.normal /= n;
      skin.taxels_[i] = t;
      skin.radius_[i] = std::sqrt(t.area / std::numbers::pi);
    }
    return skin;
  }

  /// \brief Taxel `i` (0-based, `0 <= i < N`; others give taxel 0).
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] const Taxel& taxel(int i) const noexcept {
    return taxels_[(i >= 0 && i < N) ? static_cast<std::size_t>(i) : 0U];
  }

  /// \brief Radius of taxel `i`'s disc, `sqrt(area / pi)` [m] (0-based; others give taxel 0's).
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] double radius(int i) const noexcept {
    return radius_[(i >= 0 && i < N) ? static_cast<std::size_t>(i) : 0U];
  }

  /// \brief Saturation range [N].
  [[nodiscard]] double range() const noexcept { return range_; }

  /// \brief The taxel that senses a contact at a body point: the nearest taxel on `body` whose
  /// centre is within its radius of the point (ties: lower index).
  /// \param[in] body   body index
  /// \param[in] p_body the point, in that body's frame [m]
  /// \return taxel index, or -1 when no taxel covers the point (or it is not finite)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] int covering_taxel(int body, const Vector3& p_body) const noexcept {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < taxels_.size(); ++i) {
      if (taxels_[i].body != body) {
        continue;
      }
      const double d = (p_body - taxels_[i].position).norm();
      if (d <= radius_[i] && d < best_d) {
        best = static_cast<int>(i);
        best_d = d;
      }
    }
    return best;
  }

  /// \brief Internal sources press on no taxel: zero.
  /// \param[in] state   chain state of this cycle
  /// \param[in] payload not used for the value (a payload is held at the tool, not on the
  ///                    skin), but checked like every policy's
  /// \return zero [N]; all NaN (fail-safe, as every policy) when `!state.valid()` or the
  ///         payload's mass or CoG is NaN/Inf
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Measurement internal(const State& state, const Payload& payload) const noexcept {
    if (!state.valid() || !std::isfinite(payload.mass) || !payload.cog_tool.allFinite()) {
      return Measurement::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return Measurement::Zero();
  }

  /// \brief Map from a force at a body point to the taxel readings: row `covering_taxel(body,
  /// p_body)` is `-n_base^T` (the outward normal in base axes, negated: pressing is positive),
  /// every other row zero; all zero when no taxel covers the point.
  /// \param[in] state  chain state of this cycle
  /// \param[in] body   body the point is fixed to
  /// \param[in] p_body the point, in that body's frame [m]
  /// \return the N x 3 map; all NaN (fail-safe) when `!state.valid()` or `p_body` holds
  ///         NaN/Inf (a zero map would read as "no taxel there")
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] ContactMap contact_map(const State& state,
                                       int body,
                                       const Vector3& p_body) const noexcept {
    if (!state.valid() || !p_body.allFinite()) {
      return ContactMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    ContactMap M = ContactMap::Zero();
    const int i = covering_taxel(body, p_body);
    if (i >= 0) {
      const Taxel& t = taxels_[static_cast<std::size_t>(i)];
      M.row(i) = -(state.T_base_body(t.body).linear() * t.normal).transpose();
    }
    return M;
  }

  /// \brief Flags a sample: keeps the transport's flags, adds `not_finite` (a reading or the
  /// time stamp is NaN/Inf) and `saturated` (|reading| >= range); `component` is the first bad
  /// taxel.
  /// \param[in] sample the sample to check
  /// \return its status
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] HealthFlags check(const Sample& sample) const noexcept {
    HealthFlags s = sample.status;
    if (!std::isfinite(sample.stamp)) {
      s.set(HealthFlag::not_finite);
    }
    for (Eigen::Index i = 0; i < N; ++i) {
      const double v = sample.value(i);
      if (!std::isfinite(v)) {
        s.set(HealthFlag::not_finite, static_cast<int>(i));
      } else if (std::abs(v) >= range_) {
        s.set(HealthFlag::saturated, static_cast<int>(i));
      }
    }
    return s;
  }

 private:
  TaxelSkin() = default;

  std::array<Taxel, N> taxels_{};
  std::array<double, N> radius_{};
  double range_ = std::numeric_limits<double>::infinity();
};

}  // namespace forcesense
