// EstimationSettings, the options struct the CLI and Python bind: its defaults are the library's,
// and ResolveEstimationSettings reads each value as the CLI spells it or refuses it naming the option.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "heft/pipeline/estimation_settings.hpp"

namespace heft {
namespace {

TEST(EstimationSettings, DefaultsResolveToTheLibrarysDefaults) {
  const LogEstimationOptions d;
  const LogEstimationOptions r = ResolveEstimationSettings(EstimationSettings{});
  EXPECT_EQ(r.method, d.method);
  EXPECT_EQ(r.bias, d.bias);
  EXPECT_EQ(r.bias_drift, d.bias_drift);
  EXPECT_EQ(r.forgetting, d.forgetting);
  EXPECT_EQ(r.forgetting_mode, d.forgetting_mode);
  EXPECT_EQ(r.huber_threshold, d.huber_threshold);
  EXPECT_EQ(r.wrench_sign, d.wrench_sign);
  EXPECT_EQ(r.strict, d.strict);
  EXPECT_EQ(r.static_poses, d.static_poses);
  EXPECT_EQ(r.channel_sigma, d.channel_sigma);
  EXPECT_EQ(r.sigma_specific_force, d.sigma_specific_force);
  EXPECT_EQ(r.sigma_angular_velocity, d.sigma_angular_velocity);
  EXPECT_EQ(r.sigma_angular_acceleration, d.sigma_angular_acceleration);
  EXPECT_EQ(r.process_noise.mass, d.process_noise.mass);
  EXPECT_EQ(r.process_noise.first_moment, d.process_noise.first_moment);
  EXPECT_EQ(r.process_noise.inertia, d.process_noise.inertia);
  EXPECT_EQ(r.process_noise.force_bias, d.process_noise.force_bias);
  EXPECT_EQ(r.process_noise.torque_bias, d.process_noise.torque_bias);
  EXPECT_EQ(r.detect_changes, d.detect_changes);
  EXPECT_EQ(r.change_detector.false_alarm_interval_s, d.change_detector.false_alarm_interval_s);
  EXPECT_EQ(r.change_detector.estimate_cutoff_hz, d.change_detector.estimate_cutoff_hz);
  EXPECT_EQ(r.cutoff_hz, d.cutoff_hz);
  EXPECT_EQ(r.auto_cutoff, d.auto_cutoff);
  EXPECT_TRUE(r.auto_cutoff_by_default);  // no --cutoff: heft estimate's default (the library's is off)
  EXPECT_FALSE(r.robot || r.bounds || r.prior);
  EXPECT_EQ(r.trace_path, d.trace_path);
  EXPECT_EQ(r.trace_interval_s, d.trace_interval_s);
}

TEST(EstimationSettings, ValuesResolveAsTheCliSpellsThem) {
  EstimationSettings s;
  s.method = "kf";
  s.cutoff = "7.5";
  s.noise_force = 0.2;
  s.noise_torque = 0.01;
  s.process_noise = {1e-4, 1e-5, 1e-6, 1e-3, 1e-2};
  s.detector_cutoff = "none";
  s.bias_drift = true;
  LogEstimationOptions r = ResolveEstimationSettings(s);
  EXPECT_EQ(r.method, EstimationMethod::kKf);
  ASSERT_TRUE(r.cutoff_hz);
  EXPECT_EQ(*r.cutoff_hz, 7.5);
  EXPECT_FALSE(r.auto_cutoff || r.auto_cutoff_by_default);
  EXPECT_EQ(r.channel_sigma[0], 0.2);
  EXPECT_EQ(r.channel_sigma[2], 0.2);
  EXPECT_EQ(r.channel_sigma[3], 0.01);
  EXPECT_EQ(r.channel_sigma[5], 0.01);
  EXPECT_EQ(r.process_noise.force_bias, 1e-3);
  EXPECT_EQ(r.process_noise.torque_bias, 1e-2);
  EXPECT_EQ(r.change_detector.estimate_cutoff_hz, 0.0);
  EXPECT_TRUE(r.bias && r.bias_drift);  // --bias-drift implies --bias
  s.cutoff = "auto";
  s.detector_cutoff = "5";
  r = ResolveEstimationSettings(s);
  EXPECT_TRUE(r.auto_cutoff);
  EXPECT_FALSE(r.cutoff_hz);
  EXPECT_EQ(r.change_detector.estimate_cutoff_hz, 5.0);
  s.cutoff = "none";
  r = ResolveEstimationSettings(s);
  EXPECT_FALSE(r.auto_cutoff || r.auto_cutoff_by_default || r.cutoff_hz);
}

void ExpectRefused(const EstimationSettings& s, const std::string& needle) {
  try {
    (void)ResolveEstimationSettings(s);
    ADD_FAILURE() << "accepted; expected an error containing: " << needle;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(EstimationSettings, BadValuesAreRefusedNamingTheOption) {
  EstimationSettings s;
  s.cutoff = "fast";
  ExpectRefused(s, "--cutoff must be a positive frequency in Hz, 'auto' or 'none', got 'fast'");
  s = {};
  s.detector_cutoff = "auto";
  ExpectRefused(s, "--detector-cutoff must be a positive frequency in Hz or 'none', got 'auto'");
  s = {};
  s.method = "lasso";
  ExpectRefused(s, "unknown estimation method 'lasso'");
  s = {};
  s.process_noise = {1.0};
  ExpectRefused(s, "--process-noise takes 3 to 5 values");
  s = {};
  s.noise_torque = 0.0;
  ExpectRefused(s, "--noise-torque must be a positive number");
  s = {};
  s.robot.tip = "tool0";
  ExpectRefused(s, "--base-link and --tip apply to a URDF named by --robot");
  s = {};
  s.robot.robot = "ur5e";
  s.robot.base_link = "base";
  ExpectRefused(s, "--base-link and --tip apply to URDF models only");
  s = {};
  s.shape = "payload.obj";
  s.bounds = "box:0,0,0,1,1,1";
  ExpectRefused(s, "--shape gives its own bounds and prior");
}

}  // namespace
}  // namespace heft
