#include "heft/pipeline/estimation_options.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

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
  if (options.auto_cutoff && options.cutoff_hz) {
    throw std::invalid_argument("--cutoff auto and a cutoff in Hz exclude each other");
  }
  if (!(options.trace_interval_s >= 0.0)) throw std::invalid_argument("trace interval must be >= 0");
  if (!(options.huber_threshold >= 0.0) || !std::isfinite(options.huber_threshold)) {
    throw std::invalid_argument("--huber must be >= 0 (0 = off), got " + std::to_string(options.huber_threshold));
  }
  if (options.huber_threshold > 0.0 && options.method != EstimationMethod::kRls) {
    throw std::invalid_argument(std::string("--huber applies to --method rls, not ") + ToString(options.method));
  }
  if (options.bias_drift && !options.bias) {
    throw std::invalid_argument("--bias-drift estimates drifting offsets: it needs the offsets estimated (--bias)");
  }
  if (options.bias_drift && options.method != EstimationMethod::kBatch) {
    throw std::invalid_argument(std::string("--bias-drift applies to --method batch, not ") + ToString(options.method) +
                                " (the Kalman filter models drifting offsets as a random walk: --method kf "
                                "--process-noise m,h,I,bf,bt)");
  }
  if (options.bias_drift && options.detect_changes) {
    throw std::invalid_argument("--bias-drift and --detect-changes exclude each other (a drift and a payload change "
                                "would be confused)");
  }
  if (options.static_poses && options.detect_changes) {
    throw std::invalid_argument("--static and --detect-changes exclude each other");
  }
  if (options.forgetting_mode == ForgettingMode::kDirectional && options.method != EstimationMethod::kRls) {
    throw std::invalid_argument(std::string("--forgetting-mode directional applies to --method rls, not ") +
                                ToString(options.method));
  }
}

}  // namespace heft
