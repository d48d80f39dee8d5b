// heft excite, run as a user runs it: the trajectory file reads back and keeps the limits, the
// report's figures are those of the file, the default UR5e run halves the condition number.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_support.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/excitation_design.hpp"
#include "heft/sim/trajectory.hpp"

namespace {

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(CliExcite, DefaultUr5eRunWritesAFileWithinTheLimitsAndHalvesTheConditionNumber) {
  const std::string traj = Tmp("excite_ur5e.csv"), report = Tmp("excite_ur5e.json");
  const CliRun r = Heft("excite --robot ur5e -o " + traj + " --report " + report);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("condition number"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("baseline"), std::string::npos) << r.out;

  // The file: 10 s at 100 Hz, read back by FileTrajectory, within the UR5e's limits.
  const heft::RobotModel ur5e = heft::RobotPreset("ur5e");
  const heft::FileTrajectory file(traj, 6);
  EXPECT_EQ(file.rows(), 1001u);
  EXPECT_DOUBLE_EQ(file.duration(), 10.0);
  const heft::LimitUsage u = heft::EvaluateLimits(file, ur5e, 1e-3);
  std::printf("[ cli excite ] file: worst limit usage %.4f\n", u.worst);
  EXPECT_TRUE(u.Holds());
  heft::JointVector q, dq, ddq;
  file.Evaluate(0.0, q, dq, ddq);
  EXPECT_LT(dq.cwiseAbs().maxCoeff(), 1e-3);  // at rest at the start (to the spline's accuracy)

  // The report.
  std::ifstream f(report);
  const auto j = nlohmann::json::parse(f);
  for (const char* key : {"robot", "objective", "metric", "limits", "optimized", "baseline", "condition_number_ratio",
                          "optimizer", "evaluations"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  const double cond = j["optimized"]["metrics"]["condition_number"].get<double>();
  const double base = j["baseline"]["metrics"]["condition_number"].get<double>();
  const double ratio = j["condition_number_ratio"].get<double>();
  std::printf("[ cli excite ] condition number %.4g -> %.4g, ratio %.3f\n", base, cond, ratio);
  EXPECT_LE(ratio, 0.5);
  EXPECT_TRUE(j["optimized"]["limit_usage"]["holds"].get<bool>());
  EXPECT_EQ(j["optimized"]["limit_usage"]["velocity"].size(), 6u);
  // The figure is that of the file's motion (spline between 100 Hz samples): recomputed independently.
  const heft::Robot robot(ur5e);
  const heft::ExcitationMetrics m = heft::EvaluateExcitation(robot, file, 1000);
  EXPECT_NEAR(m.condition_number, cond, 0.02 * cond);
}

TEST(CliExcite, SameSeedSameFileByteForByte) {
  const std::string a = Tmp("excite_a.csv"), b = Tmp("excite_b.csv"), c = Tmp("excite_c.csv");
  const std::string opts = " --robot panda --harmonics 3 --samples 60 --max-evals 400 --starts 2 --rate 50 -q";
  ASSERT_EQ(Heft("excite" + opts + " --seed 3 -o " + a).code, 0);
  ASSERT_EQ(Heft("excite" + opts + " --seed 3 -o " + b).code, 0);
  ASSERT_EQ(Heft("excite" + opts + " --seed 4 -o " + c).code, 0);
  EXPECT_EQ(Slurp(a), Slurp(b));
  EXPECT_NE(Slurp(a), Slurp(c));
  EXPECT_TRUE(heft::EvaluateLimits(heft::FileTrajectory(a, 7), heft::RobotPreset("panda"), 1e-3).Holds());
}

TEST(CliExcite, UsageAndInputErrors) {
  const CliRun help = Heft("excite --help");
  EXPECT_EQ(help.code, 0);
  for (const char* word : {"--robot", "--harmonics", "--period", "--periods", "--objective", "--seed", "--max-evals",
                           "--report", "--ddq-max", "Exit codes"}) {
    EXPECT_NE(help.out.find(word), std::string::npos) << word;
  }
  EXPECT_EQ(Heft("excite -o " + Tmp("x.csv")).code, 2);             // --robot missing
  EXPECT_EQ(Heft("excite --robot ur5e").code, 2);                   // -o missing
  EXPECT_EQ(Heft("excite --robot ur5e --objective best -o x").code, 2);
  EXPECT_EQ(Heft("excite --robot ur5e --harmonics 1 -o x").code, 2);
  const CliRun bad = Heft("excite --robot nosuchrobot -o " + Tmp("x.csv"));
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("nosuchrobot"), std::string::npos) << bad.out;
  const CliRun unwritable = Heft("excite --robot panda --max-evals 10 -q -o /nonexistent/dir/t.csv");
  EXPECT_EQ(unwritable.code, 1);
  EXPECT_NE(unwritable.out.find("/nonexistent/dir/t.csv"), std::string::npos) << unwritable.out;
}

}  // namespace
