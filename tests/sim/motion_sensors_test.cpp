// Encoders and the IMU against statistics, finite differences and their own specification.
#include "heft/sim/motion_sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "heft/sim/smooth_motion.hpp"
#include "heft/spatial/so3.hpp"

namespace heft {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kStandardGravity = 9.80665;
constexpr double kDeg = kPi / 180.0;
// Statistical checks at 4.5 standard deviations of the estimate (two-sided p ≈ 7e-6 each); for n
// draws with known mean, n·s²/σ² is χ²(n), so s²/σ² ≈ N(1, 2/n).
constexpr double kZ = 4.5;

double OffStep(double x, double step) { return std::abs(x / step - std::round(x / step)); }

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

// ------------------------------------------------------------------------------------ encoders

TEST(Encoder, QuantizationErrorIsUniformOverOneStep) {
  EncoderModel enc(EncoderSpec::Uniform(6, 4096, 0.0), 1);
  const double step = 2 * kPi / 4096;
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(enc.step(i), step);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> angle(-2 * kPi, 2 * kPi);
  JointVector q(6), out;
  double sum = 0, sum_sq = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    q[k % 6] = angle(rng);
    ASSERT_TRUE(enc.Sample(q, out));
    const double e = out[k % 6] - q[k % 6];
    EXPECT_LE(std::abs(e), 0.5 * step * (1 + 1e-12));
    EXPECT_LT(OffStep(out[k % 6], step), 1e-9);
    sum += e;
    sum_sq += e * e;
  }
  // Uniform on ±step/2: mean 0, variance step²/12; the variance of e² is step⁴/180.
  EXPECT_NEAR(sum / n, 0.0, kZ * step / std::sqrt(12.0 * n));
  EXPECT_NEAR(sum_sq / n, step * step / 12, kZ * step * step / std::sqrt(180.0 * n));
}

TEST(Encoder, WhiteNoiseHasItsSigma) {
  const double sigma = 1e-5;
  EncoderModel enc(EncoderSpec::Uniform(7, 0, sigma), 3);
  JointVector q = JointVector::LinSpaced(7, -1.0, 2.0), out;
  const int n = 5000;
  std::vector<double> sum(7, 0.0), sum_sq(7, 0.0);
  for (int k = 0; k < n; ++k) {
    ASSERT_TRUE(enc.Sample(q, out));
    for (int i = 0; i < 7; ++i) {
      sum[i] += out[i] - q[i];
      sum_sq[i] += (out[i] - q[i]) * (out[i] - q[i]);
    }
  }
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(sum_sq[i] / n / (sigma * sigma), 1.0, kZ * std::sqrt(2.0 / n)) << "joint " << i;
    EXPECT_NEAR(sum[i] / n, 0.0, kZ * sigma / std::sqrt(n)) << "joint " << i;
  }
}

TEST(Encoder, PresetsHaveTheirStepAndJitter) {
  for (const auto& [name, bits] : {std::pair{"abs-20bit", 20}, std::pair{"abs-17bit", 17}}) {
    const EncoderSpec spec = EncoderPreset(name, 6);
    const double step = 2 * kPi / std::ldexp(1.0, bits);
    ASSERT_EQ(spec.counts_per_rev.size(), 6);
    EncoderModel enc(spec, 4);
    for (int i = 0; i < 6; ++i) {
      EXPECT_DOUBLE_EQ(spec.counts_per_rev[i], std::ldexp(1.0, bits));
      EXPECT_DOUBLE_EQ(spec.noise_sigma[i], step);  // one count of jitter
      EXPECT_DOUBLE_EQ(enc.step(i), step);
    }
    // Reading error: σ² + step²/12 (Sheppard; σ = step, so exact to e^(−2π²) ≈ 3e-9).
    JointVector q(6), out;
    q << 0.1, -0.7, 1.3, 2.9, -3.1, 0.0;
    const int n = 20000;
    double sum_sq = 0;
    for (int k = 0; k < n; ++k) {
      ASSERT_TRUE(enc.Sample(q, out));
      for (int i = 0; i < 6; ++i) EXPECT_LT(OffStep(out[i], step), 1e-6);
      sum_sq += (out - q).squaredNorm();
    }
    const double var = step * step * (1 + 1.0 / 12);
    EXPECT_NEAR(sum_sq / (6.0 * n) / var, 1.0, kZ * std::sqrt(2.0 / (6.0 * n))) << name;
  }
  EXPECT_NEAR(EncoderPreset("abs-20bit", 6).noise_sigma[0], 6e-6, 1e-8);  // ≈ 6e-6 rad per count
  const EncoderSpec ideal = EncoderPreset("ideal", 3);
  EncoderModel enc(ideal, 1);
  JointVector q(3), out;
  q << 0.123456789, -2.5, 7.0;
  ASSERT_TRUE(enc.Sample(q, out));
  EXPECT_EQ(out, q);
}

TEST(Encoder, DeterministicPerSeedAndRejectsAWrongJointCount) {
  EncoderModel a(EncoderPreset("abs-17bit", 6), 9), b(EncoderPreset("abs-17bit", 6), 9), c(EncoderPreset("abs-17bit", 6), 10);
  JointVector q = JointVector::Constant(6, 0.3), ra, rb, rc;
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(a.Sample(q, ra));
    ASSERT_TRUE(b.Sample(q, rb));
    ASSERT_TRUE(c.Sample(q, rc));
    EXPECT_EQ(ra, rb);
    differs = differs || ra != rc;
  }
  EXPECT_TRUE(differs);
  JointVector wrong = JointVector::Zero(5), untouched = JointVector::Constant(2, 4.0);
  EXPECT_FALSE(a.Sample(wrong, untouched));
  EXPECT_EQ(untouched, JointVector::Constant(2, 4.0));
}

TEST(Encoder, BadSpecsNameTheField) {
  EncoderSpec s = EncoderSpec::Uniform(6, 4096, 1e-5, "wrist");
  s.noise_sigma[1] = -1e-5;
  std::string what = ErrorOf([&] { EncoderModel e(s, 1); });
  EXPECT_NE(what.find("noise_sigma[1]"), std::string::npos) << what;
  EXPECT_NE(what.find("'wrist'"), std::string::npos) << what;
  s = EncoderSpec::Uniform(6, 4096, 1e-5, "wrist");
  s.counts_per_rev[0] = std::nan("");
  what = ErrorOf([&] { EncoderModel e(s, 1); });
  EXPECT_NE(what.find("counts_per_rev[0]"), std::string::npos) << what;
  s = EncoderSpec::Uniform(6, 4096, 1e-5, "wrist");
  s.noise_sigma = JointVector::Zero(5);
  what = ErrorOf([&] { EncoderModel e(s, 1); });
  EXPECT_NE(what.find("noise_sigma has 5 joints"), std::string::npos) << what;
  what = ErrorOf([] { (void)EncoderSpec::Uniform(13, 4096, 0); });
  EXPECT_NE(what.find("13"), std::string::npos) << what;
  what = ErrorOf([] { (void)EncoderPreset("optical-1m", 6); });
  for (const auto& name : EncoderPresetNames()) EXPECT_NE(what.find(name), std::string::npos) << what;
}

// ----------------------------------------------------------------------------------------- IMU

TEST(Imu, IdealImuAtTheSensorOriginReadsTheMotion) {
  ImuModel imu(ImuPreset("ideal"), 1);
  const SmoothMotion motion;
  ImuReading r;
  for (int k = 0; k < 100; ++k) {
    const MotionState s = motion.Evaluate(k * 1e-3);
    ASSERT_TRUE(imu.Sample(s.t, s.motion(), r));
    EXPECT_EQ(r.specific_force_I, s.motion().specific_force_S);
    EXPECT_EQ(r.w_WI_I, s.w_WS_S);
  }
}

// The position of the IMU point in W, p_WIo = p_WSo + R_WS·p_SoIo, differentiated twice by central
// differences, and the IMU frame's rotation R_WI = R_WS·R_SI differentiated once: an oracle that
// uses only the trajectory's poses, none of its analytic velocities or accelerations.
TEST(Imu, OffsetImuMatchesFiniteDifferencesOfItsPosition) {
  SmoothMotionOptions options;
  options.seed = 17;
  options.max_frequency_hz = 1.5;
  const SmoothMotion motion(options);
  ImuSpec spec = ImuPreset("ideal");
  spec.X_SI.linear() = RotationFromRpy(Vec3(0.3, -0.5, 1.1));
  spec.X_SI.translation() = Vec3(0.05, -0.03, 0.08);
  ImuModel imu(spec, 1);
  const double h = 1e-4;
  double worst_s = 0, worst_w = 0, offset_effect = 0;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.05 * k;
    const MotionState s = motion.Evaluate(t);
    ImuReading r;
    ASSERT_TRUE(imu.Sample(t, s.motion(), r));

    const auto p_WI = [&](double tt) {
      const Pose X = motion.Evaluate(tt).X_WS;
      return Vec3(X.translation() + X.linear() * spec.X_SI.translation());
    };
    const auto R_WI = [&](double tt) { return Mat3(motion.Evaluate(tt).X_WS.linear() * spec.X_SI.linear()); };
    const Vec3 a_WI = (p_WI(t + h) - 2 * p_WI(t) + p_WI(t - h)) / (h * h);
    const Mat3 R = R_WI(t);
    const Vec3 s_I = R.transpose() * (a_WI - options.gravity_W);
    const Mat3 W = R.transpose() * (R_WI(t + h) - R_WI(t - h)) / (2 * h);  // [ω_I×] + O(h²)
    const Vec3 w_I(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));

    worst_s = std::max(worst_s, (r.specific_force_I - s_I).norm());
    worst_w = std::max(worst_w, (r.w_WI_I - w_I).norm());
    const SensorMotion direct = ImuFrameMotion(s.motion(), spec.X_SI);
    EXPECT_LT((direct.specific_force_S - r.specific_force_I).norm(), 1e-12);
    EXPECT_LT((direct.alpha_WS_S - spec.X_SI.linear().transpose() * s.alpha_WS_S).norm(), 1e-12);
    // What the lever arm adds (α×p + ω×(ω×p)), for scale: the oracle must be far finer than this.
    offset_effect = std::max(offset_effect, (s.alpha_WS_S.cross(spec.X_SI.translation()) +
                                             s.w_WS_S.cross(s.w_WS_S.cross(spec.X_SI.translation())))
                                                .norm());
  }
  // Truncation: the central second difference of p errs by h^2/12*|p''''|, the central first
  // difference of R by h^2/6*|R'''| (|w|^3 dominates: w reaches ~14 rad/s here, so ~3e3 rad^3/s^3, and
  // |p''''| is up to ~3e3 m/s^4 with the lever arm): ~3e-6 and ~5e-6 at h = 1e-4. Rounding:
  // eps*|p|/h^2 ~ 2e-8 and eps/h ~ 2e-12.
  EXPECT_LT(worst_s, 2e-5) << "specific force vs finite differences";
  EXPECT_LT(worst_w, 2e-5) << "gyro vs finite differences";
  EXPECT_GT(offset_effect, 100 * worst_s);
  std::printf("offset IMU vs finite differences: |Δs| %.2e m/s², |Δω| %.2e rad/s (lever-arm term up to %.2f m/s²)\n",
              worst_s, worst_w, offset_effect);
}

TEST(Imu, Bmi088PresetMatchesItsDatasheetClipsAndQuantizes) {
  // Bosch BMI088 data sheet: 175 µg/√Hz, 0.014 °/s/√Hz; ±6 g at 5460 LSB/g, ±1000 °/s at
  // 32.768 LSB/(°/s); filter bandwidths 280 Hz (accel, ODR 1600 Hz) and 116 Hz (gyro, ODR 1000 Hz);
  // offsets ±20 mg, ±1 °/s; gyro bias stability 2 °/h.
  const ImuSpec s = ImuPreset("bmi088");
  EXPECT_EQ(s.rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(s.accel_noise_density[0], 175e-6 * kStandardGravity);
  EXPECT_DOUBLE_EQ(s.gyro_noise_density[2], 0.014 * kDeg);
  EXPECT_EQ(s.accel_noise_bandwidth_hz, 280.0);
  EXPECT_EQ(s.gyro_noise_bandwidth_hz, 116.0);
  EXPECT_DOUBLE_EQ(s.accel_range, 6 * kStandardGravity);
  EXPECT_DOUBLE_EQ(s.gyro_range, 1000 * kDeg);
  EXPECT_DOUBLE_EQ(s.accel_resolution, kStandardGravity / 5460);
  EXPECT_DOUBLE_EQ(s.gyro_resolution, kDeg / 32.768);
  EXPECT_DOUBLE_EQ(s.accel_turn_on_bias_sigma[1], 0.020 * kStandardGravity);
  EXPECT_DOUBLE_EQ(s.gyro_turn_on_bias_sigma[1], 1.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.gyro_bias_random_walk[0] * std::sqrt(3600.0), 2.0 * kDeg / 3600);  // 2 °/h after 1 h
  EXPECT_TRUE(s.accel_bias_random_walk.isZero());
  const ImuSpec cal = ImuPreset("bmi088-calibrated");
  EXPECT_TRUE(cal.accel_turn_on_bias_sigma.isZero() && cal.gyro_turn_on_bias_sigma.isZero());
  EXPECT_EQ(cal.accel_noise_density, s.accel_noise_density);

  ImuModel imu(s, 5);
  EXPECT_NEAR(imu.accel_sigma()[0], 175e-6 * kStandardGravity * std::sqrt(280.0), 1e-15);
  EXPECT_NEAR(imu.gyro_sigma()[0], 0.014 * kDeg * std::sqrt(116.0), 1e-15);
  // Beyond the range on every axis, both signs: clipped to the range (a whole number of LSBs:
  // 6·5460 and 1000·32.768), counted.
  ImuReading r;
  for (int k = 0; k < 10; ++k) {
    const double sign = k % 2 == 0 ? 1 : -1;
    SensorMotion m{Vec3::Constant(sign * 100.0), Vec3::Constant(sign * 30.0), Vec3::Zero()};
    ASSERT_TRUE(imu.Sample(k * 1e-3, m, r));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r.specific_force_I[i], sign * 6 * kStandardGravity, 1e-12);
      EXPECT_NEAR(r.w_WI_I[i], sign * 1000 * kDeg, 1e-12);
    }
  }
  EXPECT_EQ(imu.saturated_readings(), 10u);
  // Within range: on the LSB grid.
  const SmoothMotion motion;
  for (int k = 10; k < 2000; ++k) {
    const MotionState st = motion.Evaluate(k * 1e-3);
    ASSERT_TRUE(imu.Sample(st.t, st.motion(), r));
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(OffStep(r.specific_force_I[i], s.accel_resolution), 1e-6);
      EXPECT_LT(OffStep(r.w_WI_I[i], s.gyro_resolution), 1e-6);
    }
  }
  EXPECT_EQ(imu.saturated_readings(), 10u);
}

TEST(Imu, WhiteNoiseHasTheDatasheetSigma) {
  // bmi088-calibrated: white noise, quantization and a gyro bias walk whose variance over the run
  // (σ_walk²·20 s ≈ 5e-13) is 1e-7 of the white noise's, negligible against the bound.
  ImuModel imu(ImuPreset("bmi088-calibrated"), 6);
  const ImuSpec& s = imu.spec();
  SensorMotion m{Vec3(0.3, -1.2, 9.7), Vec3(0.1, -0.25, 0.4), Vec3::Zero()};
  const int n = 20000;
  Vec3 ds = Vec3::Zero(), ds2 = Vec3::Zero(), dw = Vec3::Zero(), dw2 = Vec3::Zero();
  ImuReading r;
  for (int k = 0; k < n; ++k) {
    ASSERT_TRUE(imu.Sample(k * 1e-3, m, r));
    ds += r.specific_force_I - m.specific_force_S;
    ds2 += (r.specific_force_I - m.specific_force_S).cwiseAbs2();
    dw += r.w_WI_I - m.w_WS_S;
    dw2 += (r.w_WI_I - m.w_WS_S).cwiseAbs2();
  }
  for (int i = 0; i < 3; ++i) {
    // Sheppard: + q²/12 (σ/q = 16 for the accelerometer, 4.9 for the gyro).
    const double va = std::pow(175e-6 * kStandardGravity, 2) * 280 + std::pow(s.accel_resolution, 2) / 12;
    const double vg = std::pow(0.014 * kDeg, 2) * 116 + std::pow(s.gyro_resolution, 2) / 12;
    EXPECT_NEAR(ds2[i] / n / va, 1.0, kZ * std::sqrt(2.0 / n)) << "accel axis " << i;
    EXPECT_NEAR(dw2[i] / n / vg, 1.0, kZ * std::sqrt(2.0 / n)) << "gyro axis " << i;
    EXPECT_NEAR(ds[i] / n, 0.0, kZ * std::sqrt(va / n)) << "accel axis " << i;
    EXPECT_NEAR(dw[i] / n, 0.0, kZ * std::sqrt(vg / n)) << "gyro axis " << i;
  }
}

TEST(Imu, TurnOnBiasIsDrawnPerSeedAndStaysConstant) {
  // 400 IMUs: each one's accelerometer offset is one N(0, (20 mg)²) draw per axis, fixed for the
  // run (no accelerometer walk); the gyro offset N(0, (1 °/s)²) plus a negligible walk.
  const int sensors = 400;
  double sa = 0, sg = 0;
  for (int k = 0; k < sensors; ++k) {
    ImuSpec spec = ImuPreset("bmi088");
    spec.accel_bias = Vec3(0.5, 0, 0);  // a constant offset adds to the draw
    ImuModel imu(spec, 1000 + k);
    const Vec3 start = imu.accel_offset();
    ImuReading r;
    for (int j = 0; j < 100; ++j) ASSERT_TRUE(imu.Sample(j * 1e-2, SensorMotion{}, r));
    EXPECT_EQ(imu.accel_offset(), start);
    sa += (start - spec.accel_bias).squaredNorm();
    sg += imu.gyro_offset().squaredNorm();
  }
  const double n = 3.0 * sensors;
  EXPECT_NEAR(sa / n / std::pow(0.020 * kStandardGravity, 2), 1.0, kZ * std::sqrt(2.0 / n));
  EXPECT_NEAR(sg / n / std::pow(1.0 * kDeg, 2), 1.0, kZ * std::sqrt(2.0 / n));
}

TEST(Imu, BiasRandomWalkGrowsWithTheSquareRootOfTime) {
  ImuSpec spec;
  spec.name = "walker";
  spec.rate_hz = 100;
  spec.accel_bias_random_walk = Vec3(0.02, 0, 0);
  spec.gyro_bias_random_walk = Vec3(0, 0, 0.01);
  const double T = 4.0;
  const int sensors = 500;
  double sa = 0, sg = 0;
  for (int k = 0; k < sensors; ++k) {
    ImuModel imu(spec, 77 + k);
    ImuReading r;
    for (int j = 0; j <= 4000; ++j) (void)imu.Sample(j * 1e-3, SensorMotion{}, r);  // 1 kHz steps, 100 Hz readings
    EXPECT_NEAR(r.specific_force_I[0], imu.accel_offset()[0], 1e-15);
    EXPECT_EQ(r.specific_force_I[1], 0.0);
    sa += std::pow(imu.accel_offset()[0], 2);
    sg += std::pow(imu.gyro_offset()[2], 2);
  }
  EXPECT_NEAR(sa / sensors / (0.02 * 0.02 * T), 1.0, kZ * std::sqrt(2.0 / sensors));
  EXPECT_NEAR(sg / sensors / (0.01 * 0.01 * T), 1.0, kZ * std::sqrt(2.0 / sensors));
}

TEST(Imu, OutputRateDecimatesTheSimulation) {
  ImuModel imu(ImuPreset("bmi088"), 8);
  ImuReading r;
  std::vector<int> steps;
  for (int k = 0; k < 4000; ++k) {  // 4 kHz simulation for 1 s
    if (imu.Sample(k * 2.5e-4, SensorMotion{}, r)) steps.push_back(k);
  }
  ASSERT_EQ(steps.size(), 1000u);
  for (std::size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], static_cast<int>(4 * i));
  // A simulation coarser than the output rate gets a reading every step.
  ImuModel coarse(ImuPreset("bmi088"), 8);
  int readings = 0;
  for (int k = 0; k < 500; ++k) readings += coarse.Sample(k * 2e-3, SensorMotion{}, r) ? 1 : 0;
  EXPECT_EQ(readings, 500);
}

TEST(Imu, SameSeedSameReadings) {
  const SmoothMotion motion;
  ImuModel a(ImuPreset("bmi088"), 5), b(ImuPreset("bmi088"), 5), c(ImuPreset("bmi088"), 6);
  bool differs = false;
  for (int k = 0; k < 200; ++k) {
    const MotionState s = motion.Evaluate(k * 1e-3);
    ImuReading ra, rb, rc;
    ASSERT_TRUE(a.Sample(s.t, s.motion(), ra));
    ASSERT_TRUE(b.Sample(s.t, s.motion(), rb));
    ASSERT_TRUE(c.Sample(s.t, s.motion(), rc));
    EXPECT_EQ(ra.specific_force_I, rb.specific_force_I);
    EXPECT_EQ(ra.w_WI_I, rb.w_WI_I);
    differs = differs || ra.specific_force_I != rc.specific_force_I;
  }
  EXPECT_TRUE(differs);
}

TEST(Imu, BadSpecsNameTheField) {
  const auto expect_field = [](const ImuSpec& spec, const std::string& field) {
    const std::string what = ErrorOf([&] { ImuModel imu(spec, 1); });
    EXPECT_NE(what.find(field), std::string::npos) << "expected '" << field << "' in: " << what;
    EXPECT_NE(what.find("'" + spec.name + "'"), std::string::npos) << what;
  };
  ImuSpec s = ImuPreset("bmi088");
  s.accel_noise_density[1] = -1;
  expect_field(s, "accel_noise_density[1]");
  s = ImuPreset("bmi088");
  s.gyro_range = 0;
  expect_field(s, "gyro_range");
  s = ImuPreset("bmi088");
  s.gyro_bias[2] = std::nan("");
  expect_field(s, "gyro_bias[2]");
  s = ImuPreset("bmi088");
  s.rate_hz = -100;
  expect_field(s, "rate_hz");
  s = ImuPreset("bmi088");
  s.gyro_resolution = std::numeric_limits<double>::infinity();
  expect_field(s, "gyro_resolution");
  s = ImuPreset("bmi088");
  s.X_SI.linear() = 1.01 * Mat3::Identity();
  expect_field(s, "X_SI");
  s = ImuPreset("bmi088");
  s.rate_hz = 0;  // a density needs a bandwidth or a rate
  s.accel_noise_bandwidth_hz = 0;
  expect_field(s, "accel_noise_bandwidth_hz");
  s.accel_noise_density.setZero();
  EXPECT_NO_THROW(ImuModel(s, 1));  // the gyro keeps its 116 Hz bandwidth
  const std::string what = ErrorOf([] { (void)ImuPreset("lsm9ds1"); });
  for (const auto& name : ImuPresetNames()) {
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NO_THROW((void)ImuPreset(name));
  }
}

}  // namespace
}  // namespace heft
