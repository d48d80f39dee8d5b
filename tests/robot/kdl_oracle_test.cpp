// Orocos KDL 1.5 as an independent oracle for heft's serial-chain code (heft/robot/robot.hpp): the
// same RobotModel is rebuilt as a KDL::Chain, and the sensor pose, the sensor Jacobian, the sensor's
// velocity and acceleration, recursive Newton-Euler torques (gravity, velocities, accelerations, an
// external wrench at the sensor, or the payload as one more rigid body), M(q), V(q, q̇) and G(q) must
// agree to 1e-9 (relative to the larger of 1 and the oracle's largest entry).
//
// How heft's model maps onto KDL (each mapping is checked by KdlOracleConventions or by the chains
// agreeing; the KDL sources of 1.5 were read for the wrench and inertia conventions):
// - Standard DH row (a, α, d, θ₀): Segment(Joint(RotZ) or Joint(TransZ), Frame::DH(a, α, d, θ₀)).
//   KDL's segment pose is joint.pose(q)·f_tip = Rz(q)·Rz(θ₀)·Tz(d)·Tx(a)·Rx(α) (revolute) or
//   Tz(q)·Rz(θ₀)·Tz(d)·Tx(a)·Rx(α) (prismatic), and its tip frame is DH frame i.
// - Modified (Craig) row (a_{i−1}, α_{i−1}, d, θ₀): a massless fixed segment Frame::DH_Craig1989(a, α, 0, 0)
//   = Rx(α)·Tx(a), then Segment(Joint(RotZ/TransZ), Frame::DH_Craig1989(0, 0, d, θ₀) = Rz(θ₀)·Tz(d)),
//   whose tip is DH frame i. KDL handles the fixed segments itself (they carry no joint).
// - Joint-origin (URDF) row: Segment(Joint(origin.p, R_origin·axis, RotAxis or TransAxis, 1, offset),
//   X_tip(0)) with X_tip(0) = origin·Rot(axis, θ₀) (or origin·Trans(axis·d)). KDL 1.5's RotAxis pose is
//   Frame(Rot2(axis, q + offset), origin), TransAxis's is Frame(origin + axis·(q + offset)), and a
//   Segment's f_tip argument is the tip's pose in the segment's root frame at q = 0: the constructor
//   stores joint.pose(0)⁻¹·f_tip (a first version of this harness passed Frame(R_origin) and disagreed
//   with heft by O(1); KdlOracleConventions.SegmentTipIsThePoseAtZero pins it). The segment is then
//   origin·Rot(axis, q + θ₀) (or origin·Trans(axis·(q + d))). For the RotZ/TransZ joints above,
//   joint.pose(0) = 1 and the distinction vanishes.
// - The sensor: a final Segment(Joint(None), X_NS) (massless, or with the payload's inertia). The chain's
//   end frame is then S, so KDL's Jacobian (rows [v; ω], reference point at the end frame's origin,
//   expressed in the base) is heft's J_B.
// - KDL::RigidBodyInertia(m, c, I) takes the inertia about the COM (c from the segment tip frame's
//   origin, tip frame axes) and stores it about the frame origin (checked below).
// - ChainIdSolver_RNE forms f_i = I·a_i + v_i ×* I·v_i − f_ext[i]: f_ext[i] is the wrench the
//   environment applies ON segment i, at its tip frame's origin, in its tip frame. heft's F_S is the
//   wrench the sensor exerts on the payload, so the payload exerts −F_S on the sensor segment:
//   f_ext[sensor] = −F_S. (KdlOracleConventions.ExternalWrenchIsAppliedOnTheSegment checks the sign
//   by statics with KDL alone.)
// - Gravity: ChainIdSolver_RNE and ChainDynParam take the gravity vector (e.g. (0, 0, −9.81)) in the base.
// - KDL has no acceleration FK: the sensor's acceleration [a_So; α] in B is J·q̈ + J̇·q̇, with J̇·q̇ from
//   ChainJntToJacDotSolver in its hybrid representation (base axes, reference point at the end frame).

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainfksolvervel_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <string>

#include "heft/core/types.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/robot/robot_model.hpp"
#include "support/test_payloads.hpp"
#include "support/test_robots.hpp"

namespace heft::test {
namespace {

constexpr double kKdlTol = 1e-9;
constexpr int kKdlStatesPerChain = 40;
constexpr int kKdlChainsPerConvention = 6;
constexpr double kHalfTurn = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// heft → KDL.

KDL::Vector ToKdl(const Vec3& v) { return KDL::Vector(v.x(), v.y(), v.z()); }
KDL::Rotation ToKdl(const Mat3& R) {
  return KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}
KDL::Frame ToKdl(const Pose& X) { return KDL::Frame(ToKdl(Mat3(X.linear())), ToKdl(Vec3(X.translation()))); }
Vec3 FromKdl(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }
Mat3 FromKdl(const KDL::Rotation& R) {
  Mat3 M;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) M(i, j) = R(i, j);
  }
  return M;
}
Vec6 FromKdl(const KDL::Twist& t) {
  Vec6 v;
  v << FromKdl(t.vel), FromKdl(t.rot);
  return v;
}
KDL::Wrench ToKdlWrench(const Vec6& F) { return KDL::Wrench(ToKdl(Vec3(F.head<3>())), ToKdl(Vec3(F.tail<3>()))); }

KDL::RigidBodyInertia ToKdlInertia(double mass, const Vec3& com, const Mat3& I_com) {
  return KDL::RigidBodyInertia(
      mass, ToKdl(com),
      KDL::RotationalInertia(I_com(0, 0), I_com(1, 1), I_com(2, 2), I_com(0, 1), I_com(0, 2), I_com(1, 2)));
}

// How a modified-DH row becomes KDL segments: a fixed segment and a RotZ/TransZ one (the default), or
// one segment per joint with an axis joint, Segment(Joint((a, 0, 0), Rx(α)·z, RotAxis or TransAxis),
// Frame::DH_Craig1989(a, α, d, θ₀)) — the axis z_i passes through (a, 0, 0) in frame i−1, and f_tip is
// the tip at q = 0 — as kdl_parser would build it from a URDF, and as bench/bench_robot.cpp times it.
enum class ModifiedForm { kFixedThenJoint, kAxisJoint };

// The KDL chain of `model` (see the file comment), ending in the sensor segment, which carries
// `payload` when given.
KDL::Chain KdlChain(const RobotModel& model, const RigidPayload* payload = nullptr,
                    ModifiedForm modified_form = ModifiedForm::kFixedThenJoint) {
  KDL::Chain chain;
  for (const LinkParameters& l : model.links) {
    const bool revolute = l.type == JointType::kRevolute;
    const KDL::RigidBodyInertia inertia = ToKdlInertia(l.mass, l.com, l.inertia_com);
    switch (model.convention) {
      case DhConvention::kStandard:
        chain.addSegment(KDL::Segment(KDL::Joint(revolute ? KDL::Joint::RotZ : KDL::Joint::TransZ),
                                      KDL::Frame::DH(l.a, l.alpha, l.d, l.theta_offset), inertia));
        break;
      case DhConvention::kModified:
        if (modified_form == ModifiedForm::kAxisJoint) {
          const KDL::Joint joint(KDL::Vector(l.a, 0, 0), KDL::Vector(0, -std::sin(l.alpha), std::cos(l.alpha)),
                                 revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
          chain.addSegment(KDL::Segment(joint, KDL::Frame::DH_Craig1989(l.a, l.alpha, l.d, l.theta_offset), inertia));
          break;
        }
        chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame::DH_Craig1989(l.a, l.alpha, 0.0, 0.0)));
        chain.addSegment(KDL::Segment(KDL::Joint(revolute ? KDL::Joint::RotZ : KDL::Joint::TransZ),
                                      KDL::Frame::DH_Craig1989(0.0, 0.0, l.d, l.theta_offset), inertia));
        break;
      case DhConvention::kJointOrigins: {
        // KDL's Segment takes the tip's pose at q = 0 (it stores joint.pose(0)⁻¹·f_tip).
        const Mat3 R = l.origin.linear();
        const double offset = revolute ? l.theta_offset : l.d;
        Pose X_tip0 = l.origin;
        if (revolute) {
          X_tip0.rotate(Eigen::AngleAxisd(offset, l.axis));
        } else {
          X_tip0.translate(offset * l.axis);
        }
        chain.addSegment(KDL::Segment(KDL::Joint(ToKdl(Vec3(l.origin.translation())), ToKdl(Vec3(R * l.axis)),
                                                 revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis, 1.0, offset),
                                      ToKdl(X_tip0), inertia));
        break;
      }
    }
  }
  const KDL::RigidBodyInertia payload_inertia =
      payload ? ToKdlInertia(payload->mass, payload->p_SoCm_S, payload->I_Cm_S) : KDL::RigidBodyInertia::Zero();
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), ToKdl(model.X_NS), payload_inertia));
  return chain;
}

KDL::JntArray ToKdlJoints(const JointVector& q) {
  KDL::JntArray a(static_cast<unsigned int>(q.size()));
  a.data = q;
  return a;
}

// ---------------------------------------------------------------------------------------------
// Discrepancies: RelErr (support/test_robots.hpp), the worst per quantity printed at a test's end.

class KdlWorstLog : public WorstDiscrepancyLog {
 public:
  explicit KdlWorstLog(std::string test) : WorstDiscrepancyLog(std::move(test), kKdlTol, /*quantity_width=*/28) {}
};

// Compares everything heft computes for `model` with KDL over kKdlStatesPerChain random states.
void CompareWithKdl(const RobotModel& model, std::mt19937_64& rng, KdlWorstLog& log,
                    ModifiedForm modified_form = ModifiedForm::kFixedThenJoint) {
  const Robot robot(model);
  RobotData data;
  const int n = model.dof();
  const KDL::Chain chain = KdlChain(model, nullptr, modified_form);
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), n);
  const KDL::Vector gravity = ToKdl(model.gravity_B);
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainFkSolverVel_recursive fk_vel(chain);
  KDL::ChainJntToJacSolver jac_solver(chain);
  KDL::ChainJntToJacDotSolver jac_dot_solver(chain);
  jac_dot_solver.setHybridRepresentation();
  KDL::ChainIdSolver_RNE rne(chain, gravity);
  KDL::ChainDynParam dyn(chain, gravity);
  // The same chain with the payload as its last rigid body.
  const RigidPayload payload = RandomPayload(rng);
  const KDL::Chain chain_with_payload = KdlChain(model, &payload, modified_form);
  KDL::ChainIdSolver_RNE rne_with_payload(chain_with_payload, gravity);

  for (int s = 0; s < kKdlStatesPerChain; ++s) {
    const std::string where = model.name + " state " + std::to_string(s);
    const JointState x = RandomState(rng, model);
    const KDL::JntArray q = ToKdlJoints(x.q), dq = ToKdlJoints(x.dq), ddq = ToKdlJoints(x.ddq);

    // Sensor pose.
    KDL::Frame X_BS_kdl;
    ASSERT_GE(fk.JntToCart(q, X_BS_kdl), 0);
    const Pose X_BS = robot.SensorPose(x.q, data);
    log.Check("sensor position", RelErr(Vec3(X_BS.translation()), FromKdl(X_BS_kdl.p)), where);
    log.Check("sensor rotation", RelErr(Mat3(X_BS.linear()), FromKdl(X_BS_kdl.M)), where);

    // Jacobian.
    KDL::Jacobian J_kdl(static_cast<unsigned int>(n));
    ASSERT_GE(jac_solver.JntToJac(q, J_kdl), 0);
    Jacobian J_B;
    robot.SensorJacobian(x.q, data, J_B);
    log.Check("jacobian (base frame)", RelErr(J_B, J_kdl.data), where);

    // Velocity and acceleration of the sensor, in the base frame.
    const SensorKinematics sk = robot.SensorMotionFromJointState(x.q, x.dq, x.ddq, data);
    const Mat3 R_BS = sk.X_BS.linear();
    KDL::FrameVel X_BS_vel;
    ASSERT_GE(fk_vel.JntToCart(KDL::JntArrayVel(q, dq), X_BS_vel), 0);
    log.Check("sensor velocity", RelErr(Vec3(R_BS * sk.v_BSo_S), FromKdl(X_BS_vel.p.v)), where);
    log.Check("sensor angular velocity", RelErr(Vec3(R_BS * sk.w_BS_S), FromKdl(X_BS_vel.M.w)), where);
    KDL::Twist jdot_qdot;
    ASSERT_GE(jac_dot_solver.JntToJacDot(KDL::JntArrayVel(q, dq), jdot_qdot), 0);
    const Vec6 accel_kdl = J_kdl.data * x.ddq + FromKdl(jdot_qdot);  // [a_So; α] in B, gravity not included
    log.Check("sensor acceleration", RelErr(Vec3(R_BS * sk.a_BSo_S), Vec3(accel_kdl.head<3>())), where);
    log.Check("sensor angular accel", RelErr(Vec3(R_BS * sk.alpha_BS_S), Vec3(accel_kdl.tail<3>())), where);
    log.Check("gravity in S", RelErr(sk.g_S, Vec3(FromKdl(X_BS_kdl.M).transpose() * model.gravity_B)), where);

    // RNEA with gravity, velocities, accelerations and an external wrench at the sensor.
    const Vec6 F_S = RandomWrench(rng);
    KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
    f_ext.back() = ToKdlWrench(-F_S);  // the payload acts on the sensor with −F_S
    KDL::JntArray tau_kdl(static_cast<unsigned int>(n));
    ASSERT_GE(rne.CartToJnt(q, dq, ddq, f_ext, tau_kdl), 0);
    JointVector tau;
    robot.InverseDynamics(x.q, x.dq, x.ddq, F_S, data, tau);
    log.Check("RNEA torques (F_S)", RelErr(tau, tau_kdl.data), where);

    // The payload as a rigid body in KDL against heft with F_S = PayloadWrench(payload, sensor motion).
    KDL::Wrenches no_ext(chain_with_payload.getNrOfSegments(), KDL::Wrench::Zero());
    ASSERT_GE(rne_with_payload.CartToJnt(q, dq, ddq, no_ext, tau_kdl), 0);
    robot.InverseDynamics(x.q, x.dq, x.ddq, PayloadWrench(payload, sk.motion()), data, tau);
    log.Check("RNEA torques (payload body)", RelErr(tau, tau_kdl.data), where);

    // M(q), V(q, q̇) and G(q).
    KDL::JntSpaceInertiaMatrix M_kdl(static_cast<unsigned int>(n));
    ASSERT_GE(dyn.JntToMass(q, M_kdl), 0);
    JointMatrix M;
    robot.MassMatrix(x.q, data, M);
    log.Check("mass matrix", RelErr(M, M_kdl.data), where);
    KDL::JntArray V_kdl(static_cast<unsigned int>(n)), G_kdl(static_cast<unsigned int>(n));
    ASSERT_GE(dyn.JntToCoriolis(q, dq, V_kdl), 0);
    ASSERT_GE(dyn.JntToGravity(q, G_kdl), 0);
    JointVector V, G;
    robot.VelocityTorques(x.q, x.dq, data, V);
    robot.GravityTorques(x.q, data, G);
    log.Check("coriolis V(q, dq)", RelErr(V, V_kdl.data), where);
    log.Check("gravity G(q)", RelErr(G, G_kdl.data), where);
  }
}

// ---------------------------------------------------------------------------------------------
// The KDL conventions the harness relies on, checked with KDL alone.

TEST(KdlOracleConventions, RigidBodyInertiaTakesTheInertiaAboutTheCom) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 20; ++i) {
    const RigidPayload p = RandomPayload(rng);
    const KDL::RigidBodyInertia I = ToKdlInertia(p.mass, p.p_SoCm_S, p.I_Cm_S);
    const Vec3& c = p.p_SoCm_S;
    const Mat3 I_origin = p.I_Cm_S + p.mass * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
    const KDL::RotationalInertia Ir = I.getRotationalInertia();
    Mat3 stored;
    for (int k = 0; k < 3; ++k) stored.col(k) = FromKdl(Ir * ToKdl(Vec3(Vec3::Unit(k))));
    EXPECT_LE(RelErr(stored, I_origin), 1e-14);
    EXPECT_LE(RelErr(FromKdl(I.getCOG()), c), 1e-15);
    EXPECT_DOUBLE_EQ(I.getMass(), p.mass);
  }
}

TEST(KdlOracleConventions, DhFramesAreTheTextbookProducts) {
  std::mt19937_64 rng(12);
  auto rz = [](double t) { return Eigen::AngleAxisd(t, Vec3::UnitZ()).toRotationMatrix(); };
  auto rx = [](double t) { return Eigen::AngleAxisd(t, Vec3::UnitX()).toRotationMatrix(); };
  for (int i = 0; i < 20; ++i) {
    const double a = Uniform(rng, -1, 1), alpha = Uniform(rng, -kHalfTurn, kHalfTurn), d = Uniform(rng, -1, 1),
                 theta = Uniform(rng, -kHalfTurn, kHalfTurn);
    // Standard: Rz(θ)·Tz(d)·Tx(a)·Rx(α).
    const KDL::Frame s = KDL::Frame::DH(a, alpha, d, theta);
    EXPECT_LE(RelErr(FromKdl(s.M), Mat3(rz(theta) * rx(alpha))), 1e-15);
    EXPECT_LE(RelErr(FromKdl(s.p), Vec3(rz(theta) * Vec3(a, 0, d))), 1e-15);
    // Modified: Rx(α)·Tx(a)·Rz(θ)·Tz(d).
    const KDL::Frame c = KDL::Frame::DH_Craig1989(a, alpha, d, theta);
    EXPECT_LE(RelErr(FromKdl(c.M), Mat3(rx(alpha) * rz(theta))), 1e-15);
    EXPECT_LE(RelErr(FromKdl(c.p), Vec3(Vec3(a, 0, 0) + rx(alpha) * Vec3(0, 0, d))), 1e-15);
    // Axis joints: RotAxis is Trans(origin)·Rot(axis, q + offset), TransAxis is Trans(origin + axis·(q + offset)).
    const Vec3 o = RandomVec3(rng, 1.0), axis = RandomUnit(rng);
    const double q = Uniform(rng, -kHalfTurn, kHalfTurn), offset = Uniform(rng, -1, 1);
    const KDL::Frame r = KDL::Joint(ToKdl(o), ToKdl(axis), KDL::Joint::RotAxis, 1.0, offset).pose(q);
    EXPECT_LE(RelErr(FromKdl(r.M), Mat3(Eigen::AngleAxisd(q + offset, axis).toRotationMatrix())), 1e-14);
    EXPECT_LE(RelErr(FromKdl(r.p), o), 1e-15);
    const KDL::Frame t = KDL::Joint(ToKdl(o), ToKdl(axis), KDL::Joint::TransAxis, 1.0, offset).pose(q);
    EXPECT_LE(RelErr(FromKdl(t.M), Mat3(Mat3::Identity())), 0.0);
    EXPECT_LE(RelErr(FromKdl(t.p), Vec3(o + axis * (q + offset))), 1e-15);
  }
}

// KDL's Segment(joint, f_tip) is joint.pose(q)·joint.pose(0)⁻¹·f_tip: f_tip is the tip at q = 0.
TEST(KdlOracleConventions, SegmentTipIsThePoseAtZero) {
  std::mt19937_64 rng(14);
  for (int i = 0; i < 20; ++i) {
    const Vec3 o = RandomVec3(rng, 1.0), axis = RandomUnit(rng);
    const double q = Uniform(rng, -kHalfTurn, kHalfTurn), offset = Uniform(rng, -1, 1);
    const Pose F = RandomPose(rng, 1.0);
    for (const auto type : {KDL::Joint::RotAxis, KDL::Joint::TransAxis}) {
      const KDL::Joint joint(ToKdl(o), ToKdl(axis), type, 1.0, offset);
      const KDL::Frame X = KDL::Segment(joint, ToKdl(F)).pose(q);
      Pose expected = Pose::Identity();
      if (type == KDL::Joint::RotAxis) {
        expected.translate(o).rotate(Eigen::AngleAxisd(q, axis)).translate(-o);
      } else {
        expected.translate(q * axis);
      }
      expected = expected * F;
      EXPECT_LE(RelErr(FromKdl(X.M), Mat3(expected.linear())), 1e-14);
      EXPECT_LE(RelErr(FromKdl(X.p), Vec3(expected.translation())), 1e-14);
    }
  }
}

// Statics with KDL alone: a massless chain at rest without gravity, loaded by f_ext on its last
// segment, needs τ = −J_Sᵀ·f_ext (J_S the Jacobian in the last segment's frame): the joints must
// resist the wrench the environment applies on the segment.
TEST(KdlOracleConventions, ExternalWrenchIsAppliedOnTheSegment) {
  std::mt19937_64 rng(13);
  RobotModel model = RandomChain(rng, DhConvention::kStandard);
  for (LinkParameters& l : model.links) {
    l.mass = 0.0;
    l.com.setZero();
    l.inertia_com.setZero();
  }
  const KDL::Chain chain = KdlChain(model);
  const unsigned int n = chain.getNrOfJoints();
  KDL::ChainIdSolver_RNE rne(chain, KDL::Vector::Zero());
  KDL::ChainJntToJacSolver jac_solver(chain);
  KDL::ChainFkSolverPos_recursive fk(chain);
  for (int i = 0; i < 10; ++i) {
    const JointState x = RandomState(rng, model);
    const KDL::JntArray q = ToKdlJoints(x.q), zero(n);
    const Vec6 W = RandomWrench(rng);
    KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
    f_ext.back() = ToKdlWrench(W);
    KDL::JntArray tau(n);
    ASSERT_GE(rne.CartToJnt(q, zero, zero, f_ext, tau), 0);
    KDL::Jacobian J(n);
    ASSERT_GE(jac_solver.JntToJac(q, J), 0);
    KDL::Frame X;
    ASSERT_GE(fk.JntToCart(q, X), 0);
    const Mat3 R_SB = FromKdl(X.M).transpose();
    Eigen::Matrix<double, 6, Eigen::Dynamic> J_S(6, n);
    J_S.topRows<3>() = R_SB * J.data.topRows<3>();
    J_S.bottomRows<3>() = R_SB * J.data.bottomRows<3>();
    EXPECT_LE(RelErr(tau.data, Eigen::VectorXd(-J_S.transpose() * W)), 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// heft against KDL.

TEST(KdlOracleRandomChain, StandardDh) {
  KdlWorstLog log("StandardDh");
  std::mt19937_64 rng(101);
  for (int c = 0; c < kKdlChainsPerConvention; ++c) {
    RobotModel m = RandomChain(rng, DhConvention::kStandard);
    m.name += "_" + std::to_string(c);
    CompareWithKdl(m, rng, log);
  }
}

TEST(KdlOracleRandomChain, ModifiedDh) {
  KdlWorstLog log("ModifiedDh");
  std::mt19937_64 rng(102);
  for (int c = 0; c < kKdlChainsPerConvention; ++c) {
    RobotModel m = RandomChain(rng, DhConvention::kModified);
    m.name += "_" + std::to_string(c);
    CompareWithKdl(m, rng, log);
  }
}

TEST(KdlOracleRandomChain, ModifiedDhOneSegmentPerJoint) {
  KdlWorstLog log("ModifiedDhAxisJoints");
  std::mt19937_64 rng(106);
  for (int c = 0; c < kKdlChainsPerConvention; ++c) {
    RobotModel m = RandomChain(rng, DhConvention::kModified);
    m.name += "_" + std::to_string(c);
    CompareWithKdl(m, rng, log, ModifiedForm::kAxisJoint);
  }
  CompareWithKdl(RobotPreset("panda"), rng, log, ModifiedForm::kAxisJoint);
}

TEST(KdlOracleRandomChain, JointOrigins) {
  KdlWorstLog log("JointOrigins");
  std::mt19937_64 rng(103);
  for (int c = 0; c < kKdlChainsPerConvention; ++c) {
    RobotModel m = RandomChain(rng, DhConvention::kJointOrigins);
    m.name += "_" + std::to_string(c);
    CompareWithKdl(m, rng, log);
  }
}

// Twelve joints: heft's capacity, all revolute but for a prismatic pair.
TEST(KdlOracleRandomChain, TwelveJointsStandardDh) {
  KdlWorstLog log("TwelveJoints");
  std::mt19937_64 rng(104);
  RobotModel m = RandomChain(rng, DhConvention::kStandard, kMaxJoints);
  CompareWithKdl(m, rng, log);
}

TEST(KdlOraclePresets, EveryPreset) {
  KdlWorstLog log("Presets");
  std::mt19937_64 rng(105);
  for (const RobotModel& m : PresetModels()) {
    SCOPED_TRACE(m.name);
    CompareWithKdl(m, rng, log);
  }
}

// The chain's batched sin/cos (range reduction by π/2 and a Taylor series; libm beyond 1e5 rad):
// joint angles at exact multiples of π/2, just either side of them, and far out, against KDL.
TEST(KdlOracleAngles, MultiplesOfHalfPiAndLargeAnglesAgreeWithKdl) {
  const double h = std::acos(0.0);  // π/2
  const std::vector<double> angles = {0.0,      h,        -h,      2 * h,        -2 * h,  3 * h,  4 * h,
                                      h + 1e-9, h - 1e-9, 7 * h,   -99 * h,      5e4 + 0.3, 99999.9, 100000.1,
                                      -3e5,     7.5e5,    1e6 * h, 2.5e7 - 0.11};
  for (const std::string& preset : RobotPresetNames()) {
    const char* name = preset.c_str();
    const RobotModel model = RobotPreset(preset);
    const Robot robot(model);
    RobotData data;
    const int n = model.dof();
    const KDL::Chain chain = KdlChain(model, nullptr, ModifiedForm::kFixedThenJoint);
    KDL::ChainIdSolver_RNE rne(chain, ToKdl(model.gravity_B));
    KDL::ChainDynParam dyn(chain, ToKdl(model.gravity_B));
    double worst_tau = 0.0, worst_M = 0.0;
    for (std::size_t k = 0; k < angles.size(); ++k) {
      JointVector q(n), dq(n), ddq(n);
      for (int j = 0; j < n; ++j) {
        q[j] = angles[(k + static_cast<std::size_t>(j) * 5) % angles.size()];
        dq[j] = 0.3 - 0.1 * j;
        ddq[j] = 0.5 + 0.2 * j;
      }
      KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
      KDL::JntArray tau_kdl(static_cast<unsigned int>(n));
      ASSERT_GE(rne.CartToJnt(ToKdlJoints(q), ToKdlJoints(dq), ToKdlJoints(ddq), f_ext, tau_kdl), 0);
      JointVector tau;
      robot.InverseDynamics(q, dq, ddq, Vec6::Zero(), data, tau);
      worst_tau = std::max(worst_tau, RelErr(tau, tau_kdl.data));
      KDL::JntSpaceInertiaMatrix M_kdl(static_cast<unsigned int>(n));
      ASSERT_GE(dyn.JntToMass(ToKdlJoints(q), M_kdl), 0);
      JointMatrix M;
      robot.MassMatrix(q, data, M);
      worst_M = std::max(worst_M, RelErr(M, M_kdl.data));
    }
    std::printf("[ angles ] %s: worst RNEA %.2g, mass matrix %.2g relative to KDL\n", name, worst_tau, worst_M);
    EXPECT_LT(worst_tau, kKdlTol) << name;
    EXPECT_LT(worst_M, kKdlTol) << name;
  }
}


// ---------------------------------------------------------------------------------------------
// The presets against KDL on the makers' own URDFs (tests/data/robots/<name>.urdf, expanded from the
// makers' files; LICENSE.md there names each source, commit and licence). The URDF is parsed by
// urdfdom and turned into a KDL::Tree here, independently of heft's URDF loader, as kdl_parser does
// it: one segment per URDF joint, named after its child link; the joint sits at the joint origin's
// position with its axis turned into the parent frame (fixed joints: Joint::None); the segment's tip
// at q = 0 is the joint origin; the child link's <inertial> becomes a RigidBodyInertia in the child
// frame (COM at the inertial origin, the inertia about the COM rotated by the inertial origin's rpy).

KDL::Frame KdlFrame(const urdf::Pose& p) {
  double x = 0, y = 0, z = 0, w = 1;
  p.rotation.getQuaternion(x, y, z, w);
  return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w), KDL::Vector(p.position.x, p.position.y, p.position.z));
}

KDL::RigidBodyInertia KdlLinkInertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const KDL::Frame origin = KdlFrame(in.origin);
  // The inertia about the COM in the inertial frame, turned into link axes (mass 0 and no offset: a pure rotation).
  const KDL::RigidBodyInertia rotated =
      origin.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(),
                                       KDL::RotationalInertia(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz));
  return KDL::RigidBodyInertia(in.mass, origin.p, rotated.getRotationalInertia());
}

KDL::Joint KdlJoint(const urdf::Joint& j) {
  const KDL::Frame origin = KdlFrame(j.parent_to_joint_origin_transform);
  const KDL::Vector axis = origin.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, origin.p, axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, origin.p, axis, KDL::Joint::TransAxis);
    default:
      return KDL::Joint(j.name, KDL::Joint::None);
  }
}

void AddChildren(const urdf::Link& link, KDL::Tree& tree) {
  for (const auto& child : link.child_links) {
    const urdf::Joint& j = *child->parent_joint;
    tree.addSegment(KDL::Segment(child->name, KdlJoint(j), KdlFrame(j.parent_to_joint_origin_transform),
                                 KdlLinkInertia(*child)),
                    link.name);
    AddChildren(*child, tree);
  }
}

struct MakerUrdf {
  std::string preset;
  std::string file;  // under tests/data/robots
  std::string base, tip;
  bool effort_from_urdf = true;  // false: the preset leaves tau_max infinite (the URDF's effort is not the maker's)
};

constexpr int kMakerUrdfStates = 300;

// FK (pose, Jacobian) and, where the preset carries link dynamics, the RNEA torques against KDL on
// the maker's URDF; and the preset's joint limits against the URDF's <limit> elements, exactly.
void CompareWithMakerUrdf(const MakerUrdf& maker, std::mt19937_64& rng, KdlWorstLog& log) {
  SCOPED_TRACE(maker.preset);
  const std::string path = std::string(HEFT_SOURCE_DIR) + "/tests/data/robots/" + maker.file;
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(path);
  ASSERT_TRUE(urdf) << path;
  KDL::Tree tree(urdf->getRoot()->name);
  AddChildren(*urdf->getRoot(), tree);
  KDL::Chain chain;
  ASSERT_TRUE(tree.getChain(maker.base, maker.tip, chain)) << maker.base << " → " << maker.tip;

  const RobotModel model = RobotPreset(maker.preset);
  const int n = model.dof();
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), n);
  const Robot robot(model);
  RobotData data;

  // The moving joints along the chain, base to tip: their names and limits.
  std::vector<JointLimits> urdf_limits;
  std::vector<std::string> urdf_names;
  for (const KDL::Segment& seg : chain.segments) {
    if (seg.getJoint().getType() == KDL::Joint::None) continue;
    urdf_names.push_back(seg.getJoint().getName());
    const urdf::JointConstSharedPtr j = urdf->getJoint(seg.getJoint().getName());
    ASSERT_TRUE(j && j->limits) << seg.getJoint().getName();
    JointLimits l;
    if (j->type != urdf::Joint::CONTINUOUS) {
      l.q_min = j->limits->lower;
      l.q_max = j->limits->upper;
    }
    if (j->limits->velocity > 0) l.dq_max = j->limits->velocity;
    if (j->limits->effort > 0) l.tau_max = j->limits->effort;
    urdf_limits.push_back(l);
  }
  ASSERT_EQ(static_cast<int>(urdf_limits.size()), n);
  EXPECT_EQ(model.joint_names, urdf_names);
  bool has_dynamics = false;
  for (int k = 0; k < n; ++k) {
    const JointLimits& got = model.links[static_cast<std::size_t>(k)].limits;
    const JointLimits& want = urdf_limits[static_cast<std::size_t>(k)];
    EXPECT_EQ(got.q_min, want.q_min) << "joint " << k + 1;
    EXPECT_EQ(got.q_max, want.q_max) << "joint " << k + 1;
    EXPECT_EQ(got.dq_max, want.dq_max) << "joint " << k + 1;
    EXPECT_EQ(got.tau_max, maker.effort_from_urdf ? want.tau_max : JointLimits::kInf) << "joint " << k + 1;
    has_dynamics = has_dynamics || model.links[static_cast<std::size_t>(k)].mass > 0.0;
  }

  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac_solver(chain);
  KDL::ChainIdSolver_RNE rne(chain, ToKdl(model.gravity_B));
  for (int s = 0; s < kMakerUrdfStates; ++s) {
    const std::string where = maker.preset + " state " + std::to_string(s);
    JointVector q(n), dq(n), ddq(n);
    for (int k = 0; k < n; ++k) {
      const JointLimits& l = urdf_limits[static_cast<std::size_t>(k)];
      q[k] = Uniform(rng, std::isfinite(l.q_min) ? l.q_min : -2 * kHalfTurn,
                     std::isfinite(l.q_max) ? l.q_max : 2 * kHalfTurn);
      dq[k] = Uniform(rng, -2.0, 2.0);
      ddq[k] = Uniform(rng, -5.0, 5.0);
    }
    KDL::Frame X_kdl;
    ASSERT_GE(fk.JntToCart(ToKdlJoints(q), X_kdl), 0);
    const Pose X_BS = robot.SensorPose(q, data);
    log.Check("sensor position (m)", RelErr(Vec3(X_BS.translation()), FromKdl(X_kdl.p)), where);
    log.Check("sensor rotation", RelErr(Mat3(X_BS.linear()), FromKdl(X_kdl.M)), where);
    KDL::Jacobian J_kdl(static_cast<unsigned int>(n));
    ASSERT_GE(jac_solver.JntToJac(ToKdlJoints(q), J_kdl), 0);
    Jacobian J_B;
    robot.SensorJacobian(q, data, J_B);
    log.Check("jacobian (base frame)", RelErr(J_B, J_kdl.data), where);
    if (has_dynamics) {
      KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
      KDL::JntArray tau_kdl(static_cast<unsigned int>(n));
      ASSERT_GE(rne.CartToJnt(ToKdlJoints(q), ToKdlJoints(dq), ToKdlJoints(ddq), f_ext, tau_kdl), 0);
      JointVector tau;
      robot.InverseDynamics(q, dq, ddq, Vec6::Zero(), data, tau);
      log.Check("RNEA torques (N·m)", RelErr(tau, tau_kdl.data), where);
    }
  }
}

TEST(KdlOracleMakerUrdf, UniversalRobotsESeries) {
  KdlWorstLog log("MakerUrdf UR e-Series");
  std::mt19937_64 rng(301);
  for (const char* name : {"ur3e", "ur10e", "ur16e"}) {
    CompareWithMakerUrdf({name, std::string(name) + ".urdf", "base_link_inertia", "tool0"}, rng, log);
  }
}

TEST(KdlOracleMakerUrdf, FrankaResearch3) {
  KdlWorstLog log("MakerUrdf FR3");
  std::mt19937_64 rng(303);
  CompareWithMakerUrdf({"fr3", "fr3.urdf", "fr3_link0", "fr3_link8"}, rng, log);
}

// A community description (KUKA publishes none) whose 200 N·m efforts are not KUKA's: see docs/robot_models.md.
TEST(KdlOracleMakerUrdf, KukaLbrIiwa) {
  KdlWorstLog log("MakerUrdf iiwa");
  std::mt19937_64 rng(304);
  for (const char* name : {"iiwa7", "iiwa14"}) {
    CompareWithMakerUrdf({name, std::string(name) + ".urdf", "lbr_link_0", "lbr_link_ee", false}, rng, log);
  }
}

TEST(KdlOracleMakerUrdf, KinovaGen3) {
  KdlWorstLog log("MakerUrdf Gen3");
  std::mt19937_64 rng(305);
  CompareWithMakerUrdf({"gen3", "gen3.urdf", "base_link", "end_effector_link"}, rng, log);
}

TEST(KdlOracleMakerUrdf, UfactoryXarm) {
  KdlWorstLog log("MakerUrdf xArm");
  std::mt19937_64 rng(306);
  for (const char* name : {"xarm6", "xarm7"}) {
    CompareWithMakerUrdf({name, std::string(name) + ".urdf", "link_base", name == std::string("xarm6") ? "link6" : "link7"}, rng, log);
  }
}

// UR's published DH tables (the article cited in docs/robot_models.md) against the presets, which
// carry the ROS description's calibration-style joint origins: the same flange pose to 1e-9.
TEST(KdlOracleMakerUrdf, UniversalRobotsPresetsAreTheirPublishedDhTables) {
  struct Table {
    const char* name;
    std::array<double, 6> a, d;
  };
  const std::array<Table, 3> tables{{
      {"ur3e", {0, -0.24355, -0.2132, 0, 0, 0}, {0.15185, 0, 0, 0.13105, 0.08535, 0.0921}},
      {"ur10e", {0, -0.6127, -0.57155, 0, 0, 0}, {0.1807, 0, 0, 0.17415, 0.11985, 0.11655}},
      {"ur16e", {0, -0.4784, -0.36, 0, 0, 0}, {0.1807, 0, 0, 0.17415, 0.11985, 0.11655}},
  }};
  const std::array<double, 6> alpha{kHalfTurn / 2, 0, 0, kHalfTurn / 2, -kHalfTurn / 2, 0};
  KdlWorstLog log("UR DH tables");
  std::mt19937_64 rng(302);
  for (const Table& t : tables) {
    RobotModel dh;
    dh.name = std::string(t.name) + " DH";
    dh.convention = DhConvention::kStandard;
    for (int k = 0; k < 6; ++k) {
      LinkParameters l;
      l.a = t.a[static_cast<std::size_t>(k)];
      l.d = t.d[static_cast<std::size_t>(k)];
      l.alpha = alpha[static_cast<std::size_t>(k)];
      dh.links.push_back(l);
    }
    const Robot table(dh), preset(RobotPreset(t.name));
    RobotData d1, d2;
    for (int s = 0; s < kMakerUrdfStates; ++s) {
      JointVector q(6);
      for (int k = 0; k < 6; ++k) q[k] = Uniform(rng, -2 * kHalfTurn, 2 * kHalfTurn);
      const Pose A = table.SensorPose(q, d1), B = preset.SensorPose(q, d2);
      const std::string where = std::string(t.name) + " state " + std::to_string(s);
      log.Check("flange position (m)", RelErr(Vec3(B.translation()), Vec3(A.translation())), where);
      log.Check("flange rotation", RelErr(Mat3(B.linear()), Mat3(A.linear())), where);
    }
  }
}

}  // namespace
}  // namespace heft::test
