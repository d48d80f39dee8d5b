// EstimationSession: the estimation chain fed one sample at a time, its results mid-stream, and its
// checkpoints: a run saved after k samples and resumed in a fresh session must end bit for bit where
// the uninterrupted run ends, for every method, with and without bias, filter and change detection.
#include "heft/pipeline/estimation_session.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/robot/robot_model.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string TmpPath(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

struct Log {
  std::vector<LogSample> samples;
  StreamLayout layout;
  StreamCounts counts;
};

Log ReadText(const std::string& path, int joints = 0) {
  LogReaderOptions o;
  o.joint_count = joints;
  LogReader reader(path, o);
  Log log;
  log.layout = StreamLayout::Of(reader);
  LogSample s;
  while (reader.Next(s)) log.samples.push_back(s);
  log.counts.rows_read = reader.rows_read();
  return log;
}

std::string SensorLog(const std::string& name, bool imu_style, double duration_s = 4.0) {
  std::mt19937_64 rng(11);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions o;
  o.duration_s = duration_s;
  o.imu_style = imu_style;
  o.bias << 0.3, -0.2, 0.1, 0.01, -0.02, 0.005;
  const std::string path = TmpPath(name);
  WriteSyntheticLog(path, payload, o);
  return path;
}

/// Everything the result reports that a resumed run must reproduce exactly.
void ExpectSameResult(const EstimationResult& a, const EstimationResult& b) {
  EXPECT_EQ(a.phi.vector(), b.phi.vector());
  EXPECT_EQ(a.consistent_phi.vector(), b.consistent_phi.vector());
  ASSERT_EQ(a.covariance.rows(), b.covariance.rows());
  EXPECT_TRUE(a.covariance == b.covariance);
  EXPECT_EQ(a.bias.has_value(), b.bias.has_value());
  if (a.bias && b.bias) EXPECT_EQ(*a.bias, *b.bias);
  EXPECT_EQ(a.residual_rms, b.residual_rms);
  EXPECT_EQ(a.samples_used, b.samples_used);
  EXPECT_EQ(a.samples_rejected, b.samples_rejected);
  EXPECT_EQ(a.samples_filter_edge, b.samples_filter_edge);
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.sample_rate_hz, b.sample_rate_hz);
  EXPECT_EQ(a.excitation.condition_number, b.excitation.condition_number);
  EXPECT_EQ(a.change_detection.changes.size(), b.change_detection.changes.size());
  EXPECT_EQ(a.change_detection.max_statistic, b.change_detection.max_statistic);
}

std::string FirstDifference(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) return "first difference at byte " + std::to_string(i) + " of " + std::to_string(a.size());
  }
  return "";
}

/// Runs the whole log; and again with a save after k samples, restored into a fresh session (through
/// a checkpoint file) that takes the rest.
void CheckResume(const Log& log, const LogEstimationOptions& options, const std::vector<std::size_t>& ks,
                 const std::string& name) {
  EstimationSession whole(options, log.layout, "whole");
  for (const LogSample& s : log.samples) whole.Push(s);
  const EstimationResult expected = whole.Result(log.counts);
  for (std::size_t k : ks) {
    SCOPED_TRACE("saved after " + std::to_string(k) + " samples");
    ASSERT_LT(k, log.samples.size());
    const std::string path = TmpPath(name + "_" + std::to_string(k) + ".ckpt");
    {
      EstimationSession first(options, log.layout, "first");
      for (std::size_t i = 0; i < k; ++i) first.Push(log.samples[i]);
      StateWriter w;
      first.SaveState(w);
      WriteCheckpointFile(path, first.Fingerprint(), w.bytes());
    }
    EstimationSession resumed(options, log.layout, "resumed");
    const std::vector<std::uint8_t> payload = ReadCheckpointFile(path, resumed.Fingerprint());
    StateReader r(payload, path);
    resumed.LoadState(r);
    r.ExpectEnd();
    EXPECT_EQ(resumed.samples_pushed(), k);
    for (std::size_t i = k; i < log.samples.size(); ++i) resumed.Push(log.samples[i]);
    ExpectSameResult(expected, resumed.Result(log.counts));
    // And the saved states agree byte for byte at the end.
    StateWriter a, b;
    whole.SaveState(a);
    resumed.SaveState(b);
    EXPECT_TRUE(a.bytes() == b.bytes()) << FirstDifference(a.bytes(), b.bytes());
    std::remove(path.c_str());
  }
}

TEST(EstimationSession, SampleBySampleEqualsEstimateFromLog) {
  const std::string path = SensorLog("log.csv", false);
  const Log log = ReadText(path);
  for (EstimationMethod method : {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kKf}) {
    LogEstimationOptions o;
    o.method = method;
    o.bias = true;
    EstimationSession session(o, log.layout, path);
    for (std::size_t i = 0; i < log.samples.size(); ++i) {
      session.Push(log.samples[i]);
      if (i == 100 || i == 2000) (void)session.Result(log.counts);  // a result mid-stream changes nothing
    }
    const EstimationResult from_file = EstimateFromLog(path, o);
    ExpectSameResult(from_file, session.Result(log.counts));
  }
}

TEST(EstimationSession, ResultBeforeTheEstimatorStartsUsesTheHeldSamples) {
  const Log log = ReadText(SensorLog("log.csv", false));
  LogEstimationOptions o;
  EstimationSession session(o, log.layout, "stream");
  for (std::size_t i = 0; i < 100; ++i) session.Push(log.samples[i]);
  ASSERT_FALSE(session.started());
  const EstimationResult r = session.Result(log.counts);
  EXPECT_EQ(r.samples_used, 100u);
  EXPECT_FALSE(session.started());
  EXPECT_EQ(session.samples_pushed(), 100u);
}

TEST(EstimationSession, ResumeIsBitIdenticalForEveryMethod) {
  const Log log = ReadText(SensorLog("log.csv", false));
  const std::vector<std::size_t> ks = {0, 10, EstimationSession::kRateSamples, 1234, log.samples.size() - 1};
  for (EstimationMethod method :
       {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kRtls, EstimationMethod::kKf}) {
    for (bool bias : {false, true}) {
      SCOPED_TRACE(std::string(ToString(method)) + (bias ? " with bias" : ""));
      LogEstimationOptions o;
      o.method = method;
      o.bias = bias;
      o.forgetting = method == EstimationMethod::kRls ? 0.9995 : 1.0;
      o.sigma_specific_force = method == EstimationMethod::kRtls ? 0.025 : 0.0;
      o.process_noise.mass = method == EstimationMethod::kKf ? 1e-4 : 0.0;
      CheckResume(log, o, ks, std::string(ToString(method)) + (bias ? "_b" : ""));
    }
  }
}

TEST(EstimationSession, ResumeIsBitIdenticalWithTheOffsetDriftModel) {
  const Log log = ReadText(SensorLog("log.csv", false));
  LogEstimationOptions o;
  o.bias = o.bias_drift = true;
  CheckResume(log, o, {0, EstimationSession::kRateSamples, 1234, log.samples.size() - 1}, "drift");
  EstimationSession session(o, log.layout, "stream");
  for (const LogSample& s : log.samples) session.Push(s);
  const EstimationResult r = session.Result(log.counts);
  ASSERT_TRUE(r.bias_drift.has_value());
  EXPECT_NE(session.Fingerprint().find("bias_drift=1"), std::string::npos);
}

TEST(EstimationSession, ResumeIsBitIdenticalThroughTheFilterAndAGap) {
  // An IMU-style log (no dw*): α comes from the filtered gyro; a gap restarts the filter.
  Log log = ReadText(SensorLog("imu.csv", true));
  for (std::size_t i = 2000; i < log.samples.size(); ++i) log.samples[i].t += 0.5;  // a gap at 2 s
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  CheckResume(log, o, {5, 300, 1999, 2000, 2003, 2030}, "imu");
}

/// Two payloads one after the other (the second 0.8 kg heavier), 6 s each, sensor-frame with dw*.
Log TwoPayloadLog() {
  std::mt19937_64 rng(5);
  const RigidPayload a = test::RandomPayload(rng);
  RigidPayload b = a;
  b.mass += 0.8;
  SyntheticLogOptions so;
  so.duration_s = 6.0;
  const std::string pa = TmpPath("a.csv"), pb = TmpPath("b.csv");
  WriteSyntheticLog(pa, a, so);
  so.noise_seed = 8;
  WriteSyntheticLog(pb, b, so);
  Log log = ReadText(pa);
  const Log second = ReadText(pb);
  const double t_end = log.samples.back().t;
  for (LogSample s : second.samples) {
    s.t += t_end + 0.001;
    log.samples.push_back(s);
  }
  return log;
}

TEST(EstimationSession, ResumeIsBitIdenticalWithChangeDetectionAcrossAPayloadChange) {
  // Two payloads one after the other: the detector alarms and classifies in the second half.
  const Log log = TwoPayloadLog();
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  o.detect_changes = true;
  {
    EstimationSession whole(o, log.layout, "whole");
    for (const LogSample& s : log.samples) whole.Push(s);
    const EstimationResult r = whole.Result(log.counts);
    ASSERT_GE(r.change_detection.changes.size(), 1u) << "the test needs a detected change";
  }
  const std::size_t n = log.samples.size();
  CheckResume(log, o, {n / 2 - 10, n / 2 + 50, n / 2 + 400, n - 100}, "change");
}

TEST(EstimationSession, RestartOnChangeGivesWhatTheSecondPassOverTheFileGives) {
  // heft live (restart_on_change) against heft estimate (EstimateFromLog reads the file again from
  // the last change): the same estimate, bit for bit, for every method.
  const Log log = TwoPayloadLog();
  const std::string path = TmpPath("two.csv");
  {
    LogWriter w(path);
    for (const LogSample& s : log.samples) w.Write(s.t, s.wrench, s.specific_force_S, Vec3::Zero(), s.w_WS_S, s.alpha_WS_S);
    w.Close();
  }
  for (const auto method : {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kRtls,
                            EstimationMethod::kKf}) {
    SCOPED_TRACE(ToString(method));
    LogEstimationOptions o;
    o.method = method;
    o.detect_changes = true;
    const EstimationResult file = EstimateFromLog(path, o);
    ASSERT_EQ(file.change_detection.changes.size(), 1u);
    o.restart_on_change = true;
    EstimationSession live(o, log.layout, "live");
    for (const LogSample& s : log.samples) live.Push(s);
    const EstimationResult r = live.Result(log.counts);
    ASSERT_EQ(r.change_detection.changes.size(), 1u);
    EXPECT_EQ(r.change_detection.estimate_from_t, file.change_detection.estimate_from_t);
    EXPECT_EQ(r.samples_used, file.samples_used);
    EXPECT_EQ(r.phi.vector(), file.phi.vector());
    EXPECT_TRUE(r.covariance == file.covariance);
    for (const std::string& w : r.warnings) EXPECT_EQ(w.find("payload change(s) detected"), std::string::npos) << w;
    // Without the restart the session's estimate is the blend, and says so.
    o.restart_on_change = false;
    EstimationSession blend(o, log.layout, "blend");
    for (const LogSample& s : log.samples) blend.Push(s);
    const EstimationResult rb = blend.Result(log.counts);
    EXPECT_GT(std::abs(rb.phi.mass() - file.phi.mass()), 0.1);
  }
}

TEST(EstimationSession, ResumeIsBitIdenticalWithRestartOnChange) {
  const Log log = TwoPayloadLog();
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  o.detect_changes = true;
  o.restart_on_change = true;
  const std::size_t n = log.samples.size();
  CheckResume(log, o, {n / 2 - 10, n / 2 + 50, n / 2 + 400, n - 100}, "restart");
}

TEST(EstimationSession, ResumeIsBitIdenticalOnAJointSpaceLog) {
  const RobotModel model = RobotPreset("ur5e");
  const Robot robot(model);
  std::mt19937_64 rng(3);
  const RigidPayload payload = test::GripperClassPayload(rng);
  test::JointLogOptions jo;
  jo.duration_s = 3.0;
  jo.sigma_force = 0.05;
  jo.sigma_torque = 0.0025;
  const std::string path = TmpPath("joint.csv");
  test::WriteJointLog(path, robot, payload, test::JointTrajectory(model.dof(), 4), jo);  // q only: filtered
  const Log log = ReadText(path, model.dof());
  LogEstimationOptions o;
  o.robot = model;
  o.method = EstimationMethod::kKf;
  CheckResume(log, o, {3, 700, 2500}, "joint");
}

TEST(EstimationSession, FingerprintSeparatesOptionsAndLayouts) {
  StreamLayout layout;
  layout.has_angular_acceleration = true;
  LogEstimationOptions a;
  LogEstimationOptions b = a;
  b.method = EstimationMethod::kRls;
  LogEstimationOptions c = a;
  c.channel_sigma[2] *= 1.0000001;
  LogEstimationOptions d = a;
  d.bias = true;
  const std::string fa = EstimationSession(a, layout, "s").Fingerprint();
  EXPECT_EQ(fa, EstimationSession(a, layout, "other name").Fingerprint());
  EXPECT_NE(fa, EstimationSession(b, layout, "s").Fingerprint());
  EXPECT_NE(fa, EstimationSession(c, layout, "s").Fingerprint());
  EXPECT_NE(fa, EstimationSession(d, layout, "s").Fingerprint());
  StreamLayout imu = layout;
  imu.has_angular_acceleration = false;
  EXPECT_NE(fa, EstimationSession(a, imu, "s").Fingerprint());
}

// The robot is checked by its geometry, not its name: a model of the same name with the sensor moved
// 5 cm and turned 90 degrees (or any joint, inertial or gravity changed) is another robot, and its
// checkpoint is refused instead of resumed (resumed, it reported 0.36 kg for a 0.69 kg payload).
TEST(EstimationSession, FingerprintHoldsTheRobotsGeometryNotOnlyItsName) {
  StreamLayout layout;
  layout.joint_count = 6;
  LogEstimationOptions a;
  a.robot = RobotPreset("ur5e");
  const std::string fa = EstimationSession(a, layout, "s").Fingerprint();
  LogEstimationOptions same = a;
  same.robot->source = "a copy read from elsewhere";
  EXPECT_EQ(fa, EstimationSession(same, layout, "s").Fingerprint());

  std::vector<std::pair<std::string, LogEstimationOptions>> others;
  const auto variant = [&](const std::string& what, const std::function<void(RobotModel&)>& change) {
    LogEstimationOptions o = a;
    change(*o.robot);
    ASSERT_EQ(o.robot->name, a.robot->name);
    others.emplace_back(what, o);
  };
  variant("sensor moved 5 cm and turned 90 deg", [](RobotModel& m) {
    m.X_NS.translation() += Vec3(0.0, 0.0, 0.05);
    m.X_NS.linear() = m.X_NS.linear() * Eigen::AngleAxisd(0.5 * 3.14159265358979323846, Vec3::UnitZ()).toRotationMatrix();
  });
  variant("sensor moved 1 nm", [](RobotModel& m) { m.X_NS.translation().x() += 1e-9; });
  variant("a DH length", [](RobotModel& m) { m.links[2].a += 1e-6; });
  variant("a DH twist", [](RobotModel& m) { m.links[3].alpha += 1e-6; });
  variant("a joint offset", [](RobotModel& m) { m.links[0].d += 1e-6; });
  variant("a theta offset", [](RobotModel& m) { m.links[4].theta_offset += 1e-6; });
  variant("a link mass", [](RobotModel& m) { m.links[1].mass += 0.1; });
  variant("a link inertia", [](RobotModel& m) { m.links[1].inertia_com(0, 0) += 1e-4; });
  variant("a joint type", [](RobotModel& m) { m.links[5].type = JointType::kPrismatic; });
  variant("the convention", [](RobotModel& m) { m.convention = DhConvention::kModified; });
  variant("gravity", [](RobotModel& m) { m.gravity_B = Vec3(0.0, -9.81, 0.0); });
  for (const auto& [what, o] : others) {
    EXPECT_NE(fa, EstimationSession(o, layout, "s").Fingerprint()) << what;
  }

  // A checkpoint of the original robot is refused by a session of the moved-sensor robot.
  const std::string path = TmpPath("robot.ckpt");
  EstimationSession first(a, layout, "first");
  StateWriter w;
  first.SaveState(w);
  WriteCheckpointFile(path, first.Fingerprint(), w.bytes());
  EstimationSession moved(others.front().second, layout, "moved");
  try {
    (void)ReadCheckpointFile(path, moved.Fingerprint());
    ADD_FAILURE() << "a checkpoint of another robot geometry was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_EQ(e.failure(), CheckpointFailure::kFingerprint) << e.what();
  }
  std::remove(path.c_str());
}

TEST(EstimationSession, ARestoredStateFromOtherOptionsIsRefused) {
  const Log log = ReadText(SensorLog("log.csv", false));
  LogEstimationOptions rls;
  rls.method = EstimationMethod::kRls;
  EstimationSession first(rls, log.layout, "first");
  for (std::size_t i = 0; i < 1000; ++i) first.Push(log.samples[i]);
  const std::string path = TmpPath("x.ckpt");
  StateWriter w;
  first.SaveState(w);
  WriteCheckpointFile(path, first.Fingerprint(), w.bytes());
  LogEstimationOptions biased = rls;
  biased.bias = true;
  EstimationSession other(biased, log.layout, "other");
  EXPECT_THROW((void)ReadCheckpointFile(path, other.Fingerprint()), CheckpointError);
  // Even past the fingerprint, a state of another shape is refused rather than misread.
  StateReader r(w.bytes(), "state");
  EXPECT_THROW(other.LoadState(r), CheckpointError);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace heft
