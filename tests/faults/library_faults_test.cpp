// "Faults in the data", through the library: a realistic log of a UR5e-sized
// payload (the workshop hammer, 10 s at 1 kHz, Nadeau et al.'s low noise) with one fault injected
// per test: a frozen sensor, a dropout, one saturated channel, all-zero readings, a bias jump,
// repeated / backward / leaping timestamps, late and out-of-order joint states (StreamSynchronizer
// feeding an EstimationSession) and a payload released mid-motion. Each test checks that heft
// recovers or reports the fault (a warning, a counter, a message naming file, line and field), that
// the estimate stays finite, and that what was estimated before the fault is not lost, against the
// estimate from the good data alone. The numbers each test measured are printed and listed in
// docs/hardening.md ("Faults").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/pipeline/synchronizer.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "support/joint_log.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

RigidPayload Hammer() { return MountedPayload(FindWorkshopTool("hammer")); }

/// A log as numbers: header names and rows, for injecting faults.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int Col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<int>(it - header.begin());
  }
};

Csv ReadCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string name; std::getline(hs, name, ',');) csv.header.push_back(name);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream rs(line);
    for (std::string field; std::getline(rs, field, ',');) row.push_back(std::stod(field));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

std::string WriteCsv(const Csv& csv, const std::string& name) {
  const std::string path = TestTmpPath(name);
  std::FILE* f = std::fopen(path.c_str(), "w");
  for (std::size_t i = 0; i < csv.header.size(); ++i) std::fprintf(f, "%s%s", i ? "," : "", csv.header[i].c_str());
  std::fprintf(f, "\n");
  for (const auto& row : csv.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) std::fprintf(f, "%s%.17g", i ? "," : "", row[i]);
    std::fprintf(f, "\n");
  }
  std::fclose(f);
  return path;
}

constexpr double kDuration = 10.0;

/// The hammer moved for 10 s at 1 kHz, sensor frame with logged α, Nadeau et al.'s low noise
/// (0.05 N, 0.0025 N·m; the synthetic log's defaults). `payload` defaults to the hammer.
std::string CleanLog(const std::string& name, const RigidPayload& payload, std::uint64_t noise_seed = 7,
                     bool imu = false, const Vec6& bias = Vec6::Zero()) {
  SyntheticLogOptions o;
  o.duration_s = kDuration;
  o.rate_hz = 1000.0;
  o.noise_seed = noise_seed;
  o.imu_style = imu;
  o.bias = bias;
  const std::string path = TestTmpPath(name);
  WriteSyntheticLog(path, payload, o);
  return path;
}

/// The six wrench columns.
std::vector<int> WrenchCols(const Csv& csv) {
  return {csv.Col("fx"), csv.Col("fy"), csv.Col("fz"), csv.Col("tx"), csv.Col("ty"), csv.Col("tz")};
}

/// The rows with t outside [t0, t1): the good data of a fault in that window.
Csv Without(const Csv& csv, double t0, double t1) {
  Csv out;
  out.header = csv.header;
  for (const auto& r : csv.rows) {
    if (r[0] < t0 || r[0] >= t1) out.rows.push_back(r);
  }
  return out;
}

struct Errors {
  double mass = 0, com_mm = 0, inertia = 0;  // relative, mm, relative (Frobenius, about the COM)
};

Errors ErrorsOf(const EstimationResult& r, const RigidPayload& truth) {
  Errors e;
  e.mass = std::abs(r.consistent_phi.mass() - truth.mass) / truth.mass;
  e.com_mm = 1e3 * (r.consistent_phi.com() - truth.p_SoCm_S).norm();
  e.inertia = (r.consistent_phi.inertia_com() - truth.I_Cm_S).norm() / truth.I_Cm_S.norm();
  return e;
}

void ExpectFinite(const EstimationResult& r, const std::string& label) {
  EXPECT_TRUE(r.phi.vector().allFinite()) << label;
  EXPECT_TRUE(r.consistent_phi.vector().allFinite()) << label;
  if (r.covariance.size() > 0) {
    EXPECT_TRUE(r.covariance.allFinite()) << label;
  }
  EXPECT_TRUE(r.residual_rms.allFinite()) << label;
  if (r.bias) {
    EXPECT_TRUE(r.bias->allFinite()) << label;
  }
}

std::string Warnings(const EstimationResult& r) {
  std::string w;
  for (const auto& s : r.warnings) w += "[" + s + "] ";
  return w.empty() ? "(none)" : w;
}

bool HasWarning(const EstimationResult& r, const std::string& text) {
  for (const auto& s : r.warnings) {
    if (s.find(text) != std::string::npos) return true;
  }
  return false;
}

void Print(const char* label, const EstimationResult& r, const RigidPayload& truth) {
  const Errors e = ErrorsOf(r, truth);
  std::printf("  %-28s mass %.4f %%  COM %.3f mm  inertia %.3f %%  used %zu  rejected %zu\n"
              "  %-28s warnings: %s\n",
              label, 100 * e.mass, e.com_mm, 100 * e.inertia, r.samples_used, r.samples_rejected, "",
              Warnings(r).c_str());
}

/// The faulted run against the good data's: finite, and (when `recovers`) as good as it, within the
/// noise: errors at most 1.5× the good data's plus a floor of half the foundation's bounds.
void ExpectAsGoodAs(const EstimationResult& faulted, const EstimationResult& good, const RigidPayload& truth,
                    const std::string& label) {
  ExpectFinite(faulted, label);
  const Errors f = ErrorsOf(faulted, truth), g = ErrorsOf(good, truth);
  EXPECT_LT(f.mass, 1.5 * g.mass + 0.0025) << label;
  EXPECT_LT(f.com_mm, 1.5 * g.com_mm + 0.5) << label;
  EXPECT_LT(f.inertia, 1.5 * g.inertia + 0.01) << label;
}

// --- the sensor ---------------------------------------------------------------------------------

/// Index of the first row with t >= t0.
std::size_t RowAt(const Csv& csv, double t0) {
  std::size_t i = 0;
  while (i < csv.rows.size() && csv.rows[i][0] < t0 - 1e-9) ++i;
  return i;
}

// The wrench stops updating for 1 s (the driver repeats its last reading) while the arm moves on.
// Without the stuck-reading monitor this biased the estimate (3.1 % mass, 6.2 mm COM, 32 % inertia)
// with no warning at all; it is now reported. The estimate is still biased: see docs/hardening.md.
TEST(LibraryFaults, FrozenSensorIsReported) {
  const RigidPayload truth = Hammer();
  const Csv clean = ReadCsv(CleanLog("clean.csv", truth));
  Csv frozen = clean;
  const std::vector<int> w = WrenchCols(frozen);
  const std::size_t first = RowAt(frozen, 4.0);
  for (std::size_t i = first; i < frozen.rows.size() && frozen.rows[i][0] < 5.0; ++i) {
    for (int c : w) frozen.rows[i][c] = frozen.rows[first][c];
  }
  for (const EstimationMethod method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
    LogEstimationOptions o;
    o.method = method;
    const EstimationResult good = EstimateFromLog(WriteCsv(Without(clean, 4.0, 5.0), "frozen_good.csv"), o);
    const EstimationResult r = EstimateFromLog(WriteCsv(frozen, "frozen.csv"), o);
    std::printf(" %s\n", ToString(method));
    Print("good data (without 4-5 s)", good, truth);
    Print("frozen 4-5 s", r, truth);
    ExpectFinite(r, "frozen");
    EXPECT_FALSE(HasWarning(good, "stuck")) << Warnings(good);
    EXPECT_TRUE(HasWarning(r, "channel(s) fx fy fz tx ty tz repeated one value")) << Warnings(r);
    EXPECT_TRUE(HasWarning(r, "1000 samples in such runs")) << Warnings(r);
  }
}

// One channel clipped at a constant (fz at the 90th percentile of its values: 10 % of the samples),
// as a sensor driven past its range reads.
TEST(LibraryFaults, SaturatedChannelIsReported) {
  const RigidPayload truth = Hammer();
  const std::string clean_path = CleanLog("clean.csv", truth);
  Csv clipped = ReadCsv(clean_path);
  const int fz = clipped.Col("fz");
  std::vector<double> values;
  for (const auto& r : clipped.rows) values.push_back(r[fz]);
  std::sort(values.begin(), values.end());
  const double limit = values[values.size() * 9 / 10];
  std::size_t n = 0;
  for (auto& r : clipped.rows) {
    if (r[fz] > limit) {
      r[fz] = limit;
      ++n;
    }
  }
  const LogEstimationOptions o;
  const EstimationResult good = EstimateFromLog(clean_path, o);
  const EstimationResult r = EstimateFromLog(WriteCsv(clipped, "saturated.csv"), o);
  std::printf("  fz clipped at %.4f N: %zu samples\n", limit, n);
  Print("clean", good, truth);
  Print("fz saturated", r, truth);
  ExpectFinite(r, "saturated");
  EXPECT_TRUE(HasWarning(r, "channel(s) fz repeated one value")) << Warnings(r);
  EXPECT_FALSE(HasWarning(good, "stuck")) << Warnings(good);
}

// The sensor reads exactly zero on every channel for 1 s (power or connection lost).
TEST(LibraryFaults, AllZeroReadingsAreReported) {
  const RigidPayload truth = Hammer();
  const Csv clean = ReadCsv(CleanLog("clean.csv", truth));
  Csv zeros = clean;
  const std::vector<int> w = WrenchCols(zeros);
  for (std::size_t i = RowAt(zeros, 4.0); i < zeros.rows.size() && zeros.rows[i][0] < 5.0; ++i) {
    for (int c : w) zeros.rows[i][c] = 0.0;
  }
  for (const bool bias : {false, true}) {
    LogEstimationOptions o;
    o.bias = bias;
    const EstimationResult good = EstimateFromLog(WriteCsv(Without(clean, 4.0, 5.0), "zeros_good.csv"), o);
    const EstimationResult r = EstimateFromLog(WriteCsv(zeros, "zeros.csv"), o);
    std::printf(" bias %d\n", bias);
    Print("good data (without 4-5 s)", good, truth);
    Print("zeros 4-5 s", r, truth);
    ExpectFinite(r, "zeros");
    EXPECT_TRUE(HasWarning(r, "1000 sample(s) read exactly 0 on all six")) << Warnings(r);
    EXPECT_TRUE(HasWarning(r, "stuck")) << Warnings(r);
  }
}

// A dropout: 1 s of readings missing (a gap in time). Without logged α (an IMU log) the zero-phase
// filter must restart across it, and says so; the estimate is as good as the clean log's.
TEST(LibraryFaults, DropoutRestartsTheFilterAndLosesNothingElse) {
  const RigidPayload truth = Hammer();
  for (const bool imu : {false, true}) {
    const std::string clean_path = CleanLog(imu ? "clean_imu.csv" : "clean.csv", truth, 7, imu);
    const Csv gap = Without(ReadCsv(clean_path), 4.0, 5.0);
    LogEstimationOptions o;
    const EstimationResult clean = EstimateFromLog(clean_path, o);
    const EstimationResult r = EstimateFromLog(WriteCsv(gap, "dropout.csv"), o);
    std::printf(" %s log\n", imu ? "IMU (alpha derived, filtered)" : "full (logged alpha)");
    Print("clean", clean, truth);
    Print("dropout 4-5 s", r, truth);
    ExpectAsGoodAs(r, clean, truth, imu ? "imu" : "full");
    EXPECT_EQ(r.rows_read, 9001u);
    if (imu) {
      EXPECT_EQ(r.filter_restarts, 1u);
      EXPECT_TRUE(HasWarning(r, "gaps in time restarted the filter 1 time(s)")) << Warnings(r);
    }
    o.detect_changes = !imu;
    if (o.detect_changes) {  // and the gap is no payload change
      const EstimationResult d = EstimateFromLog(WriteCsv(gap, "dropout.csv"), o);
      EXPECT_EQ(d.change_detection.changes_detected, 0u);
      ExpectAsGoodAs(d, clean, truth, "full, detecting");
    }
  }
}

// The sensor's offset jumps mid-run (a knock, a thermal step): +1 N, -0.5 N, 0.8 N, 0.02, -0.01,
// 0.015 N·m from t = 5 s on. Without change detection the estimate absorbs the step silently (no
// residual test exists); with --detect-changes --bias the step is found and the estimate after it,
// offsets included, is as good as the estimate from the data after the step alone.
TEST(LibraryFaults, BiasJumpIsFoundByTheChangeDetector) {
  const RigidPayload truth = Hammer();
  Vec6 step;
  step << 1.0, -0.5, 0.8, 0.02, -0.01, 0.015;
  Csv jumped = ReadCsv(CleanLog("clean.csv", truth));
  const std::vector<int> w = WrenchCols(jumped);
  for (std::size_t i = RowAt(jumped, 5.0); i < jumped.rows.size(); ++i) {
    for (int c = 0; c < 6; ++c) jumped.rows[i][w[c]] += step[c];
  }
  const std::string path = WriteCsv(jumped, "bias_jump.csv");
  LogEstimationOptions o;
  o.bias = true;
  const EstimationResult silent = EstimateFromLog(path, o);
  Print("bias, no detection", silent, truth);
  ExpectFinite(silent, "no detection");
  o.detect_changes = true;
  const EstimationResult r = EstimateFromLog(path, o);
  const EstimationResult good = EstimateFromLog(WriteCsv(Without(jumped, 0.0, 5.0), "bias_jump_after.csv"), o);
  Print("bias, --detect-changes", r, truth);
  Print("data after the jump only", good, truth);
  ExpectFinite(r, "detecting");
  ASSERT_GE(r.change_detection.changes.size(), 1u) << Warnings(r);
  const DetectedChange& c = r.change_detection.changes.back();
  std::printf("  change at %.4f s (alarm %.4f s): %s, mass %.4f -> %.4f kg; offsets after: %s\n", c.t, c.t_alarm,
              std::string(ToString(c.change)).c_str(), c.mass_before, c.mass_after,
              r.bias ? (std::to_string((*r.bias - step).head<3>().norm()) + " N from the true step").c_str() : "-");
  EXPECT_LT(std::abs(c.t - 5.0), 0.3);
  EXPECT_LT(std::abs(c.mass_before - truth.mass), 0.01 * truth.mass);  // what was estimated before
  ExpectAsGoodAs(r, good, truth, "after the jump");
  ASSERT_TRUE(r.bias.has_value());
  EXPECT_LT((*r.bias - step).head<3>().norm(), 0.05);
  EXPECT_LT((*r.bias - step).tail<3>().norm(), 0.005);
}

// --- timestamps ---------------------------------------------------------------------------------

// 100 rows written twice (a driver that repeats a message): the repeats are skipped, counted and
// named (file, line, column 't'); the estimate is bit for bit the clean log's.
TEST(LibraryFaults, RepeatedTimestampsAreSkippedAndNamed) {
  const RigidPayload truth = Hammer();
  const std::string clean_path = CleanLog("clean.csv", truth);
  const Csv clean = ReadCsv(clean_path);
  Csv repeated;
  repeated.header = clean.header;
  for (const auto& row : clean.rows) {
    repeated.rows.push_back(row);
    if (row[0] >= 4.0 && row[0] < 4.1 - 1e-9) repeated.rows.push_back(row);
  }
  const std::string path = WriteCsv(repeated, "repeated_t.csv");
  for (const EstimationMethod method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
    LogEstimationOptions o;
    o.method = method;
    const EstimationResult ref = EstimateFromLog(clean_path, o);
    const EstimationResult r = EstimateFromLog(path, o);
    Print("repeated 4-4.1 s", r, truth);
    EXPECT_EQ(r.rows_skipped, 100u);
    EXPECT_EQ(r.samples_used, ref.samples_used);
    EXPECT_EQ(r.phi.vector(), ref.phi.vector());
    ASSERT_FALSE(r.row_errors.empty());
    // The first repeat is the row after t = 4 (line 1 header + 4001 rows + 1).
    EXPECT_NE(r.row_errors.front().find(path + ":4003:1: column 't'"), std::string::npos) << r.row_errors.front();
    EXPECT_TRUE(HasWarning(r, "100 malformed row(s) skipped")) << Warnings(r);
  }
}

// The clock steps back 0.5 s at t = 5 s (an NTP correction): the rows until the clock passes 5 s
// again are refused and named; everything before is kept and the estimate is as good as the
// estimate from the accepted rows. A clock reset to 0 (a driver restart) loses the rest of the log:
// reported, and what came before is kept.
TEST(LibraryFaults, BackwardTimestampsAreRefusedAndNamed) {
  const RigidPayload truth = Hammer();
  const Csv clean = ReadCsv(CleanLog("clean.csv", truth));
  for (const double back : {0.5, 5.0}) {
    Csv stepped = clean;
    for (std::size_t i = RowAt(stepped, 5.0); i < stepped.rows.size(); ++i) stepped.rows[i][0] -= back;
    const std::string path = WriteCsv(stepped, "backward.csv");
    const LogEstimationOptions o;
    const EstimationResult r = EstimateFromLog(path, o);
    // The accepted rows: t < 5, then those whose stepped time is after 5 - 0.001 (the last kept).
    Csv accepted;
    accepted.header = clean.header;
    double last = -1;
    for (const auto& row : stepped.rows) {
      if (row[0] > last) {
        accepted.rows.push_back(row);
        last = row[0];
      }
    }
    const EstimationResult good = EstimateFromLog(WriteCsv(accepted, "backward_good.csv"), o);
    std::printf(" clock back %.1f s at t = 5 s\n", back);
    Print("stepped", r, truth);
    ExpectFinite(r, "backward");
    EXPECT_EQ(r.rows_skipped, stepped.rows.size() - accepted.rows.size());
    EXPECT_EQ(r.phi.vector(), good.phi.vector());
    ASSERT_FALSE(r.row_errors.empty());
    EXPECT_NE(r.row_errors.front().find(":5002:1: column 't': time "), std::string::npos) << r.row_errors.front();
    EXPECT_NE(r.row_errors.front().find("(duplicated or backwards timestamp)"), std::string::npos);
    EXPECT_TRUE(HasWarning(r, "malformed row(s) skipped")) << Warnings(r);
    const Errors e = ErrorsOf(r, truth);
    EXPECT_LT(e.mass, 0.005);  // the foundation's bounds (0.5 %, 1 mm) from the rows kept
    EXPECT_LT(e.com_mm, 1.0);
  }
}

// The clock leaps forward 1000 s at t = 5 s: no sample is lost; without a filter the estimate is
// bit for bit the clean log's, with the filter (IMU log) it restarts across the leap and says so.
TEST(LibraryFaults, ForwardLeapLosesNothing) {
  const RigidPayload truth = Hammer();
  for (const bool imu : {false, true}) {
    const std::string clean_path = CleanLog(imu ? "clean_imu.csv" : "clean.csv", truth, 7, imu);
    Csv leap = ReadCsv(clean_path);
    for (std::size_t i = RowAt(leap, 5.0); i < leap.rows.size(); ++i) leap.rows[i][0] += 1000.0;
    LogEstimationOptions o;
    const EstimationResult clean = EstimateFromLog(clean_path, o);
    const EstimationResult r = EstimateFromLog(WriteCsv(leap, "leap.csv"), o);
    Print(imu ? "leap, IMU log" : "leap, full log", r, truth);
    EXPECT_EQ(r.rows_read, 10001u);
    EXPECT_EQ(r.rows_skipped, 0u);
    EXPECT_NEAR(r.duration_s, 1010.0, 1e-6);
    EXPECT_NEAR(r.sample_rate_hz, 1000.0, 1e-6);
    if (imu) {
      EXPECT_EQ(r.filter_restarts, 1u);
      EXPECT_TRUE(HasWarning(r, "gaps in time restarted the filter")) << Warnings(r);
      ExpectAsGoodAs(r, clean, truth, "imu leap");
    } else {
      EXPECT_EQ(r.phi.vector(), clean.phi.vector());
      o.detect_changes = true;
      const EstimationResult d = EstimateFromLog(WriteCsv(leap, "leap.csv"), o);
      EXPECT_EQ(d.change_detection.changes_detected, 0u);
    }
  }
}

// --- live joint states --------------------------------------------------------------------------

// A UR5e carrying the hammer, 10 s: wrench at 1 kHz, joint states at 500 Hz that reach heft late
// (30 ms, or 400 ms: longer than the synchroniser's wrench queue) and partly out of order (every
// 50th state swapped with its successor, every 70th sent twice). The synchroniser drops and counts
// the late-and-stale states, the joined samples go through an EstimationSession, and the estimate is
// as good as the one from the ideal join.
TEST(LibraryFaults, LateAndOutOfOrderJointStates) {
  const RigidPayload truth = Hammer();
  const Robot robot(RobotPreset("ur5e"));
  const test::JointTrajectory trajectory(6, 5, 0.6, 0.5);
  test::JointLogOptions jo;
  jo.duration_s = kDuration;
  jo.write_dq = jo.write_ddq = true;
  jo.sigma_force = 0.05;
  jo.sigma_torque = 0.0025;
  const std::string path = TestTmpPath("joint.csv");
  test::WriteJointLog(path, robot, truth, trajectory, jo);
  const Csv log = ReadCsv(path);
  const std::vector<int> w = WrenchCols(log);
  const int q1 = log.Col("q1"), dq1 = log.Col("dq1"), ddq1 = log.Col("ddq1");

  LogEstimationOptions o;
  o.robot = RobotPreset("ur5e");
  StreamLayout layout;
  layout.joint_count = 6;
  layout.has_joint_velocities = layout.has_joint_accelerations = true;

  struct Arrival {
    double at;  // arrival time
    std::size_t row;
    bool joint;
  };
  const auto run = [&](double latency, bool disorder, std::size_t wrench_capacity, SynchronizerCounters& counters) {
    std::vector<Arrival> arrivals;
    std::vector<std::size_t> joint_rows;
    for (std::size_t i = 0; i < log.rows.size(); i += 2) joint_rows.push_back(i);
    if (disorder) {
      for (std::size_t k = 0; k + 1 < joint_rows.size(); k += 50) std::swap(joint_rows[k], joint_rows[k + 1]);
    }
    for (std::size_t k = 0; k < joint_rows.size(); ++k) {
      const double at = log.rows[2 * k][0] + latency;  // in sending order, whatever the stamp
      arrivals.push_back({at, joint_rows[k], true});
      if (disorder && k % 70 == 0) arrivals.push_back({at, joint_rows[k], true});
    }
    for (std::size_t i = 0; i < log.rows.size(); ++i) arrivals.push_back({log.rows[i][0], i, false});
    std::stable_sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) { return a.at < b.at; });
    SynchronizerOptions so;
    so.joint_count = 6;
    so.have_dq = so.have_ddq = true;
    so.wrench_capacity = wrench_capacity;
    StreamSynchronizer sync(so);
    EstimationSession session(o, layout, "live");
    LogSample joined;
    JointVector q(6), dq(6), ddq(6);
    for (const Arrival& a : arrivals) {
      const auto& row = log.rows[a.row];
      if (a.joint) {
        for (int j = 0; j < 6; ++j) {
          q[j] = row[q1 + j];
          dq[j] = row[dq1 + j];
          ddq[j] = row[ddq1 + j];
        }
        sync.PushJoint(row[0], q, dq, ddq);
      } else {
        Vec6 f;
        for (int c = 0; c < 6; ++c) f[c] = row[w[c]];
        sync.PushWrench(row[0], f);
      }
      while (sync.Pop(joined)) session.Push(joined);
    }
    sync.Finish();
    while (sync.Pop(joined)) session.Push(joined);
    counters = sync.counters();
    return session.Result(StreamCounts{});
  };
  SynchronizerCounters ideal_counters, late, slow, roomy;
  const EstimationResult ideal = run(0.0, false, 256, ideal_counters);
  const EstimationResult r = run(0.03, true, 256, late);
  const EstimationResult r_slow = run(0.4, true, 256, slow);     // the library's default queue
  const EstimationResult r_roomy = run(0.4, true, 1024, roomy);  // a queue for 1 s (heft live: 8192)
  Print("ideal join", ideal, truth);
  Print("30 ms late, out of order", r, truth);
  Print("400 ms late, queue 256", r_slow, truth);
  Print("400 ms late, queue 1024", r_roomy, truth);
  const auto show = [](const char* label, const SynchronizerCounters& k) {
    std::printf("  %s: joints accepted %zu, out of order %zu, duplicate %zu; wrenches emitted %zu, stale %zu, gap %zu, "
                "overflow %zu, unmatched %zu\n",
                label, k.joints_accepted, k.joints_out_of_order, k.joints_duplicate, k.wrenches_emitted,
                k.wrenches_stale, k.wrenches_gap, k.wrenches_overflow, k.wrenches_unmatched);
  };
  show("ideal", ideal_counters);
  show("30 ms", late);
  show("400 ms, 256", slow);
  show("400 ms, 1024", roomy);
  // Every swapped pair loses its late member, every repeat is a duplicate; every wrench sample ends
  // up counted somewhere.
  const std::size_t states = (log.rows.size() + 1) / 2, swaps = (states - 1 + 49) / 50, repeats = (states + 69) / 70;
  for (const SynchronizerCounters* k : {&late, &slow, &roomy}) {
    EXPECT_EQ(k->joints_accepted, states - swaps);
    EXPECT_EQ(k->joints_out_of_order, swaps);
    EXPECT_EQ(k->joints_duplicate, repeats);
    EXPECT_EQ(k->wrenches_received, log.rows.size());
    EXPECT_EQ(k->wrenches_emitted + k->wrenches_dropped(), k->wrenches_received);
  }
  EXPECT_GT(late.wrenches_emitted, log.rows.size() - 10);
  EXPECT_GT(roomy.wrenches_emitted, log.rows.size() - 10);
  ExpectAsGoodAs(r, ideal, truth, "30 ms late");
  ExpectAsGoodAs(r_roomy, ideal, truth, "400 ms late, queue 1024");
  // With the default queue of 256 wrench samples, joint states 400 ms late push out all but the
  // last 256 wrench samples: counted as overflow (a weakness of the default for slow joint
  // streams, not a silent one); the estimate of what got through stays finite.
  EXPECT_EQ(slow.wrenches_overflow, log.rows.size() - slow.wrenches_emitted - slow.wrenches_stale);
  EXPECT_GT(slow.wrenches_overflow, log.rows.size() / 2);
  ExpectFinite(r_slow, "400 ms late, queue 256");
}

// --- the payload --------------------------------------------------------------------------------

// The hammer is released at t = 5 s while the motion goes on. Without --detect-changes the estimate
// is a blend of the hammer and nothing; with it the release is listed with the hammer's mass before
// it (what was estimated is kept) and the estimate is of the empty sensor after it.
TEST(LibraryFaults, PayloadReleasedMidMotion) {
  const RigidPayload truth = Hammer();
  const Csv held = ReadCsv(CleanLog("clean.csv", truth));
  const Csv empty = ReadCsv(CleanLog("empty.csv", RigidPayload{}, 8));
  Csv released = held;
  for (std::size_t i = RowAt(released, 5.0); i < released.rows.size(); ++i) released.rows[i] = empty.rows[i];
  const std::string path = WriteCsv(released, "released.csv");
  LogEstimationOptions o;
  const EstimationResult blend = EstimateFromLog(path, o);
  Print("released, no detection", blend, truth);
  ExpectFinite(blend, "blend");
  o.detect_changes = true;
  const EstimationResult r = EstimateFromLog(path, o);
  ExpectFinite(r, "detecting");
  ASSERT_EQ(r.change_detection.changes.size(), 1u) << Warnings(r);
  const DetectedChange& c = r.change_detection.changes[0];
  std::printf(
      "  change at %.4f s (alarm %.4f s): %s, mass %.4f -> %.4f kg (true %.4f -> 0); estimate after: "
      "%.5f kg, %zu samples\n",
      c.t, c.t_alarm, std::string(ToString(c.change)).c_str(), c.mass_before, c.mass_after, truth.mass,
      r.consistent_phi.mass(), r.samples_used);
  EXPECT_EQ(c.change, PayloadChange::kRelease);
  EXPECT_LT(std::abs(c.t - 5.0), 0.3);
  EXPECT_LT(std::abs(c.mass_before - truth.mass), 0.005 * truth.mass);
  ASSERT_TRUE(c.com_before.has_value());
  EXPECT_LT((*c.com_before - truth.p_SoCm_S).norm(), 0.002);
  EXPECT_LT(std::abs(r.consistent_phi.mass()), 0.005);
  EXPECT_GT(std::abs(blend.consistent_phi.mass() - truth.mass), 0.1 * truth.mass);  // why detection exists
  EXPECT_FALSE(HasWarning(r, "payload change(s) detected")) << Warnings(r);  // estimated from the change on

  // A session fed the same samples one at a time (heft live) finds the same release but cannot go
  // back to it: its estimate is the blend, and it says so.
  LogReader reader(path);
  EstimationSession session(o, StreamLayout::Of(reader), path);
  LogSample sample;
  while (reader.Next(sample)) session.Push(sample);
  const EstimationResult live = session.Result(StreamCounts{});
  Print("session, --detect-changes", live, truth);
  ExpectFinite(live, "session");
  ASSERT_EQ(live.change_detection.changes.size(), 1u);
  EXPECT_EQ(live.change_detection.changes[0].change, PayloadChange::kRelease);
  EXPECT_EQ(live.consistent_phi.vector(), blend.consistent_phi.vector());
  EXPECT_TRUE(HasWarning(live, "1 payload change(s) detected (the last: release at t = 5 s) but this estimate uses "
                               "every sample from t = 0 s on"))
      << Warnings(live);
}

}  // namespace
}  // namespace heft
