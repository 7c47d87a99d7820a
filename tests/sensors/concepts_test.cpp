// Positive and negative static tests of the sensor-policy concepts (mp-units style): every
// concrete policy and archetype satisfies its concept, and a type missing one requirement, or
// with a per-cycle member that is not noexcept, is rejected.
#include <Eigen/Core>

#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/state.hpp>
#include <forcesense/robots/rrc_k1207i.hpp>
#include <forcesense/sensors/concepts.hpp>
#include <forcesense/sensors/contact_skin.hpp>
#include <forcesense/sensors/joint_torque_array.hpp>
#include <forcesense/sensors/six_axis.hpp>

#include "support/catch.hpp"
#include "support/sensor_archetypes.hpp"

namespace {

namespace fs = forcesense;
using Arm = fs::Chain<fs::robots::RrcK1207i>;
using State = fs::ChainState<Arm>;
using fs::test::ContactSkinArchetype;
using fs::test::ForceSensorArchetype;
using fs::test::JointTorqueArchetype;
using fs::test::SixAxisArchetype;

// ---- concrete policies -------------------------------------------------------------------
static_assert(fs::ForceSensor<fs::SixAxisWrist<Arm>, State>);
static_assert(fs::SixAxisSensor<fs::SixAxisWrist<Arm>, State>);
static_assert(!fs::JointTorqueArray<fs::SixAxisWrist<Arm>, State>);
static_assert(!fs::ContactSkin<fs::SixAxisWrist<Arm>, State>);

static_assert(fs::ForceSensor<fs::JointTorqueSensors<Arm>, State>);
static_assert(fs::JointTorqueArray<fs::JointTorqueSensors<Arm>, State>);
static_assert(!fs::SixAxisSensor<fs::JointTorqueSensors<Arm>, State>);
static_assert(!fs::ContactSkin<fs::JointTorqueSensors<Arm>, State>);

static_assert(fs::ForceSensor<fs::TaxelSkin<Arm, 16>, State>);
static_assert(fs::ContactSkin<fs::TaxelSkin<Arm, 16>, State>);
static_assert(fs::ContactSkin<fs::TaxelSkin<Arm, 1>, State>);
static_assert(!fs::SixAxisSensor<fs::TaxelSkin<Arm, 16>, State>);
// A skin of 7 taxels has one component per joint of a 7-dof arm: the size clause alone makes
// it a JointTorqueArray syntactically. The semantic difference is documented, not checkable.
static_assert(fs::JointTorqueArray<fs::TaxelSkin<Arm, 7>, State>);
// A 6-taxel skin is six components but no wrench reading.
static_assert(!fs::SixAxisSensor<fs::TaxelSkin<Arm, 6>, State>);

// ---- archetypes ---------------------------------------------------------------------------
static_assert(fs::ForceSensor<ForceSensorArchetype<3>, State>);
static_assert(fs::SixAxisSensor<SixAxisArchetype, State>);
static_assert(fs::JointTorqueArray<JointTorqueArchetype<7>, State>);
static_assert(!fs::JointTorqueArray<JointTorqueArchetype<6>, State>);  // dof is 7
static_assert(fs::ContactSkin<ContactSkinArchetype<32>, State>);
static_assert(!fs::SixAxisSensor<ForceSensorArchetype<6>, State>);  // no to_wrench/T_base_sensor

// ---- not sensors --------------------------------------------------------------------------
static_assert(!fs::ForceSensor<int, State>);
static_assert(!fs::ForceSensor<SixAxisArchetype, int>);  // the state must be a chain state

// Missing internal().
struct NoInternal {
  using Measurement = Eigen::Matrix<double, 3, 1>;
  static constexpr int size = 3;
  using Sample = fs::SensorSample<Measurement>;
  using ContactMap = Eigen::Matrix<double, 3, 3>;

  ContactMap contact_map(const State&, int, const fs::Vector3&) const noexcept {
    return ContactMap::Zero();
  }

  fs::HealthFlags check(const Sample& s) const noexcept { return s.status; }
};

static_assert(!fs::ForceSensor<NoInternal, State>);
static_assert(!fs::detail::PredictsInternal<NoInternal, State>);
static_assert(fs::detail::MapsContacts<NoInternal, State>);

// internal() is not noexcept.
struct InternalThrows : ForceSensorArchetype<3> {
  Measurement internal(const State&, const fs::Payload&) const { return Measurement::Zero(); }
};

static_assert(!fs::ForceSensor<InternalThrows, State>);
static_assert(!fs::detail::PredictsInternal<InternalThrows, State>);

// contact_map() is not noexcept.
struct ContactMapThrows : ForceSensorArchetype<3> {
  ContactMap contact_map(const State&, int, const fs::Vector3&) const { return ContactMap::Zero(); }
};

static_assert(!fs::ForceSensor<ContactMapThrows, State>);
static_assert(!fs::detail::MapsContacts<ContactMapThrows, State>);

// check() is not noexcept.
struct CheckThrows : ForceSensorArchetype<3> {
  fs::HealthFlags check(const Sample& s) const { return s.status; }
};

static_assert(!fs::ForceSensor<CheckThrows, State>);
static_assert(!fs::detail::ChecksSamples<CheckThrows>);

// internal() is not const: algorithms call it on a const policy.
struct InternalNotConst : ForceSensorArchetype<3> {
  Measurement internal(const State&, const fs::Payload&) noexcept { return Measurement::Zero(); }
};

static_assert(!fs::ForceSensor<InternalNotConst, State>);

// internal() returns a different type.
struct InternalWrongType : ForceSensorArchetype<3> {
  Eigen::Vector4d internal(const State&, const fs::Payload&) const noexcept {
    return Eigen::Vector4d::Zero();
  }
};

static_assert(!fs::ForceSensor<InternalWrongType, State>);

// A dynamic-size measurement.
struct DynamicMeasurement {
  using Measurement = Eigen::VectorXd;
  [[maybe_unused]] static constexpr int size = 3;  // never reached: the measurement fails first
  using Sample = fs::SensorSample<Measurement>;
  using ContactMap = Eigen::Matrix<double, 3, 3>;

  Measurement internal(const State&, const fs::Payload&) const noexcept {
    return Measurement::Zero(3);
  }

  ContactMap contact_map(const State&, int, const fs::Vector3&) const noexcept {
    return ContactMap::Zero();
  }

  fs::HealthFlags check(const Sample& s) const noexcept { return s.status; }
};

static_assert(!fs::detail::FixedSizeColumn<Eigen::VectorXd>);
static_assert(!fs::detail::FixedSizeColumn<Eigen::Matrix<double, 3, 2>>);
static_assert(!fs::detail::FixedSizeColumn<Eigen::Matrix<float, 3, 1>>);
static_assert(!fs::detail::FixedSizeColumn<double>);
static_assert(fs::detail::FixedSizeColumn<Eigen::Matrix<double, 6, 1>>);
static_assert(!fs::ForceSensor<DynamicMeasurement, State>);

// `size` disagrees with the measurement's length.
struct WrongSize : ForceSensorArchetype<3> {
  static constexpr int size = 4;
};

static_assert(!fs::detail::HasMeasurement<WrongSize>);
static_assert(!fs::ForceSensor<WrongSize, State>);

// The contact map is not size x 3 (a 6-column wrench map instead of a force map).
struct WrongContactMap : ForceSensorArchetype<3> {
  using ContactMap = Eigen::Matrix<double, 3, 6>;

  ContactMap contact_map(const State&, int, const fs::Vector3&) const noexcept {
    return ContactMap::Zero();
  }
};

static_assert(!fs::detail::HasContactMapType<WrongContactMap>);
static_assert(!fs::ForceSensor<WrongContactMap, State>);

// The sample type carries no metadata.
struct BareSample : ForceSensorArchetype<3> {
  using Sample = Measurement;

  fs::HealthFlags check(const Sample&) const noexcept { return {}; }
};

static_assert(!fs::detail::HasSample<BareSample>);
static_assert(!fs::ForceSensor<BareSample, State>);

// A six-axis reading whose to_wrench is not noexcept.
struct WrenchThrows : ForceSensorArchetype<6> {
  fs::Wrench to_wrench(const Measurement& m) const { return fs::Wrench::from_vector_fn(m); }

  fs::Isometry3 T_base_sensor(const State&) const noexcept { return fs::Isometry3::Identity(); }
};

static_assert(fs::ForceSensor<WrenchThrows, State>);
static_assert(!fs::SixAxisSensor<WrenchThrows, State>);

// A skin whose covering_taxel is missing.
struct SkinWithoutCover : ForceSensorArchetype<4> {
  fs::Taxel t{};

  const fs::Taxel& taxel(int) const noexcept { return t; }
};

static_assert(fs::ForceSensor<SkinWithoutCover, State>);
static_assert(!fs::ContactSkin<SkinWithoutCover, State>);

// A skin whose taxel() is not noexcept.
struct SkinTaxelThrows : ForceSensorArchetype<4> {
  fs::Taxel t{};

  const fs::Taxel& taxel(int) const { return t; }

  int covering_taxel(int, const fs::Vector3&) const noexcept { return -1; }
};

static_assert(!fs::ContactSkin<SkinTaxelThrows, State>);

}  // namespace

TEST_CASE("sample status: fault bits make a sample bad, a latched monitor alone does not",
          "[sensors][concepts]") {
  fs::HealthFlags s;
  CHECK(s.ok());
  CHECK(s.component == -1);
  s.set(fs::HealthFlag::monitor_latched);
  CHECK(s.ok());
  CHECK(s.has(fs::HealthFlag::monitor_latched));
  for (const auto flag : {fs::HealthFlag::saturated, fs::HealthFlag::not_finite,
                          fs::HealthFlag::device_fault, fs::HealthFlag::stale}) {
    fs::HealthFlags t;
    t.set(flag, 2);
    CHECK_FALSE(t.ok());
    CHECK(t.has(flag));
    CHECK(t.component == 2);
    t.set(fs::HealthFlag::saturated, 4);
    CHECK(t.component == 2);  // the first bad component is kept
  }
}

TEST_CASE("archetypes model their concepts at run time too (zero readings)",
          "[sensors][concepts]") {
  const State state;
  const SixAxisArchetype wrist;
  CHECK(wrist.internal(state, fs::Payload{}).isZero());
  CHECK(wrist.contact_map(state, 1, fs::Vector3::Zero()).isZero());
  CHECK(wrist.check(SixAxisArchetype::Sample{}).ok());
  const ContactSkinArchetype<4> skin;
  CHECK(skin.covering_taxel(0, fs::Vector3::Zero()) == -1);
}
