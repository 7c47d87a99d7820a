// WorldModel: fusing into, replacing and looking up existing features allocates nothing (the
// model is set up first; adding features is set-up code and may allocate).
#include <Eigen/Core>

#include <forcesense/world/model.hpp>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

using forcesense::CircleFeature;
using forcesense::CurveFeature;
using forcesense::FrameFeature;
using forcesense::FuseStatus;
using forcesense::LineFeature;
using forcesense::PlaneFeature;
using forcesense::PointFeature;
using forcesense::Source;
using forcesense::Vector3;
using forcesense::WorldModel;

TEST_CASE("updating existing world-model features allocates nothing", "[realtime][world][model]") {
  WorldModel model(8);
  PointFeature point;
  point.position = Vector3(0.9, -0.1, 0.75);
  point.covariance = Eigen::Matrix3d::Identity() * 1e-4;
  PlaneFeature plane;
  plane.normal = Vector3(1.0, 0.1, 0.0).normalized();
  plane.offset = 0.9;
  plane.covariance = Eigen::Vector3d(1e-3, 1e-3, 1e-4).asDiagonal();
  LineFeature line;
  line.point = Vector3(0.5, 0.4, 0.7);
  line.direction = Vector3(0.01, 0.0, 1.0).normalized();
  line.covariance = Eigen::Vector4d(1e-3, 1e-3, 4e-4, 4e-4).asDiagonal();
  CircleFeature circle;
  circle.centre = Vector3(0.5, 0.4, 0.75);
  circle.radius = 0.45;
  circle.covariance = Eigen::Matrix<double, 6, 1>::Constant(1e-4).asDiagonal();
  FrameFeature frame;
  frame.T_world_frame.translation() = Vector3(0.9, -0.1, 0.75);
  frame.covariance = Eigen::Matrix<double, 6, 1>::Constant(1e-4).asDiagonal();
  CurveFeature curve;
  curve.coefficients = Eigen::Vector3d(0.1, -0.3, 0.05);
  curve.covariance = Eigen::Matrix3d::Identity() * 1e-4;
  REQUIRE(model.add("latch", point, Source::vision, 0.0).ok());
  REQUIRE(model.add("door_face", plane, Source::vision, 0.0).ok());
  REQUIRE(model.add("hinge", line, Source::vision, 0.0).ok());
  REQUIRE(model.add("door_arc", circle, Source::vision, 0.0).ok());
  REQUIRE(model.add("workpiece", frame, Source::vision, 0.0).ok());
  REQUIRE(model.add("profile", curve, Source::vision, 0.0).ok());

  // Measurements near the priors, made before counting.
  PointFeature mp = point;
  mp.position += Vector3(1e-3, -2e-3, 0.5e-3);
  mp.covariance *= 0.01;
  PlaneFeature mpl = plane;
  mpl.normal = Vector3(1.0, 0.12, 0.01).normalized();
  mpl.covariance *= 0.01;
  PlaneFeature bad_plane = mpl;
  bad_plane.covariance(2, 2) = -1.0;
  LineFeature ml = line;
  ml.direction = -Vector3(0.0, 0.01, 1.0).normalized();
  ml.covariance *= 0.1;
  CircleFeature mc = circle;
  mc.radius = 0.452;
  mc.covariance *= 0.1;
  FrameFeature mf = frame;
  mf.T_world_frame.linear() = Eigen::AngleAxisd(0.01, Vector3::UnitZ()).toRotationMatrix();
  mf.covariance *= 0.1;
  CurveFeature mcv = curve;
  mcv.coefficients(1) = -0.29;
  mcv.covariance *= 0.1;

  int fused = 0;
  int refused = 0;
  double checksum = 0.0;
  Eigen::internal::set_is_malloc_allowed(false);
  const forcesense::test::AllocationCounter counter;
  for (int cycle = 0; cycle < 100; ++cycle) {
    const double t = 1.0 + 0.02 * cycle;
    // Each cycle a new measurement (the model refuses the same one twice), well inside the gate.
    mp.position.x() += 1e-9;
    mpl.offset += 1e-9;
    ml.point.x() += 1e-9;
    mc.radius += 1e-9;
    mf.T_world_frame.translation().x() += 1e-9;
    mcv.coefficients(0) += 1e-9;
    fused += model.fuse("latch", mp, Source::touch, t).ok() ? 1 : 0;
    fused += model.fuse("door_face", mpl, Source::touch, t).ok() ? 1 : 0;
    fused += model.fuse("hinge", ml, Source::touch, t).ok() ? 1 : 0;
    fused += model.fuse("door_arc", mc, Source::touch, t).ok() ? 1 : 0;
    fused += model.fuse("workpiece", mf, Source::touch, t).ok() ? 1 : 0;
    fused += model.fuse("profile", mcv, Source::touch, t).ok() ? 1 : 0;
    fused += model.replace("latch", mp, Source::operator_input, t).ok() ? 1 : 0;
    refused += model.fuse("missing", mp, Source::touch, t).status == FuseStatus::not_found ? 1 : 0;
    refused += model.fuse("latch", mpl, Source::touch, t).status == FuseStatus::wrong_kind ? 1 : 0;
    refused +=
        model.fuse("door_face", bad_plane, Source::touch, t).status == FuseStatus::bad_covariance
            ? 1
            : 0;
    const PlaneFeature* face = model.find<PlaneFeature>("door_face");
    checksum += face != nullptr ? face->offset : 0.0;
    checksum += model.contains("hinge") ? 1.0 : 0.0;
    checksum += model.find_record("workpiece")->time;
  }
  const std::size_t allocations = counter.count();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations == 0);
  CHECK(fused == 700);
  CHECK(refused == 300);
  CHECK(checksum > 0.0);
  CHECK(model.find_record("door_face")->measurements == 101);
}
