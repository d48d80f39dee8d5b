// Joint trajectories: rest at the ends of Fourier series, q̇ and q̈ of every trajectory type against
// central finite differences of q, the spline against known functions, file errors, limits.
#include "heft/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "heft/io/csv_log.hpp"
#include "heft/robot/robot_loader.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string TmpPath(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

void WriteTrajectory(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

/// Largest |q̇ − Dq| and |q̈ − D²q| over `times`, with central differences of q (step h), each relative
/// to max(1, the largest |q̇| or |q̈| seen).
struct FdError {
  double velocity = 0.0, acceleration = 0.0;
};
FdError CompareWithFiniteDifferences(const Trajectory& traj, const std::vector<double>& times) {
  // Steps balance truncation (h² q‴ / 6, h² q⁗ / 12) against rounding (ε q / h, ε q / h²).
  const double hv = 1e-5, ha = 1e-4;
  JointVector q, dq, ddq, qp, qm, d1, d2;
  double ev = 0.0, ea = 0.0, sv = 1.0, sa = 1.0;
  for (double t : times) {
    traj.Evaluate(t, q, dq, ddq);
    traj.Evaluate(t + hv, qp, d1, d2);
    traj.Evaluate(t - hv, qm, d1, d2);
    const JointVector fd_v = (qp - qm) / (2.0 * hv);
    traj.Evaluate(t + ha, qp, d1, d2);
    traj.Evaluate(t - ha, qm, d1, d2);
    const JointVector fd_a = (qp - 2.0 * q + qm) / (ha * ha);
    ev = std::max(ev, (dq - fd_v).cwiseAbs().maxCoeff());
    ea = std::max(ea, (ddq - fd_a).cwiseAbs().maxCoeff());
    sv = std::max(sv, dq.cwiseAbs().maxCoeff());
    sa = std::max(sa, ddq.cwiseAbs().maxCoeff());
  }
  return {ev / sv, ea / sa};
}

std::vector<double> InteriorTimes(double duration, int count, std::uint64_t seed, double guard) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(guard, duration - guard);
  std::vector<double> t(static_cast<std::size_t>(count));
  for (auto& x : t) x = u(rng);
  return t;
}

TEST(FourierTrajectory, RestsAtBothEndsForRandomParameters) {
  std::mt19937_64 rng(11);
  double worst = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    FourierSpec spec;
    spec.dof = 1 + static_cast<int>(rng() % 12);
    spec.harmonics = 2 + static_cast<int>(rng() % 10);
    spec.period = 0.5 + static_cast<double>(rng() % 200) / 10.0;
    spec.periods = 1 + static_cast<int>(rng() % 4);
    std::normal_distribution<double> normal(0.0, 2.0);
    Eigen::VectorXd p(FourierTrajectory::ParameterCount(spec.dof, spec.harmonics));
    for (auto& x : p) x = normal(rng);
    const FourierTrajectory traj(spec, p);
    // The coefficients really are non-trivial (the constraints do not zero them).
    ASSERT_GT(traj.a().cwiseAbs().maxCoeff(), 0.1);
    ASSERT_GT(traj.b().cwiseAbs().maxCoeff(), 0.1);
    // Relative to the size of the sums that must cancel: Σ_k |a_jk| for q̇, ω_f·Σ_k k·|b_jk| for q̈.
    const double w = 2.0 * std::numbers::pi / spec.period;
    double scale_v = 0.0, scale_a = 0.0;
    for (int j = 0; j < spec.dof; ++j) {
      double sv = 0.0, sa = 0.0;
      for (int k = 0; k < spec.harmonics; ++k) {
        sv += std::abs(traj.a()(j, k));
        sa += w * (k + 1) * std::abs(traj.b()(j, k));
      }
      scale_v = std::max(scale_v, sv);
      scale_a = std::max(scale_a, sa);
    }
    JointVector q, dq, ddq;
    for (double t : {0.0, traj.duration()}) {
      traj.Evaluate(t, q, dq, ddq);
      worst = std::max({worst, dq.cwiseAbs().maxCoeff() / scale_v, ddq.cwiseAbs().maxCoeff() / scale_a});
    }
    // Mid-way it moves.
    traj.Evaluate(0.37 * spec.period, q, dq, ddq);
    EXPECT_GT(dq.cwiseAbs().maxCoeff(), 1e-3);
  }
  std::printf("[ fourier ends ] largest |dq|, |ddq| at t = 0 and t = end over 50 random series, relative: %.3g\n", worst);
  EXPECT_LT(worst, 1e-12);
}

TEST(FourierTrajectory, ParametersRoundTripAndMatchTheSeriesFormula) {
  FourierSpec spec{3, 4, 2.5, 2};
  Eigen::VectorXd p = Eigen::VectorXd::LinSpaced(FourierTrajectory::ParameterCount(3, 4), -1.0, 1.3);
  const FourierTrajectory traj(spec, p);
  EXPECT_LT((traj.parameters() - p).cwiseAbs().maxCoeff(), 1e-14);
  // Direct evaluation of Swevers et al.'s formula with std::sin/cos per harmonic.
  const double w = 2.0 * std::numbers::pi / spec.period;
  JointVector q, dq, ddq;
  for (double t : {0.1, 1.7, 3.3, 4.9}) {
    traj.Evaluate(t, q, dq, ddq);
    for (int j = 0; j < 3; ++j) {
      double qj = p[j], dqj = 0.0, ddqj = 0.0;
      for (int k = 1; k <= 4; ++k) {
        const double a = traj.a()(j, k - 1), b = traj.b()(j, k - 1), s = std::sin(k * w * t), c = std::cos(k * w * t);
        qj += a / (k * w) * s - b / (k * w) * c;
        dqj += a * c + b * s;
        ddqj += k * w * (-a * s + b * c);
      }
      EXPECT_NEAR(q[j], qj, 1e-12);
      EXPECT_NEAR(dq[j], dqj, 1e-12);
      EXPECT_NEAR(ddq[j], ddqj, 1e-12);
    }
  }
  EXPECT_THROW(FourierTrajectory(spec, Eigen::VectorXd::Zero(5)), std::invalid_argument);
  EXPECT_THROW(FourierTrajectory(FourierSpec{3, 1, 2.5, 1}, Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(FourierTrajectory(FourierSpec{3, 4, -1.0, 1}, p), std::invalid_argument);
}

TEST(Trajectories, VelocityAndAccelerationMatchFiniteDifferences) {
  const RobotModel panda = RobotPreset("panda");
  JointVector q0(7);
  q0 << 0.0, 0.2, 0.0, -1.5, 0.0, 1.8, 0.3;

  FourierSpec spec{7, 5, 8.0, 2};
  const FourierTrajectory fourier = FourierTrajectory::Random(spec, q0, 4);
  const SineTrajectory sine(q0, 3, 0.3, 1.7, 6.0, 1.5);
  const StopAndGoTrajectory stop_go = StopAndGoTrajectory::Random(panda, 5, 9);
  const std::string path = TmpPath("fd.csv");
  WriteTrajectoryCsv(path, fourier, 50.0);
  const FileTrajectory file(path, 7);

  struct Case {
    const char* name;
    const Trajectory* traj;
  };
  for (const Case& c : {Case{"fourier", &fourier}, Case{"sine", &sine}, Case{"stop-and-go", &stop_go},
                        Case{"file", &file}}) {
    const FdError e = CompareWithFiniteDifferences(*c.traj, InteriorTimes(c.traj->duration(), 400, 5, 1e-3));
    std::printf("[ fd ] %-12s relative error dq %.2g, ddq %.2g\n", c.name, e.velocity, e.acceleration);
    EXPECT_LT(e.velocity, 1e-7) << c.name;
    EXPECT_LT(e.acceleration, 1e-5) << c.name;
  }
}

TEST(SineTrajectory, StartsAndEndsAtRestAndOscillatesInBetween) {
  JointVector q0(6);
  q0 << 0.1, -1.2, 1.0, -1.4, -1.57, 0.0;
  const double A = 0.2, f = 2.0;
  const SineTrajectory sine(q0, 4, A, f, 5.0, 1.0);
  JointVector q, dq, ddq;
  for (double t : {0.0, 5.0}) {
    sine.Evaluate(t, q, dq, ddq);
    EXPECT_LT((q - q0).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT(dq.cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT(ddq.cwiseAbs().maxCoeff(), 1e-15);
  }
  // On the plateau: exactly the sine, other joints still.
  const double t = 2.3;
  sine.Evaluate(t, q, dq, ddq);
  EXPECT_NEAR(q[4] - q0[4], A * std::sin(2 * std::numbers::pi * f * t), 1e-14);
  EXPECT_NEAR(dq[4], A * 2 * std::numbers::pi * f * std::cos(2 * std::numbers::pi * f * t), 1e-12);
  EXPECT_EQ(dq[0], 0.0);
  EXPECT_EQ(q[2], q0[2]);
  EXPECT_THROW(SineTrajectory(q0, 6, A, f, 5.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SineTrajectory(q0, 1, A, f, 5.0, 3.0), std::invalid_argument);
}

TEST(EvaluateLimits, MatchesTheAnalyticPeaksOfASine) {
  const RobotModel panda = RobotPreset("panda");
  JointVector q0(7);
  q0 << 0.0, 0.2, 0.0, -1.5, 0.0, 1.8, 0.3;
  const double A = 0.4, f = 0.5;
  const SineTrajectory sine(q0, 1, A, f, 20.0, 2.0);
  const LimitUsage u = EvaluateLimits(sine, panda, 1e-3);
  const JointLimits& l = panda.links[1].limits;
  const double w = 2 * std::numbers::pi * f;
  // Joint 2's range is symmetric (±1.7628), centre 0: position usage |0.2 ± A| / 1.7628.
  EXPECT_NEAR(u.position[1], (0.2 + A) / l.q_max, 1e-6);
  EXPECT_NEAR(u.velocity[1], A * w / l.dq_max, 1e-4);
  // q̈ = A·(ë·sin + 2ė·ω·cos − e·ω²·sin): at least the plateau's A·ω², at most with the envelope's
  // peaks |ė| ≤ 1.875/fade and |ë| ≤ (10/√3)/fade² added.
  const double fade = 2.0;
  EXPECT_GE(u.acceleration[1], A * w * w / l.ddq_max * (1 - 1e-6));
  EXPECT_LE(u.acceleration[1], A * (w * w + 2 * 1.875 / fade * w + 10 / std::sqrt(3.0) / (fade * fade)) / l.ddq_max);
  EXPECT_EQ(u.velocity[0], 0.0);
  EXPECT_TRUE(u.Holds());
  const SineTrajectory fast(q0, 1, A, 5.0, 20.0, 2.0);
  EXPECT_FALSE(EvaluateLimits(fast, panda).Holds());
}

TEST(FourierTrajectory, ScaleToLimitsHitsTheTarget) {
  for (const char* name : {"ur5e", "panda"}) {
    const RobotModel robot = RobotPreset(name);
    JointVector q0 = JointVector::Zero(robot.dof());
    for (int j = 0; j < robot.dof(); ++j) {
      const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      q0[j] = 0.5 * (l.q_min + l.q_max);
    }
    FourierTrajectory traj = FourierTrajectory::Random(FourierSpec{robot.dof(), 5, 10.0, 1}, q0, 3);
    const double factor = ScaleToLimits(traj, robot, 0.9, 0.01);
    EXPECT_GT(factor, 0.0);
    const LimitUsage u = EvaluateLimits(traj, robot, 0.01);
    EXPECT_NEAR(u.worst, 0.9, 1e-9) << name;
    // A finer grid finds at most a sliver more (sampling of a smooth series).
    EXPECT_LT(EvaluateLimits(traj, robot, 1e-4).worst, 0.9 * 1.001) << name;
  }
}

TEST(StopAndGoTrajectory, RespectsItsLimitsAndStopsAtEveryWaypoint) {
  const RobotModel panda = RobotPreset("panda");
  StopAndGoOptions o;
  o.velocity_fraction = 0.6;
  o.acceleration_fraction = 0.4;
  o.dwell = 0.8;
  const StopAndGoTrajectory traj = StopAndGoTrajectory::Random(panda, 6, 21, o);
  const LimitUsage u = EvaluateLimits(traj, panda, 1e-3);
  std::printf("[ stop-and-go ] %zu waypoints, %.2f s, worst velocity usage %.4f, acceleration %.4f\n",
              traj.waypoints().size(), traj.duration(), u.velocity.maxCoeff(), u.acceleration.maxCoeff());
  EXPECT_LE(u.velocity.maxCoeff(), 0.6 + 1e-9);
  EXPECT_LE(u.acceleration.maxCoeff(), 0.4 + 1e-9);
  EXPECT_LT(u.position.maxCoeff(), 1.0);
  // The timing is tight: some joint reaches its velocity or acceleration share in every move.
  for (int i = 0; i + 1 < static_cast<int>(traj.waypoints().size()); ++i) {
    double peak = 0.0;
    JointVector q, dq, ddq;
    for (double s = 0.0; s <= 1.0; s += 1e-3) {
      traj.Evaluate(traj.move_start(i) + s * traj.move_time(i), q, dq, ddq);
      for (int j = 0; j < 7; ++j) {
        const JointLimits& l = panda.links[static_cast<std::size_t>(j)].limits;
        peak = std::max({peak, std::abs(dq[j]) / (0.6 * l.dq_max), std::abs(ddq[j]) / (0.4 * l.ddq_max)});
      }
    }
    EXPECT_GT(peak, 0.999) << "move " << i;
    EXPECT_LE(peak, 1.0 + 1e-9) << "move " << i;
  }
  // Every stop: at the waypoint, at rest, for the dwell.
  JointVector q, dq, ddq;
  for (int i = 0; i + 1 < static_cast<int>(traj.waypoints().size()); ++i) {
    const double arrive = traj.move_start(i) + traj.move_time(i);
    for (double t : {arrive + 1e-9, arrive + 0.5 * o.dwell, arrive + o.dwell - 1e-9}) {
      traj.Evaluate(t, q, dq, ddq);
      EXPECT_LT((q - traj.waypoints()[static_cast<std::size_t>(i + 1)]).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT(dq.cwiseAbs().maxCoeff(), 1e-7);
      EXPECT_LT(ddq.cwiseAbs().maxCoeff(), 1e-4);
    }
  }
  traj.Evaluate(0.5 * o.dwell, q, dq, ddq);
  EXPECT_EQ(q, traj.waypoints().front());
  EXPECT_EQ(dq.cwiseAbs().maxCoeff(), 0.0);
  traj.Evaluate(traj.duration(), q, dq, ddq);
  EXPECT_EQ(q, traj.waypoints().back());
  // Given waypoints outside the range are refused.
  std::vector<JointVector> bad(2, JointVector::Zero(7));
  EXPECT_THROW(StopAndGoTrajectory(panda, bad), std::invalid_argument);  // q4 = 0 is above its maximum
}

TEST(FileTrajectory, SplineReproducesCubicsExactlyAndSmoothFunctionsClosely) {
  // A cubic polynomial: not-a-knot reproduces it exactly, on any spacing.
  const std::string cubic = TmpPath("cubic.csv");
  {
    std::ofstream f(cubic);
    f << "t,q1,q2\n";
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> step(0.02, 0.2);
    for (double t = 1.0; t < 4.0; t += step(rng)) {
      f.precision(17);
      f << t << "," << 0.5 - t + 0.3 * t * t - 0.05 * t * t * t << "," << 2.0 * t << "\n";
    }
  }
  const FileTrajectory c(cubic, 2);
  EXPECT_EQ(c.time_offset(), 1.0);
  JointVector q, dq, ddq;
  double worst = 0.0;
  for (double tt = 0.0; tt <= c.duration(); tt += 0.0137) {
    c.Evaluate(tt, q, dq, ddq);
    const double t = tt + 1.0;
    worst = std::max({worst, std::abs(q[0] - (0.5 - t + 0.3 * t * t - 0.05 * t * t * t)),
                      std::abs(dq[0] - (-1.0 + 0.6 * t - 0.15 * t * t)), std::abs(ddq[0] - (0.6 - 0.3 * t)),
                      std::abs(dq[1] - 2.0), std::abs(ddq[1])});
  }
  EXPECT_LT(worst, 1e-9);

  // A smooth non-polynomial function: errors shrink as h⁴ (q), h³ (q̇), h² (q̈) in the interior.
  const auto f = [](double t) { return std::sin(1.3 * t) + 0.5 * std::cos(0.7 * t); };
  const auto df = [](double t) { return 1.3 * std::cos(1.3 * t) - 0.35 * std::sin(0.7 * t); };
  const auto ddf = [](double t) { return -1.69 * std::sin(1.3 * t) - 0.245 * std::cos(0.7 * t); };
  double err_dd[2] = {0.0, 0.0};
  for (int level = 0; level < 2; ++level) {
    const double h = level == 0 ? 0.02 : 0.01;
    const std::string p = TmpPath("smooth.csv");
    {
      std::ofstream out(p);
      out.precision(17);
      out << "t,q1\n";
      for (int i = 0; i * h <= 10.0 + 1e-12; ++i) out << i * h << "," << f(i * h) << "\n";
    }
    const FileTrajectory s(p, 1);
    double eq = 0.0, ed = 0.0, edd = 0.0;
    for (double t = 0.5; t < 9.5; t += 0.00731) {
      s.Evaluate(t, q, dq, ddq);
      eq = std::max(eq, std::abs(q[0] - f(t)));
      ed = std::max(ed, std::abs(dq[0] - df(t)));
      edd = std::max(edd, std::abs(ddq[0] - ddf(t)));
    }
    std::printf("[ spline ] h = %.2f s: max error q %.2g, dq %.2g, ddq %.2g\n", h, eq, ed, edd);
    EXPECT_LT(eq, 1e-7);
    EXPECT_LT(ed, 1e-5);
    EXPECT_LT(edd, 1e-3);
    err_dd[level] = edd;
  }
  EXPECT_GT(err_dd[0] / err_dd[1], 3.0);  // second order in h
}

TEST(FileTrajectory, WrittenTrajectoryReadsBack) {
  const RobotModel ur5e = RobotPreset("ur5e");
  FourierTrajectory traj = FourierTrajectory::Random(FourierSpec{6, 5, 10.0, 1}, JointVector::Zero(6), 8);
  ScaleToLimits(traj, ur5e, 0.9);
  const std::string path = TmpPath("roundtrip.csv");
  WriteTrajectoryCsv(path, traj, 200.0);
  const FileTrajectory back(path, 6);
  EXPECT_EQ(back.rows(), 2001u);
  EXPECT_DOUBLE_EQ(back.duration(), traj.duration());
  JointVector q, dq, ddq, qf, dqf, ddqf;
  double eq_knot = 0.0, eq = 0.0, ed = 0.0, edd = 0.0, qmax = 0.0;
  for (int i = 0; i <= 2000; i += 7) {
    traj.Evaluate(i / 200.0, q, dq, ddq);
    back.Evaluate(i / 200.0, qf, dqf, ddqf);
    eq_knot = std::max(eq_knot, (q - qf).cwiseAbs().maxCoeff());
    qmax = std::max(qmax, q.cwiseAbs().maxCoeff());
  }
  for (double t = 0.013; t < 10.0; t += 0.0371) {
    traj.Evaluate(t, q, dq, ddq);
    back.Evaluate(t, qf, dqf, ddqf);
    eq = std::max(eq, (q - qf).cwiseAbs().maxCoeff());
    ed = std::max(ed, (dq - dqf).cwiseAbs().maxCoeff());
    edd = std::max(edd, (ddq - ddqf).cwiseAbs().maxCoeff());
  }
  std::printf("[ file round trip ] 200 Hz: q at knots %.2g, between %.2g; dq %.2g; ddq %.2g\n", eq_knot, eq, ed, edd);
  EXPECT_LT(eq_knot, 8 * std::numeric_limits<double>::epsilon() * qmax);  // the written values, to rounding
  EXPECT_LT(eq, 1e-7);
  EXPECT_LT(ed, 1e-5);
  EXPECT_LT(edd, 1e-2);
  EXPECT_TRUE(EvaluateLimits(back, ur5e).Holds());
}

TEST(FileTrajectory, ErrorsNameFileLineAndField) {
  struct Bad {
    const char* text;
    std::size_t line;
    const char* field;
    const char* words;
  };
  std::string many = "t,q1,q2,q3\n";
  for (int i = 0; i < 15; ++i) many += std::to_string(i * 0.01) + ",0,0,0\n";  // lines 2..16
  many += "0.2,0,0,abc\n";                                                         // line 17
  const Bad cases[] = {
      {many.c_str(), 17, "q3", "not a number: 'abc'"},
      {"t,q1\n0,0\n0.1,nan\n", 3, "q1", "non-finite"},
      {"t,q1\n0,0\n# comment\n\n0,1\n", 5, "t", "not after"},
      {"t,q1,q2\n0,0,0\n0.1,0\n", 3, "q2", "row has 2 fields, header has 3"},
      {"t,q2\n0,0\n", 1, "q1", "header must be"},
      {"t,q1\n0,0\n", 0, "", "at least two rows"},
      {"", 0, "", "empty file"},
  };
  for (const Bad& c : cases) {
    const std::string path = TmpPath("bad.csv");
    WriteTrajectory(path, c.text);
    try {
      FileTrajectory traj(path);
      ADD_FAILURE() << "no error for: " << c.text;
    } catch (const LogFormatError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.line(), c.line) << msg;
      EXPECT_EQ(e.field(), c.field) << msg;
      EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
      if (c.line > 0) {
        EXPECT_NE(msg.find(path + ":" + std::to_string(c.line) + ": field '" + c.field + "'"), std::string::npos) << msg;
      }
      EXPECT_NE(msg.find(c.words), std::string::npos) << msg;
    }
  }
  const std::string path = TmpPath("dof.csv");
  WriteTrajectory(path, "t,q1,q2\n0,0,0\n1,1,1\n");
  EXPECT_THROW(FileTrajectory(path, 6), LogFormatError);
  EXPECT_THROW(FileTrajectory(TmpPath("does_not_exist.csv")), LogFormatError);
  // CRLF, a byte-order mark, spaces and comments are fine.
  WriteTrajectory(path, "\xEF\xBB\xBF# written by hand\r\nt, q1\r\n0, 1\r\n0.5,+2\r\n1 ,3\r\n");
  const FileTrajectory ok(path, 1);
  EXPECT_EQ(ok.rows(), 3u);
}

}  // namespace
}  // namespace heft
