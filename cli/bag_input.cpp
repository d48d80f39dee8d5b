#include "bag_input.hpp"

#include <cstdio>

namespace heft::cli {

void AddBagOptions(CLI::App* cmd, BagArgs& args) {
  cmd->add_option("--wrench-topic", args.wrench_topic,
                  "ROS bag input (MCAP or ROS 1 .bag): the geometry_msgs/msg/WrenchStamped topic (header stamps used)");
  cmd->add_option("--joint-topic", args.joint_topic,
                  "ROS bag input: the sensor_msgs/msg/JointState topic, joints matched to --robot's by name "
                  "(a joint-space log)");
  cmd->add_option("--imu-topic", args.imu_topic,
                  "ROS bag input: the sensor_msgs/msg/Imu topic measuring at the sensor origin in the sensor frame "
                  "(a sensor-frame log: specific force and angular velocity)");
  cmd->add_option("--ignore-joints", args.ignore_joints,
                  "--joint-topic: names in the joint states that are not the robot's, left out (a gripper's); any "
                  "other name the robot does not have is an error")
      ->delimiter(',');
}

LogInput::LogInput(const char* command, const std::string& path, const BagArgs& args,
                   const std::vector<std::string>& joint_names, bool quiet, BagReadOptions options)
    : heft::LogInput(path, args, joint_names, std::move(options), [command, quiet](const std::string& what) {
        if (!quiet) std::fprintf(stderr, "%s: %s\n", command, what.c_str());
      }) {}

}  // namespace heft::cli
