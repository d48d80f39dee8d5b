#pragma once
/// @file
/// Excitation design: a finite Fourier joint trajectory (trajectory.hpp) chosen so that the stacked
/// payload regressor at the sensor is as well conditioned as the robot's limits allow (Swevers et
/// al. 1997's approach, applied to the 10 payload parameters instead of the robot's).
///
/// The figures of merit of a trajectory, both from the weighted information matrix
///     A = Σ_i Y_iᵀ W Y_i,   Y_i = RigidRegressor(sensor motion at t_i),   W = diag(1/σ²)
/// over sampled times t_i (σ = the per-channel noise, DefaultChannelSigma() unless set, as
/// `heft estimate` weights its rows):
/// - condition number: √(λ_max/λ_min) of the Jacobi-equilibrated D·A·D, D = diag(A)^(−1/2) — the
///   condition number of the row-weighted stacked regressor W^½·Y with every column scaled to unit
///   norm, independent of the parameters' units, and the figure `heft estimate` reports as
///   `condition_number` for a noise-free log of the same motion (excitation.hpp);
/// - log determinant: ln det(A / samples), the D-optimality criterion, in SI units (a change of
///   parameter units shifts it by a constant, so comparisons hold).

#include <cstdint>
#include <functional>
#include <string>

#include "heft/core/types.hpp"
#include "heft/robot/robot.hpp"
#include "heft/sim/trajectory.hpp"

namespace heft {

/// What excitation design minimises.
enum class ExcitationObjective {
  kConditionNumber,  ///< minimise ln(condition number)
  kLogDeterminant,   ///< maximise ln det(A / samples)
};
const char* ToString(ExcitationObjective objective) noexcept;
/// "cond" or "logdet". @throws std::invalid_argument otherwise.
ExcitationObjective ParseExcitationObjective(const std::string& name);

/// How the limits are kept during the optimisation.
enum class ExcitationMethod {
  /// Every proposed point is scaled, joint by joint, so that its worst usage on the grid is exactly
  /// 1 − limit_margin; the optimiser (NLopt LN_BOBYQA, Powell's bound-constrained quadratic-model
  /// method) then searches the shape of the motion without constraints. The default.
  kScaled,
  /// The usage of every limit on the grid is an inequality constraint of NLopt's LN_COBYLA (Powell's
  /// linear-approximation method); the best point meeting every constraint is kept.
  kConstrained,
};
const char* ToString(ExcitationMethod method) noexcept;
/// "scaled" or "constrained". @throws std::invalid_argument otherwise.
ExcitationMethod ParseExcitationMethod(const std::string& name);

struct ExcitationOptions {
  int harmonics = 5;             ///< H of the Fourier series (≥ 2)
  double period = 10.0;          ///< s, the base period
  int periods = 1;               ///< how many times the trajectory repeats
  int samples_per_period = 200;  ///< sampling of one period for the metric and the limit constraints
  ExcitationObjective objective = ExcitationObjective::kConditionNumber;
  ExcitationMethod method = ExcitationMethod::kScaled;
  /// Every limit is kept within (1 − limit_margin) of its value, in [0, 0.5).
  double limit_margin = 0.05;
  int max_evaluations = 12000;   ///< objective evaluations of the optimiser, over all starts
  /// Local optimisations from different starts (the baseline, then further seeded random
  /// trajectories), sharing max_evaluations; the best result wins.
  int starts = 4;
  std::uint64_t seed = 1;        ///< the random start (the baseline); the result is a function of it
  /// Also optimise the centre q0 of every joint (within its position range); otherwise q0 stays at
  /// `q_center`.
  bool optimize_offsets = false;
  /// The centre of the motion; empty: the middle of each joint's position range (0 without limits).
  JointVector q_center;
  /// Acceleration limit (rad/s², m/s²) for joints whose model gives none (ddq_max infinite); infinity:
  /// leave them unlimited in acceleration (their velocity and position limits still hold).
  double default_ddq_max = JointLimits::kInf;
  Vec6 channel_sigma = Vec6::Constant(-1.0);  ///< row weights 1/σ²; any entry ≤ 0: DefaultChannelSigma()
  /// Called after every objective evaluation with the evaluations so far and max_evaluations (a
  /// progress indicator: `heft excite` draws one); empty: not called.
  std::function<void(int done, int total)> progress;
  /// @throws std::invalid_argument naming the field.
  void Validate() const;
};

/// The figures of merit of one trajectory (see the file comment).
struct ExcitationMetrics {
  double condition_number = 0.0;  ///< inf when some direction is not excited at all
  double log_determinant = 0.0;   ///< −inf when singular
};

/// The figures of merit of `trajectory` on `robot`, from `samples` times evenly spread over
/// [0, duration) (for a periodic trajectory, the samples of one period give the same figures).
/// `channel_sigma` as in ExcitationOptions.
ExcitationMetrics EvaluateExcitation(const Robot& robot, const Trajectory& trajectory, int samples,
                                     const Vec6& channel_sigma = Vec6::Constant(-1.0));

struct ExcitationDesign {
  FourierTrajectory trajectory;   ///< the optimised trajectory
  ExcitationMetrics metrics;
  LimitUsage limits;              ///< of `trajectory`, against `limits_model`, at period / (20 · samples_per_period)
  FourierTrajectory baseline;     ///< the unoptimised start: seeded random coefficients scaled to the same limits
  ExcitationMetrics baseline_metrics;
  LimitUsage baseline_limits;
  RobotModel limits_model;        ///< the robot's model with default_ddq_max filled in: the limits that were used
  int evaluations = 0;            ///< objective evaluations
  std::string optimizer;          ///< e.g. "NLopt 2.7.1 LN_COBYLA"
  std::string stop_reason;        ///< NLopt's result code, e.g. "NLOPT_MAXEVAL_REACHED"
};

/// Optimises a Fourier trajectory for payload identification on `robot` with NLopt's COBYLA
/// (Powell's derivative-free method with linear approximations of objective and constraints):
/// the free coefficients of the series (and q0 with optimize_offsets) are the variables, the
/// position, velocity and acceleration usage of every joint, sampled on the metric's grid, are
/// inequality constraints ≤ 1 − limit_margin. It starts from the baseline, keeps the best point
/// that meets every constraint, and finally checks the limits on a 20× finer grid, scaling the
/// motion down if the sampled maximum was exceeded between samples. Deterministic for a seed.
/// @throws std::invalid_argument for bad options, a q_center outside the limits or of the wrong
/// size, or a joint with no finite position, velocity or acceleration limit (nothing bounds it);
/// std::runtime_error if NLopt fails outright.
ExcitationDesign DesignExcitation(const Robot& robot, const ExcitationOptions& options = {});

/// The design as JSON text: options, robot, both trajectories' figures and limit usage per joint,
/// the optimiser and its evaluations, and the Fourier parameters (spec, q0, a, b).
std::string ExcitationDesignToJson(const ExcitationDesign& design, const ExcitationOptions& options);

}  // namespace heft
