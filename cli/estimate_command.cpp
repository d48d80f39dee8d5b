#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "bag_input.hpp"
#include "commands.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/result_json.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot_loader.hpp"
#include "progress.hpp"
#include "estimation_options.hpp"
#include "summary.hpp"

namespace heft::cli {

namespace {

struct EstimateArgs {
  std::string log;
  EstimationArgs estimation;
  std::string output;
  bool quiet = false;
};

}  // namespace

Runner AddEstimateCommand(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate the payload's inertial parameters from a sensor-frame log");
  cmd->footer(
      "LOG FORMAT (CSV with a header; columns by name, any order, extra columns ignored):\n"
      "  t                 time (s), strictly increasing\n"
      "  fx fy fz          force the sensor exerts on the payload (N), sensor frame\n"
      "  tx ty tz          torque about the sensor origin (N m), sensor frame\n"
      "  ax ay az + gx gy gz   acceleration of the sensor origin without gravity, and gravity (m/s^2), or\n"
      "  sx sy sz          specific force a - g, what an accelerometer at the sensor origin reads (m/s^2)\n"
      "  wx wy wz          angular velocity (rad/s)\n"
      "  dwx dwy dwz       angular acceleration (rad/s^2), optional: without it heft derives it from the\n"
      "                    gyro through a zero-phase low-pass (--cutoff) applied to wrench and regressor alike;\n"
      "                    with it, the low-pass runs by default at the wrench's band (--cutoff auto), which\n"
      "                    removes the bias noisy motion signals give least squares (--cutoff none: off)\n"
      "JOINT-SPACE LOG (with --robot): t, fx..tz as above, and instead of the motion columns\n"
      "  q1..qN            joint positions (rad, or m for prismatic joints), N = the robot's joints\n"
      "  dq1..dqN, ddq1..ddqN  optional joint velocities and accelerations; missing ones are derived\n"
      "                    through the same zero-phase filtering of joints and wrench\n"
      "Bad rows (malformed or non-finite number, wrong field count, bytes that are not UTF-8, a last line\n"
      "without its newline, time not increasing, one wild timestamp) are skipped and counted, or fatal with\n"
      "--strict; a line beyond 1 MiB is fatal. LOG may be a pipe, FIFO or '-' (standard input): it is then\n"
      "copied to a temporary file in $TMPDIR first (docs/log_format.md). Exit codes: 0 success, 1 bad input\n"
      "or failed estimate, 2 usage, 3 a diagnostic at or above --fail-on fired (the result is still written).\n"
      "ROS BAG (MCAP or ROS 1 .bag, known by its first bytes; or a rosbag2 directory of one MCAP file): --wrench-topic with\n"
      "  --joint-topic and --robot (a joint-space log; joints matched by name) or --imu-topic (a sensor-frame log)\n"
      "  (docs/log_format.md, \"ROS bags\").\n"
      "See docs/cli.md and docs/conventions.md.");
  cmd->add_option("LOG", args->log, "Sensor-frame or joint-space log (CSV; '-' for standard input), or a ROS bag (MCAP or ROS 1 .bag)")
      ->required();
  AddEstimationOptions(cmd, args->estimation, "Make any malformed row fatal instead of skipping it");
  cmd->add_option("-o,--output", args->output,
                  "Write the result JSON here (atomically: a temporary beside it, renamed; '-': standard output)");
  cmd->add_option("--trace", args->estimation.trace, "Write the estimate over time (CSV) here (as -o)");
  cmd->add_option("--trace-interval", args->estimation.trace_interval, "Seconds between trace rows")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but errors");
  AddBagOptions(cmd, args->estimation.bag);

  return [args, cmd]() -> int {
    try {
      // "-o -": the result JSON on standard output, the summary on standard error.
      FILE* const info = args->output == "-" ? stderr : stdout;
      const std::vector<std::string> inputs = {args->log, args->estimation.robot.robot};
      if (!args->output.empty()) RefuseInputAsOutput(args->output, inputs);
      if (!args->estimation.trace.empty()) RefuseInputAsOutput(args->estimation.trace, inputs);
      LogEstimationOptions options = ToLogEstimationOptions(args->estimation);
      // Share of the file read, on stderr when it is a terminal (progress.hpp).
      Progress progress("heft estimate", ProgressUnit::kBytes, args->quiet ? ProgressMode::kNever : ProgressMode::kAuto);
      if (progress.enabled()) options.progress = LogReadingProgress(progress);
      const LogInput input("heft estimate", args->log, args->estimation.bag,
                           options.robot ? options.robot->joint_names : std::vector<std::string>{}, args->quiet);
      const EstimationResult result = EstimateFromLog(input.path(), options);
      progress.Finish();
      if (!args->output.empty()) WriteResultJson(args->output, result, inputs);
      if (!args->quiet) {
        std::fprintf(info, "heft estimate: %s\n", args->log.c_str());
        PrintSummary(info, result);
        if (!args->output.empty() && args->output != "-") std::fprintf(info, "result written to %s\n", args->output.c_str());
      }
      if (FailOnFires(args->estimation, result.diagnostics)) {
        std::fprintf(stderr, "heft estimate: a diagnostic at or above --fail-on %s fired\n",
                     args->estimation.fail_on.c_str());
        return kExitDiagnostic;
      }
      return kExitOk;
    } catch (const BagUsageError& e) {
      std::fprintf(stderr, "heft estimate: error: %s\n", e.what());
      return kExitUsage;
    } catch (const LogFormatError& e) {
      std::fprintf(stderr, "heft estimate: error: %s\n", e.what());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft estimate: error: %s\n", e.what());
    }
    return kExitFailure;
  };
}

}  // namespace heft::cli
