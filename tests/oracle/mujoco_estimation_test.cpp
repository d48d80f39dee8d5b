// End to end against an independent simulator: MuJoCo 2.2 generates the logs (site force, torque,
// accelerometer and gyro sensors on a payload moved through random smooth motions), heft reads
// them from CSV and estimates. Noise: 0.05 N, 0.0025 N·m, 0.025 m/s², 0.005 rad/s (and 0.25 rad/s²
// on a logged angular acceleration, Nadeau et al. 2023's low level).
//
// Payloads are "gripper-class": mass 0.5–3 kg, COM within 12 cm of the sensor, inertia of a solid
// box with sides 6–25 cm, randomly oriented — what a wrist sensor carries with a gripper and part.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "heft/pipeline/log_estimation.hpp"
#include "support/mujoco_payload_sim.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

test::MujocoLogConfig NoisyConfig(const RigidPayload& payload, std::uint64_t seed) {
  test::MujocoLogConfig c;
  c.duration_s = 20.0;
  c.rate_hz = 1000.0;
  c.seed = seed;
  c.payload = payload;
  c.sigma_force = 0.05;
  c.sigma_torque = 0.0025;
  c.sigma_accel = 0.025;
  c.sigma_gyro = 0.005;
  c.sigma_angular_accel = 0.25;
  return c;
}

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

struct Errors {
  double mass_rel, com_m, inertia_rel;
};

Errors ErrorsOf(const EstimationResult& r, const RigidPayload& truth) {
  return {std::abs(r.phi.mass() - truth.mass) / truth.mass, (r.phi.com() - truth.p_SoCm_S).norm(),
          (r.phi.inertia_com() - truth.I_Cm_S).norm() / truth.I_Cm_S.norm()};
}

void Report(const char* what, int trial, const Errors& e) {
  std::printf("[ %s #%d ] mass %.4f %%  com %.3f mm  inertia %.3f %%\n", what, trial, 100 * e.mass_rel, 1000 * e.com_m,
              100 * e.inertia_rel);
}

constexpr int kTrials = 4;

TEST(MujocoEstimation, FullSensorLogMeetsHalfPercentOneMillimetreTwoPercent) {
  std::mt19937_64 rng(81);
  for (int trial = 0; trial < kTrials; ++trial) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    const auto log = test::SimulateMujocoPayload(NoisyConfig(payload, 500 + trial));
    const std::string path = TestTmpPath("full.csv");
    test::WriteMujocoLog(path, log.noisy, /*specific_force_columns=*/false, /*angular_acceleration_columns=*/true);
    for (auto method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
      LogEstimationOptions o;
      o.method = method;
      const EstimationResult r = EstimateFromLog(path, o);
      const Errors e = ErrorsOf(r, payload);
      Report(ToString(method), trial, e);
      EXPECT_LT(e.mass_rel, 0.005);
      EXPECT_LT(e.com_m, 0.001);
      EXPECT_LT(e.inertia_rel, 0.02);
      EXPECT_TRUE(r.consistency.consistent());
    }
  }
}

TEST(MujocoEstimation, ImuLogWithoutAngularAccelerationMeetsFourMillimetresTwelvePercent) {
  std::mt19937_64 rng(82);
  for (int trial = 0; trial < kTrials; ++trial) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    const auto log = test::SimulateMujocoPayload(NoisyConfig(payload, 600 + trial));
    const std::string path = TestTmpPath("imu.csv");
    test::WriteMujocoLog(path, log.noisy, /*specific_force_columns=*/true, /*angular_acceleration_columns=*/false);
    const EstimationResult r = EstimateFromLog(path, {});
    ASSERT_TRUE(r.derived_angular_acceleration);
    const Errors e = ErrorsOf(r, payload);
    Report("imu", trial, e);
    EXPECT_LT(e.mass_rel, 0.005);
    EXPECT_LT(e.com_m, 0.004);
    EXPECT_LT(e.inertia_rel, 0.12);
  }
}

TEST(MujocoEstimation, NaiveFiniteDifferencesOfTheGyroWouldFail) {
  // The reason for the differentiator: the same IMU log with α from plain central differences of
  // the raw gyro (written as dw* columns, so heft takes them as measured) biases the inertia.
  std::mt19937_64 rng(83);
  const RigidPayload payload = test::GripperClassPayload(rng);
  auto log = test::SimulateMujocoPayload(NoisyConfig(payload, 700));
  auto samples = log.noisy;
  for (std::size_t k = 1; k + 1 < samples.size(); ++k) {
    samples[k].alpha_WS_S =
        (log.noisy[k + 1].w_WS_S - log.noisy[k - 1].w_WS_S) / (log.noisy[k + 1].t - log.noisy[k - 1].t);
  }
  samples.erase(samples.begin());
  samples.pop_back();
  const std::string naive = TestTmpPath("naive.csv");
  test::WriteMujocoLog(naive, samples, true, true);
  const Errors e_naive = ErrorsOf(EstimateFromLog(naive, {}), payload);
  const std::string imu = TestTmpPath("imu_ref.csv");
  test::WriteMujocoLog(imu, log.noisy, true, false);
  const Errors e_heft = ErrorsOf(EstimateFromLog(imu, {}), payload);
  Report("naive differences", 0, e_naive);
  Report("heft differentiator", 0, e_heft);
  EXPECT_GT(e_naive.inertia_rel, 0.12);
  EXPECT_LT(e_heft.inertia_rel, e_naive.inertia_rel / 3);
}

TEST(MujocoEstimation, ConstantBiasIsRecoveredWithBiasOption) {
  std::mt19937_64 rng(84);
  Vec6 bias;
  bias << 1.2, -0.7, 2.5, 0.04, -0.03, 0.06;
  for (int trial = 0; trial < kTrials; ++trial) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    auto config = NoisyConfig(payload, 800 + trial);
    config.bias = bias;
    const auto log = test::SimulateMujocoPayload(config);
    for (bool imu : {false, true}) {
      const std::string path = TestTmpPath("bias.csv");
      test::WriteMujocoLog(path, log.noisy, imu, !imu);
      LogEstimationOptions o;
      o.bias = true;
      const EstimationResult r = EstimateFromLog(path, o);
      ASSERT_TRUE(r.bias.has_value());
      const Vec6 err = (*r.bias - bias).cwiseAbs();
      std::printf("[ bias %s #%d ] force %.4f N  torque %.5f N m  mass %.3f %%\n", imu ? "imu" : "full", trial,
                  err.head<3>().maxCoeff(), err.tail<3>().maxCoeff(), 100 * ErrorsOf(r, payload).mass_rel);
      EXPECT_LT(err.head<3>().maxCoeff(), 0.05);
      EXPECT_LT(err.tail<3>().maxCoeff(), 0.005);
      // Without --bias the same log gives a visibly wrong mass or COM: the test can fail.
      if (!imu && trial == 0) {
        const Errors e = ErrorsOf(EstimateFromLog(path, {}), payload);
        EXPECT_TRUE(e.mass_rel > 0.005 || e.com_m > 0.001);
      }
    }
  }
}

}  // namespace
}  // namespace heft
