#include "estimation_options.hpp"

#include "heft/pipeline/payload_prior.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

namespace heft::cli {

namespace {

/// A positive frequency in Hz, or one of `words` (FrequencySettingError); the message lists them.
CLI::Validator FrequencyOr(const std::vector<std::string>& words) {
  std::string shape = "HZ";
  for (const std::string& w : words) shape += "|" + w;
  return CLI::Validator([words](std::string& value) { return FrequencySettingError(value, words); }, shape);
}

/// `text` as a JSON string.
std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// "--long", else "-s", else the positional name.
std::string OptionName(const CLI::Option* o) {
  if (!o->get_lnames().empty()) return "--" + o->get_lnames().front();
  if (!o->get_snames().empty()) return "-" + o->get_snames().front();
  return o->get_name(true);
}

std::string FormatHz(double hz) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g Hz", hz);
  return buf;
}

}  // namespace

void AddColumnsOption(CLI::App* cmd, const std::string& name, std::string& spec, const std::string& what) {
  std::string presets;
  for (const ColumnPresetInfo& p : ColumnPresets()) presets += std::string(" ") + p.name + ": " + p.description + ".";
  cmd->add_option(name, spec,
                  "How the columns of " + what +
                      " map to heft's: HEFT=SOURCE items, comma-separated (SOURCE a column name or #K, the K-th field; "
                      "optionally *FACTOR, and several terms joined by +, e.g. t=sec+nanosec*1e-9), and/or one "
                      "preset. Presets:" + presets + " See docs/log_format.md, 'Foreign CSVs'")
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            try {
              (void)ParseColumnMap(value);
            } catch (const ColumnMapError& error) {
              return error.what();
            }
            return {};
          },
          "SPEC"));
}

ColumnMap ToColumnMap(const std::string& spec) { return spec.empty() ? ColumnMap{} : ParseColumnMap(spec); }

void AddEstimationOptions(CLI::App* cmd, EstimationArgs& args, const std::string& strict_help) {
  cmd->add_option("--method", args.method,
                  "Estimator: batch (weighted least squares), rls (recursive least squares), rtls (recursive total "
                  "least squares: noise in s, w, alpha too), kf (Kalman filter, random-walk parameters). Every method "
                  "reports a physically consistent estimate (projected if needed) with standard deviations")
      ->check(CLI::IsMember({"batch", "rls", "rtls", "kf"}))
      ->capture_default_str();
  cmd->add_flag("--bias", args.bias, "Also estimate the six constant sensor offsets (16 parameters)");
  cmd->add_flag("--bias-drift", args.bias_drift,
                "Also estimate the offsets' drift, linear in time (a sensor warming up or creeping: the "
                "offset_drift diagnostic): b(t) = bias + rate (t - t_ref), 22 parameters; implies --bias; "
                "--method batch only; not applied to static poses (a warning says so). The JSON's bias then holds "
                "at bias_drift.t_ref, the samples' mean time");
  cmd->add_option("--forgetting", args.forgetting, "RLS forgetting factor in (0, 1]; 1 = no forgetting")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  cmd->add_option("--forgetting-mode", args.forgetting_mode,
                  "rls with --forgetting < 1: exponential (every direction forgotten alike; during still periods "
                  "the unexcited directions' std climbs to the prior's) or directional (only what each sample "
                  "re-measures is forgotten: no covariance blow-up when the robot stands still)")
      ->check(CLI::IsMember({"exponential", "directional"}))
      ->capture_default_str();
  cmd->add_option("--huber", args.huber,
                  "rls: Huber down-weighting of wrench channels beyond K predicted std (contacts, bumps, spikes); "
                  "2.5 is a common choice; 0 = off")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--wrench-sign", args.wrench_sign,
                  "+1 if the log holds the wrench the sensor exerts on the payload (heft's convention), -1 if the "
                  "wrench the payload exerts on the sensor")
      ->check(CLI::IsMember({-1.0, 1.0}))
      ->capture_default_str();
  cmd->add_flag("--strict", args.strict, strict_help);
  cmd->add_option("--cutoff", args.cutoff,
                  "Zero-phase low-pass cutoff (Hz) for wrench and regressor, 'auto' or 'none'. auto (heft estimate): "
                  "the highest frequency where the log's wrench stands 10 dB above its noise floor, from its "
                  "spectrum. Default: heft estimate auto for a sensor-frame log with dw* (with --detect-changes: for "
                  "the estimate, not the detector), none for a joint-space log with dq and ddq (the filter is not "
                  "exact through the kinematics); heft live none; 10 Hz wherever derivatives are derived")
      ->check(FrequencyOr({"auto", "none"}));
  cmd->add_option("--noise-force", args.noise_force, "Prior force noise std (N): weights of force rows")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--noise-torque", args.noise_torque, "Prior torque noise std (N m): weights of torque rows")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--noise-accel", args.noise_accel, "rtls: noise std of the specific force (m/s^2)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--noise-gyro", args.noise_gyro, "rtls: noise std of the angular velocity (rad/s)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--noise-angular-accel", args.noise_angular_accel,
                  "rtls: noise std of the angular acceleration (rad/s^2)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--process-noise", args.process_noise,
                  "kf: random-walk rates per sqrt(s): mass (kg), first moment (kg m), inertia (kg m^2)[, force offset "
                  "(N), torque offset (N m)], comma-separated; default all 0 (= rls)")
      ->delimiter(',')
      ->expected(3, 5)
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--static", args.static_poses,
                "Every row is a pose at rest (static-pose calibration, as UR's payload wizard): no filter or "
                "differentiation, rows grouped into poses and each pose's mean used; mass, centre of mass and "
                "(--bias) offsets from four or more poses, the inertia reported as not determined. heft estimate "
                "detects such logs itself (every row's |w| or |dq| <= 0.05 rad/s); heft live needs --static");
  cmd->add_flag("--detect-changes", args.detect_changes,
                "Detect payload changes (grasp, release, shift, swap) with a CUSUM test on the residuals, list them "
                "under 'changes', and estimate the payload after the last one. Needs logged derivatives (dw*, or "
                "dq and ddq); the detector tests the unfiltered residuals (its own estimate sits behind --detector-cutoff), so a --cutoff in Hz is refused, while the estimate "
                "after the last change is made behind the automatic cutoff where that applies (--cutoff auto, or "
                "the default for a sensor-frame log with dw*)");
  cmd->add_option("--false-alarm-interval", args.false_alarm_interval,
                  "--detect-changes: mean time between false alarms (s) the threshold is set for")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--detector-cutoff", args.detector_cutoff,
                  "--detect-changes: cutoff (Hz) of the causal low-pass in front of the detector's own estimate, "
                  "or 'none'. The filter runs over wrench and regressor alike (exact for any log) and removes the "
                  "bias a noisy regressor (a sensor-frame log's s and dw) gives that estimate; the test itself "
                  "runs on the unfiltered residuals. Below half the log's rate. Default: " +
                      FormatHz(ChangeDetectorOptions{}.estimate_cutoff_hz))
      ->check(FrequencyOr({"none"}));
  cmd->add_option("--fail-on", args.fail_on,
                  "Exit with code 3 (after writing the result) when a diagnostic of this severity or above fired: "
                  "warning or error (the result's 'diagnostics', docs/diagnostics.md); default: never")
      ->check(CLI::IsMember({"warning", "error"}));
  AddColumnsOption(cmd, "--columns", args.columns, "the log");
  cmd->add_option("--bounds", args.bounds,
                  "A volume that contains the payload, sensor frame, metres: box:xmin,ymin,zmin,xmax,ymax,zmax or "
                  "ellipsoid:cx,cy,cz,ax,ay,az (centre and semi-axes along x, y, z). The reported estimate is then "
                  "the unconstrained one if it is consistent and inside, else the barrier estimate strictly inside "
                  "the physical set and the bounds (docs/cli.md, --bounds); a centre of mass the data put outside "
                  "raises the diagnostic bounds_exclude_com")
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            try {
              ParseBounds(value);
            } catch (const std::invalid_argument& e) {
              return e.what();
            }
            return {};
          },
          "box:...|ellipsoid:..."));
  CLI::Option* shape =
      cmd->add_option("--shape", args.shape,
                      "The payload's shape: a mesh or point cloud (PLY ascii/binary, STL ascii/binary or OBJ) in the "
                      "sensor frame, metres. Its bounding box becomes the bounds (as --bounds box:...), and a "
                      "uniform-density solid of it (a closed mesh's own; else the box) scaled by the estimated mass "
                      "the nominal of a log-det prior whose weight the evidence chooses: the reported estimate is "
                      "then the MAP estimate, its std the Laplace posterior's (docs/cli.md, --shape)")
          ->check(CLI::ExistingFile);
  CLI::Option* prior =
      cmd->add_option("--prior", args.prior,
                      "A nominal payload JSON (mass, com, inertia_com, or a result JSON's phi) with its confidence: "
                      "relative_std (e.g. 0.2) or a covariance with covariance_order. The reported estimate is then "
                      "the MAP estimate under the log-det (Bregman) divergence towards it (docs/cli.md, --prior); "
                      "combines with --bounds")
          ->check(CLI::ExistingFile);
  shape->excludes(prior);
  shape->excludes(cmd->get_option("--bounds"));
  AddRobotOptions(cmd, args.robot,
                  "Robot for joint-space logs: a preset (" + RobotPresetList() +
                      "), a heft YAML model (.yaml/.yml) or a URDF (.urdf); see docs/robot_models.md");
}

std::vector<std::string> EstimationOptionNames() {
  CLI::App scratch;
  EstimationArgs args;
  const std::size_t first = scratch.get_options().size();
  AddEstimationOptions(&scratch, args, "");
  std::vector<std::string> names;
  const std::vector<CLI::Option*> options = scratch.get_options();
  for (std::size_t i = first; i < options.size(); ++i) names.push_back(OptionName(options[i]));
  return names;
}

std::string OptionsJson(CLI::App* cmd) {
  const std::vector<std::string> shared = EstimationOptionNames();
  std::string out = "{\"command\": " + JsonString(cmd->get_name()) + ", \"options\": [";
  bool first = true;
  for (CLI::Option* o : cmd->get_options()) {
    const std::string name = OptionName(o);
    std::string names;
    for (const std::string& l : o->get_lnames()) names += (names.empty() ? "" : ", ") + JsonString("--" + l);
    for (const std::string& n : o->get_snames()) names += (names.empty() ? "" : ", ") + JsonString("-" + n);
    const bool flag = o->get_items_expected_max() == 0;
    std::string value = "null";
    if (!flag) {
      if (o->get_default_str().empty()) o->capture_default_str();
      value = JsonString(o->get_default_str());
    }
    bool estimation = false;
    for (const std::string& s : shared) estimation = estimation || s == name;
    out += std::string(first ? "\n" : ",\n") + "  {\"name\": " + JsonString(name) + ", \"names\": [" + names +
           "], \"positional\": " + (o->get_positional() ? "true" : "false") + ", \"flag\": " +
           (flag ? "true" : "false") + ", \"default\": " + value + ", \"estimation\": " +
           (estimation ? "true" : "false") + "}";
    first = false;
  }
  return out + "\n]}\n";
}

LogEstimationOptions ToLogEstimationOptions(const EstimationArgs& args) { return ResolveEstimationSettings(args); }

bool FailOnFires(const EstimationArgs& args, const std::vector<Diagnostic>& diagnostics) {
  if (args.fail_on.empty()) return false;
  return AnyAtLeast(diagnostics, args.fail_on == "error" ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning);
}

}  // namespace heft::cli
