#pragma once
/// @file
/// Stream alignment: wrench samples and joint states that arrive at different rates, with a time
/// offset between their clocks, joined into joint-space log samples (LogSample: t, wrench, q, q̇, q̈)
/// at the wrench timestamps; CSV readers of the two streams; joining two files; and estimating
/// the offset from the data. See docs/synchronization.md.
///
/// **The offset's sign.** `offset_s` is how late the wrench stamps are against the joint stamps: the
/// wrench sample stamped t was measured at the instant the joint clock reads t − offset_s, so it is
/// paired with the joint state interpolated at joint time t − offset_s. A sensor whose readings
/// lag by L seconds (FtSensorSpec::latency_s = L: "a reading at t holds the wrench of t − L") on the
/// same clock as the joints has offset_s = +L.

#include <csignal>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/estimation/sample_check.hpp"
#include "heft/io/column_map.hpp"
#include "heft/io/csv_columns.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft {

struct SynchronizerOptions {
  int joint_count = 0;      ///< N joints, 1 … kMaxJoints
  bool have_dq = false;     ///< joint states carry q̇: q is then cubic Hermite, q̇ linear
  bool have_ddq = false;    ///< joint states carry q̈ (linear); needs have_dq
  double offset_s = 0.0;    ///< wrench stamps late by this against joint stamps (see the file comment)
  /// The two joint states a wrench sample is interpolated between may be at most this far apart (s);
  /// a wrench sample that falls into a longer hole of the joint stream is dropped (wrenches_gap).
  double max_gap_s = 0.05;
  std::size_t joint_capacity = 256;   ///< joint states kept (ring buffer; the oldest is overwritten)
  std::size_t wrench_capacity = 256;  ///< wrench samples waiting for a later joint state
  std::size_t output_capacity = 256;  ///< joined samples waiting for Pop
};

/// What happened to every input. Each wrench sample ends up in exactly one of emitted, stale, gap,
/// out_of_order, invalid, overflow, unmatched, or is still pending.
struct SynchronizerCounters {
  std::size_t joints_accepted = 0;
  std::size_t joints_out_of_order = 0;  ///< stamped before the newest joint state (arrived late): dropped
  std::size_t joints_duplicate = 0;     ///< stamped equal to the newest joint state: dropped
  std::size_t joints_invalid = 0;       ///< non-finite or wrong length: dropped
  std::size_t wrenches_received = 0;    ///< every PushWrench call
  std::size_t wrenches_emitted = 0;     ///< joined and queued for Pop
  std::size_t wrenches_stale = 0;       ///< t − offset before the oldest buffered joint state
  std::size_t wrenches_gap = 0;         ///< between two joint states more than max_gap_s apart
  std::size_t wrenches_out_of_order = 0;  ///< stamped at or before the previous wrench sample
  std::size_t wrenches_invalid = 0;     ///< non-finite
  std::size_t wrenches_overflow = 0;    ///< the oldest pending sample, pushed out of a full queue
  std::size_t wrenches_unmatched = 0;   ///< still waiting at Finish() (no joint state after them)
  /// Every wrench sample dropped, for whatever reason.
  std::size_t wrenches_dropped() const noexcept {
    return wrenches_stale + wrenches_gap + wrenches_out_of_order + wrenches_invalid + wrenches_overflow +
           wrenches_unmatched;
  }
};

/// Joins a wrench stream and a joint-state stream. Construction allocates the three ring buffers;
/// every other call is noexcept and allocation-free. Not thread-safe.
///
/// A wrench sample stamped t waits until a joint state stamped at or after t − offset_s has arrived;
/// it is then joined with q interpolated between the two joint states around t − offset_s (cubic
/// Hermite from q and q̇ when the states carry q̇, else linear), q̇ and q̈ linearly, and queued for
/// Pop with the wrench's own stamp t. Samples are emitted in wrench order.
class StreamSynchronizer {
 public:
  /// @throws std::invalid_argument for a joint count outside 1 … kMaxJoints, have_ddq without
  /// have_dq, a non-finite offset, a non-positive max gap or a zero capacity.
  explicit StreamSynchronizer(const SynchronizerOptions& options);

  /// One joint state (q, and q̇ / q̈ when the options say the states carry them; the others are
  /// ignored and may be empty). Returns false when it was dropped (see the counters).
  bool PushJoint(double t, const JointVector& q, const JointVector& dq = JointVector(),
                 const JointVector& ddq = JointVector()) noexcept;
  /// One wrench sample [fx fy fz tx ty tz], in whatever sign convention the sensor uses (passed
  /// through unchanged). Returns false when it was dropped at once.
  bool PushWrench(double t, const Vec6& wrench) noexcept;
  /// Takes the oldest joined sample: t and wrench of the wrench sample, q (and dq, ddq when the
  /// states carry them; else zero vectors of length N); the sensor-frame motion fields are zero.
  /// Returns false when none is ready.
  bool Pop(LogSample& out) noexcept;
  /// End of both streams: the wrench samples still waiting are dropped (wrenches_unmatched).
  void Finish() noexcept;

  std::size_t ready() const noexcept { return out_count_; }        ///< samples Pop would return
  std::size_t pending() const noexcept { return wrench_count_; }   ///< wrench samples waiting
  const SynchronizerCounters& counters() const noexcept { return counters_; }
  const SynchronizerOptions& options() const noexcept { return options_; }

 private:
  struct JointState {
    double t = 0.0;
    JointVector q, dq, ddq;
  };
  struct WrenchSample {
    double t = 0.0;
    Vec6 wrench = Vec6::Zero();
  };
  const JointState& Joint(std::size_t i) const noexcept { return joints_[(joint_head_ + i) % joints_.size()]; }
  void Process() noexcept;
  void Emit(const WrenchSample& w, double tau, const JointState& a, const JointState* b) noexcept;

  SynchronizerOptions options_;
  std::vector<JointState> joints_;
  std::size_t joint_head_ = 0, joint_count_ = 0;
  std::vector<WrenchSample> wrenches_;
  std::size_t wrench_head_ = 0, wrench_count_ = 0;
  std::vector<LogSample> out_;
  std::size_t out_head_ = 0, out_count_ = 0;
  bool have_joint_ = false, have_wrench_ = false;
  double last_joint_t_ = 0.0, last_wrench_t_ = 0.0;
  SynchronizerCounters counters_;
};

// ---------------------------------------------------------------------------------------------
// Joining files.

struct JoinOptions {
  double offset_s = 0.0;        ///< as SynchronizerOptions::offset_s
  double max_gap_s = 0.05;      ///< as SynchronizerOptions::max_gap_s
  int expected_joints = 0;      ///< > 0: the joint file must have this many joints (the robot's)
  bool use_dq = true;           ///< interpolate with the file's dq (Hermite) when it has them
  ColumnMap wrench_columns;     ///< how the wrench file's columns map to t, fx … tz (column_map.hpp)
  ColumnMap joint_columns;      ///< how the joint file's columns map to t, q1 …, dq1 …, ddq1 …
};

/// What a join did.
struct JoinReport {
  int joint_count = 0;
  bool has_dq = false, has_ddq = false;  ///< what the joined samples carry
  std::size_t wrench_rows = 0, joint_rows = 0;
  SynchronizerCounters counters;
};

/// Streams both files through a StreamSynchronizer in time order (each wrench sample pushed after
/// every joint state stamped at or before its t − offset, as a live system would see them with
/// ideal transport), handing every joined sample to `sink` in order. Constant memory.
/// @throws LogFormatError for a bad file; std::invalid_argument for bad options.
JoinReport JoinCsvStreams(const std::string& wrench_path, const std::string& joint_path, const JoinOptions& options,
                          const std::function<void(const LogSample&)>& sink);

/// JoinCsvStreams into a joint-space heft log (LogWriter, `t, fx…tz, q1…qN [, dq…] [, ddq…]`),
/// what `heft estimate --robot` reads. @throws as JoinCsvStreams, std::runtime_error on a write error.
JoinReport JoinCsvToLog(const std::string& wrench_path, const std::string& joint_path, const JoinOptions& options,
                        const std::string& log_path);

// ---------------------------------------------------------------------------------------------
// Offset estimation.

struct OffsetEstimationOptions {
  double max_offset_s = 0.05;   ///< search offsets in [−max, +max]
  int grid_points = 41;         ///< coarse grid over the range (≥ 3)
  double tolerance_s = 1e-5;    ///< golden-section refinement stops at this bracket width
  double max_gap_s = 0.05;
  bool use_dq = true;
  bool bias = false;            ///< fit the six sensor offsets too
  double wrench_sign = 1.0;     ///< −1 for sensors that report the wrench the payload exerts
  /// Low-pass cutoff (Hz) when joint derivatives must be derived (as `heft estimate`'s default).
  double cutoff_hz = 10.0;
  /// The residual is Σ_c rms_c² / channel_sigma_c² over the six channels (dimensionless).
  Vec6 channel_sigma = DefaultChannelSigma();
  ColumnMap wrench_columns;     ///< as JoinOptions
  ColumnMap joint_columns;
};

/// One evaluation of the objective.
struct OffsetResidual {
  double offset_s = 0.0;
  double residual = 0.0;        ///< Σ_c (rms_c / σ_c)²; +inf when no sample could be used
  std::size_t samples = 0;      ///< samples in the fit
};

struct OffsetEstimate {
  double offset_s = 0.0;        ///< the minimiser
  double residual = 0.0;        ///< the objective there
  std::size_t samples = 0;
  double grid_step_s = 0.0;     ///< spacing of the coarse grid
  std::vector<OffsetResidual> grid;        ///< the coarse grid, in offset order
  std::vector<OffsetResidual> refinement;  ///< the golden-section evaluations, in evaluation order
};

/// The least-squares residual of heft's rigid-payload fit of the files joined with `offset_s`.
/// @throws as JoinCsvStreams; std::invalid_argument if the robot's joints do not match the file.
OffsetResidual TimeOffsetResidual(const std::string& wrench_path, const std::string& joint_path,
                                  const RobotModel& robot, double offset_s, const OffsetEstimationOptions& options);

/// Estimates the time offset between the files (as SynchronizerOptions::offset_s) by minimising
/// TimeOffsetResidual: a coarse grid over ±max_offset_s, then golden-section search on the grid
/// cell on each side of the best grid point. Reads both files once per evaluation (about
/// grid_points + 1.44·log2(2·step/tolerance) of them) in constant memory.
/// @throws as TimeOffsetResidual; std::invalid_argument for bad options.
OffsetEstimate EstimateTimeOffset(const std::string& wrench_path, const std::string& joint_path,
                                  const RobotModel& robot, const OffsetEstimationOptions& options = {});

}  // namespace heft
