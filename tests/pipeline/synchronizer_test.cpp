// Stream alignment: the synchroniser's interpolation (exact on the polynomials it should be exact
// on), its counters, the CSV stream readers' errors, and a UR5e log split into a 1 kHz wrench stream
// and a 500 Hz joint stream with a known latency, re-joined and estimated, and the latency estimated.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "heft/io/csv_log.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/pipeline/synchronizer.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

JointVector Vec(std::initializer_list<double> v) {
  JointVector x(static_cast<int>(v.size()));
  int i = 0;
  for (double e : v) x[i++] = e;
  return x;
}

// ---------------------------------------------------------------------------------------------
// Interpolation.

TEST(StreamSynchronizer, LinearInterpolationIsExactOnLinearJointData) {
  SynchronizerOptions o;
  o.joint_count = 3;
  o.offset_s = 0.0037;
  StreamSynchronizer sync(o);
  const auto q_of = [](double t) { return Vec({0.3 + 1.7 * t, -0.2 - 0.9 * t, 2.5 * t}); };
  // Joint states at irregular 2 ms ± 0.5 ms stamps, wrench samples at 1 kHz, pushed in time order.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> jitter(-0.0005, 0.0005);
  double tj = 0.0;
  int emitted = 0;
  double worst = 0.0;
  LogSample s;
  for (int k = 0; k < 1000; ++k) {
    const double tw = 0.01 + 0.001 * k;
    while (tj <= tw - o.offset_s + 0.003) {
      ASSERT_TRUE(sync.PushJoint(tj, q_of(tj)));
      tj += 0.002 + jitter(rng);
    }
    ASSERT_TRUE(sync.PushWrench(tw, Vec6::Constant(k)));
    while (sync.Pop(s)) {
      worst = std::max(worst, (s.q - q_of(s.t - o.offset_s)).cwiseAbs().maxCoeff());
      EXPECT_EQ(s.wrench[0], static_cast<double>(emitted));
      ++emitted;
    }
  }
  sync.Finish();
  EXPECT_EQ(emitted, 1000);
  EXPECT_EQ(sync.counters().wrenches_emitted, 1000u);
  EXPECT_EQ(sync.counters().wrenches_dropped(), 0u);
  EXPECT_LT(worst, 1e-13);
}

/// q(t) cubic in t, q̇ its derivative, q̈ linear: Hermite gives q exactly, linear q̈ exactly.
struct Cubic {
  JointVector c0 = Vec({0.1, -0.4}), c1 = Vec({0.8, 0.3}), c2 = Vec({-1.2, 2.0}), c3 = Vec({3.1, -2.6});
  JointVector q(double t) const { return c0 + t * (c1 + t * (c2 + t * c3)); }
  JointVector dq(double t) const { return c1 + t * (2 * c2 + 3 * t * c3); }
  JointVector ddq(double t) const { return 2 * c2 + 6 * t * c3; }
};

double WorstCubicError(bool have_dq, double* worst_ddq) {
  SynchronizerOptions o;
  o.joint_count = 2;
  o.have_dq = have_dq;
  o.have_ddq = have_dq;
  o.offset_s = -0.0011;  // negative: the joint stamps are the late ones
  StreamSynchronizer sync(o);
  const Cubic c;
  double worst = 0.0;
  *worst_ddq = 0.0;
  LogSample s;
  int j = 0;
  for (int k = 0; k < 500; ++k) {
    const double tw = 0.001 * k;
    for (; 0.004 * j <= tw - o.offset_s + 0.004; ++j) {  // 250 Hz joint states, 4 ms apart
      const double tj = 0.004 * j;
      EXPECT_TRUE(sync.PushJoint(tj, c.q(tj), c.dq(tj), c.ddq(tj)));
    }
    EXPECT_TRUE(sync.PushWrench(tw, Vec6::Zero()));
    while (sync.Pop(s)) {
      const double tau = s.t - o.offset_s;
      worst = std::max(worst, (s.q - c.q(tau)).cwiseAbs().maxCoeff());
      if (have_dq) *worst_ddq = std::max(*worst_ddq, (s.ddq - c.ddq(tau)).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

TEST(StreamSynchronizer, HermiteInterpolationIsExactOnCubicJointData) {
  double worst_ddq = 0.0;
  const double hermite = WorstCubicError(true, &worst_ddq);
  double unused = 0.0;
  const double linear = WorstCubicError(false, &unused);
  std::printf("cubic data, 4 ms joint spacing: Hermite q error %.3g rad, linear q̈ error %.3g, linear q error %.3g\n",
              hermite, worst_ddq, linear);
  EXPECT_LT(hermite, 1e-13);
  EXPECT_LT(worst_ddq, 1e-12);
  // Without q̇ the same data are interpolated linearly: the error is the chord's, h²/8·|q̈| ≈ 1e-5.
  EXPECT_GT(linear, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Counters.

TEST(StreamSynchronizer, CountsOutOfOrderDuplicateAndInvalidJointStates) {
  SynchronizerOptions o;
  o.joint_count = 2;
  StreamSynchronizer sync(o);
  EXPECT_TRUE(sync.PushJoint(0.010, Vec({0, 0})));
  EXPECT_TRUE(sync.PushJoint(0.012, Vec({1, 1})));
  EXPECT_FALSE(sync.PushJoint(0.011, Vec({9, 9})));  // late: older than the newest
  EXPECT_FALSE(sync.PushJoint(0.012, Vec({9, 9})));  // repeated stamp
  EXPECT_FALSE(sync.PushJoint(0.013, Vec({std::nan(""), 0})));
  EXPECT_FALSE(sync.PushJoint(0.013, Vec({1, 2, 3})));  // wrong length
  EXPECT_TRUE(sync.PushJoint(0.014, Vec({2, 2})));
  const SynchronizerCounters& c = sync.counters();
  EXPECT_EQ(c.joints_accepted, 3u);
  EXPECT_EQ(c.joints_out_of_order, 1u);
  EXPECT_EQ(c.joints_duplicate, 1u);
  EXPECT_EQ(c.joints_invalid, 2u);
  // The dropped states did not enter the interpolation: at 0.011 q is the mean of 0 and 1.
  ASSERT_TRUE(sync.PushWrench(0.011, Vec6::Zero()));
  LogSample s;
  ASSERT_TRUE(sync.Pop(s));
  EXPECT_NEAR(s.q[0], 0.5, 1e-12);
}

TEST(StreamSynchronizer, CountsStaleGapOutOfOrderOverflowAndUnmatchedWrenches) {
  SynchronizerOptions o;
  o.joint_count = 1;
  o.offset_s = 0.002;
  o.max_gap_s = 0.01;
  o.wrench_capacity = 3;
  o.output_capacity = 2;
  StreamSynchronizer sync(o);
  ASSERT_TRUE(sync.PushJoint(1.0, Vec({0})));
  EXPECT_TRUE(sync.PushWrench(1.001, Vec6::Zero()));  // 1.001 − 0.002 < 1.0: stale
  EXPECT_EQ(sync.counters().wrenches_stale, 1u);
  EXPECT_FALSE(sync.PushWrench(1.001, Vec6::Zero()));  // repeated stamp
  EXPECT_FALSE(sync.PushWrench(1.0005, Vec6::Zero()));  // older
  EXPECT_FALSE(sync.PushWrench(1.003, Vec6::Constant(std::nan(""))));
  EXPECT_EQ(sync.counters().wrenches_out_of_order, 2u);
  EXPECT_EQ(sync.counters().wrenches_invalid, 1u);

  EXPECT_TRUE(sync.PushWrench(1.002, Vec6::Constant(1)));  // exactly on the joint state: emitted
  EXPECT_EQ(sync.ready(), 1u);
  // Four samples after the newest joint state wait; the queue holds three, the oldest gives way.
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(sync.PushWrench(1.004 + 0.001 * k, Vec6::Constant(2 + k)));
  EXPECT_EQ(sync.pending(), 3u);
  EXPECT_EQ(sync.counters().wrenches_overflow, 1u);
  // A joint state 30 ms later: the waiting samples fall into a 30 ms hole (> max gap).
  ASSERT_TRUE(sync.PushJoint(1.030, Vec({3})));
  EXPECT_EQ(sync.counters().wrenches_gap, 3u);
  // Output room: two slots. Three more samples inside a normal interval: two emitted, one waits.
  ASSERT_TRUE(sync.PushJoint(1.035, Vec({4})));
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(sync.PushWrench(1.033 + 0.001 * k, Vec6::Constant(10 + k)));
  EXPECT_EQ(sync.ready(), 2u);  // the sample of 1.002 and the first of these
  EXPECT_EQ(sync.pending(), 2u);
  LogSample s;
  ASSERT_TRUE(sync.Pop(s));
  EXPECT_EQ(s.wrench[0], 1.0);
  EXPECT_DOUBLE_EQ(s.q[0], 0.0);
  ASSERT_TRUE(sync.Pop(s));
  EXPECT_EQ(s.wrench[0], 10.0);
  EXPECT_NEAR(s.q[0], 3.2, 1e-12);  // at 1.031 between (1.030, 3) and (1.035, 4)
  EXPECT_EQ(sync.ready(), 2u);  // Pop made room and the waiting samples moved on
  // A sample after the newest joint state stays pending until Finish.
  EXPECT_TRUE(sync.PushWrench(1.040, Vec6::Zero()));
  sync.Finish();
  const SynchronizerCounters& c = sync.counters();
  EXPECT_EQ(c.wrenches_unmatched, 1u);
  EXPECT_EQ(c.wrenches_emitted, 4u);
  EXPECT_EQ(c.wrenches_received, c.wrenches_emitted + c.wrenches_dropped());
}

TEST(StreamSynchronizer, RejectsBadOptions) {
  SynchronizerOptions o;
  EXPECT_THROW(StreamSynchronizer{o}, std::invalid_argument);  // no joints
  o.joint_count = 2;
  o.have_ddq = true;
  EXPECT_THROW(StreamSynchronizer{o}, std::invalid_argument);
  o.have_ddq = false;
  o.max_gap_s = 0.0;
  EXPECT_THROW(StreamSynchronizer{o}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// CSV stream readers.

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(StreamCsv, ErrorsNameFileLineColumnAndField) {
  const std::string j = TestTmpPath("bad_joints.csv");
  WriteText(j, "t,q1,q2\n0,0.1,0.2\n\n0.002,0.1,abc\n");
  JointCsvReader reader(j);
  EXPECT_EQ(reader.joint_count(), 2);
  EXPECT_FALSE(reader.has_dq());
  double t;
  JointVector q, dq, ddq;
  ASSERT_TRUE(reader.Next(t, q, dq, ddq));
  try {
    reader.Next(t, q, dq, ddq);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()), j + ":4:3: column 'q2': not a finite number: 'abc'");
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.column(), 3u);
    EXPECT_EQ(e.field(), "q2");
  }
  const std::string w = TestTmpPath("bad_wrench.csv");
  WriteText(w, "t,fx,fy,fz,tx,ty\n");
  try {
    WrenchCsvReader r(w);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(w + ":1: missing column(s) 'tz'; the file's columns are: t, fx, fy, fz, tx, ty.", 0),
              0u)
        << e.what();
  }
  WriteText(w, "t,fx,fy,fz,tx,ty,tz\n0,1,2,3,4,5,6\n0.001,1,2,3\n");
  WrenchCsvReader r(w);
  Vec6 F;
  ASSERT_TRUE(r.Next(t, F));
  EXPECT_EQ(F[5], 6.0);
  try {
    r.Next(t, F);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()), w + ":3:5: column 'tx': missing (the row has 4 field(s), the header 7)");
  }
  EXPECT_THROW(JointCsvReader(j, 6), LogFormatError);  // the robot has 6 joints, the file 2
}

// ---------------------------------------------------------------------------------------------
// A UR5e log split into two streams with a known latency, joined again and estimated.

struct SplitOptions {
  double duration_s = 10.0;
  double wrench_rate_hz = 1000.0;
  double joint_rate_hz = 500.0;
  double latency_s = 0.0;  ///< the wrench stamps are late by this (the true offset)
  bool write_dq = true, write_ddq = true;
  double sigma_force = 0.05, sigma_torque = 0.0025;  // Nadeau et al. 2023 "low" noise, as in README
  std::uint64_t seed = 11;
};

/// Wrench stamped t_w = k / rate holds the payload wrench at t_w − latency; joint states at j / rate
/// hold the exact trajectory at their stamps.
void WriteSplitStreams(const std::string& wrench_path, const std::string& joint_path, const Robot& robot,
                       const RigidPayload& payload, const test::JointTrajectory& trajectory, const SplitOptions& o) {
  RobotData data;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> force(0.0, o.sigma_force), torque(0.0, o.sigma_torque);
  JointVector q, dq, ddq;
  std::FILE* w = std::fopen(wrench_path.c_str(), "w");
  std::fprintf(w, "t,fx,fy,fz,tx,ty,tz\n");
  for (int k = 0; k * (1.0 / o.wrench_rate_hz) < o.duration_s; ++k) {
    const double t = k / o.wrench_rate_hz;
    trajectory.Evaluate(t - o.latency_s, q, dq, ddq);
    Vec6 F = PayloadWrench(payload, robot.SensorMotionFromJointState(q, dq, ddq, data).motion());
    for (int i = 0; i < 3; ++i) F[i] += force(rng);
    for (int i = 3; i < 6; ++i) F[i] += torque(rng);
    std::fprintf(w, "%.17g", t);
    for (int i = 0; i < 6; ++i) std::fprintf(w, ",%.17g", F[i]);
    std::fprintf(w, "\n");
  }
  std::fclose(w);
  const int n = robot.model().dof();
  std::FILE* j = std::fopen(joint_path.c_str(), "w");
  std::fprintf(j, "t");
  for (int i = 1; i <= n; ++i) std::fprintf(j, ",q%d", i);
  for (int i = 1; o.write_dq && i <= n; ++i) std::fprintf(j, ",dq%d", i);
  for (int i = 1; o.write_ddq && i <= n; ++i) std::fprintf(j, ",ddq%d", i);
  std::fprintf(j, "\n");
  for (int k = 0; k * (1.0 / o.joint_rate_hz) < o.duration_s; ++k) {
    const double t = k / o.joint_rate_hz;
    trajectory.Evaluate(t, q, dq, ddq);
    std::fprintf(j, "%.17g", t);
    for (int i = 0; i < n; ++i) std::fprintf(j, ",%.17g", q[i]);
    for (int i = 0; o.write_dq && i < n; ++i) std::fprintf(j, ",%.17g", dq[i]);
    for (int i = 0; o.write_ddq && i < n; ++i) std::fprintf(j, ",%.17g", ddq[i]);
    std::fprintf(j, "\n");
  }
  std::fclose(j);
}

RigidPayload Payload() {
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

Errors JoinAndEstimate(const std::string& wrench, const std::string& joints, const RobotModel& model, double offset,
                       const RigidPayload& payload, const std::string& log, JoinReport* report = nullptr) {
  JoinOptions jo;
  jo.offset_s = offset;
  jo.expected_joints = model.dof();
  const JoinReport r = JoinCsvToLog(wrench, joints, jo, log);
  if (report) *report = r;
  LogEstimationOptions eo;
  eo.robot = model;
  return ErrorsOf(EstimateFromLog(log, eo), payload);
}

class SplitUr5e : public ::testing::TestWithParam<double> {};

TEST_P(SplitUr5e, JoinedWithTheTrueOffsetEstimatesTheTruthAndTheOffsetIsFound) {
  const double latency = GetParam();
  const RobotModel model = RobotPreset("ur5e");
  const Robot robot(model);
  const RigidPayload payload = Payload();
  const test::JointTrajectory trajectory(6, 2);
  SplitOptions so;
  so.latency_s = latency;
  const std::string tag = std::to_string(static_cast<int>(latency * 1000 + 0.5));
  const std::string wrench = TestTmpPath("ur5e_wrench_" + tag + ".csv"),
                    joints = TestTmpPath("ur5e_joints_" + tag + ".csv");
  WriteSplitStreams(wrench, joints, robot, payload, trajectory, so);

  JoinReport report;
  const Errors right =
      JoinAndEstimate(wrench, joints, model, latency, payload, TestTmpPath("ur5e_log_" + tag + ".csv"), &report);
  const Errors zero = JoinAndEstimate(wrench, joints, model, 0.0, payload, TestTmpPath("ur5e_log0_" + tag + ".csv"));
  std::printf("latency %.0f ms, joined with it: mass %.4f %%, COM %.4f mm, inertia %.3f %%; joined with 0: "
              "mass %.4f %%, COM %.4f mm, inertia %.3f %% (%zu of %zu wrench samples joined, %zu stale, %zu unmatched)\n",
              latency * 1e3, 100 * right.mass, 1e3 * right.com, 100 * right.inertia, 100 * zero.mass, 1e3 * zero.com,
              100 * zero.inertia, report.counters.wrenches_emitted, report.wrench_rows, report.counters.wrenches_stale,
              report.counters.wrenches_unmatched);
  // Only the samples whose t − latency falls before the first joint state are lost.
  EXPECT_EQ(report.counters.wrenches_emitted + report.counters.wrenches_stale, report.wrench_rows);
  EXPECT_LE(report.counters.wrenches_stale, static_cast<std::size_t>(latency * 1000) + 1);
  // The project's accuracy targets (README: 0.5 %, 1 mm, 2 %).
  EXPECT_LT(right.mass, 0.005);
  EXPECT_LT(right.com, 1e-3);
  EXPECT_LT(right.inertia, 0.02);
  // Ignoring the latency is measurably worse.
  EXPECT_GT(zero.inertia, 2 * right.inertia);

  OffsetEstimationOptions oo;
  oo.max_offset_s = 0.05;
  const OffsetEstimate e = EstimateTimeOffset(wrench, joints, model, oo);
  std::printf("latency %.1f ms: estimated %.4f ms (error %.1f µs), grid step %.2f ms, %zu + %zu evaluations, "
              "residual %.4g (at 0: %.4g)\n",
              latency * 1e3, e.offset_s * 1e3, (e.offset_s - latency) * 1e6, e.grid_step_s * 1e3, e.grid.size(),
              e.refinement.size(), e.residual, e.grid[e.grid.size() / 2].residual);
  // Stated resolution: 0.1 ms (a twentieth of the 2 ms joint period).
  EXPECT_NEAR(e.offset_s, latency, 1e-4);
  // The residual curve has its minimum at the estimate: every grid point is at least as large.
  for (const OffsetResidual& r : e.grid) EXPECT_GE(r.residual, e.residual);
}

INSTANTIATE_TEST_SUITE_P(Latencies, SplitUr5e, ::testing::Values(0.003, 0.017));

TEST(SplitUr5e, PositionsOnlyJointStreamIsJoinedLinearlyAndTheOffsetFound) {
  const RobotModel model = RobotPreset("ur5e");
  const Robot robot(model);
  const RigidPayload payload = Payload();
  const test::JointTrajectory trajectory(6, 2);
  SplitOptions so;
  so.latency_s = 0.017;
  so.write_dq = so.write_ddq = false;
  const std::string wrench = TestTmpPath("ur5e_q_wrench.csv"), joints = TestTmpPath("ur5e_q_joints.csv");
  WriteSplitStreams(wrench, joints, robot, payload, trajectory, so);
  const Errors right = JoinAndEstimate(wrench, joints, model, so.latency_s, payload, TestTmpPath("ur5e_q_log.csv"));
  const Errors zero = JoinAndEstimate(wrench, joints, model, 0.0, payload, TestTmpPath("ur5e_q_log0.csv"));
  const OffsetEstimate e = EstimateTimeOffset(wrench, joints, model);
  std::printf("positions only, latency 17 ms: joined with it mass %.4f %%, COM %.4f mm, inertia %.3f %%; with 0: "
              "mass %.4f %%, COM %.4f mm, inertia %.3f %%; estimated offset %.4f ms\n",
              100 * right.mass, 1e3 * right.com, 100 * right.inertia, 100 * zero.mass, 1e3 * zero.com,
              100 * zero.inertia, e.offset_s * 1e3);
  EXPECT_LT(right.mass, 0.005);
  EXPECT_LT(right.com, 1e-3);
  EXPECT_LT(right.inertia, 0.02);
  EXPECT_GT(zero.inertia, 2 * right.inertia);
  EXPECT_NEAR(e.offset_s, so.latency_s, 1e-4);
}

}  // namespace
}  // namespace heft
