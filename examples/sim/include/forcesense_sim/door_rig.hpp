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
/// then the moment about the vertical); the hand's CoG is 60 mm along the sensor z axis.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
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

/// \brief Fingertip sphere centres in the palm (end-effector) frame from the BH8 kinematics
/// (robots/barrett_bh8.md): spread for fingers 1 and 2, the inner flexure for all three, the
/// outer joint at a third of it; each centre is the tip frame moved back by the tip radius.
inline std::array<Vector3, 3> bh8_fingertips(double spread, double inner, double tip_radius) {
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
  tips[0] = tip(F1{}, F1::JointVector(spread, inner, inner / 3.0));
  tips[1] = tip(F2{}, F2::JointVector(spread, inner, inner / 3.0));
  tips[2] = tip(F3{}, F3::JointVector(inner, inner / 3.0));
  return tips;
}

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
      if (ik->pose_error(s, T_base).norm() <= 1e-4) {
        r.q_ = q;
        r.state_ = s;
        return r;
      }
    }
    return make_error(Errc::not_converged, "door rig: the arm cannot reach the start pose");
  }

  /// \brief The chain (mount: the thesis' cabinet-demo base; tool: the palm).
  [[nodiscard]] const DoorArm& chain() const noexcept { return chain_; }

  /// \brief The sensor as mounted, with the true hand mass (range: ATI Gamma SI-130-10).
  [[nodiscard]] const Wrist& wrist() const noexcept { return wrist_; }

  /// \brief Fingertip centres in the palm frame [m].
  [[nodiscard]] const std::array<Vector3, 3>& tips_ee() const noexcept { return tips_; }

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

  /// \brief One servo cycle toward the commanded palm pose.
  /// \param[in] T_world_target commanded palm pose, world [m]
  void follow(const Isometry3& T_world_target) noexcept {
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
    // The BH8 palm frame W has the fixed finger along +y; the end-effector frame has it along +x.
    const Matrix3 R_ee_w =
        Eigen::AngleAxisd(-std::numbers::pi / 2.0, Vector3::UnitZ()).toRotationMatrix();
    tips_ = bh8_fingertips(c.spread, c.inner, c.tip_radius);
    for (auto& t : tips_) {
      t = R_ee_w * t;
    }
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
    o.centring_gain = 0.0;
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
  bool ik_failed_ = false;
};

}  // namespace forcesense::sim
