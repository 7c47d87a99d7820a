// orocos KDL as the independent reference for forcesense's chains (tests and benchmarks only;
// no library header includes this). Builds a KDL::Chain from a forcesense robot description and
// Chain, and converts KDL frames, joint arrays and Jacobians to Eigen.
//
// Mapping. Craig's modified D-H row i is T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1})
// RotZ(theta_i) TransZ(d_i) (Craig, Introduction to Robotics, 3rd ed., eq. 3.6). A KDL segment's
// pose is Segment::pose(q) = joint.pose(q) * f_tip, with the joint acting at the segment's root
// (mind that KDL's Segment constructor takes the tip frame at q = 0: see joint_segment()).
// Each row is split as T = fixed * joint(q) * post:
//   revolute:  fixed = RotX(alpha) TransX(a),               joint = RotZ(q + theta_offset), post =
//   TransZ(d) prismatic: fixed = RotX(alpha) TransX(a) RotZ(theta_offset), joint = TransZ(q + d),
//   post = I
// KdlLayout::split (the reference of the cross-checks) gives every row two segments: a fixed one
// with f_tip = fixed, then the joint segment with f_tip = post, whose tip is D-H frame i. KDL's
// recursive Newton-Euler solver expresses a segment's RigidBodyInertia in the segment's tip frame
// (reference point at the tip origin), which is exactly where LinkMass gives the CoG and inertia,
// so link i's inertia goes into its joint segment unchanged. The chain then takes the robot's
// `base` row (when the description has one) first, and after the last joint the flange row, the
// tool transform chain.T_flange_tool and, when the payload has mass, a fixed payload segment
// carrying the payload's inertia (its mass at its CoG in the tool frame with its inertia tensor
// about the CoG, tool axes). The mount
// T_world_base is not part of the KDL chain: KDL's base is D-H frame 0 (forcesense body 0).
//
// Axis rows (chain/axis_link.hpp, URDF joints) map the same way with fixed = the row's origin,
// joint = KDL's RotAxis or TransAxis about the row's axis through the joint frame's origin, and
// post = I.
//
// KdlLayout::compact is what a KDL user writes for speed, one segment per joint: segment i holds
// joint i at its root and f_tip = post_i * fixed_{i+1} (the last one post_n * flange * tool), link
// i's inertia moved into that tip frame, the payload added to the last segment. The benchmarks
// use it so that KDL does not pay for extra fixed segments; the cross-check tests show that both
// layouts agree with forcesense.
//
// Conventions (checked in tests/chain/kdl_crosscheck_test.cpp): a KDL Jacobian's rows are
// [linear velocity of the reference point; angular velocity], the reference point is the tip of
// the last segment included and the columns of joints beyond it are zero; ChainDynParam and
// ChainIdSolver_RNE return the joint torques that produce the motion (gravity: the holding
// torques), the same sign as forcesense's actuator torques.
#pragma once

#if !FORCESENSE_HAVE_KDL
#error "support/kdl_reference.hpp needs orocos KDL (FORCESENSE_HAVE_KDL=1)"
#endif

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <forcesense/chain/axis_link.hpp>
#include <forcesense/chain/chain.hpp>
#include <forcesense/chain/dh.hpp>
#include <forcesense/chain/dynamics.hpp>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

namespace forcesense::test {

// ---- conversions -------------------------------------------------------------------------------

inline KDL::Vector to_kdl(const Vector3& v) {
  return KDL::Vector(v.x(), v.y(), v.z());
}

inline Vector3 to_eigen(const KDL::Vector& v) {
  return {v.x(), v.y(), v.z()};
}

inline KDL::Rotation to_kdl(const Matrix3& R) {
  return KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1),
                       R(2, 2));
}

inline KDL::Frame to_kdl(const Isometry3& T) {
  return KDL::Frame(to_kdl(Matrix3(T.linear())), to_kdl(Vector3(T.translation())));
}

inline Isometry3 to_eigen(const KDL::Frame& F) {
  Isometry3 T = Isometry3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      T.linear()(r, c) = F.M(r, c);
    }
  }
  T.translation() = to_eigen(F.p);
  return T;
}

/// Joint values as a KDL array (a separate name: a 3-joint vector is also a Vector3).
template <int N>
KDL::JntArray to_kdl_joints(const Eigen::Matrix<double, N, 1>& q) {
  KDL::JntArray a(static_cast<unsigned int>(q.size()));
  a.data = q;
  return a;
}

/// Joint values of a KDL array as a fixed-size vector (size checked by Eigen in debug builds).
template <int N>
Eigen::Matrix<double, N, 1> to_eigen_fixed(const KDL::JntArray& a) {
  return a.data;
}

/// KDL's Jacobian as 6 x N; rows are [linear; angular] in both libraries.
template <int N>
Eigen::Matrix<double, 6, N> to_eigen_fixed(const KDL::Jacobian& J) {
  return J.data;
}

// ---- D-H rows in KDL primitives (the same names for axis rows below)
// ----------------------------------------------------------------

/// The part of a D-H row before its joint (see the file comment).
inline KDL::Frame dh_fixed_part(const DhLink& link) {
  KDL::Frame F = KDL::Frame(KDL::Rotation::RotX(link.alpha_prev)) *
                 KDL::Frame(KDL::Vector(link.a_prev, 0.0, 0.0));
  if (link.type == JointType::prismatic) {
    F = F * KDL::Frame(KDL::Rotation::RotZ(link.theta_offset));
  }
  return F;
}

/// The joint of a D-H row, with its offset (theta_offset, or d for a prismatic joint).
inline KDL::Joint dh_joint(const DhLink& link) {
  return link.type == JointType::revolute ? KDL::Joint(KDL::Joint::RotZ, 1.0, link.theta_offset)
                                          : KDL::Joint(KDL::Joint::TransZ, 1.0, link.d);
}

/// The part of a D-H row after its joint.
inline KDL::Frame dh_post_part(const DhLink& link) {
  return link.type == JointType::revolute ? KDL::Frame(KDL::Vector(0.0, 0.0, link.d))
                                          : KDL::Frame::Identity();
}

/// A whole D-H row at joint value q (fixed rows such as the flange use q = 0).
inline KDL::Frame dh_row(const DhLink& link, double q) {
  return dh_fixed_part(link) * dh_joint(link).pose(q) * dh_post_part(link);
}

// ---- axis rows (URDF joints) in KDL primitives: fixed = origin, joint = RotAxis/TransAxis about
// the row's axis through the joint frame's origin, post = I ------------------------------------

inline KDL::Frame dh_fixed_part(const AxisLink& link) {
  return to_kdl(to_isometry(link.origin));
}

inline KDL::Joint dh_joint(const AxisLink& link) {
  const KDL::Vector axis(link.axis[0], link.axis[1], link.axis[2]);
  return KDL::Joint(KDL::Vector::Zero(), axis,
                    link.type == JointType::revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
}

inline KDL::Frame dh_post_part(const AxisLink&) {
  return KDL::Frame::Identity();
}

inline KDL::Frame dh_row(const FixedTransform& t, double) {
  return to_kdl(to_isometry(t));
}

/// Link inertia with its reference point at the link frame's origin, from the CoG and the
/// inertia tensor about the CoG (matrix entries xx, yy, zz, xy, xz, yz in link axes); a point
/// mass when has_inertia is false.
inline KDL::RigidBodyInertia to_kdl(const LinkMass& m) {
  const KDL::RotationalInertia I_cog =
      m.has_inertia ? KDL::RotationalInertia(m.inertia[0], m.inertia[1], m.inertia[2], m.inertia[3],
                                             m.inertia[4], m.inertia[5])
                    : KDL::RotationalInertia::Zero();
  return KDL::RigidBodyInertia(m.mass, KDL::Vector(m.cog[0], m.cog[1], m.cog[2]), I_cog);
}

template <class Robot>
KDL::Frame base_row() {
  if constexpr (requires { Robot::base; }) {
    return dh_row(Robot::base, 0.0);
  } else {
    return KDL::Frame::Identity();
  }
}

/// A segment whose pose is joint.pose(q) * f_tip. KDL's Segment constructor takes the root-to-tip
/// frame at q = 0 and stores joint.pose(0)^-1 * f_tip (orocos_kdl/src/segment.cpp), so a joint
/// with an offset would silently lose it if f_tip were passed as is.
inline KDL::Segment joint_segment(const KDL::Joint& joint,
                                  const KDL::Frame& f_tip,
                                  const KDL::RigidBodyInertia& inertia) {
  return KDL::Segment(joint, joint.pose(0.0) * f_tip, inertia);
}

enum class KdlLayout { split, compact };

/// A KDL chain for a forcesense chain, and where each forcesense body sits in it.
struct KdlModel {
  KDL::Chain chain;
  /// Per forcesense body index (0 .. dof+2): the number of leading KDL segments whose product
  /// ends in a frame fixed to that body (the `segmentNr` argument of KDL's solvers).
  std::vector<int> segments;
  /// Per body: the body's frame in the tip frame of that segment.
  std::vector<KDL::Frame> T_tip_body;
};

template <class ChainT>
KdlModel make_kdl_model(const ChainT& arm, const Payload& payload, KdlLayout layout) {
  using Robot = typename ChainT::RobotType;
  constexpr int dof = ChainT::dof;
  KdlModel m;
  m.segments.assign(static_cast<std::size_t>(dof + 3), 0);
  m.T_tip_body.assign(static_cast<std::size_t>(dof + 3), KDL::Frame::Identity());
  const auto count = [&m] { return static_cast<int>(m.chain.getNrOfSegments()); };
  const KDL::Frame flange = dh_row(Robot::flange, 0.0);
  const KDL::Frame tool = to_kdl(arm.T_flange_tool);
  const Matrix3& Ip = payload.inertia_cog;
  const KDL::RigidBodyInertia payload_inertia(
      payload.mass, to_kdl(payload.cog_tool),
      KDL::RotationalInertia(Ip(0, 0), Ip(1, 1), Ip(2, 2), Ip(0, 1), Ip(0, 2), Ip(1, 2)));
  const bool has_payload = payload.mass > 0.0 || !Ip.isZero(0.0);
  const KDL::Joint fixed(KDL::Joint::Fixed);

  if (layout == KdlLayout::split) {
    if constexpr (requires { Robot::base; }) {
      m.chain.addSegment(KDL::Segment(fixed, base_row<Robot>()));
    }
    for (int i = 0; i < dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      m.chain.addSegment(KDL::Segment(fixed, dh_fixed_part(Robot::links[k])));
      m.chain.addSegment(joint_segment(dh_joint(Robot::links[k]), dh_post_part(Robot::links[k]),
                                       to_kdl(Robot::masses[k])));
      m.segments[k + 1] = count();
    }
    m.chain.addSegment(KDL::Segment(fixed, flange));
    m.segments[static_cast<std::size_t>(ChainT::flange)] = count();
    m.chain.addSegment(KDL::Segment(fixed, tool));
    m.segments[static_cast<std::size_t>(ChainT::tool)] = count();
    if (has_payload) {
      m.chain.addSegment(KDL::Segment(fixed, KDL::Frame::Identity(), payload_inertia));
    }
    return m;
  }

  const KDL::Frame pre = base_row<Robot>() * dh_fixed_part(Robot::links[0]);
  if (!KDL::Equal(pre, KDL::Frame::Identity(), 1e-15)) {
    m.chain.addSegment(KDL::Segment(fixed, pre));
  }
  for (int i = 0; i < dof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool last = i + 1 == dof;
    const KDL::Frame next = last ? flange * tool : dh_fixed_part(Robot::links[k + 1]);
    KDL::RigidBodyInertia inertia = next.Inverse() * to_kdl(Robot::masses[k]);
    if (last && has_payload) {
      inertia = inertia + payload_inertia;
    }
    m.chain.addSegment(
        joint_segment(dh_joint(Robot::links[k]), dh_post_part(Robot::links[k]) * next, inertia));
    m.segments[k + 1] = count();
    m.T_tip_body[k + 1] = next.Inverse();
  }
  m.segments[static_cast<std::size_t>(ChainT::flange)] = count();
  m.T_tip_body[static_cast<std::size_t>(ChainT::flange)] = tool.Inverse();
  m.segments[static_cast<std::size_t>(ChainT::tool)] = count();
  return m;
}

/// KDL's answers for one forcesense chain, gravity vector and payload, in forcesense's types and
/// frames (base frame 0). Setup and queries may allocate: for tests only. Not copyable or
/// movable because KDL's solvers keep references to the chain.
template <class ChainT>
class KdlReference {
 public:
  using JointVector = typename ChainT::JointVector;
  using Jacobian = typename ChainT::Jacobian;
  static constexpr int dof = ChainT::dof;

  KdlReference(const ChainT& arm,
               const Vector3& g_base,
               const Payload& payload = {},
               KdlLayout layout = KdlLayout::split)
      : model_(make_kdl_model(arm, payload, layout)),
        fk_(model_.chain),
        jac_(model_.chain),
        dyn_(model_.chain, to_kdl(g_base)),
        rne_(model_.chain, to_kdl(g_base)),
        q_(static_cast<unsigned int>(dof)),
        J_(static_cast<unsigned int>(dof)),
        f_ext_(model_.chain.getNrOfSegments(), KDL::Wrench::Zero()) {}

  /// KDL's answers for a KDL chain built elsewhere (e.g. straight from a URDF), with the
  /// segment counts and tip-to-body frames of `model` mapping forcesense's bodies.
  KdlReference(KdlModel model, const Vector3& g_base)
      : model_(std::move(model)),
        fk_(model_.chain),
        jac_(model_.chain),
        dyn_(model_.chain, to_kdl(g_base)),
        rne_(model_.chain, to_kdl(g_base)),
        q_(static_cast<unsigned int>(dof)),
        J_(static_cast<unsigned int>(dof)),
        f_ext_(model_.chain.getNrOfSegments(), KDL::Wrench::Zero()) {}

  KdlReference(const KdlReference&) = delete;
  KdlReference& operator=(const KdlReference&) = delete;
  KdlReference(KdlReference&&) = delete;
  KdlReference& operator=(KdlReference&&) = delete;
  ~KdlReference() = default;

  [[nodiscard]] const KdlModel& model() const { return model_; }

  /// T_base_body from ChainFkSolverPos_recursive.
  [[nodiscard]] Isometry3 pose(const JointVector& q, int body) {
    return to_eigen(tip_pose(q, body) * model_.T_tip_body[index(body)]);
  }

  /// Geometric Jacobian of the point p_body fixed on `body`, in the base frame: ChainJntToJacSolver
  /// up to the body's segment, then KDL::Jacobian::changeRefPoint from the segment tip to the
  /// point.
  [[nodiscard]] Jacobian jacobian(const JointVector& q, int body, const Vector3& p_body) {
    const KDL::Frame T_base_tip = tip_pose(q, body);
    jac_.JntToJac(q_, J_, model_.segments[index(body)]);
    const KDL::Vector p_base = T_base_tip * (model_.T_tip_body[index(body)] * to_kdl(p_body));
    J_.changeRefPoint(p_base - T_base_tip.p);
    return to_eigen_fixed<dof>(J_);
  }

  /// The same Jacobian with its rows expressed in a frame rotated by R_a_base (KDL changeBase).
  [[nodiscard]] Jacobian jacobian_in(const Matrix3& R_a_base,
                                     const JointVector& q,
                                     int body,
                                     const Vector3& p_body) {
    (void)jacobian(q, body, p_body);
    J_.changeBase(to_kdl(R_a_base));
    return to_eigen_fixed<dof>(J_);
  }

  /// Holding torques against gravity (ChainDynParam::JntToGravity) [N m].
  [[nodiscard]] JointVector gravity_torques(const JointVector& q) {
    q_.data = q;
    KDL::JntArray tau(static_cast<unsigned int>(dof));
    dyn_.JntToGravity(q_, tau);
    return to_eigen_fixed<dof>(tau);
  }

  /// Joint torques that produce the motion (ChainIdSolver_RNE, no external wrenches) [N m].
  [[nodiscard]] JointVector inverse_dynamics(const JointVector& q,
                                             const JointVector& qd,
                                             const JointVector& qdd) {
    q_.data = q;
    const KDL::JntArray qd_k = to_kdl_joints(qd);
    const KDL::JntArray qdd_k = to_kdl_joints(qdd);
    KDL::JntArray tau(static_cast<unsigned int>(dof));
    rne_.CartToJnt(q_, qd_k, qdd_k, f_ext_, tau);
    return to_eigen_fixed<dof>(tau);
  }

 private:
  static std::size_t index(int body) { return static_cast<std::size_t>(body); }

  KDL::Frame tip_pose(const JointVector& q, int body) {
    q_.data = q;
    KDL::Frame T;
    fk_.JntToCart(q_, T, model_.segments[index(body)]);
    return T;
  }

  KdlModel model_;
  KDL::ChainFkSolverPos_recursive fk_;
  KDL::ChainJntToJacSolver jac_;
  KDL::ChainDynParam dyn_;
  KDL::ChainIdSolver_RNE rne_;
  KDL::JntArray q_;
  KDL::Jacobian J_;
  KDL::Wrenches f_ext_;
};

}  // namespace forcesense::test
