// Static-pose calibration end to end: a payload held still at four to six poses of a UR5e, each
// pose one row or one second of rows, Nadeau et al.'s low noise on the wrench (and on the logged
// specific force of sensor-frame logs), constant sensor offsets; the logged motion derivatives
// exact zeros or at encoder / gyro noise level. Mass, centre of mass and offsets must come out,
// the inertia must be reported as not determined, and the 95 % intervals must hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "heft/estimation/diagnostics.hpp"
#include "heft/estimation/static_poses.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/static_pose_design.hpp"
#include "support/joint_log.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

RigidPayload PosedPayload() {
  RigidPayload p;
  p.mass = 1.8;
  p.p_SoCm_S = Vec3(0.012, -0.021, 0.064);
  p.I_Cm_S = Vec3(6e-3, 4e-3, 3e-3).asDiagonal();
  return p;
}

Vec6 Offsets() {
  Vec6 b;
  b << 2.0, -3.0, 4.0, 0.05, -0.08, 0.1;
  return b;
}

/// Six UR5e poses whose gravity directions in the sensor frame are spread (wrist joints varied).
std::vector<JointVector> Poses(int count) {
  const double table[6][6] = {{0.0, -1.57, 1.57, -1.57, -1.57, 0.0}, {0.3, -1.2, 1.4, 0.0, -1.57, 0.6},
                              {0.0, -1.57, 1.57, -1.57, 0.0, 0.0},   {-0.4, -1.8, 1.2, -3.0, -1.2, -0.8},
                              {0.2, -1.4, 1.7, -0.6, 0.9, 2.2},      {0.0, -1.3, 1.1, -2.2, -2.4, 1.2}};
  std::vector<JointVector> poses;
  for (int k = 0; k < count; ++k) poses.push_back(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(table[k]));
  return poses;
}

struct StaticLogOptions {
  LogFrame frame = LogFrame::kJoint;
  int poses = 6;
  int rows_per_pose = 1;       ///< 1, or 1000 (one second at 1 kHz)
  bool noisy_derivatives = false;  ///< dq, ddq (or w, dw) at encoder / gyro noise instead of exact zeros
  bool bias = true;
  double wrench_sign = 1.0;    ///< -1: the log holds the load on the sensor (the wrench negated)
  bool write_dw = true;        ///< sensor-frame logs: the dw columns (without them heft would derive alpha)
  std::vector<JointVector> joint_poses;  ///< the poses; empty: Poses(poses)
  std::uint64_t seed = 1;
  double extra_fy = 0.0;       ///< N: an unmodelled force on fy, +extra_fy and −extra_fy at alternate poses
  double drift_fz = 0.0;       ///< N: fz's offset grows linearly by this over the first half of the poses
  int cycles = 1;              ///< the poses held this many times over, one after the other
};

/// Writes the log and returns nothing; the truth is PosedPayload() and Offsets().
void WriteStaticLog(const std::string& path, const StaticLogOptions& o) {
  const Robot robot(RobotPreset("ur5e"));
  RobotData data;
  const RigidPayload payload = PosedPayload();
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double sigma_force = 0.05, sigma_torque = 0.0025, sigma_accel = 0.025;  // nadeau-low
  // A 20-bit encoder (step 6e-6 rad, σ = step/√12) differentiated once and twice at 1 kHz.
  const double sigma_q = 1.7e-6, sigma_dq = 2.4e-3, sigma_ddq = 4.2;
  const double sigma_gyro = 2e-3, sigma_alpha = 0.25;                            // gyro, nadeau-low alpha
  LogWriterOptions wo;
  if (o.frame == LogFrame::kJoint) {
    wo.joint_count = 6;
  } else {
    wo.motion = MotionColumns::kSpecificForce;
    wo.angular_acceleration = o.write_dw;
  }
  LogWriter writer(path, wo);
  const JointVector zero = JointVector::Zero(6);
  double t = 0.0;
  int pose = 0;
  std::vector<JointVector> held;
  for (int k = 0; k < o.cycles; ++k) {
    for (const JointVector& q : o.joint_poses.empty() ? Poses(o.poses) : o.joint_poses) held.push_back(q);
  }
  const double half = 0.5 * static_cast<double>(held.size());
  for (const JointVector& q : held) {
    const SensorKinematics kin = robot.SensorMotionFromJointState(q, zero, zero, data, false);
    const Vec3 s = kin.motion().specific_force_S;
    Vec6 wrench = PayloadWrench(payload, SensorMotion{s, Vec3::Zero(), Vec3::Zero()}) + (o.bias ? Offsets() : Vec6::Zero());
    wrench[1] += (pose % 2 == 0 ? 1.0 : -1.0) * o.extra_fy;
    wrench[2] += o.drift_fz * std::min(1.0, pose / half);
    ++pose;
    for (int r = 0; r < o.rows_per_pose; ++r) {
      Vec6 reading = o.wrench_sign * wrench;
      for (int c = 0; c < 6; ++c) reading[c] += (c < 3 ? sigma_force : sigma_torque) * normal(rng);
      if (o.frame == LogFrame::kJoint) {
        JointVector qn = q, dq = zero, ddq = zero;
        for (int j = 0; j < 6; ++j) {
          qn[j] += sigma_q * normal(rng);
          if (o.noisy_derivatives) {
            dq[j] = sigma_dq * normal(rng);
            ddq[j] = sigma_ddq * normal(rng);
          }
        }
        writer.WriteJoint(t, reading, qn, dq, ddq);
      } else {
        Vec3 sn = s, w = Vec3::Zero(), alpha = Vec3::Zero();
        for (int i = 0; i < 3; ++i) {
          sn[i] += sigma_accel * normal(rng);
          if (o.noisy_derivatives) {
            w[i] = sigma_gyro * normal(rng);
            alpha[i] = sigma_alpha * normal(rng);
          }
        }
        writer.Write(t, reading, Vec3::Zero(), -sn, w, alpha);
      }
      t += 1e-3;
    }
    t += 5.0;  // moving to the next pose, not logged
  }
  writer.Close();
}

LogEstimationOptions Options(const StaticLogOptions& o) {
  LogEstimationOptions options;
  options.bias = o.bias;
  options.auto_cutoff_by_default = true;  // what heft estimate does without --cutoff
  if (o.frame == LogFrame::kJoint) options.robot = RobotPreset("ur5e");
  return options;
}

const Diagnostic* FindCode(const EstimationResult& r, std::string_view code) {
  for (const Diagnostic& d : r.diagnostics) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

/// The warnings and errors among the diagnostics, for a failure message ("" when none).
std::string Alarms(const EstimationResult& r) {
  std::string s;
  for (const Diagnostic& d : r.diagnostics) {
    if (d.severity != DiagnosticSeverity::kInfo) s += d.code + ": " + d.message + "\n";
  }
  return s;
}

struct Case {
  LogFrame frame;
  int poses;
  int rows_per_pose;
  bool noisy;
};

std::string Name(const Case& c) {
  return std::string(c.frame == LogFrame::kJoint ? "joint" : "sensor") + "_" + std::to_string(c.poses) + "poses_" +
         (c.rows_per_pose == 1 ? "1row" : "1s") + (c.noisy ? "_noisy" : "_zeros");
}

// Four to six static poses, one row each or one second each, offsets, dq and
// ddq (w and dw) exact zeros or at noise level: mass within 0.5 %, COM within 1 mm, offsets
// recovered, inertia reported as not determined; detected as static without any option.
TEST(StaticPoses, FourToSixPosesGiveMassComAndOffsetsAndLeaveTheInertiaUndetermined) {
  const RigidPayload truth = PosedPayload();
  const Vec6 offsets = Offsets();
  std::vector<Case> cases;
  for (LogFrame frame : {LogFrame::kJoint, LogFrame::kSensor}) {
    for (int poses : {4, 5, 6}) {
      for (int rows : {1, 1000}) {
        for (bool noisy : {false, true}) cases.push_back({frame, poses, rows, noisy});
      }
    }
  }
  double worst_mass = 0.0, worst_com = 0.0, worst_force = 0.0, worst_torque = 0.0;
  for (const Case& c : cases) {
    SCOPED_TRACE(Name(c));
    StaticLogOptions o;
    o.frame = c.frame;
    o.poses = c.poses;
    o.rows_per_pose = c.rows_per_pose;
    o.noisy_derivatives = c.noisy;
    const std::string path = TestTmpPath(Name(c) + ".csv");
    WriteStaticLog(path, o);
    const EstimationResult r = EstimateFromLog(path, Options(o));
    ASSERT_TRUE(r.static_poses.enabled) << r.static_poses.reason;
    EXPECT_TRUE(r.static_poses.detected);
    EXPECT_EQ(r.static_poses.poses, static_cast<std::size_t>(c.poses));
    EXPECT_EQ(r.samples_used, static_cast<std::size_t>(c.poses * c.rows_per_pose));
    EXPECT_FALSE(r.filtered);
    const double mass_error = std::abs(r.consistent_phi.mass() - truth.mass) / truth.mass;
    const double com_error = (r.consistent_phi.com() - truth.p_SoCm_S).norm();
    ASSERT_TRUE(r.bias.has_value());
    const double force_error = (r.bias->head<3>() - offsets.head<3>()).cwiseAbs().maxCoeff();
    const double torque_error = (r.bias->tail<3>() - offsets.tail<3>()).cwiseAbs().maxCoeff();
    std::printf("  %-28s mass %.3f %% (std %.3f %%), COM %.3f mm (std %.3f mm), offsets %.4f N %.5f N m\n",
                Name(c).c_str(), 100.0 * mass_error, 100.0 * r.uncertainty.mass / truth.mass, 1000.0 * com_error,
                1000.0 * r.uncertainty.com.norm(), force_error, torque_error);
    worst_mass = std::max(worst_mass, mass_error);
    worst_com = std::max(worst_com, com_error);
    worst_force = std::max(worst_force, force_error);
    worst_torque = std::max(worst_torque, torque_error);
    EXPECT_LT(mass_error, 0.005);
    EXPECT_LT(com_error, 1e-3);
    // Offsets recovered: within 4 reported std and within a few times the noise of one reading.
    ASSERT_TRUE(r.uncertainty.available);
    ASSERT_TRUE(r.uncertainty.bias.has_value());
    for (int i = 0; i < 6; ++i) {
      EXPECT_LT(std::abs((*r.bias)[i] - offsets[i]), 4.0 * (*r.uncertainty.bias)[i]) << "offset " << i;
    }
    EXPECT_LT(force_error, 0.15);
    EXPECT_LT(torque_error, 0.008);
    // Mass, COM and offsets are bounded; the inertia is not.
    ASSERT_TRUE(r.identifiability.available) << r.identifiability.summary;
    for (const IdentifiedQuantity& q : r.identifiability.quantities) {
      EXPECT_EQ(q.excited, q.group != "inertia") << q.name;
    }
    // Strictly consistent, with the margin a payload file needs (LoadPayloadJson's 1e-12).
    EXPECT_TRUE(InertialParameters::FromMassComInertia(r.consistent_phi.mass(), r.consistent_phi.com(),
                                                       r.consistent_phi.inertia_com())
                    .CheckConsistency(1e-12)
                    .consistent());
    for (const std::string& w : r.warnings) {
      EXPECT_EQ(w.find("not identifiable"), std::string::npos) << w;
      EXPECT_EQ(w.find("not physically consistent"), std::string::npos) << w;
    }
    // The inertia's not_excited is information; nothing else is said.
    EXPECT_EQ(Alarms(r), "");
    const Diagnostic* inertia = FindCode(r, kDiagnosticNotExcited);
    ASSERT_NE(inertia, nullptr);
    EXPECT_EQ(inertia->severity, DiagnosticSeverity::kInfo);
  }
  std::printf("  worst: mass %.3f %%, COM %.3f mm, offsets %.4f N, %.5f N m\n", 100.0 * worst_mass, 1000.0 * worst_com,
              worst_force, worst_torque);
}

// The 95 % intervals of static poses are honest: over many seeds, the true mass, COM coordinates
// and offsets fall inside value ± 1.96 std in about 95 % of the runs, with one row per pose (noise
// from the pose means' residuals, few degrees of freedom: Student-t) and one second per pose
// (noise from the scatter within the poses).
TEST(StaticPoses, MonteCarloCoverageOfTheIntervals) {
  const RigidPayload truth = PosedPayload();
  const Vec6 offsets = Offsets();
  for (int rows : {1, 200}) {
    for (LogFrame frame : {LogFrame::kSensor, LogFrame::kJoint}) {
      const int runs = 200;
      int covered = 0, total = 0;
      for (int seed = 0; seed < runs; ++seed) {
        StaticLogOptions o;
        o.frame = frame;
        o.poses = rows == 1 ? 5 : 4;
        o.rows_per_pose = rows;
        o.noisy_derivatives = seed % 2 == 1;
        o.seed = 1000 + static_cast<std::uint64_t>(seed);
        const std::string path = TestTmpPath("coverage.csv");
        WriteStaticLog(path, o);
        const EstimationResult r = EstimateFromLog(path, Options(o));
        ASSERT_TRUE(r.static_poses.enabled);
        ASSERT_TRUE(r.uncertainty.available);
        const auto check = [&](double value, double true_value, double sd) {
          ++total;
          if (std::abs(value - true_value) <= kZ95 * sd) ++covered;
        };
        check(r.consistent_phi.mass(), truth.mass, r.uncertainty.mass);
        for (int i = 0; i < 3; ++i) check(r.consistent_phi.com()[i], truth.p_SoCm_S[i], r.uncertainty.com[i]);
        for (int i = 0; i < 6; ++i) check((*r.bias)[i], offsets[i], (*r.uncertainty.bias)[i]);
      }
      const double coverage = static_cast<double>(covered) / total;
      std::printf("  %s, %d row(s) per pose: coverage %.1f %% of %d intervals\n",
                  frame == LogFrame::kJoint ? "joint" : "sensor", rows, 100.0 * coverage, total);
      EXPECT_GT(coverage, 0.90);
      EXPECT_LT(coverage, 0.98);
    }
  }
}

// A moving log is not static: the joint-space sum of sines and the same motion in the sensor frame
// (DetectStaticLog reads until the first moving row), and EstimateFromLog does not take the static path.
TEST(StaticPoses, MovingLogsAreNotDetectedAsStatic) {
  const RobotModel model = RobotPreset("ur5e");
  const Robot robot(model);
  const test::JointTrajectory trajectory(6, 11);
  test::JointLogOptions jo;
  jo.duration_s = 5.0;
  jo.write_dq = true;
  jo.write_ddq = true;
  jo.sigma_force = 0.05;
  jo.sigma_torque = 0.0025;
  const std::string path = TestTmpPath("moving_joint.csv");
  test::WriteJointLog(path, robot, PosedPayload(), trajectory, jo);
  LogEstimationOptions options;
  options.robot = model;
  const EstimationResult r = EstimateFromLog(path, options);
  EXPECT_FALSE(r.static_poses.enabled);
  for (const Diagnostic& d : r.diagnostics) EXPECT_NE(d.code, kDiagnosticNotExcited) << d.message;
  EXPECT_TRUE(r.identifiability.Bounded("inertia")) << r.identifiability.summary;
  LogReaderOptions ro;
  ro.joint_count = 6;
  LogReader reader(path, ro);
  const StaticLogCheck check = DetectStaticLog(StreamLayout::Of(reader), [&reader](LogSample& s) { return reader.Next(s); });
  EXPECT_FALSE(check.is_static);
  EXPECT_LT(check.rows, 2000u) << check.reason;  // stops at the first moving row
  // Without dq: judged from the steps of q.
  jo.write_dq = jo.write_ddq = false;
  const std::string no_dq = TestTmpPath("moving_joint_no_dq.csv");
  test::WriteJointLog(no_dq, robot, PosedPayload(), trajectory, jo);
  EXPECT_FALSE(EstimateFromLog(no_dq, options).static_poses.enabled);
}

// Two poses with offsets cannot bound the centre of mass along the difference of their gravity
// directions (the torque offset takes it): a not_excited warning names it, and it is not determined.
TEST(StaticPoses, TooFewPosesWarn) {
  StaticLogOptions o;
  o.poses = 2;
  const std::string path = TestTmpPath("two_poses.csv");
  WriteStaticLog(path, o);
  const EstimationResult r = EstimateFromLog(path, Options(o));
  ASSERT_TRUE(r.static_poses.enabled);
  ASSERT_TRUE(r.identifiability.available) << r.identifiability.summary;
  EXPECT_TRUE(r.identifiability.Bounded("mass"));
  EXPECT_FALSE(r.identifiability.Bounded("com"));
  bool com_warning = false, inertia_info = false;
  for (const Diagnostic& d : r.diagnostics) {
    if (d.code != kDiagnosticNotExcited) continue;
    if (d.severity == DiagnosticSeverity::kWarning && d.message.find("centre of mass") != std::string::npos) {
      com_warning = true;
      EXPECT_NE(d.remedy.find("heft poses"), std::string::npos);
    }
    if (d.severity == DiagnosticSeverity::kInfo && d.message.find("inertia") != std::string::npos) inertia_info = true;
  }
  EXPECT_TRUE(com_warning);
  EXPECT_TRUE(inertia_info);
}

// --static on a stream (EstimationSession, as heft live): the static path without detection; the
// held rows of a short stream are estimated as poses too.
TEST(StaticPoses, SessionWithStaticOption) {
  StaticLogOptions o;
  o.frame = LogFrame::kSensor;
  o.poses = 5;
  o.rows_per_pose = 1;
  o.write_dw = false;  // as a real sensor's static log: s and w only
  const std::string path = TestTmpPath("session.csv");
  WriteStaticLog(path, o);
  LogReader reader(path);
  LogEstimationOptions options = Options(o);
  options.static_poses = true;
  EstimationSession session(options, StreamLayout::Of(reader), path);
  LogSample s;
  while (reader.Next(s)) session.Push(s);
  const EstimationResult r = session.Result({});
  EXPECT_TRUE(r.static_poses.enabled);
  EXPECT_FALSE(r.static_poses.detected);
  EXPECT_EQ(r.static_poses.poses, 5u);
  EXPECT_LT(std::abs(r.consistent_phi.mass() - PosedPayload().mass) / PosedPayload().mass, 0.005);
  // Without --static the session (a stream is not detected) derives alpha through the filter, and
  // five rows are too few for it.
  options.static_poses = false;
  LogReader again(path);
  EstimationSession moving(options, StreamLayout::Of(again), path);
  while (again.Next(s)) moving.Push(s);
  EXPECT_THROW(moving.Result({}), std::runtime_error);
}

// heft poses' design (DesignStaticPoses): within the joint limits, gravity directions spread better
// than the hand-picked table above, and the poses, held still and logged one row each, give mass,
// COM and offsets.
TEST(StaticPoses, DesignedPosesDetermineMassComAndOffsets) {
  const RobotModel model = RobotPreset("ur5e");
  StaticPoseDesignOptions o;
  o.home = JointVector::Zero(6);
  o.home << 0.0, -1.57, 1.57, -1.57, -1.57, 0.0;
  for (int count : {4, 6}) {
    SCOPED_TRACE(count);
    const StaticPoseDesign d = DesignStaticPoses(model, count, o);
    ASSERT_EQ(d.poses.size(), static_cast<std::size_t>(count));
    for (const JointVector& q : d.poses) {
      for (int j = 0; j < 6; ++j) {
        const JointLimits& l = model.links[static_cast<std::size_t>(j)].limits;
        EXPECT_GE(q[j], l.q_min);
        EXPECT_LE(q[j], l.q_max);
        if (j < 3) {
          EXPECT_EQ(q[j], o.home[j]);  // only the wrist turns
        }
      }
    }
    // An ideal spread (zero mean, isotropic) has smallest eigenvalues 1 (force rows) and 2/3 (torque
    // rows) per pose; the hand-picked table above reaches less.
    EXPECT_GT(d.min_eigenvalue_force, 0.95);
    EXPECT_GT(d.min_eigenvalue_torque, 0.63);
    StaticLogOptions lo;
    lo.frame = LogFrame::kJoint;
    lo.joint_poses = d.poses;
    lo.noisy_derivatives = true;
    const std::string path = TestTmpPath("designed_" + std::to_string(count) + ".csv");
    WriteStaticLog(path, lo);
    const EstimationResult r = EstimateFromLog(path, Options(lo));
    ASSERT_TRUE(r.static_poses.enabled);
    const double mass_error = std::abs(r.consistent_phi.mass() - PosedPayload().mass) / PosedPayload().mass;
    const double com_error = (r.consistent_phi.com() - PosedPayload().p_SoCm_S).norm();
    const double force_error = (r.bias->head<3>() - Offsets().head<3>()).cwiseAbs().maxCoeff();
    const double torque_error = (r.bias->tail<3>() - Offsets().tail<3>()).cwiseAbs().maxCoeff();
    std::printf("  %d designed poses: mass %.3f %%, COM %.3f mm, offsets %.4f N %.5f N m; min eigenvalues %.3f %.3f\n",
                count, 100.0 * mass_error, 1000.0 * com_error, force_error, torque_error, d.min_eigenvalue_force,
                d.min_eigenvalue_torque);
    EXPECT_LT(mass_error, 0.005);
    EXPECT_LT(com_error, 1e-3);
    EXPECT_LT(force_error, 0.15);
    EXPECT_LT(torque_error, 0.008);
  }
  EXPECT_THROW(DesignStaticPoses(model, 3, o), std::invalid_argument);
}


// The offset fit on the static path is the 16-parameter estimator's: StaticPoseEstimator<10>'s
// SolveWithOffsets, from its own sums, equals StaticPoseEstimator<16> fed the same rows.
TEST(StaticPoses, OffsetFitEqualsTheEstimatorWithOffsets) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  const RigidPayload payload = PosedPayload();
  for (int rows : {1, 50}) {
    StaticPoseEstimator<kNumInertialParams> plain;
    StaticPoseEstimator<kNumBiasedParams> biased;
    const Robot robot(RobotPreset("ur5e"));
    RobotData data;
    const JointVector zero = JointVector::Zero(6);
    for (const JointVector& q : Poses(6)) {
      const Vec3 s = robot.SensorMotionFromJointState(q, zero, zero, data, false).motion().specific_force_S;
      const Vec6 F = PayloadWrench(payload, SensorMotion{s, Vec3::Zero(), Vec3::Zero()}) + Offsets();
      for (int r = 0; r < rows; ++r) {
        Vec6 Fn = F;
        Vec3 sn = s;
        for (int c = 0; c < 6; ++c) Fn[c] += (c < 3 ? 0.05 : 0.0025) * normal(rng);
        for (int i = 0; i < 3; ++i) sn[i] += 0.025 * normal(rng);
        ASSERT_EQ(plain.Update(sn, Fn), UpdateStatus::kOk);
        ASSERT_EQ(biased.Update(sn, Fn), UpdateStatus::kOk);
      }
    }
    const StaticPoseSolution<kNumBiasedParams> a = plain.SolveWithOffsets();
    const StaticPoseSolution<kNumBiasedParams> b = biased.Solve();
    ASSERT_TRUE(a.solved);
    EXPECT_EQ(a.poses, b.poses);
    EXPECT_EQ(a.noise, b.noise);
    EXPECT_LT((a.theta - b.theta).norm(), 1e-9 * b.theta.norm()) << rows;
    EXPECT_LT((a.covariance - b.covariance).norm(), 1e-6 * b.covariance.norm()) << rows;
    EXPECT_LT((a.residual_rms - b.residual_rms).norm(), 1e-9 * b.residual_rms.norm()) << rows;
    EXPECT_LT((a.within_sigma - b.within_sigma).norm(), 1e-9 * (1.0 + b.within_sigma.norm())) << rows;
    // The plain fit of biased rows leaves the offsets in its residual.
    EXPECT_GT(plain.Solve().residual_rms[2], 10.0 * a.residual_rms[2]);
  }
}

// offset_missing on static poses: six poses with offsets of 2–4 N and 0.05–0.1 N·m, estimated
// without --bias, one row or one second per pose, sensor-frame and joint-space, dq and ddq (w and
// dw) exact zeros or at noise level: offset_missing names every channel and --bias. Not on the
// same poses without offsets (estimated without --bias) or with them (estimated with --bias): no
// warning or error at all there.
TEST(StaticPoses, OffsetMissingFiresWithoutBiasAndNotOnCleanPoses) {
  std::vector<Case> cases;
  for (LogFrame frame : {LogFrame::kJoint, LogFrame::kSensor}) {
    for (int rows : {1, 1000}) {
      for (bool noisy : {false, true}) cases.push_back({frame, 6, rows, noisy});
    }
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(Name(c));
    StaticLogOptions o;
    o.frame = c.frame;
    o.poses = c.poses;
    o.rows_per_pose = c.rows_per_pose;
    o.noisy_derivatives = c.noisy;
    const std::string path = TestTmpPath("offsets_" + Name(c) + ".csv");
    WriteStaticLog(path, o);
    LogEstimationOptions options = Options(o);
    options.bias = false;
    const EstimationResult r = EstimateFromLog(path, options);
    ASSERT_TRUE(r.static_poses.enabled);
    const Diagnostic* d = FindCode(r, kDiagnosticOffsetMissing);
    ASSERT_NE(d, nullptr) << Alarms(r);
    std::printf("  %-26s %s\n", Name(c).c_str(), d->message.c_str());
    EXPECT_EQ(d->severity, DiagnosticSeverity::kWarning);
    EXPECT_EQ(d->channels.size(), 6u) << d->message;
    EXPECT_NE(d->remedy.find("--bias"), std::string::npos);
    EXPECT_EQ(FindCode(r, kDiagnosticWrenchSign), nullptr);
    // With --bias: nothing.
    const EstimationResult with = EstimateFromLog(path, Options(o));
    EXPECT_EQ(Alarms(with), "");
    // No offsets in the sensor, estimated without --bias: nothing.
    o.bias = false;
    const std::string clean = TestTmpPath("no_offsets_" + Name(c) + ".csv");
    WriteStaticLog(clean, o);
    const EstimationResult without = EstimateFromLog(clean, Options(o));
    ASSERT_TRUE(without.static_poses.enabled);
    EXPECT_EQ(Alarms(without), "");
  }
}

// The margins of the static path's offset_missing and model_misfit on clean poses, over many
// seeds: without offsets in the log and estimated without --bias, with offsets and estimated with
// --bias (four to six poses, one row or 200 rows each, both frames, derivatives zero or noisy).
// Nothing may fire (offset_drift neither: a fifth of the single-row logs hold 24 poses, enough
// rows for its test). Printed: the largest of the checks' measures on the logs without offsets —
// the variance the offset fit explains in units of the within-pose noise's (fires above 4), the
// residual cut by the offsets where there is no within-pose noise (fires above 2.5), an offset in
// its std (fires above 10 together with either) — and the largest residual / within-pose noise
// (model_misfit at 3).
TEST(StaticPoses, NoOffsetOrMisfitAlarmOnCleanPosesOverManySeeds) {
  int logs = 0;
  double worst_explained = 0.0, worst_cut = 0.0, worst_significance = 0.0, worst_misfit = 0.0;
  for (LogFrame frame : {LogFrame::kJoint, LogFrame::kSensor}) {
    for (int rows : {1, 200}) {
      for (bool bias : {false, true}) {
        for (int seed = 0; seed < 25; ++seed) {
          StaticLogOptions o;
          o.frame = frame;
          o.poses = 4 + seed % 3;
          if (rows == 1 && seed % 5 == 0) {  // 24 single-row poses: enough rows for the offset_drift test
            o.poses = 6;
            o.cycles = 4;
          }
          o.rows_per_pose = rows;
          o.bias = bias;
          o.noisy_derivatives = seed % 2 == 1;
          o.seed = 5000 + static_cast<std::uint64_t>(seed);
          const std::string path = TestTmpPath("clean_sweep.csv");
          WriteStaticLog(path, o);
          const EstimationResult r = EstimateFromLog(path, Options(o));
          ASSERT_TRUE(r.static_poses.enabled);
          ++logs;
          EXPECT_EQ(Alarms(r), "") << (frame == LogFrame::kJoint ? "joint" : "sensor") << " rows " << rows
                                   << " bias " << bias << " seed " << seed;
          if (rows > 1) {
            for (int c = 0; c < 6; ++c) worst_misfit = std::max(worst_misfit, r.residual_rms[c] / r.channel_sigma[c]);
          }
          if (bias) continue;
          LogEstimationOptions with_options = Options(o);
          with_options.bias = true;
          const EstimationResult with = EstimateFromLog(path, with_options);
          ASSERT_TRUE(with.bias.has_value() && with.uncertainty.bias.has_value());
          for (int c = 0; c < 6; ++c) {
            const double without_rms = r.residual_rms[c], with_rms = with.residual_rms[c];
            if (rows > 1) {
              const double noise = with.channel_sigma[c];
              worst_explained = std::max(worst_explained, (without_rms * without_rms - with_rms * with_rms) / (noise * noise));
            } else {
              worst_cut = std::max(worst_cut, without_rms / with_rms);
            }
            worst_significance = std::max(worst_significance, std::abs((*with.bias)[c]) / (*with.uncertainty.bias)[c]);
          }
        }
      }
    }
  }
  std::printf("  %d clean static logs: offsets explain at most %.3g noise variances (fires at 4), cut the residual "
              "at most %.3g times (2.5), are at most %.3g std (10); residual / within-pose noise at most %.3g (3)\n",
              logs, worst_explained, worst_cut, worst_significance, worst_misfit);
}

// offset_drift on static poses: fz's offset grows by 2 N over the first half of the poses (a sensor
// warming up), 24 poses of one row (the 100-pose log in small) or six of one second, with
// --bias: offset_drift names fz (24 poses: only fz), with a change of about the drift's size. The same
// poses without the drift raise nothing (above, and the 200 clean logs).
TEST(StaticPoses, OffsetDriftNamesAWarmingFz) {
  for (LogFrame frame : {LogFrame::kJoint, LogFrame::kSensor}) {
    for (int rows : {1, 1000}) {
      SCOPED_TRACE(std::string(frame == LogFrame::kJoint ? "joint" : "sensor") + (rows == 1 ? " 24x1" : " 6x1000"));
      StaticLogOptions o;
      o.frame = frame;
      o.rows_per_pose = rows;
      o.cycles = rows == 1 ? 4 : 1;
      o.drift_fz = 2.0;
      const std::string path = TestTmpPath("drift.csv");
      WriteStaticLog(path, o);
      const EstimationResult r = EstimateFromLog(path, Options(o));
      ASSERT_TRUE(r.static_poses.enabled);
      const Diagnostic* d = FindCode(r, kDiagnosticOffsetDrift);
      ASSERT_NE(d, nullptr) << Alarms(r);
      std::printf("  %s, %d row(s) per pose: %s\n", frame == LogFrame::kJoint ? "joint" : "sensor", rows,
                  d->message.c_str());
      EXPECT_NE(std::find(d->channels.begin(), d->channels.end(), "fz"), d->channels.end()) << d->message;
      // Six poses: the drift biases the mass, whose error on fy follows the poses' single sweep
      // (fy trends by 0.27 N); 24 poses (four sweeps) average that out.
      if (rows == 1) {
        EXPECT_EQ(d->channels, std::vector<std::string>{"fz"}) << d->message;
      }
      o.drift_fz = 0.0;
      WriteStaticLog(path, o);
      const EstimationResult clean = EstimateFromLog(path, Options(o));
      EXPECT_EQ(Alarms(clean), "");
    }
  }
}

// On static poses: the wrench negated (the load on the sensor), with and without
// --bias, one row or one second per pose, both frames: the wrench_sign error names --wrench-sign -1
// (and no offset_missing beside it: the offset fit's mass is negative too); with --wrench-sign -1
// nothing but the inertia's info.
TEST(StaticPoses, WrenchSignFiresOnNegatedPoses) {
  for (LogFrame frame : {LogFrame::kJoint, LogFrame::kSensor}) {
    for (int rows : {1, 1000}) {
      for (bool bias : {false, true}) {
        SCOPED_TRACE(std::string(frame == LogFrame::kJoint ? "joint" : "sensor") + (rows == 1 ? " 1 row" : " 1 s") +
                     (bias ? " bias" : " no bias"));
        StaticLogOptions o;
        o.frame = frame;
        o.rows_per_pose = rows;
        o.bias = bias;
        o.wrench_sign = -1.0;
        const std::string path = TestTmpPath("negated.csv");
        WriteStaticLog(path, o);
        LogEstimationOptions options = Options(o);
        const EstimationResult r = EstimateFromLog(path, options);
        ASSERT_TRUE(r.static_poses.enabled);
        const Diagnostic* d = FindCode(r, kDiagnosticWrenchSign);
        ASSERT_NE(d, nullptr) << Alarms(r);
        EXPECT_EQ(d->severity, DiagnosticSeverity::kError);
        EXPECT_NE(d->remedy.find("--wrench-sign -1"), std::string::npos) << d->remedy;
        EXPECT_EQ(FindCode(r, kDiagnosticOffsetMissing), nullptr) << Alarms(r);
        options.wrench_sign = -1.0;
        const EstimationResult fixed = EstimateFromLog(path, options);
        EXPECT_EQ(Alarms(fixed), "");
        EXPECT_LT(std::abs(fixed.consistent_phi.mass() - PosedPayload().mass) / PosedPayload().mass, 0.005);
      }
    }
  }
}

// model_misfit on static poses: a force the poses do not explain (±0.5 N on fy at alternate poses,
// a cable pulling differently in each pose) against the rows' scatter within their poses (one
// second each): names fy. Without it the same poses raise nothing (above).
TEST(StaticPoses, ModelMisfitNamesAForceThePosesDoNotExplain) {
  for (LogFrame frame : {LogFrame::kJoint, LogFrame::kSensor}) {
    SCOPED_TRACE(frame == LogFrame::kJoint ? "joint" : "sensor");
    StaticLogOptions o;
    o.frame = frame;
    o.rows_per_pose = 1000;
    o.extra_fy = 0.5;
    const std::string path = TestTmpPath("misfit.csv");
    WriteStaticLog(path, o);
    const EstimationResult r = EstimateFromLog(path, Options(o));
    ASSERT_TRUE(r.static_poses.enabled);
    const Diagnostic* d = FindCode(r, kDiagnosticModelMisfit);
    ASSERT_NE(d, nullptr) << Alarms(r);
    std::printf("  %s\n", d->message.c_str());
    ASSERT_EQ(d->channels.size(), 1u) << d->message;
    EXPECT_EQ(d->channels[0], "fy");
    EXPECT_EQ(FindCode(r, kDiagnosticOffsetMissing), nullptr);
  }
}

}  // namespace
}  // namespace heft
