// Simulate → log → estimate, end to end: determinism per seed, exact recovery from ideal sensors
// in both log frames, sensor rates, and what the report says.
#include "heft/sim/simulation.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

using test::SinesTrajectory;

RigidPayload Gripper() {
  std::mt19937_64 rng(23);
  return test::GripperClassPayload(rng);
}

double MaxRelativeError(const InertialParameters& estimate, const RigidPayload& truth) {
  const Vector10d phi = InertialParameters::FromMassComInertia(truth.mass, truth.p_SoCm_S, truth.I_Cm_S).vector();
  return (estimate.vector() - phi).cwiseAbs().maxCoeff() / phi.cwiseAbs().maxCoeff();
}

TEST(Simulation, SameSeedSameLogByteForByteAndAnotherSeedDiffers) {
  const RobotModel robot = RobotPreset("ur5e");
  const SinesTrajectory trajectory(6, 4, 2.0);
  SimulationOptions o;
  o.duration_s = 2.0;
  o.sensor = FtSensorPreset("nadeau-moderate");
  o.encoder = EncoderPreset("abs-20bit", 6);
  o.seed = 11;
  SimulateToLog(robot, Gripper(), trajectory, o, TestTmpPath("a.csv"));
  SimulateToLog(robot, Gripper(), trajectory, o, TestTmpPath("b.csv"));
  o.seed = 12;
  SimulateToLog(robot, Gripper(), trajectory, o, TestTmpPath("c.csv"));
  const std::string a = Slurp(TestTmpPath("a.csv")), b = Slurp(TestTmpPath("b.csv")), c = Slurp(TestTmpPath("c.csv"));
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Simulation, IdealJointLogGivesThePayloadBack) {
  const RobotModel robot = RobotPreset("ur5e");
  const RigidPayload truth = Gripper();
  SimulationOptions o;
  o.duration_s = 5.0;
  const SimulationReport report =
      SimulateToLog(robot, truth, SinesTrajectory(6, 5, 5.0), o, TestTmpPath("ideal_joint.csv"));
  EXPECT_EQ(report.steps, 5000u);
  EXPECT_EQ(report.rows, 5001u);
  EXPECT_EQ(report.torque_limit_hits, 0u);
  EXPECT_LT(report.max_tracking_error, 1e-6);  // an exact controller model
  LogEstimationOptions e;
  e.robot = robot;
  const EstimationResult r = EstimateFromLog(TestTmpPath("ideal_joint.csv"), e);
  EXPECT_EQ(r.samples_used, 5001u);
  EXPECT_LT(MaxRelativeError(r.phi, truth), 1e-9);
}

TEST(Simulation, IdealSensorFrameLogGivesThePayloadBack) {
  const RobotModel robot = RobotPreset("panda");
  const RigidPayload truth = Gripper();
  SimulationOptions o;
  o.duration_s = 5.0;
  o.frame = LogFrame::kSensor;
  SimulateToLog(robot, truth, SinesTrajectory(7, 6, 5.0), o, TestTmpPath("ideal_sensor.csv"));
  const EstimationResult r = EstimateFromLog(TestTmpPath("ideal_sensor.csv"), LogEstimationOptions{});
  EXPECT_LT(MaxRelativeError(r.phi, truth), 1e-9);
}

TEST(Simulation, SensorBiasComesBackWithTheSixteenParameterEstimate) {
  const RobotModel robot = RobotPreset("ur5e");
  const RigidPayload truth = Gripper();
  SimulationOptions o;
  o.duration_s = 5.0;
  o.sensor.bias << 1.5, -0.7, 3.0, 0.05, -0.02, 0.1;
  const SimulationReport report = SimulateToLog(robot, truth, SinesTrajectory(6, 7, 5.0), o, TestTmpPath("bias.csv"));
  EXPECT_EQ(report.initial_offset, o.sensor.bias);
  LogEstimationOptions e;
  e.robot = robot;
  e.bias = true;
  const EstimationResult r = EstimateFromLog(TestTmpPath("bias.csv"), e);
  ASSERT_TRUE(r.bias.has_value());
  EXPECT_LT((*r.bias - o.sensor.bias).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT(MaxRelativeError(r.phi, truth), 1e-8);
}

TEST(Simulation, SensorRateSetsTheRowsAndAWrongControllerModelIsReported) {
  const RobotModel robot = RobotPreset("ur5e");
  SimulationOptions o;
  o.duration_s = 3.0;
  o.sensor.rate_hz = 100.0;
  o.controller_payload_error = 0.2;
  const SimulationReport report =
      SimulateToLog(robot, Gripper(), SinesTrajectory(6, 8, 3.0), o, TestTmpPath("rate.csv"));
  EXPECT_EQ(report.rows, 301u);
  EXPECT_GT(report.max_tracking_error, 1e-5);  // 20 % payload error: the arm lags, and it is reported
  EXPECT_LT(report.max_tracking_error, 0.1);
}

TEST(Simulation, TruthJsonIsThePayloadFileFormat) {
  const RigidPayload truth = MountedPayload(FindWorkshopTool("Pliers"));
  SimulationReport report;
  report.initial_offset << 1, 2, 3, 4, 5, 6;
  const std::string path = TestTmpPath("truth.json");
  std::ofstream(path) << TruthJson(truth, report, "Pliers");
  const RigidPayload back = LoadPayloadJson(path);
  EXPECT_EQ(back.mass, truth.mass);
  EXPECT_EQ(back.p_SoCm_S, truth.p_SoCm_S);
  EXPECT_NE(Slurp(path).find("\"bias\""), std::string::npos);
}

TEST(Simulation, BadOptionsAreRefused) {
  const RobotModel robot = RobotPreset("ur5e");
  SimulationOptions o;
  EXPECT_THROW(SimulateToLog(robot, Gripper(), SinesTrajectory(7, 1, 1.0), o, TestTmpPath("x.csv")),
               std::invalid_argument);
  o.rate_hz = 20000;
  EXPECT_THROW(SimulateToLog(robot, Gripper(), SinesTrajectory(6, 1, 1.0), o, TestTmpPath("x.csv")),
               std::invalid_argument);
  o.rate_hz = 1000;
  o.sensor.rate_hz = 7000;
  EXPECT_THROW(SimulateToLog(robot, Gripper(), SinesTrajectory(6, 1, 1.0), o, TestTmpPath("x.csv")),
               std::invalid_argument);
}

}  // namespace
}  // namespace heft
