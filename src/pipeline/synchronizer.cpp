#include "heft/pipeline/synchronizer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/model/regressor.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/robot/robot.hpp"

namespace heft {

// ---------------------------------------------------------------------------------------------
// StreamSynchronizer

StreamSynchronizer::StreamSynchronizer(const SynchronizerOptions& options) : options_(options) {
  if (options.joint_count < 1 || options.joint_count > kMaxJoints) {
    throw std::invalid_argument("synchronizer: joint_count must be 1 to " + std::to_string(kMaxJoints) + ", got " +
                                std::to_string(options.joint_count));
  }
  if (options.have_ddq && !options.have_dq) throw std::invalid_argument("synchronizer: have_ddq needs have_dq");
  if (!std::isfinite(options.offset_s)) throw std::invalid_argument("synchronizer: offset_s must be finite");
  if (!(options.max_gap_s > 0.0)) {
    throw std::invalid_argument("synchronizer: max_gap_s must be positive, got " + std::to_string(options.max_gap_s));
  }
  if (options.joint_capacity < 2 || options.wrench_capacity < 1 || options.output_capacity < 1) {
    throw std::invalid_argument("synchronizer: joint_capacity must be at least 2, the other capacities at least 1");
  }
  const int n = options.joint_count;
  JointState blank;
  blank.q = JointVector::Zero(n);
  blank.dq = JointVector::Zero(n);
  blank.ddq = JointVector::Zero(n);
  joints_.assign(options.joint_capacity, blank);
  wrenches_.assign(options.wrench_capacity, WrenchSample{});
  LogSample out;
  out.q = out.dq = out.ddq = JointVector::Zero(n);
  out_.assign(options.output_capacity, out);
}

bool StreamSynchronizer::PushJoint(double t, const JointVector& q, const JointVector& dq,
                                   const JointVector& ddq) noexcept {
  const int n = options_.joint_count;
  const bool valid = std::isfinite(t) && q.size() == n && q.allFinite() &&
                     (!options_.have_dq || (dq.size() == n && dq.allFinite())) &&
                     (!options_.have_ddq || (ddq.size() == n && ddq.allFinite()));
  if (!valid) {
    ++counters_.joints_invalid;
    return false;
  }
  if (have_joint_ && t <= last_joint_t_) {
    ++(t == last_joint_t_ ? counters_.joints_duplicate : counters_.joints_out_of_order);
    return false;
  }
  const std::size_t cap = joints_.size();
  std::size_t slot;
  if (joint_count_ < cap) {
    slot = (joint_head_ + joint_count_) % cap;
    ++joint_count_;
  } else {  // full: overwrite the oldest
    slot = joint_head_;
    joint_head_ = (joint_head_ + 1) % cap;
  }
  JointState& s = joints_[slot];
  s.t = t;
  s.q = q;
  if (options_.have_dq) s.dq = dq;
  if (options_.have_ddq) s.ddq = ddq;
  have_joint_ = true;
  last_joint_t_ = t;
  ++counters_.joints_accepted;
  Process();
  return true;
}

bool StreamSynchronizer::PushWrench(double t, const Vec6& wrench) noexcept {
  ++counters_.wrenches_received;
  if (!std::isfinite(t) || !wrench.allFinite()) {
    ++counters_.wrenches_invalid;
    return false;
  }
  if (have_wrench_ && t <= last_wrench_t_) {
    ++counters_.wrenches_out_of_order;
    return false;
  }
  have_wrench_ = true;
  last_wrench_t_ = t;
  const std::size_t cap = wrenches_.size();
  if (wrench_count_ == cap) {  // full: the oldest waiting sample gives way
    wrench_head_ = (wrench_head_ + 1) % cap;
    --wrench_count_;
    ++counters_.wrenches_overflow;
  }
  wrenches_[(wrench_head_ + wrench_count_) % cap] = WrenchSample{t, wrench};
  ++wrench_count_;
  Process();
  return true;
}

bool StreamSynchronizer::Pop(LogSample& out) noexcept {
  if (out_count_ == 0) return false;
  const LogSample& s = out_[out_head_];
  out.t = s.t;
  out.wrench = s.wrench;
  out.specific_force_S.setZero();
  out.w_WS_S.setZero();
  out.alpha_WS_S.setZero();
  out.q = s.q;
  out.dq = s.dq;
  out.ddq = s.ddq;
  out_head_ = (out_head_ + 1) % out_.size();
  --out_count_;
  Process();  // a sample may have been waiting for room
  return true;
}

void StreamSynchronizer::Finish() noexcept {
  Process();
  counters_.wrenches_unmatched += wrench_count_;
  wrench_count_ = 0;
}

void StreamSynchronizer::Process() noexcept {
  while (wrench_count_ > 0 && out_count_ < out_.size() && joint_count_ > 0) {
    const WrenchSample& w = wrenches_[wrench_head_];
    const double tau = w.t - options_.offset_s;
    bool consumed = true;
    if (tau < Joint(0).t) {
      ++counters_.wrenches_stale;
    } else if (tau > Joint(joint_count_ - 1).t) {
      consumed = false;  // wait for a later joint state
    } else {
      // The last joint state stamped at or before tau (binary search over the sorted ring).
      std::size_t lo = 0, hi = joint_count_ - 1;
      while (lo < hi) {
        const std::size_t mid = (lo + hi + 1) / 2;
        if (Joint(mid).t <= tau) lo = mid;
        else hi = mid - 1;
      }
      const JointState& a = Joint(lo);
      if (a.t == tau) {
        Emit(w, tau, a, nullptr);
      } else {
        const JointState& b = Joint(lo + 1);
        if (b.t - a.t > options_.max_gap_s) ++counters_.wrenches_gap;
        else Emit(w, tau, a, &b);
      }
    }
    if (!consumed) break;
    wrench_head_ = (wrench_head_ + 1) % wrenches_.size();
    --wrench_count_;
  }
}

void StreamSynchronizer::Emit(const WrenchSample& w, double tau, const JointState& a, const JointState* b) noexcept {
  LogSample& out = out_[(out_head_ + out_count_) % out_.size()];
  ++out_count_;
  ++counters_.wrenches_emitted;
  out.t = w.t;
  out.wrench = w.wrench;
  if (b == nullptr) {
    out.q = a.q;
    out.dq = a.dq;
    out.ddq = a.ddq;
    return;
  }
  const double h = b->t - a.t;
  const double s = (tau - a.t) / h;
  if (options_.have_dq) {
    // Cubic Hermite on [a, b]: exact for a cubic q(t) given its q̇ at both ends.
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    out.q = h00 * a.q + (h10 * h) * a.dq + h01 * b->q + (h11 * h) * b->dq;
    out.dq = (1 - s) * a.dq + s * b->dq;
  } else {
    out.q = (1 - s) * a.q + s * b->q;
  }
  if (options_.have_ddq) out.ddq = (1 - s) * a.ddq + s * b->ddq;
}

// ---------------------------------------------------------------------------------------------
// Joining files

JoinReport JoinCsvStreams(const std::string& wrench_path, const std::string& joint_path, const JoinOptions& options,
                          const std::function<void(const LogSample&)>& sink) {
  WrenchCsvReader wrenches(wrench_path, options.wrench_columns);
  JointCsvReader joints(joint_path, options.expected_joints, options.joint_columns);
  JoinReport report;
  report.joint_count = joints.joint_count();
  report.has_dq = options.use_dq && joints.has_dq();
  report.has_ddq = report.has_dq && joints.has_ddq();
  SynchronizerOptions so;
  so.joint_count = joints.joint_count();
  so.have_dq = report.has_dq;
  so.have_ddq = report.has_ddq;
  so.offset_s = options.offset_s;
  so.max_gap_s = options.max_gap_s;
  StreamSynchronizer sync(so);

  double tj = 0.0, tw = 0.0;
  JointVector q, dq, ddq;
  Vec6 w;
  bool more_joints = joints.Next(tj, q, dq, ddq);
  bool more_wrenches = wrenches.Next(tw, w);
  report.joint_rows += more_joints;
  report.wrench_rows += more_wrenches;
  LogSample sample;
  const auto drain = [&] {
    while (sync.Pop(sample)) sink(sample);
  };
  // Merge by the time on the joint clock: a joint state at tj, a wrench sample at tw − offset.
  while (more_joints || more_wrenches) {
    if (more_joints && (!more_wrenches || tj <= tw - options.offset_s)) {
      sync.PushJoint(tj, q, dq, ddq);
      more_joints = joints.Next(tj, q, dq, ddq);
      report.joint_rows += more_joints;
    } else {
      sync.PushWrench(tw, w);
      more_wrenches = wrenches.Next(tw, w);
      report.wrench_rows += more_wrenches;
    }
    drain();
  }
  sync.Finish();
  drain();
  report.counters = sync.counters();
  return report;
}

JoinReport JoinCsvToLog(const std::string& wrench_path, const std::string& joint_path, const JoinOptions& options,
                        const std::string& log_path) {
  // Read the joint header first to know the columns of the output.
  const JointCsvReader probe(joint_path, options.expected_joints, options.joint_columns);
  LogWriterOptions wo;
  wo.joint_count = probe.joint_count();
  wo.joint_velocities = options.use_dq && probe.has_dq();
  wo.joint_accelerations = wo.joint_velocities && probe.has_ddq();
  wo.inputs = {wrench_path, joint_path};
  LogWriter writer(log_path, wo);
  const JoinReport report = JoinCsvStreams(wrench_path, joint_path, options, [&](const LogSample& s) {
    writer.WriteJoint(s.t, s.wrench, s.q, s.dq, s.ddq);
  });
  writer.Close();
  return report;
}

// ---------------------------------------------------------------------------------------------
// Offset estimation

namespace {

/// Median sample rate of the first rows of the wrench file (Hz), 1000 if it cannot tell.
double WrenchRate(const std::string& wrench_path, const ColumnMap& columns) {
  WrenchCsvReader reader(wrench_path, columns);
  std::vector<double> dt;
  double t = 0.0, last = 0.0;
  Vec6 w;
  bool first = true;
  while (dt.size() < 2000 && reader.Next(t, w)) {
    if (!first && t > last) dt.push_back(t - last);
    first = false;
    last = t;
  }
  if (dt.empty()) return 1000.0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return 1.0 / dt[dt.size() / 2];
}

template <int N>
OffsetResidual Residual(const std::string& wrench_path, const std::string& joint_path, const Robot& robot,
                        double offset_s, const OffsetEstimationOptions& options, double rate_hz) {
  JoinOptions jo;
  jo.offset_s = offset_s;
  jo.max_gap_s = options.max_gap_s;
  jo.expected_joints = robot.model().dof();
  jo.use_dq = options.use_dq;
  jo.wrench_columns = options.wrench_columns;
  jo.joint_columns = options.joint_columns;
  const JointCsvReader probe(joint_path, jo.expected_joints, jo.joint_columns);
  JointConditionerOptions co;
  co.wrench_sign = options.wrench_sign;
  co.have_dq = options.use_dq && probe.has_dq();
  co.have_ddq = co.have_dq && probe.has_ddq();
  co.filter = !(co.have_dq && co.have_ddq);
  co.rate_hz = rate_hz;
  co.cutoff_hz = std::min(options.cutoff_hz, 0.2 * rate_hz);
  JointSampleConditioner conditioner(robot, co);
  BatchLeastSquaresOptions bo;
  bo.channel_sigma = options.channel_sigma;
  BatchLeastSquares<N> estimator(bo);
  ConditionedSample c;
  RegressorMatrix<N> Y = RegressorMatrix<N>::Zero();
  JoinCsvStreams(wrench_path, joint_path, jo, [&](const LogSample& s) {
    if (conditioner.Push(s, c) != ConditionerStatus::kReady) return;
    Y.template leftCols<kNumInertialParams>() = c.Y;
    if constexpr (N == kNumBiasedParams) Y.template rightCols<6>().setIdentity();
    (void)estimator.Update(Y, c.F);
  });
  OffsetResidual r;
  r.offset_s = offset_s;
  r.samples = estimator.samples_used();
  r.residual = std::numeric_limits<double>::infinity();
  if (r.samples > static_cast<std::size_t>(N)) {
    const BatchSolution<N> solution = estimator.Solve();
    if (solution.solved) {
      r.residual = 0.0;
      for (int i = 0; i < 6; ++i) {
        const double z = solution.residual_rms[i] / options.channel_sigma[i];
        r.residual += z * z;
      }
    }
  }
  return r;
}

OffsetResidual ResidualAt(const std::string& wrench_path, const std::string& joint_path, const Robot& robot,
                          double offset_s, const OffsetEstimationOptions& options, double rate_hz) {
  return options.bias ? Residual<kNumBiasedParams>(wrench_path, joint_path, robot, offset_s, options, rate_hz)
                      : Residual<kNumInertialParams>(wrench_path, joint_path, robot, offset_s, options, rate_hz);
}

void Validate(const OffsetEstimationOptions& o) {
  if (!(o.max_offset_s > 0.0) || !std::isfinite(o.max_offset_s)) {
    throw std::invalid_argument("offset estimation: max_offset_s must be positive, got " + std::to_string(o.max_offset_s));
  }
  if (o.grid_points < 3) throw std::invalid_argument("offset estimation: grid_points must be at least 3");
  if (!(o.tolerance_s > 0.0)) throw std::invalid_argument("offset estimation: tolerance_s must be positive");
  if (o.wrench_sign != 1.0 && o.wrench_sign != -1.0) {
    throw std::invalid_argument("offset estimation: wrench_sign must be +1 or -1");
  }
  if (!(o.channel_sigma.array() > 0.0).all()) {
    throw std::invalid_argument("offset estimation: channel_sigma must be positive");
  }
}

}  // namespace

OffsetResidual TimeOffsetResidual(const std::string& wrench_path, const std::string& joint_path,
                                  const RobotModel& robot, double offset_s, const OffsetEstimationOptions& options) {
  Validate(options);
  const Robot compiled(robot);
  return ResidualAt(wrench_path, joint_path, compiled, offset_s, options, WrenchRate(wrench_path, options.wrench_columns));
}

OffsetEstimate EstimateTimeOffset(const std::string& wrench_path, const std::string& joint_path,
                                  const RobotModel& robot, const OffsetEstimationOptions& options) {
  Validate(options);
  const Robot compiled(robot);
  const double rate = WrenchRate(wrench_path, options.wrench_columns);
  const auto f = [&](double offset) { return ResidualAt(wrench_path, joint_path, compiled, offset, options, rate); };

  OffsetEstimate e;
  const int n = options.grid_points;
  e.grid_step_s = 2.0 * options.max_offset_s / (n - 1);
  int best = 0;
  for (int i = 0; i < n; ++i) {
    e.grid.push_back(f(-options.max_offset_s + i * e.grid_step_s));
    if (e.grid[i].residual < e.grid[best].residual) best = i;
  }
  if (!std::isfinite(e.grid[best].residual)) {
    throw std::runtime_error(wrench_path + ", " + joint_path + ": no offset in ±" + std::to_string(options.max_offset_s) +
                             " s gave a usable fit (do the files overlap in time?)");
  }
  // Golden-section search on [best − step, best + step] (clipped to the range).
  double a = e.grid[std::max(best - 1, 0)].offset_s;
  double b = e.grid[std::min(best + 1, n - 1)].offset_s;
  const double inv_phi = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = b - inv_phi * (b - a), x2 = a + inv_phi * (b - a);
  OffsetResidual f1 = f(x1), f2 = f(x2);
  e.refinement.push_back(f1);
  e.refinement.push_back(f2);
  while (b - a > options.tolerance_s) {
    if (f1.residual <= f2.residual) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - inv_phi * (b - a);
      f1 = f(x1);
      e.refinement.push_back(f1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + inv_phi * (b - a);
      f2 = f(x2);
      e.refinement.push_back(f2);
    }
  }
  // The best point evaluated anywhere.
  OffsetResidual bestr = e.grid[best];
  for (const OffsetResidual& r : e.refinement) {
    if (r.residual < bestr.residual) bestr = r;
  }
  e.offset_s = bestr.offset_s;
  e.residual = bestr.residual;
  e.samples = bestr.samples;
  return e;
}

}  // namespace heft
