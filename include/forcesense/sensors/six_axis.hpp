/// \file
/// \brief `SixAxisWrist`: a six-axis force/torque sensor mounted on a body of the chain, with a
/// tool downstream; models `SixAxisSensor`. Named range presets for the ATI Gamma.
///
/// What the sensor measures: the wrench that everything downstream of it (the tool, the payload,
/// contacts on them, and any links beyond its mounting body) exerts on it, expressed in the
/// sensor frame with the moment about the sensor origin, as [fx, fy, fz, nx, ny, nz] [N, N·m].
/// At rest that is the sum of the downstream weights and contact forces, each moved to the
/// sensor origin. This is the convention of the thesis' wrist sensor model (tool weight in the
/// sensor frame) and of KDL's wrench transform; a device whose signs differ is matched once in
/// its calibration matrix, not here.
///
/// \code
///   using Arm = forcesense::Chain<forcesense::robots::SchunkLwa3>;
///   auto wrist = forcesense::SixAxisWrist<Arm>::make(Arm::flange, T_flange_sensor,
///                                                    forcesense::ati_gamma_si_130_10,
///                                                    {1.45, forcesense::Vector3(0, 0, 0.06)});
///   if (!wrist) { std::puts(wrist.error().message.c_str()); return; }
///   const auto predicted = wrist->internal(state, payload);      // per cycle
/// \endcode
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dynamics.hpp>
#include <forcesense/chain/motion.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/core/spatial.hpp>
#include <forcesense/core/status.hpp>
#include <forcesense/core/units.hpp>
#include <forcesense/sensors/concepts.hpp>

namespace forcesense {

/// \brief Per-axis measuring range of a six-axis sensor: a reading whose magnitude reaches
/// the range is flagged `saturated`.
struct SixAxisRange {
  /// [fx, fy, fz] [N] then [nx, ny, nz] [N·m], all > 0.
  std::array<double, 6> limit_fn{};
};

/// \brief ATI Gamma SI-130-10: 130, 130, 400 N; 10, 10, 10 N·m.
/// Source: shared/data/sensors/ati_gamma.csv (manufacturer's naming SI-Fxy-Txyz; the Fz figure
/// is the commonly cited one). Prefer the device's own `cfgmr` (Net F/T HTTP API) at run time.
inline constexpr SixAxisRange ati_gamma_si_130_10{{130.0, 130.0, 400.0, 10.0, 10.0, 10.0}};

/// \brief ATI Gamma US-30-100: 30, 30, 100 lbf; 100, 100, 100 in·lbf, converted to SI.
/// Source: shared/data/sensors/ati_gamma.csv (Fz marked unconfirmed there). Prefer the device's
/// own `cfgmr` at run time.
inline constexpr SixAxisRange ati_gamma_us_30_100{
    {units::from_lbf(30.0), units::from_lbf(30.0), units::from_lbf(100.0), units::from_inlbf(100.0),
     units::from_inlbf(100.0), units::from_inlbf(100.0)}};

/// \brief Mass carried by the sensor between itself and the chain's tool frame (hand, gripper,
/// adapter plates): its weight is part of `internal()`.
///
/// The inertia tensor is read only by the in-motion `internal(state, motion, payload)`; it
/// defaults to zero (a point mass), so `ToolLoad{mass, cog}` keeps its meaning.
struct ToolLoad {
  double mass = 0.0;                      ///< [kg], >= 0
  Vector3 cog_sensor = Vector3::Zero();   ///< centre of gravity, in the sensor frame [m]
  Matrix3 inertia_cog = Matrix3::Zero();  ///< inertia about the CoG, sensor axes [kg·m²],
                                          ///< symmetric; zero: a point mass
};

/// \brief Maps an ATI Net F/T RDT status word to sample flags.
///
/// Zero is healthy. Any nonzero word other than a latched monitor condition (0x00010000) is a
/// device fault; 0x00020000 (transducer saturation or A/D error) also sets `saturated`.
/// Source: shared/data/sensors/ati_netft_rdt.md (bit map from a third-party client,
/// unconfirmed against ATI manual 9620-05-NET FT; the "any other nonzero word is a fault" rule
/// keeps that uncertainty on the safe side).
/// \param[in] status_word the RDT record's `status` field (host byte order)
/// \return the flags to OR into `SensorSample::status`
/// \note Real-time: noexcept, no allocation.
constexpr HealthFlags netft_status_flags(std::uint32_t status_word) noexcept {
  constexpr std::uint32_t monitor_latched = 0x00010000U;
  constexpr std::uint32_t saturation = 0x00020000U;
  HealthFlags s;
  if ((status_word & monitor_latched) != 0U) {
    s.set(HealthFlag::monitor_latched);
  }
  if ((status_word & ~monitor_latched) != 0U) {
    s.set(HealthFlag::device_fault);
  }
  if ((status_word & saturation) != 0U) {
    s.set(HealthFlag::saturated);
  }
  return s;
}

/// \brief A six-axis wrist force/torque sensor on chain `ChainT`; models `SixAxisSensor`.
///
/// Geometry: the sensor frame is fixed to body `mount_body()` at `T_body_sensor()`. Bodies with
/// a larger index than the mounting body are downstream (for a sensor on the flange: the tool
/// body; for a sensor on link k: links k+1..dof, the flange and the tool); contacts on the
/// mounting body itself or on bodies before it are upstream and do not load the sensor. The
/// payload of `internal()` is held at the chain's tool frame, so it is always downstream.
///
/// Invariants: `mount_body()` is in [0, ChainT::flange]; `T_body_sensor()` is a rigid
/// transform; every range is > 0 (+Inf: no saturation check on that axis); the tool mass is finite
/// and >= 0. Construct with `make()`, which checks them. A default-constructed object is a sensor
/// on the flange at the flange frame, with no tool and unbounded range. \tparam ChainT a
/// `Chain<Robot>`
template <class ChainT>
class SixAxisWrist {
 public:
  /// [fx, fy, fz, nx, ny, nz]: force [N] and moment about the sensor origin [N·m], sensor axes.
  using Measurement = Vector6;
  /// Length of `Measurement`.
  static constexpr int size = 6;
  /// Measurement with time stamp, sequence and status.
  using Sample = SensorSample<Measurement>;
  /// Map from a force [N, base axes] to `Measurement`.
  using ContactMap = Eigen::Matrix<double, 6, 3>;
  /// Map from a wrench [f; n] at a point [N, N·m, base axes] to `Measurement`.
  using WrenchMap = Eigen::Matrix<double, 6, 6>;
  /// The chain state read by the per-cycle members.
  using State = ChainState<ChainT>;

  /// \brief A sensor on the flange at the flange frame, no tool, unbounded range.
  SixAxisWrist() noexcept { limit_.setConstant(std::numeric_limits<double>::infinity()); }

  /// \brief Builds a wrist sensor, checking its description.
  /// \param[in] mount_body    body the sensor is fixed to, in [0, ChainT::flange]
  /// \param[in] T_body_sensor pose of the sensor frame in the mounting body's frame [m]
  /// \param[in] range         per-axis range; readings reaching it are flagged `saturated`
  /// \param[in] tool          mass between the sensor and the tool frame, CoG in sensor frame
  /// \return the sensor, or `invalid_argument` / `not_finite` with the offending field named
  static Expected<SixAxisWrist> make(int mount_body,
                                     const Isometry3& T_body_sensor,
                                     const SixAxisRange& range,
                                     const ToolLoad& tool = {}) {
    if (mount_body < 0 || mount_body > ChainT::flange) {
      return make_error(Errc::invalid_argument,
                        "six-axis sensor: mount_body " + std::to_string(mount_body) +
                            " is not a body it can be mounted on; use 0 (base) .. " +
                            std::to_string(ChainT::flange) + " (flange)");
    }
    if (!T_body_sensor.matrix().allFinite()) {
      return make_error(Errc::not_finite, "six-axis sensor: T_body_sensor holds NaN or Inf");
    }
    const Matrix3 R = T_body_sensor.linear();
    if ((R.transpose() * R - Matrix3::Identity()).norm() > 1e-9 || R.determinant() < 0.0) {
      return make_error(Errc::invalid_argument,
                        "six-axis sensor: T_body_sensor's rotation is not orthonormal with "
                        "determinant +1; build it from a quaternion or an AngleAxis");
    }
    for (std::size_t i = 0; i < 6; ++i) {
      if (!(range.limit_fn[i] > 0.0)) {
        return make_error(Errc::invalid_argument,
                          "six-axis sensor: range of axis " + std::to_string(i) +
                              " ([fx fy fz nx ny nz] order) must be > 0 (+Inf: no check)");
      }
    }
    if (!std::isfinite(tool.mass) || tool.mass < 0.0 || !tool.cog_sensor.allFinite()) {
      return make_error(Errc::invalid_argument,
                        "six-axis sensor: tool mass must be finite and >= 0 [kg] and its CoG "
                        "finite [m, sensor frame]");
    }
    if (!tool.inertia_cog.allFinite() ||
        !(tool.inertia_cog - tool.inertia_cog.transpose()).isZero(1e-12)) {
      return make_error(Errc::invalid_argument,
                        "six-axis sensor: tool inertia must be finite and symmetric [kg m^2, "
                        "about the CoG, sensor axes]");
    }
    SixAxisWrist s;
    s.mount_ = mount_body;
    s.T_body_sensor_ = T_body_sensor;
    for (std::size_t i = 0; i < 6; ++i) {
      s.limit_(static_cast<Eigen::Index>(i)) = range.limit_fn[i];
    }
    s.tool_ = tool;
    return s;
  }

  /// \brief Body the sensor is fixed to (0 base, 1..dof links, dof+1 flange).
  [[nodiscard]] int mount_body() const noexcept { return mount_; }

  /// \brief Pose of the sensor frame in the mounting body's frame.
  [[nodiscard]] const Isometry3& T_body_sensor() const noexcept { return T_body_sensor_; }

  /// \brief Per-axis range [N, N, N, N·m, N·m, N·m], `_fn` order.
  [[nodiscard]] const Vector6& range() const noexcept { return limit_; }

  /// \brief The tool carried by the sensor.
  [[nodiscard]] const ToolLoad& tool() const noexcept { return tool_; }

  /// \brief True when a force on `body` loads the sensor (the body is beyond the mount).
  /// \param[in] body body index
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] bool sees(int body) const noexcept { return body > mount_ && body <= ChainT::tool; }

  /// \brief Pose of the sensor frame in the base frame, `T_base_body(mount) * T_body_sensor`.
  /// \param[in] state chain state of this cycle
  /// \return T_base_sensor; all NaN when `!state.valid()` (fail-safe)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Isometry3 T_base_sensor(const State& state) const noexcept {
    if (!state.valid()) {
      Isometry3 T;
      T.matrix().setConstant(std::numeric_limits<double>::quiet_NaN());
      return T;
    }
    return state.T_base_body(mount_) * T_body_sensor_;
  }

  /// \brief Names the parts of a measurement.
  /// \param[in] m measurement [fx fy fz nx ny nz]
  /// \return the wrench in the sensor frame (moment about the sensor origin)
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] Wrench to_wrench(const Measurement& m) const noexcept {
    return Wrench::from_vector_fn(m);
  }

  /// \brief What the downstream weights produce in the reading at rest: the tool, the payload
  /// and the links beyond the mounting body, each weight `m * g_base` acting at its CoG, moved
  /// to the sensor origin in sensor axes.
  ///
  /// Gravity is `state.chain().gravity_base()`; link masses and CoGs come from the robot
  /// description. Equals the sum of `contact_map(state, body, cog) * (m * g_base)` over those
  /// weights (the tool's CoG is given in the sensor frame, the payload's in the tool frame).
  /// \param[in] state   chain state of this cycle
  /// \param[in] payload mass [kg] held at the chain's tool frame, CoG in the tool frame [m]
  /// \return [f; n] in the sensor frame [N, N·m]; all NaN (fail-safe) when `!state.valid()` or
  ///         the payload's mass or CoG is NaN/Inf
  /// \note Real-time: noexcept, no allocation. Thesis: tool weight in the sensor frame (§5.2).
  [[nodiscard]] Measurement internal(const State& state, const Payload& payload) const noexcept {
    if (!state.valid() || !std::isfinite(payload.mass) || !payload.cog_tool.allFinite()) {
      return Measurement::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    const Isometry3 T_sensor_base = T_base_sensor(state).inverse(Eigen::Isometry);
    const Vector3 g_sensor = T_sensor_base.linear() * state.chain().gravity_base();
    Vector3 f = tool_.mass * g_sensor;
    Vector3 n = tool_.cog_sensor.cross(f);
    const auto add = [&](double mass, const Vector3& cog_base) {
      const Vector3 f_s = mass * g_sensor;
      f += f_s;
      n += (T_sensor_base * cog_base).cross(f_s);
    };
    add(payload.mass, state.T_base_body(ChainT::tool) * payload.cog_tool);
    for (int link = mount_ + 1; link <= ChainT::dof; ++link) {
      const double m = ChainT::RobotType::masses[static_cast<std::size_t>(link - 1)].mass;
      if (m != 0.0) {
        add(m, state.cog_base(link));
      }
    }
    Measurement out;
    out << f, n;
    return out;
  }

  /// \brief What the downstream bodies produce in the reading while the chain moves: for each
  /// of them (the tool, the payload, the links beyond the mounting body) its weight minus its
  /// rate of change of momentum, `m (g - a_c)` at its CoG and the moment `-(I ω̇ + ω × I ω)`,
  /// moved to the sensor origin in sensor axes.
  ///
  /// This is the wrench the downstream subsystem exerts on the sensor by Newton-Euler (the
  /// sensor reads what it must supply, with the sign of `internal(state, payload)`), and equals
  /// it when `motion.qd = motion.qdd = 0`. Accelerations come from one forward pass in base axes
  /// over the joints: revolute `ω_j = ω_{j-1} + z_j q̇_j`, `ω̇_j = ω̇_{j-1} + ω_{j-1} × z_j q̇_j +
  /// z_j q̈_j`; the origin `o_j` of frame j, a point of link j-1, accelerates as `a_j = a_{j-1} +
  /// ω̇_{j-1} × r + ω_{j-1} × (ω_{j-1} × r)`, `r = o_j - o_{j-1}`, plus `2 ω_{j-1} × z_j q̇_j +
  /// z_j q̈_j` for a prismatic joint (whose ω does not change). Inertias are the links'
  /// (`LinkMass`, point masses when `has_inertia` is false), the tool's (`ToolLoad::inertia_cog`,
  /// fixed to the mounting body) and the payload's (`Payload::inertia_cog`, fixed to the tool).
  /// \param[in] state   chain state of this cycle (supplies q)
  /// \param[in] motion  joint velocities [rad/s] and accelerations [rad/s²] of this cycle
  /// \param[in] payload mass [kg] at the tool frame, CoG in the tool frame [m], inertia about the
  ///                    CoG, tool axes [kg·m²]
  /// \return [f; n] in the sensor frame [N, N·m]; all NaN (fail-safe) when `!state.valid()`, the
  ///         motion is not finite or the payload (inertia included) is not finite
  /// \note Real-time: noexcept, no allocation. Craig ch. 6 (Newton-Euler of the bodies beyond
  ///       the sensor).
  [[nodiscard]] Measurement internal(const State& state,
                                     const Motion<ChainT::dof>& motion,
                                     const Payload& payload) const noexcept {
    if (!state.valid() || !motion.finite() || !std::isfinite(payload.mass) ||
        !payload.cog_tool.allFinite() || !payload.inertia_cog.allFinite()) {
      return Measurement::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    using Robot = typename ChainT::RobotType;
    constexpr int n = ChainT::dof;
    const Vector3 g = state.chain().gravity_base();
    const Isometry3 T_bs = T_base_sensor(state);
    const Vector3 p_s = T_bs.translation();
    // Sums, base axes: the force the sensor supplies to the downstream bodies and its moment
    // about the sensor origin.
    Vector3 f = Vector3::Zero();
    Vector3 m = Vector3::Zero();
    // Kinematics of the current link: angular velocity and acceleration, the acceleration of
    // its frame origin o (gravity excluded).
    Vector3 w = Vector3::Zero();
    Vector3 wd = Vector3::Zero();
    Vector3 a = Vector3::Zero();
    Vector3 o = Vector3::Zero();
    const auto add = [&](double mass, const Vector3& cog, const Matrix3& R, const Matrix3& I) {
      const Vector3 r = cog - o;
      const Vector3 F = mass * (a + wd.cross(r) + w.cross(w.cross(r)) - g);
      f += F;
      m += (cog - p_s).cross(F);
      if (!I.isZero(0.0)) {
        const Matrix3 I_base = R * I * R.transpose();
        m += I_base * wd + w.cross(I_base * w);
      }
    };
    const auto add_tool = [&] {
      add(tool_.mass, T_bs * tool_.cog_sensor, T_bs.linear(), tool_.inertia_cog);
    };
    if (mount_ == 0) {
      add_tool();
    }
    for (int j = 1; j <= n; ++j) {
      const auto k = static_cast<std::size_t>(j - 1);
      const Vector3 z = state.axis_base(j);
      const Vector3 o_j = state.origin_base(j);
      const Vector3 r = o_j - o;
      a += wd.cross(r) + w.cross(w.cross(r));
      const double qd = motion.qd(j - 1);
      const double qdd = motion.qdd(j - 1);
      if (Robot::links[k].type == JointType::revolute) {
        wd += w.cross(z) * qd + z * qdd;
        w += z * qd;
      } else {
        a += 2.0 * qd * w.cross(z) + z * qdd;
      }
      o = o_j;
      if (j == mount_ || (j == n && mount_ == ChainT::flange)) {
        add_tool();
      }
      if (j > mount_) {
        const LinkMass& lm = Robot::masses[k];
        Matrix3 I = Matrix3::Zero();
        if (lm.has_inertia) {
          I << lm.inertia[0], lm.inertia[3], lm.inertia[4], lm.inertia[3], lm.inertia[1],
              lm.inertia[5], lm.inertia[4], lm.inertia[5], lm.inertia[2];
        }
        if (lm.mass != 0.0 || !I.isZero(0.0)) {
          add(lm.mass, state.cog_base(j), state.T_base_body(j).linear(), I);
        }
      }
    }
    const Isometry3& T_bt = state.T_base_body(ChainT::tool);
    add(payload.mass, T_bt * payload.cog_tool, T_bt.linear(),
        0.5 * (payload.inertia_cog + payload.inertia_cog.transpose()));
    const Matrix3 R_sb = T_bs.linear().transpose();
    Measurement out;
    out << -(R_sb * f), -(R_sb * m);
    return out;
  }

  /// \brief Map from a force at a body point to the reading: the force moved to the sensor
  /// origin, in sensor axes, when the body is downstream; zero otherwise.
  ///
  /// With `p_s` the point in the sensor frame and `R_s_b` the rotation base -> sensor:
  /// `M = [R_s_b; [p_s]x R_s_b]`, so `M * f_base` is `transform_wrench(T_sensor_point,
  /// {R_point_base f_base, 0})`.
  /// \param[in] state  chain state of this cycle
  /// \param[in] body   body the point is fixed to (0 base .. dof+2 tool); others give zero
  /// \param[in] p_body the point, in that body's frame [m]
  /// \return the 6x3 map [-, m]; all NaN (fail-safe) when `!state.valid()` or `p_body` holds
  ///         NaN/Inf, whatever the body
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] ContactMap contact_map(const State& state,
                                       int body,
                                       const Vector3& p_body) const noexcept {
    if (!state.valid() || !p_body.allFinite()) {
      return ContactMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    ContactMap M = ContactMap::Zero();
    if (!sees(body)) {
      return M;
    }
    const Isometry3 T_sensor_base = T_base_sensor(state).inverse(Eigen::Isometry);
    const Vector3 p_s = T_sensor_base * (state.T_base_body(body) * p_body);
    M.template topRows<3>() = T_sensor_base.linear();
    M.template bottomRows<3>() = skew(p_s) * T_sensor_base.linear();
    return M;
  }

  /// \brief Map from a wrench at a body point to the reading: the wrench transform (adjoint)
  /// from the point to the sensor origin, in sensor axes, when the body is downstream; zero
  /// otherwise. Models `MapsWrenches`.
  ///
  /// With `p_s` the point in the sensor frame and `R_s_b` the rotation base -> sensor:
  /// `M = [R_s_b, 0; [p_s]x R_s_b, R_s_b]`, so `M * [f; n]` is the reading of a force `f` [N]
  /// and a moment `n` [N·m] (base axes) at the point. Its first three columns are
  /// `contact_map(state, body, p_body)`.
  /// \param[in] state  chain state of this cycle
  /// \param[in] body   body the point is fixed to (0 base .. dof+2 tool); others give zero
  /// \param[in] p_body the point, in that body's frame [m]
  /// \return the 6x6 map [-, m]; all NaN (fail-safe) when `!state.valid()` or `p_body` holds
  ///         NaN/Inf, whatever the body
  /// \note Real-time: noexcept, no allocation.
  [[nodiscard]] WrenchMap wrench_map(const State& state,
                                     int body,
                                     const Vector3& p_body) const noexcept {
    if (!state.valid() || !p_body.allFinite()) {
      return WrenchMap::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    WrenchMap M = WrenchMap::Zero();
    if (!sees(body)) {
      return M;
    }
    const Isometry3 T_sensor_base = T_base_sensor(state).inverse(Eigen::Isometry);
    const Vector3 p_s = T_sensor_base * (state.T_base_body(body) * p_body);
    M.template topLeftCorner<3, 3>() = T_sensor_base.linear();
    M.template bottomLeftCorner<3, 3>() = skew(p_s) * T_sensor_base.linear();
    M.template bottomRightCorner<3, 3>() = T_sensor_base.linear();
    return M;
  }

  /// \brief Flags a sample: keeps the transport's flags, adds `not_finite` (a component or the
  /// time stamp is NaN/Inf) and `saturated` (|component| >= its range); `component` names the
  /// first bad axis ([fx fy fz nx ny nz] order).
  /// \param[in] sample the sample to check
  /// \return its status; `ok()` false when any fault bit is set
  /// \note Real-time: noexcept, no allocation. Staleness needs history: see signal/filters.hpp.
  [[nodiscard]] HealthFlags check(const Sample& sample) const noexcept {
    HealthFlags s = sample.status;
    if (!std::isfinite(sample.stamp)) {
      s.set(HealthFlag::not_finite);
    }
    for (Eigen::Index i = 0; i < size; ++i) {
      const double v = sample.value(i);
      if (!std::isfinite(v)) {
        s.set(HealthFlag::not_finite, static_cast<int>(i));
      } else if (std::abs(v) >= limit_(i)) {
        s.set(HealthFlag::saturated, static_cast<int>(i));
      }
    }
    return s;
  }

 private:
  int mount_ = ChainT::flange;
  Isometry3 T_body_sensor_ = Isometry3::Identity();
  Vector6 limit_;
  ToolLoad tool_{};
};

}  // namespace forcesense
