#include "heft/sim/trajectory.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "heft/core/number_text.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/output_file.hpp"

namespace heft {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();


/// Usage of the position range by q: |q − mid| / half-range for a finite range; with one side
/// unbounded, 0 inside and 1 + the distance beyond the finite limit outside; 0 with no limits.
double PositionUsage(const JointLimits& l, double q) noexcept {
  const bool lo = std::isfinite(l.q_min), hi = std::isfinite(l.q_max);
  if (lo && hi) {
    const double mid = 0.5 * (l.q_min + l.q_max), half = 0.5 * (l.q_max - l.q_min);
    const double d = std::abs(q - mid);
    if (half > 0.0) return d / half;
    return d > 0.0 ? kInf : 0.0;
  }
  if (lo && q < l.q_min) return 1.0 + (l.q_min - q);
  if (hi && q > l.q_max) return 1.0 + (q - l.q_max);
  return 0.0;
}

double RateUsage(double limit, double value) noexcept { return std::isfinite(limit) ? std::abs(value) / limit : 0.0; }

/// An orthonormal basis (H × (H−1)) of the vectors orthogonal to c, from the Householder reflection
/// that maps c onto a multiple of e_0: its columns 1..H−1.
Eigen::MatrixXd OrthogonalComplement(const Eigen::VectorXd& c) {
  const int h = static_cast<int>(c.size());
  Eigen::VectorXd v = c;
  v[0] += (c[0] >= 0.0 ? 1.0 : -1.0) * c.norm();
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(h, h) - 2.0 * v * v.transpose() / v.squaredNorm();
  return P.rightCols(h - 1);
}

/// Quintic smoothstep s(x) = 10x³ − 15x⁴ + 6x⁵ and its first two derivatives in x, for x in [0, 1].
void Smoothstep(double x, double& s, double& ds, double& dds) noexcept {
  const double x2 = x * x;
  s = x2 * x * (10.0 + x * (-15.0 + 6.0 * x));
  ds = 30.0 * x2 * (1.0 - x) * (1.0 - x);
  dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x);
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------------
// Limits

LimitUsage EvaluateLimits(const Trajectory& trajectory, const RobotModel& robot, double dt) {
  const int n = trajectory.dof();
  if (n != robot.dof()) {
    throw std::invalid_argument("EvaluateLimits: trajectory has " + std::to_string(n) + " joints, robot '" +
                                robot.name + "' has " + std::to_string(robot.dof()));
  }
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("EvaluateLimits: dt must be > 0, got " + ShortText(dt));
  LimitUsage u;
  u.position = JointVector::Zero(n);
  u.velocity = JointVector::Zero(n);
  u.acceleration = JointVector::Zero(n);
  JointVector q, dq, ddq;
  const double T = trajectory.duration();
  const auto steps = static_cast<long long>(std::floor(T / dt));
  for (long long i = 0; i <= steps + 1; ++i) {
    const double t = i <= steps ? static_cast<double>(i) * dt : T;
    trajectory.Evaluate(t, q, dq, ddq);
    for (int j = 0; j < n; ++j) {
      const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      u.position[j] = std::max(u.position[j], PositionUsage(l, q[j]));
      u.velocity[j] = std::max(u.velocity[j], RateUsage(l.dq_max, dq[j]));
      u.acceleration[j] = std::max(u.acceleration[j], RateUsage(l.ddq_max, ddq[j]));
    }
  }
  u.worst = std::max({u.position.maxCoeff(), u.velocity.maxCoeff(), u.acceleration.maxCoeff()});
  return u;
}

// ---------------------------------------------------------------------------------------------------------------------
// FourierTrajectory

void FourierSpec::Validate() const {
  if (dof < 1 || dof > kMaxJoints) {
    throw std::invalid_argument("FourierSpec: field 'dof': must be in [1, " + std::to_string(kMaxJoints) + "], got " +
                                std::to_string(dof));
  }
  if (harmonics < 2 || harmonics > 50) {
    throw std::invalid_argument(
        "FourierSpec: field 'harmonics': must be in [2, 50] (one harmonic cannot rest at both ends and move), got " +
        std::to_string(harmonics));
  }
  if (!(period > 0.0) || !std::isfinite(period)) {
    throw std::invalid_argument("FourierSpec: field 'period': must be finite and > 0, got " + ShortText(period));
  }
  if (periods < 1) throw std::invalid_argument("FourierSpec: field 'periods': must be >= 1, got " + std::to_string(periods));
}

FourierTrajectory::FourierTrajectory(const FourierSpec& spec, const Eigen::VectorXd& parameters) : spec_(spec) {
  spec_.Validate();
  const int h = spec_.harmonics;
  Eigen::VectorXd ones = Eigen::VectorXd::Ones(h), ks(h);
  for (int k = 0; k < h; ++k) ks[k] = k + 1.0;
  basis_a_ = OrthogonalComplement(ones);
  basis_b_ = OrthogonalComplement(ks);
  a_ = Eigen::MatrixXd::Zero(spec_.dof, h);
  b_ = Eigen::MatrixXd::Zero(spec_.dof, h);
  q0_ = JointVector::Zero(spec_.dof);
  SetParameters(parameters.data(), static_cast<int>(parameters.size()));
}

FourierTrajectory FourierTrajectory::Random(const FourierSpec& spec, const JointVector& q0, std::uint64_t seed) {
  spec.Validate();
  if (q0.size() != spec.dof) {
    throw std::invalid_argument("FourierTrajectory::Random: q0 has " + std::to_string(q0.size()) + " entries, dof is " +
                                std::to_string(spec.dof));
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd p(ParameterCount(spec.dof, spec.harmonics));
  p.head(spec.dof) = q0;
  for (Eigen::Index i = spec.dof; i < p.size(); ++i) p[i] = normal(rng);
  return FourierTrajectory(spec, p);
}

void FourierTrajectory::SetParameters(const double* parameters, int size) {
  const int n = spec_.dof, h = spec_.harmonics;
  if (size != ParameterCount(n, h)) {
    throw std::invalid_argument("FourierTrajectory: parameter vector has " + std::to_string(size) +
                                " entries, need dof*(2H-1) = " + std::to_string(ParameterCount(n, h)));
  }
  for (int i = 0; i < size; ++i) {
    if (!std::isfinite(parameters[i])) {
      throw std::invalid_argument("FourierTrajectory: parameter " + std::to_string(i) + " is not finite");
    }
  }
  for (int j = 0; j < n; ++j) q0_[j] = parameters[j];
  const double* z = parameters + n;
  for (int j = 0; j < n; ++j, z += 2 * (h - 1)) {
    for (int k = 0; k < h; ++k) {
      double sa = 0.0, sb = 0.0;
      for (int c = 0; c < h - 1; ++c) {
        sa += basis_a_(k, c) * z[c];
        sb += basis_b_(k, c) * z[h - 1 + c];
      }
      a_(j, k) = sa;
      b_(j, k) = sb;
    }
  }
}

Eigen::VectorXd FourierTrajectory::parameters() const {
  const int n = spec_.dof, h = spec_.harmonics;
  Eigen::VectorXd p(ParameterCount(n, h));
  p.head(n) = q0_;
  for (int j = 0; j < n; ++j) {
    const Eigen::Index off = n + static_cast<Eigen::Index>(j) * 2 * (h - 1);
    p.segment(off, h - 1) = basis_a_.transpose() * a_.row(j).transpose();
    p.segment(off + h - 1, h - 1) = basis_b_.transpose() * b_.row(j).transpose();
  }
  return p;
}

void FourierTrajectory::ScaleAmplitude(double factor) noexcept {
  a_ *= factor;
  b_ *= factor;
}

void FourierTrajectory::ScaleJointAmplitude(int joint, double factor) noexcept {
  a_.row(joint) *= factor;
  b_.row(joint) *= factor;
}

void FourierTrajectory::Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const {
  const int n = spec_.dof, h = spec_.harmonics;
  const double w = 2.0 * std::numbers::pi / spec_.period;
  // Periodic: reduce t to one period for accuracy over long trajectories; clamp outside [0, end].
  double tc = std::clamp(t, 0.0, duration());
  tc = std::fmod(tc, spec_.period);
  const double s1 = std::sin(w * tc), c1 = std::cos(w * tc);
  q.resize(n);
  dq.resize(n);
  ddq.resize(n);
  for (int j = 0; j < n; ++j) {
    q[j] = q0_[j];
    dq[j] = 0.0;
    ddq[j] = 0.0;
  }
  double sk = s1, ck = c1;  // sin(kθ), cos(kθ) by the angle-addition recurrence
  for (int k = 1; k <= h; ++k) {
    const double kw = k * w;
    for (int j = 0; j < n; ++j) {
      const double a = a_(j, k - 1), b = b_(j, k - 1);
      q[j] += (a * sk - b * ck) / kw;
      dq[j] += a * ck + b * sk;
      ddq[j] += kw * (b * ck - a * sk);
    }
    const double sn = sk * c1 + ck * s1, cn = ck * c1 - sk * s1;
    sk = sn;
    ck = cn;
  }
}

namespace {

void CheckScalable(const FourierTrajectory& trajectory, const RobotModel& robot, double target, const char* who) {
  if (!(target > 0.0) || !std::isfinite(target)) throw std::invalid_argument(std::string(who) + ": target must be > 0");
  if (trajectory.dof() != robot.dof()) {
    throw std::invalid_argument(std::string(who) + ": trajectory has " + std::to_string(trajectory.dof()) +
                                " joints, robot has " + std::to_string(robot.dof()));
  }
  for (int j = 0; j < trajectory.dof(); ++j) {
    const double u0 = PositionUsage(robot.links[static_cast<std::size_t>(j)].limits, trajectory.q0()[j]);
    if (u0 >= target) {
      throw std::invalid_argument(std::string(who) + ": joint " + std::to_string(j + 1) +
                                  ": the centre q0 = " + ShortText(trajectory.q0()[j]) + " alone uses " +
                                  ShortText(u0) + " of the position range, more than the target " + ShortText(target));
    }
  }
}

/// The largest s ≥ 0 with usage(s) ≤ target, for usage nondecreasing in s with usage(0) < target:
/// rate usage is linear in s (so `rate_at_one` / target bounds s), position usage convex.
template <typename Usage>
double LargestScale(const Usage& usage, double rate_at_one, double target) {
  double hi = rate_at_one > 0.0 ? target / rate_at_one : 1.0;
  if (!(rate_at_one > 0.0)) {
    for (int it = 0; it < 200 && usage(hi) < target; ++it) hi *= 2.0;
  }
  if (usage(hi) <= target) return hi;
  double lo = 0.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (usage(mid) <= target ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

double ScaleToLimits(FourierTrajectory& trajectory, const RobotModel& robot, double target, double dt) {
  CheckScalable(trajectory, robot, target, "ScaleToLimits");
  const FourierTrajectory unit = trajectory;
  const LimitUsage u1 = EvaluateLimits(unit, robot, dt);
  if (!(u1.worst > 0.0)) {
    throw std::invalid_argument("ScaleToLimits: no limit bounds the motion (no finite limits, or no motion)");
  }
  const auto usage = [&](double s) {
    FourierTrajectory scaled = unit;
    scaled.ScaleAmplitude(s);
    return EvaluateLimits(scaled, robot, dt).worst;
  };
  const double s = LargestScale(usage, std::max(u1.velocity.maxCoeff(), u1.acceleration.maxCoeff()), target);
  trajectory.ScaleAmplitude(s);
  return s;
}

JointVector ScaleJointsToLimits(FourierTrajectory& trajectory, const RobotModel& robot, double target, double dt) {
  CheckScalable(trajectory, robot, target, "ScaleJointsToLimits");
  const FourierTrajectory unit = trajectory;
  const LimitUsage u1 = EvaluateLimits(unit, robot, dt);
  JointVector factors = JointVector::Zero(trajectory.dof());
  for (int j = 0; j < trajectory.dof(); ++j) {
    if (!(std::max({u1.position[j], u1.velocity[j], u1.acceleration[j]}) > 0.0)) {
      throw std::invalid_argument("ScaleJointsToLimits: joint " + std::to_string(j + 1) +
                                  ": no limit bounds its motion (no finite limits, or no motion)");
    }
    // Joints are independent: scale joint j alone and read its own usage.
    const auto usage = [&](double s) {
      FourierTrajectory scaled = unit;
      scaled.ScaleJointAmplitude(j, s);
      const LimitUsage u = EvaluateLimits(scaled, robot, dt);
      return std::max({u.position[j], u.velocity[j], u.acceleration[j]});
    };
    factors[j] = LargestScale(usage, std::max(u1.velocity[j], u1.acceleration[j]), target);
  }
  for (int j = 0; j < trajectory.dof(); ++j) trajectory.ScaleJointAmplitude(j, factors[j]);
  return factors;
}

// ---------------------------------------------------------------------------------------------------------------------
// SineTrajectory

SineTrajectory::SineTrajectory(const JointVector& q0, int joint, double amplitude, double frequency_hz, double duration,
                               double fade)
    : q0_(q0), joint_(joint), amplitude_(amplitude), omega_(2.0 * std::numbers::pi * frequency_hz),
      duration_(duration), fade_(fade) {
  if (q0.size() < 1 || !q0.allFinite()) throw std::invalid_argument("SineTrajectory: q0 must be non-empty and finite");
  if (joint < 0 || joint >= q0.size()) {
    throw std::invalid_argument("SineTrajectory: joint " + std::to_string(joint) + " is outside [0, " +
                                std::to_string(q0.size()) + ")");
  }
  if (!(amplitude >= 0.0) || !std::isfinite(amplitude)) {
    throw std::invalid_argument("SineTrajectory: amplitude must be finite and >= 0, got " + ShortText(amplitude));
  }
  if (!(frequency_hz > 0.0) || !std::isfinite(frequency_hz)) {
    throw std::invalid_argument("SineTrajectory: frequency must be finite and > 0, got " + ShortText(frequency_hz));
  }
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("SineTrajectory: duration must be finite and > 0, got " + ShortText(duration));
  }
  if (!(fade > 0.0) || fade > 0.5 * duration) {
    throw std::invalid_argument("SineTrajectory: fade must be in (0, duration/2], got " + ShortText(fade));
  }
}

void SineTrajectory::Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const {
  const int n = dof();
  q = q0_;
  dq.setZero(n);
  ddq.setZero(n);
  const double tc = std::clamp(t, 0.0, duration_);
  // Envelope e(t) and its derivatives.
  double e = 1.0, de = 0.0, dde = 0.0;
  if (tc < fade_) {
    Smoothstep(tc / fade_, e, de, dde);
    de /= fade_;
    dde /= fade_ * fade_;
  } else if (tc > duration_ - fade_) {
    Smoothstep((duration_ - tc) / fade_, e, de, dde);
    de = -de / fade_;
    dde /= fade_ * fade_;
  }
  const double s = std::sin(omega_ * tc), c = std::cos(omega_ * tc);
  const double A = amplitude_, w = omega_;
  q[joint_] += A * e * s;
  dq[joint_] = A * (de * s + e * w * c);
  ddq[joint_] = A * (dde * s + 2.0 * de * w * c - e * w * w * s);
}

// ---------------------------------------------------------------------------------------------------------------------
// StopAndGoTrajectory

namespace {
constexpr double kQuinticPeakVelocity = 1.875;                // max |ṡ| of the quintic smoothstep, at τ = 1/2
const double kQuinticPeakAcceleration = 10.0 / std::sqrt(3.0);  // max |s̈|, at τ = (3 ∓ √3)/6
}  // namespace

StopAndGoTrajectory::StopAndGoTrajectory(const RobotModel& robot, std::vector<JointVector> waypoints,
                                         const StopAndGoOptions& options)
    : dof_(robot.dof()), options_(options), waypoints_(std::move(waypoints)) {
  const auto fraction_ok = [](double f) { return f > 0.0 && f <= 1.0; };
  if (!fraction_ok(options.velocity_fraction)) throw std::invalid_argument("StopAndGoOptions: velocity_fraction must be in (0, 1]");
  if (!fraction_ok(options.acceleration_fraction)) {
    throw std::invalid_argument("StopAndGoOptions: acceleration_fraction must be in (0, 1]");
  }
  if (!(options.dwell >= 0.0) || !std::isfinite(options.dwell)) throw std::invalid_argument("StopAndGoOptions: dwell must be >= 0");
  if (!(options.min_move_time > 0.0) || !std::isfinite(options.min_move_time)) {
    throw std::invalid_argument("StopAndGoOptions: min_move_time must be > 0");
  }
  if (waypoints_.size() < 2) throw std::invalid_argument("StopAndGoTrajectory: need at least 2 waypoints");
  for (std::size_t i = 0; i < waypoints_.size(); ++i) {
    const JointVector& w = waypoints_[i];
    if (w.size() != dof_) {
      throw std::invalid_argument("StopAndGoTrajectory: waypoint " + std::to_string(i) + " has " +
                                  std::to_string(w.size()) + " joints, robot has " + std::to_string(dof_));
    }
    for (int j = 0; j < dof_; ++j) {
      const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      if (!std::isfinite(w[j])) {
        throw std::invalid_argument("StopAndGoTrajectory: waypoint " + std::to_string(i) + ", joint " +
                                    std::to_string(j + 1) + ": not finite");
      }
      if (w[j] < l.q_min || w[j] > l.q_max) {
        throw std::invalid_argument("StopAndGoTrajectory: waypoint " + std::to_string(i) + ", joint " +
                                    std::to_string(j + 1) + ": " + ShortText(w[j]) + " is outside [" +
                                    ShortText(l.q_min) + ", " + ShortText(l.q_max) + "]");
      }
    }
  }
  double t = options_.dwell;
  for (std::size_t i = 0; i + 1 < waypoints_.size(); ++i) {
    double T = options_.min_move_time;
    for (int j = 0; j < dof_; ++j) {
      const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      const double d = std::abs(waypoints_[i + 1][j] - waypoints_[i][j]);
      if (std::isfinite(l.dq_max)) T = std::max(T, kQuinticPeakVelocity * d / (options_.velocity_fraction * l.dq_max));
      if (std::isfinite(l.ddq_max)) {
        T = std::max(T, std::sqrt(kQuinticPeakAcceleration * d / (options_.acceleration_fraction * l.ddq_max)));
      }
    }
    start_.push_back(t);
    move_time_.push_back(T);
    t += T + options_.dwell;
  }
  start_.push_back(t - options_.dwell);  // the final dwell starts here
}

StopAndGoTrajectory StopAndGoTrajectory::Random(const RobotModel& robot, int count, std::uint64_t seed,
                                                const StopAndGoOptions& options, double range_fraction) {
  if (count < 2) throw std::invalid_argument("StopAndGoTrajectory::Random: need at least 2 waypoints");
  if (!(range_fraction > 0.0 && range_fraction <= 1.0)) {
    throw std::invalid_argument("StopAndGoTrajectory::Random: range_fraction must be in (0, 1]");
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<JointVector> w(static_cast<std::size_t>(count), JointVector::Zero(robot.dof()));
  for (auto& p : w) {
    for (int j = 0; j < robot.dof(); ++j) {
      const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      double mid = 0.0, half = std::numbers::pi;
      if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) {
        mid = 0.5 * (l.q_min + l.q_max);
        half = 0.5 * (l.q_max - l.q_min);
      } else if (std::isfinite(l.q_min)) {
        mid = l.q_min + std::numbers::pi;
      } else if (std::isfinite(l.q_max)) {
        mid = l.q_max - std::numbers::pi;
      }
      p[j] = mid + range_fraction * half * unit(rng);
    }
  }
  return StopAndGoTrajectory(robot, std::move(w), options);
}

void StopAndGoTrajectory::Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const {
  dq.setZero(dof_);
  ddq.setZero(dof_);
  // The last move starting at or before t.
  const auto moves = static_cast<std::ptrdiff_t>(move_time_.size());
  const auto it = std::upper_bound(start_.begin(), start_.begin() + moves, t);
  if (it == start_.begin()) {
    q = waypoints_.front();
    return;
  }
  const auto i = static_cast<std::size_t>(it - start_.begin() - 1);
  const double T = move_time_[i], tau = (t - start_[i]) / T;
  if (tau >= 1.0) {
    q = waypoints_[i + 1];
    return;
  }
  double s, ds, dds;
  Smoothstep(tau, s, ds, dds);
  q.resize(dof_);
  for (int j = 0; j < dof_; ++j) {
    const double d = waypoints_[i + 1][j] - waypoints_[i][j];
    q[j] = waypoints_[i][j] + d * s;
    dq[j] = d * ds / T;
    ddq[j] = d * dds / (T * T);
  }
}

// ---------------------------------------------------------------------------------------------------------------------
// FileTrajectory

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> f;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    f.push_back(Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return f;
}

}  // namespace

FileTrajectory::FileTrajectory(const std::string& path, int expected_dof) {
  LineReader in(path);
  TextLine line;
  std::size_t line_no = 0;
  bool have_header = false;
  std::vector<std::string> names;
  std::vector<double> times, values;
  const auto error = [&](std::size_t column, const std::string& field, const std::string& what) {
    std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (!field.empty()) where += "field '" + field + "' (column " + std::to_string(column) + "): ";
    return LogFormatError(path, line_no, column, field, where + what);
  };
  while (in.Next(line)) {
    line_no = line.number;
    std::string_view view = line.text;
    if (line_no == 1 && view.substr(0, 3) == "\xEF\xBB\xBF") view.remove_prefix(3);
    const std::string_view trimmed = Trim(view);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    if (const std::size_t bad = FirstInvalidUtf8(trimmed); bad != std::string_view::npos) {
      throw error(0, "", "bytes that are not UTF-8 text ('" + PrintableText(trimmed.substr(bad), 16) + "' at byte " +
                             std::to_string(bad + 1) + "): a trajectory file is UTF-8 (or ASCII) text");
    }
    if (!line.terminated) {
      throw error(0, "", "the last line does not end in a newline: a row cut off can end in a cut-short number that "
                         "still parses; if the row is complete, end the file with a newline");
    }
    const std::vector<std::string_view> fields = SplitFields(trimmed);
    if (!have_header) {
      have_header = true;
      if (fields.size() < 2) throw error(0, "", "header must be t,q1,...,qN with at least one joint, got '" + PrintableText(trimmed) + "'");
      for (std::size_t i = 0; i < fields.size(); ++i) {
        std::string want = "t";
        if (i > 0) want = std::string("q").append(std::to_string(i));
        if (fields[i] != want) {
          throw error(i + 1, want, "header must be t,q1,...,qN in this order, got '" + PrintableText(fields[i]) + "'");
        }
        names.push_back(want);
      }
      dof_ = static_cast<int>(fields.size()) - 1;
      if (dof_ > kMaxJoints) throw error(0, "", "header has " + std::to_string(dof_) + " joints, at most " + std::to_string(kMaxJoints));
      if (expected_dof > 0 && dof_ != expected_dof) {
        throw error(0, "", "header has " + std::to_string(dof_) + " joints, the robot has " + std::to_string(expected_dof));
      }
      continue;
    }
    if (fields.size() != names.size()) {
      // Name the first missing field, or the last one when there are too many.
      const std::size_t idx = std::min(fields.size(), names.size() - 1);
      throw error(idx + 1, names[idx],
                  "row has " + std::to_string(fields.size()) + " fields, header has " + std::to_string(names.size()));
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view f = fields[i];
      double v = 0.0;
      const char* b = f.data();
      const char* e = f.data() + f.size();
      if (!f.empty() && *b == '+') ++b;
      const auto r = std::from_chars(b, e, v);
      if (f.empty() || r.ec == std::errc::invalid_argument || r.ptr != e) {
        throw error(i + 1, names[i], "not a number: '" + PrintableText(f) + "'");
      }
      if (r.ec == std::errc::result_out_of_range || !std::isfinite(v)) {
        throw error(i + 1, names[i], "non-finite value: '" + std::string(f) + "'");
      }
      if (i == 0) {
        if (!times.empty() && !(v > times.back())) {
          throw error(1, "t", "time " + std::string(f) + " is not after the previous time " + ShortText(times.back()));
        }
        times.push_back(v);
      } else {
        values.push_back(v);
      }
    }
  }
  if (!have_header) throw LogFormatError(path, 0, 0, "", path + ": empty file: no header line");
  if (times.size() < 2) throw LogFormatError(path, 0, 0, "", path + ": need at least two rows, got " + std::to_string(times.size()));

  const auto rows = static_cast<Eigen::Index>(times.size());
  t0_ = times.front();
  t_.resize(times.size());
  for (std::size_t i = 0; i < times.size(); ++i) t_[i] = times[i] - t0_;
  y_ = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), rows, dof_);
  m_ = Eigen::MatrixXd::Zero(rows, dof_);
  if (rows == 2) return;  // a straight line: zero second derivatives
  // Second derivatives M of the spline. Interior rows i = 1..n−2:
  //   h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (Δ_i − Δ_{i−1}),  Δ_i = (y_{i+1} − y_i)/h_i.
  // Not-a-knot (rows ≥ 4): M_0 = ((h0 + h1) M_1 − h0 M_2)/h1 and the mirror at the right end are
  // substituted into the first and last interior rows; natural (3 rows): M_0 = M_2 = 0.
  const Eigen::Index n = rows, ni = n - 2;
  std::vector<double> h(static_cast<std::size_t>(n - 1));
  for (Eigen::Index i = 0; i + 1 < n; ++i) h[static_cast<std::size_t>(i)] = t_[static_cast<std::size_t>(i + 1)] - t_[static_cast<std::size_t>(i)];
  const auto H = [&](Eigen::Index i) { return h[static_cast<std::size_t>(i)]; };
  std::vector<double> lower(static_cast<std::size_t>(ni)), diag(static_cast<std::size_t>(ni)), upper(static_cast<std::size_t>(ni));
  for (Eigen::Index r = 0; r < ni; ++r) {
    const Eigen::Index i = r + 1;
    lower[static_cast<std::size_t>(r)] = H(i - 1);
    diag[static_cast<std::size_t>(r)] = 2.0 * (H(i - 1) + H(i));
    upper[static_cast<std::size_t>(r)] = H(i);
  }
  const bool not_a_knot = n >= 4;
  if (not_a_knot) {
    const double h0 = H(0), h1 = H(1);
    diag[0] += h0 * (h0 + h1) / h1;
    upper[0] -= h0 * h0 / h1;
    const double ha = H(n - 2), hb = H(n - 3);  // last and second-to-last intervals
    diag[static_cast<std::size_t>(ni - 1)] += ha * (ha + hb) / hb;
    lower[static_cast<std::size_t>(ni - 1)] -= ha * ha / hb;
  }
  Eigen::MatrixXd rhs(ni, dof_);
  for (Eigen::Index r = 0; r < ni; ++r) {
    const Eigen::Index i = r + 1;
    rhs.row(r) = 6.0 * ((y_.row(i + 1) - y_.row(i)) / H(i) - (y_.row(i) - y_.row(i - 1)) / H(i - 1));
  }
  // Thomas algorithm (the system is diagonally dominant for natural ends; not-a-knot keeps it solvable).
  for (Eigen::Index r = 1; r < ni; ++r) {
    const double f = lower[static_cast<std::size_t>(r)] / diag[static_cast<std::size_t>(r - 1)];
    diag[static_cast<std::size_t>(r)] -= f * upper[static_cast<std::size_t>(r - 1)];
    rhs.row(r) -= f * rhs.row(r - 1);
  }
  Eigen::MatrixXd x(ni, dof_);
  x.row(ni - 1) = rhs.row(ni - 1) / diag[static_cast<std::size_t>(ni - 1)];
  for (Eigen::Index r = ni - 2; r >= 0; --r) {
    x.row(r) = (rhs.row(r) - upper[static_cast<std::size_t>(r)] * x.row(r + 1)) / diag[static_cast<std::size_t>(r)];
  }
  m_.middleRows(1, ni) = x;
  if (not_a_knot) {
    const double h0 = H(0), h1 = H(1);
    m_.row(0) = ((h0 + h1) * m_.row(1) - h0 * m_.row(2)) / h1;
    const double ha = H(n - 2), hb = H(n - 3);
    m_.row(n - 1) = ((ha + hb) * m_.row(n - 2) - ha * m_.row(n - 3)) / hb;
  }
}

void FileTrajectory::Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const {
  q.resize(dof_);
  dq.setZero(dof_);
  ddq.setZero(dof_);
  const auto last = static_cast<Eigen::Index>(t_.size()) - 1;
  if (!(t >= 0.0)) {  // before the start (or NaN): at rest at the first row
    for (int j = 0; j < dof_; ++j) q[j] = y_(0, j);
    return;
  }
  if (t > t_.back()) {  // after the end: at rest at the last row
    for (int j = 0; j < dof_; ++j) q[j] = y_(last, j);
    return;
  }
  // The interval [t_i, t_{i+1}] holding t (the last one for t = the end).
  const auto it = std::upper_bound(t_.begin(), t_.end() - 1, t);
  const auto i = static_cast<Eigen::Index>(it - t_.begin()) - 1;
  const double x0 = t_[static_cast<std::size_t>(i)], x1 = t_[static_cast<std::size_t>(i + 1)];
  const double h = x1 - x0, A = x1 - t, B = t - x0;
  for (int j = 0; j < dof_; ++j) {
    const double m0 = m_(i, j), m1 = m_(i + 1, j), y0 = y_(i, j), y1 = y_(i + 1, j);
    q[j] = (m0 * A * A * A + m1 * B * B * B) / (6.0 * h) + (y0 / h - m0 * h / 6.0) * A + (y1 / h - m1 * h / 6.0) * B;
    dq[j] = (m1 * B * B - m0 * A * A) / (2.0 * h) + (y1 - y0) / h - (m1 - m0) * h / 6.0;
    ddq[j] = (m0 * A + m1 * B) / h;
  }
}

void WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory, double rate_hz) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("WriteTrajectoryCsv: rate must be finite and > 0, got " + ShortText(rate_hz));
  }
  OutputFile f(path);
  const int n = trajectory.dof();
  std::string header = "t";
  for (int j = 1; j <= n; ++j) header += ",q" + std::to_string(j);
  f.Write(header + "\n");
  const double T = trajectory.duration(), dt = 1.0 / rate_hz;
  const auto steps = static_cast<long long>(std::floor(T * rate_hz + 1e-9));
  JointVector q, dq, ddq;
  const auto row = [&](double t) {
    trajectory.Evaluate(t, q, dq, ddq);
    f.Printf("%.17g", t);
    for (int j = 0; j < n; ++j) f.Printf(",%.17g", q[j]);
    f.Write("\n");
  };
  for (long long i = 0; i <= steps; ++i) row(static_cast<double>(i) * dt);
  if (static_cast<double>(steps) * dt < T * (1.0 - 1e-12)) row(T);
  f.Commit();
}

JointVector MidRangePose(const RobotModel& robot) {
  const int n = robot.dof();
  JointVector q0 = JointVector::Zero(n);
  for (int j = 0; j < n; ++j) {
    const JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
    if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) q0[j] = 0.5 * (l.q_min + l.q_max);
  }
  return q0;
}

std::unique_ptr<Trajectory> MakeTrajectory(const TrajectorySpec& spec, const RobotModel& robot) {
  const int n = robot.dof();
  if (spec.q0.size() != 0 && spec.q0.size() != n) {
    throw std::invalid_argument("the trajectory's rest pose q0: expected " + std::to_string(n) + " values, got " +
                                std::to_string(spec.q0.size()));
  }
  const JointVector q0 = spec.q0.size() == n ? spec.q0 : MidRangePose(robot);
  if (spec.kind == "fourier") {
    FourierSpec f;
    f.dof = n;
    f.harmonics = spec.harmonics;
    f.period = spec.period;
    f.periods = spec.duration > 0 ? std::max(1, static_cast<int>(std::ceil(spec.duration / spec.period - 1e-9))) : 2;
    auto t = std::make_unique<FourierTrajectory>(FourierTrajectory::Random(f, q0, spec.seed));
    ScaleToLimits(*t, robot, 0.9);
    return t;
  }
  if (spec.kind == "sine") {
    if (spec.sine_joint < 1 || spec.sine_joint > n) {
      throw std::invalid_argument("the sine trajectory's joint (--sine-joint): expected 1 to " + std::to_string(n) +
                                  ", got " + std::to_string(spec.sine_joint));
    }
    const double duration = spec.duration > 0 ? spec.duration : 20.0;
    return std::make_unique<SineTrajectory>(q0, spec.sine_joint - 1, spec.sine_amplitude, spec.sine_frequency, duration,
                                            std::min(2.0, 0.25 * duration));
  }
  if (spec.kind == "stop-and-go") {
    return std::make_unique<StopAndGoTrajectory>(StopAndGoTrajectory::Random(robot, spec.waypoints, spec.seed));
  }
  return std::make_unique<FileTrajectory>(spec.kind, n);
}

}  // namespace heft
