// The arm simulator: payload merging against Newton-Euler with the payload's wrench, tracking of
// computed-torque control with an exact and with a wrong payload model, energy conservation; the
// rigid-payload and compliant-payload plants (arm equation, energy of arm + tool + item).
#include "heft/sim/arm_simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "heft/robot/robot_loader.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

RigidPayload Gripper() {
  std::mt19937_64 rng(17);
  return test::GripperClassPayload(rng);
}

JointReference Reference(const test::JointTrajectory& trajectory) {
  return [trajectory](double t, JointVector& q, JointVector& dq, JointVector& ddq) {
    trajectory.Evaluate(t, q, dq, ddq);
  };
}

TEST(ArmSimulator, MergedPayloadEqualsNewtonEulerWithThePayloadsWrench) {
  for (const char* name : {"ur5e", "panda"}) {
    const RobotModel bare = RobotPreset(name);
    const RigidPayload payload = Gripper();
    const Robot merged(WithPayload(bare, payload)), robot(bare);
    RobotData data;
    const test::JointTrajectory trajectory(robot.dof(), 5);
    JointVector q, dq, ddq, tau_merged, tau;
    for (double t : {0.0, 0.7, 2.3}) {
      trajectory.Evaluate(t, q, dq, ddq);
      merged.InverseDynamics(q, dq, ddq, Vec6::Zero(), data, tau_merged);
      const Vec6 F_S = PayloadWrench(payload, robot.SensorMotionFromJointState(q, dq, ddq, data).motion());
      robot.InverseDynamics(q, dq, ddq, F_S, data, tau);
      EXPECT_LT((tau_merged - tau).cwiseAbs().maxCoeff(), 1e-10 * tau.cwiseAbs().maxCoeff()) << name;
    }
  }
}

TEST(ArmSimulator, ComputedTorqueWithAnExactModelTracksBelowMicroradian) {
  const RobotModel plant = WithPayload(RobotPreset("ur5e"), Gripper());
  ArmSimulator sim(plant, plant, ComputedTorqueGains::CriticallyDamped(6, 20.0), 1000.0);
  sim.Start(Reference(test::JointTrajectory(6, 8, 0.6, 0.6)));
  for (int k = 0; k < 10000; ++k) ASSERT_TRUE(sim.Step());
  std::printf("[ exact model ] max tracking error %.3g rad, torque limit hits %zu\n", sim.max_tracking_error(),
              sim.torque_limit_hits());
  EXPECT_LT(sim.max_tracking_error(), 1e-6);
  EXPECT_EQ(sim.torque_limit_hits(), 0u);
}

TEST(ArmSimulator, TwentyPercentPayloadModelErrorStaysBoundedAndIsReported) {
  const RobotModel bare = RobotPreset("ur5e");
  const RigidPayload truth = Gripper();
  RigidPayload wrong = truth;
  wrong.mass *= 1.2;
  wrong.I_Cm_S *= 1.2;
  ArmSimulator sim(WithPayload(bare, truth), WithPayload(bare, wrong), ComputedTorqueGains::CriticallyDamped(6, 20.0),
                   1000.0);
  sim.Start(Reference(test::JointTrajectory(6, 8, 0.6, 0.6)));
  // Bounded: the error over the second 10 s is no larger than over the first (no growth).
  double first = 0.0, second = 0.0;
  for (int k = 0; k < 20000; ++k) {
    ASSERT_TRUE(sim.Step());
    (k < 10000 ? first : second) = sim.max_tracking_error();
  }
  std::printf("[ 20 %% payload error ] max tracking error %.3g rad in 0-10 s, %.3g rad in 0-20 s\n", first, second);
  EXPECT_GT(first, 1e-4);              // the model error shows, and is reported
  EXPECT_LT(second, 1.5 * first);      // it does not grow
  EXPECT_TRUE(sim.state().q.allFinite());
}

/// Largest |E(t) − E(0)| over 10 s of a passive UR5e with a payload, falling from rest, at `rate`.
double PassiveEnergyDrift(double rate, double* peak_kinetic) {
  const RobotModel plant = WithPayload(RobotPreset("ur5e"), Gripper());
  ArmSimulator sim(plant, plant, ComputedTorqueGains::CriticallyDamped(6, 20.0), rate);
  sim.SetPassive(true);
  sim.Start(Reference(test::JointTrajectory(6, 1)), 0.0, JointVector::LinSpaced(6, -1.0, 1.2), JointVector::Zero(6));
  RobotData data;
  const auto energy = [&] {
    return sim.plant().KineticEnergy(sim.state().q, sim.state().dq, data) +
           sim.plant().PotentialEnergy(sim.state().q, data);
  };
  const double e0 = energy();
  double drift = 0.0, peak = 0.0;
  const int steps = static_cast<int>(10.0 * rate);
  for (int k = 0; k < steps; ++k) {
    if (!sim.Step()) return std::nan("");
    drift = std::max(drift, std::abs(energy() - e0));
    peak = std::max(peak, sim.plant().KineticEnergy(sim.state().q, sim.state().dq, data));
  }
  *peak_kinetic = peak;
  return drift;
}

TEST(ArmSimulator, PassiveArmEnergyDriftIsFourthOrderInTheStep) {
  // A free fall from an arbitrary pose whips the wrist and payload around (peak kinetic energy
  // ~120 J). RK4's drift must fall ~16x per halving of the step; the 1 kHz figure is reported.
  double peak1 = 0, peak2 = 0;
  const double d1 = PassiveEnergyDrift(1000.0, &peak1);
  const double d2 = PassiveEnergyDrift(2000.0, &peak2);
  std::printf("[ passive ] energy drift over 10 s: %.3g J at 1 kHz (%.3g of the peak kinetic energy %.3g J), "
              "%.3g J at 2 kHz\n", d1, d1 / peak1, peak1, d2);
  EXPECT_GT(peak1, 1.0);  // it really moved
  EXPECT_GT(d1 / d2, 8.0);
  EXPECT_LT(d1 / d2, 40.0);
}

/// A passive swing about the stable (hanging) equilibrium: every joint released `offset` rad from
/// it, at rest. Returns the largest |E(t) − E(0)| over 10 s relative to the swing's energy
/// E(0) − E_min (the potential energy above the equilibrium, which is reference-free).
double HangingSwingDrift(const char* robot_name, double offset, double rate, double* swing_energy) {
  const RobotModel plant = WithPayload(RobotPreset(robot_name), Gripper());
  const Robot robot(plant);
  const int n = robot.dof();
  RobotData data;
  JointVector q = JointVector::Constant(n, 0.3), G;
  for (int it = 0; it < 200000; ++it) {  // descend the potential: its gradient is G(q)
    robot.GravityTorques(q, data, G);
    q -= 0.02 * G / (1.0 + G.norm());
  }
  const double e_min = robot.PotentialEnergy(q, data);  // at or just above the minimum: conservative
  ArmSimulator sim(plant, plant, ComputedTorqueGains::CriticallyDamped(n, 20.0), rate);
  sim.SetPassive(true);
  JointVector q0 = q;
  for (int j = 0; j < n; ++j) q0[j] += (j % 2 ? -offset : offset);
  sim.Start(Reference(test::JointTrajectory(n, 1)), 0.0, q0, JointVector::Zero(n));
  const auto energy = [&] {
    return robot.KineticEnergy(sim.state().q, sim.state().dq, data) + robot.PotentialEnergy(sim.state().q, data);
  };
  const double e0 = energy();
  double drift = 0.0;
  for (int k = 0; k < static_cast<int>(10.0 * rate); ++k) {
    if (!sim.Step()) return std::nan("");
    drift = std::max(drift, std::abs(energy() - e0));
  }
  *swing_energy = e0 - e_min;
  return drift / (e0 - e_min);
}

TEST(ArmSimulator, PassiveSwingAboutTheHangingPoseConservesEnergyToOnePartPerMillionAt1kHz) {
  // Energy on a swing a robot can live through: every joint 1 rad from the hanging pose
  // (peak kinetic energy ~25 J on the UR5e, ~40 J on the Panda). The violent free fall above, from
  // an upright pose, drifts 2e-5 of its peak kinetic energy at 1 kHz: one part per million does not hold there.
  for (const char* name : {"ur5e", "panda"}) {
    double swing = 0.0;
    const double relative = HangingSwingDrift(name, 1.0, 1000.0, &swing);
    std::printf("[ passive swing ] %s: energy drift over 10 s at 1 kHz %.3g of the swing energy %.3g J\n", name,
                relative, swing);
    EXPECT_GT(swing, 10.0) << name;  // a real swing
    EXPECT_LT(relative, 1e-6) << name;
  }
}

CompliantPayload Item() {
  CompliantPayload p;
  p.tool = Gripper();
  p.pivot_S = Vec3(0.01, -0.02, 0.12);
  p.mass = 0.7;
  p.com_A = Vec3(0.02, 0.01, 0.1);
  p.inertia_com << 2.1e-3, 1e-4, -2e-4, 1e-4, 1.8e-3, 3e-4, -2e-4, 3e-4, 1.2e-3;
  p.stiffness = 3.0 * Mat3::Identity();
  p.damping = 0.02 * Mat3::Identity();
  return p;
}

TEST(ArmSimulator, RigidPayloadConstructorMovesLikeTheMergedPlantAndReportsThePayloadWrench) {
  const RobotModel bare = RobotPreset("ur5e");
  const RigidPayload payload = Gripper();
  const RobotModel merged = WithPayload(bare, payload);
  const auto gains = ComputedTorqueGains::CriticallyDamped(6, 20.0);
  ArmSimulator a(merged, merged, gains, 1000.0), b(bare, payload, merged, gains, 1000.0);
  const auto reference = Reference(test::JointTrajectory(6, 8, 0.6, 0.6));
  a.Start(reference);
  b.Start(reference);
  const Robot robot(bare);
  RobotData data;
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(a.Step());
    ASSERT_TRUE(b.Step());
    ASSERT_EQ(a.state().q, b.state().q);
    EXPECT_EQ(a.state().F_S, Vec6::Zero());  // the merged plant does not know its payload
    const ArmState& s = b.state();
    const SensorMotion m = robot.SensorMotionFromJointState(s.q, s.dq, s.ddq, data).motion();
    EXPECT_LT((s.sensor.specific_force_S - m.specific_force_S).norm(), 1e-12);
    EXPECT_LT((s.F_S - PayloadWrench(payload, m)).norm(), 1e-12 * s.F_S.norm());
  }
}

TEST(ArmSimulator, CompliantPlantSatisfiesTheArmsEquationWithTheSensorWrench) {
  // τ = M·q̈ + V + G + J_Sᵀ·F_S for the bare arm, with the reported F_S and q̈, at every step.
  const RobotModel bare = RobotPreset("ur5e");
  const CompliantPayload item = Item();
  ArmSimulator sim(bare, item, WithPayload(bare, item.RigidAtRest()), ComputedTorqueGains::CriticallyDamped(6, 20.0),
                   1000.0);
  sim.Start(Reference(test::JointTrajectory(6, 8, 0.6, 0.6)));
  const Robot robot(bare);
  RobotData data;
  double worst = 0.0, max_angle = 0.0;
  JointVector tau;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(sim.Step());
    const ArmState& s = sim.state();
    robot.InverseDynamics(s.q, s.dq, s.ddq, s.F_S, data, tau);
    worst = std::max(worst, (tau - s.tau).cwiseAbs().maxCoeff() / s.tau.cwiseAbs().maxCoeff());
    max_angle = std::max(max_angle, RotationVector(s.item.q_SI).norm());
    EXPECT_NEAR(s.item.q_SI.norm(), 1.0, 1e-14);
  }
  std::printf("[ compliant arm ] item swings up to %.3f rad; tracking error %.3g rad with the item frozen in the "
              "controller's model; arm equation residual %.2g relative\n", max_angle, sim.max_tracking_error(), worst);
  EXPECT_GT(max_angle, 0.05);  // the item really moves
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(sim.max_tracking_error(), 1e-6);  // the swinging item disturbs a controller that ignores it
  EXPECT_LT(sim.max_tracking_error(), 0.05);
}

/// Largest |E(t) − E(0)| over `seconds` of a passive UR5e carrying an undamped compliant item, and
/// the largest kinetic energy, at `rate`. E: arm + tool + item kinetic, gravity, spring.
double CompliantPassiveEnergyDrift(double rate, double seconds, double* peak_kinetic, double* max_angle) {
  const RobotModel bare = RobotPreset("ur5e");
  CompliantPayload item = Item();
  item.damping.setZero();
  // Stiff enough that the whipped item stays below |θ| = π, where the rotation vector (and so the
  // spring torque, as in MuJoCo) jumps.
  item.stiffness = 30.0 * Mat3::Identity();
  ArmSimulator sim(bare, item, bare, ComputedTorqueGains::CriticallyDamped(6, 20.0), rate);
  sim.SetPassive(true);
  CompliantItemState x0;
  x0.q_SI = QuaternionFromRotationVector(Vec3(0.6, -0.3, 0.2));
  sim.SetInitialItemState(x0);
  sim.Start(Reference(test::JointTrajectory(6, 1)), 0.0, JointVector::LinSpaced(6, -1.0, 1.2), JointVector::Zero(6));
  const Robot& robot = sim.plant();
  RobotData data;
  const Vec3 g_B = robot.gravity_B();
  const auto energy = [&](double* kinetic) {
    const ArmState& s = sim.state();
    const SensorKinematics k = robot.SensorMotionFromJointState(s.q, s.dq, s.ddq, data, true);
    const Mat3& R = k.X_BS.linear();
    const Vec3& w = k.w_BS_S;
    const RigidPayload& t = item.tool;
    const Vec3 v1 = k.v_BSo_S + w.cross(t.p_SoCm_S);
    const Mat3 R_SI = s.item.q_SI.toRotationMatrix();
    const Vec3 c = R_SI * item.com_A, W = w + R_SI * s.item.w_SI_I;
    const Vec3 v2 = k.v_BSo_S + w.cross(item.pivot_S) + W.cross(c);
    const double ke = robot.KineticEnergy(s.q, s.dq, data) + 0.5 * t.mass * v1.squaredNorm() +
                      0.5 * w.dot(t.I_Cm_S * w) + 0.5 * item.mass * v2.squaredNorm() +
                      0.5 * W.dot(R_SI * item.inertia_com * R_SI.transpose() * W);
    const Vec3 theta = RotationVector(s.item.q_SI);
    const double pe = robot.PotentialEnergy(s.q, data) - t.mass * g_B.dot(k.X_BS * t.p_SoCm_S) -
                      item.mass * g_B.dot(k.X_BS.translation() + R * (item.pivot_S + c)) +
                      0.5 * theta.dot(item.stiffness * theta);
    *kinetic = ke;
    return ke + pe;
  };
  double ke = 0.0;
  const double e0 = energy(&ke);
  double drift = 0.0;
  *peak_kinetic = 0.0;
  *max_angle = 0.0;
  const int steps = static_cast<int>(seconds * rate);
  for (int k = 0; k < steps; ++k) {
    if (!sim.Step()) return std::nan("");
    drift = std::max(drift, std::abs(energy(&ke) - e0));
    *peak_kinetic = std::max(*peak_kinetic, ke);
    *max_angle = std::max(*max_angle, RotationVector(sim.state().item.q_SI).norm());
  }
  return drift;
}

TEST(ArmSimulator, PassiveArmWithUndampedCompliantItemConservesEnergyToFourthOrder) {
  // Independent of the coupling's derivation: if the item's reaction on the arm were wrong, the
  // total energy of arm + tool + item would not be conserved.
  // A free fall whips the item around (up to ~2.3 rad, spinning): RK4's drift must fall ~16x per
  // halving of the step; the levels are reported.
  double peak1 = 0, peak2 = 0, peak4 = 0, angle1 = 0, angle2 = 0, angle4 = 0;
  const double d1 = CompliantPassiveEnergyDrift(1000.0, 3.0, &peak1, &angle1);
  const double d2 = CompliantPassiveEnergyDrift(2000.0, 3.0, &peak2, &angle2);
  const double d4 = CompliantPassiveEnergyDrift(4000.0, 3.0, &peak4, &angle4);
  std::printf("[ passive compliant ] energy drift over 3 s: %.3g J at 1 kHz (%.3g of the peak kinetic energy %.3g J), "
              "%.3g J at 2 kHz, %.3g J at 4 kHz (ratios %.1f, %.1f); item up to %.2f rad\n", d1, d1 / peak1, peak1, d2,
              d4, d1 / d2, d2 / d4, angle1);
  ASSERT_LT(std::max({angle1, angle2, angle4}), 3.0);  // the smooth region of the spring
  EXPECT_GT(peak1, 1.0);
  EXPECT_GT(d1 / d2, 12.0);
  EXPECT_GT(d2 / d4, 12.0);
}

TEST(ArmSimulator, RejectsMismatchedModels) {
  EXPECT_THROW(ArmSimulator(RobotPreset("ur5e"), RobotPreset("panda"), ComputedTorqueGains::CriticallyDamped(6, 10), 1000),
               std::invalid_argument);
  EXPECT_THROW(ComputedTorqueGains::CriticallyDamped(6, 0.0), std::invalid_argument);
  CompliantPayload bad = Item();
  bad.mass = -1.0;
  EXPECT_THROW(ArmSimulator(RobotPreset("ur5e"), bad, RobotPreset("ur5e"), ComputedTorqueGains::CriticallyDamped(6, 10), 1000),
               std::invalid_argument);
}

}  // namespace
}  // namespace heft
