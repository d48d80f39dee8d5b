#include "heft/pipeline/log_estimation.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <stdexcept>

#include "heft/io/csv_log.hpp"
#include "heft/pipeline/estimation_session.hpp"

namespace heft {

EstimationMethod ParseEstimationMethod(const std::string& name) {
  if (name == "batch") return EstimationMethod::kBatch;
  if (name == "rls") return EstimationMethod::kRls;
  if (name == "rtls") return EstimationMethod::kRtls;
  if (name == "kf") return EstimationMethod::kKf;
  throw std::invalid_argument("unknown estimation method '" + name + "' (expected batch, rls, rtls or kf)");
}

void ValidateLogEstimationOptions(const LogEstimationOptions& options) {
  if (!(options.forgetting > 0.0 && options.forgetting <= 1.0)) {
    throw std::invalid_argument("--forgetting must be in (0, 1], got " + std::to_string(options.forgetting));
  }
  if (options.wrench_sign != 1.0 && options.wrench_sign != -1.0) {
    throw std::invalid_argument("--wrench-sign must be +1 or -1, got " + std::to_string(options.wrench_sign));
  }
  if (options.cutoff_hz && !(*options.cutoff_hz > 0.0)) {
    throw std::invalid_argument("--cutoff must be positive, got " + std::to_string(*options.cutoff_hz));
  }
  if (!(options.trace_interval_s >= 0.0)) throw std::invalid_argument("trace interval must be >= 0");
  if (!(options.huber_threshold >= 0.0) || !std::isfinite(options.huber_threshold)) {
    throw std::invalid_argument("--huber must be >= 0 (0 = off), got " + std::to_string(options.huber_threshold));
  }
  if (options.huber_threshold > 0.0 && options.method != EstimationMethod::kRls) {
    throw std::invalid_argument(std::string("--huber applies to --method rls, not ") + ToString(options.method));
  }
  if (options.forgetting_mode == ForgettingMode::kDirectional && options.method != EstimationMethod::kRls) {
    throw std::invalid_argument(std::string("--forgetting-mode directional applies to --method rls, not ") +
                                ToString(options.method));
  }
}

const char* ToString(EstimationMethod method) noexcept {
  switch (method) {
    case EstimationMethod::kBatch: return "batch";
    case EstimationMethod::kRls: return "rls";
    case EstimationMethod::kRtls: return "rtls";
    case EstimationMethod::kKf: return "kf";
  }
  return "unknown";
}

namespace {

/// One pass over the file through an EstimationSession; `detect` runs the change detector. Samples
/// before t_from are not estimated from (used without a filter, where each sample is conditioned on
/// its own, so the cut is exact).
EstimationResult EstimatePass(const std::string& path, const LogEstimationOptions& options, double t_from,
                              bool detect) {
  LogReaderOptions reader_options;
  reader_options.strict = options.strict;
  if (options.robot) reader_options.joint_count = options.robot->dof();
  LogReader reader(path, reader_options);
  LogEstimationOptions pass_options = options;
  pass_options.detect_changes = detect;
  pass_options.restart_on_change = false;  // the second pass over the file does it (the trace stays whole)
  EstimationSession session(pass_options, StreamLayout::Of(reader), path, t_from);
  LogSample sample;
  if (options.progress) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    const std::size_t file_bytes = ec ? 0 : static_cast<std::size_t>(size);
    const std::size_t every = std::max<std::size_t>(1, options.progress_rows);
    std::size_t rows = 0;
    while (reader.Next(sample)) {
      session.Push(sample);
      if (++rows % every == 0) options.progress(reader.bytes_read(), file_bytes);
    }
    options.progress(reader.bytes_read(), file_bytes);
  } else {
    while (reader.Next(sample)) session.Push(sample);
  }
  if (session.samples_pushed() == 0) {
    std::string msg = path + ": no usable data rows";
    if (reader.rows_skipped() > 0) {
      msg += " (" + std::to_string(reader.rows_skipped()) + " skipped; first: " + reader.errors().front().message + ")";
    }
    throw std::runtime_error(msg);
  }
  session.CloseTrace();
  StreamCounts counts;
  counts.rows_read = reader.rows_read();
  counts.rows_skipped = reader.rows_skipped();
  for (const RowError& e : reader.errors()) {
    if (counts.row_errors.size() >= 20) break;
    counts.row_errors.push_back(e.message);
  }
  return session.Result(counts);
}

}  // namespace

EstimationResult EstimateFromLog(const std::string& path, const LogEstimationOptions& options) {
  ValidateLogEstimationOptions(options);
  constexpr double kWholeLog = -std::numeric_limits<double>::infinity();
  EstimationResult first = EstimatePass(path, options, kWholeLog, options.detect_changes);
  if (!options.detect_changes || first.change_detection.changes.empty()) return first;
  // The estimate must describe the payload after the last change: a second pass over the file that
  // feeds the estimator only the samples from the change's time on (the conditioner does not filter,
  // so each sample is conditioned on its own and the cut is exact).
  ChangeDetectionReport report = std::move(first.change_detection);
  LogEstimationOptions second_options = options;
  second_options.trace_path.clear();  // the trace is the first pass's
  EstimationResult result = EstimatePass(path, second_options, report.changes.back().t, false);
  report.estimate_from_t = report.changes.back().t;
  if (report.changes_detected > report.changes.size()) {
    result.warnings.push_back(std::to_string(report.changes_detected) + " changes detected, only the first " +
                              std::to_string(report.changes.size()) +
                              " listed; the estimate starts at the last listed one, not at the last change");
  }
  if (report.changes.back().change == "pending") {
    result.warnings.push_back("the last change (t = " + std::to_string(report.changes.back().t) +
                              " s) is not classified: the restarted estimate had not converged by the end of the log");
  }
  result.change_detection = std::move(report);
  return result;
}

}  // namespace heft
