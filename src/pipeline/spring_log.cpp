// ReadSpringSamples (heft/pipeline/spring_log.hpp).
#include "heft/pipeline/spring_log.hpp"

#include <stdexcept>

#include "heft/io/csv_log.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot.hpp"

namespace heft {

SpringLog ReadSpringSamples(const std::string& path, const SpringLogOptions& options) {
  SpringLog out;
  LogReaderOptions ro;
  ro.strict = options.strict;
  ro.columns = options.columns;
  if (options.robot) ro.joint_count = options.robot->dof();
  {
    // Which kind of log: the header decides (a sensor-frame log is read as before).
    LogReaderOptions probe = ro;
    probe.joint_count = 0;
    LogReader header(path, probe);
    if (header.joint_count() == 0) {
      out.samples = ReadSpringLog(path, options.wrench_sign, options.strict, options.columns);
      return out;
    }
    if (!options.robot) {
      throw std::invalid_argument(path + ": a joint-space log (columns q1..q" + std::to_string(header.joint_count()) +
                                  ") needs a robot model (--robot)");
    }
  }
  LogReader reader(path, ro);
  std::vector<LogSample> rows;
  LogSample row;
  while (reader.Next(row)) rows.push_back(row);
  out.rows_skipped = reader.rows_skipped();
  if (rows.empty()) {
    std::string msg = path + ": no usable data rows";
    if (!reader.errors().empty()) msg += " (first: " + reader.errors().front().message + ")";
    throw std::runtime_error(msg);
  }
  const double measured = MedianSampleRate(rows);
  const double rate = measured > 0.0 ? measured : 1000.0;
  const Robot robot(*options.robot);
  const JointConditionerOptions jo =
      JointConditionerOptionsFor(options.wrench_sign, reader.has_joint_velocities(), reader.has_joint_accelerations(),
                                 options.cutoff_hz, rate, path);
  JointSampleConditioner conditioner(robot, jo);
  out.joint_space = true;
  out.filtered = conditioner.filtering();
  out.filter_cutoff_hz = conditioner.filtering() ? conditioner.filter_cutoff_hz() : 0.0;
  out.samples.reserve(rows.size());
  ConditionedSample conditioned;
  for (const LogSample& s : rows) {
    const ConditionerStatus status = conditioner.Push(s, conditioned);
    if (status == ConditionerStatus::kRejected) {
      ++out.rows_rejected;
    } else if (status == ConditionerStatus::kReady) {
      SpringSample sample;
      sample.t = conditioned.t;
      sample.wrench = conditioned.F;
      sample.motion = conditioner.motion();
      out.samples.push_back(sample);
    }
  }
  return out;
}

}  // namespace heft
