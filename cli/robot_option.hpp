#pragma once
// The --robot / --base-link / --tip options that several subcommands share.
#include <CLI/CLI.hpp>
#include <string>

#include "heft/pipeline/estimation_settings.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft::cli {

/// --robot, --base-link, --tip (the library's RobotSource, a field of EstimationSettings).
using RobotArgs = RobotSource;

/// The built-in presets, "fr3, panda, …" (RobotPresetNames()), for help texts.
std::string RobotPresetList();

/// Registers --robot (with `robot_help`), --base-link and --tip on `cmd`.
CLI::Option* AddRobotOptions(CLI::App* cmd, RobotArgs& args, const std::string& robot_help);

/// Loads the model the options name. @throws std::invalid_argument, RobotModelError.
RobotModel LoadRobot(const RobotArgs& args);

}  // namespace heft::cli
