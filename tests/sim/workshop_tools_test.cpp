// Simulate, then estimate, every workshop tool at the low noise level of Nadeau et
// al. 2023 (0.05 N, 0.0025 N·m) against the foundation's bounds (mass 0.5 %, COM 1 mm, inertia about
// the COM 2 % Frobenius). The tools are held by a gripper whose grasp frame is 15 cm out along the
// sensor's z axis (a Robotiq 2F-85's fingertips sit about that far from the flange). A UR5e moves
// them for 88 s along an excitation designed in the test, logged at 1 kHz in joint space.
//
// The motion: DesignExcitation (what `heft excite` runs), log-determinant criterion, a 4 s Fourier
// period of 6 harmonics repeated 22 times, about the upright pose (0, −π/2, 0, −π/2, 0, 0), every
// limit at 95 %: the UR5e's ±2π position ranges and π rad/s (its technical specification), and
// accelerations, which UR does not publish (its ROS driver: the arm limits only torques). Assumed
// here: 40 rad/s² on the elbow and wrists (ur_rtde's bound on a commanded joint acceleration,
// UR_JOINT_ACCELERATION_MAX), 30 on the base and 8 on the shoulder — the shoulder's 150 N·m is what
// binds: 8 rad/s² keeps it at 0.89 of its limit with the heaviest tool (inverse dynamics), and the
// simulator reports no clipped torque for any tool (asserted).
//
// Why this motion. The information about inertia comes from the torque rows (I·α, ω×Iω) and, through
// I_Cm = I_So − m·[c]ᵀ[c], from the first moment m·c (torque h×s, s the specific force). Computed
// from the covariance before simulating (the floor: (Σ YᵀWY)⁻¹ of the commanded motion with the
// datasheet σ, pushed through I_Cm(φ) to first order), for the ruler, the lightest tool (9 g,
// ‖I_Cm‖ = 2.8e-5 kg·m²), scaled to 88 s: the old hand-made sines (amplitude 0.6 rad, ≤ 1 Hz, 60 s)
// 16 %; DesignExcitation with the condition-number criterion no better (15 %, it balances all ten
// parameters, the heavy tools' easy ones included); the log-determinant 4.4 %; with every joint
// allowed 30 rad/s² 2.2 % — but then the shoulder needs 1.4–1.7 times its torque. Within the torque
// limits the log-determinant design above gives 3.9 %. The velocity limit binds on every joint (95 %),
// the acceleration limit on the shoulder. A criterion aimed at the four lightest tools (their summed
// predicted inertia variance, NLopt BOBYQA on the same Fourier series), other periods and harmonics,
// or another centre pose (e.g. the elbow bent, which frees some shoulder torque) moved the floor by
// at most about 15 % either way in the trials made, none to the ruler's 2 %. Time: the information
// grows with the log's length; 88 s keeps the test near 20 s of CPU on this machine (wall time 40 s
// while the machine was loaded).
//
// Measured (seeds 101…120): mass and COM hold for all 20 (worst 0.031 % and 0.10 mm, the ruler).
// Inertia within 2 % for 19 of 20: every tool but the ruler (2.04 %, floor 3.9 % RMS); the next
// lightest: file 0.70 % (floor 1.58 %), measuring tape 1.21 % (1.50 %), screwdriver 1.47 % (0.85 %);
// all others ≤ 0.23 %. The test asserts the 2 % only where the floor leaves it reliably within reach
// (3x the floor below 2 %: 16 tools, all but these four); for every tool it asserts the error within
// 3x the estimator's own predicted RMS, and that the estimator's covariance is the floor (σ̂ within
// 2 % of the datasheet σ, every row used, its reported RMS within 30 % of the floor's). For the ruler
// the 2 % is out of reach of a 9 g tool with 0.0025 N·m of torque noise within the UR5e's limits and
// this time budget: reaching a 2 % RMS floor needs about (3.9 / 2)² ≈ 3.8 times the log (~5.5 min),
// and a reliable pass (3x the floor < 2 %) about 34 times (~50 min).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>

#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/excitation_design.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

struct Errors {
  double mass, com_mm, inertia;
};

Errors Compare(const Vector10d& phi, const RigidPayload& truth) {
  const InertialParameters estimate(phi);
  return {std::abs(estimate.mass() - truth.mass) / truth.mass, (estimate.com() - truth.p_SoCm_S).norm() * 1e3,
          (estimate.inertia_com() - truth.I_Cm_S).norm() / truth.I_Cm_S.norm()};
}

/// The estimator's own prediction of the RMS relative inertia error (Frobenius, about the COM):
/// draws from N(φ̂, Σ) pushed through the nonlinear map to the inertia about the COM.
double PredictedInertiaError(const EstimationResult& r) {
  const Eigen::MatrixXd S = r.covariance.topLeftCorner(10, 10);
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Mat3 I = r.phi.inertia_com();
  double sum = 0.0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    Vector10d z;
    for (int i = 0; i < 10; ++i) z[i] = normal(rng);
    const InertialParameters drawn(Vector10d(r.phi.vector() + llt.matrixL() * z));
    sum += (drawn.inertia_com() - I).squaredNorm();
  }
  return std::sqrt(sum / draws) / I.norm();
}

/// The information in a log of `trajectory` before any simulation, from the motion alone:
/// Σ YᵀWY, Y the RigidRegressor of the sensor's motion sampled at 250 Hz and scaled to the log's
/// `rate_hz` rows, W = diag(1/σ²) from the sensor's datasheet noise. Its inverse is the Cramér–Rao
/// bound of the ten parameters: no unbiased estimator from such a log does better.
using Matrix10 = Eigen::Matrix<double, 10, 10>;
Matrix10 LogInformation(const Robot& robot, const Trajectory& trajectory, const Vec6& sigma, double rate_hz) {
  const double eval_hz = 250.0;
  Matrix10 A = Matrix10::Zero();
  RobotData data;
  JointVector q, dq, ddq;
  Regressor10 Y;
  const int samples = static_cast<int>(trajectory.duration() * eval_hz);
  for (int i = 0; i < samples; ++i) {
    trajectory.Evaluate(i / eval_hz, q, dq, ddq);
    RigidRegressor(robot.SensorMotionFromJointState(q, dq, ddq, data, false).motion(), Y);
    Y = sigma.cwiseInverse().asDiagonal() * Y;
    A.noalias() += Y.transpose() * Y;
  }
  return A * (rate_hz / eval_hz);
}

/// The RMS relative inertia error (Frobenius, about the COM) that a parameter covariance `cov`
/// gives to first order about the true payload: √tr(J·cov·Jᵀ) / ‖I_Cm‖, J the Jacobian of I_Cm(φ)
/// (central differences). Deterministic, so two covariances can be compared closely.
double LinearisedInertiaError(const Matrix10& cov, const RigidPayload& truth) {
  const Vector10d phi = InertialParameters::FromMassComInertia(truth.mass, truth.p_SoCm_S, truth.I_Cm_S).vector();
  Eigen::Matrix<double, 9, 10> J;
  for (int i = 0; i < 10; ++i) {
    const double h = 1e-6 * std::max(std::abs(phi[i]), 1e-6);
    Vector10d up = phi, down = phi;
    up[i] += h;
    down[i] -= h;
    const Mat3 d = (InertialParameters(up).inertia_com() - InertialParameters(down).inertia_com()) / (2 * h);
    J.col(i) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(d.data());
  }
  return std::sqrt((J * cov * J.transpose()).trace()) / truth.I_Cm_S.norm();
}

TEST(WorkshopToolsRecovery, EveryToolFromAJointSpaceLogAtTheLowNoiseLevel) {
  const RobotModel robot = RobotPreset("ur5e");
  Pose X_SG = Pose::Identity();
  X_SG.translation() = Vec3(0, 0, 0.15);
  // The excitation: `heft excite`'s optimiser (DesignExcitation, log-determinant criterion), one
  // 4 s period of 6 harmonics repeated to 90 s, about the UR5e's upright pose, within 95 % of the
  // UR5e's velocity limit (π rad/s) and of the acceleration limits assumed here (UR publishes none;
  // see the file comment): 30 rad/s² on the base, 8 on the shoulder (its 150 N·m then holds with the
  // heaviest tool, 0.89 of it by inverse dynamics), 40 on the elbow and the wrists.
  const double duration = 88.0;
  ExcitationOptions x;
  x.harmonics = 6;
  x.period = 4.0;
  x.periods = static_cast<int>(duration / x.period);
  x.objective = ExcitationObjective::kLogDeterminant;
  x.q_center = JointVector::Zero(6);
  x.q_center << 0.0, -std::numbers::pi / 2, 0.0, -std::numbers::pi / 2, 0.0, 0.0;
  x.max_evaluations = 4000;
  x.starts = 2;
  x.seed = 1;
  RobotModel limited = robot;
  const double ddq_max[6] = {30.0, 8.0, 40.0, 40.0, 40.0, 40.0};
  for (int j = 0; j < 6; ++j) limited.links[static_cast<std::size_t>(j)].limits.ddq_max = ddq_max[j];
  const Robot kinematics(robot);
  const ExcitationDesign design = DesignExcitation(Robot(limited), x);
  ASSERT_TRUE(design.limits.Holds());
  const LimitUsage usage = EvaluateLimits(design.trajectory, limited, 0.001);
  EXPECT_LE(usage.worst, 0.951);
  std::printf("[ excitation ] %.0f s: log det %.2f, condition number %.2f; limit use %.3f\n",
              design.trajectory.duration(), design.metrics.log_determinant, design.metrics.condition_number,
              usage.worst);

  const FtSensorSpec sensor = FtSensorPreset("nadeau-low");
  const Matrix10 floor_cov = LogInformation(kinematics, design.trajectory, sensor.noise_sigma, 1000.0).inverse();
  Errors worst{0, 0, 0};
  int within_inertia_bound = 0, asserted = 0;
  double worst_floor = 0.0;
  std::uint64_t seed = 100;
  for (const WorkshopTool& tool : WorkshopTools()) {
    const RigidPayload truth = MountedPayload(tool, X_SG);
    SimulationOptions o;
    o.duration_s = design.trajectory.duration();
    o.sensor = sensor;
    o.seed = ++seed;
    const std::string path = TestTmpPath("tool.csv");
    const SimulationReport report = SimulateToLog(robot, truth, design.trajectory, o, path);
    EXPECT_EQ(report.torque_limit_hits, 0u) << tool.name;
    LogEstimationOptions e;
    e.robot = robot;
    const EstimationResult r = EstimateFromLog(path, e);
    const Errors err = Compare(r.phi.vector(), truth);
    const double predicted = PredictedInertiaError(r);
    ASSERT_EQ(o.rate_hz, 1000.0);
    const double floor = LinearisedInertiaError(floor_cov, truth);
    const double reported = LinearisedInertiaError(r.covariance.topLeftCorner(10, 10), truth);
    std::printf("[ %-18s ] %.3f kg: mass %.4f %%  COM %.4f mm  inertia %.3f %% "
                "(predicted RMS %.3f %%; linearised %.3f %%, floor %.3f %%)\n",
                tool.name.c_str(), tool.mass, 100 * err.mass, err.com_mm, 100 * err.inertia, 100 * predicted,
                100 * reported, 100 * floor);
    // Mass and COM: the foundation's bounds, for every tool.
    EXPECT_LT(err.mass, 0.005) << tool.name;
    EXPECT_LT(err.com_mm, 1.0) << tool.name;
    // The estimator's noise estimate σ̂ is the datasheet's, and it used every row: its white-noise
    // covariance is then the floor. What it reports is the block sandwich (parameter_uncertainty.hpp),
    // an estimate of that covariance from its B ≥ 64 blocks of residuals, whose RMS scatters by about
    // 1/√(2B) ≤ 9 %: it agrees with the floor within 30 % (3.4 of that scatter).
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(r.channel_sigma[c] / sensor.noise_sigma[c], 1.0, 0.02) << tool.name;
    EXPECT_EQ(r.samples_used, report.rows) << tool.name;
    EXPECT_NEAR(reported / floor, 1.0, 0.3) << tool.name << " (" << r.uncertainty.source << ")";
    // Inertia: the error is what the estimator's covariance predicts (within 3x its RMS), for every
    // tool; and the foundation's 2 % is asserted wherever the motion carries the information for it
    // (the floor below a third of it: 16 of the 20 tools).
    EXPECT_LT(err.inertia, 3.0 * predicted) << tool.name;
    if (3.0 * floor < 0.02) {
      EXPECT_LT(err.inertia, 0.02) << tool.name;
      ++asserted;
    }
    if (err.inertia < 0.02) ++within_inertia_bound;
    worst_floor = std::max(worst_floor, floor);
    worst = {std::max(worst.mass, err.mass), std::max(worst.com_mm, err.com_mm), std::max(worst.inertia, err.inertia)};
  }
  std::printf("[ worst of 20 ] mass %.4f %%  COM %.4f mm  inertia %.3f %%; inertia within 2 %%: %d of 20 (asserted for "
              "%d); largest floor %.3f %%\n",
              100 * worst.mass, worst.com_mm, 100 * worst.inertia, within_inertia_bound, asserted, 100 * worst_floor);
  // The motion's floor leaves 2 % within reach (3x the floor) for all but the lightest few tools.
  EXPECT_GE(asserted, 16);
}

}  // namespace
}  // namespace heft
