#include "heft/pipeline/live_estimator.hpp"

#include <chrono>
#include <cstdio>
#include <iterator>
#include <vector>

namespace heft {

namespace {

double LiveSteadySeconds() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

LiveEstimator::LiveEstimator(const LogEstimationOptions& options, const StreamLayout& layout, const std::string& source,
                             const LiveSchedule& schedule)
    : wrench_sign_(options.wrench_sign),
      schedule_(schedule),
      session_(std::make_unique<EstimationSession>(options, layout, source)) {}

void LiveEstimator::Resumed() noexcept {
  if (session_->samples_pushed() > 0) resume_after_t_ = session_->last_time();
}

LiveStep LiveEstimator::Push(const LogSample& s, CompensatedSample& contact) {
  LiveStep step;
  if (s.t <= resume_after_t_) {
    ++rows_replayed_;  // already in the checkpoint's state
    step.replayed = true;
    return step;
  }
  if (!started_) {
    started_ = true;
    step.first = true;
    first_t_ = s.t;
    first_wall_s_ = LiveSteadySeconds();
    next_report_t_ = s.t + schedule_.report_every_s;
    next_checkpoint_t_ = s.t + schedule_.checkpoint_every_s;
  }
  last_t_ = s.t;
  const double push_start = LiveSteadySeconds();
  session_->Push(s);
  step.push_seconds = LiveSteadySeconds() - push_start;
  if (compensator_) {
    if (const ConditionedSample* c = session_->LastConditioned()) {
      compensator_->Compensate(*c, contact);
      step.contact = true;
    }
  }
  if (schedule_.report_every_s > 0 && s.t >= next_report_t_) {
    step.report_due = true;
    next_report_t_ = s.t + schedule_.report_every_s;
  }
  if (schedule_.checkpoints && s.t >= next_checkpoint_t_) {
    step.checkpoint_due = true;
    next_checkpoint_t_ = s.t + schedule_.checkpoint_every_s;
  }
  return step;
}

void LiveEstimator::CompensateWith(const EstimationResult& report) {
  if (!schedule_.compensate) return;
  CompensationPayload p;
  p.phi = report.consistent_phi;
  p.covariance = report.covariance;
  p.estimate_wrench_sign = wrench_sign_;
  p.has_wrench_sign = true;
  if (report.bias) p.bias = report.bias;
  // --bias-drift: the offset now, not at the estimate's t_ref.
  if (report.bias && report.bias_drift) {
    *p.bias += report.bias_drift->rate * (session_->last_time() - report.bias_drift->t_ref);
  }
  CompensatorOptions co;
  co.wrench_sign = wrench_sign_;
  co.subtract_bias = report.bias.has_value();
  compensator_ = std::make_unique<PayloadCompensator>(p, co);
}

std::size_t KeepLatestChanges(EstimationResult& result, std::size_t keep) {
  std::vector<DetectedChange>& changes = result.change_detection.changes;
  if (changes.size() <= keep) return 0;
  const std::size_t omitted = changes.size() - keep;
  changes.erase(changes.begin(), changes.begin() + static_cast<std::ptrdiff_t>(omitted));
  return omitted;
}

std::size_t FormatContactLine(const CompensatedSample& s, char* buf, std::size_t size) noexcept {
  const int n = std::snprintf(buf, size,
                              "{\"type\":\"contact\",\"t\":%.9f,\"wrench\":[%.9g,%.9g,%.9g,%.9g,%.9g,%.9g],"
                              "\"std\":[%.4g,%.4g,%.4g,%.4g,%.4g,%.4g]}",
                              s.t, s.contact[0], s.contact[1], s.contact[2], s.contact[3], s.contact[4], s.contact[5],
                              s.std[0], s.std[1], s.std[2], s.std[3], s.std[4], s.std[5]);
  return n > 0 && static_cast<std::size_t>(n) < size ? static_cast<std::size_t>(n) : 0;
}

}  // namespace heft
