// Archetypes of the sensor-policy concepts (include/forcesense/sensors/concepts.hpp): the
// smallest types that model each concept (STYLE.md §3.3). Generic algorithms can be tested
// against them to show they use nothing beyond the concept. Each reading is zero.
#pragma once

#include <Eigen/Core>

#include <forcesense/sensors/concepts.hpp>

namespace forcesense::test {

/// Models ForceSensor<S, State> for every state type: N components.
template <int N>
struct ForceSensorArchetype {
  using Measurement = Eigen::Matrix<double, N, 1>;
  static constexpr int size = N;
  using Sample = SensorSample<Measurement>;
  using ContactMap = Eigen::Matrix<double, N, 3>;

  template <class State>
  Measurement internal(const State& /*state*/, const Payload& /*payload*/) const noexcept {
    return Measurement::Zero();
  }

  template <class State>
  ContactMap contact_map(const State& /*state*/,
                         int /*body*/,
                         const Vector3& /*p_body*/) const noexcept {
    return ContactMap::Zero();
  }

  HealthFlags check(const Sample& sample) const noexcept { return sample.status; }
};

/// Models SixAxisSensor.
struct SixAxisArchetype : ForceSensorArchetype<6> {
  Wrench to_wrench(const Measurement& m) const noexcept { return Wrench::from_vector_fn(m); }

  template <class State>
  Isometry3 T_base_sensor(const State& /*state*/) const noexcept {
    return Isometry3::Identity();
  }
};

/// Models JointTorqueArray for states with `Dof` joints.
template <int Dof>
struct JointTorqueArchetype : ForceSensorArchetype<Dof> {};

/// Models ContactSkin with N taxels.
template <int N>
struct ContactSkinArchetype : ForceSensorArchetype<N> {
  Taxel taxel_{};

  const Taxel& taxel(int /*i*/) const noexcept { return taxel_; }

  int covering_taxel(int /*body*/, const Vector3& /*p_body*/) const noexcept { return -1; }
};

}  // namespace forcesense::test
