// Joint-space logs end to end, against heft's own forward model (the MuJoCo version of this is in
// tests/oracle): exact recovery with logged derivatives, derived derivatives, and the errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "heft/io/csv_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

/// A UR5e-like 6-joint arm in standard DH with rough link masses (the presets are tested elsewhere).
RobotModel SixJointArm() {
  RobotModel m;
  m.name = "test-arm";
  m.convention = DhConvention::kStandard;
  const double pi = std::numbers::pi;
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double alpha[6] = {pi / 2, 0, 0, pi / 2, -pi / 2, 0};
  const double mass[6] = {3.7, 8.0, 2.8, 1.4, 1.3, 0.37};
  for (int i = 0; i < 6; ++i) {
    LinkParameters l;
    l.a = a[i];
    l.d = d[i];
    l.alpha = alpha[i];
    l.mass = mass[i];
    l.com = Vec3(a[i] / 2, 0.01, 0.02);
    l.inertia_com = Vec3(0.01, 0.012, 0.008).asDiagonal();
    m.links.push_back(l);
  }
  return m;
}

RigidPayload PayloadJointLogEstimation() {
  RigidPayload p;
  p.mass = 1.4;
  p.p_SoCm_S = Vec3(0.01, -0.02, 0.06);
  std::mt19937_64 rng(5);
  const Mat3 R = test::RandomRotation(rng);
  p.I_Cm_S = R * Vec3(6e-3, 4e-3, 3e-3).asDiagonal() * R.transpose();
  return p;
}

struct Errors {
  double mass, com, inertia;
};
Errors ErrorsOf(const EstimationResult& r, const RigidPayload& p) {
  return {std::abs(r.phi.mass() - p.mass) / p.mass, (r.phi.com() - p.p_SoCm_S).norm(),
          (r.phi.inertia_com() - p.I_Cm_S).norm() / p.I_Cm_S.norm()};
}

LogEstimationOptions WithRobot(const RobotModel& m) {
  LogEstimationOptions o;
  o.robot = m;
  return o;
}

TEST(JointLogEstimation, ExactDerivativesRecoverTheParametersTo1e8) {
  const Robot robot(SixJointArm());
  const RigidPayload payload = PayloadJointLogEstimation();
  test::JointLogOptions lo;
  lo.duration_s = 10;
  lo.rate_hz = 500;
  lo.write_dq = lo.write_ddq = true;
  const std::string path = TestTmpPath("exact.csv");
  test::WriteJointLog(path, robot, payload, test::JointTrajectory(6, 1), lo);
  const EstimationResult r = EstimateFromLog(path, WithRobot(robot.model()));
  EXPECT_FALSE(r.filtered);
  EXPECT_EQ(r.robot, "test-arm");
  EXPECT_LT((r.phi.vector() - test::ParametersOf(payload).vector()).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(JointLogEstimation, PositionsOnlyWithEncoderNoise) {
  const Robot robot(SixJointArm());
  const RigidPayload payload = PayloadJointLogEstimation();
  for (double sigma_q : {0.0, 1e-5}) {
    test::JointLogOptions lo;
    lo.sigma_q = sigma_q;
    lo.sigma_force = 0.05;
    lo.sigma_torque = 0.0025;
    const std::string path = TestTmpPath("positions.csv");
    test::WriteJointLog(path, robot, payload, test::JointTrajectory(6, 2), lo);
    const EstimationResult r = EstimateFromLog(path, WithRobot(robot.model()));
    EXPECT_TRUE(r.derived_joint_velocity);
    EXPECT_TRUE(r.derived_joint_acceleration);
    const Errors e = ErrorsOf(r, payload);
    std::printf("[ joint log, q only, encoder noise %g ] mass %.4f %%  com %.3f mm  inertia %.3f %%\n", sigma_q,
                100 * e.mass, 1000 * e.com, 100 * e.inertia);
    EXPECT_LT(e.mass, 0.005);
    EXPECT_LT(e.com, 0.001);
    EXPECT_LT(e.inertia, 0.02);
  }
}

TEST(JointLogEstimation, JointCountMustMatchTheRobot) {
  const Robot robot(SixJointArm());
  const std::string path = TestTmpPath("count.csv");
  std::ofstream(path) << "t,fx,fy,fz,tx,ty,tz,q1,q2,q3,q4,q5\n0,0,0,0,0,0,0,0,0,0,0,0\n";
  try {
    (void)EstimateFromLog(path, WithRobot(robot.model()));
    FAIL();
  } catch (const LogFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("joint columns q1..q5 but the robot has 6 joints"), std::string::npos)
        << e.what();
  }
  try {
    (void)EstimateFromLog(path, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("needs a robot model (--robot)"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "t,fx,fy,fz,tx,ty,tz,q1,q2,q3,q4,q5,q6,dq1,dq2\n";
  EXPECT_THROW(EstimateFromLog(path, WithRobot(robot.model())), LogFormatError);
}

}  // namespace
}  // namespace heft
