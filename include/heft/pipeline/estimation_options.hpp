#pragma once
/// @file
/// What configures an estimation: the method, the conditioner, the estimator's and detector's
/// settings, the robot, outputs. One struct for `heft estimate` over a file (log_estimation.hpp),
/// `heft live` over a stream (estimation_session.hpp) and the Python binding.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "heft/estimation/bounded_estimation.hpp"
#include "heft/estimation/change_detection.hpp"
#include "heft/estimation/estimation_result.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/sample_check.hpp"
#include "heft/io/column_map.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft {

/// EstimationMethod (estimation_result.hpp) from "batch", "rls", "rtls" or "kf" (its ToString).
/// @throws std::invalid_argument otherwise.
EstimationMethod ParseEstimationMethod(const std::string& name);

struct LogEstimationOptions {
  EstimationMethod method = EstimationMethod::kBatch;
  bool bias = false;             ///< estimate the six sensor offsets too (16 parameters)
  /// With `bias`: the offsets drift linearly in time, b(t) = b + ḃ·(t − t_ref) (a sensor warming up
  /// or creeping; offset_drift.hpp): 22 parameters in the least squares, the result's `bias` at
  /// t_ref and `bias_drift` with ḃ. Method batch only, without detect_changes.
  bool bias_drift = false;
  double forgetting = 1.0;       ///< RLS / RTLS forgetting factor λ ∈ (0, 1]
  /// rls: how λ < 1 forgets (recursive_least_squares.hpp); kDirectional keeps what a still robot
  /// does not re-measure, so the covariance does not climb to the prior's during still periods.
  ForgettingMode forgetting_mode = ForgettingMode::kExponential;
  /// rls: Huber down-weighting of outlying wrench channels beyond k predicted std
  /// (RecursiveLeastSquares::UpdateHuber): contacts and spikes bias the estimate far less. 0: off.
  double huber_threshold = 0.0;
  /// RTLS noise model of the regressor's signals (std per component): specific force (m/s²),
  /// angular velocity (rad/s), angular acceleration (rad/s²). All 0: RTLS equals RLS.
  double sigma_specific_force = 0.0;
  double sigma_angular_velocity = 0.0;
  double sigma_angular_acceleration = 0.0;
  /// KF random-walk process noise (per √s); all 0: the KF equals RLS.
  ParameterProcessNoise process_noise;
  double wrench_sign = 1.0;      ///< −1 for sensors that report the wrench the payload exerts
  bool strict = false;           ///< a malformed row is fatal instead of skipped
  ColumnMap columns;             ///< how the log's columns map to heft's (heft/io/column_map.hpp)
  /// Low-pass cutoff (Hz) applied to wrench and regressor. Unset: no filter when the log has dw*,
  /// kDefaultDerivativeCutoffHz when α must be derived from the gyro.
  std::optional<double> cutoff_hz;
  /// `--cutoff auto`: set the cutoff from the log's own spectrum (AutoCutoffFromLog), in a pass over
  /// the file before the estimate; cutoff_hz must then be unset. With detect_changes: for the
  /// estimate after the last change, from the spectrum of the samples from that change on (the
  /// detector tests the unfiltered residuals). EstimateFromLog only (a stream has no spectrum before it starts).
  bool auto_cutoff = false;
  /// What an unset cutoff_hz with auto_cutoff false means for a sensor-frame log that carries its
  /// angular acceleration (dw*). false (the library's default): no filter. true (`heft estimate`
  /// without --cutoff): the automatic cutoff as auto_cutoff, except that a log too short for a
  /// spectrum is estimated unfiltered with a warning instead of refused. Joint-space logs are not
  /// filtered by it (their regressor comes from the filtered joint state through nonlinear
  /// kinematics, so a filter there is not exact: joint_conditioner.hpp), and logs whose derivatives
  /// must be derived keep kDefaultDerivativeCutoffHz. With detect_changes the detector still runs
  /// unfiltered and the estimate after the last change is made behind the automatic cutoff.
  /// EstimateFromLog, EstimateWithPasses and ResolveCutoff only; EstimationSession ignores it.
  bool auto_cutoff_by_default = false;
  /// Every row is a pose at rest (`--static`): ω = α = 0, the specific force from the log (s*, or
  /// −g from a*/g*) or from the robot's kinematics at q with q̇ = q̈ = 0; no filter, no
  /// differentiation; rows grouped into poses and each pose's mean used (static_poses.hpp). Only
  /// mass, centre of mass and offsets are determined; the inertia is reported as not determined.
  /// Not with detect_changes.
  bool static_poses = false;
  /// Before estimating a whole log (EstimateFromLog, EstimateWithPasses), read it once to see
  /// whether every row is still (DetectStaticLog); if so, estimate it as static_poses. Not with
  /// detect_changes; EstimationSession ignores it (a stream is static only by static_poses).
  bool detect_static = true;
  Vec6 channel_sigma = DefaultChannelSigma();
  SampleLimits limits;
  /// The robot, for joint-space logs (q1 … qN): the sensor's motion then comes from its kinematics.
  std::optional<RobotModel> robot;
  /// `--bounds`: a volume that contains the payload (sensor frame). The reported estimate is then
  /// InteriorEstimate's (bounded_estimation.hpp): the estimate itself when it is consistent and
  /// inside the bounds, else the barrier estimate strictly inside both, with the likelihood of the
  /// estimate's own covariance; `projection` reports its margins. Unset: the default projection.
  std::optional<BoundingVolume> bounds;
  /// `--prior` / `--shape`: a nominal pseudo-inertia and the weight of the log-det divergence
  /// towards it (bounded_estimation.hpp; payload_prior.hpp loads them). The reported estimate is
  /// then the MAP estimate (inside `bounds` too, when set), its std the Laplace posterior's, and
  /// `projection` reports the prior. Unset: no prior.
  std::optional<PseudoInertiaPrior> prior;
  /// Run the change detector (change_detection.hpp) beside the estimator. When it finds a change,
  /// the log is read a second time and the estimator fed only the samples from the last change's
  /// time on, so the estimate describes the payload after the last change (behind the automatic
  /// cutoff, with its filter starting at the change, when auto_cutoff or auto_cutoff_by_default
  /// applies). The detector needs a log that carries its motion derivatives (dw*, or dq and ddq)
  /// and no cutoff_hz: on filtered logs the residuals are correlated and the detector false-alarms,
  /// so EstimateFromLog refuses them (std::invalid_argument).
  bool detect_changes = false;
  /// With detect_changes, in an EstimationSession (`heft live`): at each detected change every
  /// estimator restarts and is fed the detector's buffered samples from the change on, so the
  /// estimate describes the payload after the last change while the stream goes on (EstimateFromLog
  /// reads its file a second time instead, and ignores this). The buffer holds
  /// change_detector.buffer_samples samples; a change point is always within it.
  bool restart_on_change = false;
  /// The detector's options; its channel_sigma is replaced by `channel_sigma` above and its
  /// sample_rate_hz by the log's median rate.
  ChangeDetectorOptions change_detector;
  std::string trace_path;        ///< if set, write the recursive estimate over time (CSV; with
                                 ///< detect_changes: the first pass, over the whole log, not restarted)
  double trace_interval_s = 0.01;///< time between trace rows
  /// Called about every `progress_rows` rows (and once at the end of each pass over the file) with
  /// the bytes of the file consumed so far and its size, for a progress display. Not called if empty.
  std::function<void(std::size_t bytes_read, std::size_t file_bytes)> progress;
  std::size_t progress_rows = 1 << 14;
};

inline constexpr double kDefaultDerivativeCutoffHz = 10.0;

/// @throws std::invalid_argument naming the option: forgetting outside (0, 1], a wrench sign other
/// than ±1, a non-positive cutoff, a negative trace interval, a negative or non-finite Huber
/// threshold, or directional forgetting or Huber with a method other than rls.
void ValidateLogEstimationOptions(const LogEstimationOptions& options);

}  // namespace heft
