// RRC K1207i description: the source tables, the geometry at q = 0, and the thesis' two hand-
// calculation configurations with gravity torques computed by hand from simple geometry (lever
// arms of each link's weight), not from our forward kinematics.
#include <cmath>
#include <numbers>

#include <forcesense/chain.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>

#include "support/catch.hpp"

namespace fs = forcesense;
namespace units = forcesense::units;
using Catch::Matchers::WithinAbs;
using Rrc = fs::robots::RrcK1207i;
using K1207iArm = fs::Chain<Rrc>;

namespace {

K1207iArm::JointVector deg_vector(
    double q1, double q2, double q3, double q4, double q5, double q6, double q7) {
  K1207iArm::JointVector q;
  q << units::from_deg(q1), units::from_deg(q2), units::from_deg(q3), units::from_deg(q4),
      units::from_deg(q5), units::from_deg(q6), units::from_deg(q7);
  return q;
}

// Named lengths of robots/rrc_k1207i_dh.csv [m]: shoulder, elbow and wrist pitch offsets (4,
// 3.375, 2.325 in), upper arm and forearm (21.5 in), tool plate (7 in).
const double s_off = units::from_in(4.0);
const double e_off = units::from_in(3.375);
const double w_off = units::from_in(2.325);
const double upper = units::from_in(21.5);
const double fore = units::from_in(21.5);
const double plate = units::from_in(7.0);
// Thesis Table 6-2: masses [kg] of links 2..7 and the CoG offsets along each link's own z [m].
const double m2 = 19.051;
const double m3 = 9.299;
const double m4 = 11.249;
const double m5 = 5.897;
const double m6 = 4.536;
const double m7 = 2.403;
const double c3 = units::from_mm(-222.25);
const double c5 = units::from_mm(-226.06);
const double c7 = units::from_mm(-55.8);
const double g0 = units::standard_gravity;

}  // namespace

TEST_CASE("the RRC description holds the csv and thesis Table 6-2 values in SI",
          "[robots][rrc_k1207i]") {
  // rrc_k1207i_dh.csv: a_prev [mm], alpha_prev [deg], d [mm]
  const double a_mm[] = {0, 101.6, -101.6, -85.725, 85.725, -59.055, 59.055};
  const double alpha_deg[] = {0, -90, 90, -90, 90, -90, 90};
  const double d_mm[] = {0, 0, 546.1, 0, 546.1, 0, 177.8};
  const double mass[] = {0, 19.051, 9.299, 11.249, 5.897, 4.536, 2.403};
  const double cz_mm[] = {0, 0, -222.25, 0, -226.06, 0, -55.8};
  for (std::size_t i = 0; i < 7; ++i) {
    INFO("joint " << i + 1);
    CHECK_THAT(Rrc::links[i].a_prev, WithinAbs(a_mm[i] / 1000.0, 1e-15));
    CHECK_THAT(Rrc::links[i].alpha_prev, WithinAbs(alpha_deg[i] * std::numbers::pi / 180.0, 1e-15));
    CHECK_THAT(Rrc::links[i].d, WithinAbs(d_mm[i] / 1000.0, 1e-15));
    CHECK(Rrc::links[i].theta_offset == 0.0);
    CHECK(Rrc::links[i].type == fs::JointType::revolute);
    CHECK(Rrc::masses[i].mass == mass[i]);
    CHECK(Rrc::masses[i].cog[0] == 0.0);
    CHECK(Rrc::masses[i].cog[1] == 0.0);
    CHECK_THAT(Rrc::masses[i].cog[2], WithinAbs(cz_mm[i] / 1000.0, 1e-15));
    CHECK_FALSE(Rrc::masses[i].has_inertia);
    // Simulation stand-ins: +-180 deg for 1, 3, 5, 7 and +-120 deg for 2, 4, 6.
    const double limit = i % 2 == 0 ? std::numbers::pi : 120.0 * std::numbers::pi / 180.0;
    CHECK_THAT(Rrc::limits[i].upper, WithinAbs(limit, 1e-15));
    CHECK_THAT(Rrc::limits[i].lower, WithinAbs(-limit, 1e-15));
  }
  CHECK(K1207iArm::gravity_base() == fs::Vector3(-9.80665, 0.0, 0.0));
}

TEST_CASE("at q = 0 the roll axes are collinear along z0 and the pitch axes are offset",
          "[robots][rrc_k1207i]") {
  fs::ChainState<K1207iArm> s;
  REQUIRE(s.update(K1207iArm::JointVector::Zero()));
  for (int roll : {1, 3, 5, 7}) {
    CHECK(s.axis_base(roll).isApprox(fs::Vector3::UnitZ(), 1e-15));
    CHECK(s.origin_base(roll).head<2>().norm() < 1e-15);
  }
  // Distances of the pitch axes' origins from the z0 line: 4, 3.375 and 2.325 in.
  CHECK_THAT(s.origin_base(2).head<2>().norm(), WithinAbs(s_off, 1e-15));
  CHECK_THAT(s.origin_base(4).head<2>().norm(), WithinAbs(e_off, 1e-15));
  CHECK_THAT(s.origin_base(6).head<2>().norm(), WithinAbs(w_off, 1e-15));
  // Tool plate: upper arm + forearm + plate along z0.
  CHECK(s.T_base_body(K1207iArm::flange)
            .translation()
            .isApprox(fs::Vector3(0.0, 0.0, upper + fore + plate), 1e-14));
}

TEST_CASE("gravity torques match the hand calculation in [0, 90, 0, -90, 0, 0, 0] deg",
          "[robots][rrc_k1207i][thesis]") {
  // Base frame: gravity along -x0, so x0 is "up". Joint 2 at +90 deg swings the upper arm from
  // +z0 to +x0 (straight up); joint 4 at -90 deg swings the forearm back to +z0 (horizontal); the
  // wrist is straight. Positions (x0 up, z0 horizontal; all y = 0), by the pitch offsets:
  //   o2 = (s, 0, 0)                        link 2 CoG = o2           joint 2 axis = y0
  //   o3 = (s + u, 0, s)                    link 3 CoG = o3 + c3 x0   joint 3 axis = x0 (up)
  //   o4 = (s + u, 0, s + e)                link 4 CoG = o4           joint 4 axis = y0
  //   o5 = (s + u + e, 0, s + e + f)        link 5 CoG = o5 + c5 z0   joint 5 axis = z0
  //   o6 = (s + u + e - w, 0, s + e + f)    link 6 CoG = o6           joint 6 axis = y0
  //   o7 = (s + u + e, 0, s + e + f + t)    link 7 CoG = o7 + c7 z0   joint 7 axis = z0
  // Holding torque about +y0 of a weight m g0 (down = -x0) at horizontal distance dz beyond the
  // axis along +z0: +m g0 dz (gravity's moment r x F = dz z0 x (-m g0 x0) = -m g0 dz y0).
  // Joints 1, 5, 7 (axes along z0) see no lever (all y = 0); joint 3's axis is vertical.
  const double z2 = 0.0;
  const double z3 = s_off;
  const double z4 = s_off + e_off;
  const double z5 = s_off + e_off + fore + c5;
  const double z6 = s_off + e_off + fore;
  const double z7 = s_off + e_off + fore + plate + c7;
  const double tau2 = g0 * (m2 * (z2 - 0.0) + m3 * (z3 - 0.0) + m4 * (z4 - 0.0) + m5 * (z5 - 0.0) +
                            m6 * (z6 - 0.0) + m7 * (z7 - 0.0));
  const double o4z = s_off + e_off;
  const double tau4 = g0 * (m4 * (z4 - o4z) + m5 * (z5 - o4z) + m6 * (z6 - o4z) + m7 * (z7 - o4z));
  const double o6z = s_off + e_off + fore;
  const double tau6 = g0 * (m6 * (z6 - o6z) + m7 * (z7 - o6z));

  fs::ChainState<K1207iArm> s;
  REQUIRE(s.update(deg_vector(0, 90, 0, -90, 0, 0, 0)));
  K1207iArm::JointVector tau;
  REQUIRE(fs::gravity_torques(s, tau));
  CHECK_THAT(tau[0], WithinAbs(0.0, 1e-12));
  CHECK_THAT(tau[1], WithinAbs(tau2, 1e-10));
  CHECK_THAT(tau[2], WithinAbs(0.0, 1e-12));
  CHECK_THAT(tau[3], WithinAbs(tau4, 1e-10));
  CHECK_THAT(tau[4], WithinAbs(0.0, 1e-12));
  CHECK_THAT(tau[5], WithinAbs(tau6, 1e-10));
  CHECK_THAT(tau[6], WithinAbs(0.0, 1e-12));
  // Joint 6 holds link 7 only: 2.403 kg at the plate minus 55.8 mm, 122 mm beyond the axis.
  CHECK_THAT(tau[5], WithinAbs(2.403 * 9.80665 * 0.122, 1e-10));
}

TEST_CASE("gravity torques match the hand calculation in [-90, 90, 0, -90, 0, -90, 0] deg",
          "[robots][rrc_k1207i][thesis]") {
  // The same arm shape as [0, 90, 0, -90, 0, 0, 0] turned by joint 1 through -90 deg about z0
  // (x0 -> -y0, so the upper arm now lies along -y0, horizontal), with the wrist (joint 6, axis
  // now x0 = up) turned -90 deg, which swings the tool plate from +z0 to -y0. Everything lies in
  // the horizontal y0-z0 plane (x = 0), so the vertical axes 2, 4, 6 carry nothing:
  //   o1 = 0                                                  joint 1 axis = z0
  //   o2 = (0, -s, 0)                  link 2 CoG = o2
  //   o3 = (0, -(s + u), s)            link 3 CoG = o3 + c3 (-y0 axis): (0, -(s + u + c3), s)
  //                                    joint 3 axis = -y0
  //   o4 = (0, -(s + u), s + e)        link 4 CoG = o4
  //   o5 = (0, -(s + u + e), s + e + f)   link 5 CoG = o5 + c5 z0   joint 5 axis = z0
  //   o6 = (0, -(s + u + e - w), s + e + f)   link 6 CoG = o6
  //   o7 = o6 + (0, t, w)              link 7 CoG = o7 + c7 y0   joint 7 axis = y0
  // Holding torque about +z0 of a weight at y (lever along y0): gravity's moment is
  // (y y0) x (-m g0 x0) = m g0 y z0, so the holding torque is -m g0 (y - y_axis).
  // About -y0 (joint 3) of a weight at z beyond the axis: moment (dz z0) x (-m g0 x0) =
  // -m g0 dz y0 = +m g0 dz (-y0), so the holding torque is -m g0 dz.
  const double y2 = -s_off;
  const double y3 = -(s_off + upper + c3);
  const double y4 = -(s_off + upper);
  const double y5 = -(s_off + upper + e_off);
  const double y6 = -(s_off + upper + e_off - w_off);
  const double y7 = y6 + plate + c7;
  const double z3 = s_off;
  const double z4 = s_off + e_off;
  const double z5 = s_off + e_off + fore + c5;
  const double z6 = s_off + e_off + fore;
  const double z7 = s_off + e_off + fore + w_off;
  const double tau1 = -g0 * (m2 * y2 + m3 * y3 + m4 * y4 + m5 * y5 + m6 * y6 + m7 * y7);
  const double o3z = s_off;
  const double tau3 = -g0 * (m3 * (z3 - o3z) + m4 * (z4 - o3z) + m5 * (z5 - o3z) + m6 * (z6 - o3z) +
                             m7 * (z7 - o3z));
  const double o5y = -(s_off + upper + e_off);
  const double tau5 = -g0 * (m5 * (y5 - o5y) + m6 * (y6 - o5y) + m7 * (y7 - o5y));

  fs::ChainState<K1207iArm> s;
  REQUIRE(s.update(deg_vector(-90, 90, 0, -90, 0, -90, 0)));
  K1207iArm::JointVector tau;
  REQUIRE(fs::gravity_torques(s, tau));
  CHECK_THAT(tau[0], WithinAbs(tau1, 1e-10));
  CHECK_THAT(tau[1], WithinAbs(0.0, 1e-12));
  CHECK_THAT(tau[2], WithinAbs(tau3, 1e-10));
  CHECK_THAT(tau[3], WithinAbs(0.0, 1e-12));
  CHECK_THAT(tau[4], WithinAbs(tau5, 1e-10));
  CHECK_THAT(tau[5], WithinAbs(0.0, 1e-12));
  // Joint 7's axis is horizontal (y0) but link 7's CoG lies on it: no torque.
  CHECK_THAT(tau[6], WithinAbs(0.0, 1e-12));
  // The arm stretched out horizontally: joint 1 carries the largest torque of all.
  CHECK(tau.cwiseAbs().maxCoeff() == std::abs(tau[0]));
}
