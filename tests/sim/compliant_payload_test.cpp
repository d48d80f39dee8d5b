// The compliant two-body payload: rest equilibrium, energy conservation (4th order in the step),
// dissipation and the deflected equilibrium, a large-angle swing against a planar pendulum, the
// sensor wrench against the rate of change of the two bodies' momentum, the articulated inertia,
// validation and the item file.
#include "heft/sim/compliant_payload.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include "heft/spatial/so3.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

using test::kG;

Mat3 BoxInertia(double m, double a, double b, double c) {
  return (m / 12.0) * Vec3(b * b + c * c, a * a + c * c, a * a + b * b).asDiagonal().toDenseMatrix();
}

/// A tool and an item hanging 12 cm below a pivot 8 cm out along z... (COM along −z at rest).
CompliantPayload Hanging(double k, double lambda) {
  CompliantPayload p;
  p.tool.mass = 0.6;
  p.tool.p_SoCm_S = Vec3(0.01, -0.005, 0.04);
  p.tool.I_Cm_S = BoxInertia(0.6, 0.06, 0.05, 0.08);
  p.pivot_S = Vec3(0.005, 0.01, 0.08);
  p.mass = 0.9;
  p.com_A = Vec3(0.0, 0.0, -0.12);
  const Mat3 R = RotX(0.3) * RotY(-0.2) * RotZ(0.5);
  p.inertia_com = R * BoxInertia(0.9, 0.05, 0.09, 0.14) * R.transpose();
  p.stiffness = k * Mat3::Identity();
  p.damping = lambda * Mat3::Identity();
  return p;
}

SensorMotion AtRest(const Vec3& g_S) { return SensorMotion{-g_S, Vec3::Zero(), Vec3::Zero()}; }

/// Kinetic + spring + gravity energy of the item on a sensor at rest (isotropic spring).
double ItemEnergy(const CompliantPayload& p, const CompliantItemState& x, const Vec3& g_S) {
  const Mat3 R = x.q_SI.normalized().toRotationMatrix();
  const Vec3 theta = RotationVector(x.q_SI);
  return 0.5 * x.w_SI_I.dot(p.InertiaAboutPivot() * x.w_SI_I) + 0.5 * theta.dot(p.stiffness * theta) -
         p.mass * g_S.dot(p.pivot_S + R * p.com_A);
}

TEST(CompliantPayload, HangingItemAtRestIsInEquilibriumAndWeighsBothBodies) {
  for (const Vec3& g_W : {Vec3(0, 0, -kG), Vec3(Vec3(0.3, -0.2, -0.9).normalized() * kG)}) {
    CompliantPayload p = Hanging(3.0, 0.05);
    p.stiffness << 3.0, 0.4, -0.2, 0.4, 2.0, 0.1, -0.2, 0.1, 5.0;  // anisotropic: no torque at θ = 0 anyway
    p.com_A = 0.12 * g_W.normalized();                               // COM straight below the pivot
    const CompliantDynamics d = EvaluateCompliant(p, CompliantItemState{}, AtRest(g_W));
    EXPECT_LT(d.dw_SI_I.norm(), 1e-13);
    const double M = p.tool.mass + p.mass;
    const Vec3 h = p.tool.mass * p.tool.p_SoCm_S + p.mass * (p.pivot_S + p.com_A);
    const Vec3 s = -g_W;
    EXPECT_LT((d.F_S.head<3>() - M * s).norm(), 1e-13);
    EXPECT_LT((d.F_S.tail<3>() - h.cross(s)).norm(), 1e-13);
  }
}

/// Largest |E − E0| / E_scale of the free, undamped item on a sensor at rest over `seconds`.
double EnergyDrift(double h, double seconds, double* max_angle, double* scale) {
  const Vec3 g_S(0.0, 0.0, -kG);
  const CompliantPayload p = Hanging(4.0, 0.0);
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(1.1, -0.6, 0.4));
  x.w_SI_I = Vec3(1.5, 2.0, -3.0);
  const double e0 = ItemEnergy(p, x, g_S);
  // Scale: the energy above the rest pose.
  *scale = e0 - ItemEnergy(p, CompliantItemState{}, g_S);
  double drift = 0.0;
  *max_angle = 0.0;
  const SensorMotion m = AtRest(g_S);
  const int steps = static_cast<int>(std::lround(seconds / h));
  for (int k = 0; k < steps; ++k) {
    x = StepCompliantItemRk4(p, x, m, m, m, h);
    drift = std::max(drift, std::abs(ItemEnergy(p, x, g_S) - e0));
    *max_angle = std::max(*max_angle, RotationVector(x.q_SI).norm());
  }
  return drift / *scale;
}

TEST(CompliantPayload, FreeUndampedItemConservesEnergyToFourthOrder) {
  double angle1 = 0, angle2 = 0, scale = 0;
  const double d1 = EnergyDrift(1e-3, 10.0, &angle1, &scale);
  const double d2 = EnergyDrift(5e-4, 10.0, &angle2, &scale);
  std::printf("[ item energy ] over 10 s: relative drift %.3g at 1 kHz, %.3g at 2 kHz (ratio %.1f); "
              "energy above rest %.3g J, largest angle %.2f rad\n", d1, d2, d1 / d2, scale, angle1);
  // The energy flows into a spin about the item's thin axis (up to ~37 rad/s, h·ω ≈ 0.04 at 1 kHz).
  EXPECT_GT(angle1, 1.0);     // a large, tumbling 3D motion
  EXPECT_LT(d2, 1e-6);        // the issue's energy bar, met here at 2 kHz for this violent motion
  EXPECT_GT(d1 / d2, 12.0);   // at least 4th order (16)
}

TEST(CompliantPayload, DampingDissipatesAndTheItemSettlesWhereSpringBalancesGravity) {
  const Vec3 g_S(0.0, 0.0, -kG);
  CompliantPayload p = Hanging(6.0, 0.08);
  p.stiffness << 6.0, 0.5, 0.0, 0.5, 4.0, -0.3, 0.0, -0.3, 3.0;
  p.damping << 0.08, 0.01, 0.0, 0.01, 0.06, 0.0, 0.0, 0.0, 0.05;
  p.com_A = Vec3(0.05, -0.03, -0.11);  // not below the pivot: the rest pose is not the equilibrium
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(0.0, 1.0, 0.5));
  x.w_SI_I = Vec3(0.0, 0.0, 2.0);
  const SensorMotion m = AtRest(g_S);
  // With an isotropic spring (a potential ½·k·|θ|²) the energy can only fall: dE/dt = −wᵀ·Λ·w.
  double e_prev = 0.0;
  int increases = 0;
  CompliantPayload iso = p;
  iso.stiffness = 5.0 * Mat3::Identity();
  CompliantItemState y = x;
  e_prev = ItemEnergy(iso, y, g_S);
  for (int k = 0; k < 20000; ++k) {
    y = StepCompliantItemRk4(iso, y, m, m, m, 1e-3);
    const double e = ItemEnergy(iso, y, g_S);
    if (e > e_prev + 1e-12) ++increases;
    e_prev = e;
  }
  EXPECT_EQ(increases, 0);
  EXPECT_LT(y.w_SI_I.norm(), 1e-4);  // settled
  // The anisotropic item settles too, at a deflection where −K·θ balances the gravity torque.
  for (int k = 0; k < 60000; ++k) x = StepCompliantItemRk4(p, x, m, m, m, 1e-3);
  const CompliantDynamics d = EvaluateCompliant(p, x, m);
  const Mat3 R = x.q_SI.toRotationMatrix();
  const Vec3 c_S = R * p.com_A;
  const Vec3 gravity_torque_I = R.transpose() * (p.mass * c_S.cross(g_S));
  const Vec3 theta = RotationVector(x.q_SI);
  std::printf("[ item settles ] |w| %.2g rad/s, deflection %.3f rad, |Kθ − gravity torque| %.2g N·m\n",
              x.w_SI_I.norm(), theta.norm(), (p.stiffness * theta - gravity_torque_I).norm());
  EXPECT_GT(theta.norm(), 0.05);
  EXPECT_LT(x.w_SI_I.norm(), 1e-6);
  EXPECT_LT((p.stiffness * theta - gravity_torque_I).norm(), 1e-7);
  // The static wrench: both weights and their moment about So, with the item deflected.
  const double M = p.tool.mass + p.mass;
  const Vec3 h = p.tool.mass * p.tool.p_SoCm_S + p.mass * (p.pivot_S + c_S);
  EXPECT_LT((d.F_S.head<3>() + M * g_S).norm(), 1e-7);
  EXPECT_LT((d.F_S.tail<3>() + h.cross(g_S)).norm(), 1e-7);
}

TEST(CompliantPayload, LargeAngleSwingFollowsThePlanarPendulumEquation) {
  // A swing about x from 2.6 rad (149°): I_A,xx·θ̈ = −k·θ − λ·θ̇ − m·g·c·sin θ, integrated separately.
  CompliantPayload p = Hanging(2.0, 0.01);
  p.inertia_com = BoxInertia(p.mass, 0.05, 0.09, 0.14);  // principal axes along S: the motion stays planar
  p.com_A = Vec3(0.0, 0.0, -0.12);
  const double c = 0.12, Ixx = p.InertiaAboutPivot()(0, 0), k = 2.0, lambda = 0.01, m = p.mass;
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(2.6, 0.0, 0.0));
  double th = 2.6, om = 0.0;
  const auto f = [&](double a, double b) { return (-k * a - lambda * b - m * kG * c * std::sin(a)) / Ixx; };
  const double h = 1e-4;
  const SensorMotion rest = AtRest(Vec3(0, 0, -kG));
  double worst = 0.0, min_theta = 10.0;
  for (int i = 0; i < 30000; ++i) {
    x = StepCompliantItemRk4(p, x, rest, rest, rest, h);
    const double k1 = om, l1 = f(th, om);
    const double k2 = om + 0.5 * h * l1, l2 = f(th + 0.5 * h * k1, om + 0.5 * h * l1);
    const double k3 = om + 0.5 * h * l2, l3 = f(th + 0.5 * h * k2, om + 0.5 * h * l2);
    const double k4 = om + h * l3, l4 = f(th + h * k3, om + h * l3);
    th += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    om += h / 6 * (l1 + 2 * l2 + 2 * l3 + l4);
    const Vec3 theta = RotationVector(x.q_SI);
    worst = std::max({worst, std::abs(theta.x() - th), std::abs(theta.y()), std::abs(theta.z()),
                      std::abs(x.w_SI_I.x() - om)});
    min_theta = std::min(min_theta, th);
  }
  std::printf("[ large swing ] from 2.6 rad, down to %.2f rad: largest difference to the planar pendulum %.2g\n",
              min_theta, worst);
  EXPECT_LT(min_theta, -M_PI / 2);  // swung through more than 90° on both sides
  EXPECT_LT(worst, 1e-9);
}

// A sensor trajectory with analytic pose, velocity, ω, α and acceleration:
// p_WS(t) sums of sines, R_WS(t) = Rz(φ(t))·Rx(ψ(t)).
struct Kinematics {
  Vec3 p, v, a;
  Mat3 R;
  Vec3 w_S, alpha_S;
};

Kinematics SensorAt(double t) {
  Kinematics k;
  const Vec3 A(0.2, 0.15, 0.1), W(1.3, 2.1, 1.7), P(0.0, 0.5, 1.0);
  for (int i = 0; i < 3; ++i) {
    k.p[i] = A[i] * std::sin(W[i] * t + P[i]);
    k.v[i] = A[i] * W[i] * std::cos(W[i] * t + P[i]);
    k.a[i] = -A[i] * W[i] * W[i] * std::sin(W[i] * t + P[i]);
  }
  const double phi = 0.8 * std::sin(1.1 * t), dphi = 0.88 * std::cos(1.1 * t), ddphi = -0.968 * std::sin(1.1 * t);
  const double psi = 0.6 * std::sin(1.9 * t + 0.3), dpsi = 1.14 * std::cos(1.9 * t + 0.3),
               ddpsi = -2.166 * std::sin(1.9 * t + 0.3);
  k.R = RotZ(phi) * RotX(psi);
  const Vec3 z_S = RotX(psi).transpose() * Vec3::UnitZ();
  k.w_S = z_S * dphi + Vec3::UnitX() * dpsi;
  k.alpha_S = z_S * ddphi - dpsi * Vec3::UnitX().cross(z_S) * dphi + Vec3::UnitX() * ddpsi;
  return k;
}

SensorMotion MotionAt(double t, const Vec3& g_W) {
  const Kinematics k = SensorAt(t);
  return SensorMotion{k.R.transpose() * (k.a - g_W), k.w_S, k.alpha_S};
}

TEST(CompliantPayload, SensorWrenchEqualsTheRateOfChangeOfBothBodiesMomentum) {
  const Vec3 g_W(0.0, 0.0, -kG);
  // First, the test trajectory's own ω and α against finite differences of its rotation.
  for (double t : {0.3, 1.7}) {
    const double d = 1e-5;
    const Mat3 dR = (SensorAt(t + d).R - SensorAt(t - d).R) / (2 * d);
    const Mat3 W = SensorAt(t).R.transpose() * dR;
    ASSERT_LT((Vec3(W(2, 1), W(0, 2), W(1, 0)) - SensorAt(t).w_S).norm(), 1e-8);
    ASSERT_LT(((SensorAt(t + d).w_S - SensorAt(t - d).w_S) / (2 * d) - SensorAt(t).alpha_S).norm(), 1e-8);
  }
  CompliantPayload p = Hanging(5.0, 0.02);
  p.stiffness << 5.0, 0.6, -0.3, 0.6, 3.5, 0.2, -0.3, 0.2, 2.5;  // anisotropic
  p.com_A = Vec3(0.03, -0.02, -0.11);
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(0.7, -0.4, 0.9));
  x.w_SI_I = Vec3(-1.0, 2.0, 0.5);
  const double h = 1e-3;
  const int n = 2000;
  std::vector<Vec3> L(n), H(n);
  std::vector<CompliantItemState> states(n);
  const Mat3 C1 = p.tool.I_Cm_S;
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    states[static_cast<std::size_t>(i)] = x;
    const Kinematics k = SensorAt(t);
    const Vec3 w_W = k.R * k.w_S;
    // Tool.
    const Vec3 r1 = k.p + k.R * p.tool.p_SoCm_S;
    const Vec3 v1 = k.v + w_W.cross(k.R * p.tool.p_SoCm_S);
    // Item.
    const Mat3 R_WI = k.R * x.q_SI.toRotationMatrix();
    const Vec3 rA = k.R * p.pivot_S, cW = R_WI * p.com_A;
    const Vec3 r2 = k.p + rA + cW;
    const Vec3 W2 = k.R * (k.w_S + x.q_SI.toRotationMatrix() * x.w_SI_I);
    const Vec3 v2 = k.v + w_W.cross(rA) + W2.cross(cW);
    L[static_cast<std::size_t>(i)] = p.tool.mass * v1 + p.mass * v2;
    H[static_cast<std::size_t>(i)] = r1.cross(p.tool.mass * v1) + k.R * C1 * k.R.transpose() * w_W +
                                     r2.cross(p.mass * v2) + R_WI * p.inertia_com * R_WI.transpose() * W2;
    x = StepCompliantItemRk4(p, x, MotionAt(t, g_W), MotionAt(t + 0.5 * h, g_W), MotionAt(t + h, g_W), h);
  }
  double worst_f = 0.0, worst_t = 0.0, scale_f = 0.0, scale_t = 0.0;
  for (int i = 2; i < n - 2; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const auto d5 = [&](const std::vector<Vec3>& y) {
      return Vec3((-y[u + 2] + 8.0 * y[u + 1] - 8.0 * y[u - 1] + y[u - 2]) / (12.0 * h));
    };
    const double t = i * h;
    const Kinematics k = SensorAt(t);
    const Mat3 R_SI = states[u].q_SI.toRotationMatrix();
    const Vec3 r1 = k.p + k.R * p.tool.p_SoCm_S, r2 = k.p + k.R * (p.pivot_S + R_SI * p.com_A);
    const Vec3 f_W = d5(L) - (p.tool.mass + p.mass) * g_W;
    const Vec3 tau_O = d5(H) - r1.cross(p.tool.mass * g_W) - r2.cross(p.mass * g_W);
    const Vec3 tau_So = tau_O - k.p.cross(f_W);
    const Vec6 F = EvaluateCompliant(p, states[u], MotionAt(t, g_W)).F_S;
    worst_f = std::max(worst_f, (k.R.transpose() * f_W - F.head<3>()).norm());
    worst_t = std::max(worst_t, (k.R.transpose() * tau_So - F.tail<3>()).norm());
    scale_f = std::max(scale_f, F.head<3>().norm());
    scale_t = std::max(scale_t, F.tail<3>().norm());
  }
  std::printf("[ momentum ] F_S vs d/dt of the momentum: force %.2g N of %.3g N, torque %.2g N·m of %.3g N·m\n",
              worst_f, scale_f, worst_t, scale_t);
  EXPECT_LT(worst_f, 1e-6 * scale_f);
  EXPECT_LT(worst_t, 1e-6 * scale_t);
}

TEST(CompliantPayload, WrenchIsAffineInTheSensorAccelerationThroughTheArticulatedInertia) {
  std::mt19937_64 rng(5);
  CompliantPayload p = Hanging(5.0, 0.02);
  p.com_A = Vec3(0.03, -0.02, -0.11);
  for (int trial = 0; trial < 20; ++trial) {
    p.tool = test::GripperClassPayload(rng);
    CompliantItemState x;
    x.q_SI = Eigen::Quaterniond(test::RandomRotation(rng));
    x.w_SI_I = test::RandomVec3(rng, 3.0);
    const SensorMotion m = test::RandomMotion(rng);
    const SensorMotion m0{Vec3::Zero(), m.w_WS_S, Vec3::Zero()};
    const Mat6 L = CompliantArticulatedInertia(p, x);
    Vec6 a;
    a << m.specific_force_S, m.alpha_WS_S;
    const Vec6 direct = EvaluateCompliant(p, x, m).F_S;
    const Vec6 affine = L * a + EvaluateCompliant(p, x, m0).F_S;
    EXPECT_LT((direct - affine).norm(), 1e-12 * direct.norm());
    EXPECT_LT((L - L.transpose()).norm(), 1e-14 * L.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat6>(L).eigenvalues().minCoeff(), -1e-12 * L.norm());
  }
}

TEST(CompliantPayload, RotationVectorIsTheShortestAndRoundTrips) {
  std::mt19937_64 rng(9);
  for (int i = 0; i < 100; ++i) {
    const Vec3 axis = test::RandomVec3(rng, 1.0).normalized();
    const double angle = test::Uniform(rng, 0.0, 3.1);
    const Eigen::Quaterniond q = QuaternionFromRotationVector(angle * axis);
    EXPECT_LT((RotationVector(q) - angle * axis).norm(), 1e-13);
    EXPECT_LT((RotationVector(Eigen::Quaterniond(-q.coeffs())) - angle * axis).norm(), 1e-13);
    EXPECT_LT((q.toRotationMatrix() - Eigen::AngleAxisd(angle, axis).toRotationMatrix()).norm(), 1e-14);
  }
  EXPECT_LT((RotationVector(QuaternionFromRotationVector(Vec3(1e-10, -2e-10, 3e-10))) - Vec3(1e-10, -2e-10, 3e-10))
                .norm(), 1e-24);
}

TEST(CompliantPayload, ValidateNamesTheField) {
  const auto message = [](const CompliantPayload& p) {
    try {
      p.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(Hanging(1.0, 0.1)), "no error");
  CompliantPayload p = Hanging(1.0, 0.1);
  p.mass = 0.0;
  EXPECT_NE(message(p).find("'mass'"), std::string::npos) << message(p);
  p = Hanging(1.0, 0.1);
  p.stiffness(0, 1) = 0.5;
  EXPECT_NE(message(p).find("'stiffness': not symmetric"), std::string::npos) << message(p);
  p = Hanging(-1.0, 0.1);
  EXPECT_NE(message(p).find("'stiffness': not positive semidefinite"), std::string::npos) << message(p);
  p = Hanging(1.0, -0.1);
  EXPECT_NE(message(p).find("'damping'"), std::string::npos) << message(p);
  p = Hanging(1.0, 0.1);
  p.inertia_com = Vec3(1e-3, 1e-3, 3e-3).asDiagonal();
  EXPECT_NE(message(p).find("'inertia_com': principal moments break the triangle"), std::string::npos) << message(p);
  p.inertia_com = Vec3(1e-3, 1e-3, 0.0).asDiagonal();
  EXPECT_NE(message(p).find("'inertia_com': not positive definite"), std::string::npos) << message(p);
  p = Hanging(1.0, 0.1);
  p.pivot_S.x() = std::nan("");
  EXPECT_NE(message(p).find("'pivot_S'"), std::string::npos) << message(p);
  p = Hanging(1.0, 0.1);
  p.tool.mass = -1.0;
  EXPECT_NE(message(p).find("'tool.mass'"), std::string::npos) << message(p);
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = heft::test::TestTmpPath(name);
  std::ofstream(path) << text;
  return path;
}

TEST(CompliantPayload, LoadsTheItemFileWithTheParallelAxisTheorem) {
  const RigidPayload tool = Hanging(1, 1).tool;
  const std::string path = WriteFile("item.json", R"({
    "pivot": [0.01, -0.02, 0.09],
    "stiffness": 4.5,
    "damping": [[0.05, 0.01, 0], [0.01, 0.04, 0], [0, 0, 0.03]],
    "item": {"mass": 0.8, "com": [0.02, 0.0, -0.1],
             "inertia_pivot": [0.0125, 0.0001, 0.0017, 0.0131, -0.0002, 0.0021]},
    "note": "ignored"
  })");
  const CompliantPayload p = LoadCompliantPayloadJson(path, tool);
  EXPECT_EQ(p.tool.mass, tool.mass);
  EXPECT_EQ(p.pivot_S, Vec3(0.01, -0.02, 0.09));
  EXPECT_EQ(p.stiffness, 4.5 * Mat3::Identity());
  EXPECT_EQ(p.damping(0, 1), 0.01);
  EXPECT_EQ(p.damping(2, 2), 0.03);
  EXPECT_EQ(p.mass, 0.8);
  EXPECT_EQ(p.com_A, Vec3(0.02, 0.0, -0.1));
  Mat3 I_A;
  I_A << 0.0125, 0.0001, 0.0017, 0.0001, 0.0131, -0.0002, 0.0017, -0.0002, 0.0021;
  EXPECT_LT((p.InertiaAboutPivot() - I_A).norm(), 1e-15);
  // Ixx about the COM: 0.0125 − 0.8·(0² + 0.1²) = 0.0045; Ixz: 0.0017 + 0.8·0.02·(−0.1) = 0.0001.
  EXPECT_NEAR(p.inertia_com(0, 0), 0.0045, 1e-15);
  EXPECT_NEAR(p.inertia_com(0, 2), 0.0001, 1e-15);
}

TEST(CompliantPayload, ItemFileErrorsNameFileAndField) {
  const RigidPayload tool;
  const auto error = [&](const std::string& text) {
    const std::string path = WriteFile("bad_item.json", text);
    try {
      (void)LoadCompliantPayloadJson(path, tool);
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      return what;
    }
    return std::string("no error");
  };
  const std::string good_item = R"("item": {"mass": 0.8, "com": [0, 0, -0.1], "inertia_pivot": [0.01, 0, 0, 0.01, 0, 0.002]})";
  EXPECT_EQ(error(R"({"pivot": [0, 0, 0.1], "stiffness": 1, "damping": 0.1, )" + good_item + "}"), "no error");
  EXPECT_NE(error(R"({"pivot": [0, 0, 0.1], "stiffness": 1, "damping": 0.1, "item": {"com": [0, 0, -0.1], "inertia_pivot": [0.01, 0, 0, 0.01, 0, 0.002]}})")
                .find("field 'item.mass': missing"), std::string::npos);
  EXPECT_NE(error(R"({"pivot": [0, 0, 0.1], "stiffness": 1, "damping": 0.1, "item": {"mass": -1, "com": [0, 0, -0.1], "inertia_pivot": [0.01, 0, 0, 0.01, 0, 0.002]}})")
                .find("field 'item.mass': must be positive"), std::string::npos);
  EXPECT_NE(error(R"({"pivot": [0, 0], "stiffness": 1, "damping": 0.1, )" + good_item + "}").find("field 'pivot'"),
            std::string::npos);
  EXPECT_NE(error(R"({"pivot": [0, 0, 0.1], "stiffness": [[1, 2, 0], [0, 1, 0], [0, 0, 1]], "damping": 0.1, )" +
                  good_item + "}").find("field 'stiffness': not symmetric"), std::string::npos);
  EXPECT_NE(error(R"({"pivot": [0, 0, 0.1], "stiffness": 1, "damping": "x", )" + good_item + "}")
                .find("field 'damping'"), std::string::npos);
  EXPECT_NE(error(R"({"pivot": [0, 0, 0.1], "stiffness": 1, "damping": 0.1, "item": {"mass": 0.8, "com": [0, 0, -0.1], "inertia_pivot": [0.007, 0, 0, 0.01, 0, 0.002]}})")
                .find("field 'item.inertia_pivot'"), std::string::npos);  // about the COM: Ixx < 0
  EXPECT_NE(error(R"({"pivot": [0, 0, 0.1], "stiffness": 1, "damping": 0.1, "item": {"mass": 0.8, "com": [0, 0, -0.1], "inertia_pivot": [0.01, 0, 0]}})")
                .find("field 'item.inertia_pivot'"), std::string::npos);
  EXPECT_NE(error("{ not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error(R"({"stiffness": 1})").find("field 'pivot': missing"), std::string::npos);
}

}  // namespace
}  // namespace heft
