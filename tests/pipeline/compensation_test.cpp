#include "heft/pipeline/compensation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/io/result_json.hpp"
#include "heft/model/regressor.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/signal/zero_phase_filter.hpp"
#include "heft/sim/payload_source.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_robots.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

/// A known contact wrench in the reading's convention: smooth sines plus a step at t_step.
Vec6 ContactWrench(double t, double t_step) {
  constexpr double kTwoPi = 6.283185307179586;
  Vec6 c;
  c << 3.0 * std::sin(kTwoPi * 0.3 * t), 1.0 + 2.0 * std::cos(kTwoPi * 0.2 * t), -5.0 + 4.0 * std::sin(kTwoPi * 0.15 * t),
      0.2 * std::sin(kTwoPi * 0.25 * t), -0.1 * std::cos(kTwoPi * 0.35 * t), 0.15 * std::sin(kTwoPi * 0.1 * t + 1.0);
  if (t >= t_step) {
    Vec6 step;
    step << 4.0, -3.0, 6.0, 0.3, 0.2, -0.25;
    c += step;
  }
  return c;
}

/// Copies the log at `in` to `out` with `contact(t)` added to the wrench columns, motion untouched
/// (17 significant digits: the motion round-trips exactly). The sensor equation holds per sample for
/// any motion, so this is the log of the same motion with that contact wrench acting on the payload.
void AddContact(const std::string& in, const std::string& out, const std::function<Vec6(double)>& contact,
                int joint_count = 0) {
  LogReaderOptions ro;
  ro.joint_count = joint_count;
  LogReader reader(in, ro);
  LogWriterOptions wo;
  wo.motion = MotionColumns::kSpecificForce;
  wo.angular_acceleration = reader.has_angular_acceleration();
  wo.joint_count = reader.joint_count();
  wo.joint_velocities = reader.has_joint_velocities();
  wo.joint_accelerations = reader.has_joint_accelerations();
  LogWriter writer(out, wo);
  LogSample s;
  while (reader.Next(s)) {
    const Vec6 w = s.wrench + contact(s.t);
    if (wo.joint_count > 0) {
      writer.WriteJoint(s.t, w, s.q, s.dq, s.ddq);
    } else {
      writer.Write(s.t, w, s.specific_force_S, Vec3::Zero(), s.w_WS_S, s.alpha_WS_S);
    }
  }
  writer.Close();
}

struct ContactRow {
  double t;
  Vec6 contact;
  Vec6 std;
};

std::vector<ContactRow> ReadContactCsv(const std::string& path, bool* has_std = nullptr) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const bool with_std = line.find("std_fx") != std::string::npos;
  if (has_std) *has_std = with_std;
  std::vector<ContactRow> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string field;
    std::vector<double> v;
    while (std::getline(ss, field, ',')) v.push_back(std::stod(field));
    ContactRow r{v[0], Vec6::Zero(), Vec6::Zero()};
    for (int i = 0; i < 6; ++i) r.contact[i] = v[static_cast<std::size_t>(1 + i)];
    if (with_std) {
      for (int i = 0; i < 6; ++i) r.std[i] = v[static_cast<std::size_t>(7 + i)];
    }
    rows.push_back(r);
  }
  return rows;
}

/// Raw wrench rows of a log (as in the file), by time.
std::vector<std::pair<double, Vec6>> ReadWrenches(const std::string& path, int joint_count = 0) {
  LogReaderOptions ro;
  ro.joint_count = joint_count;
  LogReader reader(path, ro);
  std::vector<std::pair<double, Vec6>> rows;
  LogSample s;
  while (reader.Next(s)) rows.emplace_back(s.t, s.wrench);
  return rows;
}

Vec6 Rms(const std::vector<Vec6>& errors) {
  Vec6 sum = Vec6::Zero();
  for (const Vec6& e : errors) sum += e.cwiseAbs2();
  return (sum / static_cast<double>(errors.size())).cwiseSqrt();
}

Vec6 Sigma(double force, double torque) {
  Vec6 s;
  s << force, force, force, torque, torque, torque;
  return s;
}

void PrintRatio(const char* what, const Vec6& rms, const Vec6& sigma) {
  const Vec6 r = rms.cwiseQuotient(sigma);
  std::printf("[ measured ] %s: RMS error / sigma = %.3f %.3f %.3f %.3f %.3f %.3f\n", what, r[0], r[1], r[2], r[3],
              r[4], r[5]);
}

// On a sensor-frame log: the payload estimated by heft from a contact-free log (other
// motion, other noise), then a second log with a known contact wrench compensated with that estimate.
TEST(Compensation, SensorFrameContactIsRecoveredAtTheSensorNoiseLevel) {
  std::mt19937_64 rng(2024);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const double sf = 0.05, st = 0.0025;  // N, N·m: SyntheticLogOptions' default wrench noise
  SyntheticLogOptions a;
  a.duration_s = 20.0;
  a.rate_hz = 500.0;
  a.motion.seed = 11;
  a.noise_seed = 7;
  a.sigma_accel = a.sigma_gyro = a.sigma_angular_accel = 0.0;  // wrench noise only: the sensor's noise level
  const std::string free_log = TestTmpPath("sf_free.csv");
  WriteSyntheticLog(free_log, payload, a);
  const EstimationResult estimate = EstimateFromLog(free_log, LogEstimationOptions{});
  const std::string payload_json = TestTmpPath("sf_estimate.json");
  WriteResultJson(payload_json, estimate);

  SyntheticLogOptions b = a;
  b.duration_s = 10.0;
  b.motion.seed = 12;  // a different motion
  b.noise_seed = 8;
  const std::string base = TestTmpPath("sf_base.csv"), contact_log = TestTmpPath("sf_contact.csv");
  WriteSyntheticLog(base, payload, b);
  AddContact(base, contact_log, [](double t) { return ContactWrench(t, 5.0); });

  const std::string out = TestTmpPath("sf_out.csv");
  const LogCompensationReport report = CompensateLog(contact_log, payload_json, LogCompensationOptions{}, out);
  EXPECT_FALSE(report.filtered);
  EXPECT_EQ(report.rows_skipped, 0u);
  EXPECT_TRUE(report.std_written);
  const std::vector<ContactRow> rows = ReadContactCsv(out);
  const auto raw = ReadWrenches(contact_log);
  ASSERT_EQ(rows.size(), raw.size());  // one row out per row in
  EXPECT_EQ(report.rows_written, raw.size());
  std::vector<Vec6> compensated, uncompensated;
  double weight_rms = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].t, raw[i].first);  // at the same t
    const Vec6 c = ContactWrench(rows[i].t, 5.0);
    compensated.push_back(rows[i].contact - c);
    uncompensated.push_back(raw[i].second - c);
    weight_rms += uncompensated.back().head<3>().squaredNorm();
  }
  weight_rms = std::sqrt(weight_rms / static_cast<double>(rows.size()));
  const Vec6 rms = Rms(compensated);
  PrintRatio("sensor frame, compensated", rms, Sigma(sf, st));
  const double weight = payload.mass * 9.81;
  std::printf("[ measured ] uncompensated force error RMS %.3f N, payload weight %.3f N\n", weight_rms, weight);
  for (int c = 0; c < 6; ++c) {
    // At the noise level: the estimate's error adds at most 20 % to the sensor's own noise ...
    EXPECT_LT(rms[c], 1.2 * Sigma(sf, st)[c]) << "channel " << c;
    // ... and the noise is there (the contact is not smoothed or copied from the truth).
    EXPECT_GT(rms[c], 0.9 * Sigma(sf, st)[c]) << "channel " << c;
  }
  // Without compensation the error is the payload's weight (plus its inertial forces: the motion's
  // accelerations are a few m/s², so within 25 %).
  EXPECT_GT(weight_rms, 0.95 * weight);
  EXPECT_LT(weight_rms, 1.25 * weight);
}

// Bias estimated and subtracted, and a sensor with the opposite sign.
TEST(Compensation, BiasAndOppositeWrenchSign) {
  std::mt19937_64 rng(77);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SyntheticLogOptions a;
  a.duration_s = 20.0;
  a.rate_hz = 500.0;
  a.motion.seed = 21;
  a.sigma_accel = a.sigma_gyro = a.sigma_angular_accel = 0.0;
  a.bias << 1.5, -2.0, 3.0, 0.12, -0.08, 0.05;
  a.wrench_sign = -1.0;
  const std::string free_log = TestTmpPath("bias_free.csv");
  WriteSyntheticLog(free_log, payload, a);
  LogEstimationOptions eo;
  eo.bias = true;
  eo.wrench_sign = -1.0;
  const EstimationResult estimate = EstimateFromLog(free_log, eo);
  const std::string payload_json = TestTmpPath("bias_estimate.json");
  WriteResultJson(payload_json, estimate);
  const CompensationPayload loaded = LoadCompensationPayload(payload_json);
  ASSERT_TRUE(loaded.bias.has_value());
  EXPECT_EQ(loaded.covariance.rows(), 16);
  EXPECT_EQ(loaded.estimate_wrench_sign, -1.0);

  SyntheticLogOptions b = a;
  b.duration_s = 10.0;
  b.motion.seed = 22;
  b.noise_seed = 9;
  const std::string base = TestTmpPath("bias_base.csv"), contact_log = TestTmpPath("bias_contact.csv");
  WriteSyntheticLog(base, payload, b);
  AddContact(base, contact_log, [](double t) { return ContactWrench(t, 4.0); });

  LogCompensationOptions co;
  co.wrench_sign = -1.0;
  co.subtract_bias = true;
  const std::string out = TestTmpPath("bias_out.csv");
  const LogCompensationReport report = CompensateLog(contact_log, loaded, co, out);
  EXPECT_TRUE(report.std_includes_bias);
  std::vector<Vec6> with_bias, without_bias;
  for (const ContactRow& r : ReadContactCsv(out)) with_bias.push_back(r.contact - ContactWrench(r.t, 4.0));
  co.subtract_bias = false;
  CompensateLog(contact_log, loaded, co, out);
  for (const ContactRow& r : ReadContactCsv(out)) without_bias.push_back(r.contact - ContactWrench(r.t, 4.0));
  const Vec6 rms = Rms(with_bias);
  PrintRatio("bias, sign -1, compensated", rms, Sigma(0.05, 0.0025));
  for (int c = 0; c < 6; ++c) {
    EXPECT_LT(rms[c], 1.2 * Sigma(0.05, 0.0025)[c]) << "channel " << c;
    EXPECT_GT(rms[c], 0.9 * Sigma(0.05, 0.0025)[c]) << "channel " << c;
  }
  // Not subtracting the bias leaves it in the contact, with the raw reading's sign.
  Vec6 mean = Vec6::Zero();
  for (const Vec6& e : without_bias) mean += e;
  mean /= static_cast<double>(without_bias.size());
  EXPECT_LT((mean - a.bias).cwiseAbs().maxCoeff(), 0.05) << mean.transpose();
}

// An IMU log (no dw*): the conditioner filters, so the contact comes out low-passed, at the
// conditioned times. The oracle is the true contact through a filter of the reported length.
TEST(Compensation, FilteredLogGivesTheLowPassedContactAtTheConditionedTimes) {
  std::mt19937_64 rng(5);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SyntheticLogOptions a;
  a.duration_s = 20.0;
  a.rate_hz = 500.0;
  a.motion.seed = 31;
  a.sigma_accel = a.sigma_gyro = a.sigma_angular_accel = 0.0;
  const std::string free_log = TestTmpPath("imu_free.csv");
  WriteSyntheticLog(free_log, payload, a);
  const std::string payload_json = TestTmpPath("imu_estimate.json");
  WriteResultJson(payload_json, EstimateFromLog(free_log, LogEstimationOptions{}));

  SyntheticLogOptions b = a;
  b.duration_s = 10.0;
  b.motion.seed = 32;
  b.noise_seed = 10;
  b.imu_style = true;
  const std::string base = TestTmpPath("imu_base.csv"), contact_log = TestTmpPath("imu_contact.csv");
  WriteSyntheticLog(base, payload, b);
  AddContact(base, contact_log, [](double t) { return ContactWrench(t, 5.0); });
  LogCompensationOptions co;
  co.cutoff_hz = 8.0;
  const std::string out = TestTmpPath("imu_out.csv");
  const LogCompensationReport report = CompensateLog(contact_log, payload_json, co, out);
  ASSERT_TRUE(report.filtered);
  EXPECT_NEAR(report.filter_cutoff_hz, 8.0, 1.0);

  // The true contact through the same zero-phase cascade, indexed by the input it is centred on.
  const auto raw = ReadWrenches(contact_log);
  MovingAverageCascade<6> filter(report.filter_length);
  std::vector<Vec6> truth_filtered(raw.size(), Vec6::Constant(std::nan("")));
  Vec6 y;
  std::size_t pushed = 0;
  for (const auto& [t, w] : raw) {
    (void)w;
    if (filter.Push(ContactWrench(t, 5.0), y)) truth_filtered[pushed - static_cast<std::size_t>(filter.delay())] = y;
    ++pushed;
  }
  // The noise after the filter: σ·‖h‖₂ of the cascade's impulse response.
  MovingAverageCascade<6> impulse(report.filter_length);
  double h2 = 0.0;
  const int delay = impulse.delay();  // outputs exist for inputs from `delay` on: put the impulse at 2·delay
  for (int k = 0; k <= 4 * delay; ++k) {
    if (impulse.Push(k == 2 * delay ? Vec6::Ones() : Vec6::Zero(), y)) h2 += y[0] * y[0];
  }
  const std::vector<ContactRow> rows = ReadContactCsv(out);
  EXPECT_EQ(rows.size() + report.samples_filter_edge, raw.size());
  std::vector<Vec6> err_filtered, err_unfiltered_near_step;
  std::size_t i = 0;
  for (const ContactRow& r : rows) {
    // Stamped at an input time (the filtered time of a uniform window is its centre, to rounding).
    while (i < raw.size() && raw[i].first < r.t - 1e-9) ++i;
    ASSERT_LT(i, raw.size());
    ASSERT_NEAR(raw[i].first, r.t, 1e-9);
    ASSERT_TRUE(truth_filtered[i].allFinite());
    err_filtered.push_back(r.contact - truth_filtered[i]);
    if (std::abs(r.t - 5.0) < 0.02) err_unfiltered_near_step.push_back(r.contact - ContactWrench(r.t, 5.0));
  }
  const Vec6 noise = Sigma(0.05, 0.0025) * std::sqrt(h2);
  const Vec6 rms = Rms(err_filtered);
  PrintRatio("filtered, vs filtered truth, sigma = filtered noise", rms, noise);
  std::printf("[ measured ] filter length %d, cutoff %.2f Hz, noise gain ||h|| = %.3f\n", report.filter_length,
              report.filter_cutoff_hz, std::sqrt(h2));
  for (int c = 0; c < 6; ++c) {
    EXPECT_LT(rms[c], 1.25 * noise[c]) << "channel " << c;
    EXPECT_GT(rms[c], 0.8 * noise[c]) << "channel " << c;
  }
  // The filter smears the step: against the unfiltered contact the error near the step is large,
  // which shows the comparison above is against the right (filtered, time-aligned) signal.
  EXPECT_GT(Rms(err_unfiltered_near_step)[2], 20.0 * noise[2]);
}

// Joint-space logs through the robot's kinematics: logged dq, ddq (no filter) and positions only (filtered).
TEST(Compensation, JointSpaceLogsOfAUr5e) {
  const RobotModel model = RobotPreset("ur5e");
  const Robot robot(model);
  std::mt19937_64 rng(9);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const double sf = 0.05, st = 0.0025;
  test::JointLogOptions a;
  a.duration_s = 20.0;
  a.rate_hz = 500.0;
  a.write_dq = a.write_ddq = true;
  a.sigma_force = sf;
  a.sigma_torque = st;
  a.seed = 41;
  const std::string free_log = TestTmpPath("ur5e_free.csv");
  test::WriteJointLog(free_log, robot, payload, test::JointTrajectory(6, 41), a);
  LogEstimationOptions eo;
  eo.robot = model;
  const std::string payload_json = TestTmpPath("ur5e_estimate.json");
  WriteResultJson(payload_json, EstimateFromLog(free_log, eo));

  for (const bool derivatives : {true, false}) {
    test::JointLogOptions b = a;
    b.duration_s = 10.0;
    b.seed = 42;
    b.write_dq = b.write_ddq = derivatives;
    const std::string base = TestTmpPath("ur5e_base.csv"), contact_log = TestTmpPath("ur5e_contact.csv");
    test::WriteJointLog(base, robot, payload, test::JointTrajectory(6, 43), b);
    AddContact(base, contact_log, [](double t) { return ContactWrench(t, 1e9); }, 6);  // smooth only
    LogCompensationOptions co;
    co.robot = model;
    const std::string out = TestTmpPath("ur5e_out.csv");
    const LogCompensationReport report = CompensateLog(contact_log, payload_json, co, out);
    EXPECT_EQ(report.filtered, !derivatives);
    std::vector<Vec6> err;
    for (const ContactRow& r : ReadContactCsv(out)) err.push_back(r.contact - ContactWrench(r.t, 1e9));
    const Vec6 rms = Rms(err);
    if (derivatives) {
      EXPECT_EQ(report.rows_written, report.rows_read);
      PrintRatio("ur5e, dq and ddq logged", rms, Sigma(sf, st));
      for (int c = 0; c < 6; ++c) {
        EXPECT_LT(rms[c], 1.2 * Sigma(sf, st)[c]) << "channel " << c;
        EXPECT_GT(rms[c], 0.9 * Sigma(sf, st)[c]) << "channel " << c;
      }
    } else {
      // Filtered at the default 10 Hz: the noise drops, the smooth contact (≤ 0.35 Hz) passes; the
      // kinematics' nonlinearity (joint_conditioner.hpp) may add a little. Bound: the sensor's noise.
      PrintRatio("ur5e, positions only (filtered)", rms, Sigma(sf, st));
      for (int c = 0; c < 6; ++c) EXPECT_LT(rms[c], Sigma(sf, st)[c]) << "channel " << c;
    }
  }
}

// The std columns against the actual spread of the error over independent estimates, with the
// wrench noise removed from the compensated log (so the error is the parameter error alone).
TEST(Compensation, StdColumnsMatchTheSpreadOfTheErrorOverIndependentEstimates) {
  std::mt19937_64 rng(123);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SyntheticLogOptions b;
  b.duration_s = 4.0;
  b.rate_hz = 250.0;
  b.motion.seed = 52;
  b.sigma_force = b.sigma_torque = b.sigma_accel = b.sigma_gyro = b.sigma_angular_accel = 0.0;
  const std::string base = TestTmpPath("z_base.csv"), contact_log = TestTmpPath("z_contact.csv");
  WriteSyntheticLog(base, payload, b);
  AddContact(base, contact_log, [](double t) { return ContactWrench(t, 2.0); });

  constexpr int kTrials = 40;
  double z2 = 0.0;
  std::size_t n = 0, inside = 0;
  for (int k = 0; k < kTrials; ++k) {
    SyntheticLogOptions a;
    a.duration_s = 4.0;
    a.rate_hz = 250.0;
    a.motion.seed = 51;
    a.noise_seed = 1000 + static_cast<std::uint64_t>(k);
    a.sigma_accel = a.sigma_gyro = a.sigma_angular_accel = 0.0;
    const std::string free_log = TestTmpPath("z_free.csv");
    WriteSyntheticLog(free_log, payload, a);
    const std::string payload_json = TestTmpPath("z_estimate.json");
    WriteResultJson(payload_json, EstimateFromLog(free_log, LogEstimationOptions{}));
    const std::string out = TestTmpPath("z_out.csv");
    CompensateLog(contact_log, payload_json, LogCompensationOptions{}, out);
    const std::vector<ContactRow> rows = ReadContactCsv(out);
    for (std::size_t i = 0; i < rows.size(); i += 50) {  // 20 times per trial
      const Vec6 e = rows[i].contact - ContactWrench(rows[i].t, 2.0);
      for (int c = 0; c < 6; ++c) {
        ASSERT_GT(rows[i].std[c], 0.0);
        const double z = e[c] / rows[i].std[c];
        z2 += z * z;
        inside += std::abs(z) <= 2.0;
        ++n;
      }
    }
  }
  const double mean_z2 = z2 / static_cast<double>(n);
  const double coverage = static_cast<double>(inside) / static_cast<double>(n);
  std::printf("[ measured ] %d estimates, %zu z-scores: mean z^2 = %.3f, coverage at +-2 std = %.3f\n", kTrials, n,
              mean_z2, coverage);
  // 40 independent estimates: the mean of z² has a relative spread of about sqrt(2/40) ≈ 0.22 when
  // the times within a trial are fully correlated; ±2 std covers 95.4 % of a Gaussian.
  EXPECT_GT(mean_z2, 0.55);
  EXPECT_LT(mean_z2, 1.6);
  EXPECT_GT(coverage, 0.88);
  EXPECT_LT(coverage, 0.995);
}

// The per-sample path against heft's forward model (Newton–Euler, rigid_payload.hpp) and the std
// against a Monte Carlo over parameters drawn from the covariance.
TEST(PayloadCompensator, RecoversContactAndItsStdOnSingleSamples) {
  std::mt19937_64 rng(3);
  const RigidPayload payload = test::RandomPayload(rng);
  CompensationPayload p;
  p.phi = test::ParametersOf(payload);
  Vec6 bias;
  bias << 0.5, -0.3, 0.2, 0.01, -0.02, 0.03;
  p.bias = bias;
  Eigen::Matrix<double, 16, 16> A = Eigen::Matrix<double, 16, 16>::Random() * 0.01;
  p.covariance = A * A.transpose() + 1e-6 * Eigen::Matrix<double, 16, 16>::Identity();
  p.estimate_wrench_sign = -1.0;
  for (const double sign : {1.0, -1.0}) {
    const PayloadCompensator comp(p, {sign, true});
    EXPECT_TRUE(comp.std_includes_bias());
    for (int k = 0; k < 50; ++k) {
      const SensorMotion m = test::RandomMotion(rng);
      const Vec6 contact = test::RandomWrench(rng) * 0.1;
      const Vec6 reading = sign * PayloadWrench(payload, m) + bias + contact;
      Vec6 out;
      comp.Compensate(reading, RigidRegressor(m), out);
      EXPECT_LT((out - contact).cwiseAbs().maxCoeff(), 1e-10);
    }
    // Monte Carlo: draw [φ; b_heft] ~ N(θ, Σ); the raw prediction is sign·Y·φ + sign_est·b_heft.
    const SensorMotion m = test::RandomMotion(rng);
    const Regressor10 Y = RigidRegressor(m);
    Vec6 std;
    comp.StandardDeviation(Y, std);
    const Eigen::Matrix<double, 16, 16> L = p.covariance.llt().matrixL();
    std::normal_distribution<double> normal;
    constexpr int kDraws = 40000;
    Vec6 sum = Vec6::Zero(), sum2 = Vec6::Zero();
    for (int d = 0; d < kDraws; ++d) {
      Eigen::Matrix<double, 16, 1> z;
      for (int i = 0; i < 16; ++i) z[i] = normal(rng);
      const Eigen::Matrix<double, 16, 1> dtheta = L * z;
      const Vec6 pred = sign * (Y * dtheta.head<10>()) + p.estimate_wrench_sign * dtheta.tail<6>();
      sum += pred;
      sum2 += pred.cwiseAbs2();
    }
    const Vec6 mc = (sum2 / kDraws - (sum / kDraws).cwiseAbs2()).cwiseSqrt();
    // 40000 draws: the sample std is within ~0.4 % (1σ) of the true one; allow 2 %.
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(std[c] / mc[c], 1.0, 0.02) << "sign " << sign << " channel " << c;
  }
  // Without the bias subtracted only the φ block enters, and a payload without covariance has std 0.
  const PayloadCompensator no_bias(p, {1.0, false});
  EXPECT_FALSE(no_bias.std_includes_bias());
  CompensationPayload bare = p;
  bare.covariance.resize(0, 0);
  const PayloadCompensator no_cov(bare, {1.0, false});
  EXPECT_FALSE(no_cov.has_std());
  Vec6 s;
  no_cov.StandardDeviation(RigidRegressor(test::RandomMotion(rng)), s);
  EXPECT_EQ(s, Vec6::Zero());
  bare.bias.reset();
  EXPECT_THROW(PayloadCompensator(bare, {1.0, true}), std::invalid_argument);
  EXPECT_THROW(PayloadCompensator(p, {0.5, false}), std::invalid_argument);
}

TEST(Compensation, PayloadJsonWithoutCovarianceIsAccepted) {
  std::mt19937_64 rng(8);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const std::string path = TestTmpPath("payload.json");
  std::ofstream(path) << PayloadToJson(payload, "truth");
  const CompensationPayload p = LoadCompensationPayload(path);
  EXPECT_LT((p.phi.vector() - test::ParametersOf(payload).vector()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(p.bias.has_value());
  EXPECT_EQ(p.covariance.size(), 0);
  // The truth compensates a noise-free log exactly, and the output has no std columns.
  SyntheticLogOptions o;
  o.duration_s = 2.0;
  o.rate_hz = 200.0;
  o.sigma_force = o.sigma_torque = o.sigma_accel = o.sigma_gyro = o.sigma_angular_accel = 0.0;
  const std::string base = TestTmpPath("truth_base.csv"), contact_log = TestTmpPath("truth_contact.csv");
  WriteSyntheticLog(base, payload, o);
  AddContact(base, contact_log, [](double t) { return ContactWrench(t, 1.0); });
  const std::string out = TestTmpPath("truth_out.csv");
  const LogCompensationReport report = CompensateLog(contact_log, path, LogCompensationOptions{}, out);
  EXPECT_FALSE(report.std_written);
  bool has_std = true;
  const std::vector<ContactRow> rows = ReadContactCsv(out, &has_std);
  EXPECT_FALSE(has_std);
  EXPECT_EQ(rows.size(), 401u);
  double worst = 0.0;
  for (const ContactRow& r : rows) worst = std::max(worst, (r.contact - ContactWrench(r.t, 1.0)).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-9);
  LogCompensationOptions with_bias;
  with_bias.subtract_bias = true;
  EXPECT_THROW(CompensateLog(contact_log, path, with_bias, out), std::invalid_argument);
}

std::string ErrorOfCompensation(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Compensation, BadInputNamesFileLineAndField) {
  std::mt19937_64 rng(4);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const std::string payload_json = TestTmpPath("bad_payload_ok.json");
  std::ofstream(payload_json) << PayloadToJson(payload);
  // A log with a malformed number on its 4th line (header = line 1), column fy.
  const std::string log = TestTmpPath("bad_rows.csv");
  {
    std::ofstream f(log);
    f << "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx,dwy,dwz\n";
    for (int i = 0; i < 6; ++i) {
      f << i * 0.01 << ",0," << (i == 2 ? "abc" : "0") << ",20,0,0,0,0,0,9.81,0,0,0,0,0,0\n";
    }
  }
  const std::string out = TestTmpPath("bad_out.csv");
  const LogCompensationReport r = CompensateLog(log, payload_json, LogCompensationOptions{}, out);
  EXPECT_EQ(r.rows_skipped, 1u);
  EXPECT_EQ(r.rows_written, 5u);
  ASSERT_EQ(r.row_errors.size(), 1u);
  EXPECT_NE(r.row_errors[0].find(log + ":4:3"), std::string::npos) << r.row_errors[0];
  EXPECT_NE(r.row_errors[0].find("fy"), std::string::npos) << r.row_errors[0];
  LogCompensationOptions strict;
  strict.strict = true;
  try {
    CompensateLog(log, payload_json, strict, out);
    ADD_FAILURE() << "strict mode accepted a bad row";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.field(), "fy");
  }
  // Payload files: the message names the file and the field.
  const std::string bad_cov = TestTmpPath("bad_cov.json");
  {
    std::ostringstream cov;
    cov << "[";
    for (int i = 0; i < 10; ++i) {
      cov << (i ? "," : "") << "[";
      for (int k = 0; k < 10; ++k) cov << (k ? "," : "") << (i == 2 && k == 3 ? "\"x\"" : (i == k ? "1" : "0"));
      cov << "]";
    }
    cov << "]";
    std::ofstream(bad_cov) << "{\"phi\": [1, 0, 0, 0.1, 0.02, 0, 0, 0.02, 0, 0.01], \"covariance\": " << cov.str()
                           << ", \"covariance_order\": [\"m\",\"mcx\",\"mcy\",\"mcz\",\"Ixx\",\"Ixy\",\"Ixz\","
                              "\"Iyy\",\"Iyz\",\"Izz\"]}";
  }
  const std::string cov_error = ErrorOfCompensation([&] { LoadCompensationPayload(bad_cov); });
  EXPECT_NE(cov_error.find(bad_cov + ": field 'covariance[2][3]'"), std::string::npos) << cov_error;
  const std::string bad_bias = TestTmpPath("bad_bias.json");
  std::ofstream(bad_bias) << "{\"phi\": [1, 0, 0, 0.1, 0.02, 0, 0, 0.02, 0, 0.01], \"bias\": {\"force\": [1, 2]}}";
  const std::string bias_error = ErrorOfCompensation([&] { LoadCompensationPayload(bad_bias); });
  EXPECT_NE(bias_error.find(bad_bias + ": field 'bias.force'"), std::string::npos) << bias_error;
  const std::string no_mass = TestTmpPath("no_mass.json");
  std::ofstream(no_mass) << "{\"com\": [0, 0, 0.1]}";
  const std::string mass_error = ErrorOfCompensation([&] { LoadCompensationPayload(no_mass); });
  EXPECT_NE(mass_error.find(no_mass + ": field 'mass'"), std::string::npos) << mass_error;
  // A joint-space log without a robot.
  const std::string joints = TestTmpPath("bad_joints.csv");
  std::ofstream(joints) << "t,fx,fy,fz,tx,ty,tz,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0,0,0,0,0,0,0\n";
  const std::string robot_error =
      ErrorOfCompensation([&] { CompensateLog(joints, payload_json, LogCompensationOptions{}, out); });
  EXPECT_NE(robot_error.find("--robot"), std::string::npos) << robot_error;
}

// A number beyond double's range (nlohmann::json's out_of_range 406, not a parse_error) is refused
// with the file named, not let through as another exception type (found by fuzz/fuzz_payload_json).
TEST(Compensation, NumberBeyondDoubleInThePayloadIsAnErrorNamingTheFile) {
  const std::string path = TestTmpPath("huge.json");
  std::ofstream(path) << R"({"phi": [1, 0, 0, 0, 1e-3, 0, 0, 1e-3, 0, 1e999]})";
  try {
    LoadCompensationPayload(path);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not valid JSON"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace heft
