// `heft join`, run as a user runs it: a simulated UR5e log split into a 1 kHz wrench file and a
// 500 Hz joint file whose stamps are 17 ms early, joined with the estimated offset and estimated;
// the usage errors and bad input with file, line, column and field.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"

namespace {

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  return out;
}

/// Splits a joint-space log (t, fx..tz, q, dq, ddq) into a wrench file (every row) and a joint file
/// (every second row, stamps shifted by −latency: the joint clock runs `latency` ahead, so the
/// wrench stamps are late by `latency` against the joint stamps).
void SplitLog(const std::string& log, const std::string& wrench, const std::string& joints, double latency) {
  std::ifstream in(log);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = Split(line);
  std::ofstream w(wrench), j(joints);
  w << "t,fx,fy,fz,tx,ty,tz\n";
  j << "t";
  for (std::size_t c = 7; c < header.size(); ++c) j << "," << header[c];
  j << "\n";
  j.precision(17);
  for (int row = 0; std::getline(in, line); ++row) {
    const std::vector<std::string> f = Split(line);
    for (int c = 0; c < 7; ++c) w << (c ? "," : "") << f[c];
    w << "\n";
    if (row % 2 != 0) continue;
    j << std::strtod(f[0].c_str(), nullptr) - latency;
    for (std::size_t c = 7; c < f.size(); ++c) j << "," << f[c];
    j << "\n";
  }
}

double Number(const std::string& text, const std::string& after) {
  const std::size_t at = text.find(after);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(text.c_str() + at + after.size(), nullptr);
}

nlohmann::json JoinJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(CliJoin, EstimatedOffsetJoinsASplitLogThatEstimateReads) {
  const std::string log = Tmp("join_sim.csv"), truth = Tmp("join_truth.json");
  ASSERT_EQ(Heft("simulate --robot ur5e --payload hammer --grasp 0,0,0.15 --sensor nadeau-low --duration 10 -q -o " +
                 log + " --truth " + truth)
                .code,
            0);
  const std::string wrench = Tmp("join_wrench.csv"), joints = Tmp("join_joints.csv");
  SplitLog(log, wrench, joints, 0.017);

  const std::string joined = Tmp("join_joined.csv"), curve = Tmp("join_curve.csv");
  const CliRun run = Heft("join " + wrench + " " + joints + " --robot ur5e --estimate-offset --curve " + curve +
                          " -o " + joined);
  ASSERT_EQ(run.code, 0) << run.out;
  const double offset = Number(run.out, "estimated offset ");
  std::printf("%s", run.out.c_str());
  EXPECT_NEAR(offset, 0.017, 1e-4) << run.out;
  EXPECT_NE(run.out.find("interpolation cubic Hermite"), std::string::npos) << run.out;
  std::ifstream c(curve);
  std::string header;
  std::getline(c, header);
  EXPECT_EQ(header, "offset_s,residual,samples");

  std::ifstream jl(joined);
  std::getline(jl, header);
  EXPECT_EQ(header.rfind("t,fx,fy,fz,tx,ty,tz,q1,q2,q3,q4,q5,q6,dq1", 0), 0u) << header;

  const std::string est = Tmp("join_est.json"), est0 = Tmp("join_est0.json"), joined0 = Tmp("join_joined0.csv");
  ASSERT_EQ(Heft("estimate " + joined + " --robot ur5e -q -o " + est).code, 0);
  const CliRun zero = Heft("join " + wrench + " " + joints + " --robot ur5e --offset 0 -o " + joined0);
  ASSERT_EQ(zero.code, 0) << zero.out;
  EXPECT_NE(zero.out.find("offset 0.000000 s (given)"), std::string::npos) << zero.out;
  ASSERT_EQ(Heft("estimate " + joined0 + " --robot ur5e -q -o " + est0).code, 0);
  const nlohmann::json t = JoinJson(truth), e = JoinJson(est), e0 = JoinJson(est0);
  const auto inertia_error = [&](const nlohmann::json& r) {
    double num = 0, den = 0;
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double d = r["inertia_com"][i][k].get<double>() - t["inertia_com"][i][k].get<double>();
        num += d * d;
        den += t["inertia_com"][i][k].get<double>() * t["inertia_com"][i][k].get<double>();
      }
    }
    return std::sqrt(num / den);
  };
  const double mass_error = std::abs(e["mass"].get<double>() / t["mass"].get<double>() - 1);
  std::printf("hammer, 17 ms: mass error %.4f %%, inertia error %.3f %% (offset 0: %.4f %%, %.3f %%)\n",
              100 * mass_error, 100 * inertia_error(e),
              100 * std::abs(e0["mass"].get<double>() / t["mass"].get<double>() - 1), 100 * inertia_error(e0));
  EXPECT_LT(mass_error, 0.005);
  EXPECT_LT(inertia_error(e), 0.02);
  EXPECT_GT(inertia_error(e0), 2 * inertia_error(e));
}

TEST(CliJoin, BadInputNamesFileLineColumnAndField) {
  const std::string wrench = Tmp("join_bad_wrench.csv"), joints = Tmp("join_bad_joints.csv");
  std::ofstream(wrench) << "t,fx,fy,fz,tx,ty,tz\n0,0,0,1,0,0,0\n0.001,0,0,1,0,0,0\n";
  std::ofstream(joints) << "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n0.002,0,0,x1,0,0,0\n";
  const CliRun bad = Heft("join " + wrench + " " + joints + " -o " + Tmp("join_bad_out.csv"));
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find(joints + ":3:4: column 'q3': not a finite number: 'x1'"), std::string::npos) << bad.out;

  std::ofstream(joints) << "t,q1,q2,q3,q4,q5\n0,0,0,0,0,0\n";
  const CliRun dof = Heft("join " + wrench + " " + joints + " --robot ur5e -o " + Tmp("join_bad_out.csv"));
  EXPECT_EQ(dof.code, 1) << dof.out;
  EXPECT_NE(dof.out.find(joints + ":1: the robot has 6 joints but the header has 5 q column(s)"), std::string::npos)
      << dof.out;

  std::ofstream(wrench) << "t,fx,fy,fz,tx,ty\n";
  const CliRun missing = Heft("join " + wrench + " " + joints + " -o " + Tmp("join_bad_out.csv"));
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find(wrench + ":1: missing column(s) 'tz'"), std::string::npos) << missing.out;
}

TEST(CliJoin, UsageErrors) {
  const std::string w = Tmp("join_u_w.csv"), j = Tmp("join_u_j.csv"), o = Tmp("join_u_o.csv");
  std::ofstream(w) << "t,fx,fy,fz,tx,ty,tz\n0,0,0,1,0,0,0\n";
  std::ofstream(j) << "t,q1\n0,0\n";
  EXPECT_EQ(Heft("join " + w + " " + j + " --estimate-offset -o " + o).code, 2);  // needs --robot
  EXPECT_EQ(Heft("join " + w + " " + j + " --offset 0.01 --estimate-offset --robot ur5e -o " + o).code, 2);
  EXPECT_EQ(Heft("join " + w + " " + j + " --max-offset 0.1 -o " + o).code, 2);  // needs --estimate-offset
  EXPECT_EQ(Heft("join " + w + " " + j).code, 2);                                   // no -o
  // No overlap in time: nothing joined is a failure, not an empty log.
  std::ofstream(j) << "t,q1\n5,0\n5.002,0\n";
  const CliRun none = Heft("join " + w + " " + j + " -o " + o);
  EXPECT_EQ(none.code, 1) << none.out;
  EXPECT_NE(none.out.find("no wrench sample could be joined"), std::string::npos) << none.out;
}

}  // namespace
