#pragma once
/// @file
/// A ROS bag as the log of an estimate: the topics that make the log (`--wrench-topic`,
/// `--joint-topic`, `--imu-topic`, `--ignore-joints`), and LogInput, which turns a bag into the heft
/// log that EstimateFromLog and the other log readers read (a CSV path is passed through).
/// heft estimate, compensate, spring and live use it, and so does Python's heft.estimate.

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "heft/pipeline/bag_log.hpp"

namespace heft {

/// Which topics of a ROS bag make the log.
struct BagSource {
  std::string wrench_topic;                ///< --wrench-topic: geometry_msgs/msg/WrenchStamped
  std::string joint_topic;                 ///< --joint-topic: sensor_msgs/msg/JointState (joint-space log)
  std::string imu_topic;                   ///< --imu-topic: sensor_msgs/msg/Imu (sensor-frame log)
  std::vector<std::string> ignore_joints;  ///< --ignore-joints: joint-state names left out
};

/// A usage error about the bag options (the CLI exits 2): topics given for a CSV log, or a bag
/// without them.
class BagUsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The log a command reads. For a CSV (anything that is not a bag) path() is the given path. For a
/// bag — an MCAP file or a ROS 1 bag, recognised by its first bytes whatever its name, or a rosbag2
/// directory holding one MCAP file — the topics are joined (ReadBagStreams) into a heft log in an unlinked
/// temporary file in $TMPDIR (default /tmp), and path() names it (/proc/self/fd/N) for as long as
/// the LogInput lives; `on_read`, when set, is called with what was read and joined
/// (DescribeBagRead) before the check that a sample was joined.
class LogInput {
 public:
  /// `joint_names`: the robot's (RobotModel::joint_names), for the joint topic. @throws
  /// BagUsageError; McapError (a LogFormatError) for a bad bag; std::runtime_error when no wrench
  /// sample could be joined or the temporary file cannot be written.
  LogInput(const std::string& path, const BagSource& source, const std::vector<std::string>& joint_names,
           BagReadOptions options = {}, const std::function<void(const std::string&)>& on_read = {});
  ~LogInput();
  LogInput(const LogInput&) = delete;
  LogInput& operator=(const LogInput&) = delete;

  const std::string& path() const noexcept { return path_; }
  bool is_bag() const noexcept { return is_bag_; }
  const BagReadReport& report() const noexcept { return report_; }

 private:
  std::string path_;
  bool is_bag_ = false;
  int fd_ = -1;
  BagReadReport report_;
};

/// The bag file `path` names: itself (MCAP or ROS 1), or the one .mcap file of a rosbag2
/// directory; empty when `path` is not a bag. @throws BagUsageError for a directory without exactly
/// one .mcap file; LogFormatError for a ROS 1 bag of a format before 2.0.
std::string ResolveBagPath(const std::string& path);

/// The summary of a bag read ("bag.mcap: wrench '/ft' 1000 messages, …; joined 998, dropped 2 (…)").
std::string DescribeBagRead(const std::string& bag, const BagReadOptions& options, const BagReadReport& report);

}  // namespace heft
