#pragma once
// The estimation options `heft estimate` and `heft live` share: method, bias, forgetting, wrench
// sign, cutoff, noise priors, RTLS and KF noise, change detection, and the robot.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "heft/estimation/change_detection.hpp"
#include "heft/io/column_map.hpp"
#include "heft/pipeline/estimation_settings.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "robot_option.hpp"

namespace heft::cli {

/// The shared options: the library's EstimationSettings (its fields are the flags, and Python's
/// keywords), plus what only a command's exit status uses.
struct EstimationArgs : EstimationSettings {
  std::string fail_on;  ///< "--fail-on": "warning", "error" or empty (never)
};

/// Registers a column-map option (`--columns` or e.g. `--wrench-columns`) storing its SPEC in `spec`;
/// a malformed SPEC is a usage error (exit 2) naming the bad item. `what` names the file it maps.
void AddColumnsOption(CLI::App* cmd, const std::string& name, std::string& spec, const std::string& what);

/// The parsed map of a SPEC the option's check accepted (empty SPEC: an empty map).
ColumnMap ToColumnMap(const std::string& spec);

/// Registers the shared options on `cmd` (`strict_help` describes --strict for this command).
void AddEstimationOptions(CLI::App* cmd, EstimationArgs& args, const std::string& strict_help);

/// The names ("--method", ...) of the options AddEstimationOptions registers, in its order.
std::vector<std::string> EstimationOptionNames();

/// Every option registered on `cmd`, as JSON (`heft COMMAND --options-json`, main.cpp), for the
/// test that checks Python reaches them (python/tests/test_options.py): {"command": NAME,
/// "options": [{"name", "names", "positional", "flag", "default", "estimation"}, ...]} in
/// registration order. `name` is the first long name ("--cutoff"), else the short or positional
/// name; `default` CLI11's default string (captured here for every option that takes a value: call
/// it before parsing, while the bound values are the defaults), null for a flag (absent: false);
/// `estimation` whether AddEstimationOptions registers it (EstimationOptionNames).
std::string OptionsJson(CLI::App* cmd);

/// The library options the parsed arguments describe (ResolveEstimationSettings: the robot loaded).
/// @throws what ResolveEstimationSettings throws.
LogEstimationOptions ToLogEstimationOptions(const EstimationArgs& args);

/// Whether `--fail-on` fires for these diagnostics (the command then exits with kExitDiagnostic
/// after writing its output); always false without --fail-on.
bool FailOnFires(const EstimationArgs& args, const std::vector<Diagnostic>& diagnostics);

}  // namespace heft::cli
