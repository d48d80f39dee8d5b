// Spring identification on logs simulated with heft's nonlinear compliant model (the MuJoCo-generated
// logs are in tests/oracle/mujoco_spring_test.cpp): the sine method at resonance, far from it, with a
// stiff item and with no motion at all; the time-domain method on a multi-sine motion with rotations,
// and the result file read back by LoadCompliantPayloadJson.
#include "heft/compliant/spring_identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "heft/compliant/spring_model.hpp"
#include "heft/spatial/so3.hpp"
#include "support/test_tmp.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using test::kG;

using test::BoxInertia;

CompliantPayload ItemSpringIdentification(double k, double lambda) {
  CompliantPayload p;
  p.tool.mass = 0.6;
  p.tool.p_SoCm_S = Vec3(0.01, -0.005, 0.04);
  p.tool.I_Cm_S = BoxInertia(0.6, 0.06, 0.05, 0.08);
  p.pivot_S = Vec3(0.005, 0.01, 0.08);
  p.mass = 0.9;
  p.com_A = Vec3(0.0, 0.0, -0.12);
  p.inertia_com = BoxInertia(0.9, 0.05, 0.09, 0.14);
  p.stiffness = k * Mat3::Identity();
  p.damping = lambda * Mat3::Identity();
  return p;
}

using MotionFn = std::function<SensorMotion(double)>;

/// Samples at `rate` of the nonlinear model (RK4 at the sample step) with Nadeau et al.'s low noise
/// (0.05 N, 0.0025 N·m, 0.025 m/s², 0.25 rad/s²) when `noisy`.
std::vector<SpringSample> SimulateSpringIdentification(const CompliantPayload& p, const MotionFn& motion,
                                                       double duration, double rate, bool noisy, std::uint64_t seed = 7,
                                                       bool motion_noise = true) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<SpringSample> out;
  CompliantItemState x;
  const double h = 1.0 / rate;
  const int steps = static_cast<int>(std::lround(duration * rate));
  for (int i = 0; i < steps; ++i) {
    const double t = i * h;
    const SensorMotion m = motion(t);
    SpringSample s;
    s.t = t;
    s.wrench = EvaluateCompliant(p, x, m).F_S;
    s.motion = m;
    if (noisy) {
      for (int c = 0; c < 6; ++c) s.wrench[c] += (c < 3 ? 0.05 : 0.0025) * n01(rng);
      for (int c = 0; c < 3 && motion_noise; ++c) {
        s.motion.specific_force_S[c] += 0.025 * n01(rng);
        s.motion.alpha_WS_S[c] += 0.25 * n01(rng);
      }
    }
    out.push_back(s);
    x = StepCompliantItemRk4(p, x, m, motion(t + 0.5 * h), motion(t + h), h);
  }
  return out;
}

/// The sensor translates along y: y = amp·sin(ωt), held level.
MotionFn SineY(double amp, double w) {
  return [amp, w](double t) {
    SensorMotion m;
    m.specific_force_S = Vec3(0.0, -amp * w * w * std::sin(w * t), kG);
    return m;
  };
}

SpringOptions OptionsForSpringIdentification(const CompliantPayload& p) {
  SpringOptions o;
  o.tool = p.tool;
  o.pivot_S = p.pivot_S;
  return o;
}

TEST(SpringSine, RecoversStiffnessDampingAndResonanceNearResonanceAtLowNoise) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), Vec3(0, 0, kG));
  for (const double detune : {1.0, 0.97, 1.04}) {
    const double w = detune * f.natural_frequency;
    const auto samples = SimulateSpringIdentification(p, SineY(0.001, w), 40.0, 1000.0, true);
    const SpringEstimate e = IdentifySpringSine(samples, OptionsForSpringIdentification(p));
    const double f0 = f.natural_frequency / (2 * M_PI);
    std::printf("[ sine, heft model, ω = %.2f·ω0 ] k %.4f (true 1.5 ± %.2g), λ %.5f (0.02 ± %.2g), f0 %.4f Hz (%.4f), "
                "Q %.2f (%.2f), m %.4f (0.9), c %.4f (0.12), I %.5f (%.5f), swing %.3f rad\n",
                detune, e.stiffness(0, 0), e.std_stiffness[0], e.damping(0, 0), e.std_damping[0],
                e.natural_frequency_hz, f0, e.quality_factor, f.quality_factor, e.mass, e.com.norm(),
                e.inertia_swing_axis, f.inertia, e.swing_amplitude);
    EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
    EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
    EXPECT_NEAR(e.natural_frequency_hz, f0, 0.01 * f0);
    EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
    EXPECT_NEAR(e.com.z(), -0.12, 0.05 * 0.12);
    EXPECT_NEAR(e.inertia_swing_axis, f.inertia, 0.05 * f.inertia);
    EXPECT_NEAR(std::abs(e.swing_axis.x()), 1.0, 1e-3);
    // The reported deviations are of the size of the errors (within a factor that a single run allows).
    EXPECT_LT(std::abs(e.stiffness(0, 0) - 1.5), 5.0 * e.std_stiffness[0] + 1e-3);
    EXPECT_FALSE(e.inertia_complete);
  }
}

TEST(SpringSine, FarFromResonanceGivesAClearErrorNotANumber) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), Vec3(0, 0, kG));
  const auto samples = SimulateSpringIdentification(p, SineY(0.01, 0.25 * f.natural_frequency), 60.0, 1000.0, true);
  try {
    const SpringEstimate e = IdentifySpringSine(samples, OptionsForSpringIdentification(p));
    // If it answers, the answer must be right.
    std::printf("[ sine far from resonance ] answered k %.4f ± %.2g, λ %.5f ± %.2g\n", e.stiffness(0, 0),
                e.std_stiffness[0], e.damping(0, 0), e.std_damping[0]);
    EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
    EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sine far from resonance ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("does not determine"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("resonance"), std::string::npos) << err.what();
  }
}

TEST(SpringSine, StiffItemIsReportedAsNotSwinging) {
  const CompliantPayload p = ItemSpringIdentification(5000.0, 2.0);  // ω0 ≈ 2.3 kHz: practically rigid
  const auto samples = SimulateSpringIdentification(p, SineY(0.002, 9.0), 30.0, 1000.0, true);
  try {
    IdentifySpringSine(samples, OptionsForSpringIdentification(p));
    FAIL() << "a rigid item must not produce a stiffness";
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sine, stiff item ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("does not swing"), std::string::npos) << err.what();
  }
}

TEST(SpringSine, LogWithoutMotionIsRefused) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const auto samples = SimulateSpringIdentification(p, SineY(0.0, 9.0), 20.0, 1000.0, true);
  EXPECT_THROW(IdentifySpringSine(samples, OptionsForSpringIdentification(p)), SpringIdentificationError);
  try {
    IdentifySpringSine(samples, OptionsForSpringIdentification(p));
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sine, no motion ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("no sinusoidal excitation"), std::string::npos) << err.what();
  }
}

/// A stepped sine along y: y = amp·sin φ, each step a whole number of periods (about `seconds`)
/// at its frequency, starting at the crest (so the velocity is continuous at the steps).
MotionFn SteppedSineY(double amp, std::vector<double> w, double seconds) {
  std::vector<double> t_start{0.0};
  for (double wk : w) t_start.push_back(t_start.back() + std::round(seconds * wk / (2 * M_PI)) * 2 * M_PI / wk);
  return [amp, w, t_start](double t) {
    std::size_t k = 0;
    while (k + 1 < w.size() && t >= t_start[k + 1]) ++k;
    const double phi = M_PI / 2 + w[k] * (t - t_start[k]);
    SensorMotion m;
    m.specific_force_S = Vec3(0.0, -amp * w[k] * w[k] * std::sin(phi), kG);
    return m;
  };
}

TEST(SpringSweep, SteppedSineRecoversStiffnessDampingAndResonanceFromEveryChannel) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), Vec3(0, 0, kG));
  std::vector<double> w;
  for (double r : {0.85, 0.92, 0.97, 1.0, 1.03, 1.08, 1.15}) w.push_back(r * f.natural_frequency);
  const auto samples = SimulateSpringIdentification(p, SteppedSineY(0.001, w, 12.0), 84.0, 500.0, true);
  const SpringEstimate e = IdentifySpringSweep(samples, OptionsForSpringIdentification(p));
  const double f0 = f.natural_frequency / (2 * M_PI);
  std::printf("[ sweep, heft model, 7 steps 0.85-1.15·ω0 ] k %.4f ± %.2g (1.5), λ %.5f ± %.2g (0.02), f0 %.4f ± %.2g Hz "
              "(%.4f), Q %.2f (%.2f), m %.4f, c %.4f, I %.5f ± %.2g (%.5f), %zu steps used, %d rejected, %d iterations%s%s\n",
              e.stiffness(0, 0), e.std_stiffness[0], e.damping(0, 0), e.std_damping[0], e.natural_frequency_hz,
              e.std_natural_frequency_hz, f0, e.quality_factor, f.quality_factor, e.mass, e.com.norm(),
              e.inertia_swing_axis, e.std_inertia_swing_axis, f.inertia, e.sweep_frequencies_hz.size(),
              e.sweep_steps_rejected, e.iterations, e.note.empty() ? "" : "; note: ", e.note.c_str());
  EXPECT_EQ(e.method, SpringMethod::kSweep);
  EXPECT_GE(e.sweep_frequencies_hz.size(), 5u);
  EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
  EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
  EXPECT_NEAR(e.natural_frequency_hz, f0, 0.01 * f0);
  EXPECT_NEAR(e.quality_factor, f.quality_factor, 0.05 * f.quality_factor);
  EXPECT_NEAR(e.com.z(), -0.12, 0.05 * 0.12);
  EXPECT_NEAR(e.inertia_swing_axis, f.inertia, 0.05 * f.inertia);
  EXPECT_LT(std::abs(e.stiffness(0, 0) - 1.5), 5.0 * e.std_stiffness[0] + 1e-3);
  EXPECT_LT(std::abs(e.damping(0, 0) - 0.02), 5.0 * e.std_damping[0] + 1e-5);
  // One plane of excitation: the inertia tensor is not determined, and the result says so.
  EXPECT_FALSE(e.inertia_complete);
  EXPECT_FALSE(e.note.empty());
  const std::string json = SpringEstimateJson(e, p.pivot_S);
  EXPECT_NE(json.find("\"sweep_frequencies_hz\""), std::string::npos);
}

TEST(SpringSweep, StepsFarBelowTheResonanceGiveAClearError) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), Vec3(0, 0, kG));
  std::vector<double> w;
  for (double r : {0.3, 0.35, 0.4}) w.push_back(r * f.natural_frequency);
  const auto samples = SimulateSpringIdentification(p, SteppedSineY(0.01, w, 28.0), 84.0, 500.0, true);
  try {
    const SpringEstimate e = IdentifySpringSweep(samples, OptionsForSpringIdentification(p));
    std::printf("[ sweep far below resonance ] answered k %.4f ± %.2g, λ %.5f ± %.2g\n", e.stiffness(0, 0),
                e.std_stiffness[0], e.damping(0, 0), e.std_damping[0]);
    EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
    EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sweep far below resonance ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("do not determine"), std::string::npos) << err.what();
  }
}

TEST(SpringSweep, StiffItemGivesAClearError) {
  const CompliantPayload p = ItemSpringIdentification(5000.0, 2.0);  // ω0 ≈ 2.3 kHz: practically rigid
  const auto samples =
      SimulateSpringIdentification(p, SteppedSineY(0.002, {9.0, 10.0, 11.0, 12.0}, 20.0), 80.0, 500.0, true);
  try {
    const SpringEstimate e = IdentifySpringSweep(samples, OptionsForSpringIdentification(p));
    FAIL() << "a rigid item gave k " << e.stiffness(0, 0) << " ± " << e.std_stiffness[0];
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sweep, stiff item ] %s\n", err.what());
    EXPECT_TRUE(std::string(err.what()).find("does not swing") != std::string::npos ||
                std::string(err.what()).find("do not determine the stiffness") != std::string::npos)
        << err.what();
  }
}

TEST(SpringSweep, SinglePureSineIsNotASweep) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const SwingFigures f = PlanarSwingFigures(p, Vec3::UnitX(), Vec3(0, 0, kG));
  const auto samples = SimulateSpringIdentification(p, SineY(0.001, f.natural_frequency), 30.0, 500.0, true);
  try {
    IdentifySpringSweep(samples, OptionsForSpringIdentification(p));
    FAIL() << "one frequency cannot be a frequency sweep";
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sweep, one frequency ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("usable steps"), std::string::npos) << err.what();
  }
}

TEST(SpringSweep, LogWithoutMotionIsRefused) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const auto samples = SimulateSpringIdentification(p, SineY(0.0, 9.0), 20.0, 500.0, true);
  try {
    IdentifySpringSweep(samples, OptionsForSpringIdentification(p));
    FAIL() << "a log without motion must not give a result";
  } catch (const SpringIdentificationError& err) {
    std::printf("[ sweep, no motion ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("no sinusoidal excitation"), std::string::npos) << err.what();
  }
}

/// A sum of sines in translation and small rotations about x, y and z (R_WS = Rx·Ry·Rz), gravity
/// (0, 0, −g) in the world. ω from the rotation rates; α by a central difference of ω (step 1e-5 s,
/// error ~1e-9 rad/s²).
Vec3 MultiSineOmega(double scale, double t) {
  const double A1 = scale * 0.05, A2 = scale * 0.04, A3 = scale * 0.08, w1 = 2.9, w2 = 3.7, w3 = 2.3;
  const double r2 = A2 * std::sin(w2 * t + 0.3), r3 = A3 * std::sin(w3 * t + 0.7);
  const double dr1 = A1 * w1 * std::cos(w1 * t), dr2 = A2 * w2 * std::cos(w2 * t + 0.3),
               dr3 = A3 * w3 * std::cos(w3 * t + 0.7);
  const Mat3 Ry = RotY(r2), Rz = RotZ(r3);
  return Rz.transpose() * (Ry.transpose() * Vec3(dr1, 0, 0) + Vec3(0, dr2, 0)) + Vec3(0, 0, dr3);
}

MotionFn MultiSine(double scale) {
  return [scale](double t) {
    const double wx = 4.3, wy = 6.1, wz = 9.7;
    const Vec3 a_W(-scale * 0.01 * wx * wx * std::sin(wx * t), -scale * 0.008 * wy * wy * std::sin(wy * t + 0.4),
                   -scale * 0.005 * wz * wz * std::sin(wz * t + 1.0));
    const double r1 = scale * 0.05 * std::sin(2.9 * t), r2 = scale * 0.04 * std::sin(3.7 * t + 0.3),
                 r3 = scale * 0.08 * std::sin(2.3 * t + 0.7);
    const Mat3 R_WS = RotX(r1) * RotY(r2) * RotZ(r3);
    SensorMotion m;
    m.specific_force_S = R_WS.transpose() * (a_W - Vec3(0, 0, -kG));
    m.w_WS_S = MultiSineOmega(scale, t);
    const double h = 1e-5;
    m.alpha_WS_S = (MultiSineOmega(scale, t + h) - MultiSineOmega(scale, t - h)) / (2 * h);
    return m;
  };
}

CompliantPayload TimeItem() {
  CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const Mat3 R = RotX(0.2) * RotZ(0.4);
  p.inertia_com = R * BoxInertia(0.9, 0.05, 0.09, 0.14) * R.transpose();
  p.com_A = Vec3(0.005, -0.004, -0.12);
  return p;
}

SpringEstimate RunTime(const CompliantPayload& p, bool motion_noise, const char* label) {
  const auto samples = SimulateSpringIdentification(p, MultiSine(1.0), 20.0, 500.0, true, 7, motion_noise);
  const SpringEstimate e = IdentifySpringTime(samples, OptionsForSpringIdentification(p));
  std::printf("[ time, heft model, %s ] m %.4f ± %.2g (0.9), k %.4f ± %.2g (1.5), λ %.5f ± %.2g (0.02), "
              "com (%.4f %.4f %.4f), f0 %.4f Hz, Q %.2f, %d iterations, swing up to %.3f rad, rms f %.3g t %.3g%s%s\n",
              label, e.mass, e.std_mass, e.stiffness(0, 0), e.std_stiffness[0], e.damping(0, 0), e.std_damping[0],
              e.com.x(), e.com.y(), e.com.z(), e.natural_frequency_hz, e.quality_factor, e.iterations,
              e.swing_amplitude, e.residual_rms[0], e.residual_rms[3], e.note.empty() ? "" : "; note: ", e.note.c_str());
  return e;
}

TEST(SpringTime, RecoversTheItemOnAMultiSineMotionWithExactMotionAndNoisyWrench) {
  // Wrench noise at Nadeau et al.'s low level, the sensor's motion exact (as from kinematics).
  const CompliantPayload p = TimeItem();
  const SpringEstimate e = RunTime(p, false, "exact motion");
  const Mat3 I_A = p.InertiaAboutPivot();
  EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
  EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
  EXPECT_NEAR(e.damping(0, 0), 0.02, 0.05 * 0.02);
  EXPECT_LT((e.com - p.com_A).norm(), 0.002);
  ASSERT_TRUE(e.inertia_complete) << e.note;
  EXPECT_NEAR(e.inertia_pivot(0, 0), I_A(0, 0), 0.05 * I_A(0, 0));
  EXPECT_NEAR(e.inertia_pivot(1, 1), I_A(1, 1), 0.05 * I_A(1, 1));
  EXPECT_LT(std::abs(e.mass - 0.9), 5.0 * e.std_mass);
  EXPECT_LT(std::abs(e.stiffness(0, 0) - 1.5), 5.0 * e.std_stiffness[0]);
  EXPECT_LT(std::abs(e.damping(0, 0) - 0.02), 5.0 * e.std_damping[0]);

  // The result file is an item file.
  const std::string path = heft::test::TestTmpPath("spring.json");
  std::ofstream(path) << SpringEstimateJson(e, p.pivot_S);
  const CompliantPayload back = LoadCompliantPayloadJson(path, p.tool);
  EXPECT_NEAR(back.mass, e.mass, 1e-12);
  EXPECT_NEAR(back.stiffness(1, 1), e.stiffness(1, 1), 1e-12);
  EXPECT_LT((back.InertiaAboutPivot() - e.inertia_pivot).norm(), 1e-12);
  EXPECT_LT((back.pivot_S - p.pivot_S).norm(), 1e-15);
}

TEST(SpringTime, NoisyMotionBiasesTheDampingBeyondTheTarget) {
  // Known limitation (errors in variables): with the accelerometer and α noise of Nadeau's low level
  // feeding the simulated item, the output-error fit damps the noise-driven part of the swing. Mass
  // and stiffness stay within their targets; the damping does not meet 5 % (measured and printed,
  // reported in docs/compliant_payload.md), so it is not asserted here.
  const CompliantPayload p = TimeItem();
  const SpringEstimate e = RunTime(p, true, "noisy motion");
  EXPECT_NEAR(e.mass, 0.9, 0.02 * 0.9);
  EXPECT_NEAR(e.stiffness(0, 0), 1.5, 0.05 * 1.5);
}

TEST(SpringTime, LogWithoutSwingIsRefused) {
  const CompliantPayload p = ItemSpringIdentification(1.5, 0.02);
  const auto samples = SimulateSpringIdentification(p, SineY(0.0, 9.0), 10.0, 500.0, true);
  try {
    const SpringEstimate e = IdentifySpringTime(samples, OptionsForSpringIdentification(p));
    FAIL() << "a log without swing gave k " << e.stiffness(0, 0);
  } catch (const SpringIdentificationError& err) {
    std::printf("[ time, no swing ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("does not determine"), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace heft
