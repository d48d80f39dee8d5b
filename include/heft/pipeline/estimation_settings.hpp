#pragma once
/// @file
/// The estimation options as a user gives them: one struct that the command line's `heft estimate`
/// and `heft live` register their estimation flags on (cli/estimation_options.cpp) and that Python
/// binds as `heft.EstimationOptions`, the keywords of `heft.estimate` (python/src/bind_options.cpp).
/// A field's Python name is its CLI option's long name without the leading dashes, '-' written
/// '_' (`--noise-force` ↔ `noise_force`, `--static` ↔ `static`); docs/python.md lists them.
///
/// Every default is defined once: here, taken from LogEstimationOptions' own where the library has
/// one. A value is kept as the user wrote it (a method name, "auto", a bounds spec, a robot path);
/// ResolveEstimationSettings checks it and turns the whole into the LogEstimationOptions the
/// library runs on (the robot, bounds, shape and prior loaded).

#include <optional>
#include <string>
#include <vector>

#include "heft/pipeline/bag_input.hpp"
#include "heft/pipeline/estimation_options.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft {

/// The library's default LogEstimationOptions (one instance, made on first use).
const LogEstimationOptions& DefaultLogEstimationOptions();

/// Which robot model: `--robot`, `--base-link`, `--tip`.
struct RobotSource {
  std::string robot;      ///< a preset name, a heft YAML file or a URDF file; empty: none
  std::string base_link;  ///< URDF only: the chain's base link (empty: the root)
  std::string tip;        ///< URDF only: the link or joint where the sensor is (empty: the single leaf)
};

/// The model `source` names (LoadRobotModel; a URDF with its base link and tip).
/// @throws std::invalid_argument for a base link or tip given with a model that is not a URDF, and
/// what LoadRobotModel / LoadRobotUrdf throw.
RobotModel LoadRobotSource(const RobotSource& source);

/// The options of an estimation, grouped by what they configure; the CLI option of each field is
/// named beside it, and its meaning is that option's (docs/cli.md).
struct EstimationSettings {
  // --- what is estimated, and by which method
  std::string method = ToString(DefaultLogEstimationOptions().method);  ///< --method: batch, rls, rtls or kf
  bool bias = DefaultLogEstimationOptions().bias;                       ///< --bias
  bool bias_drift = DefaultLogEstimationOptions().bias_drift;           ///< --bias-drift (implies bias)
  double forgetting = DefaultLogEstimationOptions().forgetting;         ///< --forgetting
  /// --forgetting-mode: exponential or directional
  std::string forgetting_mode = ToString(DefaultLogEstimationOptions().forgetting_mode);
  double huber = DefaultLogEstimationOptions().huber_threshold;  ///< --huber (0: off)

  // --- how the log is read
  double wrench_sign = DefaultLogEstimationOptions().wrench_sign;  ///< --wrench-sign: +1 or -1
  bool strict = DefaultLogEstimationOptions().strict;              ///< --strict
  std::string columns;  ///< --columns: a column map (heft/io/column_map.hpp); empty: heft's own names
  bool static_poses = DefaultLogEstimationOptions().static_poses;  ///< --static (Python: static)
  /// --wrench-topic, --joint-topic, --imu-topic, --ignore-joints: the log is a ROS bag's topics
  /// (LogInput; heft estimate and Python: heft live has its own --bag source)
  BagSource bag;

  // --- the low-pass filter
  /// --cutoff: a frequency in Hz, "auto" or "none"; empty: the command's default (heft estimate:
  /// LogEstimationOptions::auto_cutoff_by_default; heft live: none)
  std::string cutoff;

  // --- the noise model
  double noise_force = DefaultLogEstimationOptions().channel_sigma[0];   ///< --noise-force (N)
  double noise_torque = DefaultLogEstimationOptions().channel_sigma[3];  ///< --noise-torque (N m)
  double noise_accel = DefaultLogEstimationOptions().sigma_specific_force;              ///< --noise-accel
  double noise_gyro = DefaultLogEstimationOptions().sigma_angular_velocity;             ///< --noise-gyro
  double noise_angular_accel = DefaultLogEstimationOptions().sigma_angular_acceleration;  ///< --noise-angular-accel
  /// --process-noise: mass, first moment, inertia[, force offset, torque offset]; empty: all 0
  std::vector<double> process_noise;

  // --- change detection
  bool detect_changes = DefaultLogEstimationOptions().detect_changes;  ///< --detect-changes
  /// --false-alarm-interval (s)
  double false_alarm_interval = DefaultLogEstimationOptions().change_detector.false_alarm_interval_s;
  /// --detector-cutoff: a frequency in Hz or "none"; empty: ChangeDetectorOptions' default
  std::string detector_cutoff;

  // --- what is known of the payload
  std::string bounds;  ///< --bounds: box:… or ellipsoid:… (ParseBounds); empty: none
  std::string shape;   ///< --shape: a PLY/STL/OBJ file (LoadShape); empty: none
  std::string prior;   ///< --prior: a payload JSON with its confidence (LoadPayloadPrior); empty: none

  // --- the robot, for joint-space logs
  RobotSource robot;  ///< --robot, --base-link, --tip

  // --- outputs (heft estimate; not heft live)
  std::string trace;  ///< --trace: the estimate over time (CSV) is written here; empty: not written
  double trace_interval = DefaultLogEstimationOptions().trace_interval_s;  ///< --trace-interval (s)
};

/// Why `value` is not a positive finite frequency in Hz nor one of `words`, in the CLI's words
/// ("must be a positive frequency in Hz, 'auto' or 'none', got 'x'"); empty when it is one.
std::string FrequencySettingError(const std::string& value, const std::vector<std::string>& words);

/// The library options `settings` describe: the robot loaded from `settings.robot`, or `robot` when
/// given (a model the caller already holds; not with settings.robot.robot), the bounds parsed, the
/// shape and prior loaded. An empty cutoff sets auto_cutoff_by_default (heft estimate's default;
/// EstimationSession ignores it). What ValidateLogEstimationOptions checks (combinations, ranges) is
/// left to it: EstimateFromLog and EstimationSession call it.
/// @throws std::invalid_argument naming the CLI option for a value its CLI check would refuse (an
/// unknown method or forgetting mode, a malformed cutoff, a non-positive noise, a process noise of
/// other than 3 to 5 non-negative values, shape with bounds or prior, ...); ColumnMapError for a
/// malformed column map; what LoadRobotSource, ParseBounds, LoadShape and LoadPayloadPrior throw.
LogEstimationOptions ResolveEstimationSettings(const EstimationSettings& settings,
                                               std::optional<RobotModel> robot = std::nullopt);

}  // namespace heft
