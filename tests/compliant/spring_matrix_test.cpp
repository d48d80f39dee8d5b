// The compliant item over every motion (docs/compliant_payload.md, "Over the motions a robot
// makes"): heft's simulated compliant logs of a UR5e and a Panda — each joint alone under a sine at
// 0.5–1.5·ω0, a random Fourier excitation of all joints, stop-and-go — with the item hanging below,
// beside and above its pivot, small and large swings, from sensor-frame and from joint-space logs.
// Every log whose true swing exceeds 0.05 rad must be identified by the time method with k within
// 2 %, damping within 5 %, mass within 2 % and the COM from the pivot within 2 mm, or refused with
// a SpringIdentificationError (whose message says why); most must be answered.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "heft/compliant/spring_identification.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/pipeline/spring_log.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/compliant_payload.hpp"
#include "heft/sim/ft_sensor.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"
#include "support/test_tmp.hpp"
#include "support/test_payloads.hpp"

namespace {

using heft::Mat3;
using heft::Vec3;

using heft::test::kG;

enum class Placement { kBelow, kBeside, kAbove };

struct CaseSpringMatrix {
  const char* robot;
  const char* motion;  // "sine", "fourier", "stop-and-go"
  int joint;           // sine: 0-based
  double ratio;        // sine: excitation frequency / ω0
  double amplitude;    // sine: joint amplitude (rad)
  Placement placement;
  bool joint_space;
};

heft::JointVector RestPose(const heft::RobotModel& robot) {
  const int n = static_cast<int>(robot.links.size());
  heft::JointVector q0 = heft::JointVector::Zero(n);
  for (int j = 0; j < n; ++j) {
    const heft::JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
    if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) q0[j] = 0.5 * (l.q_min + l.q_max);
  }
  return q0;
}

/// Tool 0.5 kg; item 0.25 kg, 6 cm from a pivot 5 cm out along the sensor's z, k = 0.5, λ = 0.008;
/// the COM placed along gravity at the rest pose (below), across it (beside) or against it (above).
heft::CompliantPayload ItemSpringMatrix(const Vec3& down_S, Placement placement) {
  heft::CompliantPayload p;
  p.tool.mass = 0.5;
  p.tool.p_SoCm_S = Vec3(0.0, 0.0, 0.03);
  p.tool.I_Cm_S = Vec3(4e-4, 4e-4, 3e-4).asDiagonal();
  p.pivot_S = Vec3(0.0, 0.0, 0.05);
  p.mass = 0.25;
  Vec3 across = down_S.cross(Vec3::UnitX());
  if (across.norm() < 0.3) across = down_S.cross(Vec3::UnitY());
  across.normalize();
  const Vec3 dir = placement == Placement::kBelow ? down_S : placement == Placement::kAbove ? Vec3(-down_S) : across;
  p.com_A = 0.06 * dir;
  p.inertia_com = Vec3(1.2e-4, 1.0e-4, 0.8e-4).asDiagonal();
  p.stiffness = 0.5 * Mat3::Identity();
  p.damping = 0.008 * Mat3::Identity();
  return p;
}

/// The largest |θ| of the true item along the samples' motion (the simulator starts it at rest).
double TrueSwing(const heft::CompliantPayload& p, const std::vector<heft::SpringSample>& s) {
  heft::CompliantItemState x;
  double swing = 0.0;
  for (std::size_t i = 0; i + 1 < s.size(); ++i) {
    heft::SensorMotion mid;
    mid.specific_force_S = 0.5 * (s[i].motion.specific_force_S + s[i + 1].motion.specific_force_S);
    mid.w_WS_S = 0.5 * (s[i].motion.w_WS_S + s[i + 1].motion.w_WS_S);
    mid.alpha_WS_S = 0.5 * (s[i].motion.alpha_WS_S + s[i + 1].motion.alpha_WS_S);
    x = heft::StepCompliantItemRk4(p, x, s[i].motion, mid, s[i + 1].motion, s[i + 1].t - s[i].t);
    swing = std::max(swing, heft::RotationVector(x.q_SI).norm());
  }
  return swing;
}

/// The motions of the matrix: each UR5e and Panda joint alone, beside and above, Fourier, stop-and-go.
std::vector<CaseSpringMatrix> MatrixCases() {
  return {
      // UR5e, each joint alone, item below, alternating frequency ratio and log kind.
      {"ur5e", "sine", 0, 1.0, 0.05, Placement::kBelow, false},
      {"ur5e", "sine", 1, 0.5, 0.15, Placement::kBelow, true},
      {"ur5e", "sine", 2, 1.5, 0.05, Placement::kBelow, false},
      {"ur5e", "sine", 3, 1.0, 0.05, Placement::kBelow, true},
      {"ur5e", "sine", 4, 0.5, 0.1, Placement::kBelow, false},
      {"ur5e", "sine", 5, 1.5, 0.1, Placement::kBelow, true},
      // Panda, each joint alone.
      {"panda", "sine", 0, 0.5, 0.05, Placement::kBelow, true},
      {"panda", "sine", 1, 1.0, 0.05, Placement::kBelow, false},
      {"panda", "sine", 2, 1.5, 0.05, Placement::kBelow, true},
      {"panda", "sine", 3, 0.5, 0.2, Placement::kBelow, false},
      {"panda", "sine", 4, 1.0, 0.05, Placement::kBelow, true},
      {"panda", "sine", 5, 1.5, 0.1, Placement::kBelow, false},
      {"panda", "sine", 6, 1.0, 0.2, Placement::kBelow, true},
      // Beside and above, small and large swings.
      {"ur5e", "sine", 0, 1.0, 0.01, Placement::kBeside, false},
      {"ur5e", "sine", 4, 1.0, 0.3, Placement::kBeside, true},
      {"panda", "sine", 1, 0.8, 0.1, Placement::kAbove, false},
      {"ur5e", "sine", 1, 1.2, 0.08, Placement::kAbove, true},
      // Fourier excitation of all joints, stop-and-go.
      {"ur5e", "fourier", 0, 0.0, 0.0, Placement::kBelow, false},
      {"panda", "fourier", 0, 0.0, 0.0, Placement::kBeside, true},
      {"ur5e", "stop-and-go", 0, 0.0, 0.0, Placement::kBelow, true},
      {"panda", "stop-and-go", 0, 0.0, 0.0, Placement::kAbove, false},
  };
}

/// A case's robot and item; SimulateMatrixCase writes its log (200 Hz, 8–10 s, `sensor`'s noise) to a path.
struct MatrixLog {
  heft::RobotModel model;
  heft::CompliantPayload item;
};

MatrixLog SimulateMatrixCase(const CaseSpringMatrix& k, std::size_t c, const heft::FtSensorSpec& sensor,
                             const std::string& path) {
  const heft::RobotModel model = heft::RobotPreset(k.robot);
  const heft::Robot robot(model);
  const heft::JointVector q0 = RestPose(model);
  heft::RobotData data;
  const heft::Pose X = robot.SensorPose(q0, data);
  const Vec3 down_S = X.linear().transpose() * Vec3(0, 0, -1);
  const heft::CompliantPayload item = ItemSpringMatrix(down_S, k.placement);
  const double c_down = item.com_A.dot(down_S);
  const double I = 1.1e-4 + item.mass * item.com_A.squaredNorm();
  const double w0 = std::sqrt((0.5 + item.mass * kG * c_down) / I);
  const double duration = 8.0;
  std::unique_ptr<heft::Trajectory> trajectory;
  if (std::string(k.motion) == "sine") {
    trajectory =
        std::make_unique<heft::SineTrajectory>(q0, k.joint, k.amplitude, k.ratio * w0 / (2 * M_PI), duration, 1.5);
  } else if (std::string(k.motion) == "fourier") {
    heft::FourierSpec spec;
    spec.dof = static_cast<int>(q0.size());
    spec.period = duration;
    spec.periods = 1;
    auto f = std::make_unique<heft::FourierTrajectory>(heft::FourierTrajectory::Random(spec, q0, 7 + c));
    heft::ScaleToLimits(*f, model, 0.5);
    trajectory = std::move(f);
  } else {
    trajectory = std::make_unique<heft::StopAndGoTrajectory>(heft::StopAndGoTrajectory::Random(model, 4, 11 + c));
  }
  heft::SimulationOptions o;
  o.duration_s = std::min(trajectory->duration(), 10.0);
  o.rate_hz = 200.0;
  o.sensor = sensor;
  o.frame = k.joint_space ? heft::LogFrame::kJoint : heft::LogFrame::kSensor;
  heft::SimulateToLog(model, item, *trajectory, o, path);
  return {model, item};
}

TEST(SpringMatrix, EveryRobotMotionIsIdentifiedOrRefusedWithAReason) {
  const std::vector<CaseSpringMatrix> cases = MatrixCases();
  const std::filesystem::path dir = heft::test::TestTmpDir();
  int counted = 0, answered = 0, refused = 0;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const CaseSpringMatrix& k = cases[c];
    const std::string path = (dir / ("case" + std::to_string(c) + ".csv")).string();
    const auto [model, item] = SimulateMatrixCase(k, c, heft::FtSensorSpec{}, path);
    heft::SpringLogOptions lo;
    if (k.joint_space) lo.robot = model;
    const heft::SpringLog log = heft::ReadSpringSamples(path, lo);
    const double swing = TrueSwing(item, log.samples);
    heft::SpringOptions so;
    so.tool = item.tool;
    so.pivot_S = item.pivot_S;
    std::string outcome;
    try {
      const heft::SpringEstimate e = heft::IdentifySpringTime(log.samples, so);
      const double ek = e.stiffness(0, 0) / 0.5 - 1.0, el = e.damping(0, 0) / 0.008 - 1.0, em = e.mass / 0.25 - 1.0;
      const double ec = (e.com - item.com_A).norm();
      char buf[200];
      std::snprintf(buf, sizeof buf, "k %+.2f %%, lambda %+.2f %%, m %+.2f %%, COM %.2f mm", 100 * ek, 100 * el, 100 * em,
                    1e3 * ec);
      outcome = buf;
      if (swing > 0.05) {
        ++counted;
        ++answered;
        EXPECT_LT(std::abs(ek), 0.02) << c << ": " << outcome;
        EXPECT_LT(std::abs(el), 0.05) << c << ": " << outcome;
        EXPECT_LT(std::abs(em), 0.02) << c << ": " << outcome;
        EXPECT_LT(ec, 0.002) << c << ": " << outcome;
      }
    } catch (const heft::SpringIdentificationError& err) {
      outcome = std::string("refused: ") + err.what();
      EXPECT_GT(std::string(err.what()).size(), 40u);
      if (swing > 0.05) {
        ++counted;
        ++refused;
      }
    }
    std::printf("case %2zu %-5s %-11s j%d r%.1f a%.2f %s %s swing %.3f rad: %s\n", c, k.robot, k.motion, k.joint + 1,
                k.ratio, k.amplitude,
                k.placement == Placement::kBelow ? "below " : k.placement == Placement::kAbove ? "above " : "beside",
                k.joint_space ? "joint " : "sensor", swing, outcome.substr(0, 160).c_str());
  }
  std::printf("%d logs swing beyond 0.05 rad: %d answered, %d refused\n", counted, answered, refused);
  EXPECT_GE(counted, 18);
  EXPECT_GE(answered, (4 * counted) / 5);
}

/// Over the same motions: `heft estimate`'s rigid fit of every log whose item swings by
/// more than 0.05 rad, at Nadeau et al.'s low noise, raises a warning whose remedy names `heft spring`
/// (`swinging`, or `model_misfit` / `projection_large`, which name it among their causes). The
/// swing is the noise-free log's; the estimate is of the same motion with the sensor's noise.
TEST(SpringMatrix, EstimateOnEverySwingingLogNamesHeftSpring) {
  const std::vector<CaseSpringMatrix> cases = MatrixCases();
  const std::filesystem::path dir = heft::test::TestTmpDir();
  int swinging = 0;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const CaseSpringMatrix& k = cases[c];
    const std::string exact = (dir / ("named" + std::to_string(c) + ".csv")).string();
    const std::string noisy = (dir / ("named" + std::to_string(c) + "_noisy.csv")).string();
    const auto [model, item] = SimulateMatrixCase(k, c, heft::FtSensorSpec{}, exact);
    (void)SimulateMatrixCase(k, c, heft::FtSensorPreset("nadeau-low"), noisy);
    heft::SpringLogOptions lo;
    if (k.joint_space) lo.robot = model;
    const double swing = TrueSwing(item, heft::ReadSpringSamples(exact, lo).samples);
    heft::LogEstimationOptions eo;
    if (k.joint_space) eo.robot = model;
    const heft::EstimationResult r = heft::EstimateFromLog(noisy, eo);
    std::string named, codes;
    for (const heft::Diagnostic& d : r.diagnostics) {
      codes += " " + d.code;
      if (d.severity != heft::DiagnosticSeverity::kInfo && d.remedy.find("heft spring") != std::string::npos) {
        named += " " + d.code;
      }
    }
    std::printf("case %2zu %-5s %-11s j%d swing %.3f rad: diagnostics%s; naming heft spring:%s\n", c, k.robot, k.motion,
                k.joint + 1, swing, codes.c_str(), named.empty() ? " none" : named.c_str());
    if (swing > 0.05) {
      ++swinging;
      EXPECT_FALSE(named.empty()) << "case " << c << " (swing " << swing << " rad):" << codes;
    }
  }
  EXPECT_GE(swinging, 18);
}

}  // namespace
