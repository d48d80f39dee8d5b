#pragma once
/// @file
/// Joint trajectories for the simulator and for excitation design: finite Fourier series with zero
/// velocity and acceleration at both ends, single-joint sines (for the compliant payload model),
/// cobot-style stop-and-go point-to-point motion, and a CSV file of t, q1…qN. Every trajectory
/// gives q, q̇ and q̈ at any t in [0, duration] (held at the end state beyond it).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft {

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual int dof() const noexcept = 0;
  virtual double duration() const noexcept = 0;
  /// q, q̇, q̈ at time t (clamped to [0, duration]: before 0 and after the end the arm rests).
  virtual void Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const = 0;
};

/// Largest use of each limit over a trajectory, sampled every `dt` seconds: the ratio of the value
/// to its limit (≤ 1 means the limit holds), per joint and overall.
struct LimitUsage {
  JointVector position;      ///< max over t of |q − q_mid| / half-range (q within [q_min, q_max] iff ≤ 1)
  JointVector velocity;      ///< max |q̇| / dq_max
  JointVector acceleration;  ///< max |q̈| / ddq_max
  double worst = 0.0;        ///< max over all of the above
  bool Holds() const noexcept { return worst <= 1.0; }
};
LimitUsage EvaluateLimits(const Trajectory& trajectory, const RobotModel& robot, double dt = 0.01);

/// The shape of a finite Fourier-series trajectory: joints, harmonics, base period and how many
/// periods it lasts (duration = periods · period).
struct FourierSpec {
  int dof = 6;
  int harmonics = 5;     ///< H ≥ 2 (with one harmonic, rest at both ends leaves no motion)
  double period = 10.0;  ///< s; base frequency ω_f = 2π / period
  int periods = 1;       ///< ≥ 1
  /// @throws std::invalid_argument naming the field: dof outside [1, kMaxJoints], harmonics < 2 or
  /// > 50, period not finite and > 0, periods < 1.
  void Validate() const;
};

/// Finite Fourier series in the form of Swevers, Ganseman, Tükel, De Schutter & Van Brussel,
/// "Optimal robot excitation and identification", IEEE Trans. Robotics and Automation 13(5), 1997:
///
///     q_j(t) = q0_j + Σ_{k=1..H} (a_jk / (k ω_f)) sin(k ω_f t) − (b_jk / (k ω_f)) cos(k ω_f t)
///     q̇_j(t) = Σ_k a_jk cos(k ω_f t) + b_jk sin(k ω_f t)
///     q̈_j(t) = Σ_k k ω_f (−a_jk sin(k ω_f t) + b_jk cos(k ω_f t))
///
/// Rest at both ends (q̇ = q̈ = 0 at t = 0 and, by periodicity, at t = duration) is the pair of
/// linear constraints Σ_k a_jk = 0 and Σ_k k·b_jk = 0 per joint. They are imposed by construction:
/// a_j = N_a·z_aj and b_j = N_b·z_bj with N_a, N_b orthonormal bases (H × (H−1), from a Householder
/// reflection) of the vectors orthogonal to (1, …, 1) and (1, 2, …, H). Any free vector z gives a
/// trajectory that rests exactly (to rounding) at both ends.
///
/// The flat parameter vector (for an optimiser) is [q0 (dof); z_a1, z_b1; z_a2, z_b2; …], each z
/// of length H−1: ParameterCount(dof, H) = dof·(2H − 1) numbers, velocities in rad/s (m/s).
/// Note q(0) = q0 − Σ_k b_jk/(k ω_f), not q0: q0 is the centre the motion oscillates about.
class FourierTrajectory final : public Trajectory {
 public:
  /// From the flat parameter vector. @throws std::invalid_argument for a bad spec or a vector of the
  /// wrong size or with non-finite entries.
  FourierTrajectory(const FourierSpec& spec, const Eigen::VectorXd& parameters);
  /// Random free coefficients (standard normal, seeded std::mt19937_64) about `q0`; scale them to
  /// the limits with ScaleToLimits.
  static FourierTrajectory Random(const FourierSpec& spec, const JointVector& q0, std::uint64_t seed);
  static int ParameterCount(int dof, int harmonics) noexcept { return dof * (2 * harmonics - 1); }

  int dof() const noexcept override { return spec_.dof; }
  double duration() const noexcept override { return spec_.period * spec_.periods; }
  /// Allocation-free.
  void Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const override;

  const FourierSpec& spec() const noexcept { return spec_; }
  /// The flat parameter vector this trajectory was built from (or has now, after scaling).
  Eigen::VectorXd parameters() const;
  /// Replaces the parameters in place (size ParameterCount); allocation-free.
  /// @throws std::invalid_argument for a wrong size.
  void SetParameters(const double* parameters, int size);
  const JointVector& q0() const noexcept { return q0_; }
  /// The coefficients a_jk and b_jk (dof × H, rad/s), satisfying the rest constraints.
  const Eigen::MatrixXd& a() const noexcept { return a_; }
  const Eigen::MatrixXd& b() const noexcept { return b_; }
  /// Multiplies the oscillating part (every a_jk and b_jk) by `factor`, keeping q0.
  void ScaleAmplitude(double factor) noexcept;
  /// Multiplies joint j's oscillating part (a_jk, b_jk for every k) by `factor`.
  void ScaleJointAmplitude(int joint, double factor) noexcept;

 private:
  FourierSpec spec_;
  JointVector q0_;
  Eigen::MatrixXd basis_a_, basis_b_;  // H × (H−1)
  Eigen::MatrixXd a_, b_;              // dof × H
};

/// Scales the oscillating part of `trajectory` (FourierTrajectory::ScaleAmplitude) so that its
/// worst limit usage (EvaluateLimits at `dt`) becomes `target` (e.g. 0.95); velocity and
/// acceleration usage grow linearly with the factor and position usage monotonically, so the
/// factor is found by bisection to a relative 1e-12. Returns the factor applied.
/// @throws std::invalid_argument if target ≤ 0, if the centre q0 alone already uses more than
/// `target` of a position range, or if no limit bounds the motion (every usage stays 0).
double ScaleToLimits(FourierTrajectory& trajectory, const RobotModel& robot, double target = 0.95, double dt = 0.01);

/// As ScaleToLimits, joint by joint: each joint's oscillating part is scaled so that its own worst
/// usage becomes `target` (every joint then uses the same share of its tightest limit). Returns the
/// factors. @throws std::invalid_argument as ScaleToLimits, for any joint.
JointVector ScaleJointsToLimits(FourierTrajectory& trajectory, const RobotModel& robot, double target = 0.95,
                                double dt = 0.01);

/// One joint oscillating, q_i(t) = q0_i + A·e(t)·sin(2π f t), the others holding q0, for driving
/// a compliant payload near its resonance. The envelope e rises from 0 to 1 over `fade` seconds
/// with the quintic smoothstep 10x³ − 15x⁴ + 6x⁵ (zero first and second derivatives at both of its
/// ends), holds 1, and falls back over the last `fade` seconds: q̇ and q̈ are continuous and zero
/// at t = 0 and t = duration.
class SineTrajectory final : public Trajectory {
 public:
  /// @throws std::invalid_argument naming the argument: joint outside [0, dof), non-finite or
  /// negative amplitude, frequency ≤ 0, duration ≤ 0, fade ≤ 0 or > duration / 2.
  SineTrajectory(const JointVector& q0, int joint, double amplitude, double frequency_hz, double duration,
                 double fade);
  int dof() const noexcept override { return static_cast<int>(q0_.size()); }
  double duration() const noexcept override { return duration_; }
  void Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const override;

 private:
  JointVector q0_;
  int joint_;
  double amplitude_, omega_, duration_, fade_;
};

/// Timing of stop-and-go motion.
struct StopAndGoOptions {
  double velocity_fraction = 0.5;      ///< of each joint's dq_max, in (0, 1]
  double acceleration_fraction = 0.5;  ///< of each joint's ddq_max, in (0, 1]
  double dwell = 1.0;                  ///< s at rest at every waypoint (the first and last included), ≥ 0
  double min_move_time = 0.5;          ///< s, the shortest move (also used when a joint has no limits), > 0
};

/// Point-to-point motion through waypoints as a cobot moves: every move starts and ends at rest and
/// follows the quintic q = w_i + (w_{i+1} − w_i)·s(τ), s = 10τ³ − 15τ⁴ + 6τ⁵ (τ = elapsed / T),
/// all joints synchronised. The move time T is the smallest that keeps every joint within
/// velocity_fraction·dq_max (peak |ṡ| = 1.875/T) and acceleration_fraction·ddq_max (peak |s̈| =
/// 10/√3/T²), and at least min_move_time. Each waypoint is held for `dwell` seconds. Nadeau et al.
/// 2023 identified payloads from stop-and-go motion of this kind.
class StopAndGoTrajectory final : public Trajectory {
 public:
  /// @throws std::invalid_argument for fewer than 2 waypoints, waypoints of different sizes or not
  /// matching robot.dof(), non-finite values, a waypoint outside the position limits, bad options.
  StopAndGoTrajectory(const RobotModel& robot, std::vector<JointVector> waypoints, const StopAndGoOptions& options = {});
  /// `count` waypoints drawn uniformly (seeded std::mt19937_64) within each joint's position range
  /// shrunk by `range_fraction` about its centre (a joint without position limits: centre 0, ±π).
  static StopAndGoTrajectory Random(const RobotModel& robot, int count, std::uint64_t seed,
                                    const StopAndGoOptions& options = {}, double range_fraction = 0.8);
  int dof() const noexcept override { return dof_; }
  double duration() const noexcept override { return start_.back() + options_.dwell; }
  /// Allocation-free (binary search over the moves).
  void Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const override;

  const std::vector<JointVector>& waypoints() const noexcept { return waypoints_; }
  /// Start time of move i (the arm leaves waypoint i) and its length, i in [0, waypoints − 1).
  double move_start(int i) const { return start_.at(static_cast<std::size_t>(i)); }
  double move_time(int i) const { return move_time_.at(static_cast<std::size_t>(i)); }

 private:
  int dof_;
  StopAndGoOptions options_;
  std::vector<JointVector> waypoints_;
  std::vector<double> start_;      // per move; the last entry is the time the final dwell starts
  std::vector<double> move_time_;  // per move
};

/// A trajectory read from a CSV file: a header `t,q1,…,qN` (exactly these names, in this order;
/// spaces around fields allowed), then rows of N + 1 numbers with strictly increasing t. Blank lines
/// and lines starting with '#' are skipped; CRLF line ends and a UTF-8 byte-order mark are
/// accepted. Times are taken relative to the first row (trajectory time 0 = the first t).
/// Between rows each joint follows a C2 cubic spline with not-a-knot end conditions (natural for
/// three rows, a straight line for two), which gives q̇ and q̈.
class FileTrajectory final : public Trajectory {
 public:
  /// @throws LogFormatError (heft/io/csv_log.hpp) naming file, line and field, e.g.
  /// "traj.csv:17: field 'q3' (column 4): not a number: 'abc'"; also for an unreadable file, a
  /// bad header, a wrong field count, a non-finite value, a time not after the previous one, fewer
  /// than two rows, or (when `expected_dof` > 0) a joint count other than expected_dof.
  explicit FileTrajectory(const std::string& path, int expected_dof = 0);
  int dof() const noexcept override { return dof_; }
  double duration() const noexcept override { return t_.back(); }
  /// Allocation-free (binary search for the interval).
  void Evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const override;
  std::size_t rows() const noexcept { return t_.size(); }
  /// Time of the file's first row (subtracted from every t).
  double time_offset() const noexcept { return t0_; }

 private:
  int dof_ = 0;
  double t0_ = 0.0;
  std::vector<double> t_;   // relative times
  Eigen::MatrixXd y_, m_;   // rows × dof: positions and spline second derivatives
};

/// Writes `trajectory` sampled at `rate_hz` from t = 0 (and at t = duration if that is not on the
/// grid) as CSV: header t,q1,…,qN, numbers with %.17g. FileTrajectory reads it back.
/// @throws std::invalid_argument for a rate ≤ 0 or non-finite; std::runtime_error naming the path
/// if the file cannot be written.
void WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory, double rate_hz);

/// The middle of each joint's range where both limits are finite, else 0: the rest pose `heft
/// simulate` and Python's simulate start from unless given one.
JointVector MidRangePose(const RobotModel& robot);

/// A trajectory as `heft simulate --trajectory` and Python's simulate name it: the kind and its
/// settings (the front ends' defaults are theirs; these only make a spec that builds).
struct TrajectorySpec {
  std::string kind = "fourier";  ///< "fourier", "sine", "stop-and-go", or the path of a CSV (FileTrajectory)
  JointVector q0;                ///< rest pose (fourier, sine); empty: MidRangePose
  double duration = 0.0;         ///< s; ≤ 0: fourier two periods, sine 20 s (stop-and-go and a file: their own)
  int harmonics = 5;             ///< fourier
  double period = 10.0;          ///< fourier: the period (s); enough periods to cover `duration`
  std::uint64_t seed = 1;        ///< fourier coefficients, stop-and-go waypoints
  int waypoints = 6;             ///< stop-and-go
  int sine_joint = 1;            ///< sine: the joint, 1..dof
  double sine_amplitude = 0.3;   ///< sine: rad
  double sine_frequency = 1.0;   ///< sine: Hz
};

/// The trajectory `spec` describes for `robot`: a random Fourier series scaled to 90 % of the limits
/// (FourierTrajectory::Random, ScaleToLimits), a sine of one joint with a ramp of min(2 s, a quarter
/// of the duration), random stop-and-go waypoints, or the file.
/// @throws std::invalid_argument for a sine joint outside 1..dof or a q0 of another size; what the
/// trajectory's constructor throws (LogFormatError for a bad file).
std::unique_ptr<Trajectory> MakeTrajectory(const TrajectorySpec& spec, const RobotModel& robot);

}  // namespace heft
