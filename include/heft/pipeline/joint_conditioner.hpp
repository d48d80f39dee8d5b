#pragma once
/// @file
/// Joint-space samples (t, q, [q̇, q̈], wrench) → (t, Y, F) for the estimators, through the robot's
/// kinematics: the sensor's ω, α, a and gravity by the outward Newton-Euler pass, then the regressor.
///
/// Missing derivatives are derived as in sample_conditioner.hpp: q (and q̇ when logged) and the wrench
/// pass through the same zero-phase low-pass G; q̇ and q̈ are central differences of the filtered
/// signals (q̈ from the filtered q̇ when q̇ is logged; with everything logged and a filter asked
/// for, q̈ is the derivative of the filtered q̇, which is G(q̈)). The regressor is then built from the filtered
/// joint state. Unlike the sensor-frame case this is not exact — G(Y(q)) ≠ Y(G(q)) because the
/// kinematics are nonlinear in q — but the difference is second order in G's deviation from 1 over
/// the motion's band, which a cutoff well above the motion keeps small (docs/log_format.md).

#include <cstddef>
#include <optional>
#include <string>

#include "heft/core/log_sample.hpp"
#include "heft/pipeline/sample_conditioner.hpp"
#include "heft/robot/robot.hpp"
#include "heft/signal/zero_phase_filter.hpp"

namespace heft {

struct JointConditionerOptions {
  double wrench_sign = 1.0;
  bool filter = false;              ///< low-pass q, q̇ and the wrench (always on when deriving)
  bool have_dq = false;             ///< the log has dq1 … dqN
  bool have_ddq = false;            ///< the log has ddq1 … ddqN (needs have_dq)
  double cutoff_hz = 10.0;
  double rate_hz = 1000.0;
  double gap_factor = 5.0;
};

/// The options for a joint-space log with these columns: q̇ derived when the log has no dq*, q̈ when
/// it has no ddq* or q̇ is derived; the filter on when a cutoff is asked for or anything is derived,
/// its cutoff by ConditionerCutoffHz (sample_conditioner.hpp).
/// @throws std::invalid_argument as ConditionerCutoffHz.
JointConditionerOptions JointConditionerOptionsFor(double wrench_sign, bool has_dq, bool has_ddq,
                                                   const std::optional<double>& cutoff_hz, double rate_hz,
                                                   const std::string& source);

class JointSampleConditioner {
 public:
  /// `robot` must outlive the conditioner. @throws std::invalid_argument for bad options.
  JointSampleConditioner(const Robot& robot, const JointConditionerOptions& options);

  /// Feeds one joint-space sample. Allocation-free.
  ConditionerStatus Push(const LogSample& in, ConditionedSample& out) noexcept;

  bool filtering() const noexcept { return filtering_; }
  int filter_length() const noexcept { return filtering_ ? filter_.length() : 1; }
  double filter_cutoff_hz() const noexcept;
  std::size_t restarts() const noexcept { return restarts_; }
  std::size_t pending() const noexcept { return pending_; }
  bool derives_velocity() const noexcept { return !options_.have_dq; }
  bool derives_acceleration() const noexcept { return !(options_.have_dq && options_.have_ddq); }
  /// The joint state of the last emitted sample (filtered and differentiated as used).
  const JointVector& q() const noexcept { return q_; }
  const JointVector& dq() const noexcept { return dq_; }
  const JointVector& ddq() const noexcept { return ddq_; }
  /// The sensor's motion (specific force, ω, α in S) of the last emitted sample, from the robot's
  /// kinematics at that joint state (what its regressor was built from).
  const SensorMotion& motion() const noexcept { return motion_; }

  /// Saves or restores everything that changes per sample (io/state_archive.hpp); restore into a
  /// conditioner built with the same robot and options. data_ is not saved: every Push overwrites
  /// what it reads of it (Robot::SensorMotionFromJointState's outward pass).
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("JointSampleConditioner");
    filter_.VisitState(ar);
    ar.Value(q_);
    ar.Value(dq_);
    ar.Value(ddq_);
    ar.Expect(q_.size() == n_ && dq_.size() == n_ && ddq_.size() == n_, "JointSampleConditioner: joint vectors of dof size");
    clock_.VisitState(ar);
    ar.Value(window_);
    ar.Value(window_count_);
    ar.Expect(window_count_ >= 0 && window_count_ <= 3, "JointSampleConditioner: window count in [0, 3]");
    ar.Value(restarts_);
    ar.Value(pending_);
  }

 private:
  static constexpr int kDim = 1 + 6 + 2 * kMaxJoints;  // [t − t0; F; q; q̇]
  using FilterVector = Eigen::Matrix<double, kDim, 1>;
  void Emit(const FilterVector& prev, const FilterVector& center, const FilterVector& next,
            ConditionedSample& out) noexcept;

  const Robot& robot_;
  JointConditionerOptions options_;
  int n_;
  bool filtering_;
  MovingAverageCascade<kDim> filter_;
  RobotData data_;
  JointVector q_, dq_, ddq_;
  SensorMotion motion_;
  SegmentClock clock_;
  FilterVector window_[3];
  int window_count_ = 0;
  std::size_t restarts_ = 0;
  std::size_t pending_ = 0;
};

}  // namespace heft
