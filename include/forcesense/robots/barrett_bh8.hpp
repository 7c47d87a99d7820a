/// \file
/// \brief Barrett Hand BH8-262/280/282 fingers as chains from the palm (wrist) frame W.
#pragma once

#include <array>
#include <string_view>

#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dh_rows.hpp>
#include <forcesense/core/units.hpp>

namespace forcesense::robots {

namespace detail_bh8 {

// Lengths and angles of robots/barrett_bh8.md (vendor wiki as quoted by
// aalto-intelligent-robotics/pytorch_barrett_hand_forward_kinematics_layer).
inline constexpr double aw_mm = 25.0;     // Aw
inline constexpr double a1_mm = 50.0;     // A1
inline constexpr double a2_mm = 70.0;     // A2
inline constexpr double a3_mm = 50.0;     // A3
inline constexpr double d3_mm = 9.5;      // D3
inline constexpr double dw_mm = 76.0;     // Dw (palm height; may differ on the BH8-262)
inline constexpr double phi2_deg = 0.0;   // Phi2
inline constexpr double phi3_deg = 42.0;  // Phi3

// Manual Table 10 ranges [deg]; velocity and effort not published (0).
inline constexpr JointLimits spread_limits = forcesense::joint_limits_deg(0.0, 180.0, 0.0, 0.0);
inline constexpr JointLimits inner_limits = forcesense::joint_limits_deg(0.0, 140.0, 0.0, 0.0);
inline constexpr JointLimits outer_limits = forcesense::joint_limits_deg(0.0, 46.7, 0.0, 0.0);

// Rows 2 (inner), 3 (outer) and 4 (tip, the flange) of manual Table 9, common to every finger.
inline constexpr DhLink inner_row = forcesense::dh_row_mm_deg(a1_mm, 90.0, 0.0, phi2_deg);
inline constexpr DhLink outer_row = forcesense::dh_row_mm_deg(a2_mm, 0.0, 0.0, phi3_deg);
inline constexpr DhLink tip_row = forcesense::dh_row_mm_deg(a3_mm, -90.0, d3_mm, 0.0);

}  // namespace detail_bh8

/// \brief Finger K (1, 2, 3) of the Barrett Hand, from the palm frame W (BH8-262 manual,
/// section 9.5, Table 9; robots/barrett_bh8.md).
///
/// Manual table per finger k, with r = [-1, 1, 0] and j = [1, 1, -1]:
///
/// | joint      | a_{i-1}  | alpha_{i-1} | d_i | theta_i                 |
/// |------------|----------|-------------|-----|-------------------------|
/// | 1 (spread) | r_k Aw   | 0           | Dw  | r_k Th_k1 - (pi/2) j_k  |
/// | 2 (inner)  | A1       | pi/2        | 0   | Th_k2 + Phi2            |
/// | 3 (outer)  | A2       | 0           | 0   | Th_k3 + Phi3            |
/// | 4 (tip)    | A3       | -pi/2       | D3  | 0                       |
///
/// Here the joint variables are the manual's Th_k1, Th_k2, Th_k3, and row 4 is the `flange`
/// (fingertip frame). Limits (manual Table 10): spread 0-180 deg, inner 0-140 deg, outer
/// 0-46.7 deg; velocity and effort not published (0). No masses (zeros). The hand moves with the
/// arm, so `gravity` is zero: pass the gravity in the palm frame to `gravity_torques` per cycle.
///
/// Joint coupling, as documentation only (the chain treats every joint as independent): F1 and
/// F2 spread together (Th_11 = Th_21); before breakaway the outer joint moves one third of the
/// inner joint (Th_k3 = Th_k2 / 3).
template <int K>
struct BarrettBh8Finger {
  static_assert(K >= 1 && K <= 3, "the Barrett Hand has fingers 1, 2 and 3");
};

/// \brief Finger 1 (r = -1, j = 1): spread joint with the manual's negative sign.
///
/// The manual's row 1 has theta = -Th_11 - pi/2, which a D-H row `theta = q + offset` cannot
/// write with q = Th_11. Using RotZ(-phi) = RotX(pi) RotZ(phi) RotX(pi), TransZ(d) = RotX(pi)
/// TransZ(-d) RotX(pi) and that TransX commutes with RotX:
/// `T_W_1 = TransX(-Aw) RotZ(-(Th_11 + pi/2)) TransZ(Dw) = [RotX(pi) TransX(-Aw) RotZ(Th_11 + pi/2)
/// TransZ(-Dw)] RotX(pi)`. So row 1 here is (alpha pi, a -Aw, d -Dw, offset +pi/2), whose frame 1'
/// is the manual's frame 1 turned by pi about x1 (z1' = -z1: a positive spread torque here is
/// about -z1 of the manual), and row 2 absorbs the remaining RotX(pi): alpha = pi/2 + pi = -pi/2.
/// Frames 2, 3 and the tip are exactly the manual's.
template <>
struct BarrettBh8Finger<1> {
  static constexpr std::string_view name = "barrett_bh8_finger1";  ///< identifier

  /// Rows: spread (rewritten, see above), inner (alpha -90 deg instead of 90), outer.
  static constexpr std::array<DhLink, 3> links{
      forcesense::dh_row_mm_deg(-detail_bh8::aw_mm, 180.0, -detail_bh8::dw_mm, 90.0),
      forcesense::dh_row_mm_deg(detail_bh8::a1_mm, -90.0, 0.0, detail_bh8::phi2_deg),
      detail_bh8::outer_row,
  };
  static constexpr std::array<LinkMass, 3> masses{};  ///< not published: zero
  /// Spread, inner, outer (manual Table 10).
  static constexpr std::array<JointLimits, 3> limits{
      detail_bh8::spread_limits, detail_bh8::inner_limits, detail_bh8::outer_limits};
  static constexpr DhLink flange = detail_bh8::tip_row;           ///< row 4: fingertip frame
  static constexpr std::array<double, 3> gravity{0.0, 0.0, 0.0};  ///< moves with the arm: zero
};

/// \brief Finger 2 (r = 1, j = 1): the manual's rows directly, spread offset -pi/2.
template <>
struct BarrettBh8Finger<2> {
  static constexpr std::string_view name = "barrett_bh8_finger2";  ///< identifier

  /// Rows: spread, inner, outer (manual Table 9).
  static constexpr std::array<DhLink, 3> links{
      forcesense::dh_row_mm_deg(detail_bh8::aw_mm, 0.0, detail_bh8::dw_mm, -90.0),
      detail_bh8::inner_row,
      detail_bh8::outer_row,
  };
  static constexpr std::array<LinkMass, 3> masses{};  ///< not published: zero
  /// Spread, inner, outer (manual Table 10).
  static constexpr std::array<JointLimits, 3> limits{
      detail_bh8::spread_limits, detail_bh8::inner_limits, detail_bh8::outer_limits};
  static constexpr DhLink flange = detail_bh8::tip_row;           ///< row 4: fingertip frame
  static constexpr std::array<double, 3> gravity{0.0, 0.0, 0.0};  ///< moves with the arm: zero
};

/// \brief Finger 3 (r = 0, j = -1): no spread joint. The manual's row 1 is fixed (a = 0, d = Dw,
/// theta = +pi/2) and is the `base` row; the two joints are inner and outer.
template <>
struct BarrettBh8Finger<3> {
  static constexpr std::string_view name = "barrett_bh8_finger3";  ///< identifier

  /// Fixed row 1 of the manual (theta = -(pi/2) j_3 = +pi/2): palm frame W -> frame 1.
  static constexpr DhLink base = forcesense::dh_row_mm_deg(0.0, 0.0, detail_bh8::dw_mm, 90.0);

  /// Rows: inner, outer (manual Table 9).
  static constexpr std::array<DhLink, 2> links{detail_bh8::inner_row, detail_bh8::outer_row};
  static constexpr std::array<LinkMass, 2> masses{};  ///< not published: zero
  /// Inner, outer (manual Table 10).
  static constexpr std::array<JointLimits, 2> limits{detail_bh8::inner_limits,
                                                     detail_bh8::outer_limits};
  static constexpr DhLink flange = detail_bh8::tip_row;           ///< row 4: fingertip frame
  static constexpr std::array<double, 3> gravity{0.0, 0.0, 0.0};  ///< moves with the arm: zero
};

}  // namespace forcesense::robots
