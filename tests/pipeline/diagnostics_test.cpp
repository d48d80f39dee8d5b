// The diagnostics an estimate ends with (heft/estimation/diagnostics.hpp, docs/diagnostics.md):
// each code fires on a log with its fault, and none fires on clean simulated logs (the 20 workshop
// tools × nadeau-low/moderate/high × Fourier and stop-and-go motion × sensor-frame and joint-space
// logs, estimated with heft estimate's defaults).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string PerTestPath(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

std::string Describe(const EstimationResult& r) {
  std::string s;
  for (const Diagnostic& d : r.diagnostics) {
    s += "[" + std::string(ToString(d.severity)) + " " + d.code + ": " + d.message + " | remedy: " + d.remedy + "] ";
  }
  return s.empty() ? "(no diagnostics)" : s;
}

const Diagnostic* FindDiagnostic(const EstimationResult& r, std::string_view code) {
  for (const Diagnostic& d : r.diagnostics) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

bool Names(const Diagnostic& d, const std::string& channel) {
  return std::find(d.channels.begin(), d.channels.end(), channel) != d.channels.end();
}

/// A log as text rows, to change before estimating.
struct CsvDiagnostics {
  std::string header;
  std::vector<std::vector<double>> rows;
};

CsvDiagnostics ReadCsvDiagnostics(const std::string& path) {
  CsvDiagnostics csv;
  std::ifstream in(path);
  std::getline(in, csv.header);
  for (std::string line; std::getline(in, line);) {
    std::vector<double> row;
    std::stringstream rs(line);
    for (std::string field; std::getline(rs, field, ',');) row.push_back(std::stod(field));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

std::string WriteCsvDiagnostics(const CsvDiagnostics& csv, const std::string& name) {
  const std::string path = PerTestPath(name);
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "%s\n", csv.header.c_str());
  for (const auto& row : csv.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) std::fprintf(f, "%s%.17g", i ? "," : "", row[i]);
    std::fprintf(f, "\n");
  }
  std::fclose(f);
  return path;
}

// Every log this file writes has t, fx, fy, fz, tx, ty, tz as its first seven columns.
constexpr int kWrench = 1;

Pose Grasp() {
  Pose X_SG = Pose::Identity();
  X_SG.translation() = Vec3(0.0, 0.0, 0.15);
  return X_SG;
}

enum class Motion { kFourier, kStopAndGo };

/// `heft simulate --robot ur5e --payload TOOL --grasp 0,0,0.15 --sensor SENSOR --trajectory
/// fourier|stop-and-go` for `duration` s at `rate` Hz.
std::string Simulate(const std::string& tool, const FtSensorSpec& sensor, Motion motion, LogFrame frame,
                     std::uint64_t seed, double duration, const std::string& name, double rate = 1000.0) {
  const RobotModel robot = RobotPreset("ur5e");
  SimulationOptions o;
  o.duration_s = duration;
  o.rate_hz = rate;
  o.sensor = sensor;
  o.seed = seed;
  o.frame = frame;
  const std::string path = PerTestPath(name);
  const RigidPayload payload = MountedPayload(FindWorkshopTool(tool), Grasp());
  if (motion == Motion::kFourier) {
    FourierSpec spec;
    spec.dof = robot.dof();
    spec.harmonics = 5;
    spec.period = duration;
    spec.periods = 1;
    JointVector q0 = JointVector::Zero(robot.dof());
    for (int j = 0; j < robot.dof(); ++j) {
      const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) q0[j] = 0.5 * (l.q_min + l.q_max);
    }
    FourierTrajectory t = FourierTrajectory::Random(spec, q0, seed);
    ScaleToLimits(t, robot, 0.9);
    SimulateToLog(robot, payload, t, o, path);
  } else {
    StopAndGoOptions so;
    so.dwell = 0.5;
    SimulateToLog(robot, payload, StopAndGoTrajectory::Random(robot, 5, seed, so), o, path);
  }
  return path;
}

/// heft estimate's defaults (the automatic cutoff where it applies), with the robot for joint logs.
LogEstimationOptions EstimateOptions(LogFrame frame) {
  LogEstimationOptions o;
  o.auto_cutoff_by_default = true;
  if (frame == LogFrame::kJoint) o.robot = RobotPreset("ur5e");
  return o;
}

/// The hammer moved for 10 s at 1 kHz, sensor frame (heft's synthetic log, Nadeau et al.'s low noise).
std::string SyntheticHammer(const std::string& name, const SyntheticLogOptions& options = {}) {
  SyntheticLogOptions o = options;
  if (options.duration_s == SyntheticLogOptions{}.duration_s) o.duration_s = 10.0;
  const std::string path = PerTestPath(name);
  WriteSyntheticLog(path, MountedPayload(FindWorkshopTool("hammer")), o);
  return path;
}

bool AnyWarningOrError(const EstimationResult& r) { return AnyAtLeast(r.diagnostics, DiagnosticSeverity::kWarning); }

// --- no false alarm -------------------------------------------------------------------------------

// On 240 clean simulated logs no warning or error fires. 8 s logs at 1 kHz keep the
// sweep within CI's time (each log is simulated and estimated once; about a minute on one core).
TEST(Diagnostics, NoneFiresOnTwoHundredFortyCleanSimulatedLogs) {
  const auto start = std::chrono::steady_clock::now();
  int logs = 0, fired = 0;
  std::uint64_t seed = 1;
  for (const WorkshopTool& tool : WorkshopTools()) {
    for (const char* noise : {"nadeau-low", "nadeau-moderate", "nadeau-high"}) {
      for (const Motion motion : {Motion::kFourier, Motion::kStopAndGo}) {
        for (const LogFrame frame : {LogFrame::kSensor, LogFrame::kJoint}) {
          const std::string path = Simulate(tool.name, FtSensorPreset(noise), motion, frame, seed++, 8.0, "clean.csv");
          const EstimationResult r = EstimateFromLog(path, EstimateOptions(frame));
          ++logs;
          if (AnyWarningOrError(r)) {
            ++fired;
            ADD_FAILURE() << tool.name << " " << noise << (motion == Motion::kFourier ? " fourier" : " stop-and-go")
                          << (frame == LogFrame::kSensor ? " sensor-frame" : " joint-space") << ": " << Describe(r);
          }
        }
      }
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("  %d clean logs, %d with a warning or error diagnostic (%.1f s)\n", logs, fired, seconds);
  EXPECT_EQ(logs, 240);
}

// --- wrench_sign ----------------------------------------------------------------------------------

CsvDiagnostics Negated(const std::string& path) {
  CsvDiagnostics csv = ReadCsvDiagnostics(path);
  for (auto& row : csv.rows) {
    for (int c = kWrench; c < kWrench + 6; ++c) row[static_cast<std::size_t>(c)] = -row[static_cast<std::size_t>(c)];
  }
  return csv;
}

// A sensor-frame and a joint-space log with the wrench negated: an error naming
// --wrench-sign -1; with --wrench-sign -1 the same log raises none and gives the payload.
TEST(Diagnostics, WrenchSignFiresOnNegatedSensorFrameAndJointSpaceLogs) {
  const RigidPayload truth = MountedPayload(FindWorkshopTool("hammer"), Grasp());
  for (const LogFrame frame : {LogFrame::kSensor, LogFrame::kJoint}) {
    const std::string label = frame == LogFrame::kSensor ? "sensor-frame" : "joint-space";
    const std::string clean =
        Simulate("hammer", FtSensorPreset("nadeau-low"), Motion::kFourier, frame, 3, 10.0, "clean.csv");
    const std::string negated = WriteCsvDiagnostics(Negated(clean), "negated.csv");
    LogEstimationOptions o = EstimateOptions(frame);
    const EstimationResult r = EstimateFromLog(negated, o);
    const Diagnostic* d = FindDiagnostic(r, kDiagnosticWrenchSign);
    ASSERT_NE(d, nullptr) << label << ": " << Describe(r);
    EXPECT_EQ(d->severity, DiagnosticSeverity::kError);
    EXPECT_NE(d->remedy.find("--wrench-sign -1"), std::string::npos) << d->remedy;
    std::printf("  %s negated: reported mass %.4f kg (true %.4f): %s\n", label.c_str(), r.consistent_phi.mass(),
                truth.mass, d->message.c_str());
    o.wrench_sign = -1.0;
    const EstimationResult fixed = EstimateFromLog(negated, o);
    EXPECT_EQ(FindDiagnostic(fixed, kDiagnosticWrenchSign), nullptr) << Describe(fixed);
    EXPECT_FALSE(AnyWarningOrError(fixed)) << label << ": " << Describe(fixed);
    EXPECT_NEAR(fixed.consistent_phi.mass(), truth.mass, 0.01 * truth.mass) << label;
  }
}

// With --bias the negated log still fits a negative mass (the offsets cannot take gravity's pull,
// which turns with the sensor): the error fires there too.
TEST(Diagnostics, WrenchSignFiresWithOffsetsEstimated) {
  SyntheticLogOptions s;
  s.wrench_sign = -1.0;
  const std::string path = SyntheticHammer("negated.csv", s);
  LogEstimationOptions o;
  o.bias = true;
  const EstimationResult r = EstimateFromLog(path, o);
  const Diagnostic* d = FindDiagnostic(r, kDiagnosticWrenchSign);
  ASSERT_NE(d, nullptr) << Describe(r);
  EXPECT_NE(d->remedy.find("--wrench-sign -1"), std::string::npos);
  o.wrench_sign = -1.0;
  EXPECT_EQ(FindDiagnostic(EstimateFromLog(path, o), kDiagnosticWrenchSign), nullptr);
}

/// The log with the named columns negated.
CsvDiagnostics NegatedColumns(const std::string& path, const std::vector<std::string>& names) {
  CsvDiagnostics csv = ReadCsvDiagnostics(path);
  std::vector<std::size_t> columns;
  std::stringstream hs(csv.header);
  std::size_t i = 0;
  for (std::string name; std::getline(hs, name, ','); ++i) {
    if (std::find(names.begin(), names.end(), name) != names.end()) columns.push_back(i);
  }
  EXPECT_EQ(columns.size(), names.size()) << csv.header;
  for (auto& row : csv.rows) {
    for (const std::size_t c : columns) row[c] = -row[c];
  }
  return csv;
}

// Gravity's pull in the force opposite to the motion's: a sensor-frame log whose specific force
// (s = a − g) has the wrong sign, alone (the wrench right: the plain fit's mass is negative, and
// --wrench-sign -1 would be the wrong advice) and together with the wrench (the plain fit's mass is
// positive and far off, and without this check no wrench_sign fired); a joint-space log estimated
// with the robot model's gravity reversed (s = a + g). The error names the specific force, and
// --wrench-sign only where the wrench is wrong too; offset_missing (--bias) does not fire beside it.
// The clean logs (and the 240 above) raise none.
TEST(Diagnostics, WrenchSignFiresWhenGravityAndMotionDisagreeInSign) {
  const RigidPayload truth = MountedPayload(FindWorkshopTool("hammer"), Grasp());
  const std::vector<std::string> s_columns{"sx", "sy", "sz"};
  const std::vector<std::string> s_and_wrench{"sx", "sy", "sz", "fx", "fy", "fz", "tx", "ty", "tz"};
  for (const Motion motion : {Motion::kFourier, Motion::kStopAndGo}) {
    const std::string label = motion == Motion::kFourier ? "fourier" : "stop-and-go";
    const std::string clean = Simulate("hammer", FtSensorPreset("nadeau-low"), motion, LogFrame::kSensor, 3, 10.0, "clean.csv");
    const LogEstimationOptions o = EstimateOptions(LogFrame::kSensor);
    const EstimationResult r_clean = EstimateFromLog(clean, o);
    EXPECT_FALSE(AnyWarningOrError(r_clean)) << label << ": " << Describe(r_clean);
    struct Run {
      const char* what;
      const std::vector<std::string>* columns;
      double wrench_sign;
      const char* sign_remedy;  // nullptr: the remedy must not name --wrench-sign
    };
    const Run runs[] = {{"s negated", &s_columns, 1.0, nullptr},
                        {"s and wrench negated", &s_and_wrench, 1.0, "--wrench-sign -1"},
                        {"s negated, --wrench-sign -1", &s_columns, -1.0, "--wrench-sign 1"}};
    for (const Run& run : runs) {
      const std::string path = WriteCsvDiagnostics(NegatedColumns(clean, *run.columns), "flipped.csv");
      LogEstimationOptions oo = o;
      oo.wrench_sign = run.wrench_sign;
      const EstimationResult r = EstimateFromLog(path, oo);
      const Diagnostic* d = FindDiagnostic(r, kDiagnosticWrenchSign);
      ASSERT_NE(d, nullptr) << label << ", " << run.what << ": " << Describe(r);
      std::printf("  %s, %s: reported mass %.4f kg (true %.4f): %s | %s\n", label.c_str(), run.what,
                  r.consistent_phi.mass(), truth.mass, d->message.c_str(), d->remedy.c_str());
      EXPECT_EQ(d->severity, DiagnosticSeverity::kError);
      EXPECT_NE(d->message.find("opposite sign to the motion's"), std::string::npos) << d->message;
      EXPECT_NE(d->remedy.find("specific force"), std::string::npos) << d->remedy;
      if (run.sign_remedy) {
        EXPECT_NE(d->remedy.find(run.sign_remedy), std::string::npos) << d->remedy;
      } else {
        EXPECT_EQ(d->remedy.find("--wrench-sign"), std::string::npos) << d->remedy;
      }
      int sign_findings = 0;
      for (const Diagnostic& x : r.diagnostics) sign_findings += x.code == kDiagnosticWrenchSign;
      EXPECT_EQ(sign_findings, 1) << Describe(r);
      // Offsets take a few per cent of the large residual; --bias is not the remedy.
      EXPECT_EQ(FindDiagnostic(r, kDiagnosticOffsetMissing), nullptr) << Describe(r);
    }
  }
  // Joint space: the robot model's gravity reversed gives s = a + g, not −s: with this motion's
  // accelerations neither sign fits (the flipped fit leaves about as much residual as the plain
  // one), so the error comes from the negative mass and names --wrench-sign; following it leaves the
  // log loud (the fit does not explain the data), not quietly wrong.
  const std::string joint = Simulate("hammer", FtSensorPreset("nadeau-low"), Motion::kFourier, LogFrame::kJoint, 3, 10.0, "joint.csv");
  LogEstimationOptions oj = EstimateOptions(LogFrame::kJoint);
  oj.robot->gravity_B = -oj.robot->gravity_B;
  const EstimationResult r = EstimateFromLog(joint, oj);
  const Diagnostic* d = FindDiagnostic(r, kDiagnosticWrenchSign);
  ASSERT_NE(d, nullptr) << "joint-space, gravity reversed: " << Describe(r);
  std::printf("  joint-space, gravity reversed: reported mass %.4f kg: %s\n", r.consistent_phi.mass(), d->message.c_str());
  oj.wrench_sign = -1.0;
  const EstimationResult followed = EstimateFromLog(joint, oj);
  std::printf("  ... with --wrench-sign -1: reported mass %.4f kg: %s\n", followed.consistent_phi.mass(),
              Describe(followed).c_str());
  EXPECT_NE(FindDiagnostic(followed, kDiagnosticModelMisfit), nullptr) << Describe(followed);
  EXPECT_EQ(FindDiagnostic(followed, kDiagnosticOffsetMissing), nullptr) << Describe(followed);
}

// --- offset_missing -------------------------------------------------------------------------------

// Offsets of 2 N / 0.1 N·m estimated without --bias: the message names --bias; with
// --bias nothing fires and the offsets come back.
TEST(Diagnostics, OffsetMissingFiresWithoutBiasAndNotWithIt) {
  for (const LogFrame frame : {LogFrame::kSensor, LogFrame::kJoint}) {
    const std::string label = frame == LogFrame::kSensor ? "sensor-frame" : "joint-space";
    FtSensorSpec sensor = FtSensorPreset("nadeau-low");
    sensor.bias << 2.0, -2.0, 2.0, 0.1, -0.1, 0.1;
    const std::string path = Simulate("hammer", sensor, Motion::kFourier, frame, 5, 10.0, "offsets.csv");
    LogEstimationOptions o = EstimateOptions(frame);
    const EstimationResult r = EstimateFromLog(path, o);
    const Diagnostic* d = FindDiagnostic(r, kDiagnosticOffsetMissing);
    ASSERT_NE(d, nullptr) << label << ": " << Describe(r);
    EXPECT_EQ(d->severity, DiagnosticSeverity::kWarning);
    EXPECT_NE((d->message + d->remedy).find("--bias"), std::string::npos);
    EXPECT_NE(d->remedy.find("--bias"), std::string::npos) << d->remedy;
    std::printf("  %s: %s\n", label.c_str(), d->message.c_str());
    o.bias = true;
    const EstimationResult b = EstimateFromLog(path, o);
    EXPECT_FALSE(AnyWarningOrError(b)) << label << ": " << Describe(b);
    ASSERT_TRUE(b.bias.has_value());
    EXPECT_NEAR((*b.bias)[2], 2.0, 0.05) << label;
  }
}

// Small offsets, at the noise level, do not bias anything measurable: no warning.
TEST(Diagnostics, OffsetMissingStaysQuietForOffsetsAtTheNoiseLevel) {
  SyntheticLogOptions s;
  s.bias << 0.005, 0.0, -0.005, 0.0001, 0.0, 0.0;
  const EstimationResult r = EstimateFromLog(SyntheticHammer("small_offsets.csv", s), LogEstimationOptions{});
  EXPECT_EQ(FindDiagnostic(r, kDiagnosticOffsetMissing), nullptr) << Describe(r);
}

// --- model_misfit ---------------------------------------------------------------------------------

// A slow force the rigid model has no term for (a cable pulling 0.5 N on fy, 0.3 Hz): model_misfit
// names fy; the clean log raises nothing.
TEST(Diagnostics, ModelMisfitNamesTheChannelWithAnUnmodelledForce) {
  const std::string clean = SyntheticHammer("clean.csv");
  const EstimationResult c = EstimateFromLog(clean, LogEstimationOptions{});
  EXPECT_EQ(FindDiagnostic(c, kDiagnosticModelMisfit), nullptr) << Describe(c);
  CsvDiagnostics csv = ReadCsvDiagnostics(clean);
  for (auto& row : csv.rows) row[kWrench + 1] += 0.5 * std::sin(2.0 * M_PI * 0.3 * row[0]);
  const EstimationResult r = EstimateFromLog(WriteCsvDiagnostics(csv, "cable.csv"), LogEstimationOptions{});
  const Diagnostic* d = FindDiagnostic(r, kDiagnosticModelMisfit);
  ASSERT_NE(d, nullptr) << Describe(r);
  EXPECT_TRUE(Names(*d, "fy")) << d->message;
  EXPECT_FALSE(Names(*d, "fz")) << d->message;
  std::printf("  %s\n", d->message.c_str());
}

// --- stuck ----------------------------------------------------------------------------------------

/// 10 s at 1 kHz of the hammer held still (s = −g, no rotation), the wrench with Nadeau et al.'s
/// low noise and quantised to 0.1 N and 0.005 N·m, as a real sensor with coarse steps reads at rest.
CsvDiagnostics QuantisedAtRest() {
  const RigidPayload p = MountedPayload(FindWorkshopTool("hammer"), Grasp());
  const Vec3 s(0.0, 0.0, 9.81);
  const Vec3 force = p.mass * s;
  const Vec3 torque = p.mass * p.p_SoCm_S.cross(s);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal;
  CsvDiagnostics csv;
  csv.header = "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx,dwy,dwz";
  for (int k = 0; k < 10000; ++k) {
    std::vector<double> row = {k * 1e-3};
    for (int c = 0; c < 3; ++c) row.push_back(0.1 * std::round((force[c] + 0.05 * normal(rng)) / 0.1));
    for (int c = 0; c < 3; ++c) row.push_back(0.005 * std::round((torque[c] + 0.0025 * normal(rng)) / 0.005));
    for (int c = 0; c < 3; ++c) row.push_back(s[c]);
    for (int c = 0; c < 6; ++c) row.push_back(0.0);
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

// A 0.1 N-quantised sensor at rest raises no `stuck` (nor the former warning); the
// same sensor frozen for 2 s (its last reading repeated) does.
TEST(Diagnostics, QuantisedSensorAtRestIsNotStuckAndAFrozenOneIs) {
  CsvDiagnostics rest = QuantisedAtRest();
  const EstimationResult r = EstimateFromLog(WriteCsvDiagnostics(rest, "rest.csv"), LogEstimationOptions{});
  EXPECT_EQ(FindDiagnostic(r, kDiagnosticStuck), nullptr) << Describe(r);
  EXPECT_EQ(FindDiagnostic(r, kDiagnosticSaturation), nullptr) << Describe(r);
  for (const std::string& w : r.warnings) EXPECT_EQ(w.find("stuck"), std::string::npos) << w;
  for (std::size_t i = 4000; i < 6000; ++i) {
    for (int c = kWrench; c < kWrench + 6; ++c) rest.rows[i][static_cast<std::size_t>(c)] = rest.rows[3999][static_cast<std::size_t>(c)];
  }
  const EstimationResult f = EstimateFromLog(WriteCsvDiagnostics(rest, "frozen.csv"), LogEstimationOptions{});
  const Diagnostic* d = FindDiagnostic(f, kDiagnosticStuck);
  ASSERT_NE(d, nullptr) << Describe(f);
  EXPECT_TRUE(Names(*d, "fz")) << d->message;
  std::printf("  frozen: %s\n", d->message.c_str());
}

// The quantised sensor moving (stop-and-go: rests between moves): no stuck; frozen 1 s: stuck.
TEST(Diagnostics, QuantisedSensorInStopAndGoIsNotStuckAndAFrozenOneIs) {
  FtSensorSpec sensor = FtSensorPreset("nadeau-low");
  sensor.resolution << 0.1, 0.1, 0.1, 0.005, 0.005, 0.005;
  const std::string path = Simulate("hammer", sensor, Motion::kStopAndGo, LogFrame::kSensor, 9, 10.0, "quantised.csv");
  const EstimationResult r = EstimateFromLog(path, EstimateOptions(LogFrame::kSensor));
  EXPECT_EQ(FindDiagnostic(r, kDiagnosticStuck), nullptr) << Describe(r);
  EXPECT_FALSE(AnyWarningOrError(r)) << Describe(r);
  CsvDiagnostics csv = ReadCsvDiagnostics(path);
  for (std::size_t i = 3000; i < 4000; ++i) {
    for (int c = kWrench; c < kWrench + 6; ++c) csv.rows[i][static_cast<std::size_t>(c)] = csv.rows[2999][static_cast<std::size_t>(c)];
  }
  const EstimationResult f =
      EstimateFromLog(WriteCsvDiagnostics(csv, "frozen.csv"), EstimateOptions(LogFrame::kSensor));
  const Diagnostic* d = FindDiagnostic(f, kDiagnosticStuck);
  ASSERT_NE(d, nullptr) << Describe(f);
  EXPECT_EQ(d->channels.size(), 6u) << d->message;
}

// --- saturation -----------------------------------------------------------------------------------

// A sensor whose fz range the payload's swing exceeds: the simulator clips fz at the range, and
// `saturation` names fz (not `stuck`); the same log with an unlimited range raises nothing.
TEST(Diagnostics, SaturationNamesTheClippedChannel) {
  FtSensorSpec sensor = FtSensorPreset("nadeau-low");
  const std::string free_path = Simulate("hammer", sensor, Motion::kFourier, LogFrame::kSensor, 4, 10.0, "free.csv");
  const EstimationResult clean = EstimateFromLog(free_path, EstimateOptions(LogFrame::kSensor));
  EXPECT_EQ(FindDiagnostic(clean, kDiagnosticSaturation), nullptr) << Describe(clean);
  // The range: the 90th percentile of |fz| in the unclipped log.
  std::vector<double> fz;
  for (const auto& row : ReadCsvDiagnostics(free_path).rows) fz.push_back(std::abs(row[kWrench + 2]));
  std::sort(fz.begin(), fz.end());
  sensor.range[2] = fz[fz.size() * 9 / 10];
  const std::string path = Simulate("hammer", sensor, Motion::kFourier, LogFrame::kSensor, 4, 10.0, "clipped.csv");
  const EstimationResult r = EstimateFromLog(path, EstimateOptions(LogFrame::kSensor));
  const Diagnostic* d = FindDiagnostic(r, kDiagnosticSaturation);
  ASSERT_NE(d, nullptr) << Describe(r);
  EXPECT_TRUE(Names(*d, "fz")) << d->message;
  EXPECT_EQ(d->channels.size(), 1u) << d->message;
  EXPECT_EQ(FindDiagnostic(r, kDiagnosticStuck), nullptr) << Describe(r);
  std::printf("  %s\n", d->message.c_str());
}

// --- time -----------------------------------------------------------------------------------------

// A gap of 0.5 s, repeated timestamps and one wild timestamp each raise `time`; the clean log not.
TEST(Diagnostics, TimeFiresOnLeapsRepeatsAndAWildTimestamp) {
  const std::string clean = SyntheticHammer("clean.csv");
  const EstimationResult c = EstimateFromLog(clean, LogEstimationOptions{});
  EXPECT_EQ(FindDiagnostic(c, kDiagnosticTime), nullptr) << Describe(c);
  const CsvDiagnostics csv = ReadCsvDiagnostics(clean);
  CsvDiagnostics gap = csv, repeated = csv, wild = csv;
  gap.rows.erase(gap.rows.begin() + 4000, gap.rows.begin() + 4500);
  for (std::size_t i = 5000; i < 5010; ++i) repeated.rows[i][0] = repeated.rows[i - 1][0];
  wild.rows[5000][0] += 1000.0;
  for (const auto& [name, log] :
       {std::pair<std::string, const CsvDiagnostics*>{"gap", &gap}, {"repeated", &repeated}, {"wild", &wild}}) {
    const EstimationResult r = EstimateFromLog(WriteCsvDiagnostics(*log, name + ".csv"), LogEstimationOptions{});
    const Diagnostic* d = FindDiagnostic(r, kDiagnosticTime);
    ASSERT_NE(d, nullptr) << name << ": " << Describe(r);
    std::printf("  %s: %s\n", name.c_str(), d->message.c_str());
  }
}

// --- projection_large -----------------------------------------------------------------------------

// The negated log's estimate (mass −m) is far from any consistent payload: projection_large fires
// beside wrench_sign; on the clean log it does not (nor on the 240 above).
// --- halves_disagree ------------------------------------------------------------------------------

// A payload 2 % heavier from the middle of the log on, unnoticed (no --detect-changes), behind a
// 2 Hz low-pass, whose long blocks are too few for the block sandwich (which, given enough blocks,
// widens the std for such a step itself): the warning fires, and the reported mass std (the same
// log of one payload: under 5 % of the 0.014 kg step) reaches 0.43 of the step (the halves split
// where half the samples are, not at the change), so the 95 % interval holds both payloads. The
// same 6 s of one payload raise nothing (nor do the 240 clean logs above).
TEST(Diagnostics, HalvesDisagreeFiresWhenThePayloadChangesHalfwayAndWidensTheStd) {
  const RigidPayload a = MountedPayload(FindWorkshopTool("hammer"), Grasp());
  RigidPayload b = a;
  b.mass *= 1.02;
  const auto joined = [&](const RigidPayload& second, const std::string& name) {
    SyntheticLogOptions so;
    so.duration_s = 3.0;
    so.noise_seed = 3;
    const std::string pa = PerTestPath(name + "_a.csv"), pb = PerTestPath(name + "_b.csv");
    WriteSyntheticLog(pa, a, so);
    so.noise_seed = 4;
    WriteSyntheticLog(pb, second, so);
    CsvDiagnostics csv = ReadCsvDiagnostics(pa);
    const CsvDiagnostics tail = ReadCsvDiagnostics(pb);
    const double t_end = csv.rows.back()[0];
    for (std::vector<double> row : tail.rows) {
      row[0] += t_end + 1e-3;
      csv.rows.push_back(std::move(row));
    }
    LogEstimationOptions o;
    o.cutoff_hz = 2.0;  // blocks of four filter lengths: too few for the block sandwich (model covariance)
    return EstimateFromLog(WriteCsvDiagnostics(csv, name + ".csv"), o);
  };
  const EstimationResult same = joined(a, "one_payload");
  EXPECT_EQ(FindDiagnostic(same, kDiagnosticHalvesDisagree), nullptr) << Describe(same);
  const EstimationResult r = joined(b, "two_payloads");
  const Diagnostic* d = FindDiagnostic(r, kDiagnosticHalvesDisagree);
  ASSERT_NE(d, nullptr) << Describe(r);
  EXPECT_EQ(d->severity, DiagnosticSeverity::kWarning);
  EXPECT_FALSE(d->remedy.empty());
  const double step = b.mass - a.mass;
  EXPECT_GE(r.uncertainty.mass, 0.35 * step) << d->message;
  EXPECT_LE(r.uncertainty.mass, 0.75 * step) << d->message;
  EXPECT_LT(std::abs(r.consistent_phi.mass() - 0.5 * (a.mass + b.mass)), 0.25 * step);
  EXPECT_LT(same.uncertainty.mass, 0.05 * step) << Describe(same);
  std::printf("  %s\n", d->message.c_str());
  // A log that never turns (its inertia columns all zero) raises nothing: the comparison is not
  // available where a parameter has no information at all.
  SyntheticLogOptions so;
  so.duration_s = 6.0;
  so.motion.angle_amplitude_rad = 0.0;
  const std::string path = PerTestPath("no_turn.csv");
  WriteSyntheticLog(path, a, so);
  for (const double cutoff : {2.0, 0.0}) {
    LogEstimationOptions o;
    if (cutoff > 0.0) o.cutoff_hz = cutoff;
    const EstimationResult t = EstimateFromLog(path, o);
    EXPECT_EQ(FindDiagnostic(t, kDiagnosticHalvesDisagree), nullptr) << Describe(t);
    EXPECT_TRUE(std::isfinite(t.uncertainty.mass)) << t.uncertainty.source;
    EXPECT_NEAR(t.consistent_phi.mass(), a.mass, 0.01 * a.mass);
  }
}

TEST(Diagnostics, ProjectionLargeFiresWhenTheProjectionMovesFar) {
  SyntheticLogOptions s;
  s.wrench_sign = -1.0;
  const EstimationResult r = EstimateFromLog(SyntheticHammer("negated.csv", s), LogEstimationOptions{});
  const Diagnostic* d = FindDiagnostic(r, kDiagnosticProjectionLarge);
  ASSERT_NE(d, nullptr) << Describe(r);
  EXPECT_NE(d->remedy.find("--wrench-sign"), std::string::npos);
  EXPECT_NE(d->remedy.find("--bias"), std::string::npos);
  const EstimationResult c = EstimateFromLog(SyntheticHammer("clean.csv"), LogEstimationOptions{});
  EXPECT_EQ(FindDiagnostic(c, kDiagnosticProjectionLarge), nullptr) << Describe(c);
}

// Every method ends with the same diagnostics from the batch accumulators beside it.
TEST(Diagnostics, RecursiveMethodsReportTheSameFindings) {
  SyntheticLogOptions s;
  s.wrench_sign = -1.0;
  const std::string path = SyntheticHammer("negated.csv", s);
  for (const EstimationMethod method : {EstimationMethod::kRls, EstimationMethod::kKf, EstimationMethod::kRtls}) {
    LogEstimationOptions o;
    o.method = method;
    const EstimationResult r = EstimateFromLog(path, o);
    EXPECT_NE(FindDiagnostic(r, kDiagnosticWrenchSign), nullptr) << ToString(method) << ": " << Describe(r);
  }
}

}  // namespace
}  // namespace heft
