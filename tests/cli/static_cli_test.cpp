// heft estimate on static-pose logs (detected, or --static), "not determined" in the summary and
// the JSON, heft export's warning, and heft poses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "cli/cli_support.hpp"

namespace {

/// A sensor-frame log of seven static poses, one row each, as a real sensor logs them: s and w
/// (w at gyro noise), no dw, rows seconds apart; a 1.37 kg payload with offsets, Nadeau et al.'s
/// low noise.
std::string WriteSevenPoseLog(const std::string& name) {
  const std::string path = Tmp(name);
  std::ofstream out(path);
  out << "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n";
  const double m = 1.37, c[3] = {0.004, -0.011, 0.052};
  const double b[6] = {1.5, -2.0, 3.0, 0.04, -0.06, 0.08};
  const double dirs[7][3] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0.577, 0.577, 0.577}};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  char buf[512];
  for (int k = 0; k < 7; ++k) {
    const double n = std::sqrt(dirs[k][0] * dirs[k][0] + dirs[k][1] * dirs[k][1] + dirs[k][2] * dirs[k][2]);
    const double s[3] = {9.81 * dirs[k][0] / n, 9.81 * dirs[k][1] / n, 9.81 * dirs[k][2] / n};
    double w[6] = {m * s[0], m * s[1], m * s[2], m * (c[1] * s[2] - c[2] * s[1]), m * (c[2] * s[0] - c[0] * s[2]),
                   m * (c[0] * s[1] - c[1] * s[0])};
    for (int i = 0; i < 6; ++i) w[i] += b[i] + (i < 3 ? 0.05 : 0.0025) * normal(rng);
    std::snprintf(buf, sizeof buf, "%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.3g,%.3g,%.3g\n", 4 * k, w[0], w[1],
                  w[2], w[3], w[4], w[5], s[0] + 0.025 * normal(rng), s[1] + 0.025 * normal(rng),
                  s[2] + 0.025 * normal(rng), 0.002 * normal(rng), 0.002 * normal(rng), 0.002 * normal(rng));
    out << buf;
  }
  return path;
}

// The real 7-row static log was refused ("no sample could be used: 7 lost to the
// filter's start-up"); now it is detected as static and gives mass, COM and offsets, the inertia
// "not determined", in the summary and in the JSON (determined: false), and export warns.
TEST(StaticCli, SevenPoseLogIsDetectedAndTheInertiaIsNotDetermined) {
  const std::string log = WriteSevenPoseLog("seven_poses.csv");
  const std::string json = Tmp("seven_poses.json");
  for (const std::string& extra : {std::string(""), std::string(" --cutoff none"), std::string(" --static")}) {
    SCOPED_TRACE(extra);
    const CliRun r = Heft("estimate " + log + " --bias -o " + json + extra);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("inertia about COM      not determined"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("static poses"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("lost to the filter"), std::string::npos) << r.out;
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_NEAR(j["mass"].get<double>(), 1.37, 0.005 * 1.37);
    EXPECT_TRUE(j["determined"]["mass"].get<bool>());
    EXPECT_TRUE(j["determined"]["com"].get<bool>());
    EXPECT_TRUE(j["determined"]["bias"].get<bool>());
    EXPECT_FALSE(j["determined"]["inertia"].get<bool>());
    EXPECT_TRUE(j["inertia_com"].is_array());  // the key and its type stay
    ASSERT_TRUE(j["static_poses"].is_object());
    EXPECT_EQ(j["static_poses"]["poses"].get<int>(), 7);
    EXPECT_EQ(j["static_poses"]["detected"].get<bool>(), extra != " --static");
    bool info = false;
    for (const auto& d : j["diagnostics"]) {
      if (d["code"] == "not_excited") {
        info = true;
        EXPECT_EQ(d["severity"], "info");
      }
    }
    EXPECT_TRUE(info);
  }
  const CliRun e = Heft("export " + json + " --to urdf");
  EXPECT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("warning"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("inertia is not determined"), std::string::npos) << e.out;
}

// heft poses: the poses within the limits, written as CSV t,q1..q6, usable as static poses.
TEST(StaticCli, PosesCommandWritesPosesWithinTheLimits) {
  const std::string csv = Tmp("poses.csv");
  const CliRun r = Heft("poses --robot ur5e -n 6 --home 0,-1.57,1.57,-1.57,-1.57,0 -o " + csv);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("pose 6: q = ["), std::string::npos) << r.out;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,q1,q2,q3,q4,q5,q6");
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::stringstream ss(line);
    std::string field;
    int fields = 0;
    while (std::getline(ss, field, ',')) {
      const double v = std::stod(field);
      if (fields > 0) {
        EXPECT_LE(std::abs(v), 2 * 3.14159265358979 + 1e-9);
      }
      ++fields;
    }
    EXPECT_EQ(fields, 7);
  }
  EXPECT_EQ(rows, 6);
  EXPECT_EQ(Heft("poses --robot ur5e -n 3").code, 2);  // fewer than four: a usage error
  const CliRun help = Heft("poses --help");
  EXPECT_NE(help.out.find("D-optimal"), std::string::npos);
}

}  // namespace
