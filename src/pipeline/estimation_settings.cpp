#include "heft/pipeline/estimation_settings.hpp"

#include <cctype>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "heft/estimation/bounded_estimation.hpp"
#include "heft/io/column_map.hpp"
#include "heft/io/shape_file.hpp"
#include "heft/pipeline/payload_prior.hpp"
#include "heft/robot/robot_loader.hpp"

namespace heft {

const LogEstimationOptions& DefaultLogEstimationOptions() {
  static const LogEstimationOptions defaults;
  return defaults;
}

RobotModel LoadRobotSource(const RobotSource& source) {
  std::string ext = source.robot.size() >= 5 ? source.robot.substr(source.robot.size() - 5) : std::string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".urdf") {
    UrdfOptions o;
    o.base_link = source.base_link;
    o.tip = source.tip;
    return LoadRobotUrdf(source.robot, o);
  }
  if (!source.base_link.empty() || !source.tip.empty()) {
    throw std::invalid_argument("--base-link and --tip apply to URDF models only");
  }
  return LoadRobotModel(source.robot);
}

std::string FrequencySettingError(const std::string& value, const std::vector<std::string>& words) {
  std::string listed;  // ", 'auto' or 'none'" or " or 'none'"
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (value == words[i]) return {};
    listed += (i + 1 == words.size() ? " or '" : ", '") + words[i] + "'";
  }
  try {
    std::size_t used = 0;
    const double hz = std::stod(value, &used);
    if (used == value.size() && hz > 0.0 && std::isfinite(hz)) return {};
  } catch (const std::exception&) {
  }
  return "must be a positive frequency in Hz" + listed + ", got '" + value + "'";
}

namespace {

void RequirePositive(double value, const char* option) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string(option) + " must be a positive number, got " + std::to_string(value));
  }
}

void RequireNonNegative(double value, const char* option) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string(option) + " must be a non-negative number, got " + std::to_string(value));
  }
}

/// A frequency setting the CLI's check would accept, else std::invalid_argument naming the option.
void RequireFrequency(const std::string& value, const char* option, const std::vector<std::string>& words) {
  const std::string error = FrequencySettingError(value, words);
  if (!error.empty()) throw std::invalid_argument(std::string(option) + " " + error);
}

}  // namespace

LogEstimationOptions ResolveEstimationSettings(const EstimationSettings& s, std::optional<RobotModel> robot) {
  LogEstimationOptions options;
  options.method = ParseEstimationMethod(s.method);
  options.bias = s.bias || s.bias_drift;
  options.bias_drift = s.bias_drift;
  options.forgetting = s.forgetting;
  options.forgetting_mode = ParseForgettingMode(s.forgetting_mode);
  options.huber_threshold = s.huber;
  options.wrench_sign = s.wrench_sign;
  options.strict = s.strict;
  options.columns = s.columns.empty() ? ColumnMap{} : ParseColumnMap(s.columns);
  options.static_poses = s.static_poses;
  if (s.cutoff.empty()) {
    options.auto_cutoff_by_default = true;  // heft estimate's default; EstimationSession (heft live) ignores it
  } else {
    RequireFrequency(s.cutoff, "--cutoff", {"auto", "none"});
    if (s.cutoff == "auto") {
      options.auto_cutoff = true;
    } else if (s.cutoff != "none") {
      options.cutoff_hz = std::stod(s.cutoff);
    }
  }
  RequirePositive(s.noise_force, "--noise-force");
  RequirePositive(s.noise_torque, "--noise-torque");
  RequireNonNegative(s.noise_accel, "--noise-accel");
  RequireNonNegative(s.noise_gyro, "--noise-gyro");
  RequireNonNegative(s.noise_angular_accel, "--noise-angular-accel");
  options.channel_sigma << s.noise_force, s.noise_force, s.noise_force, s.noise_torque, s.noise_torque, s.noise_torque;
  options.sigma_specific_force = s.noise_accel;
  options.sigma_angular_velocity = s.noise_gyro;
  options.sigma_angular_acceleration = s.noise_angular_accel;
  if (!s.process_noise.empty()) {
    const std::vector<double>& q = s.process_noise;
    if (q.size() < 3 || q.size() > 5) {
      throw std::invalid_argument("--process-noise takes 3 to 5 values (mass, first moment, inertia[, force offset, "
                                  "torque offset]), got " + std::to_string(q.size()));
    }
    for (const double v : q) RequireNonNegative(v, "--process-noise");
    options.process_noise.mass = q[0];
    options.process_noise.first_moment = q[1];
    options.process_noise.inertia = q[2];
    if (q.size() > 3) options.process_noise.force_bias = q[3];
    if (q.size() > 4) options.process_noise.torque_bias = q[4];
  }
  options.detect_changes = s.detect_changes;
  RequirePositive(s.false_alarm_interval, "--false-alarm-interval");
  options.change_detector.false_alarm_interval_s = s.false_alarm_interval;
  if (!s.detector_cutoff.empty()) {
    RequireFrequency(s.detector_cutoff, "--detector-cutoff", {"none"});
    options.change_detector.estimate_cutoff_hz = s.detector_cutoff == "none" ? 0.0 : std::stod(s.detector_cutoff);
  }
  if (!s.shape.empty() && (!s.bounds.empty() || !s.prior.empty())) {
    throw std::invalid_argument("--shape gives its own bounds and prior: not with --bounds or --prior");
  }
  if (robot && !s.robot.robot.empty()) {
    throw std::invalid_argument("a robot model and --robot '" + s.robot.robot + "' were both given");
  }
  if (robot) {
    if (!s.robot.base_link.empty() || !s.robot.tip.empty()) {
      throw std::invalid_argument("--base-link and --tip apply to a URDF named by --robot, not to a loaded model");
    }
    options.robot = std::move(robot);
  } else if (!s.robot.robot.empty()) {
    options.robot = LoadRobotSource(s.robot);
  } else if (!s.robot.base_link.empty() || !s.robot.tip.empty()) {
    throw std::invalid_argument("--base-link and --tip apply to a URDF named by --robot, and no --robot was given");
  }
  if (!s.bounds.empty()) options.bounds = ParseBounds(s.bounds);
  if (!s.shape.empty()) {
    const ShapeSolid shape = LoadShape(s.shape);
    options.bounds = ShapeBounds(shape);
    options.prior = ShapePrior(shape);
  }
  if (!s.prior.empty()) options.prior = LoadPayloadPrior(s.prior);
  options.trace_path = s.trace;
  options.trace_interval_s = s.trace_interval;
  return options;
}

}  // namespace heft
