// heft excite: optimise a Fourier joint trajectory for payload identification and write it as a
// trajectory file (t, q1..qN) with its figures of merit.
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "commands.hpp"
#include "progress.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/result_json.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/excitation_design.hpp"
#include "heft/sim/trajectory.hpp"
#include "robot_option.hpp"

namespace heft::cli {

namespace {

struct ExciteArgs {
  RobotArgs robot;
  int harmonics = 5;
  double period = 10.0;
  int periods = 1;
  std::string objective = "cond";
  std::string method = "scaled";
  std::uint64_t seed = 1;
  int max_evals = 12000;
  int starts = 4;
  int samples = 200;
  double margin = 0.05;
  double ddq_max = 0.0;
  bool optimize_offsets = false;
  double rate = 100.0;
  std::string output;
  std::string report;
  bool quiet = false;
};

void PrintUsage(FILE* out, const char* label, const LimitUsage& u) {
  std::fprintf(out, "  %-10s", label);
  for (Eigen::Index j = 0; j < u.position.size(); ++j) {
    std::fprintf(out, " %5.3f/%5.3f/%5.3f", u.position[j], u.velocity[j], u.acceleration[j]);
  }
  std::fprintf(out, "  worst %.3f%s\n", u.worst, u.Holds() ? "" : "  EXCEEDED");
}

}  // namespace

Runner AddExciteCommand(CLI::App& app) {
  auto args = std::make_shared<ExciteArgs>();
  CLI::App* cmd = app.add_subcommand(
      "excite", "Optimise a Fourier joint trajectory for payload identification and write it as a trajectory file");
  cmd->footer(
      "The trajectory: q_j(t) = q0_j + sum_k a_jk/(k w) sin(k w t) - b_jk/(k w) cos(k w t), w = 2 pi / period\n"
      "(Swevers et al. 1997), at rest (zero velocity and acceleration) at both ends, within every joint's\n"
      "position, velocity and acceleration limits less --margin. Figures of merit, from the regressor rows\n"
      "weighted by the default sensor noise (as heft estimate weights them): the condition number of the\n"
      "stacked regressor with unit-norm columns (what heft estimate reports as condition_number), and\n"
      "ln det of the information per sample. The baseline is the random start: seeded random coefficients,\n"
      "each joint scaled to the same share of its tightest limit. Output: CSV t,q1..qN (%.17g) at --rate.\n"
      "No collision or workspace checks: inspect the motion before running it on a robot.\n"
      "Exit codes: 0 success, 1 bad input or failure, 2 usage error. See docs/cli.md.");
  AddRobotOptions(cmd, args->robot,
                  "Robot: a preset (" + RobotPresetList() + "), a heft YAML model (.yaml/.yml) or a URDF (.urdf)")
      ->required();
  cmd->add_option("--harmonics", args->harmonics, "Harmonics H of the Fourier series (>= 2)")
      ->check(CLI::Range(2, 50))
      ->capture_default_str();
  cmd->add_option("--period", args->period, "Base period (s)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--periods", args->periods, "How many periods the trajectory lasts")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--objective", args->objective, "cond (minimise the condition number) or logdet (maximise ln det)")
      ->check(CLI::IsMember({"cond", "logdet"}))
      ->capture_default_str();
  cmd->add_option("--method", args->method,
                  "scaled (limits by per-joint scaling, NLopt BOBYQA) or constrained (limits as NLopt COBYLA "
                  "constraints)")
      ->check(CLI::IsMember({"scaled", "constrained"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the random starts (same seed, same trajectory)")->capture_default_str();
  cmd->add_option("--max-evals", args->max_evals, "Objective evaluations, over all starts")
      ->check(CLI::Range(0, 10000000))
      ->capture_default_str();
  cmd->add_option("--starts", args->starts, "Local optimisations from different random starts")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--samples", args->samples, "Samples per period for the figures of merit and the limits")
      ->check(CLI::Range(20, 100000))
      ->capture_default_str();
  cmd->add_option("--margin", args->margin, "Keep every limit within (1 - margin) of its value")
      ->check(CLI::Range(0.0, 0.49))
      ->capture_default_str();
  cmd->add_option("--ddq-max", args->ddq_max,
                  "Acceleration limit (rad/s^2) for joints whose model has none (the UR5e preset has none)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--optimize-offsets", args->optimize_offsets,
                "Also optimise the centre q0 of each joint (default: the middle of its range)");
  cmd->add_option("--rate", args->rate, "Rate of the written trajectory file (Hz)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Write the trajectory (CSV t,q1..qN) here")->required();
  cmd->add_option("--report", args->report, "Write the figures of merit, limit usage and coefficients (JSON) here");
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but errors");

  return [args, cmd]() -> int {
    try {
      RefuseInputAsOutput(args->output, {args->robot.robot});
      if (!args->report.empty()) RefuseInputAsOutput(args->report, {args->robot.robot});
      const Robot robot(LoadRobot(args->robot));
      ExcitationOptions o;
      o.harmonics = args->harmonics;
      o.period = args->period;
      o.periods = args->periods;
      o.objective = ParseExcitationObjective(args->objective);
      o.method = ParseExcitationMethod(args->method);
      o.seed = args->seed;
      o.max_evaluations = args->max_evals;
      o.starts = args->starts;
      o.samples_per_period = args->samples;
      o.limit_margin = args->margin;
      o.optimize_offsets = args->optimize_offsets;
      if (cmd->count("--ddq-max") > 0) o.default_ddq_max = args->ddq_max;
      // The optimiser's evaluations, on stderr when it is a terminal (progress.hpp).
      Progress progress("heft excite", ProgressUnit::kCount, args->quiet ? ProgressMode::kNever : ProgressMode::kAuto,
                        stderr, "evaluations");
      if (progress.enabled()) o.progress = [&progress](int done, int total) { progress.Update(done, total); };
      const ExcitationDesign d = DesignExcitation(robot, o);
      progress.Finish();
      WriteTrajectoryCsv(args->output, d.trajectory, args->rate);
      if (!args->report.empty()) WriteFileAtomically(args->report, ExcitationDesignToJson(d, o));
      if (!args->quiet) {
        FILE* const out = args->output == "-" || args->report == "-" ? stderr : stdout;  // data on stdout
        std::fprintf(out, "heft excite: %s (%d joints), %d harmonics, period %g s x %d, objective %s\n",
                    robot.model().name.c_str(), robot.dof(), o.harmonics, o.period, o.periods,
                    ToString(o.objective));
        std::fprintf(out, "  %-10s %16s %16s\n", "", "condition number", "ln det");
        std::fprintf(out, "  %-10s %16.4g %16.4g\n", "baseline", d.baseline_metrics.condition_number,
                    d.baseline_metrics.log_determinant);
        std::fprintf(out, "  %-10s %16.4g %16.4g\n", "optimised", d.metrics.condition_number, d.metrics.log_determinant);
        std::fprintf(out, "  condition number ratio optimised / baseline: %.3f\n",
                    d.metrics.condition_number / d.baseline_metrics.condition_number);
        std::fprintf(out, "  limit usage per joint (position/velocity/acceleration, 1 = at the limit):\n");
        PrintUsage(out, "baseline", d.baseline_limits);
        PrintUsage(out, "optimised", d.limits);
        std::fprintf(out, "  %s, %d evaluations (%s)\n", d.optimizer.c_str(), d.evaluations, d.stop_reason.c_str());
        std::fprintf(out, "trajectory written to %s (%g s at %g Hz)\n", args->output.c_str(), d.trajectory.duration(),
                    args->rate);
        if (!args->report.empty()) std::fprintf(out, "report written to %s\n", args->report.c_str());
      }
      if (!d.limits.Holds()) {
        std::fprintf(stderr, "heft excite: error: the trajectory exceeds a limit (worst usage %.4f)\n", d.limits.worst);
        return kExitFailure;
      }
      return kExitOk;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft excite: error: %s\n", e.what());
    }
    return kExitFailure;
  };
}

}  // namespace heft::cli
