// MuJoCo 2.2 as an independent oracle for heft's payload model: the wrench that MuJoCo's force and
// torque site sensors report must equal heft's Newton-Euler forward model (PayloadWrench) and its
// regressor (RigidRegressor·φ), given MuJoCo's own accelerometer, gyro and angular acceleration.
// The suite MujocoOracleConventions checks the harness and the MuJoCo conventions it relies on.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/model/sensor_motion.hpp"
#include "support/mujoco_payload_sim.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft::test {
namespace {

// Double-precision agreement: the two computations differ only by rounding in MuJoCo's inertia
// diagonalisation, frame composition and Newton-Euler recursion, each a few ulps of the largest
// intermediate term, so 1e-9 of the log's largest force (torque) leaves several orders of margin.
constexpr double kRelTol = 1e-9;
constexpr int kNumPayloads = 6;

/// A directory of this test's own (tests/support/test_tmp.hpp).
std::filesystem::path TempDir() { return heft::test::TestTmpDir(); }

SensorMotion MotionOf(const MujocoSample& s) {
  return SensorMotion::FromAccelerationAndGravity(s.a_WSo_S, s.g_S, s.w_WS_S, s.alpha_WS_S);
}

// The vector v with [v×] = the skew-symmetric part of A.
Vec3 Vee(const Mat3& A) {
  const Mat3 S = 0.5 * (A - A.transpose());
  return {S(2, 1), S(0, 2), S(1, 0)};
}

struct Discrepancy {
  double max_abs_force = 0.0, max_abs_torque = 0.0;  // N, N·m
  double force_scale = 0.0, torque_scale = 0.0;      // largest |f|, |τ| in the log
  double max_rel_force() const { return max_abs_force / force_scale; }
  double max_rel_torque() const { return max_abs_torque / torque_scale; }
};

// Largest per-sample difference between `model(sample)` and MuJoCo's wrench reading.
template <typename Model>
Discrepancy Compare(const std::vector<MujocoSample>& samples, Model model) {
  Discrepancy d;
  for (const MujocoSample& s : samples) {
    const Vec6 heft_wrench = model(s);
    d.max_abs_force = std::max(d.max_abs_force, (heft_wrench.head<3>() - s.wrench.head<3>()).norm());
    d.max_abs_torque = std::max(d.max_abs_torque, (heft_wrench.tail<3>() - s.wrench.tail<3>()).norm());
    d.force_scale = std::max(d.force_scale, s.wrench.head<3>().norm());
    d.torque_scale = std::max(d.torque_scale, s.wrench.tail<3>().norm());
  }
  return d;
}

MujocoLogConfig ShortLog(const RigidPayload& payload, std::uint64_t seed) {
  MujocoLogConfig config;
  config.duration_s = 4.0;
  config.rate_hz = 1000.0;
  config.seed = seed;
  config.payload = payload;
  return config;
}

// ---------------------------------------------------------------------------------------------
// The oracle itself.

TEST(MujocoOracleWrench, PayloadWrenchAndRegressorMatchMujocoSensors) {
  std::mt19937_64 rng(20240611);
  double worst_rel = 0.0, worst_abs_force = 0.0, worst_abs_torque = 0.0;
  for (int i = 0; i < kNumPayloads; ++i) {
    const RigidPayload payload = RandomPayload(rng);
    ASSERT_TRUE(ParametersOf(payload).CheckConsistency().consistent());
    const Vector10d phi = ParametersOf(payload).vector();
    const MujocoLog log = SimulateMujocoPayload(ShortLog(payload, 100 + i));
    ASSERT_EQ(log.clean.size(), 4000u);

    const Discrepancy newton_euler =
        Compare(log.clean, [&](const MujocoSample& s) { return PayloadWrench(payload, MotionOf(s)); });
    const Discrepancy regressor =
        Compare(log.clean, [&](const MujocoSample& s) -> Vec6 { return RigidRegressor(MotionOf(s)) * phi; });

    for (const auto& [name, d] : {std::pair{"PayloadWrench", newton_euler}, std::pair{"RigidRegressor", regressor}}) {
      std::printf(
          "payload %d (m = %.3f kg) %-14s: max |df| = %.3e N (rel %.3e of %.2f N), "
          "max |dtau| = %.3e N.m (rel %.3e of %.3f N.m)\n",
          i, payload.mass, name, d.max_abs_force, d.max_rel_force(), d.force_scale, d.max_abs_torque,
          d.max_rel_torque(), d.torque_scale);
      EXPECT_LE(d.max_rel_force(), kRelTol) << name << ", payload " << i;
      EXPECT_LE(d.max_rel_torque(), kRelTol) << name << ", payload " << i;
      worst_rel = std::max({worst_rel, d.max_rel_force(), d.max_rel_torque()});
      worst_abs_force = std::max(worst_abs_force, d.max_abs_force);
      worst_abs_torque = std::max(worst_abs_torque, d.max_abs_torque);
    }
  }
  std::printf("worst over all payloads: rel %.3e, |df| %.3e N, |dtau| %.3e N.m\n", worst_rel, worst_abs_force,
              worst_abs_torque);
  ::testing::Test::RecordProperty("worst_relative_discrepancy", std::to_string(worst_rel));
}

// The oracle is only meaningful if the motion excites every parameter: large angular
// accelerations, and gravity sweeping widely through S.
TEST(MujocoOracleWrench, MotionExcitesInertiaAndSweepsGravity) {
  std::mt19937_64 rng(7);
  MujocoLogConfig config = ShortLog(RandomPayload(rng), 3);
  config.duration_s = 20.0;  // the default log length; the lowest frequencies have periods of up to 10 s
  const MujocoLog log = SimulateMujocoPayload(config);
  double max_alpha = 0.0, max_w = 0.0, min_cos = 1.0;
  for (const MujocoSample& s : log.clean) {
    max_alpha = std::max(max_alpha, s.alpha_WS_S.norm());
    max_w = std::max(max_w, s.w_WS_S.norm());
  }
  // Largest angle between two gravity directions in S (every 50th sample).
  for (std::size_t i = 0; i < log.clean.size(); i += 50) {
    for (std::size_t j = i + 50; j < log.clean.size(); j += 50) {
      min_cos = std::min(min_cos, log.clean[i].g_S.normalized().dot(log.clean[j].g_S.normalized()));
    }
  }
  std::printf("max |alpha| = %.2f rad/s^2, max |w| = %.2f rad/s, gravity directions in S span %.0f deg\n", max_alpha,
              max_w, std::acos(min_cos) * 180.0 / 3.14159265358979323846);
  EXPECT_GT(max_alpha, 5.0);
  EXPECT_GT(max_w, 1.0);
  EXPECT_LT(min_cos, 0.0);  // more than 90°
}

// At rest f = −m·g_S and τ = c × f, for several gravity vectors (so also for a tilted S).
TEST(MujocoOracleWrench, StaticPayloadHoldsItsWeight) {
  std::mt19937_64 rng(99);
  for (const Vec3& gravity_W : {kDefaultGravity_W, Vec3(1.0, -2.0, -9.5), Vec3(0.0, 9.81, 0.0)}) {
    const RigidPayload payload = RandomPayload(rng);
    MujocoLogConfig config = ShortLog(payload, 5);
    config.duration_s = 0.05;
    config.motion_scale = 0.0;
    config.gravity_W = gravity_W;
    const MujocoLog log = SimulateMujocoPayload(config);
    for (const MujocoSample& s : log.clean) {
      const Vec3 f = -payload.mass * s.g_S;
      const Vec3 tau = payload.p_SoCm_S.cross(f);
      const double scale = payload.mass * gravity_W.norm();
      EXPECT_NEAR((s.g_S - s.R_WS.transpose() * gravity_W).norm(), 0.0, 1e-15 * gravity_W.norm());
      EXPECT_LE((s.wrench.head<3>() - f).norm(), kRelTol * scale);
      EXPECT_LE((s.wrench.tail<3>() - tau).norm(), kRelTol * scale * 0.15);
      EXPECT_LE((s.specific_force_S + s.g_S).norm(), 1e-12);  // a = 0: the accelerometer reads −g
      EXPECT_LE(s.a_WSo_S.norm(), 1e-12);
      EXPECT_LE(s.w_WS_S.norm(), 1e-15);
      EXPECT_LE(s.alpha_WS_S.norm(), 1e-12);
    }
    // Upward force: the sensor holds the payload against gravity.
    EXPECT_LT(log.clean.front().wrench.head<3>().dot(log.clean.front().g_S), 0.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Noise and bias.

TEST(MujocoOracleNoise, NoiseHasConfiguredStdAndBiasIsAdded) {
  std::mt19937_64 rng(11);
  MujocoLogConfig config;
  config.duration_s = 20.0;
  config.payload = RandomPayload(rng);
  config.sigma_force = 0.4;
  config.sigma_torque = 0.02;
  config.sigma_accel = 0.05;
  config.sigma_gyro = 0.01;
  config.sigma_angular_accel = 0.3;
  config.bias << 1.5, -2.0, 0.7, 0.05, -0.08, 0.11;
  const MujocoLog log = SimulateMujocoPayload(config);
  ASSERT_EQ(log.noisy.size(), log.clean.size());
  ASSERT_EQ(log.noisy.size(), 20000u);

  // Per channel: mean and standard deviation of noisy − clean.
  Vec6 wrench_sum = Vec6::Zero(), wrench_sq = Vec6::Zero();
  Vec3 s_sum = Vec3::Zero(), s_sq = Vec3::Zero(), w_sum = Vec3::Zero(), w_sq = Vec3::Zero();
  Vec3 dw_sum = Vec3::Zero(), dw_sq = Vec3::Zero();
  for (std::size_t i = 0; i < log.noisy.size(); ++i) {
    const MujocoSample& n = log.noisy[i];
    const MujocoSample& c = log.clean[i];
    ASSERT_EQ(n.t, c.t);
    ASSERT_EQ(n.g_S, c.g_S);
    ASSERT_LE((n.a_WSo_S - (n.specific_force_S + n.g_S)).norm(), 1e-13);
    const Vec6 dF = n.wrench - c.wrench - config.bias;
    wrench_sum += dF;
    wrench_sq += dF.cwiseProduct(dF);
    const Vec3 ds = n.specific_force_S - c.specific_force_S, dw = n.w_WS_S - c.w_WS_S;
    const Vec3 dalpha = n.alpha_WS_S - c.alpha_WS_S;
    s_sum += ds;
    s_sq += ds.cwiseProduct(ds);
    w_sum += dw;
    w_sq += dw.cwiseProduct(dw);
    dw_sum += dalpha;
    dw_sq += dalpha.cwiseProduct(dalpha);
  }
  const double n = static_cast<double>(log.noisy.size());
  auto check = [n](const char* channel, double sum, double sq, double sigma) {
    const double mean = sum / n;
    const double std_dev = std::sqrt(sq / n - mean * mean);
    EXPECT_NEAR(std_dev, sigma, 0.1 * sigma) << channel;
    EXPECT_NEAR(mean, 0.0, 5.0 * sigma / std::sqrt(n)) << channel << ": the bias is not exactly the configured one";
  };
  for (int k = 0; k < 3; ++k) {
    check("force", wrench_sum[k], wrench_sq[k], config.sigma_force);
    check("torque", wrench_sum[3 + k], wrench_sq[3 + k], config.sigma_torque);
    check("accel", s_sum[k], s_sq[k], config.sigma_accel);
    check("gyro", w_sum[k], w_sq[k], config.sigma_gyro);
    check("angular accel", dw_sum[k], dw_sq[k], config.sigma_angular_accel);
  }
}

TEST(MujocoOracleNoise, WithoutNoiseOnlyTheBiasDiffersAndRunsAreReproducible) {
  std::mt19937_64 rng(12);
  MujocoLogConfig config = ShortLog(RandomPayload(rng), 8);
  config.duration_s = 0.5;
  config.bias << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  const MujocoLog log = SimulateMujocoPayload(config);
  const MujocoLog again = SimulateMujocoPayload(config);
  for (std::size_t i = 0; i < log.clean.size(); ++i) {
    EXPECT_EQ(log.noisy[i].wrench, log.clean[i].wrench + config.bias);
    EXPECT_EQ(log.noisy[i].specific_force_S, log.clean[i].specific_force_S);
    EXPECT_EQ(log.noisy[i].w_WS_S, log.clean[i].w_WS_S);
    EXPECT_EQ(log.noisy[i].alpha_WS_S, log.clean[i].alpha_WS_S);
    EXPECT_EQ(again.clean[i].wrench, log.clean[i].wrench);
    EXPECT_EQ(again.clean[i].specific_force_S, log.clean[i].specific_force_S);
  }
}

// ---------------------------------------------------------------------------------------------
// The harness and the MuJoCo conventions it relies on, checked against finite differences of the
// ground-truth pose (independent of MuJoCo's sensor code).

class MujocoOracleConventions : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::mt19937_64 rng(31);
    payload_ = new RigidPayload(RandomPayload(rng));
    MujocoLogConfig config = ShortLog(*payload_, 17);
    config.duration_s = 3.0;
    config.gravity_W = Vec3(0.5, -1.0, -9.7);  // not along an axis, to catch a mixed-up g_S
    log_ = new MujocoLog(SimulateMujocoPayload(config));
    config_ = new MujocoLogConfig(config);
  }
  static void TearDownTestSuite() {
    delete log_;
    delete payload_;
    delete config_;
  }
  static const std::vector<MujocoSample>& samples() { return log_->clean; }
  static double step() { return 1.0 / config_->rate_hz; }

  static MujocoLog* log_;
  static RigidPayload* payload_;
  static MujocoLogConfig* config_;
};
MujocoLog* MujocoOracleConventions::log_ = nullptr;
RigidPayload* MujocoOracleConventions::payload_ = nullptr;
MujocoLogConfig* MujocoOracleConventions::config_ = nullptr;

// Central differences at h = 1 ms: truncation error h²/6·|d³x/dt³| ~ 1e-5 of the signal for these
// ≤ 1.2 Hz motions, rounding ~1e-10; the tolerances below sit between, far below any sign or
// missing-term error (centripetal and tangential terms are ~1 m/s² here).
TEST_F(MujocoOracleConventions, GyroIsAngularVelocityInSiteFrame) {
  double max_err = 0.0, max_w = 0.0;
  for (std::size_t i = 1; i + 1 < samples().size(); ++i) {
    const Mat3 dR = (samples()[i + 1].R_WS - samples()[i - 1].R_WS) / (2.0 * step());
    const Vec3 w_fd = Vee(samples()[i].R_WS.transpose() * dR);  // [ω_S×] = R_WSᵀ·Ṙ_WS
    max_err = std::max(max_err, (w_fd - samples()[i].w_WS_S).norm());
    max_w = std::max(max_w, samples()[i].w_WS_S.norm());
  }
  std::printf("gyro vs finite differences of site_xmat: max error %.3e rad/s (max |w| %.2f)\n", max_err, max_w);
  EXPECT_LT(max_err, 1e-3 * max_w);
}

TEST_F(MujocoOracleConventions, AccelerometerIsSpecificForceInSiteFrame) {
  double max_err = 0.0, max_a = 0.0;
  for (std::size_t i = 1; i + 1 < samples().size(); ++i) {
    const Vec3 a_W =
        (samples()[i + 1].p_WSo_W - 2.0 * samples()[i].p_WSo_W + samples()[i - 1].p_WSo_W) / (step() * step());
    const Vec3 a_S = samples()[i].R_WS.transpose() * a_W;
    max_err = std::max(max_err, (a_S - samples()[i].a_WSo_S).norm());
    max_err = std::max(max_err, (a_S - samples()[i].g_S - samples()[i].specific_force_S).norm());
    max_a = std::max(max_a, a_S.norm());
  }
  std::printf("accelerometer + g_S vs finite differences of site_xpos: max error %.3e m/s^2 (max |a| %.2f)\n", max_err,
              max_a);
  EXPECT_LT(max_err, 1e-3 * max_a);
}

TEST_F(MujocoOracleConventions, ObjectAccelerationAngularHalfIsDerivativeOfGyro) {
  double max_err = 0.0, max_alpha = 0.0;
  for (std::size_t i = 1; i + 1 < samples().size(); ++i) {
    // In S, d(ω_S)/dt = α_S − ω_S×ω_S = α_S.
    const Vec3 alpha_fd = (samples()[i + 1].w_WS_S - samples()[i - 1].w_WS_S) / (2.0 * step());
    max_err = std::max(max_err, (alpha_fd - samples()[i].alpha_WS_S).norm());
    max_alpha = std::max(max_alpha, samples()[i].alpha_WS_S.norm());
  }
  std::printf("alpha vs finite differences of the gyro: max error %.3e rad/s^2 (max |alpha| %.2f)\n", max_err,
              max_alpha);
  EXPECT_LT(max_err, 1e-3 * max_alpha);
}

// mj_objectAcceleration's layout, called directly: [angular; linear], and the linear half is the
// accelerometer reading a − g (gravity included), not a.
TEST_F(MujocoOracleConventions, ObjectAccelerationLinearHalfIncludesGravity) {
  const std::filesystem::path path = TempDir() / "mujoco_conventions.xml";
  {
    std::ofstream out(path);
    out << MujocoPayloadXml(*config_);
  }
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.string().c_str(), nullptr, error, sizeof(error));
  ASSERT_NE(m, nullptr) << error;
  mjData* d = mj_makeData(m);
  std::mt19937_64 rng(4);
  const int site = mj_name2id(m, mjOBJ_SITE, "ft");
  const int accel_adr = m->sensor_adr[mj_name2id(m, mjOBJ_SENSOR, "accel")];
  for (int trial = 0; trial < 20; ++trial) {
    for (int j = 0; j < m->nv; ++j) {
      d->qpos[j] = Uniform(rng, -1.0, 1.0);
      d->qvel[j] = Uniform(rng, -2.0, 2.0);
      d->qacc[j] = Uniform(rng, -10.0, 10.0);
    }
    mj_inverse(m, d);
    mjtNum res[6];
    mj_objectAcceleration(m, d, mjOBJ_SITE, site, res, 1);
    const Vec3 linear(res[3], res[4], res[5]);
    const Vec3 accelerometer(d->sensordata[accel_adr], d->sensordata[accel_adr + 1], d->sensordata[accel_adr + 2]);
    EXPECT_LE((linear - accelerometer).norm(), 1e-12 * (1.0 + accelerometer.norm()));
  }
  // At rest the linear half is −g_S, i.e. it includes gravity.
  for (int j = 0; j < m->nv; ++j) d->qvel[j] = d->qacc[j] = 0.0;
  mj_inverse(m, d);
  mjtNum res[6];
  mj_objectAcceleration(m, d, mjOBJ_SITE, site, res, 1);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_WS(d->site_xmat + 9 * site);
  const Vec3 g_S = R_WS.transpose() * config_->gravity_W;
  EXPECT_LE((Vec3(res[3], res[4], res[5]) + g_S).norm(), 1e-12);
  EXPECT_LE(Vec3(res[0], res[1], res[2]).norm(), 1e-15);
  mj_deleteData(d);
  mj_deleteModel(m);
}

// MJCF fullinertia order is Ixx Iyy Izz Ixy Ixz Iyz. MuJoCo diagonalises it with an iterative
// eigensolver that is only accurate to ~1e-6 relative, which is why the harness passes the inertia in
// principal axes instead; this test documents both facts.
TEST(MujocoOracleConventionsStandalone, FullInertiaOrderAndCompilerAccuracy) {
  std::mt19937_64 rng(41);
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const RigidPayload p = RandomPayload(rng);
    const Mat3& I = p.I_Cm_S;
    char buf[512];
    std::snprintf(buf, sizeof(buf),
                  "<mujoco><worldbody><body name=\"b\"><joint type=\"hinge\"/><inertial pos=\"0 0 0\" mass=\"%.17g\" "
                  "fullinertia=\"%.17g %.17g %.17g %.17g %.17g %.17g\"/></body></worldbody></mujoco>",
                  p.mass, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    const std::filesystem::path path = TempDir() / "mujoco_fullinertia.xml";
    {
      std::ofstream out(path);
      out << buf;
    }
    char error[1024] = "";
    mjModel* m = mj_loadXML(path.string().c_str(), nullptr, error, sizeof(error));
    ASSERT_NE(m, nullptr) << error;
    const int b = mj_name2id(m, mjOBJ_BODY, "b");
    const Eigen::Quaterniond q(m->body_iquat[4 * b], m->body_iquat[4 * b + 1], m->body_iquat[4 * b + 2],
                               m->body_iquat[4 * b + 3]);
    const Vec3 diag(m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]);
    const Mat3 compiled = q.toRotationMatrix() * diag.asDiagonal() * q.toRotationMatrix().transpose();
    const double rel = (compiled - I).norm() / I.norm();
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-5);
    // The test means something only if the products of inertia are far above that tolerance, so
    // that reading "Ixx Iyy Izz Ixy Ixz Iyz" in another order would show.
    const Mat3 off_diagonal = I - Mat3(I.diagonal().asDiagonal());
    EXPECT_GT(off_diagonal.norm() / I.norm(), 1e-2);
    mj_deleteModel(m);
  }
  std::printf("MuJoCo fullinertia compiled vs given: worst relative error %.3e\n", worst);
}

// ---------------------------------------------------------------------------------------------
// The CSV writer.

TEST(MujocoOracleLog, WriteMujocoLogRoundTripsExactly) {
  std::mt19937_64 rng(5);
  MujocoLogConfig config = ShortLog(RandomPayload(rng), 2);
  config.duration_s = 0.01;
  const MujocoLog log = SimulateMujocoPayload(config);
  for (bool specific : {false, true}) {
    for (bool alpha : {false, true}) {
      const std::filesystem::path path =
          TempDir() / ("mujoco_log_" + std::to_string(specific) + std::to_string(alpha) + ".csv");
      WriteMujocoLog(path.string(), log.clean, specific, alpha);
      std::ifstream in(path);
      std::string header;
      ASSERT_TRUE(std::getline(in, header));
      std::string expected = "t,fx,fy,fz,tx,ty,tz";
      expected += specific ? ",sx,sy,sz" : ",ax,ay,az,gx,gy,gz";
      expected += ",wx,wy,wz";
      if (alpha) expected += ",dwx,dwy,dwz";
      EXPECT_EQ(header, expected);
      std::string line;
      std::size_t row = 0;
      while (std::getline(in, line)) {
        ASSERT_LT(row, log.clean.size());
        std::vector<double> v;
        std::stringstream ss(line);
        std::string field;
        while (std::getline(ss, field, ',')) v.push_back(std::stod(field));
        const MujocoSample& s = log.clean[row];
        std::vector<double> want{s.t};
        for (int k = 0; k < 6; ++k) want.push_back(s.wrench[k]);
        auto push3 = [&want](const Vec3& x) { want.insert(want.end(), {x.x(), x.y(), x.z()}); };
        if (specific) {
          push3(s.specific_force_S);
        } else {
          push3(s.a_WSo_S);
          push3(s.g_S);
        }
        push3(s.w_WS_S);
        if (alpha) push3(s.alpha_WS_S);
        EXPECT_EQ(v, want) << "row " << row;
        ++row;
      }
      EXPECT_EQ(row, log.clean.size());
    }
  }
}

TEST(MujocoOracleLog, RejectsInvalidConfig) {
  MujocoLogConfig config;
  EXPECT_THROW(SimulateMujocoPayload(config), std::invalid_argument);  // mass 0
  std::mt19937_64 rng(6);
  config.payload = RandomPayload(rng);
  config.rate_hz = 0.0;
  EXPECT_THROW(SimulateMujocoPayload(config), std::invalid_argument);
}

}  // namespace
}  // namespace heft::test
