#pragma once
/// @file
/// The estimation loop of a live stream without its input and output (`heft live` wires this to
/// standard input, UDP or a Net F/T box, threads and an output file; docs/live.md). An
/// EstimationSession fed sample by sample, plus what a stream adds:
/// - after a resume from a checkpoint, the samples at or before the checkpoint's last one are
///   skipped and counted (a replayed stream, or a source that repeats its recent past);
/// - the schedule of reports and checkpoints in stream time, from the first sample processed;
/// - with compensation, each conditioned sample's contact wrench: the payload's own wrench removed,
///   by the estimate of the latest report (none before the first).
/// Push is allocation-free once the session's rate is measured (EstimationSession::Push) and
/// compensation has an estimate; the reports, which build results, are the caller's, when Push says
/// one is due.

#include <cstddef>
#include <memory>
#include <string>

#include "heft/core/log_sample.hpp"
#include "heft/estimation/estimation_result.hpp"
#include "heft/pipeline/compensation.hpp"
#include "heft/pipeline/estimation_options.hpp"
#include "heft/pipeline/estimation_session.hpp"

namespace heft {

/// What a live run reports and when (stream time, s).
struct LiveSchedule {
  double report_every_s = 0.0;      ///< an estimate every this much stream time; 0: only at the end
  bool checkpoints = false;         ///< whether checkpoints are written at all
  double checkpoint_every_s = 0.0;  ///< with checkpoints: one every this much stream time
  bool compensate = false;          ///< contact wrenches from the latest report's estimate
};

/// What one sample asks of the caller, in this order: write its contact line, report, checkpoint.
struct LiveStep {
  bool replayed = false;        ///< at or before the resumed checkpoint's last sample: skipped
  bool first = false;           ///< the first sample processed (the schedule starts here)
  bool contact = false;         ///< the contact wrench Push filled is to be written
  bool report_due = false;      ///< an estimate is due (session().Result, then CompensateWith)
  bool checkpoint_due = false;  ///< a checkpoint is due (session().SaveState)
  double push_seconds = 0.0;    ///< wall time of the session's Push (0 when replayed)
};

class LiveEstimator {
 public:
  LiveEstimator(const LogEstimationOptions& options, const StreamLayout& layout, const std::string& source,
                const LiveSchedule& schedule);

  EstimationSession& session() noexcept { return *session_; }
  const EstimationSession& session() const noexcept { return *session_; }
  const LiveSchedule& schedule() const noexcept { return schedule_; }

  /// After session().LoadState: samples up to the restored last one are skipped from now on.
  void Resumed() noexcept;

  /// One sample; `contact` is filled when the step says so. Throws what EstimationSession::Push
  /// throws (nothing for a sample it rejects: those are counted).
  LiveStep Push(const LogSample& s, CompensatedSample& contact);

  /// With compensation on, the contact wrenches of the samples after this call remove the payload
  /// `report` estimates (its consistent parameters, covariance and offsets; with --bias-drift the
  /// offsets as of the last sample). Without, nothing. Throws std::invalid_argument as
  /// PayloadCompensator does, and compensation then stays as it was.
  void CompensateWith(const EstimationResult& report);

  /// Rows skipped as replayed since construction.
  std::size_t rows_replayed() const noexcept { return rows_replayed_; }
  /// Whether a sample was processed (not replayed); the stream time of the first and the last, and
  /// the steady clock (s since its epoch) when the first came.
  bool started() const noexcept { return started_; }
  double first_t() const noexcept { return first_t_; }
  double last_t() const noexcept { return last_t_; }
  double first_wall_s() const noexcept { return first_wall_s_; }

 private:
  double wrench_sign_ = 1.0;  // the stream's (LogEstimationOptions::wrench_sign), for compensation
  LiveSchedule schedule_;
  std::unique_ptr<EstimationSession> session_;
  std::unique_ptr<PayloadCompensator> compensator_;
  double resume_after_t_ = -1e300;
  std::size_t rows_replayed_ = 0;
  bool started_ = false;
  double first_t_ = 0.0, last_t_ = 0.0, first_wall_s_ = 0.0;
  double next_report_t_ = -1e300, next_checkpoint_t_ = -1e300;
};

/// Keeps the latest `keep` of the result's detected changes (a periodic line's; the final one keeps
/// them all) and returns how many it removed.
std::size_t KeepLatestChanges(EstimationResult& result, std::size_t keep);

/// A contact line of `heft live --compensate` (docs/live.md): {"type":"contact","t":…,"wrench":[6],
/// "std":[6]}, without a newline, into `buf`; its length, or 0 when it does not fit.
std::size_t FormatContactLine(const CompensatedSample& s, char* buf, std::size_t size) noexcept;

}  // namespace heft
