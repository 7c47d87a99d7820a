/// \file
/// \brief The cabinet demonstration's robot, simulated: the Schunk LWA3 on the thesis' mobile-base
/// mounting (45° base tilt; see `SchunkLwa3Forward` for how it is read), an ATI Gamma on its last
/// joint and the Barrett hand after it, with the three fingertips placed by the BH8 finger
/// kinematics, plus the depth-camera latch estimate.
///
/// The arm is kinematic and position-controlled: each cycle the differential IK
/// (`DifferentialIk`, pose mode) turns the commanded end-effector pose into a joint step, and the
/// joints move a fraction dt / `servo_time` of it (a first-order servo lag, within the joint
/// velocity limits). The controller sees the joints with encoder noise. The sensor reads the
/// contact wrench plus the hand's weight, a constant bias and Gaussian noise (ATI Gamma range,
/// saturation flagged). Assumptions where nothing is published: the sensor frame is the flange
/// (frame 7); the palm is `palm_offset` along its z axis, turned 90° about z so that the sensor y
/// axis is the end-effector x axis (toward the fixed finger; the thesis' n_y alignment torque is
/// then the moment about the vertical); the hand's CoG is 60 mm along the sensor z axis, and stays
/// there when fingers 1 and 2 curl (their motion moves it by a few millimetres, not modelled).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/ik.hpp>
#include <forcesense/chain/kinematics.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/robots/barrett_bh8.hpp>
#include <forcesense/robots/schunk_lwa3.hpp>
#include <forcesense/sensors/six_axis.hpp>

#include "forcesense_sim/cabinet.hpp"
#include "forcesense_sim/random.hpp"

namespace forcesense::sim {

/// \brief The LWA3 as the cabinet demo mounts it here: the thesis' "base z axis at +45° to
/// Global z about Global y" read as the direction the arm extends (the other reading that
/// robots/schunk_lwa3.hpp names). With the reading of `SchunkLwa3::T_global_base_cabinet_demo()`
/// the arm hangs down and backwards at q = 0 and no palm-forward pose lies beyond x = 0.34 m
/// (400 000 random configurations sampled), so no cabinet in front of the robot could be
/// reached. Here the mounting flange is turned RotY(225°), which puts the arm's q = 0 direction
/// along (1, 0, 1)/sqrt2; gravity in frame 0 is then (g/sqrt2, 0, g/sqrt2).
struct SchunkLwa3Forward : robots::SchunkLwa3 {
  static constexpr std::string_view name = "schunk_lwa3_forward";  ///< identifier
  /// Gravity in D-H frame 0 for this mounting [m/s^2].
  static constexpr std::array<double, 3> gravity{
      units::standard_gravity * 0.5 * std::numbers::sqrt2, 0.0,
      units::standard_gravity * 0.5 * std::numbers::sqrt2};

  /// \brief Pose of D-H frame 0 in Global: the flange at (470, 0, 420) mm, RotY(225°), then
  /// `T_mount_base()`.
  [[nodiscard]] static Isometry3 T_global_base() noexcept {
    Isometry3 T = Isometry3::Identity();
    T.translate(Vector3(units::from_mm(470.0), 0.0, units::from_mm(420.0)));
    T.rotate(Eigen::AngleAxisd(units::from_deg(225.0), Vector3::UnitY()));
    return T * T_mount_base();
  }
};

/// \brief The LWA3 chain of the cabinet demo, tool = the palm.
using DoorArm = Chain<SchunkLwa3Forward>;

/// \brief Settings of the simulated robot.
struct DoorRigConfig {
  double cycle_period = 0.002;  ///< control period [s]
  double servo_time = 0.01;     ///< joint servo time constant [s]
  double encoder_sd = 2e-5;     ///< joint encoder noise [rad]
  double force_sd = 0.05;       ///< sensor force noise per axis [N]
  double moment_sd = 0.002;     ///< sensor moment noise per axis [N·m]
  double bias_force = 3.0;      ///< sensor bias per force axis, drawn in ±this [N]
  double bias_moment = 0.2;     ///< sensor bias per moment axis, drawn in ±this [N·m]
  double hand_mass = 1.2;       ///< Barrett BH8-262, robots/schunk_lwa3.md [kg]
  Vector3 hand_cog = Vector3(0.0, 0.0, 0.06);  ///< in the sensor frame (assumed) [m]
  double palm_offset = 0.12;              ///< sensor origin to palm centre along z (assumed) [m]
  double spread = units::from_deg(60.0);  ///< BH8 spread: fingers 120° apart
  double inner = units::from_deg(40.0);   ///< BH8 inner flexure (outer = inner / 3)
  double tip_radius = 0.012;              ///< rounded fingertip radius [m]
  /// Inner flexure of fingers 1 and 2 when the task curls them (`DoorRig::curl_pair`): the BH8's
  /// end of range, robots/barrett_bh8.md [rad]
  double curled_inner = units::from_deg(140.0);
  double finger_rate = 2.0;    ///< flexure rate of a moving finger (assumed; not published) [rad/s]
  double centring_gain = 0.0;  ///< the servo IK's null-space centring, per step
  double limit_margin = 0.1;   ///< the servo IK's joint-limit repulsion zone [rad]
};

/// \brief The depth camera's latch estimate: the true point plus an error of at most
/// `max_position` [m] (uniform direction, uniform size) and the face direction turned by at most
/// `max_angle` [rad] about the vertical (uniform).
struct VisionEstimate {
  Vector3 latch = Vector3::Zero();       ///< estimated latch point, world [m]
  Vector3 into_face = Vector3::UnitX();  ///< estimated inward face normal (horizontal unit)
  double position_error = 0.0;           ///< the error drawn [m]
  double angle_error = 0.0;              ///< the error drawn [rad]
};

/// \brief Draws the vision estimate of `cabinet` (see `VisionEstimate`).
inline VisionEstimate estimate_latch(const Cabinet& cabinet,
                                     Random& rng,
                                     double max_position,
                                     double max_angle) {
  VisionEstimate v;
  Vector3 dir(rng.normal(), rng.normal(), rng.normal());
  dir.normalize();
  v.position_error = rng.uniform(0.0, max_position);
  v.latch = cabinet.params().latch + v.position_error * dir;
  v.angle_error = rng.uniform(-max_angle, max_angle);
  v.into_face = Eigen::AngleAxisd(v.angle_error, Vector3::UnitZ()) * cabinet.into_face();
  return v;
}

/// \brief Where the door task starts (the demo's first command): the palm `back` [m] in front of
/// the latch along the face normal and `drop` [m] below it, palm toward the face, fixed finger up.
struct DoorStart {
  double back = 0.25;  ///< palm centre's distance in front of the latch [m]
  double drop = 0.05;  ///< palm centre's height below the latch [m]
};

/// \brief The palm orientation the door task uses: palm normal (z) along `into`, fixed finger (x)
/// up. `into` must be a horizontal unit vector.
/// \param[in] into the direction the palm faces, world
/// \return the rotation, world from palm
inline Matrix3 palm_facing(const Vector3& into) {
  Matrix3 R;
  R.col(2) = into;
  R.col(0) = Vector3::UnitZ();
  R.col(1) = into.cross(Vector3::UnitZ());
  return R;
}

/// \brief The palm pose `start` describes for a latch at `latch` and an inward face normal `into`
/// (its vertical part is ignored).
/// \param[in] latch the latch point, world [m]
/// \param[in] into  inward face normal, world (not vertical)
/// \param[in] start the offsets
/// \return the palm pose, world [m]
inline Isometry3 task_start_pose(const Vector3& latch,
                                 const Vector3& into,
                                 const DoorStart& start) {
  const Vector3 in = Vector3(into.x(), into.y(), 0.0).normalized();
  Isometry3 T = Isometry3::Identity();
  T.linear() = palm_facing(in);
  T.translation() = latch - start.back * in - start.drop * Vector3::UnitZ();
  return T;
}

/// \brief Fingertip sphere centres in the BH8 palm frame W from the hand's kinematics
/// (robots/barrett_bh8.md): spread for fingers 1 and 2, the inner flexure `pair_inner` for them
/// and `inner` for the fixed finger 3, each outer joint at a third of its inner one; each centre is
/// the tip frame moved back by the tip radius.
inline std::array<Vector3, 3> bh8_fingertips(double spread,
                                             double inner,
                                             double tip_radius,
                                             double pair_inner) {
  std::array<Vector3, 3> tips;
  const auto tip = [&](const auto& chain_tag, const auto& q) {
    using C = std::decay_t<decltype(chain_tag)>;
    ChainState<C> s;
    (void)s.update(q);
    const Isometry3& T = s.T_base_body(C::flange);
    // The pad faces the tip frame's x axis (along the last link); the centre sits behind it.
    return Vector3(T.translation() - tip_radius * T.linear().col(0));
  };
  using F1 = Chain<robots::BarrettBh8Finger<1>>;
  using F2 = Chain<robots::BarrettBh8Finger<2>>;
  using F3 = Chain<robots::BarrettBh8Finger<3>>;
  tips[0] = tip(F1{}, F1::JointVector(spread, pair_inner, pair_inner / 3.0));
  tips[1] = tip(F2{}, F2::JointVector(spread, pair_inner, pair_inner / 3.0));
  tips[2] = tip(F3{}, F3::JointVector(inner, inner / 3.0));
  return tips;
}

/// \brief The door task's path as the placement search checks it (`DoorOpening`'s steps 4 and 5):
/// the grasp point on the door's arc from closed to `open_angle`, with the palm facing the door up
/// to `ajar_angle` (the pull) and turning by `palm_turn` of the door's turn beyond it (step 5,
/// `DoorConfig::open_turn`).
struct DoorPath {
  double open_angle = units::from_deg(90.0);  ///< the opening the path goes to [rad]
  double ajar_angle = units::from_deg(5.0);   ///< where the pull hands over to step 5 [rad]
  double palm_turn = 1.0;                     ///< the palm's turn per door turn past `ajar_angle`
  double standoff = 0.1;  ///< fingertip 3's distance from the face before the approach [m]
  /// The hand's turn about the palm normal from the latch on, signed about the normal into the
  /// face (a knob turned by its lever: the task turns the hand about the knob's axis) [rad]
  double palm_roll = 0.0;
  double roll_rise = 0.0;  ///< fingertip 3's rise with that turn [m]

  /// \brief The palm pose facing `into` (horizontal unit) that puts fingertip 3 (`tip3`, palm
  /// frame) at `tip`, both turned and raised by the fraction `rolled` of the roll.
  [[nodiscard]] Isometry3 palm_pose(const Vector3& tip,
                                    const Vector3& into,
                                    double rolled,
                                    const Vector3& tip3) const {
    Isometry3 T = Isometry3::Identity();
    T.linear() = Eigen::AngleAxisd(rolled * palm_roll, into) * palm_facing(into);
    T.translation() = tip + rolled * roll_rise * Vector3::UnitZ() - T.linear() * tip3;
    return T;
  }

  /// \brief The palm's turn from facing the closed door when the door is at `door` [rad].
  [[nodiscard]] double palm_angle(double door) const noexcept {
    return door <= ajar_angle ? door : ajar_angle + palm_turn * (door - ajar_angle);
  }
};

/// \brief Where the operator parks the mobile base for one door (the thesis' assumption "the task
/// lies inside the arm's dexterous workspace"), as the latch point in Global; see
/// `dexterous_latch`.
struct Placement {
  Vector3 latch = Vector3::Zero();  ///< latch point in Global for the door's height [m]
  double margin = 0.0;     ///< smallest shoulder-to-wrist distance margin along the path [m]
  double clearance = 0.0;  ///< the shoulder's horizontal distance from the door's swept sector [m]
  bool followed = false;   ///< the rig followed the path from here (`follows_door_path`)
};

/// \brief Reachability search for one door: the latch position (x, y at the door's latch height)
/// whose task path keeps the LWA3's wrist centre deepest inside the shell the arm reaches.
///
/// The LWA3's shoulder, elbow and wrist axes intersect (robots/schunk_lwa3_dh.csv, all a = 0), so
/// the wrist centre's distance from the shoulder is set by the elbow alone: between
/// sqrt(l3^2 + l5^2 + 2 l3 l5 cos q4_max) (elbow at its limit) and l3 + l5 (straight), with
/// l3 = |d3|, l5 = |d5| and q4_max the elbow limit; joints 1-3 and 5-7 then orient the arm and the
/// hand. The path: the task's start pose (`start`), fingertip 3 at the closed door
/// `path.standoff` [m] in front of the latch and on the face, then on the door's arc as `path`
/// describes it (as `DoorOpening` commands it), for the face direction the cabinet has. The
/// wrist centre sits at a fixed point of the palm frame (it is on joint 7's axis), found from the
/// chain. The search takes a 1 cm grid ahead of the shoulder (up to 1.2 m ahead, +-1.2 m across)
/// and ranks the points by their smallest margin to either end of the shell, among the points where
/// the door's swept sector (radius plus the free edge, 0 to `path.open_angle`) keeps `clear` from
/// the shoulder's vertical line. Joint limits other than the elbow's are not part of the shell;
/// instead the best candidates, in order, are run through `follows_door_path` (at most `max_tries`,
/// skipping any within 15 cm of one that failed) and the first that the rig follows is returned
/// (the best of the shell if none).
///
/// \param[in] config     the rig's settings (palm offset, fingers)
/// \param[in] cabinet    the door (radius, hinge side, swing, face yaw, latch height, free edge)
/// \param[in] path       the task's path
/// \param[in] clear      distance kept between the shoulder and the door's swept sector [m]
/// \param[in] max_tries  candidates checked with `follows_door_path`
/// \param[in] start      where the task starts, relative to the latch
/// \return the best latch point with its margin and clearance
inline Placement dexterous_latch(const DoorRigConfig& config,
                                 const CabinetParams& cabinet,
                                 const DoorPath& path,
                                 double clear = 0.05,
                                 int max_tries = 30,
                                 const DoorStart& start = {});

/// \brief True when the rig, built at the task's start pose (`start`), follows a straight line to
/// fingertip 3 `path.standoff` [m] in front of the closed door's latch with the palm facing it,
/// the approach to the face and the door's arc as `path` describes it, every cycle within 5 mm
/// (the `dexterous_latch` check; no contact forces, the path is commanded directly).
/// \param[in] config  the rig's settings
/// \param[in] cabinet the door, placed
/// \param[in] path    the task's path
/// \param[in] start   where the rig starts, relative to the latch
/// \return true when every cycle was followed
inline bool follows_door_path(const DoorRigConfig& config,
                              const CabinetParams& cabinet,
                              const DoorPath& path,
                              const DoorStart& start = {});

/// \brief The simulated robot (see the file comment).
class DoorRig {
 public:
  using State = ChainState<DoorArm>;         ///< chain state
  using Wrist = SixAxisWrist<DoorArm>;       ///< the sensor policy
  using JointVector = DoorArm::JointVector;  ///< joints

  /// \brief Builds the robot with its end effector at `T_world_ee` (joints found by iterating
  /// the differential IK from a configuration with the palm forward).
  /// \param[in] config     the settings
  /// \param[in] T_world_ee start pose of the palm, world [m]
  /// \param[in] seed       random seed of the bias and the noise
  /// \return the robot, or an error when the IK cannot reach the pose
  static Expected<DoorRig> make(const DoorRigConfig& config,
                                const Isometry3& T_world_ee,
                                std::uint64_t seed) {
    DoorRig r(config, seed);
    IkOptions o;
    o.cycle_period = 1.0;
    auto ik = DifferentialIk<DoorArm>::make(o);
    if (!ik) {
      return ik.error();
    }
    State s(r.chain_);
    const Isometry3 T_base = r.chain_.T_world_base.inverse() * T_world_ee;
    // Seeds: the closest of 4000 random configurations (fixed stream), refined by the IK.
    Random pick(20261215);
    std::vector<std::pair<double, JointVector>> seeds;
    Vector6 weight;
    weight << 1.0, 1.0, 1.0, 0.3, 0.3, 0.3;
    for (int k = 0; k < 4000; ++k) {
      JointVector q;
      for (int i = 0; i < DoorArm::dof; ++i) {
        const auto& l = DoorArm::RobotType::limits[static_cast<std::size_t>(i)];
        q(i) = pick.uniform(0.9 * l.lower, 0.9 * l.upper);
      }
      (void)s.update(q);
      seeds.emplace_back(ik->pose_error(s, T_base).cwiseProduct(weight).norm(), q);
    }
    std::partial_sort(seeds.begin(), seeds.begin() + 10, seeds.end(),
                      [](const auto& a, const auto& b) { return a.first < b.first; });
    // Of the seeds that converge, the configuration farthest from the joint limits (the smallest
    // distance to a limit as a fraction of the joint's range): the arm then has room on the path.
    double best = -1.0;
    for (int j = 0; j < 10; ++j) {
      JointVector q = seeds[static_cast<std::size_t>(j)].second;
      for (int i = 0; i < 200; ++i) {
        (void)s.update(q);
        const auto st = ik->toward(s, T_base, IkMode::pose);
        if (!st.ok()) {
          break;
        }
        q += 0.7 * st.dq;
      }
      (void)s.update(q);
      if (ik->pose_error(s, T_base).norm() > 1e-4) {
        continue;
      }
      double room = std::numeric_limits<double>::infinity();
      for (int i = 0; i < DoorArm::dof; ++i) {
        const auto& l = DoorArm::RobotType::limits[static_cast<std::size_t>(i)];
        room = std::min(room, std::min(q(i) - l.lower, l.upper - q(i)) / (l.upper - l.lower));
      }
      if (room > best) {
        best = room;
        r.q_ = q;
        r.state_ = s;
      }
    }
    if (best >= 0.0) {
      return r;
    }
    return make_error(Errc::not_converged, "door rig: the arm cannot reach the start pose");
  }

  /// \brief The chain a rig with `config` uses (mount: `SchunkLwa3Forward`; tool: the palm).
  /// \param[in] config the settings
  /// \return the chain
  [[nodiscard]] static DoorArm chain_for(const DoorRigConfig& config) { return make_chain(config); }

  /// \brief Fingertip centres in the palm (end-effector) frame for `config` [m].
  /// \param[in] config     the settings
  /// \param[in] pair_inner inner flexure of fingers 1 and 2 (default: `config.inner`) [rad]
  /// \return the three centres (index 2: the fixed finger)
  [[nodiscard]] static std::array<Vector3, 3> fingertips_for(
      const DoorRigConfig& config, double pair_inner = std::numeric_limits<double>::quiet_NaN()) {
    // The BH8 palm frame W has the fixed finger along +y; the end-effector frame has it along +x.
    const Matrix3 R_ee_w =
        Eigen::AngleAxisd(-std::numbers::pi / 2.0, Vector3::UnitZ()).toRotationMatrix();
    auto tips = bh8_fingertips(config.spread, config.inner, config.tip_radius,
                               std::isnan(pair_inner) ? config.inner : pair_inner);
    for (auto& t : tips) {
      t = R_ee_w * t;
    }
    return tips;
  }

  /// \brief The chain (mount: the thesis' cabinet-demo base; tool: the palm).
  [[nodiscard]] const DoorArm& chain() const noexcept { return chain_; }

  /// \brief The sensor as mounted, with the true hand mass (range: ATI Gamma SI-130-10).
  [[nodiscard]] const Wrist& wrist() const noexcept { return wrist_; }

  /// \brief Fingertip centres in the palm frame [m] (fingers 1 and 2 as they are now).
  [[nodiscard]] const std::array<Vector3, 3>& tips_ee() const noexcept { return tips_; }

  /// \brief Curls fingers 1 and 2 to `DoorRigConfig::curled_inner` (true) or opens them back to
  /// `DoorRigConfig::inner` (false); they move at `finger_rate` during the following `follow()`
  /// cycles, the fixed finger stays.
  void curl_pair(bool curled) noexcept { pair_goal_ = curled ? c_.curled_inner : c_.inner; }

  /// \brief Inner flexure of fingers 1 and 2 now [rad].
  [[nodiscard]] double pair_inner() const noexcept { return pair_inner_; }

  /// \brief True joints [rad].
  [[nodiscard]] const JointVector& q() const noexcept { return q_; }

  /// \brief True palm pose, world [m].
  [[nodiscard]] Isometry3 T_world_ee() const noexcept {
    return chain_.T_world_base * state_.T_base_body(DoorArm::tool);
  }

  /// \brief True fingertip centres, world [m].
  [[nodiscard]] std::array<Vector3, 3> tips_world() const noexcept {
    const Isometry3 T = T_world_ee();
    return {T * tips_[0], T * tips_[1], T * tips_[2]};
  }

  /// \brief True when the last IK step was refused (singular or bad input).
  [[nodiscard]] bool ik_failed() const noexcept { return ik_failed_; }

  /// \brief One servo cycle toward the commanded palm pose (and of the fingers toward
  /// `curl_pair`'s goal).
  /// \param[in] T_world_target commanded palm pose, world [m]
  void follow(const Isometry3& T_world_target) noexcept {
    if (pair_inner_ != pair_goal_) {
      const double step = c_.finger_rate * c_.cycle_period;
      pair_inner_ += std::clamp(pair_goal_ - pair_inner_, -step, step);
      tips_ = fingertips_for(c_, pair_inner_);
    }
    const Isometry3 T_base = chain_.T_world_base.inverse() * T_world_target;
    const auto st = ik_.toward(state_, T_base, IkMode::pose);
    ik_failed_ = !st.ok();
    if (st.ok()) {
      q_ += std::min(1.0, c_.cycle_period / c_.servo_time) * st.dq;
      (void)state_.update(q_);
    }
  }

  /// \brief The cabinet's forces on the fingertips this cycle (updates the cabinet), then the
  /// sensor's reading of them.
  /// \param[in,out] cabinet the cabinet
  /// \param[in]     stamp   time [s]
  /// \return the sample (sensor frame)
  Wrist::Sample touch_and_sense(Cabinet& cabinet, double stamp) {
    const auto tips = tips_world();
    cabinet.step(tips, c_.tip_radius, tip_force_);
    const Isometry3 T_w_s = chain_.T_world_base * wrist_.T_base_sensor(state_);
    Vector3 f = Vector3::Zero();
    Vector3 n = Vector3::Zero();
    for (std::size_t i = 0; i < 3; ++i) {
      f += tip_force_[i];
      n += (tips[i] - T_w_s.translation()).cross(tip_force_[i]);
    }
    contact_ = Wrench{f, n};
    const Vector3 weight = c_.hand_mass * Vector3(0.0, 0.0, -units::standard_gravity);
    f += weight;
    n += (T_w_s.linear() * c_.hand_cog).cross(weight);
    Wrist::Sample s;
    s.value.head<3>() = T_w_s.linear().transpose() * f;
    s.value.tail<3>() = T_w_s.linear().transpose() * n;
    s.value += bias_;
    for (int i = 0; i < 6; ++i) {
      s.value(i) += (i < 3 ? c_.force_sd : c_.moment_sd) * rng_.normal();
    }
    s.stamp = stamp;
    s.sequence = sequence_++;
    return s;
  }

  /// \brief The joints as the encoders report them [rad].
  JointVector measured_q() {
    JointVector q = q_;
    for (int i = 0; i < DoorArm::dof; ++i) {
      q(i) += c_.encoder_sd * rng_.normal();
    }
    return q;
  }

  /// \brief The last contact wrench on the hand (world axes, moment about the sensor) [N, N·m].
  [[nodiscard]] const Wrench& contact() const noexcept { return contact_; }

  /// \brief The last contact force on each fingertip, world [N].
  [[nodiscard]] const std::array<Vector3, 3>& tip_forces() const noexcept { return tip_force_; }

 private:
  DoorRig(const DoorRigConfig& c, std::uint64_t seed)
      : c_(c), rng_(seed), ik_(make_ik(c)), state_(make_chain(c)) {
    chain_ = make_chain(c);
    wrist_ = *Wrist::make(DoorArm::flange, Isometry3::Identity(), ati_gamma_si_130_10,
                          ToolLoad{c.hand_mass, c.hand_cog});
    tips_ = fingertips_for(c);
    pair_inner_ = c.inner;
    pair_goal_ = c.inner;
    for (int i = 0; i < 6; ++i) {
      const double b = i < 3 ? c.bias_force : c.bias_moment;
      bias_(i) = rng_.uniform(-b, b);
    }
  }

  static DoorArm make_chain(const DoorRigConfig& c) {
    DoorArm chain;
    chain.T_world_base = SchunkLwa3Forward::T_global_base();
    Isometry3 T = Isometry3::Identity();
    T.translate(Vector3(0.0, 0.0, c.palm_offset));
    T.rotate(Eigen::AngleAxisd(std::numbers::pi / 2.0, Vector3::UnitZ()));
    chain.T_flange_tool = T;
    return chain;
  }

  static DifferentialIk<DoorArm> make_ik(const DoorRigConfig& c) {
    IkOptions o;
    o.cycle_period = c.cycle_period;
    o.centring_gain = c.centring_gain;
    o.limit_margin = c.limit_margin;
    return *DifferentialIk<DoorArm>::make(o);
  }

  DoorRigConfig c_;
  Random rng_;
  DifferentialIk<DoorArm> ik_;
  DoorArm chain_;
  State state_;
  Wrist wrist_;
  std::array<Vector3, 3> tips_{};
  JointVector q_ = JointVector::Zero();
  Vector6 bias_ = Vector6::Zero();
  std::array<Vector3, 3> tip_force_{};
  Wrench contact_{};
  std::uint32_t sequence_ = 0;
  double pair_inner_ = 0.0;
  double pair_goal_ = 0.0;
  bool ik_failed_ = false;
};

inline bool follows_door_path(const DoorRigConfig& config,
                              const CabinetParams& cabinet,
                              const DoorPath& path,
                              const DoorStart& start) {
  const Cabinet door(cabinet);
  const Vector3 into = door.into_face();
  const Vector3 t0 = door.hinge_to_latch();
  const Vector3 n0 = -into;
  const Vector3 tip3 = DoorRig::fingertips_for(config)[2];
  const double swing = swing_sign(cabinet);
  const auto pose = [&](double th, double back, double rolled) {
    const Vector3 t = door_along(t0, n0, swing, th);
    const Vector3 n = door_normal(t0, n0, swing, th);
    Vector3 tip = door.hinge() + cabinet.radius * t + (config.tip_radius + back) * n;
    tip.z() = cabinet.latch.z();
    return path.palm_pose(tip, -door_normal(t0, n0, swing, path.palm_angle(th)), rolled, tip3);
  };
  const Isometry3 T_start = task_start_pose(cabinet.latch, into, start);
  auto rig = DoorRig::make(config, T_start, 0);
  if (!rig) {
    return false;
  }
  const double dt = config.cycle_period;
  const double speed = 0.1;  // [m/s], faster than the task: the joints' path is what matters
  const auto followed = [&](const Isometry3& T) {
    rig->follow(T);
    return !rig->ik_failed() && (rig->T_world_ee().translation() - T.translation()).norm() <= 0.005;
  };
  // The start and the stand-off pose share the palm's orientation: a straight line between them.
  const double standoff = path.standoff;
  const double open_angle = path.open_angle;
  const Isometry3 T_stand = pose(0.0, standoff, 0.0);
  const Vector3 move = T_stand.translation() - T_start.translation();
  int n = static_cast<int>(std::ceil(move.norm() / (speed * dt)));
  for (int k = 1; k <= n; ++k) {
    Isometry3 T = T_stand;
    T.translation() = T_start.translation() + (static_cast<double>(k) / n) * move;
    if (!followed(T)) {
      return false;
    }
  }
  n = static_cast<int>(std::ceil(standoff / (speed * dt)));
  for (int k = 1; k <= n + 20; ++k) {
    const double back = standoff * std::max(0.0, 1.0 - static_cast<double>(k) / n);
    rig->follow(pose(0.0, back, 0.0));
  }
  // The latch: the hand turns by palm_roll (a knob), in 1 s.
  n = path.palm_roll == 0.0 ? 0 : static_cast<int>(std::ceil(1.0 / dt));
  for (int k = 1; k <= n; ++k) {
    if (!followed(pose(0.0, 0.0, static_cast<double>(k) / n))) {
      return false;
    }
  }
  n = static_cast<int>(std::ceil(open_angle * cabinet.radius / (speed * dt)));
  for (int k = 0; k <= n + 20; ++k) {
    if (!followed(pose(open_angle * std::min(1.0, static_cast<double>(k) / n), 0.0, 1.0))) {
      return false;
    }
  }
  return true;
}

inline Placement dexterous_latch(const DoorRigConfig& config,
                                 const CabinetParams& cabinet,
                                 const DoorPath& path,
                                 double clear,
                                 int max_tries,
                                 const DoorStart& start) {
  using Robot = SchunkLwa3Forward;
  const double l3 = std::abs(Robot::links[2].d);
  const double l5 = std::abs(Robot::links[4].d);
  const double q4 = Robot::limits[3].upper;
  const double d_min = std::sqrt(l3 * l3 + l5 * l5 + 2.0 * l3 * l5 * std::cos(q4));
  const double d_max = l3 + l5;
  DoorArm chain = DoorRig::chain_for(config);
  ChainState<DoorArm> s(chain);
  (void)s.update(DoorArm::JointVector::Zero());
  const Isometry3& T_tool = s.T_base_body(DoorArm::tool);
  const Vector3 wrist_tool = T_tool.inverse() * s.T_base_body(6).translation();
  const Vector3 shoulder = chain.T_world_base.translation();
  const Vector3 tip3 = DoorRig::fingertips_for(config)[2];
  const double R_door = cabinet.radius + cabinet.edge_margin;
  const Vector3 into0(std::cos(cabinet.face_yaw), std::sin(cabinet.face_yaw), 0.0);
  const Vector3 n0 = -into0;
  const Vector3 across = into0.cross(Vector3::UnitZ());
  const Vector3 t0 = cabinet.hinge_left ? across : Vector3(-across);
  const double swing = swing_sign(cabinet);
  // Wrist centres along the path relative to the latch point (they do not depend on it).
  std::vector<Vector3> rel;
  const auto palm_at = [&](const Vector3& tip, const Vector3& into, double rolled) {
    return Vector3(path.palm_pose(tip, into, rolled, tip3) * wrist_tool);
  };
  rel.push_back(task_start_pose(Vector3::Zero(), into0, start) * wrist_tool);
  const double open_angle = path.open_angle;
  rel.push_back(palm_at(-(path.standoff + config.tip_radius) * into0, into0, 0.0));
  const int n_arc = 46;
  for (int k = 0; k < n_arc; ++k) {
    const double th = open_angle * k / (n_arc - 1);
    const Vector3 t = door_along(t0, n0, swing, th);
    const Vector3 n = door_normal(t0, n0, swing, th);
    const Vector3 tip = -cabinet.radius * t0 + cabinet.radius * t + config.tip_radius * n;
    rel.push_back(palm_at(tip, -door_normal(t0, n0, swing, path.palm_angle(th)), 1.0));
  }
  std::vector<Placement> candidates;
  for (int i = 0; i <= 120; ++i) {
    for (int j = -120; j <= 120; ++j) {
      const Vector3 L(shoulder.x() + 0.01 * i, shoulder.y() + 0.01 * j, cabinet.latch.z());
      // The shoulder's horizontal distance from the swept sector about the hinge.
      Vector3 d = shoulder - (L - cabinet.radius * t0);
      d.z() = 0.0;
      const double u = d.dot(t0);
      const double v = swing * d.dot(n0);  // toward the side the door swings to
      const double phi = std::atan2(v, u);
      const double rho = std::hypot(u, v);
      double gap = 0.0;
      if (phi >= 0.0 && phi <= open_angle) {
        gap = rho - R_door;
      } else {
        gap = std::numeric_limits<double>::infinity();
        for (const double a : {0.0, open_angle}) {
          const double eu = std::cos(a);
          const double ev = std::sin(a);
          const double along = std::clamp(u * eu + v * ev, 0.0, R_door);
          gap = std::min(gap, std::hypot(u - along * eu, v - along * ev));
        }
      }
      if (gap < clear) {
        continue;
      }
      double m = std::numeric_limits<double>::infinity();
      for (const Vector3& w : rel) {
        const double dist = (L + w - shoulder).norm();
        m = std::min({m, dist - d_min, d_max - dist});
      }
      if (m > 0.0) {
        candidates.push_back({L, m, gap});
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Placement& a, const Placement& b) { return a.margin > b.margin; });
  // The shell leaves the other joints' limits out: follow the path with the rig's IK from the
  // best candidate on, skipping those near a candidate that failed.
  std::vector<Vector3> failed;
  Placement fallback = candidates.empty() ? Placement{} : candidates.front();
  int tried = 0;
  for (const Placement& p : candidates) {
    if (tried >= max_tries) {
      break;
    }
    bool near_failed = false;
    for (const Vector3& f : failed) {
      near_failed = near_failed || (f - p.latch).norm() < 0.15;
    }
    if (near_failed) {
      continue;
    }
    ++tried;
    CabinetParams c = cabinet;
    c.latch = p.latch;
    if (follows_door_path(config, c, path, start)) {
      Placement found = p;
      found.followed = true;
      return found;
    }
    failed.push_back(p.latch);
  }
  return fallback;
}

/// \brief Where to park the base for one door and how far the palm turns in step 5.
struct DoorPlan {
  Placement placement;     ///< where the operator parks the base
  double palm_turn = 1.0;  ///< `DoorPath::palm_turn` (the task's `DoorConfig::open_turn`)
};

/// \brief The palm turn and placement for one door: `dexterous_latch` for `path` with each of
/// `turns` as its `palm_turn`; of the placements the rig follows, the one with the largest margin
/// (ties: the earlier turn). With none followed, the first turn's best of the shell.
/// \param[in] config  the rig's settings
/// \param[in] cabinet the door
/// \param[in] path    the task's path (its `palm_turn` is replaced by each of `turns`)
/// \param[in] turns   palm turns to try, each in [0, 1]; not empty
/// \return the plan
inline DoorPlan plan_door(const DoorRigConfig& config,
                          const CabinetParams& cabinet,
                          DoorPath path,
                          std::span<const double> turns) {
  DoorPlan best;
  bool first = true;
  for (const double turn : turns) {
    path.palm_turn = turn;
    const Placement p = dexterous_latch(config, cabinet, path);
    const bool better =
        p.followed && (!best.placement.followed || p.margin > best.placement.margin);
    if (first || better) {
      best = {p, turn};
      first = false;
    }
  }
  return best;
}

/// \brief `cabinet` as the base ends up parked for `placement`: the latch at the placement's point
/// plus a parking error, uniform in +-`parking_error` [m] along x and y.
/// \param[in]     cabinet       the door
/// \param[in]     placement     where the operator means to park (`dexterous_latch`)
/// \param[in,out] rng           the stream (two draws)
/// \param[in]     parking_error bound of the parking error per axis [m]
/// \return the cabinet, placed
inline CabinetParams parked(const CabinetParams& cabinet,
                            const Placement& placement,
                            Random& rng,
                            double parking_error) {
  CabinetParams c = cabinet;
  c.latch.x() = placement.latch.x() + rng.uniform(-parking_error, parking_error);
  c.latch.y() = placement.latch.y() + rng.uniform(-parking_error, parking_error);
  return c;
}

/// \brief A random cabinet (`random_cabinet`) placed where the operator parks the base for it:
/// the latch at `dexterous_latch` for this door plus a parking error, uniform in
/// +-`parking_error` [m] along x and y.
/// \param[in,out] rng           the stream (the cabinet, then the parking error)
/// \param[in]     config        the rig's settings
/// \param[in]     path          the task's path
/// \param[in]     parking_error bound of the parking error per axis [m]
/// \return the cabinet
inline CabinetParams random_cabinet_in_reach(Random& rng,
                                             const DoorRigConfig& config,
                                             const DoorPath& path,
                                             double parking_error = 0.02) {
  const CabinetParams c = random_cabinet(rng);
  return parked(c, dexterous_latch(config, c, path), rng, parking_error);
}

}  // namespace forcesense::sim
