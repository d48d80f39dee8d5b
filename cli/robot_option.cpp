#include "robot_option.hpp"

#include <cctype>
#include <stdexcept>

#include "heft/robot/robot_loader.hpp"

namespace heft::cli {

std::string RobotPresetList() {
  std::string out;
  for (const std::string& name : RobotPresetNames()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

CLI::Option* AddRobotOptions(CLI::App* cmd, RobotArgs& args, const std::string& robot_help) {
  CLI::Option* robot = cmd->add_option("--robot", args.robot, robot_help);
  cmd->add_option("--base-link", args.base_link, "URDF: the chain's base link (default: the root)");
  cmd->add_option("--tip", args.tip, "URDF: the link or joint where the sensor is (default: the single leaf)");
  return robot;
}

RobotModel LoadRobot(const RobotArgs& args) { return LoadRobotSource(args); }

}  // namespace heft::cli
