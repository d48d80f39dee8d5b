// The diagnostics on the command line: the summary prints each with its remedy, errors first;
// `--fail-on warning|error` exits 3 after writing the result; every `heft live` line carries the
// `diagnostics` list, and `heft live --fail-on` judges the final one.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "live_support.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/sim/payload_source.hpp"

namespace {

using namespace heft_cli_test;

std::string DiagnosticsPath(const std::string& name) { return Tmp("diagnostics_" + name); }

/// The hammer moved for 10 s at 1 kHz (heft's synthetic sensor-frame log), the wrench negated when
/// `sign` is −1 (a sensor that reports the load on itself).
std::string HammerLog(const std::string& name, double sign) {
  heft::SyntheticLogOptions o;
  o.duration_s = 10.0;
  o.wrench_sign = sign;
  const std::string path = DiagnosticsPath(name);
  heft::WriteSyntheticLog(path, heft::MountedPayload(heft::FindWorkshopTool("hammer")), o);
  return path;
}

bool HasCode(const Json& result, const std::string& code) {
  for (const Json& d : result["diagnostics"]) {
    if (d["code"] == code) return true;
  }
  return false;
}

TEST(DiagnosticsCli, NegatedLogSaysWrenchSignAndFailOnExitsThree) {
  const std::string log = HammerLog("negated.csv", -1.0), json = DiagnosticsPath("negated.json");
  const CliRun run = Heft("estimate " + log + " -o " + json);
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_NE(run.out.find("error [wrench_sign]: the data fit the opposite wrench sign"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("  remedy: --wrench-sign -1"), std::string::npos) << run.out;
  // Errors come before warnings.
  EXPECT_LT(run.out.find("error [wrench_sign]"), run.out.find("warning [projection_large]")) << run.out;
  const Json r = Json::parse(ReadFile(json));
  ASSERT_TRUE(HasCode(r, "wrench_sign")) << r["diagnostics"].dump();

  std::remove(json.c_str());
  const CliRun fail = Heft("estimate " + log + " -q --fail-on error -o " + json);
  EXPECT_EQ(fail.code, 3) << fail.out;
  EXPECT_NE(fail.out.find("--fail-on error"), std::string::npos) << fail.out;
  EXPECT_TRUE(HasCode(Json::parse(ReadFile(json)), "wrench_sign"));  // written before the exit
  EXPECT_EQ(Heft("estimate " + log + " -q --fail-on warning").code, 3);
  // The remedy applied: nothing fires.
  EXPECT_EQ(Heft("estimate " + log + " -q --wrench-sign -1 --fail-on warning").code, 0);
}

TEST(DiagnosticsCli, CleanLogPassesFailOnWarningAndABadValueIsAUsageError) {
  const std::string log = HammerLog("clean.csv", 1.0), json = DiagnosticsPath("clean.json");
  const CliRun run = Heft("estimate " + log + " -q --fail-on warning -o " + json);
  EXPECT_EQ(run.code, 0) << run.out;
  const Json r = Json::parse(ReadFile(json));
  ASSERT_TRUE(r.contains("diagnostics"));
  EXPECT_TRUE(r["diagnostics"].empty()) << r["diagnostics"].dump();
  EXPECT_EQ(Heft("estimate " + log + " -q --fail-on sometimes").code, 2);
}

TEST(DiagnosticsCli, LiveLinesCarryDiagnosticsAndFailOnJudgesTheFinalOne) {
  const std::string log = HammerLog("live_negated.csv", -1.0);
  const std::string out = DiagnosticsPath("live.jsonl"), err = DiagnosticsPath("live.err");
  LiveProcess live({"--report-every", "2", "--fail-on", "error", "-o", out}, out + ".stdout", err);
  ASSERT_TRUE(live.Write(ReadFile(log)));
  live.CloseInput();
  EXPECT_EQ(live.Wait(), 3) << ReadFile(err);
  const std::vector<Json> lines = ReadLines(out);
  ASSERT_GE(lines.size(), 2u);
  for (const Json& line : lines) {
    ASSERT_TRUE(line.contains("diagnostics")) << line.dump().substr(0, 200);
    EXPECT_TRUE(line["diagnostics"].is_array());
  }
  EXPECT_EQ(lines.back()["type"], "final");
  EXPECT_TRUE(HasCode(lines.back(), "wrench_sign")) << lines.back()["diagnostics"].dump();

  const std::string clean = HammerLog("live_clean.csv", 1.0);
  const std::string out2 = DiagnosticsPath("live_clean.jsonl");
  LiveProcess ok({"--fail-on", "warning", "-o", out2}, out2 + ".stdout", err);
  ASSERT_TRUE(ok.Write(ReadFile(clean)));
  ok.CloseInput();
  EXPECT_EQ(ok.Wait(), 0) << ReadFile(err);
  const std::vector<Json> clean_lines = ReadLines(out2);
  ASSERT_FALSE(clean_lines.empty());
  EXPECT_TRUE(clean_lines.back()["diagnostics"].empty()) << clean_lines.back()["diagnostics"].dump();
}

}  // namespace
