#pragma once
// ROS bags as the log of heft estimate, compensate, join, spring and live: the --wrench-topic,
// --joint-topic, --imu-topic and --ignore-joints options, and the library's LogInput (what turns a
// bag into the heft log those commands read) with what was read printed.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "heft/pipeline/bag_input.hpp"

namespace heft::cli {

/// --wrench-topic, --joint-topic, --imu-topic, --ignore-joints (the library's BagSource).
using BagArgs = BagSource;

/// Registers --wrench-topic, --joint-topic, --imu-topic and --ignore-joints on `cmd`.
void AddBagOptions(CLI::App* cmd, BagArgs& args);

/// heft::LogInput with what was read and joined printed on standard error as "COMMAND: …" unless
/// `quiet`. @throws what heft::LogInput throws.
class LogInput : public heft::LogInput {
 public:
  LogInput(const char* command, const std::string& path, const BagArgs& args,
           const std::vector<std::string>& joint_names, bool quiet, BagReadOptions options = {});
};

}  // namespace heft::cli
