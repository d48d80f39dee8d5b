// heft spring: identify an item that swings on a spring-damped ball joint below the tool, from a
// sensor-frame log, given the tool's own parameters and the pivot (docs/compliant_payload.md).
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bag_input.hpp"
#include "commands.hpp"
#include "estimation_options.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/number_list.hpp"
#include "heft/compliant/spring_identification.hpp"
#include "heft/io/result_json.hpp"
#include "heft/pipeline/spring_log.hpp"
#include "heft/sim/payload_source.hpp"
#include "robot_option.hpp"

namespace heft::cli {

namespace {

struct SpringArgs {
  std::string log;
  std::string tool;
  std::string pivot;
  std::string method = "sine";
  std::string output;
  double settle = -1.0;
  double max_frequency = 50.0;
  double max_relative_std = 0.2;
  bool diagonal = false;
  int wrench_sign = 1;
  bool strict = false;
  std::string columns;
  RobotArgs robot;
  double cutoff = 0.0;
  bool quiet = false;
  BagArgs bag;
};

Vec3 ParsePivot(const std::string& text) {
  const std::vector<double> v = ParseNumberList(text, "--pivot", "x,y,z in metres");
  if (v.size() != 3) throw std::invalid_argument("--pivot: expected 3 numbers x,y,z (m, from the sensor origin, sensor frame)");
  return Vec3(v[0], v[1], v[2]);
}

}  // namespace

Runner AddSpringCommand(CLI::App& app) {
  auto args = std::make_shared<SpringArgs>();
  CLI::App* cmd = app.add_subcommand(
      "spring", "Identify an item swinging on a spring-damped ball joint below the tool (stiffness, damping, item)");
  cmd->footer(
      "The log is a sensor-frame log (t, fx..tz, sx..sz or ax..gz, wx..wz, optionally dwx..dwz) of the sensor\n"
      "or, with --robot, a joint-space log (t, fx..tz, q1..qN, optionally dq, ddq) read through the robot's\n"
      "kinematics as 'heft estimate --robot' reads it (missing dq/ddq derived behind a 10 Hz zero-phase low-pass)\n"
      "carrying the tool (rigid, --tool: a payload JSON with mass, com, inertia_com as 'heft estimate' writes it)\n"
      "and the item on a ball joint at --pivot. Methods: sine (the sensor translates sinusoidally near the\n"
      "item's resonance; k, lambda, w0, Q, mass, COM distance, inertia about the swing axis), sweep (a stepped sine:\n"
      "several frequencies around the resonance, each held for 10 periods or more, steps at least 2 % apart;\n"
      "a frequency-response fit of every force and torque channel giving the same quantities) and time (any motion;\n"
      "mass, COM, full inertia about the pivot, K and Lambda, by output-error least squares). The result JSON has\n"
      "stiffness, damping, natural_frequency_hz, quality_factor, item {mass, com, inertia_pivot}, std; with a\n"
      "complete inertia it is an item file for 'heft simulate --compliant'. Exit 1 with a message when the data\n"
      "cannot determine a quantity (no swing, excitation far from the resonance, no steady state) or, for time,\n"
      "when the fitted item does not follow the log (a residual above 4x the log's own noise).");
  cmd->add_option("log", args->log, "Sensor-frame or (with --robot) joint-space log (CSV), or a ROS bag (MCAP or ROS 1) with --wrench-topic "
                  "and --imu-topic or --joint-topic")
      ->required();
  cmd->add_option("--tool", args->tool, "The tool's payload JSON (mass, com, inertia_com)")->required();
  cmd->add_option("--pivot", args->pivot,
                  "Pivot x,y,z (m, from the sensor origin, in the sensor frame), or 'estimate' (also when left out): "
                  "identified with the rest by the time method when the motion determines it");
  CLI::Option* method = cmd->add_option("--method", args->method, "sine, sweep or time (default: sine with --pivot x,y,z, time when the pivot is estimated)")
      ->check(CLI::IsMember({"sine", "sweep", "time"}));
  cmd->add_option("-o,--output", args->output, "Write the result JSON here");
  cmd->add_option("--settle", args->settle,
                  "sine: seconds left out at the start (default: a third of the log); sweep: at the start of every step "
                  "(default: half of each step)");
  cmd->add_option("--max-frequency", args->max_frequency, "Highest frequency searched (Hz)")->capture_default_str();
  cmd->add_option("--max-relative-std", args->max_relative_std,
                  "Refuse a result whose relative standard deviation exceeds this")
      ->capture_default_str();
  cmd->add_flag("--diagonal", args->diagonal, "time: K and Lambda diagonal (default isotropic)");
  cmd->add_option("--wrench-sign", args->wrench_sign, "-1 for sensors that report the payload's action on them")
      ->check(CLI::IsMember({-1, 1}))
      ->capture_default_str();
  cmd->add_flag("--strict", args->strict, "Stop at the first bad row of the log");
  AddColumnsOption(cmd, "--columns", args->columns, "the log");
  AddRobotOptions(cmd, args->robot,
                  "For a joint-space log (q1..qN): the arm, a preset (" + RobotPresetList() +
                      "), a heft YAML model or a URDF");
  cmd->add_option("--cutoff", args->cutoff,
                  "Joint-space logs: low-pass cutoff (Hz) of joints and wrench (default: none when dq and ddq are "
                  "logged, 10 Hz when they are derived)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but errors");
  AddBagOptions(cmd, args->bag);

  return [args, method]() -> int {
    try {
      if (!args->output.empty()) RefuseInputAsOutput(args->output, {args->log, args->tool, args->robot.robot});
      SpringOptions o;
      o.tool = LoadPayloadJson(args->tool);
      o.estimate_pivot = args->pivot.empty() || args->pivot == "estimate";
      if (o.estimate_pivot) {
        if (method->count() == 0) args->method = ToString(SpringMethod::kTime);
        if (ParseSpringMethod(args->method) != SpringMethod::kTime) {
          throw std::invalid_argument("--method " + args->method +
                                      " needs the pivot (--pivot x,y,z); only --method time estimates it");
        }
      } else {
        o.pivot_S = ParsePivot(args->pivot);
      }
      o.settle_s = args->settle;
      o.max_frequency_hz = args->max_frequency;
      o.max_relative_std = args->max_relative_std;
      o.diagonal = args->diagonal;
      SpringLogOptions lo;
      lo.wrench_sign = args->wrench_sign;
      lo.strict = args->strict;
      lo.columns = ToColumnMap(args->columns);
      if (!args->robot.robot.empty()) lo.robot = LoadRobot(args->robot);
      if (args->cutoff > 0.0) lo.cutoff_hz = args->cutoff;
      const LogInput input("heft spring", args->log, args->bag,
                           lo.robot ? lo.robot->joint_names : std::vector<std::string>{}, args->quiet);
      const SpringLog log = ReadSpringSamples(input.path(), lo);
      const std::vector<SpringSample>& samples = log.samples;
      const auto identify = [&]() {
        try {
          return IdentifySpring(ParseSpringMethod(args->method), samples, o);
        } catch (const SpringIdentificationError& err) {
          if (!log.filtered) throw;
          char buf[320];
          std::snprintf(buf, sizeof buf,
                        " (the joints and wrench were low-passed at %.3g Hz to derive the missing dq/ddq; a cutoff "
                        "less than 3-5x the swing's frequency distorts the swing: try a higher --cutoff, or log dq and ddq)",
                        log.filter_cutoff_hz);
          throw SpringIdentificationError(err.what() + std::string(buf));
        }
      };
      const SpringEstimate e = identify();
      if (!args->output.empty()) WriteFileAtomically(args->output, SpringEstimateJson(e, e.pivot_estimated ? e.pivot : o.pivot_S), {args->log, args->tool});
      if (!args->quiet) {
        FILE* const out = args->output == "-" ? stderr : stdout;  // the JSON on stdout
        std::fprintf(out, "heft spring (%s): %zu samples used\n", ToString(e.method), e.samples_used);
        if (log.joint_space) {
          std::fprintf(out, "  joint-space log through %s's kinematics%s", lo.robot->name.c_str(),
                       log.filtered ? "" : " (no filter: dq and ddq logged)\n");
          if (log.filtered) std::fprintf(out, ", joints and wrench low-passed at %.3g Hz\n", log.filter_cutoff_hz);
        }
        std::fprintf(out, "  stiffness     %.6g ± %.2g N·m/rad%s\n", e.stiffness(0, 0), e.std_stiffness[0],
                    e.isotropic ? "" : " (xx; see the JSON for the others)");
        std::fprintf(out, "  damping       %.6g ± %.2g N·m·s/rad\n", e.damping(0, 0), e.std_damping[0]);
        std::fprintf(out, "  natural freq  %.6g ± %.2g Hz, quality factor %.4g ± %.2g\n", e.natural_frequency_hz,
                    e.std_natural_frequency_hz, e.quality_factor, e.std_quality_factor);
        if (e.pivot_estimated) {
          std::fprintf(out, "  pivot         (%.5g, %.5g, %.5g) ± (%.2g, %.2g, %.2g) m (estimated)\n", e.pivot.x(), e.pivot.y(),
                       e.pivot.z(), e.std_pivot.x(), e.std_pivot.y(), e.std_pivot.z());
        }
        std::fprintf(out, "  item mass     %.6g ± %.2g kg, COM from the pivot (%.4g, %.4g, %.4g) m\n", e.mass, e.std_mass,
                    e.com.x(), e.com.y(), e.com.z());
        if (e.inertia_complete) {
          const Mat3& I = e.inertia_pivot;
          std::fprintf(out, "  inertia about the pivot [%.4g %.4g %.4g %.4g %.4g %.4g] kg·m²\n", I(0, 0), I(0, 1), I(0, 2),
                      I(1, 1), I(1, 2), I(2, 2));
        } else {
          std::fprintf(out, "  inertia about the swing axis (%.3f, %.3f, %.3f): %.4g ± %.2g kg·m² (the rest not determined)\n",
                      e.swing_axis.x(), e.swing_axis.y(), e.swing_axis.z(), e.inertia_swing_axis,
                      e.std_inertia_swing_axis);
        }
        if (e.method == SpringMethod::kSweep) {
          std::fprintf(out, "  steps used    %zu (", e.sweep_frequencies_hz.size());
          for (std::size_t k = 0; k < e.sweep_frequencies_hz.size(); ++k) {
            std::fprintf(out, "%s%.4g", k ? ", " : "", e.sweep_frequencies_hz[k]);
          }
          std::fprintf(out, " Hz), %d left out (too short after settling)\n", e.sweep_steps_rejected);
        }
        if (!e.note.empty()) std::fprintf(out, "  note: %s\n", e.note.c_str());
        if (!args->output.empty()) std::fprintf(out, "  written to %s\n", args->output.c_str());
      }
      return kExitOk;
    } catch (const BagUsageError& e) {
      std::fprintf(stderr, "heft spring: error: %s\n", e.what());
      return kExitUsage;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft spring: error: %s\n", e.what());
    }
    return kExitFailure;
  };
}

}  // namespace heft::cli
