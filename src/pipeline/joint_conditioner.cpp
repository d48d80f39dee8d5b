#include "heft/pipeline/joint_conditioner.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "heft/model/regressor.hpp"

namespace heft {

namespace {

constexpr int kSlotT = 0;
constexpr int kSlotF = 1;
constexpr int kSlotQ = 7;
constexpr int kSlotDq = 7 + kMaxJoints;

int Length(const JointConditionerOptions& o) {
  const bool filtering = o.filter || !(o.have_dq && o.have_ddq);
  return filtering ? MovingAverageLengthForCutoff(o.cutoff_hz, o.rate_hz) : 1;
}

}  // namespace

JointSampleConditioner::JointSampleConditioner(const Robot& robot, const JointConditionerOptions& options)
    : robot_(robot),
      options_(options),
      n_(robot.dof()),
      filtering_(options.filter || !(options.have_dq && options.have_ddq)),
      filter_(Length(options)),
      clock_(options.gap_factor / options.rate_hz) {
  if (options.wrench_sign != 1.0 && options.wrench_sign != -1.0) {
    throw std::invalid_argument("wrench sign must be +1 or -1, got " + std::to_string(options.wrench_sign));
  }
  if (options.have_ddq && !options.have_dq) {
    throw std::invalid_argument("a joint-space log with ddq1..ddqN needs dq1..dqN too");
  }
  q_.setZero(n_);
  dq_.setZero(n_);
  ddq_.setZero(n_);
  for (FilterVector& w : window_) w.setZero();  // defined contents, so saved states compare equal
}

double JointSampleConditioner::filter_cutoff_hz() const noexcept {
  return filtering_ ? MovingAverageCascadeCutoff(filter_.length(), options_.rate_hz) : options_.rate_hz / 2.0;
}

void JointSampleConditioner::Emit(const FilterVector& prev, const FilterVector& center, const FilterVector& next,
                                  ConditionedSample& out) noexcept {
  q_ = center.segment(kSlotQ, n_);
  const double t0 = prev[kSlotT], t1 = center[kSlotT], t2 = next[kSlotT];
  if (options_.have_dq) {
    dq_ = center.segment(kSlotDq, n_);
    // q̈ from the filtered q̇ (one differentiation instead of two).
    ddq_ = (next.segment(kSlotDq, n_) - prev.segment(kSlotDq, n_)) / (t2 - t0);
  } else {
    const JointVector slope_a = (center.segment(kSlotQ, n_) - prev.segment(kSlotQ, n_)) / (t1 - t0);
    const JointVector slope_b = (next.segment(kSlotQ, n_) - center.segment(kSlotQ, n_)) / (t2 - t1);
    dq_ = (next.segment(kSlotQ, n_) - prev.segment(kSlotQ, n_)) / (t2 - t0);
    ddq_ = 2.0 * (slope_b - slope_a) / (t2 - t0);
  }
  out.t = t1 + clock_.origin();
  out.F = center.segment<6>(kSlotF);
  const SensorKinematics kin = robot_.SensorMotionFromJointState(q_, dq_, ddq_, data_, /*compute_pose=*/false);
  motion_ = kin.motion();
  RigidRegressor(motion_, out.Y);
}

ConditionerStatus JointSampleConditioner::Push(const LogSample& in, ConditionedSample& out) noexcept {
  if (!std::isfinite(in.t) || !in.wrench.allFinite() || in.q.size() != n_ || !in.q.allFinite() ||
      (options_.have_dq && (in.dq.size() != n_ || !in.dq.allFinite())) ||
      (options_.have_ddq && (in.ddq.size() != n_ || !in.ddq.allFinite()))) {
    return ConditionerStatus::kRejected;
  }
  const Vec6 F = options_.wrench_sign * in.wrench;
  if (!filtering_) {
    q_ = in.q;
    dq_ = in.dq;
    ddq_ = in.ddq;
    out.t = in.t;
    out.F = F;
    const SensorKinematics kin = robot_.SensorMotionFromJointState(q_, dq_, ddq_, data_, /*compute_pose=*/false);
    motion_ = kin.motion();
    RigidRegressor(motion_, out.Y);
    return ConditionerStatus::kReady;
  }
  if (clock_.Advance(in.t)) {
    filter_.Reset();
    window_count_ = 0;
    ++restarts_;
  }
  FilterVector x = FilterVector::Zero();
  x[kSlotT] = in.t - clock_.origin();
  x.segment<6>(kSlotF) = F;
  x.segment(kSlotQ, n_) = in.q;
  if (options_.have_dq) x.segment(kSlotDq, n_) = in.dq;
  FilterVector y;
  ++pending_;
  if (!filter_.Push(x, y)) return ConditionerStatus::kPending;
  window_[0] = window_[1];
  window_[1] = window_[2];
  window_[2] = y;
  if (window_count_ < 3) ++window_count_;
  if (window_count_ < 3) return ConditionerStatus::kPending;
  if (!(window_[2][kSlotT] > window_[1][kSlotT] && window_[1][kSlotT] > window_[0][kSlotT])) {
    return ConditionerStatus::kPending;
  }
  --pending_;
  Emit(window_[0], window_[1], window_[2], out);
  return ConditionerStatus::kReady;
}

JointConditionerOptions JointConditionerOptionsFor(double wrench_sign, bool has_dq, bool has_ddq,
                                                   const std::optional<double>& cutoff_hz, double rate_hz,
                                                   const std::string& source) {
  JointConditionerOptions o;
  o.wrench_sign = wrench_sign;
  o.have_dq = has_dq;
  o.have_ddq = has_ddq && o.have_dq;
  o.filter = cutoff_hz.has_value() || !(o.have_dq && o.have_ddq);
  o.cutoff_hz = ConditionerCutoffHz(cutoff_hz, o.filter, rate_hz, source);
  o.rate_hz = rate_hz;
  return o;
}

}  // namespace heft
