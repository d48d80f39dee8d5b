// "Faults in the data", through the command line: heft estimate and heft live
// on logs with a frozen sensor, all-zero readings, repeated and backward timestamps, a payload
// released mid-motion, and heft live --netft with joint states that arrive late and out of order.
// The library side, with the numbers, is tests/faults/library_faults_test.cpp; docs/hardening.md.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "live_support.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "support/fake_netft.hpp"

namespace {

using Json = nlohmann::json;

/// A file of this test's own (ctest runs the tests of one binary in parallel processes).
std::string Path(const std::string& name) {
  return Tmp(std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" + name);
}

heft::RigidPayload Hammer() { return heft::MountedPayload(heft::FindWorkshopTool("hammer")); }

using heft_cli_test::LiveProcess;
using heft_cli_test::ReadFile;
using heft_cli_test::ReadLines;

/// A log as text lines (header first) and as numbers, for injecting faults.
struct Log {
  std::string header;
  std::vector<std::vector<double>> rows;
};

Log SyntheticLog(const heft::RigidPayload& payload, std::uint64_t seed) {
  heft::SyntheticLogOptions o;
  o.duration_s = 10.0;
  o.rate_hz = 1000.0;
  o.noise_seed = seed;
  const std::string path = Path("faults_base.csv");
  heft::WriteSyntheticLog(path, payload, o);
  Log log;
  std::ifstream in(path);
  std::getline(in, log.header);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream rs(line);
    for (std::string f; std::getline(rs, f, ',');) row.push_back(std::stod(f));
    log.rows.push_back(std::move(row));
  }
  return log;
}

std::string Text(const Log& log) {
  std::string s = log.header + "\n";
  char buf[64];
  for (const auto& row : log.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.17g", i ? "," : "", row[i]);
      s += buf;
    }
    s += "\n";
  }
  return s;
}

std::string WriteFaults(const Log& log, const std::string& name) {
  const std::string path = Path(name);
  std::ofstream(path) << Text(log);
  return path;
}

bool HasWarning(const Json& result, const std::string& text) {
  for (const Json& w : result["warnings"]) {
    if (w.get<std::string>().find(text) != std::string::npos) return true;
  }
  return false;
}

void ExpectFiniteEstimate(const Json& r) {
  ASSERT_TRUE(r.contains("mass")) << r.dump();
  EXPECT_TRUE(std::isfinite(r["mass"].get<double>()));
  for (const Json& c : r["com"]) EXPECT_TRUE(std::isfinite(c.get<double>()));
  for (const Json& row : r["inertia_com"]) {
    for (const Json& v : row) EXPECT_TRUE(std::isfinite(v.get<double>()));
  }
}

/// Wrench columns 1..6 of a synthetic log row.
void Freeze(Log& log, double t0, double t1, bool zero) {
  std::size_t first = 0;
  while (log.rows[first][0] < t0 - 1e-9) ++first;
  for (std::size_t i = first; i < log.rows.size() && log.rows[i][0] < t1 - 1e-9; ++i) {
    for (int c = 1; c <= 6; ++c) log.rows[i][c] = zero ? 0.0 : log.rows[first][c];
  }
}

// heft estimate on a log whose sensor froze for 1 s, and on one that read all zeros for 1 s: the
// result JSON warns (stuck reading, all-zero count) and the estimate is finite; heft live fed the
// same frozen log through a pipe reports the same warnings and estimate in its final line (as
// heft estimate --cutoff none: heft live has no automatic cutoff).
TEST(FaultsCli, FrozenAndZeroSensorAreWarnedByEstimateAndLive) {
  const heft::RigidPayload truth = Hammer();
  Log frozen = SyntheticLog(truth, 7), zeros = frozen;
  Freeze(frozen, 4.0, 5.0, false);
  Freeze(zeros, 4.0, 5.0, true);
  const std::string frozen_path = WriteFaults(frozen, "faults_frozen.csv"),
                    zeros_path = WriteFaults(zeros, "faults_zeros.csv");
  const std::string est = Path("faults_frozen.json");
  const CliRun run = Heft("estimate " + frozen_path + " --cutoff none -o " + est);
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_NE(run.out.find("warning [stuck]: channel(s) fx fy fz tx ty tz repeated one value"), std::string::npos) << run.out;  // the summary
  const Json r = Json::parse(ReadFile(est));
  ExpectFiniteEstimate(r);
  EXPECT_TRUE(HasWarning(r, "channel(s) fx fy fz tx ty tz repeated one value")) << r["warnings"].dump();
  std::printf("frozen: mass %.4f kg (true %.4f), warnings %s\n", r["mass"].get<double>(), truth.mass,
              r["warnings"].dump().c_str());

  const std::string zest = Path("faults_zeros.json");
  ASSERT_EQ(Heft("estimate " + zeros_path + " -q -o " + zest).code, 0);
  const Json z = Json::parse(ReadFile(zest));
  ExpectFiniteEstimate(z);
  EXPECT_TRUE(HasWarning(z, "1000 sample(s) read exactly 0 on all six")) << z["warnings"].dump();

  const std::string out = Path("faults_frozen_live.jsonl"), err = Path("faults_frozen_live.err");
  LiveProcess live({"--report-every", "1", "-o", out}, out + ".stdout", err);
  ASSERT_TRUE(live.Write(Text(frozen)));
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const std::vector<Json> lines = ReadLines(out);
  ASSERT_FALSE(lines.empty());
  const Json& final_line = lines.back();
  ASSERT_EQ(final_line["type"], "final");
  for (const Json& line : lines) {
    if (line.contains("mass")) {
      EXPECT_TRUE(std::isfinite(line["mass"].get<double>())) << line["t"];
    }
  }
  EXPECT_EQ(final_line["warnings"], r["warnings"]);
  EXPECT_EQ(final_line["mass"], r["mass"]);
  EXPECT_EQ(final_line["com"], r["com"]);
}

// Repeated rows are skipped, counted and named (file, line, column 't') by heft estimate and heft
// live alike; the estimate is the clean log's bit for bit. A backward step is fatal with --strict,
// with the same file:line:column message.
TEST(FaultsCli, RepeatedAndBackwardTimestampsAreNamed) {
  const heft::RigidPayload truth = Hammer();
  const Log clean = SyntheticLog(truth, 7);
  Log repeated;
  repeated.header = clean.header;
  for (const auto& row : clean.rows) {
    repeated.rows.push_back(row);
    if (row[0] >= 4.0 - 1e-9 && row[0] < 4.1 - 1e-9) repeated.rows.push_back(row);
  }
  const std::string clean_path = WriteFaults(clean, "faults_clean.csv"),
                    path = WriteFaults(repeated, "faults_repeated.csv");
  const std::string ce = Path("faults_clean.json"), re = Path("faults_repeated.json");
  ASSERT_EQ(Heft("estimate " + clean_path + " --cutoff none -q -o " + ce).code, 0);
  ASSERT_EQ(Heft("estimate " + path + " --cutoff none -q -o " + re).code, 0);
  const Json c = Json::parse(ReadFile(ce)), r = Json::parse(ReadFile(re));
  EXPECT_EQ(r["mass"], c["mass"]);
  EXPECT_EQ(r["com"], c["com"]);
  EXPECT_EQ(r["samples_used"], c["samples_used"]);
  EXPECT_EQ(r["samples_rejected"], 100);
  EXPECT_TRUE(HasWarning(r, path + ":4003:1: column 't': time 4 is not after the previous time 4")) << r["warnings"];

  const std::string out = Path("faults_repeated_live.jsonl"), err = Path("faults_repeated_live.err");
  LiveProcess live({"--report-every", "0", "-o", out}, out + ".stdout", err);
  ASSERT_TRUE(live.Write(Text(repeated)));
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const Json final_line = ReadLines(out).back();
  EXPECT_EQ(final_line["mass"], c["mass"]);
  EXPECT_EQ(final_line["live"]["rows_skipped"], 100);
  std::printf("live, repeated rows: %s\n", final_line["warnings"].dump().c_str());
  EXPECT_TRUE(HasWarning(final_line, ":4003:1: column 't': time 4 is not after the previous time 4"));

  Log back = clean;
  for (std::size_t i = 5000; i < back.rows.size(); ++i) back.rows[i][0] -= 0.5;
  const std::string back_path = WriteFaults(back, "faults_backward.csv");
  const CliRun strict = Heft("estimate " + back_path + " --strict -q -o " + Path("faults_backward.json"));
  EXPECT_NE(strict.code, 0);
  EXPECT_NE(strict.out.find(back_path + ":5002:1"), std::string::npos) << strict.out;
  EXPECT_NE(strict.out.find("column 't'"), std::string::npos) << strict.out;
  const CliRun lenient = Heft("estimate " + back_path + " -q -o " + Path("faults_backward.json"));
  EXPECT_EQ(lenient.code, 0) << lenient.out;
  const Json b = Json::parse(ReadFile(Path("faults_backward.json")));
  ExpectFiniteEstimate(b);
  EXPECT_EQ(b["samples_rejected"], 500);
  EXPECT_NEAR(b["mass"].get<double>(), truth.mass, 0.005 * truth.mass);
}

// The hammer released at t = 5 s: heft estimate --detect-changes lists the release with the mass
// before it and estimates the empty sensor after it (by default behind the automatic cutoff, the
// log having dw*); heft live --detect-changes lists the same release and, restarting its
// estimators at the change from the detector's buffer, gives the same estimate of the empty sensor
// after it as heft estimate --detect-changes --cutoff none (a stream has no automatic cutoff).
TEST(FaultsCli, ReleaseMidMotionWithAndWithoutDetectChanges) {
  const heft::RigidPayload truth = Hammer();
  Log log = SyntheticLog(truth, 7);
  const Log empty = SyntheticLog(heft::RigidPayload{}, 8);
  for (std::size_t i = 5000; i < log.rows.size(); ++i) log.rows[i] = empty.rows[i];
  const std::string path = WriteFaults(log, "faults_release.csv");
  const std::string blend_json = Path("faults_release_blend.json"), json = Path("faults_release.json");
  ASSERT_EQ(Heft("estimate " + path + " -q -o " + blend_json).code, 0);
  ASSERT_EQ(Heft("estimate " + path + " --detect-changes -q -o " + json).code, 0);
  const std::string none_json = Path("faults_release_none.json");
  ASSERT_EQ(Heft("estimate " + path + " --detect-changes --cutoff none -q -o " + none_json).code, 0);
  const Json blend = Json::parse(ReadFile(blend_json)), filtered = Json::parse(ReadFile(json)),
             r = Json::parse(ReadFile(none_json));
  // By default the estimate after the change is made behind the automatic cutoff (the log has dw*),
  // its filter starting at the change; the detector's changes are the unfiltered run's.
  ExpectFiniteEstimate(filtered);
  EXPECT_TRUE(filtered["filter"]["applied"].get<bool>()) << filtered["filter"].dump();
  EXPECT_TRUE(filtered["filter"]["auto"]["by_default"].get<bool>()) << filtered["filter"].dump();
  EXPECT_FALSE(r["filter"]["applied"].get<bool>());
  EXPECT_EQ(filtered["changes"], r["changes"]);
  EXPECT_EQ(filtered["change_detection"]["estimate_from_t"], r["change_detection"]["estimate_from_t"]);
  EXPECT_LT(filtered["samples_used"].get<int>(), r["samples_used"].get<int>());  // the filter's edges
  EXPECT_LT(std::abs(filtered["mass"].get<double>()), 0.005);
  ExpectFiniteEstimate(blend);
  ExpectFiniteEstimate(r);
  std::printf("release: without detection mass %.4f kg; with: changes %s, mass after %.5f kg\n",
              blend["mass"].get<double>(), r["changes"].dump().c_str(), r["mass"].get<double>());
  EXPECT_GT(std::abs(blend["mass"].get<double>() - truth.mass), 0.1 * truth.mass);
  ASSERT_EQ(r["changes"].size(), 1u) << r.dump();
  EXPECT_EQ(r["changes"][0]["change"], "release");
  EXPECT_NEAR(r["changes"][0]["t"].get<double>(), 5.0, 0.3);
  EXPECT_NEAR(r["changes"][0]["mass_before"].get<double>(), truth.mass, 0.005 * truth.mass);
  EXPECT_LT(std::abs(r["mass"].get<double>()), 0.005);

  const std::string out = Path("faults_release_live.jsonl"), err = Path("faults_release_live.err");
  LiveProcess live({"--detect-changes", "--report-every", "1", "-o", out}, out + ".stdout", err);
  ASSERT_TRUE(live.Write(Text(log)));
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const Json final_line = ReadLines(out).back();
  ExpectFiniteEstimate(final_line);
  ASSERT_TRUE(final_line.contains("changes")) << final_line.dump();
  ASSERT_GE(final_line["changes"].size(), 1u) << final_line.dump();
  EXPECT_EQ(final_line["changes"].back()["change"], "release");
  EXPECT_NEAR(final_line["changes"].back()["mass_before"].get<double>(), truth.mass, 0.005 * truth.mass);
  EXPECT_LT(std::abs(final_line["changes"].back()["mass_after"].get<double>()), 0.005);
  // heft live restarts its estimators at the change from the detector's buffer: its estimate is of
  // the payload after the release, as heft estimate's (which re-reads the file from the change).
  std::printf("live --detect-changes: final mass %.6f kg (heft estimate %.6f kg), from t = %s, warnings %s\n",
              final_line["mass"].get<double>(), r["mass"].get<double>(),
              final_line["change_detection"]["estimate_from_t"].dump().c_str(), final_line["warnings"].dump().c_str());
  EXPECT_LT(std::abs(final_line["mass"].get<double>()), 0.005);
  EXPECT_EQ(final_line["change_detection"]["estimate_from_t"], r["change_detection"]["estimate_from_t"]);
  EXPECT_EQ(final_line["samples_used"], r["samples_used"]);
  EXPECT_NEAR(final_line["mass"].get<double>(), r["mass"].get<double>(), 1e-9);
  EXPECT_FALSE(HasWarning(final_line, "payload change(s) detected")) << final_line["warnings"];
  EXPECT_FALSE(HasWarning(r, "payload change(s) detected")) << r["warnings"];
}

// heft live --netft: the wrench from the loopback fake box, the joint states on standard input
// 40 ms late (stamped 40 ms before they are written) and every 25th pair of lines swapped. heft
// counts the late-arriving states as joints_out_of_order, no line as malformed, overflows nothing,
// and identifies the hammer's mass as with well-behaved joint states.
TEST(FaultsCli, NetFtWithLateAndOutOfOrderJointStates) {
  const heft::RobotModel model = heft::RobotPreset("ur5e");
  const heft::Robot robot(model);
  heft::JointVector q(6), zero = heft::JointVector::Zero(6);
  q << 0.3, -1.2, 1.4, -1.7, -1.5, 0.4;
  heft::RobotData data;
  const heft::SensorMotion motion = robot.SensorMotionFromJointState(q, zero, zero, data).motion();
  const heft::RigidPayload payload = Hammer();
  const heft::Vec6 heft_wrench = heft::PayloadWrench(payload, motion);
  heft::test::FakeNetFtOptions fo;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 3000; ++k) {
    heft::Vec6 reading = -heft_wrench;
    for (int c = 0; c < 6; ++c) reading[c] += (c < 3 ? 0.05 : 0.0025) * noise(rng);
    fo.wrenches.push_back(reading);
  }
  fo.rate_hz = 1000.0;
  heft::test::FakeNetFt fake(fo);
  const std::string out = Path("faults_netft.jsonl"), err = Path("faults_netft.err");
  LiveProcess live({"--netft", "127.0.0.1", "--netft-port", std::to_string(fake.port()), "--robot", "ur5e",
                    "--report-every", "0.5", "-o", out},
                   out + ".stdout", err);
  ASSERT_TRUE(live.Write("t,q1,q2,q3,q4,q5,q6\n"));
  const auto start = std::chrono::steady_clock::now();
  char line[256];
  std::string held;  // a line held back to be sent after its successor
  int n = 0, swapped = 0;
  // Joint states until the box has sent all 3000 records and 200 ms more (at most 15 s), so a
  // loaded machine changes the timing but not what is joined.
  auto done = start + std::chrono::seconds(15);
  while (std::chrono::steady_clock::now() < done) {
    if (done - start == std::chrono::seconds(15) && fake.report().streams_completed >= 1) {
      done = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
    }
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count() - 0.040;
    std::snprintf(line, sizeof line, "%.9f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, q[0], q[1], q[2], q[3], q[4], q[5]);
    if (++n % 25 == 0 && held.empty()) {
      held = line;
    } else {
      ASSERT_TRUE(live.Write(line));
      if (!held.empty()) {
        ASSERT_TRUE(live.Write(held));
        held.clear();
        ++swapped;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const std::vector<Json> lines = ReadLines(out);
  ASSERT_FALSE(lines.empty());
  const Json& final_line = lines.back();
  ASSERT_EQ(final_line["type"], "final") << final_line.dump();
  for (const Json& l : lines) {
    if (l.contains("mass")) {
      EXPECT_TRUE(std::isfinite(l["mass"].get<double>()));
    }
  }
  const Json& sync = final_line["live"]["sync"];
  std::printf("netft with late, swapped joint states (%d swaps): sync %s; mass %.4f kg (true %.4f)\n", swapped,
              sync.dump().c_str(), final_line["mass"].get<double>(), payload.mass);
  EXPECT_EQ(sync["joints_out_of_order"], swapped);
  EXPECT_EQ(sync["joint_lines_malformed"], 0);
  EXPECT_EQ(sync["wrenches_overflow"], 0);
  // (wrenches_gap is not checked: a writer delayed over 50 ms by a loaded machine makes a real gap)
  EXPECT_GT(final_line["samples_used"].get<int>(), 2500);
  EXPECT_NEAR(final_line["mass"].get<double>(), payload.mass, 0.01);
}

}  // namespace
