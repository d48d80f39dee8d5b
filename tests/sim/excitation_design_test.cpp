// Excitation design: the figures of merit against a direct SVD of the stacked regressor, the
// optimised UR5e trajectory against its random start, limits, determinism.
#include "heft/sim/excitation_design.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "heft/estimation/sample_check.hpp"
#include "heft/model/regressor.hpp"
#include "heft/robot/robot_loader.hpp"

namespace heft {
namespace {

TEST(ExcitationMetrics, MatchTheStackedRegressorsSvd) {
  const Robot robot(RobotPreset("ur5e"));
  FourierTrajectory traj = FourierTrajectory::Random(FourierSpec{6, 4, 6.0, 1}, JointVector::Zero(6), 5);
  ScaleToLimits(traj, robot.model(), 0.8);
  const int samples = 150;
  // Independent computation: stack every weighted 6×10 regressor into one tall matrix, scale its
  // columns to unit norm, take the ratio of extreme singular values.
  Eigen::MatrixXd Y(6 * samples, 10);
  RobotData data;
  JointVector q, dq, ddq;
  const Vec6 w = DefaultChannelSigma().cwiseInverse();
  for (int i = 0; i < samples; ++i) {
    traj.Evaluate(traj.duration() * i / samples, q, dq, ddq);
    Y.middleRows(6 * i, 6) = w.asDiagonal() * RigidRegressor(robot.SensorMotionFromJointState(q, dq, ddq, data).motion());
  }
  const Eigen::MatrixXd Yn = Y * Y.colwise().norm().cwiseInverse().asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Yn);
  const double cond = svd.singularValues()(0) / svd.singularValues()(9);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd_raw(Y);
  const double logdet = 2.0 * svd_raw.singularValues().array().log().sum() - 10.0 * std::log(samples);
  const ExcitationMetrics m = EvaluateExcitation(robot, traj, samples);
  std::printf("[ metrics ] condition number %.6g (SVD %.6g), log det %.6g (SVD %.6g)\n", m.condition_number, cond,
              m.log_determinant, logdet);
  EXPECT_NEAR(m.condition_number, cond, 1e-8 * cond);
  EXPECT_NEAR(m.log_determinant, logdet, 1e-8 * std::abs(logdet));
  // A robot at rest excites only mass and first moment: singular.
  const SineTrajectory still(JointVector::Zero(6), 0, 0.0, 1.0, 2.0, 0.5);
  const ExcitationMetrics s = EvaluateExcitation(robot, still, 50);
  EXPECT_FALSE(std::isfinite(s.condition_number) && s.condition_number < 1e12);
}

TEST(ExcitationDesign, HalvesTheUr5eConditionNumberWithinTheLimits) {
  const Robot robot(RobotPreset("ur5e"));
  const ExcitationOptions options;  // the defaults of `heft excite`
  const auto start = std::chrono::steady_clock::now();
  const ExcitationDesign d = DesignExcitation(robot, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double ratio = d.metrics.condition_number / d.baseline_metrics.condition_number;
  std::printf("[ excite ur5e ] baseline cond %.4g, log det %.4g; optimised cond %.4g, log det %.4g; ratio %.3f; "
              "%d evaluations (%s), %.1f s\n",
              d.baseline_metrics.condition_number, d.baseline_metrics.log_determinant, d.metrics.condition_number,
              d.metrics.log_determinant, ratio, d.evaluations, d.stop_reason.c_str(), seconds);
  std::printf("[ excite ur5e ] worst limit usage: optimised %.4f (pos %.3f vel %.3f acc %.3f), baseline %.4f\n",
              d.limits.worst, d.limits.position.maxCoeff(), d.limits.velocity.maxCoeff(),
              d.limits.acceleration.maxCoeff(), d.baseline_limits.worst);
  EXPECT_LE(ratio, 0.5);
  EXPECT_TRUE(d.limits.Holds());
  EXPECT_LE(d.limits.worst, 1.0 - options.limit_margin + 1e-9);
  // Independently of the design's own report: a much finer check of the limits, and the figure
  // recomputed from the trajectory.
  EXPECT_LE(EvaluateLimits(d.trajectory, robot.model(), 1e-4).worst, 1.0);
  EXPECT_NEAR(EvaluateExcitation(robot, d.trajectory, 1000).condition_number, d.metrics.condition_number,
              0.05 * d.metrics.condition_number);
  // The baseline is the fair comparison: the same limits, every joint using the same share.
  EXPECT_NEAR(d.baseline_limits.worst, 1.0 - options.limit_margin, 1e-6);
  // Rest at both ends.
  JointVector q, dq, ddq;
  d.trajectory.Evaluate(d.trajectory.duration(), q, dq, ddq);
  EXPECT_LT(dq.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(ddq.cwiseAbs().maxCoeff(), 1e-11);
}

// Other seeds, other baselines: the optimum lands near 1.1–1.2 (the floor is 1), so the ratio
// depends on how good the random start already was. Seed 5's start is among the best seen.
TEST(ExcitationDesign, ImprovesOtherSeedsToo) {
  const Robot robot(RobotPreset("ur5e"));
  for (std::uint64_t seed : {2u, 5u}) {
    ExcitationOptions o;
    o.seed = seed;
    const ExcitationDesign d = DesignExcitation(robot, o);
    const double ratio = d.metrics.condition_number / d.baseline_metrics.condition_number;
    std::printf("[ excite ur5e seed %d ] cond %.4g -> %.4g, ratio %.3f\n", static_cast<int>(seed),
                d.baseline_metrics.condition_number, d.metrics.condition_number, ratio);
    EXPECT_LT(ratio, 0.7) << seed;
    EXPECT_LT(d.metrics.condition_number, 1.3) << seed;
    EXPECT_TRUE(d.limits.Holds()) << seed;
  }
}

TEST(ExcitationDesign, IsDeterministicForASeed) {
  const Robot robot(RobotPreset("panda"));
  ExcitationOptions o;
  o.harmonics = 3;
  o.samples_per_period = 60;
  o.max_evaluations = 300;
  o.seed = 7;
  const ExcitationDesign a = DesignExcitation(robot, o), b = DesignExcitation(robot, o);
  EXPECT_EQ(a.trajectory.parameters(), b.trajectory.parameters());
  EXPECT_EQ(a.metrics.condition_number, b.metrics.condition_number);
  EXPECT_EQ(a.evaluations, b.evaluations);
  o.seed = 8;
  const ExcitationDesign c = DesignExcitation(robot, o);
  EXPECT_NE(a.baseline.parameters(), c.baseline.parameters());
  std::printf("[ excite panda ] seed 7: cond %.4g -> %.4g; seed 8: %.4g -> %.4g (%d evaluations)\n",
              a.baseline_metrics.condition_number, a.metrics.condition_number, c.baseline_metrics.condition_number,
              c.metrics.condition_number, c.evaluations);
  EXPECT_TRUE(a.limits.Holds());
  EXPECT_TRUE(c.limits.Holds());
  EXPECT_LE(a.metrics.condition_number, a.baseline_metrics.condition_number);
  // The constrained method (COBYLA) keeps the limits as well.
  o.method = ExcitationMethod::kConstrained;
  const ExcitationDesign e = DesignExcitation(robot, o);
  std::printf("[ excite panda constrained ] cond %.4g -> %.4g\n", e.baseline_metrics.condition_number,
              e.metrics.condition_number);
  EXPECT_TRUE(e.limits.Holds());
  EXPECT_LE(e.metrics.condition_number, e.baseline_metrics.condition_number);
}

TEST(ExcitationDesign, LogDeterminantObjectiveRaisesTheLogDeterminant) {
  const Robot robot(RobotPreset("ur5e"));
  ExcitationOptions o;
  o.objective = ExcitationObjective::kLogDeterminant;
  o.max_evaluations = 600;
  o.samples_per_period = 100;
  const ExcitationDesign d = DesignExcitation(robot, o);
  std::printf("[ excite logdet ] log det %.4g -> %.4g, cond %.4g -> %.4g\n", d.baseline_metrics.log_determinant,
              d.metrics.log_determinant, d.baseline_metrics.condition_number, d.metrics.condition_number);
  EXPECT_GT(d.metrics.log_determinant, d.baseline_metrics.log_determinant);
  EXPECT_TRUE(d.limits.Holds());
}

TEST(ExcitationDesign, RejectsBadOptionsAndUnboundedJoints) {
  const Robot robot(RobotPreset("ur5e"));
  ExcitationOptions o;
  o.harmonics = 1;
  EXPECT_THROW(DesignExcitation(robot, o), std::invalid_argument);
  o = {};
  o.limit_margin = 0.7;
  EXPECT_THROW(DesignExcitation(robot, o), std::invalid_argument);
  o = {};
  o.q_center = JointVector::Zero(5);
  EXPECT_THROW(DesignExcitation(robot, o), std::invalid_argument);
  RobotModel free = RobotPreset("ur5e");
  free.links[2].limits = JointLimits{};
  EXPECT_THROW(DesignExcitation(Robot(free), ExcitationOptions{}), std::invalid_argument);
  EXPECT_THROW(ParseExcitationObjective("best"), std::invalid_argument);
}

}  // namespace
}  // namespace heft
