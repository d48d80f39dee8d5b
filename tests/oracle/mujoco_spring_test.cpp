// The compliant grasp against MuJoCo 2.2: a tool welded to a site sensor and an
// item on a ball joint with `stiffness` and `damping` (support/mujoco_payload_sim.hpp,
// SimulateMujocoSpring: the carrier's joints prescribed, the item integrated with MuJoCo's own
// equations of motion), logged through MuJoCo's force, torque, accelerometer and gyro site sensors
// and mj_objectAcceleration, with Nadeau et al.'s low noise (0.05 N, 0.0025 N·m, 0.025 m/s²,
// 0.25 rad/s²; gyro 0.005 rad/s). The sine method must recover k and λ within 5 % and ω0 within 1 %;
// the time-domain method the item's mass within 2 % and k, λ within 5 % on a multi-sine motion;
// the sweep method (not required by the issue) the same as the sine method, from a stepped sine. True ω0 and Q below
// are computed from the MJCF's parameters by the planar small-swing formulas (docs/compliant_payload.md, A.17
// corrected), not by heft.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "heft/compliant/spring_identification.hpp"
#include "heft/sim/compliant_payload.hpp"
#include "heft/spatial/so3.hpp"
#include "support/mujoco_payload_sim.hpp"

namespace heft {
namespace {

constexpr double kG = 9.81;
constexpr double kPi = std::numbers::pi;

Mat3 BoxInertia(double m, double a, double b, double c) {
  return (m / 12.0) * Vec3(b * b + c * c, a * a + c * c, a * a + b * b).asDiagonal().toDenseMatrix();
}

test::MujocoSpringConfig BaseConfig() {
  test::MujocoSpringConfig c;
  c.tool.mass = 0.6;
  c.tool.p_SoCm_S = Vec3(0.01, -0.005, 0.04);
  c.tool.I_Cm_S = BoxInertia(0.6, 0.06, 0.05, 0.08);
  c.pivot_S = Vec3(0.005, 0.01, 0.08);
  c.item_mass = 0.9;
  c.item_com_A = Vec3(0.0, 0.0, -0.12);
  c.item_inertia_com = BoxInertia(0.9, 0.05, 0.09, 0.14);
  c.stiffness = 1.5;
  c.damping = 0.02;
  c.sigma_force = 0.05;
  c.sigma_torque = 0.0025;
  c.sigma_accel = 0.025;
  c.sigma_gyro = 0.005;
  c.sigma_angular_accel = 0.25;
  return c;
}

/// ω0 and Q of the swing about the sensor's x axis for an item hanging along −z:
/// ω0 = √((k + m·g·c)/I_xx,pivot), Q = ω0·I_xx,pivot/λ.
struct TrueSwing {
  double w0, Q, I;
};
TrueSwing TrueSwingAboutX(const test::MujocoSpringConfig& c) {
  const Vec3& r = c.item_com_A;
  const double I = c.item_inertia_com(0, 0) + c.item_mass * (r.y() * r.y() + r.z() * r.z());
  const double w0 = std::sqrt((c.stiffness + c.item_mass * kG * (-r.z())) / I);
  return {w0, w0 * I / c.damping, I};
}

std::vector<SpringSample> ToSpringSamples(const std::vector<test::MujocoSample>& log) {
  std::vector<SpringSample> out;
  out.reserve(log.size());
  for (const test::MujocoSample& s : log) {
    SpringSample x;
    x.t = s.t;
    x.wrench = s.wrench;
    x.motion.specific_force_S = s.specific_force_S;
    x.motion.w_WS_S = s.w_WS_S;
    x.motion.alpha_WS_S = s.alpha_WS_S;
    out.push_back(x);
  }
  return out;
}

SpringOptions OptionsFor(const test::MujocoSpringConfig& c) {
  SpringOptions o;
  o.tool = c.tool;
  o.pivot_S = c.pivot_S;
  return o;
}

/// The carrier translates along y: y = amp·sin(ωt).
test::CarrierMotion SineY(double amp, double w) {
  return [amp, w](double t, double* q, double* dq, double* ddq) {
    for (int j = 0; j < 6; ++j) q[j] = dq[j] = ddq[j] = 0.0;
    q[1] = amp * std::sin(w * t);
    dq[1] = amp * w * std::cos(w * t);
    ddq[1] = -amp * w * w * std::sin(w * t);
  };
}

/// A stepped sine along y: y = amp·sin φ, each step a whole number of periods (about `seconds`) at its
/// frequency, starting at the crest (velocity continuous at the steps). Returns the log's length via
/// `duration`.
test::CarrierMotion SteppedSineY(double amp, const std::vector<double>& w, double seconds, double& duration) {
  std::vector<double> t_start{0.0};
  for (double wk : w) t_start.push_back(t_start.back() + std::round(seconds * wk / (2 * kPi)) * 2 * kPi / wk);
  duration = t_start.back();
  return [amp, w, t_start](double t, double* q, double* dq, double* ddq) {
    for (int j = 0; j < 6; ++j) q[j] = dq[j] = ddq[j] = 0.0;
    std::size_t k = 0;
    while (k + 1 < w.size() && t >= t_start[k + 1]) ++k;
    const double phi = kPi / 2 + w[k] * (t - t_start[k]);
    q[1] = amp * std::sin(phi);
    dq[1] = amp * w[k] * std::cos(phi);
    ddq[1] = -amp * w[k] * w[k] * std::sin(phi);
  };
}

/// Translation and rotation of every carrier joint by sums of sines (none at the item's resonance).
test::CarrierMotion MultiSine() {
  struct Term {
    int joint;
    double amp, w, phase;
  };
  static const Term terms[] = {{0, 0.010, 4.3, 0.0}, {1, 0.008, 6.1, 0.4}, {2, 0.005, 9.7, 1.0},
                               {3, 0.08, 2.3, 0.7},  {4, 0.04, 3.7, 0.3},  {5, 0.05, 2.9, 0.0},
                               {0, 0.004, 7.3, 2.0}, {5, 0.02, 5.3, 1.1}};
  return [](double t, double* q, double* dq, double* ddq) {
    for (int j = 0; j < 6; ++j) q[j] = dq[j] = ddq[j] = 0.0;
    for (const Term& k : terms) {
      const double a = k.w * t + k.phase;
      q[k.joint] += k.amp * std::sin(a);
      dq[k.joint] += k.amp * k.w * std::cos(a);
      ddq[k.joint] -= k.amp * k.w * k.w * std::sin(a);
    }
  };
}

/// A tool that turns while it translates: the carrier yaws by ±1 rad (hinge z, 1.5 rad/s) and tilts
/// (hinge x) while it translates along x and y below the item's resonance.
test::CarrierMotion TurnWhileTranslating() {
  struct Term {
    int joint;
    double amp, w, phase;
  };
  static const Term terms[] = {{0, 0.008, 8.1, 0.0}, {1, 0.008, 10.3, 0.5}, {2, 0.004, 6.7, 1.2},
                               {3, 1.0, 1.5, 0.0},   {5, 0.06, 3.1, 0.4}};
  return [](double t, double* q, double* dq, double* ddq) {
    for (int j = 0; j < 6; ++j) q[j] = dq[j] = ddq[j] = 0.0;
    for (const Term& k : terms) {
      const double a = k.w * t + k.phase;
      q[k.joint] += k.amp * std::sin(a);
      dq[k.joint] += k.amp * k.w * std::cos(a);
      ddq[k.joint] -= k.amp * k.w * k.w * std::sin(a);
    }
  };
}

TEST(MujocoSpring, HarnessAgreesWithHeftsNonlinearModelOnTheSameMotion) {
  // The harness itself: the clean MuJoCo wrench against heft's compliant model (validated against
  // MuJoCo's mj_inverse in mujoco_compliant_test.cpp) driven by the clean MuJoCo motion. heft's
  // step needs the motion at the midpoint; the mean of two samples is used, so agreement is at the
  // level of that approximation (h²), not 1e-12.
  test::MujocoSpringConfig c = BaseConfig();
  c.duration_s = 4.0;
  c.rate_hz = 1000.0;
  c.item_q0 = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3(1, 0.4, 0).normalized()));
  c.carrier_motion = MultiSine();
  const test::MujocoSpringLog log = SimulateMujocoSpring(c);
  CompliantPayload p;
  p.tool = c.tool;
  p.pivot_S = c.pivot_S;
  p.mass = c.item_mass;
  p.com_A = c.item_com_A;
  p.inertia_com = c.item_inertia_com;
  p.stiffness = c.stiffness * Mat3::Identity();
  p.damping = c.damping * Mat3::Identity();
  CompliantItemState x;
  x.q_SI = c.item_q0;
  double df = 0, dt = 0, sf = 0, st = 0;
  for (std::size_t i = 0; i < log.clean.size(); ++i) {
    const test::MujocoSample& s = log.clean[i];
    SensorMotion m{s.specific_force_S, s.w_WS_S, s.alpha_WS_S};
    const Vec6 F = EvaluateCompliant(p, x, m).F_S;
    df = std::max(df, (F.head<3>() - s.wrench.head<3>()).norm());
    dt = std::max(dt, (F.tail<3>() - s.wrench.tail<3>()).norm());
    sf = std::max(sf, s.wrench.head<3>().norm());
    st = std::max(st, s.wrench.tail<3>().norm());
    if (i + 1 < log.clean.size()) {
      const test::MujocoSample& n = log.clean[i + 1];
      SensorMotion e{n.specific_force_S, n.w_WS_S, n.alpha_WS_S};
      SensorMotion mid{0.5 * (m.specific_force_S + e.specific_force_S), 0.5 * (m.w_WS_S + e.w_WS_S),
                       0.5 * (m.alpha_WS_S + e.alpha_WS_S)};
      x = StepCompliantItemRk4(p, x, m, mid, e, n.t - s.t);
    }
  }
  std::printf("[ harness ] 4 s, item up to %.2f rad: heft vs MuJoCo force %.2g of %.3g N, torque %.2g of %.3g N·m; "
              "ball-dof residual %.2g N·m of a spring torque up to %.3g\n",
              log.max_swing_rad, df, sf, dt, st, log.max_ball_residual, log.max_spring_torque);
  EXPECT_GT(log.max_swing_rad, 0.25);
  EXPECT_LT(df, 1e-6 * sf);
  EXPECT_LT(dt, 1e-6 * st);
  EXPECT_LT(log.max_ball_residual, 1e-9 * log.max_spring_torque);
}

TEST(MujocoSpring, SineMethodRecoversStiffnessDampingAndResonance) {
  for (const double detune : {1.0, 0.97, 1.04}) {
    test::MujocoSpringConfig c = BaseConfig();
    const TrueSwing truth = TrueSwingAboutX(c);
    c.duration_s = 40.0;
    c.rate_hz = 1000.0;
    c.substeps = 2;
    c.seed = 11 + static_cast<std::uint64_t>(100 * detune);
    c.carrier_motion = SineY(0.001, detune * truth.w0);
    const test::MujocoSpringLog log = SimulateMujocoSpring(c);
    const SpringEstimate e = IdentifySpringSine(ToSpringSamples(log.noisy), OptionsFor(c));
    const double f0 = truth.w0 / (2 * kPi);
    std::printf("[ MuJoCo sine, ω = %.2f·ω0 ] k %.4f ± %.2g (1.5, %+.2f %%), λ %.5f ± %.2g (0.02, %+.2f %%), "
                "f0 %.4f Hz (%.4f, %+.3f %%), Q %.2f (%.2f), m %.4f (0.9), c %.4f (0.12), I %.5f (%.5f), "
                "swing %.3f rad\n",
                detune, e.stiffness(0, 0), e.std_stiffness[0], 100 * (e.stiffness(0, 0) / 1.5 - 1), e.damping(0, 0),
                e.std_damping[0], 100 * (e.damping(0, 0) / 0.02 - 1), e.natural_frequency_hz, f0,
                100 * (e.natural_frequency_hz / f0 - 1), e.quality_factor, truth.Q, e.mass, e.com.norm(),
                e.inertia_swing_axis, truth.I, e.swing_amplitude);
    EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
    EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
    EXPECT_NEAR(e.natural_frequency_hz, f0, 0.01 * f0);
    EXPECT_NEAR(e.quality_factor, truth.Q, 0.05 * truth.Q);
    EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
  }
}

TEST(MujocoSpring, SweepMethodRecoversStiffnessDampingAndResonanceFromASteppedSine) {
  test::MujocoSpringConfig c = BaseConfig();
  const TrueSwing truth = TrueSwingAboutX(c);
  std::vector<double> w;
  for (double r : {0.85, 0.92, 0.97, 1.0, 1.03, 1.08, 1.15}) w.push_back(r * truth.w0);
  c.carrier_motion = SteppedSineY(0.001, w, 12.0, c.duration_s);
  c.rate_hz = 500.0;
  c.substeps = 4;
  c.seed = 23;
  const test::MujocoSpringLog log = SimulateMujocoSpring(c);
  const SpringEstimate e = IdentifySpringSweep(ToSpringSamples(log.noisy), OptionsFor(c));
  const double f0 = truth.w0 / (2 * kPi);
  std::printf("[ MuJoCo sweep, 7 steps 0.85-1.15·ω0, %.0f s ] k %.4f ± %.2g (1.5, %+.2f %%), λ %.5f ± %.2g (0.02, %+.2f %%), "
              "f0 %.4f ± %.2g Hz (%.4f, %+.3f %%), Q %.2f (%.2f), m %.4f, c %.4f, I %.5f (%.5f), %zu steps used\n",
              c.duration_s, e.stiffness(0, 0), e.std_stiffness[0], 100 * (e.stiffness(0, 0) / 1.5 - 1), e.damping(0, 0),
              e.std_damping[0], 100 * (e.damping(0, 0) / 0.02 - 1), e.natural_frequency_hz, e.std_natural_frequency_hz,
              f0, 100 * (e.natural_frequency_hz / f0 - 1), e.quality_factor, truth.Q, e.mass, e.com.norm(),
              e.inertia_swing_axis, truth.I, e.sweep_frequencies_hz.size());
  EXPECT_EQ(e.sweep_frequencies_hz.size(), 7u);
  EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
  EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
  EXPECT_NEAR(e.natural_frequency_hz, f0, 0.01 * f0);
  EXPECT_NEAR(e.quality_factor, truth.Q, 0.05 * truth.Q);
  EXPECT_NEAR(e.inertia_swing_axis, truth.I, 0.05 * truth.I);
  EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
}

TEST(MujocoSpring, TimeMethodRecoversMassStiffnessAndDampingOnAMultiSineMotion) {
  test::MujocoSpringConfig c = BaseConfig();
  const Mat3 R = RotX(0.2) * RotZ(0.4);
  c.item_inertia_com = R * BoxInertia(0.9, 0.05, 0.09, 0.14) * R.transpose();
  c.item_com_A = Vec3(0.005, -0.004, -0.12);
  c.duration_s = 20.0;
  c.rate_hz = 500.0;
  c.substeps = 4;
  c.seed = 5;
  c.carrier_motion = MultiSine();
  const test::MujocoSpringLog log = SimulateMujocoSpring(c);
  const SpringEstimate e = IdentifySpringTime(ToSpringSamples(log.noisy), OptionsFor(c));
  std::printf("[ MuJoCo time, multi-sine, noisy motion ] m %.4f ± %.2g (0.9, %+.2f %%), k %.4f ± %.2g (1.5, %+.2f %%), "
              "λ %.5f ± %.2g (0.02, %+.2f %%), com (%.4f %.4f %.4f), f0 %.4f Hz, Q %.2f, %d iterations, swing up to "
              "%.3f rad (MuJoCo %.3f)%s%s\n",
              e.mass, e.std_mass, 100 * (e.mass / 0.9 - 1), e.stiffness(0, 0), e.std_stiffness[0],
              100 * (e.stiffness(0, 0) / 1.5 - 1), e.damping(0, 0), e.std_damping[0], 100 * (e.damping(0, 0) / 0.02 - 1),
              e.com.x(), e.com.y(), e.com.z(), e.natural_frequency_hz, e.quality_factor, e.iterations,
              e.swing_amplitude, log.max_swing_rad, e.note.empty() ? "" : "; note: ", e.note.c_str());
  EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
  EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
  EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
}

TEST(MujocoSpring, TimeMethodRecoversTheItemAndThePivotWhenTheToolTurnsWhileItTranslates) {
  test::MujocoSpringConfig c = BaseConfig();
  const Mat3 R = RotX(0.2) * RotZ(0.4);
  c.item_inertia_com = R * BoxInertia(0.9, 0.05, 0.09, 0.14) * R.transpose();
  c.item_com_A = Vec3(0.005, -0.004, -0.12);
  c.duration_s = 16.0;
  c.rate_hz = 250.0;
  c.substeps = 8;
  c.seed = 9;
  c.carrier_motion = TurnWhileTranslating();
  const test::MujocoSpringLog log = SimulateMujocoSpring(c);
  const std::vector<SpringSample> samples = ToSpringSamples(log.noisy);
  double turn_rate = 0.0;  // the yaw reaches 1.5 rad/s
  for (const test::MujocoSample& s : log.clean) turn_rate = std::max(turn_rate, s.w_WS_S.norm());
  EXPECT_GT(turn_rate, 1.4);
  for (const bool estimate_pivot : {false, true}) {
    SpringOptions o = OptionsFor(c);
    o.estimate_pivot = estimate_pivot;
    if (estimate_pivot) o.pivot_S = Vec3::Zero();
    const SpringEstimate e = IdentifySpringTime(samples, o);
    std::printf("[ MuJoCo time, turning while translating, pivot %s ] m %.4f ± %.2g (0.9, %+.2f %%), k %.4f ± %.2g "
                "(1.5, %+.2f %%), λ %.5f ± %.2g (0.02, %+.2f %%), com (%.5f %.5f %.5f), pivot (%.5f %.5f %.5f) "
                "± (%.2g %.2g %.2g), swing up to %.3f rad (MuJoCo %.3f)\n",
                estimate_pivot ? "estimated" : "given", e.mass, e.std_mass, 100 * (e.mass / 0.9 - 1), e.stiffness(0, 0),
                e.std_stiffness[0], 100 * (e.stiffness(0, 0) / 1.5 - 1), e.damping(0, 0), e.std_damping[0],
                100 * (e.damping(0, 0) / 0.02 - 1), e.com.x(), e.com.y(), e.com.z(), e.pivot.x(), e.pivot.y(),
                e.pivot.z(), e.std_pivot.x(), e.std_pivot.y(), e.std_pivot.z(), e.swing_amplitude, log.max_swing_rad);
    EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
    EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
    EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
    EXPECT_LT((e.com - c.item_com_A).norm(), 0.005);
    if (estimate_pivot) {
      EXPECT_TRUE(e.pivot_estimated);
      EXPECT_LT((e.pivot - c.pivot_S).norm(), 0.002);
    }
  }
}

}  // namespace
}  // namespace heft
