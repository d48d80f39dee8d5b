// `heft simulate`: an arm carrying a payload along a trajectory, with a sensor model, to a log that
// `heft estimate` reads, and the truth beside it.
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "heft/io/output_file.hpp"
#include "progress.hpp"
#include "heft/io/number_list.hpp"
#include "heft/io/result_json.hpp"
#include "heft/robot/robot.hpp"
#include "heft/sim/ft_sensor.hpp"
#include "heft/sim/motion_sensors.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"
#include "heft/spatial/so3.hpp"
#include "robot_option.hpp"

namespace heft::cli {

namespace {

struct SimulateArgs {
  RobotArgs robot;
  std::string payload;
  std::string compliant;
  std::string grasp;
  /// --trajectory and its settings (--duration, --harmonics, --period, --seed, --waypoints,
  /// --sine-*); --sine-joint 0 is the last joint.
  TrajectorySpec trajectory = [] {
    TrajectorySpec t;
    t.sine_joint = 0;
    return t;
  }();
  double rate = 1000.0;
  std::string sensor = "ideal";
  std::string sensor_bias;
  std::string sensor_drift;
  std::string encoder = "ideal";
  std::string imu;
  std::string frame = "joint";
  bool no_dq = false;
  bool no_ddq = false;
  std::string output;
  std::string truth;
  std::string q0;
  double controller_error = 0.0;
  bool quiet = false;
};

std::vector<double> ParseList(const std::string& text, const std::string& option) {
  return ParseNumberList(text, option);
}

Pose ParseGrasp(const std::string& text) {
  Pose X = Pose::Identity();
  if (text.empty()) return X;
  const std::vector<double> v = ParseList(text, "--grasp");
  if (v.size() != 3 && v.size() != 6) throw std::invalid_argument("--grasp: expected x,y,z or x,y,z,roll,pitch,yaw");
  X.translation() = Vec3(v[0], v[1], v[2]);
  if (v.size() == 6) X.linear() = RotationFromRpy(Vec3(v[3], v[4], v[5]));
  return X;
}

/// The trajectory the arguments name (MakeTrajectory), from --q0 if given.
std::unique_ptr<Trajectory> MakeTrajectory(const SimulateArgs& args, const RobotModel& robot) {
  TrajectorySpec spec = args.trajectory;
  if (!args.q0.empty()) {
    const int n = robot.dof();
    const std::vector<double> v = ParseList(args.q0, "--q0");
    if (static_cast<int>(v.size()) != n) {
      throw std::invalid_argument("--q0: expected " + std::to_string(n) + " values, got " + std::to_string(v.size()));
    }
    spec.q0 = Eigen::Map<const Eigen::VectorXd>(v.data(), n);
  }
  return heft::MakeTrajectory(spec, robot);
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& s : names) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

Runner AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Simulate an arm carrying a payload under computed-torque control; write the log and the truth");
  cmd->footer(
      "The arm follows the trajectory under computed-torque control (RK4 at --rate); the F/T sensor model\n"
      "turns the true wrench at the sensor into readings, one log row per reading. A joint-space log has\n"
      "t, fx..tz, q1..qN, dq1..dqN, ddq1..ddqN (read it with 'heft estimate LOG --robot R'); --frame sensor\n"
      "writes t, fx..tz, sx..sz, wx..wz, dwx..dwz instead (no dw with --imu). The truth JSON has the keys\n"
      "of a payload file (mass, com, inertia_com) and the sensor's offset at the start (bias).\n"
      "Same arguments and --seed: the same log, byte for byte.\n"
      "The presets' link inertias set the simulated joint torques (and so the torque-limit hits); where\n"
      "they come from: fr3, gen3, ur10e, ur16e, xarm6, xarm7: the makers' descriptions; ur3e: the cylinder\n"
      "approximations in UR's description; ur5e: cylinders sized by heft (UR publishes no tensors);\n"
      "panda: identified by Gaz et al. 2019, not Franka's; iiwa7, iiwa14: NOT KUKA's (KUKA publishes none):\n"
      "a community description's CAD estimate. Sources: docs/robot_models.md.\n"
      "Example:\n"
      "  heft simulate --robot ur5e --payload hammer --sensor nadeau-low -o log.csv --truth truth.json\n"
      "  heft estimate log.csv --robot ur5e -o estimate.json\n"
      "See docs/cli.md.");
  AddRobotOptions(cmd, args->robot, "The arm: a preset (" + RobotPresetList() + "), a heft YAML model or a URDF")
      ->required();
  cmd->add_option("--payload", args->payload,
                  "A payload JSON (mass, com, inertia_com, as heft estimate writes) or a workshop tool name, e.g. "
                  "hammer, adjustable-wrench (see docs/cli.md for the 20 names)")
      ->required();
  cmd->add_option("--compliant", args->compliant,
                  "An item JSON (pivot, stiffness, damping, item: mass, com, inertia_pivot; docs/cli.md) hanging on a "
                  "spring-damped ball joint from the --payload, which is then the tool rigid on the sensor");
  cmd->add_option("--grasp", args->grasp,
                  "Pose of the payload's frame (a tool's grasp frame) in the sensor frame: x,y,z[,roll,pitch,yaw] "
                  "(m, rad); default: identity");
  cmd->add_option("--trajectory", args->trajectory.kind,
                  "fourier (random, resting at both ends, scaled to 90 % of the limits), sine, stop-and-go, or a "
                  "CSV file of t,q1..qN")
      ->capture_default_str();
  cmd->add_option("--duration", args->trajectory.duration,
                  "Simulated time (s); default: the trajectory's (fourier: 2 periods, sine: 20 s)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--rate", args->rate, "Simulation rate (Hz), 1 to 10000")->capture_default_str();
  cmd->add_option("--sensor", args->sensor, "F/T sensor preset: " + Join(FtSensorPresetNames()))->capture_default_str();
  cmd->add_option("--sensor-bias", args->sensor_bias, "Constant F/T offset fx,fy,fz,tx,ty,tz added to the preset's");
  cmd->add_option("--sensor-drift", args->sensor_drift,
                  "Linear drift of the F/T offset fx,fy,fz,tx,ty,tz per second (N/s, N m/s; a sensor warming up), "
                  "added to the preset's");
  cmd->add_option("--encoder", args->encoder, "Encoder preset for logged q: " + Join(EncoderPresetNames()))
      ->capture_default_str();
  cmd->add_option("--imu", args->imu, "Sensor-frame logs: IMU preset for specific force and gyro: " + Join(ImuPresetNames()));
  cmd->add_option("--seed", args->trajectory.seed, "Seed of every random draw")->capture_default_str();
  cmd->add_option("--frame", args->frame, "joint (joint-space log) or sensor (sensor-frame log)")
      ->check(CLI::IsMember({"joint", "sensor"}))
      ->capture_default_str();
  cmd->add_flag("--no-dq", args->no_dq, "Joint-space log without dq columns");
  cmd->add_flag("--no-ddq", args->no_ddq, "Joint-space log without ddq columns");
  cmd->add_option("-o,--output", args->output,
                  "The log (CSV; atomically: a temporary beside it, renamed; '-': standard output)")
      ->required();
  cmd->add_option("--truth", args->truth, "Write the truth (payload JSON with the sensor's bias) here");
  cmd->add_option("--q0", args->q0, "Rest pose q1,..,qN (default: the middle of each finite joint range, else 0)");
  cmd->add_option("--harmonics", args->trajectory.harmonics, "fourier: harmonics per joint")->capture_default_str();
  cmd->add_option("--period", args->trajectory.period, "fourier: period (s)")->capture_default_str();
  cmd->add_option("--sine-joint", args->trajectory.sine_joint, "sine: the joint that moves (1..N; default: the last)");
  cmd->add_option("--sine-amplitude", args->trajectory.sine_amplitude, "sine: amplitude (rad or m)")
      ->capture_default_str();
  cmd->add_option("--sine-frequency", args->trajectory.sine_frequency, "sine: frequency (Hz)")->capture_default_str();
  cmd->add_option("--waypoints", args->trajectory.waypoints, "stop-and-go: random waypoints")->capture_default_str();
  cmd->add_option("--controller-error", args->controller_error,
                  "Relative error of the controller's payload model in mass and inertia (0: exact)")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but errors");

  return [args]() -> int {
    try {
      const std::vector<std::string> inputs = {args->robot.robot, args->payload, args->compliant,
                                               args->trajectory.kind};
      RefuseInputAsOutput(args->output, inputs);
      if (!args->truth.empty()) RefuseInputAsOutput(args->truth, inputs);
      const RobotModel robot = LoadRobot(args->robot);
      const int n = static_cast<int>(robot.links.size());
      if (args->trajectory.sine_joint == 0) args->trajectory.sine_joint = n;
      const RigidPayload payload = ResolvePayload(args->payload, ParseGrasp(args->grasp));
      const std::unique_ptr<Trajectory> trajectory = MakeTrajectory(*args, robot);
      SimulationOptions o;
      o.duration_s = args->trajectory.duration > 0 ? args->trajectory.duration : trajectory->duration();
      o.rate_hz = args->rate;
      o.sensor = FtSensorPreset(args->sensor);
      if (!args->sensor_bias.empty()) {
        const std::vector<double> b = ParseList(args->sensor_bias, "--sensor-bias");
        if (b.size() != 6) throw std::invalid_argument("--sensor-bias: expected 6 values fx,fy,fz,tx,ty,tz");
        for (int i = 0; i < 6; ++i) o.sensor.bias[i] += b[static_cast<std::size_t>(i)];
      }
      if (!args->sensor_drift.empty()) {
        const std::vector<double> d = ParseList(args->sensor_drift, "--sensor-drift");
        if (d.size() != 6) throw std::invalid_argument("--sensor-drift: expected 6 values fx,fy,fz,tx,ty,tz");
        for (int i = 0; i < 6; ++i) o.sensor.ramp_per_s[i] += d[static_cast<std::size_t>(i)];
      }
      o.encoder = EncoderPreset(args->encoder, n);
      if (!args->imu.empty()) {
        if (args->frame != "sensor") throw std::invalid_argument("--imu applies to --frame sensor logs");
        o.imu = ImuPreset(args->imu);
      }
      o.seed = args->trajectory.seed;
      o.frame = args->frame == "sensor" ? LogFrame::kSensor : LogFrame::kJoint;
      o.write_dq = !args->no_dq;
      o.write_ddq = !args->no_ddq;
      o.controller_payload_error = args->controller_error;
      // Simulated time, on stderr when it is a terminal (progress.hpp).
      Progress progress("heft simulate", ProgressUnit::kSeconds, args->quiet ? ProgressMode::kNever : ProgressMode::kAuto);
      if (progress.enabled()) o.progress = [&progress](double t, double d) { progress.Update(t, d); };
      SimulationReport report;
      if (args->compliant.empty()) {
        report = SimulateToLog(robot, payload, *trajectory, o, args->output);
        if (!args->truth.empty()) WriteFileAtomically(args->truth, TruthJson(payload, report, args->payload));
      } else {
        const CompliantPayload compliant = LoadCompliantPayloadJson(args->compliant, payload);
        report = SimulateToLog(robot, compliant, *trajectory, o, args->output);
        if (!args->truth.empty()) {
          WriteFileAtomically(args->truth, CompliantTruthJson(compliant, report, args->payload));
        }
      }
      progress.Finish();
      if (!args->quiet) {
        FILE* const info = args->output == "-" || args->truth == "-" ? stderr : stdout;  // '-': data on stdout
        std::fprintf(info, "heft simulate: %s carrying %s (%.4g kg), %s trajectory, %.4g s at %.4g Hz, sensor %s\n",
                     robot.name.c_str(), args->payload.c_str(), payload.mass, args->trajectory.kind.c_str(),
                     o.duration_s, o.rate_hz, args->sensor.c_str());
        std::fprintf(info, "  %zu rows written to %s (%s log)\n", report.rows, args->output.c_str(), args->frame.c_str());
        std::fprintf(info, "  max tracking error %.3g rad, torque limit hits %zu, saturated readings %zu\n",
                     report.max_tracking_error, report.torque_limit_hits, report.saturated_readings);
        if (!args->truth.empty()) std::fprintf(info, "  truth written to %s\n", args->truth.c_str());
      }
      return kExitOk;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft simulate: error: %s\n", e.what());
    }
    return kExitFailure;
  };
}

}  // namespace heft::cli
