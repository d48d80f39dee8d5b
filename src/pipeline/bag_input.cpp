#include "heft/pipeline/bag_input.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "../io/file_magic.hpp"
#include "heft/io/line_reader.hpp"
#include "heft/io/rosbag1_reader.hpp"

namespace heft {

namespace {

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

std::string ResolveBagPath(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path != "-" && fs::is_directory(path, ec)) {
    std::vector<std::string> mcaps, others;
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
      const std::string ext = e.path().extension().string();
      if (ext == ".mcap") mcaps.push_back(e.path().string());
      else if (ext == ".db3") others.push_back(e.path().string());
    }
    std::sort(mcaps.begin(), mcaps.end());
    if (mcaps.size() == 1) return ResolveBagPath(mcaps.front());
    if (mcaps.empty()) {
      throw BagUsageError(path + ": a directory with no .mcap file" +
                          (others.empty() ? std::string()
                                          : " (" + Join(others) +
                                                ": rosbag2's sqlite3 storage, which heft does not read; `ros2 bag "
                                                "convert` writes it as MCAP)"));
    }
    throw BagUsageError(path + ": a bag split into " + std::to_string(mcaps.size()) + " files (" + Join(mcaps) +
                        "); heft reads one file: give one of them, or merge them (`mcap merge`)");
  }
  struct stat st {};
  if (path == "-" || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return {};
  if (IsRosBag(path)) return path;
  if (detail::RegularFileStartsWith(path, "#ROSBAG V")) {
    throw LogFormatError(path, 0, 0, "",
                         path + ": a ROS 1 bag of a format before 2.0, which heft does not read (`rosbag fix` "
                                "rewrites it)");
  }
  return {};
}

std::string DescribeBagRead(const std::string& bag, const BagReadOptions& options, const BagReadReport& r) {
  const SynchronizerCounters& c = r.counters;
  std::string s = bag + ": wrench '" + options.topics.wrench + "' " + std::to_string(r.wrench_messages) +
                  " messages (frame '" + r.wrench_frame + "'), ";
  if (r.joint_space) {
    s += "joints '" + options.topics.joints + "' " + std::to_string(r.joint_messages) + " messages (" +
         std::to_string(r.joint_count) + " joints by name" + (r.has_dq ? ", with velocities" : ", positions only") +
         ")";
  } else {
    s += "IMU '" + options.topics.imu + "' " + std::to_string(r.imu_messages) + " messages (frame '" + r.imu_frame +
         "')";
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "; wrench samples joined %zu, dropped %zu (stale %zu, in a gap %zu, out of order %zu, unmatched at "
                "the end %zu, overflow %zu); %s dropped %zu (out of order %zu, duplicate %zu); t = stamp - %lld s",
                c.wrenches_emitted, c.wrenches_dropped(), c.wrenches_stale, c.wrenches_gap, c.wrenches_out_of_order,
                c.wrenches_unmatched, c.wrenches_overflow, r.joint_space ? "joint states" : "IMU samples",
                c.joints_out_of_order + c.joints_duplicate + c.joints_invalid, c.joints_out_of_order,
                c.joints_duplicate, static_cast<long long>(r.base_sec));
  s += buf;
  if (!r.ignored_joint_names.empty()) s += "; joints left out (--ignore-joints): " + Join(r.ignored_joint_names);
  if (!r.joint_space && r.imu_frame != r.wrench_frame) {
    s += "; note: the IMU's frame is not the wrench's, and heft takes the IMU to measure at the sensor origin in "
         "the sensor frame";
  }
  return s;
}

LogInput::LogInput(const std::string& path, const BagSource& args, const std::vector<std::string>& joint_names,
                   BagReadOptions options, const std::function<void(const std::string&)>& on_read)
    : path_(path) {
  const bool topics = !args.wrench_topic.empty() || !args.joint_topic.empty() || !args.imu_topic.empty() ||
                      !args.ignore_joints.empty();
  const std::string bag = ResolveBagPath(path);
  if (bag.empty()) {
    if (topics) {
      throw BagUsageError("--wrench-topic, --joint-topic, --imu-topic and --ignore-joints apply to ROS bags (MCAP or ROS 1), and " + path +
                          " is not one");
    }
    return;
  }
  if (args.wrench_topic.empty() || args.joint_topic.empty() == args.imu_topic.empty()) {
    throw BagUsageError(bag + " is a ROS bag: give --wrench-topic and one of --joint-topic (with --robot) and "
                              "--imu-topic" +
                        (args.joint_topic.empty() || args.imu_topic.empty() ? std::string() : std::string(", not both")));
  }
  if (!args.joint_topic.empty() && joint_names.empty()) {
    throw BagUsageError("--joint-topic maps the bag's joints to the robot's by name: give --robot, a preset or a "
                        "URDF (a heft YAML model names no joints)");
  }
  is_bag_ = true;
  options.topics = BagTopics{args.wrench_topic, args.joint_topic, args.imu_topic};
  options.joint_names = joint_names;
  options.ignore_joints = args.ignore_joints;
  const char* env = std::getenv("TMPDIR");
  const std::string dir = env != nullptr && *env != '\0' ? env : "/tmp";
  std::string tmp = dir + "/heft-bag-XXXXXX";
  const int made = ::mkstemp(tmp.data());
  if (made < 0) {
    throw std::runtime_error(bag + ": cannot create the temporary log in " + dir + " (set TMPDIR): " +
                             std::strerror(errno));
  }
  ::close(made);
  try {
    report_ = BagToLog(bag, options, tmp);
    fd_ = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error(tmp + ": cannot reopen the log made from " + bag + ": " + std::strerror(errno));
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
  ::unlink(tmp.c_str());
  path_ = "/proc/self/fd/" + std::to_string(fd_);
  if (on_read) on_read(DescribeBagRead(bag, options, report_));
  if (report_.counters.wrenches_emitted == 0) {
    char span[256];
    std::snprintf(span, sizeof span, "wrench stamps %.9g … %.9g s, %s stamps %.9g … %.9g s (t = stamp - %lld s)",
                  report_.wrench_t_first, report_.wrench_t_last, report_.joint_space ? "joint-state" : "IMU",
                  report_.other_t_first, report_.other_t_last, static_cast<long long>(report_.base_sec));
    throw std::runtime_error(bag + ": no wrench sample could be joined with the " +
                             std::string(report_.joint_space ? "joint states" : "IMU samples") +
                             " (do the topics overlap in time? are they stamped on one clock? " + span + ")");
  }
}

LogInput::~LogInput() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace heft
