// A drifting sensor offset through the command line: heft simulate --sensor-drift writes the log,
// heft estimate --bias names the drift (offset_drift, with --bias-drift as the remedy) and
// heft estimate --bias-drift estimates it (bias_drift in the JSON, no offset_drift).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_support.hpp"

namespace {

using nlohmann::json;

json ReadJsonDrift(const std::string& path) {
  std::ifstream f(path);
  if (!f) {
    ADD_FAILURE() << "no result file " << path;
    return json::object();
  }
  return json::parse(f);
}

const json* FindDiagnostic(const json& j, const std::string& code) {
  if (!j.contains("diagnostics")) return nullptr;
  for (const json& d : j["diagnostics"]) {
    if (d.value("code", "") == code) return &d;
  }
  return nullptr;
}

TEST(DriftCli, ADriftingFzIsNamedAndEstimated) {
  const std::string log = Tmp("drift_fz.csv"), truth = Tmp("drift_fz_truth.json");
  const CliRun sim = Heft("simulate --robot ur5e --payload hammer --sensor nadeau-low --sensor-bias 1,0.5,-0.8,0.02,0.01,-0.03 "
                          "--sensor-drift 0,0,0.1,0,0,0 --duration 20 --trajectory stop-and-go -o " + log + " --truth " + truth);
  ASSERT_EQ(sim.code, 0) << sim.out;
  const json t = ReadJsonDrift(truth);

  const std::string plain_path = Tmp("drift_fz_plain.json");
  const CliRun plain = Heft("estimate " + log + " --robot ur5e --bias -o " + plain_path);
  ASSERT_EQ(plain.code, 0) << plain.out;
  EXPECT_NE(plain.out.find("warning [offset_drift]"), std::string::npos) << plain.out;
  EXPECT_NE(plain.out.find("--bias-drift"), std::string::npos) << plain.out;
  const json p = ReadJsonDrift(plain_path);
  const json* d = FindDiagnostic(p, "offset_drift");
  ASSERT_NE(d, nullptr) << p["diagnostics"].dump();
  EXPECT_EQ((*d)["channels"], json::array({"fz"}));
  EXPECT_EQ((*d)["severity"], "warning");
  EXPECT_EQ(p.count("bias_drift"), 0u);

  const std::string drift_path = Tmp("drift_fz_model.json");
  const CliRun drift = Heft("estimate " + log + " --robot ur5e --bias-drift -o " + drift_path);
  ASSERT_EQ(drift.code, 0) << drift.out;
  EXPECT_NE(drift.out.find("bias force rate"), std::string::npos) << drift.out;
  const json r = ReadJsonDrift(drift_path);
  EXPECT_EQ(FindDiagnostic(r, "offset_drift"), nullptr) << r["diagnostics"].dump();
  ASSERT_TRUE(r.contains("bias_drift"));
  const double rate = r["bias_drift"]["rate"]["force"][2].get<double>();
  const double rate_std = r["bias_drift"]["std"]["force"][2].get<double>();
  EXPECT_NEAR(rate, 0.1, 5 * rate_std + 1e-4);
  // bias holds at t_ref: the offset at the first reading (the truth's) plus the drift since.
  const double t_ref = r["bias_drift"]["t_ref"].get<double>();
  EXPECT_NEAR(t_ref, 10.0, 0.1);
  EXPECT_NEAR(r["bias"]["force"][2].get<double>(), t["bias"]["force"][2].get<double>() + 0.1 * t_ref, 0.01);
  EXPECT_NEAR(r["mass"].get<double>(), t["mass"].get<double>(), 0.005 * t["mass"].get<double>());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r["com"][k].get<double>(), t["com"][k].get<double>(), 1e-3) << k;
}

TEST(DriftCli, BiasDriftIsRefusedWhereItDoesNotApply) {
  const std::string log = Tmp("drift_refused.csv");
  ASSERT_EQ(Heft("simulate --robot ur5e --payload hammer --duration 2 -o " + log).code, 0);
  const CliRun rls = Heft("estimate " + log + " --robot ur5e --bias-drift --method rls -q");
  EXPECT_EQ(rls.code, 1) << rls.out;
  EXPECT_NE(rls.out.find("--bias-drift applies to --method batch"), std::string::npos) << rls.out;
  const CliRun detect = Heft("estimate " + log + " --robot ur5e --bias-drift --detect-changes -q");
  EXPECT_NE(detect.code, 0) << detect.out;
  EXPECT_NE(detect.out.find("--bias-drift and --detect-changes"), std::string::npos) << detect.out;
}

// Static poses (the measured 24 poses of tests/data) take constant offsets: --bias-drift is not
// applied there, and the summary says so instead of passing the constant offsets off as the model.
TEST(DriftCli, BiasDriftOnStaticPosesSaysItIsNotApplied) {
  const std::string log = std::string(HEFT_SOURCE_DIR) + "/tests/data/kuka_lbr_med_ati_gamma/static_24_poses.csv";
  const std::string out = Tmp("drift_static.json");
  const CliRun r = Heft("estimate " + log + " --wrench-sign -1 --bias-drift -o " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("--bias-drift is not applied to static poses"), std::string::npos) << r.out;
  const json j = ReadJsonDrift(out);
  EXPECT_EQ(j.count("bias_drift"), 0u);
  bool warned = false;
  for (const json& w : j.value("warnings", json::array())) warned = warned || w.get<std::string>().find("--bias-drift") != std::string::npos;
  EXPECT_TRUE(warned) << j.value("warnings", json::array()).dump();
  const CliRun plain = Heft("estimate " + log + " --wrench-sign -1 --bias");
  EXPECT_EQ(plain.out.find("--bias-drift is not applied"), std::string::npos) << plain.out;
}

}  // namespace
