// The linearised compliant model against the nonlinear one (error of second order in the swing
// amplitude), the planar small-oscillation frequency (corrected A.17) against a free swing of the
// nonlinear model, the item's wrench at the pivot against the spring torque, and the online
// compensator.
#include "heft/compliant/spring_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "heft/spatial/so3.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using test::kG;

using test::BoxInertia;

/// Tool plus an item hanging 12 cm below a pivot (COM straight down in a z-up sensor at rest).
CompliantPayload HangingSpringModel(double k, double lambda, bool rotated_inertia) {
  CompliantPayload p;
  p.tool.mass = 0.6;
  p.tool.p_SoCm_S = Vec3(0.01, -0.005, 0.04);
  p.tool.I_Cm_S = BoxInertia(0.6, 0.06, 0.05, 0.08);
  p.pivot_S = Vec3(0.005, 0.01, 0.08);
  p.mass = 0.9;
  p.com_A = Vec3(0.0, 0.0, -0.12);
  const Mat3 R = rotated_inertia ? Mat3(RotX(0.3) * RotY(-0.2) * RotZ(0.5)) : Mat3::Identity();
  p.inertia_com = R * BoxInertia(0.9, 0.05, 0.09, 0.14) * R.transpose();
  p.stiffness = k * Mat3::Identity();
  p.damping = lambda * Mat3::Identity();
  return p;
}

/// The sensor moves with amplitude ε: a translation along y and x (two sines) and a tilt about x,
/// gravity (0, 0, −g) in the world. Everything analytic.
SensorMotion MotionAtSpringModel(double eps, double t) {
  const double w1 = 5.3, w2 = 7.1, w3 = 3.7;
  const double tilt_amp = eps * 0.5, y_amp = eps * 0.05, x_amp = eps * 0.03;
  const double tilt = tilt_amp * std::sin(w3 * t);
  const double dtilt = tilt_amp * w3 * std::cos(w3 * t);
  const double ddtilt = -tilt_amp * w3 * w3 * std::sin(w3 * t);
  const Vec3 a_W(-x_amp * w2 * w2 * std::sin(w2 * t), -y_amp * w1 * w1 * std::sin(w1 * t), 0.0);
  const Mat3 R_WS = RotX(tilt);
  SensorMotion m;
  m.specific_force_S = R_WS.transpose() * (a_W - Vec3(0, 0, -kG));
  m.w_WS_S = Vec3(dtilt, 0, 0);
  m.alpha_WS_S = Vec3(ddtilt, 0, 0);
  return m;
}

struct ScalingRun {
  double wrench_error = 0.0;  ///< max |F_linear − F_nonlinear| (N and N·m together)
  double angle_error = 0.0;   ///< max |θ_linear − θ_nonlinear| (rad)
  double swing = 0.0;         ///< max |θ_nonlinear| (rad)
  double dynamic = 0.0;       ///< max |F_nonlinear − F at rest| (how big the signal is)
};

ScalingRun RunPair(const CompliantPayload& p, double eps) {
  CompliantItemState x;
  const Vec3 theta0 = eps * Vec3(0.6, -0.4, 0.2);
  const Vec3 w0 = eps * Vec3(-1.0, 2.0, 0.5);
  x.q_SI = QuaternionFromRotationVector(theta0);
  x.w_SI_I = w0;
  LinearSwingState y{theta0, w0};
  const Vec6 rest = EvaluateCompliant(p, CompliantItemState{}, MotionAtSpringModel(0.0, 0.0)).F_S;
  const double h = 1e-3;
  ScalingRun r;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * h;
    const SensorMotion m = MotionAtSpringModel(eps, t);
    const Vec6 F_nl = EvaluateCompliant(p, x, m).F_S;
    const Vec6 F_lin = EvaluateLinearSwing(p, y, m).F_S;
    r.wrench_error = std::max(r.wrench_error, (F_nl - F_lin).cwiseAbs().maxCoeff());
    r.angle_error = std::max(r.angle_error, (RotationVector(x.q_SI) - y.theta).cwiseAbs().maxCoeff());
    r.swing = std::max(r.swing, RotationVector(x.q_SI).norm());
    r.dynamic = std::max(r.dynamic, (F_nl - rest).cwiseAbs().maxCoeff());
    const SensorMotion mh = MotionAtSpringModel(eps, t + 0.5 * h), m1 = MotionAtSpringModel(eps, t + h);
    x = StepCompliantItemRk4(p, x, m, mh, m1, h);
    y = StepLinearSwingRk4(p, y, m, mh, m1, h);
  }
  return r;
}

TEST(SpringModel, LinearisedModelErrorScalesAsTheSwingAngleSquared) {
  for (const bool rotated : {false, true}) {
    const CompliantPayload p = HangingSpringModel(2.0, 0.02, rotated);
    std::vector<ScalingRun> runs;
    const double eps[] = {0.4, 0.2, 0.1, 0.05};
    for (double e : eps) runs.push_back(RunPair(p, e));
    for (std::size_t i = 0; i < runs.size(); ++i) {
      std::printf("[ linearised, %s inertia ] eps %.3f: swing up to %.4f rad, wrench %.3g (error %.3g = %.3g·swing²), "
                  "angle error %.3g rad\n", rotated ? "rotated" : "diagonal", eps[i], runs[i].swing, runs[i].dynamic,
                  runs[i].wrench_error, runs[i].wrench_error / (runs[i].swing * runs[i].swing), runs[i].angle_error);
    }
    EXPECT_GT(runs[0].swing, 0.2);  // the largest run really swings
    for (std::size_t i = 1; i < runs.size(); ++i) {
      // Halving the amplitude halves the swing and the signal but quarters the error.
      const double swing_ratio = runs[i - 1].swing / runs[i].swing;
      EXPECT_NEAR(swing_ratio, 2.0, 0.2);
      EXPECT_NEAR(runs[i - 1].dynamic / runs[i].dynamic, 2.0, 0.25);
      const double wrench_ratio = runs[i - 1].wrench_error / runs[i].wrench_error;
      const double angle_ratio = runs[i - 1].angle_error / runs[i].angle_error;
      EXPECT_GT(wrench_ratio, 3.4) << i;
      EXPECT_LT(wrench_ratio, 4.6) << i;
      EXPECT_GT(angle_ratio, 3.4) << i;
      EXPECT_LT(angle_ratio, 4.6) << i;
    }
    // A wrong first-order term would leave an error proportional to the signal; this one is a few %.
    EXPECT_LT(runs.back().wrench_error, 0.05 * runs.back().dynamic);
  }
}

TEST(SpringModel, PlanarSmallSwingFrequencyMatchesAFreeSwingOfTheNonlinearModel) {
  // Corrected A.17: ω0 = √((k + m·g·c)/I_xx) with I_xx about the pivot, Q = ω0·I_xx/λ.
  for (const double k : {0.0, 1.5, 8.0}) {
    const CompliantPayload p = HangingSpringModel(k, 0.0, false);
    const SensorMotion rest{Vec3(0, 0, kG), Vec3::Zero(), Vec3::Zero()};
    const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), rest.specific_force_S);
    CompliantItemState x;
    x.q_SI = QuaternionFromRotationVector(Vec3(0.01, 0, 0));
    // Time the upward zero crossings of θx over 20 periods.
    const double h = 1e-4;
    double prev = 0.01, first = -1, last = -1;
    int crossings = 0;
    for (int i = 1; crossings < 21; ++i) {
      x = StepCompliantItemRk4(p, x, rest, rest, rest, h);
      const double th = RotationVector(x.q_SI).x();
      if (prev < 0 && th >= 0) {
        const double tc = (i - 1) * h + h * (-prev) / (th - prev);
        if (first < 0) first = tc;
        last = tc;
        ++crossings;
      }
      prev = th;
    }
    const double w_measured = 2 * M_PI * 20 / (last - first);
    std::printf("[ planar swing k %.1f ] ω0 formula %.6f rad/s, nonlinear free swing %.6f rad/s\n", k,
                f.natural_frequency, w_measured);
    EXPECT_NEAR(w_measured / f.natural_frequency, 1.0, 1e-4);
  }
  const CompliantPayload p = HangingSpringModel(1.5, 0.03, false);
  const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), Vec3(0, 0, kG));
  EXPECT_NEAR(f.quality_factor, f.natural_frequency * f.inertia / 0.03, 1e-12);
  EXPECT_NEAR(f.gravity_stiffness, 0.9 * kG * 0.12, 1e-12);
}

TEST(SpringModel, ItemWrenchAtThePivotCarriesExactlyTheSpringTorque) {
  // The ball joint transmits no torque but the spring-damper's: τ_A = R_SI·(−K·θ − Λ·w).
  const CompliantPayload p = HangingSpringModel(2.0, 0.05, true);
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(0.5, -0.3, 0.2));
  x.w_SI_I = Vec3(0.4, 1.0, -2.0);
  const SensorMotion m{Vec3(1.0, -2.0, 9.0), Vec3(0.3, -0.5, 0.8), Vec3(2.0, 1.0, -3.0)};
  const CompliantDynamics d = EvaluateCompliant(p, x, m);
  const Vec6 at_pivot = ItemWrenchAtPivot(p.tool, p.pivot_S, d.F_S, m);
  const Vec3 expected = x.q_SI.normalized().toRotationMatrix() * d.spring_torque_I;
  EXPECT_LT((at_pivot.tail<3>() - expected).norm(), 1e-12 * expected.norm());
  // Its force is the item's mass times the acceleration of its COM minus gravity.
  const Vec3 s_A = PivotSpecificForce(p.pivot_S, m);
  EXPECT_GT((at_pivot.head<3>() - p.mass * s_A).norm(), 0.1);
}

TEST(SpringModel, CompensatorRecoversAContactWrenchOnASwingingPayload) {
  const CompliantPayload p = HangingSpringModel(2.0, 0.05, true);
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(0.3, -0.2, 0.1));
  CompliantCompensator known(p, x);
  CompliantCompensator unknown(p);  // starts believing the item is at rest
  const double h = 1e-3;
  double err_known = 0, err_unknown_late = 0, err_unknown_early = 0;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k * h;
    const SensorMotion m = MotionAtSpringModel(1.0, t);
    const Vec6 contact = (Vec6() << std::sin(t), 0.5, -1.0, 0.02 * std::cos(2 * t), 0.0, 0.01).finished();
    const Vec6 F = EvaluateCompliant(p, x, m).F_S + contact;
    err_known = std::max(err_known, (known.Update(t, F, m) - contact).cwiseAbs().maxCoeff());
    const double e = (unknown.Update(t, F, m) - contact).cwiseAbs().maxCoeff();
    if (t < 1.0) err_unknown_early = std::max(err_unknown_early, e);
    if (t > 18.0) err_unknown_late = std::max(err_unknown_late, e);
    x = StepCompliantItemRk4(p, x, m, MotionAtSpringModel(1.0, t + 0.5 * h), MotionAtSpringModel(1.0, t + h), h);
  }
  std::printf("[ compensator ] known start: max error %.3g; unknown start: %.3g in the first second, %.3g after 18 s\n",
              err_known, err_unknown_early, err_unknown_late);
  // The compensator's midpoint motion is the mean of two samples (the run above uses the exact one).
  EXPECT_LT(err_known, 1e-5);
  EXPECT_GT(err_unknown_early, 0.1);
  EXPECT_LT(err_unknown_late, 0.01 * err_unknown_early);
}

}  // namespace
}  // namespace heft
