/// \file
/// \brief Undetected forces against the ISO/TS 15066 body-region force limits: the table
/// (`iso_ts_15066_force_limits`, `find_body_region`) and `check_force_limit` for one force or a
/// whole detectability map (safety/sensitivity.hpp).
///
/// \code
///   const auto map = forcesense::detectability_map(joints, state, thresholds);   // setup
///   const auto c = forcesense::check_force_limit(map, *forcesense::find_body_region("chest"));
///   if (!c.within) { std::puts(c.reason); }
/// \endcode
/// Source: shared/data/safety/iso_ts_15066_force_limits.csv (see `iso_ts_15066_force_limits`).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>
#include <vector>

#include <forcesense/safety/sensitivity.hpp>

namespace forcesense {

/// \brief Permissible contact force for one body region, ISO/TS 15066:2016 Annex A.
struct BodyRegionLimit {
  std::string_view region;      ///< region name, as in the source table (e.g. "chest")
  double quasi_static_n;        ///< permissible quasi-static contact force [N]
  double transient_n;           ///< permissible transient contact force [N]; NaN when not given
  std::string_view confidence;  ///< the source table's confidence note
};

/// \brief ISO/TS 15066:2016 Annex A body-region force limits, as given in
/// shared/data/safety/iso_ts_15066_force_limits.csv. That table says the standard itself was not
/// read: the values come from a public PFL calculator (safety.stimba.sk), and rows marked
/// "unconfirmed" are not confirmed by a second source. Transient contact may be up to twice the
/// quasi-static value, not for the face; where the table gives no transient figure it is NaN.
inline constexpr std::array<BodyRegionLimit, 12> iso_ts_15066_force_limits{{
    {"skull_forehead", 130.0, std::numeric_limits<double>::quiet_NaN(), "unconfirmed"},
    {"face", 65.0, std::numeric_limits<double>::quiet_NaN(),
     "unconfirmed (transient contact not permitted)"},
    {"neck", 150.0, std::numeric_limits<double>::quiet_NaN(), "unconfirmed"},
    {"back_shoulders", 210.0, 420.0, "secondary source"},
    {"chest", 140.0, 280.0, "secondary source"},
    {"abdomen", 110.0, 220.0, "secondary source"},
    {"pelvis", 180.0, 360.0, "secondary source"},
    {"upper_arm_elbow", 150.0, 300.0, "secondary source"},
    {"lower_arm_wrist", 160.0, 320.0, "secondary source"},
    {"hand_fingers", 140.0, 280.0, "secondary source"},
    {"thighs_knees", 220.0, std::numeric_limits<double>::quiet_NaN(), "unconfirmed"},
    {"lower_legs", 130.0, std::numeric_limits<double>::quiet_NaN(), "unconfirmed"},
}};

/// \brief The ISO/TS 15066 row of a body region.
/// \param[in] region name as in `iso_ts_15066_force_limits` (e.g. "chest")
/// \return the row, or nullptr when there is none of that name
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] constexpr const BodyRegionLimit* find_body_region(std::string_view region) noexcept {
  for (const auto& r : iso_ts_15066_force_limits) {
    if (r.region == region) {
      return &r;
    }
  }
  return nullptr;
}

/// \brief Result of checking undetected forces against a body-region force limit.
///
/// Invariant (fail-safe): `within` is true only when every force checked was detectable and
/// finite and at most the limit.
struct ForceLimitCheck {
  bool within = false;  ///< every undetected force is at most the limit
  double limit_n = std::numeric_limits<double>::quiet_NaN();  ///< the limit used [N]
  double force_n = std::numeric_limits<double>::quiet_NaN();  ///< the largest force checked [N]
                                                              ///< (NaN if any was NaN)
  std::size_t point = 0;  ///< index of that force's point in the map (0 for a single force)
  const char* reason = "not computed";  ///< why not within (a string literal); "" when within
};

/// \brief Checks one undetected force against a body region's limit.
///
/// The transient limit is used when `transient` is true and the table gives one; otherwise the
/// quasi-static limit (the lower, the safe side).
/// \param[in] worst     the undetected force (usually from `worst_undetected_force`)
/// \param[in] region    the body region's row
/// \param[in] transient use the transient-contact limit
/// \return the check; `within` false when the force is NaN, not detectable or above the limit
/// \note Real-time: noexcept, no allocation.
[[nodiscard]] inline ForceLimitCheck check_force_limit(const UndetectedForce& worst,
                                                       const BodyRegionLimit& region,
                                                       bool transient = false) noexcept {
  ForceLimitCheck c;
  c.limit_n =
      transient && std::isfinite(region.transient_n) ? region.transient_n : region.quasi_static_n;
  c.force_n = worst.force_n;
  if (std::isnan(worst.force_n)) {
    c.reason = "the undetected force is not a number (bad input): not within the limit";
  } else if (!worst.detectable) {
    c.reason = "some force direction gives no reading: any force may go undetected";
  } else if (!(worst.force_n <= c.limit_n)) {
    c.reason = "a force above the body region's limit may go undetected";
  } else {
    c.within = true;
    c.reason = "";
  }
  return c;
}

/// \brief Checks every point of a detectability map against a body region's limit; reports the
/// point with the largest undetected force (a NaN or undetectable point first).
/// \param[in] map       from `detectability_map`, not empty
/// \param[in] region    the body region's row
/// \param[in] transient use the transient-contact limit (see the single-force overload)
/// \return the check of the worst point; `within` false when the map is empty
[[nodiscard]] inline ForceLimitCheck check_force_limit(const std::vector<DetectabilityPoint>& map,
                                                       const BodyRegionLimit& region,
                                                       bool transient = false) noexcept {
  if (map.empty()) {
    ForceLimitCheck c;
    c.reason = "the detectability map is empty";
    return c;
  }
  std::size_t worst = 0;
  const auto rank = [](const UndetectedForce& u) {
    // A NaN point ranks first, then an undetectable one, then the largest finite force.
    return std::isnan(u.force_n) ? std::numeric_limits<double>::infinity()
                                 : (u.detectable ? u.force_n : std::numeric_limits<double>::max());
  };
  for (std::size_t i = 1; i < map.size(); ++i) {
    const double a = rank(map[i].worst);
    const double b = rank(map[worst].worst);
    if (a > b) {
      worst = i;
    }
  }
  ForceLimitCheck c = check_force_limit(map[worst].worst, region, transient);
  c.point = worst;
  return c;
}

}  // namespace forcesense
