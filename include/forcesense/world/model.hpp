/// \file
/// \brief `WorldModel`: named geometric features (world/features.hpp) with covariance, provenance
/// and time, and the fusion of a vision prior with touch measurements in information form. The
/// fits become features through world/fit_features.hpp.
///
/// Fusion (the information filter's measurement update, Thrun, Burgard and Fox, Probabilistic
/// Robotics, 2005, section 3.5, done in a local chart as in Solà, Deray and Atchuthan, "A micro
/// Lie theory for state estimation in robotics", 2018): the measurement is expressed in the
/// estimate's chart, z = x_meas ⊟ x_est (so x_est ⊞ z = x_meas), with its covariance carried over
/// by the chart Jacobian J, R = J Σ_meas Jᵀ. The informations add, `Y = Σ_est⁻¹ + R⁻¹`, `y = R⁻¹ z`
/// (the estimate sits at the chart's origin), the step is `δ = Y⁻¹ y`, the new value `x_est ⊞ δ`,
/// and the new covariance `Y⁻¹` re-expressed in the new value's chart. For points and curves this
/// is exact; for the others it is one Gauss-Newton step, accurate while the two inputs differ by a
/// few degrees (measurements more than 60 degrees apart in direction are refused as
/// `incompatible`). Chart Jacobians are central differences over fixed-size matrices (no
/// allocation).
///
/// Gate and independence: the measurement update above assumes that the measurement is
/// consistent with the estimate and independent of everything fused before. `fuse` therefore
/// (1) refuses an innovation whose NIS `zᵀ (Σ_est + R)⁻¹ z` exceeds the χ² quantile of the
/// feature's dimension at `WorldModel::gate_probability()` (default 0.997, the 3-sigma rate: a
/// right measurement is refused 3 times in 1000) as `rejected_inconsistent`, unless the caller
/// sets `FuseOptions::force`; and (2) refuses as `rejected_duplicate` a measurement that was
/// already fused: one with the id (`FuseOptions::id`), or without an id the source and time stamp,
/// of one of the last `FeatureRecord::history_length` measurements of that feature (the prior
/// from `add` included), one bit-identical to such a measurement, or one equal to the current
/// estimate itself (value and covariance). Fusing evidence twice, or a prior into itself, would
/// shrink the covariance without any new information. Measurements must be independent of each
/// other and of the prior: the model cannot detect a measurement derived from an earlier one
/// (e.g. the same touches refitted), so do not fuse those.
///
/// Set-up (constructing the model, `add`, `set_gate_probability`) may allocate and returns
/// `Status`. `fuse` and `replace` on an existing feature are per-cycle: noexcept, no allocation,
/// result code.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/core/spatial.hpp>
#include <forcesense/core/statistics.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/detail/core/format.hpp>
#include <forcesense/world/features.hpp>

namespace forcesense {

/// \brief A feature name of at most 31 characters, stored in place (never allocates).
class FeatureName {
 public:
  static constexpr std::size_t max_length = 31;  ///< longest accepted name

  /// \brief The empty name.
  constexpr FeatureName() = default;

  /// \brief From a string literal, checked at compile time.
  template <std::size_t N>
  consteval FeatureName(const char (&s)[N]) {  // NOLINT(google-explicit-constructor)
    static_assert(N >= 2 && N - 1 <= max_length, "a feature name has 1 to 31 characters");
    for (std::size_t i = 0; i + 1 < N; ++i) {
      chars_[i] = s[i];
    }
    size_ = static_cast<std::uint8_t>(N - 1);
  }

  /// \brief From any string.
  /// \param[in] s the name
  /// \return the name, or `invalid_argument` when it is empty or longer than `max_length`
  static Expected<FeatureName> make(std::string_view s) {
    if (s.empty() || s.size() > max_length) {
      return make_error(Errc::invalid_argument, "feature name '" + std::string(s) + "' has " +
                                                    std::to_string(s.size()) +
                                                    " characters; use 1 to 31");
    }
    FeatureName n;
    for (std::size_t i = 0; i < s.size(); ++i) {
      n.chars_[i] = s[i];
    }
    n.size_ = static_cast<std::uint8_t>(s.size());
    return n;
  }

  /// \brief The name's characters.
  [[nodiscard]] constexpr std::string_view view() const noexcept { return {chars_.data(), size_}; }

 private:
  std::array<char, max_length + 1> chars_{};
  std::uint8_t size_ = 0;
};

/// \brief The provenance of one fused measurement, kept to refuse fusing it twice.
struct MeasurementTag {
  Source source = Source::operator_input;  ///< where it came from
  double time = 0.0;                       ///< its time stamp [s]
  std::uint64_t id = 0;                    ///< its id (`FuseOptions::id`), 0 when none
  std::uint64_t fingerprint = 0;           ///< hash of its value and covariance as given
};

/// \brief A named feature with its provenance.
struct FeatureRecord {
  /// Number of recent measurements remembered per feature for duplicate detection.
  static constexpr std::size_t history_length = 16;

  FeatureName name;                        ///< unique within the model
  Feature feature;                         ///< value and covariance
  Source source = Source::operator_input;  ///< source of the most recent measurement
  std::uint8_t sources = 0;                ///< bitwise OR of every `Source` that contributed
  double time = 0.0;                       ///< time stamp of the most recent measurement [s]
  int measurements = 0;                    ///< measurements fused so far (1 after `add`)
  /// Tags of the last `history_length` measurements (ring buffer; `history_size` valid).
  std::array<MeasurementTag, history_length> history{};
  std::size_t history_size = 0;  ///< number of valid entries in `history`
  std::size_t history_next = 0;  ///< where the next tag is written

  /// \brief Remembers a fused measurement.
  /// \param[in] tag its provenance
  void remember(const MeasurementTag& tag) noexcept {
    history[history_next] = tag;
    history_next = (history_next + 1) % history_length;
    history_size = history_size < history_length ? history_size + 1 : history_length;
  }

  /// \brief True when `tag` names a measurement remembered: the same non-zero id, or (without
  /// an id) the same source and time stamp, or the same fingerprint.
  /// \param[in] tag the candidate's provenance
  [[nodiscard]] bool seen(const MeasurementTag& tag) const noexcept {
    for (std::size_t i = 0; i < history_size; ++i) {
      const MeasurementTag& h = history[i];
      const bool same_id = tag.id != 0 && h.id == tag.id;
      const bool same_stamp = tag.id == 0 && h.source == tag.source && h.time == tag.time;
      if (same_id || same_stamp || h.fingerprint == tag.fingerprint) {
        return true;
      }
    }
    return false;
  }

  /// \brief True when a measurement from `s` has contributed.
  [[nodiscard]] bool has_source(Source s) const noexcept {
    return (sources & static_cast<std::uint8_t>(s)) != 0;
  }

  /// \brief The feature's kind (the variant's alternatives are in `FeatureKind` order).
  [[nodiscard]] FeatureKind kind() const noexcept {
    return static_cast<FeatureKind>(feature.index());
  }
};

/// \brief Outcome of `WorldModel::fuse` / `replace`.
enum class FuseStatus : std::uint8_t {
  fused,           ///< done
  not_found,       ///< no feature of that name
  wrong_kind,      ///< the feature of that name has another kind
  invalid_value,   ///< NaN/Inf, zero direction, radius ≤ 0, or a non-rotation
  bad_covariance,  ///< a covariance (or the fused information) is not positive definite
  incompatible,    ///< directions more than 60 degrees apart, or curves of different order
  /// NIS above the χ² gate: the measurement contradicts the estimate (an outlier, a wrong
  /// association, or an optimistic covariance); not fused unless `FuseOptions::force`
  rejected_inconsistent,
  /// the same measurement (id, source and time stamp, identical values) was fused already, or it
  /// is the estimate itself; fusing it again would count the same evidence twice
  rejected_duplicate,
};

/// \brief Short name of a fuse status, for messages and logs.
constexpr std::string_view to_string(FuseStatus s) noexcept {
  switch (s) {
    case FuseStatus::fused:
      return "fused";
    case FuseStatus::not_found:
      return "not_found";
    case FuseStatus::wrong_kind:
      return "wrong_kind";
    case FuseStatus::invalid_value:
      return "invalid_value";
    case FuseStatus::bad_covariance:
      return "bad_covariance";
    case FuseStatus::incompatible:
      return "incompatible";
    case FuseStatus::rejected_inconsistent:
      return "rejected_inconsistent";
    case FuseStatus::rejected_duplicate:
      return "rejected_duplicate";
  }
  return "unknown";
}

/// \brief Options of one `WorldModel::fuse`.
struct FuseOptions {
  /// Fuse even when the NIS exceeds the gate (the caller insists the measurement is right and
  /// the covariances are honest); the result is `fused` with the NIS reported. Duplicates are
  /// still refused.
  bool force = false;
  /// Identifies the measurement (e.g. a touch's sequence number); 0 = none. With an id the
  /// duplicate check compares ids instead of source and time stamp.
  std::uint64_t id = 0;
};

/// \brief What `fuse` did: a status and the innovation's squared Mahalanobis distance.
struct FuseResult {
  FuseStatus status =
      FuseStatus::not_found;  ///< `fused` on success; the feature is unchanged otherwise
  /// `zᵀ (Σ_est + R)⁻¹ z`, χ²-distributed with `dof` degrees of freedom when both inputs are
  /// right; set when fused or `rejected_inconsistent`, 0 otherwise.
  double nis = 0.0;
  /// The χ² quantile `nis` was compared with (infinity when the gate is off); 0 when not reached.
  double gate = 0.0;

  /// \brief True when fused.
  [[nodiscard]] bool ok() const noexcept { return status == FuseStatus::fused; }
};

namespace detail {

// J = ∂ to.local(from.retract(offset + ε)) / ∂ε at ε = 0, by central differences.
template <class F>
typename F::Covariance chart_jacobian(const F& from,
                                      const F& to,
                                      const typename F::Tangent& offset) noexcept {
  constexpr double h = 1e-6;
  typename F::Covariance J;
  for (Eigen::Index i = 0; i < F::dof; ++i) {
    typename F::Tangent e = offset;
    e(i) += h;
    const typename F::Tangent plus = to.local(from.retract(e));
    e(i) -= 2.0 * h;
    J.col(i) = (plus - to.local(from.retract(e))) / (2.0 * h);
  }
  return J;
}

// Information-form fusion at the estimate's chart origin: prior (0, P), measurement (z, R).
// Writes the step and the fused covariance; false when a matrix is not positive definite.
template <class Vec, class Mat>
FuseStatus fuse_information(
    const Mat& P, const Mat& R, const Vec& z, Vec& delta, Mat& P_post, double& nis) noexcept {
  const Eigen::Index n = z.size();
  const Eigen::LLT<Mat> llt_p(P);
  const Eigen::LLT<Mat> llt_r(R);
  if (llt_p.info() != Eigen::Success || llt_r.info() != Eigen::Success) {
    return FuseStatus::bad_covariance;
  }
  const Mat I = Mat::Identity(n, n);
  const Mat Y_r = llt_r.solve(I);
  const Mat Y = llt_p.solve(I) + Y_r;
  const Eigen::LLT<Mat> llt_y(Y);
  if (llt_y.info() != Eigen::Success) {
    return FuseStatus::bad_covariance;
  }
  delta = llt_y.solve(Y_r * z);
  P_post = llt_y.solve(I);
  P_post = (0.5 * (P_post + P_post.transpose())).eval();
  const Eigen::LLT<Mat> llt_s(P + R);
  nis = z.dot(llt_s.solve(z));
  if (!delta.allFinite() || !P_post.allFinite() || !std::isfinite(nis)) {
    return FuseStatus::bad_covariance;
  }
  return FuseStatus::fused;
}

template <class F>
bool covariance_ok(const F& f) noexcept {
  using C = typename F::Covariance;
  if (!f.covariance.allFinite() ||
      !(f.covariance - f.covariance.transpose()).isZero(1e-9 * (1.0 + f.covariance.norm()))) {
    return false;
  }
  return Eigen::LLT<C>(f.covariance).info() == Eigen::Success;
}

// FNV-1a hash of the value and covariance exactly as given (bit patterns of the doubles).
template <class F>
std::uint64_t fingerprint(const F& f) noexcept {
  std::uint64_t h = 14695981039346656037ULL;
  auto mix = [&h](double v) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) {
      h ^= (bits >> (8 * i)) & 0xffU;
      h *= 1099511628211ULL;
    }
  };
  auto mix_all = [&mix](const auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      mix(m.data()[i]);
    }
  };
  mix(static_cast<double>(F::kind));
  if constexpr (std::is_same_v<F, PointFeature>) {
    mix_all(f.position);
  } else if constexpr (std::is_same_v<F, PlaneFeature>) {
    mix_all(f.normal);
    mix(f.offset);
  } else if constexpr (std::is_same_v<F, LineFeature>) {
    mix_all(f.point);
    mix_all(f.direction);
  } else if constexpr (std::is_same_v<F, CircleFeature>) {
    mix_all(f.centre);
    mix(f.radius);
    mix_all(f.axis);
  } else if constexpr (std::is_same_v<F, FrameFeature>) {
    mix_all(f.T_world_frame.matrix());
  } else {
    mix_all(f.coefficients);
    mix(f.x_offset);
    mix(f.x_scale);
  }
  mix_all(f.covariance);
  return h;
}

// True when m is the estimate e itself (to rounding): the same value and covariance.
template <class F>
bool same_as_estimate(const F& e, const F& m) noexcept {
  if constexpr (std::is_same_v<F, CurveFeature>) {
    if (!e.compatible(m)) {
      return false;
    }
    const double scale = 1.0 + e.coefficients.norm();
    if ((m.coefficients - e.coefficients).norm() > 1e-12 * scale) {
      return false;
    }
  } else {
    F n = m;
    if (!n.normalise() || !e.compatible(n)) {
      return false;
    }
    if (e.local(n).norm() > 1e-12) {
      return false;
    }
  }
  return (m.covariance - e.covariance).norm() <= 1e-9 * e.covariance.norm();
}

// Fuses measurement m (value and covariance in its own chart) into estimate e.
template <class F>
FuseStatus fuse_feature(F& e, F m, double& nis) noexcept {
  if (!m.normalise()) {
    return FuseStatus::invalid_value;
  }
  if (!e.compatible(m)) {
    return FuseStatus::incompatible;
  }
  if (!covariance_ok(m)) {
    return FuseStatus::bad_covariance;
  }
  using C = typename F::Covariance;
  if constexpr (std::is_same_v<F, CurveFeature>) {
    C P_post;
    CurveFeature::Coefficients delta;
    const CurveFeature::Coefficients z = m.coefficients - e.coefficients;
    const FuseStatus s = fuse_information(e.covariance, m.covariance, z, delta, P_post, nis);
    if (s == FuseStatus::fused) {
      e.coefficients += delta;
      e.covariance = P_post;
    }
    return s;
  } else {
    using T = typename F::Tangent;
    const T z = e.local(m);
    const C J = chart_jacobian(m, e, T::Zero());
    const C R = J * m.covariance * J.transpose();
    T delta;
    C P_post;
    const FuseStatus s = fuse_information(e.covariance, C((0.5 * (R + R.transpose())).eval()), z,
                                          delta, P_post, nis);
    if (s != FuseStatus::fused) {
      return s;
    }
    F post = e.retract(delta);
    const C G = chart_jacobian(e, post, delta);
    post.covariance = G * P_post * G.transpose();
    post.covariance = (0.5 * (post.covariance + post.covariance.transpose())).eval();
    if (!post.normalise()) {
      return FuseStatus::invalid_value;
    }
    e = post;
    return FuseStatus::fused;
  }
}

}  // namespace detail

/// \brief Named features of the world with covariance, provenance and time; a vision prior is
/// refined by touches through `fuse`.
///
/// Capacity is fixed at construction: `add` (set-up) stores a new feature and may allocate;
/// `fuse` and `replace` on an existing one never allocate. Names are looked up by linear search
/// over at most `capacity()` records, each compared in place.
///
/// Typical use (the cabinet, thesis section 6.2.2): `add("door_face", vision_plane,
/// Source::vision, t0)`, then after touching the face `fuse("door_face", touch_plane,
/// Source::touch, t1)`; `get<PlaneFeature>("door_face")` returns the fused value.
class WorldModel {
 public:
  /// \brief An empty model that can hold `capacity` features.
  /// \param[in] capacity largest number of features (default 64)
  explicit WorldModel(std::size_t capacity = 64) : capacity_(capacity) {
    records_.reserve(capacity);
    set_thresholds(default_gate_probability);
  }

  /// Default probability of the consistency gate: a right measurement passes with 0.997 (the
  /// 3-sigma rate, as the rest of the library's consistency checks); one 10 sigma off in one
  /// component (NIS 100) is refused for every dimension up to 10 (χ²(0.997, 10) = 26.6).
  static constexpr double default_gate_probability = 0.997;

  /// \brief Sets the probability of the consistency gate: `fuse` refuses an innovation whose NIS
  /// exceeds the χ² quantile of the feature's dimension at this probability. Set-up code.
  /// \param[in] probability 0 < p < 1, or exactly 1 to turn the gate off
  /// \return ok, or `invalid_argument` naming the value
  Status set_gate_probability(double probability) {
    if (!(probability > 0.0 && probability <= 1.0)) {
      return make_error(Errc::invalid_argument, "WorldModel::set_gate_probability: " +
                                                    detail::format_number<3>(probability) +
                                                    " is not in (0, 1]; 1 turns the gate off");
    }
    set_thresholds(probability);
    return {};
  }

  /// \brief The gate's probability (1 when off).
  [[nodiscard]] double gate_probability() const noexcept { return gate_probability_; }

  /// \brief The gate's threshold on the NIS for a feature of `dof` chart dimensions.
  /// \param[in] dof chart dimension, 1 to `CurveFeature::max_coefficients`
  /// \return the χ² quantile, infinity when the gate is off, NaN for another `dof`
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] double gate_threshold(int dof) const noexcept {
    if (dof < 1 || dof > CurveFeature::max_coefficients) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    return gate_thresholds_[static_cast<std::size_t>(dof)];
  }

  /// \brief Adds a new feature as its first measurement (e.g. a vision prior). Set-up code.
  /// \param[in] name    unique name, 1 to 31 characters
  /// \param[in] feature value and covariance (directions are normalised)
  /// \param[in] source  where it came from
  /// \param[in] time    time stamp of the measurement [s]
  /// \return ok, or an error: `invalid_argument` for a bad or duplicate name or a non-finite
  ///   time or an invalid value (NaN/Inf, zero direction, radius <= 0, non-rotation, curve
  ///   covariance of the wrong size); `out_of_range` when the model is full; `ill_conditioned`
  ///   when the covariance is not symmetric positive definite.
  template <class F>
  Status add(std::string_view name, const F& feature, Source source, double time) {
    auto n = FeatureName::make(name);
    if (!n) {
      return Error{n.error().code, "WorldModel::add: " + n.error().message};
    }
    if (find_record(name) != nullptr) {
      return make_error(Errc::invalid_argument, "WorldModel::add: a feature named '" +
                                                    std::string(name) +
                                                    "' exists already; use fuse or replace");
    }
    if (records_.size() >= capacity_) {
      return make_error(Errc::out_of_range, "WorldModel::add: the model is full (capacity " +
                                                std::to_string(capacity_) +
                                                "); construct it with a larger capacity");
    }
    if (!std::isfinite(time)) {
      return make_error(Errc::invalid_argument, "WorldModel::add: time stamp is not finite");
    }
    F f = feature;
    if (!f.normalise()) {
      return make_error(Errc::invalid_argument,
                        "WorldModel::add: '" + std::string(name) +
                            "' has a NaN/Inf value, a zero direction, a radius <= 0, a "
                            "non-rotation or a covariance of the wrong size");
    }
    if (!detail::covariance_ok(f)) {
      return make_error(Errc::ill_conditioned, "WorldModel::add: the covariance of '" +
                                                   std::string(name) +
                                                   "' is not symmetric positive definite");
    }
    const auto s = static_cast<std::uint8_t>(source);
    records_.push_back(FeatureRecord{*n, Feature{f}, source, s, time, 1});
    records_.back().remember(MeasurementTag{source, time, 0, detail::fingerprint(feature)});
    return {};
  }

  /// \brief Fuses a measurement into an existing feature by their covariances (information
  /// form, see the file comment) and records its source and time.
  /// \param[in] name        name of an existing feature of the same kind
  /// \param[in] measurement value and covariance in its own chart
  /// \param[in] source      where the measurement came from
  /// \param[in] time        its time stamp [s]
  /// \return `fused` and the innovation's NIS, or a failure status with the feature unchanged;
  ///   `rejected_inconsistent` (NIS above the gate) and `rejected_duplicate` (fused already, or the
  ///   estimate itself) as described in the file comment
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  FuseResult fuse(std::string_view name,
                  const F& measurement,
                  Source source,
                  double time) noexcept {
    return fuse(name, measurement, source, time, FuseOptions{});
  }

  /// \brief As the other `fuse`, with an id for the duplicate check and the choice to fuse a
  /// measurement that fails the gate.
  /// \param[in] name        name of an existing feature of the same kind
  /// \param[in] measurement value and covariance in its own chart, independent of what was fused
  /// \param[in] source      where the measurement came from
  /// \param[in] time        its time stamp [s]
  /// \param[in] options     `force` to fuse despite the gate, `id` to identify the measurement
  /// \return as the other `fuse`; with `force`, `fused` despite an NIS above `gate`
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  FuseResult fuse(std::string_view name,
                  const F& measurement,
                  Source source,
                  double time,
                  const FuseOptions& options) noexcept {
    FuseResult r;
    FeatureRecord* rec = find_mutable(name);
    if (rec == nullptr) {
      r.status = FuseStatus::not_found;
      return r;
    }
    F* est = std::get_if<F>(&rec->feature);
    if (est == nullptr) {
      r.status = FuseStatus::wrong_kind;
      return r;
    }
    if (!std::isfinite(time)) {
      r.status = FuseStatus::invalid_value;
      return r;
    }
    F candidate = *est;
    double nis = 0.0;
    r.status = detail::fuse_feature(candidate, measurement, nis);
    if (r.status != FuseStatus::fused) {
      return r;
    }
    const MeasurementTag tag{source, time, options.id, detail::fingerprint(measurement)};
    if (rec->seen(tag) || detail::same_as_estimate(*est, measurement)) {
      r.status = FuseStatus::rejected_duplicate;
      return r;
    }
    r.nis = nis;
    r.gate = gate_threshold(static_cast<int>(est->covariance.rows()));
    if (!(nis <= r.gate) && !options.force) {
      r.status = FuseStatus::rejected_inconsistent;
      return r;
    }
    *est = candidate;
    stamp(*rec, source, time);
    rec->remember(tag);
    return r;
  }

  /// \brief Overwrites an existing feature with a new value (e.g. an operator's correction),
  /// discarding what was fused before; its provenance is kept and this source added. The
  /// duplicate history restarts with this value (earlier measurements no longer count in it).
  /// \param[in] name    name of an existing feature of the same kind
  /// \param[in] feature new value and covariance
  /// \param[in] source  where it came from
  /// \param[in] time    its time stamp [s]
  /// \return `fused` on success, or a failure status with the feature unchanged
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  FuseResult replace(std::string_view name, const F& feature, Source source, double time) noexcept {
    FuseResult r;
    FeatureRecord* rec = find_mutable(name);
    if (rec == nullptr) {
      r.status = FuseStatus::not_found;
      return r;
    }
    F* est = std::get_if<F>(&rec->feature);
    if (est == nullptr) {
      r.status = FuseStatus::wrong_kind;
      return r;
    }
    F f = feature;
    if (!f.normalise() || !std::isfinite(time)) {
      r.status = FuseStatus::invalid_value;
      return r;
    }
    if (!detail::covariance_ok(f)) {
      r.status = FuseStatus::bad_covariance;
      return r;
    }
    *est = f;
    stamp(*rec, source, time);
    rec->history_size = 0;
    rec->history_next = 0;
    rec->remember(MeasurementTag{source, time, 0, detail::fingerprint(feature)});
    r.status = FuseStatus::fused;
    return r;
  }

  /// \brief The feature of that name and kind, or null.
  /// \param[in] name the feature's name
  /// \return a pointer into the model (valid while the model lives and is not moved), or null when
  /// there
  ///   is no feature of that name or it has another kind
  /// \note Real-time: noexcept, no allocation.
  template <class F>
  [[nodiscard]] const F* find(std::string_view name) const noexcept {
    const FeatureRecord* rec = find_record(name);
    return rec == nullptr ? nullptr : std::get_if<F>(&rec->feature);
  }

  /// \brief The record (feature and provenance) of that name, or null.
  /// \param[in] name the feature's name
  /// \return a pointer into the model (valid while the model lives and is not moved), or null
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] const FeatureRecord* find_record(std::string_view name) const noexcept {
    for (const FeatureRecord& r : records_) {
      if (r.name.view() == name) {
        return &r;
      }
    }
    return nullptr;
  }

  /// \brief A copy of the feature of that name and kind.
  /// \param[in] name the feature's name
  /// \return the feature, or an error: `invalid_argument` naming the missing feature and the
  ///   names held, or naming the kind it has instead
  template <class F>
  [[nodiscard]] Expected<F> get(std::string_view name) const {
    auto rec = record(name);
    if (!rec) {
      return rec.error();
    }
    const F* f = std::get_if<F>(&rec->feature);
    if (f == nullptr) {
      return make_error(Errc::invalid_argument, "WorldModel::get: '" + std::string(name) +
                                                    "' is a " +
                                                    std::string(to_string(rec->kind())) +
                                                    ", not a " + std::string(to_string(F::kind)));
    }
    return *f;
  }

  /// \brief A copy of the record (feature and provenance) of that name.
  /// \param[in] name the feature's name
  /// \return the record, or `invalid_argument` naming the missing feature and the names held
  [[nodiscard]] Expected<FeatureRecord> record(std::string_view name) const {
    const FeatureRecord* rec = find_record(name);
    if (rec == nullptr) {
      std::string held;
      for (const FeatureRecord& r : records_) {
        held += held.empty() ? "" : ", ";
        held += r.name.view();
      }
      return make_error(Errc::invalid_argument, "WorldModel: no feature named '" +
                                                    std::string(name) + "' (the model holds " +
                                                    (held.empty() ? std::string("none") : held) +
                                                    ")");
    }
    return *rec;
  }

  /// \brief True when a feature of that name exists.
  /// \param[in] name the feature's name
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool contains(std::string_view name) const noexcept {
    return find_record(name) != nullptr;
  }

  /// \brief Number of features held.
  [[nodiscard]] std::size_t size() const noexcept { return records_.size(); }

  /// \brief Largest number of features.
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }

  /// \brief All records, in the order they were added.
  [[nodiscard]] const std::vector<FeatureRecord>& records() const noexcept { return records_; }

 private:
  FeatureRecord* find_mutable(std::string_view name) noexcept {
    for (FeatureRecord& r : records_) {
      if (r.name.view() == name) {
        return &r;
      }
    }
    return nullptr;
  }

  static void stamp(FeatureRecord& rec, Source source, double time) noexcept {
    rec.source = source;
    rec.sources = static_cast<std::uint8_t>(rec.sources | static_cast<std::uint8_t>(source));
    rec.time = time;
    ++rec.measurements;
  }

  void set_thresholds(double probability) noexcept {
    gate_probability_ = probability;
    gate_thresholds_[0] = 0.0;
    for (std::size_t k = 1; k < gate_thresholds_.size(); ++k) {
      gate_thresholds_[k] = probability < 1.0
                                ? chi_square_quantile(probability, static_cast<int>(k))
                                : std::numeric_limits<double>::infinity();
    }
  }

  std::size_t capacity_;
  std::vector<FeatureRecord> records_;
  double gate_probability_ = default_gate_probability;
  std::array<double, CurveFeature::max_coefficients + 1> gate_thresholds_{};
};

}  // namespace forcesense
