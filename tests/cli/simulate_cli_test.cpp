// `heft simulate`, run as a user runs it: the README's simulate → estimate recipe, byte-identical
// logs per seed, sensor-frame logs, a compliant item, and the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli/cli_support.hpp"
#include "heft/robot/robot_loader.hpp"

namespace {

std::string FileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json Json(const std::string& path) { return nlohmann::json::parse(FileText(path)); }

TEST(CliSimulate, SimulateThenEstimateRecoversTheTool) {
  const std::string log = Tmp("sim_recipe.csv"), truth = Tmp("sim_recipe_truth.json"), est = Tmp("sim_recipe_est.json");
  const CliRun sim = Heft("simulate --robot ur5e --payload hammer --grasp 0,0,0.15 --duration 6 -o " + log +
                          " --truth " + truth);
  ASSERT_EQ(sim.code, 0) << sim.out;
  EXPECT_NE(sim.out.find("6001 rows"), std::string::npos) << sim.out;
  const CliRun run = Heft("estimate " + log + " --robot ur5e -q -o " + est);
  ASSERT_EQ(run.code, 0) << run.out;
  const nlohmann::json t = Json(truth), e = Json(est);
  EXPECT_NEAR(e["mass"].get<double>(), t["mass"].get<double>(), 1e-9 * t["mass"].get<double>());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e["com"][i].get<double>(), t["com"][i].get<double>(), 1e-9);
}

// Every built-in robot by name: listed in the --help of the commands that take --robot, and accepted
// by simulate and estimate, which recover the tool from its noise-free joint-space log.
TEST(CliSimulate, EveryPresetIsListedAndSimulatesAndEstimates) {
  const std::vector<std::string> presets = heft::RobotPresetNames();
  ASSERT_GE(presets.size(), 5u);
  for (const char* command : {"estimate", "simulate", "excite", "poses", "compensate", "join", "demo"}) {
    const CliRun help = Heft(std::string(command) + " --help");
    ASSERT_EQ(help.code, 0) << help.out;
    for (const std::string& name : presets) {
      EXPECT_NE(help.out.find(name), std::string::npos) << command << " --help does not list " << name;
    }
  }
  // simulate --help says where each preset's link inertias come from, and which are not the maker's.
  const CliRun simulate_help = Heft("simulate --help");
  const std::size_t from = simulate_help.out.find("link inertias"), to = simulate_help.out.find("Sources:", from);
  ASSERT_NE(to, std::string::npos) << simulate_help.out;
  std::string inertia_note = simulate_help.out.substr(from, to - from);
  std::replace(inertia_note.begin(), inertia_note.end(), '\n', ' ');
  for (const std::string& name : presets) {
    EXPECT_NE(inertia_note.find(" " + name), std::string::npos) << "no inertia source for " << name << ": " << inertia_note;
  }
  EXPECT_NE(simulate_help.out.find("iiwa7, iiwa14: NOT KUKA's"), std::string::npos) << simulate_help.out;
  const CliRun unknown = Heft("estimate " + Tmp("none.csv") + " --robot ur7");
  EXPECT_EQ(unknown.code, 1) << unknown.out;  // a bad model is bad input (docs/cli.md, exit codes)
  for (const std::string& name : presets) EXPECT_NE(unknown.out.find(name), std::string::npos) << unknown.out;
  for (const std::string& name : presets) {
    SCOPED_TRACE(name);
    const std::string log = Tmp("preset_" + name + ".csv"), truth = Tmp("preset_" + name + "_truth.json"),
                      est = Tmp("preset_" + name + "_est.json");
    const CliRun sim = Heft("simulate --robot " + name + " --payload hammer --grasp 0,0,0.15 --duration 6 -q -o " +
                            log + " --truth " + truth);
    ASSERT_EQ(sim.code, 0) << sim.out;
    const CliRun run = Heft("estimate " + log + " --robot " + name + " -q -o " + est);
    ASSERT_EQ(run.code, 0) << run.out;
    const nlohmann::json t = Json(truth), e = Json(est);
    EXPECT_EQ(e["robot"]["name"], name);
    EXPECT_NEAR(e["mass"].get<double>(), t["mass"].get<double>(), 1e-9 * t["mass"].get<double>());
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e["com"][i].get<double>(), t["com"][i].get<double>(), 1e-9);
  }
}

TEST(CliSimulate, SameSeedSameLogByteForByte) {
  const std::string args = "simulate --robot panda --payload adjustable-wrench --sensor nadeau-high --encoder abs-20bit "
                           "--sensor-bias 0.5,0,0,0,0.01,0 --duration 2 -q -o ";
  ASSERT_EQ(Heft(args + Tmp("sim_seed_a.csv") + " --seed 7").code, 0);
  ASSERT_EQ(Heft(args + Tmp("sim_seed_b.csv") + " --seed 7").code, 0);
  ASSERT_EQ(Heft(args + Tmp("sim_seed_c.csv") + " --seed 8").code, 0);
  const std::string a = FileText(Tmp("sim_seed_a.csv"));
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, FileText(Tmp("sim_seed_b.csv")));
  EXPECT_NE(a, FileText(Tmp("sim_seed_c.csv")));
}

TEST(CliSimulate, SensorFrameLogWithAnImuIsEstimable) {
  const std::string log = Tmp("sim_imu.csv"), truth = Tmp("sim_imu_truth.json"), est = Tmp("sim_imu_est.json");
  ASSERT_EQ(Heft("simulate --robot ur5e --payload c-clamp --frame sensor --imu bmi088-calibrated --sensor nadeau-low "
                 "--duration 20 -q -o " + log + " --truth " + truth)
                .code,
            0);
  std::ifstream in(log);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz");
  const CliRun run = Heft("estimate " + log + " -q -o " + est);
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_NEAR(Json(est)["mass"].get<double>(), Json(truth)["mass"].get<double>(), 0.01 * Json(truth)["mass"].get<double>());
}

TEST(CliSimulate, CompliantItemRunsAndItsTruthIsAnItemFile) {
  const std::string item = Tmp("sim_item.json"), log = Tmp("sim_item.csv"), truth = Tmp("sim_item_truth.json");
  std::ofstream(item) << R"({"pivot": [0, 0, 0.12], "stiffness": 2.0, "damping": 0.02,
    "item": {"mass": 0.4, "com": [0, 0, -0.08], "inertia_pivot": [0.0032, 0, 0, 0.0032, 0, 0.0004]}})";
  const CliRun sim = Heft("simulate --robot ur5e --payload screwdriver --compliant " + item +
                          " --trajectory sine --sine-frequency 0.8 --duration 4 -o " + log + " --truth " + truth);
  ASSERT_EQ(sim.code, 0) << sim.out;
  const nlohmann::json t = Json(truth);
  EXPECT_EQ(t["item"]["mass"].get<double>(), 0.4);
  EXPECT_EQ(t["stiffness"][0][0].get<double>(), 2.0);
  EXPECT_TRUE(t.contains("inertia_com"));
  // The item file written as truth is itself a valid item file.
  EXPECT_EQ(Heft("simulate --robot ur5e --payload screwdriver --compliant " + truth + " --duration 1 -q -o " +
                 Tmp("sim_item2.csv"))
                .code,
            0);
}

TEST(CliSimulate, ErrorsAreNamed) {
  const CliRun tool = Heft("simulate --robot ur5e --payload spanner -o " + Tmp("x.csv"));
  EXPECT_EQ(tool.code, 1);
  EXPECT_NE(tool.out.find("unknown workshop tool 'spanner'"), std::string::npos) << tool.out;
  const CliRun grasp = Heft("simulate --robot ur5e --payload hammer --grasp 0,0 -o " + Tmp("x.csv"));
  EXPECT_EQ(grasp.code, 1);
  EXPECT_NE(grasp.out.find("--grasp"), std::string::npos) << grasp.out;
  const CliRun sensor = Heft("simulate --robot ur5e --payload hammer --sensor jr3 -o " + Tmp("x.csv"));
  EXPECT_EQ(sensor.code, 1);
  EXPECT_NE(sensor.out.find("robotiq-ft300"), std::string::npos) << sensor.out;
  const CliRun file = Heft("simulate --robot ur5e --payload " + Tmp("missing.json") + " -o " + Tmp("x.csv"));
  EXPECT_EQ(file.code, 1);
  EXPECT_NE(file.out.find("cannot open payload file"), std::string::npos) << file.out;
  EXPECT_EQ(Heft("simulate --payload hammer -o " + Tmp("x.csv")).code, 2);  // --robot is required
  // A number beyond double range in an item file (or a payload file) names the file.
  const std::string huge = Tmp("sim_item_huge.json");
  std::ofstream(huge) << R"({"pivot": [0, 0, 1e400], "stiffness": 2.0, "damping": 0.02,
    "item": {"mass": 0.4, "com": [0, 0, -0.08], "inertia_pivot": [0.0032, 0, 0, 0.0032, 0, 0.0004]}})";
  const CliRun item = Heft("simulate --robot ur5e --payload screwdriver --compliant " + huge + " -o " + Tmp("x.csv"));
  EXPECT_EQ(item.code, 1) << item.out;
  EXPECT_NE(item.out.find(huge + ": not valid JSON"), std::string::npos) << item.out;
  const std::string payload = Tmp("sim_payload_huge.json");
  std::ofstream(payload) << R"({"mass": 1e400, "com": [0, 0, 0.1], "inertia_com": [1e-3, 0, 0, 1e-3, 0, 1e-3]})";
  const CliRun pay = Heft("simulate --robot ur5e --payload " + payload + " -o " + Tmp("x.csv"));
  EXPECT_EQ(pay.code, 1) << pay.out;
  EXPECT_NE(pay.out.find(payload + ": not valid JSON"), std::string::npos) << pay.out;
}

}  // namespace
