// heft spring as a user runs it: a sine log written with heft's nonlinear compliant model and the
// log writer, identified from the command line (sine and, from a stepped-sine log, sweep); errors for
// bad arguments and a log without motion.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <vector>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/sim/compliant_payload.hpp"

namespace {

constexpr double kG = 9.81;

heft::CompliantPayload Item() {
  heft::CompliantPayload p;
  p.tool.mass = 0.6;
  p.tool.p_SoCm_S = heft::Vec3(0.01, -0.005, 0.04);
  p.tool.I_Cm_S = heft::Vec3(4e-4, 5e-4, 3e-4).asDiagonal();
  p.pivot_S = heft::Vec3(0.005, 0.01, 0.08);
  p.mass = 0.9;
  p.com_A = heft::Vec3(0.0, 0.0, -0.12);
  p.inertia_com = heft::Vec3(2.1e-3, 1.7e-3, 8e-4).asDiagonal();
  p.stiffness = 1.5 * heft::Mat3::Identity();
  p.damping = 0.02 * heft::Mat3::Identity();
  return p;
}

/// A log of heft's nonlinear model under a translation along y with acceleration `accel_y(t)`,
/// `count` samples at step h, no noise; returns the log path.
template <class Accel>
std::string WriteLog(const std::string& name, Accel accel_y, int count, double h) {
  const heft::CompliantPayload p = Item();
  const std::string path = Tmp(name);
  heft::LogWriterOptions o;
  o.motion = heft::MotionColumns::kSpecificForce;
  heft::LogWriter writer(path, o);
  heft::CompliantItemState x;
  const auto motion = [&](double t) {
    heft::SensorMotion m;
    m.specific_force_S = heft::Vec3(0.0, accel_y(t), kG);
    return m;
  };
  for (int i = 0; i < count; ++i) {
    const double t = i * h;
    const heft::SensorMotion m = motion(t);
    const heft::Vec6 F = heft::EvaluateCompliant(p, x, m).F_S;
    writer.Write(t, F, m.specific_force_S, heft::Vec3::Zero(), m.w_WS_S, m.alpha_WS_S);
    x = heft::StepCompliantItemRk4(p, x, m, motion(t + 0.5 * h), motion(t + h), h);
  }
  return path;
}

/// 40 s at 1 kHz of a sine of amplitude `amp` along y at `w` (rad/s), no noise.
std::string WriteSineLog(const std::string& name, double amp, double w) {
  return WriteLog(name, [amp, w](double t) { return -amp * w * w * std::sin(w * t); }, 40000, 1e-3);
}

double TrueNaturalFrequency() {
  // ω0 = √((k + m·g·c)/I_xx) with I_xx about the pivot = 2.1e-3 + 0.9·0.12².
  const double I = 2.1e-3 + 0.9 * 0.12 * 0.12;
  return std::sqrt((1.5 + 0.9 * kG * 0.12) / I);
}

std::string WriteTool() {
  const std::string path = Tmp("spring_tool.json");
  std::ofstream(path) << R"({"mass": 0.6, "com": [0.01, -0.005, 0.04],
    "inertia_com": [[4e-4, 0, 0], [0, 5e-4, 0], [0, 0, 3e-4]]})";
  return path;
}

TEST(CliSpring, SineLogGivesStiffnessDampingAndResonance) {
  const double w0 = TrueNaturalFrequency();
  const std::string log = WriteSineLog("spring_sine.csv", 0.001, w0);
  const std::string out = Tmp("spring_sine.json");
  const CliRun run = Heft("spring " + log + " --tool " + WriteTool() + " --pivot 0.005,0.01,0.08 -o " + out);
  ASSERT_EQ(run.code, 0) << run.out;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["stiffness"].get<double>(), 1.5, 0.05 * 1.5);
  EXPECT_NEAR(j["damping"].get<double>(), 0.02, 0.05 * 0.02);
  EXPECT_NEAR(j["natural_frequency_hz"].get<double>(), w0 / (2 * M_PI), 0.01 * w0 / (2 * M_PI));
  EXPECT_NEAR(j["item"]["mass"].get<double>(), 0.9, 0.02 * 0.9);
  EXPECT_TRUE(j["item"]["inertia_pivot"].is_null());
  EXPECT_TRUE(j.contains("quality_factor"));
  EXPECT_TRUE(j["std"].contains("stiffness"));
}

TEST(CliSpring, LogWithoutMotionAndBadArgumentsAreClearErrors) {
  const std::string log = WriteSineLog("spring_still.csv", 0.0, 9.0);
  const CliRun still = Heft("spring " + log + " --tool " + WriteTool() + " --pivot 0.005,0.01,0.08");
  EXPECT_EQ(still.code, 1) << still.out;
  EXPECT_NE(still.out.find("no sinusoidal excitation"), std::string::npos) << still.out;
  const CliRun pivot = Heft("spring " + log + " --tool " + WriteTool() + " --pivot 0.005,0.01");
  EXPECT_EQ(pivot.code, 1) << pivot.out;
  EXPECT_NE(pivot.out.find("--pivot"), std::string::npos) << pivot.out;
  const CliRun sweep = Heft("spring " + log + " --tool " + WriteTool() + " --pivot 0.005,0.01,0.08 --method sweep");
  EXPECT_EQ(sweep.code, 1) << sweep.out;
  EXPECT_NE(sweep.out.find("no sinusoidal excitation"), std::string::npos) << sweep.out;
  const CliRun method = Heft("spring " + log + " --tool " + WriteTool() + " --pivot 0,0,0.1 --method chirp");
  EXPECT_EQ(method.code, 2) << method.out;
}

TEST(CliSpring, SteppedSineLogWithMethodSweep) {
  // Five steps of 12 s at 0.9–1.1·ω0, each a whole number of periods starting at the crest.
  const double w0 = TrueNaturalFrequency();
  std::vector<double> w, t_start{0.0};
  for (double r : {0.9, 0.96, 1.0, 1.04, 1.1}) {
    w.push_back(r * w0);
    t_start.push_back(t_start.back() + std::round(12.0 * w.back() / (2 * M_PI)) * 2 * M_PI / w.back());
  }
  const auto accel = [&](double t) {
    std::size_t k = 0;
    while (k + 1 < w.size() && t >= t_start[k + 1]) ++k;
    return -0.001 * w[k] * w[k] * std::sin(M_PI / 2 + w[k] * (t - t_start[k]));
  };
  const std::string log = WriteLog("spring_sweep.csv", accel, static_cast<int>(t_start.back() * 500.0), 2e-3);
  const std::string out = Tmp("spring_sweep.json");
  const CliRun run =
      Heft("spring " + log + " --tool " + WriteTool() + " --pivot 0.005,0.01,0.08 --method sweep -o " + out);
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_NE(run.out.find("steps used    5"), std::string::npos) << run.out;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["method"], "sweep");
  EXPECT_NEAR(j["stiffness"].get<double>(), 1.5, 0.05 * 1.5);
  EXPECT_NEAR(j["damping"].get<double>(), 0.02, 0.05 * 0.02);
  EXPECT_NEAR(j["natural_frequency_hz"].get<double>(), w0 / (2 * M_PI), 0.01 * w0 / (2 * M_PI));
  EXPECT_NEAR(j["item"]["mass"].get<double>(), 0.9, 0.02 * 0.9);
  EXPECT_TRUE(j["item"]["inertia_pivot"].is_null());
  ASSERT_EQ(j["sweep_frequencies_hz"].size(), 5u);
  EXPECT_NEAR(j["sweep_frequencies_hz"][2].get<double>(), w0 / (2 * M_PI), 1e-3 * w0 / (2 * M_PI));
  EXPECT_TRUE(j["std"]["damping"].is_number());
}

/// `heft simulate --robot ur5e --compliant ITEM --trajectory sine --sine-joint J --frame sensor` then
/// `heft spring --method time`: the base (J = 1) and the wrist (J = 5) turning. The item hangs beside
/// the pivot (the sensor's z axis is horizontal in the UR5e's rest pose), so it sags on its spring
/// and starts swinging from the relaxed spring. The time method must find the item, not a local
/// minimum (a plain search from the torque spectrum ends in ones 1000× above the noise here).
void ExpectUr5eSineJointIdentified(int joint, const std::string& frame = "sensor", bool estimate_pivot = false) {
  const std::string item = Tmp("spring_ur5e_item.json");
  std::ofstream(item) << R"({"pivot": [0, 0, 0.05], "stiffness": 0.5, "damping": 0.01,
    "item": {"mass": 0.25, "com": [0, 0, -0.05], "inertia_pivot": [7e-4, 0, 0, 7e-4, 0, 1e-4]}})";
  const std::string tool = Tmp("spring_ur5e_tool.json");
  std::ofstream(tool) << R"({"mass": 0.5, "com": [0, 0, 0.03],
    "inertia_com": [[4e-4, 0, 0], [0, 4e-4, 0], [0, 0, 3e-4]]})";
  const std::string log = Tmp("spring_ur5e_sine" + std::to_string(joint) + frame + ".csv");
  const CliRun sim = Heft("simulate --robot ur5e --payload " + tool + " --compliant " + item +
                          " --trajectory sine --sine-joint " + std::to_string(joint) +
                          " --frame " + frame + " --rate 250 --duration 12 -q -o " + log);
  ASSERT_EQ(sim.code, 0) << sim.out;
  const std::string out = Tmp("spring_ur5e_sine" + std::to_string(joint) + frame + ".json");
  if (frame == "joint") {
    const CliRun no_robot = Heft("spring " + log + " --tool " + tool + " --pivot 0,0,0.05 --method time");
    EXPECT_EQ(no_robot.code, 1) << no_robot.out;
    EXPECT_NE(no_robot.out.find("needs a robot model (--robot)"), std::string::npos) << no_robot.out;
  }
  const CliRun run = Heft("spring " + log + " --tool " + tool +
                          (estimate_pivot ? " --pivot estimate" : " --pivot 0,0,0.05") + " --method time -o " + out +
                          (frame == "joint" ? " --robot ur5e" : ""));
  ASSERT_EQ(run.code, 0) << run.out;
  if (frame == "joint") EXPECT_NE(run.out.find("joint-space log through ur5e's kinematics"), std::string::npos) << run.out;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["stiffness"].get<double>(), 0.5, 0.02 * 0.5) << run.out;
  EXPECT_NEAR(j["damping"].get<double>(), 0.01, 0.05 * 0.01) << run.out;
  EXPECT_NEAR(j["item"]["mass"].get<double>(), 0.25, 0.02 * 0.25) << run.out;
  const heft::Vec3 com(j["item"]["com"][0].get<double>(), j["item"]["com"][1].get<double>(),
                       j["item"]["com"][2].get<double>());
  EXPECT_LT((com - heft::Vec3(0, 0, -0.05)).norm(), 0.002) << run.out;
  if (estimate_pivot) {
    EXPECT_TRUE(j["pivot_estimated"].get<bool>());
    const heft::Vec3 pivot(j["pivot"][0].get<double>(), j["pivot"][1].get<double>(), j["pivot"][2].get<double>());
    EXPECT_LT((pivot - heft::Vec3(0, 0, 0.05)).norm(), 0.002) << run.out;
    EXPECT_TRUE(j["std"]["pivot"][0].is_number());
  }
}

TEST(CliSpring, TimeMethodFindsTheItemWhenTheUr5eBaseTurns) { ExpectUr5eSineJointIdentified(1); }

TEST(CliSpring, TimeMethodFindsTheItemWhenTheUr5eWristTurns) { ExpectUr5eSineJointIdentified(5); }

TEST(CliSpring, JointSpaceLogThroughTheRobotGivesTheSensorFrameResult) { ExpectUr5eSineJointIdentified(1, "joint"); }

/// The pivot estimated with the rest, within 2 mm, when the base turns.
TEST(CliSpring, PivotEstimatedWithTheRestWhenTheUr5eBaseTurns) { ExpectUr5eSineJointIdentified(1, "sensor", true); }

/// `heft estimate` on a log of a swinging item (the UR5e's base turning, the item 10 cm
/// beside its pivot, Q ≈ 7, Nadeau et al.'s low noise) raises `swinging` naming heft spring; on the
/// same motion with the tool alone it does not.
TEST(CliSpring, EstimateRaisesSwingingOnASwingingItemAndNotOnARigidOne) {
  const std::string item = Tmp("spring_swinging_item.json");
  std::ofstream(item) << R"({"pivot": [0, 0, 0.1], "stiffness": 0.5, "damping": 0.005,
    "item": {"mass": 0.25, "com": [0, 0, -0.1], "inertia_pivot": [2.6e-3, 0, 0, 2.6e-3, 0, 1e-4]}})";
  const std::string tool = Tmp("spring_swinging_tool.json");
  std::ofstream(tool) << R"({"mass": 0.5, "com": [0, 0, 0.03],
    "inertia_com": [[4e-4, 0, 0], [0, 4e-4, 0], [0, 0, 3e-4]]})";
  for (const bool compliant : {true, false}) {
    const std::string log = Tmp(compliant ? "spring_swinging.csv" : "spring_rigid.csv");
    const CliRun sim = Heft("simulate --robot ur5e --payload " + tool + (compliant ? " --compliant " + item : "") +
                            " --trajectory sine --sine-joint 1 --sensor nadeau-low --duration 12 -q -o " + log);
    ASSERT_EQ(sim.code, 0) << sim.out;
    const std::string out = Tmp(compliant ? "spring_swinging.json" : "spring_rigid.json");
    const CliRun run = Heft("estimate " + log + " --robot ur5e -o " + out);
    ASSERT_EQ(run.code, 0) << run.out;
    std::ifstream in(out);
    const nlohmann::json j = nlohmann::json::parse(in);
    bool swinging = false;
    for (const auto& d : j["diagnostics"]) {
      if (d["code"] == "swinging") {
        swinging = true;
        EXPECT_NE(d["remedy"].get<std::string>().find("heft spring"), std::string::npos) << d.dump();
      }
    }
    EXPECT_EQ(swinging, compliant) << run.out;
    if (compliant) EXPECT_NE(run.out.find("heft spring"), std::string::npos) << run.out;
  }
}

/// A heavily damped item (Q ≈ 1.9, 5 cm below its pivot) that leans with the tilt rather than swings:
/// `swinging` does not see it (the rigid fit follows the lean), but the rigid fit's estimate is far from
/// physical, and `projection_large` then names `heft spring` among its causes.
TEST(CliSpring, EstimateOnALeaningItemNamesHeftSpring) {
  const std::string item = Tmp("spring_leaning_item.json");
  std::ofstream(item) << R"({"pivot": [0, 0, 0.05], "stiffness": 0.5, "damping": 0.01,
    "item": {"mass": 0.25, "com": [0, 0, -0.05], "inertia_pivot": [7e-4, 0, 0, 7e-4, 0, 1e-4]}})";
  const std::string tool = Tmp("spring_leaning_tool.json");
  std::ofstream(tool) << R"({"mass": 0.5, "com": [0, 0, 0.03],
    "inertia_com": [[4e-4, 0, 0], [0, 4e-4, 0], [0, 0, 3e-4]]})";
  const std::string log = Tmp("spring_leaning.csv");
  const CliRun sim = Heft("simulate --robot ur5e --payload " + tool + " --compliant " + item +
                          " --trajectory sine --sine-joint 1 --sensor nadeau-low --duration 12 -q -o " + log);
  ASSERT_EQ(sim.code, 0) << sim.out;
  const std::string out = Tmp("spring_leaning.json");
  const CliRun run = Heft("estimate " + log + " --robot ur5e -o " + out);
  ASSERT_EQ(run.code, 0) << run.out;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  bool named = false;
  for (const auto& d : j["diagnostics"]) {
    if (d["code"] == "projection_large") named = d["remedy"].get<std::string>().find("heft spring") != std::string::npos;
  }
  EXPECT_TRUE(named) << j["diagnostics"].dump();
}

}  // namespace
