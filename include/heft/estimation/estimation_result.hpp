#pragma once
/// @file
/// What an estimation run produces: the payload, the sensor offsets, and everything needed to
/// judge it. io/result_json.hpp writes it as the result JSON (docs/cli.md lists the keys).

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "heft/core/enum_word.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/diagnostics.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/estimation/identifiability.hpp"
#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/estimation/payload_change.hpp"
#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

/// What set the automatic cutoff (AutoCutoffChoice::set_by).
enum class CutoffSetBy {
  kBand,     ///< cutoff = the wrench's band
  kEdge,     ///< raised so that the filter's edges lose at most 10 % of the log
  kNyquist,  ///< lowered to a fifth of the rate
  kNoBand,   ///< no channel rose above its floor (the edge limit then sets the cutoff)
};

/// "band", "edge", "nyquist", "no band": the JSON word for `set_by`.
constexpr std::string_view ToString(CutoffSetBy set_by) noexcept {
  return EnumWord(set_by, std::array{"band", "edge", "nyquist", "no band"});
}

/// What `--cutoff auto` measured and chose (AutoCutoffFromLog in pipeline/log_estimation.hpp).
struct AutoCutoffChoice {
  double cutoff_hz = 0.0;     ///< the cutoff used
  double band_hz = 0.0;       ///< the wrench's band: its highest frequency 10 dB above its noise floor
  int channel = -1;           ///< the wrench channel (0..5: fx..tz) that set the band; −1: none
  double resolution_hz = 0.0; ///< the spectrum's bin spacing
  int segments = 0;           ///< Welch segments averaged
  CutoffSetBy set_by = CutoffSetBy::kNoBand;  ///< what set the cutoff
  /// Chosen because no cutoff was given (LogEstimationOptions::auto_cutoff_by_default), not asked for.
  bool by_default = false;
};


/// How the reported estimate was made physically consistent (consistent_estimation.hpp).
struct ConsistencyProjection {
  bool projected = false;        ///< the estimator's φ was not consistent and was projected
  double distance = 0.0;         ///< √((θ − θ̂)ᵀ·A·(θ − θ̂)), the move in the information metric
  double relative_distance = 0.0;///< relative change of the scaled pseudo-inertia
  int iterations = 0;            ///< Newton steps of the projection
  bool converged = true;         ///< the projection reached its duality-gap tolerance
  bool regularized = false;      ///< the information was rank-deficient (see ConsistentEstimationOptions)
  /// With bounds (LogEstimationOptions::bounds): their command-line form; empty without.
  std::string bounds;
  /// With bounds: InteriorSolution's margins of the reported estimate (bounded_estimation.hpp):
  /// λ_min/λ_max of the scaled pseudo-inertia, the tightest bound's tr(J·Q)/m, the move in χ²
  /// units of the estimate's covariance, and the Riemannian distance from the unconstrained
  /// estimate (NaN when that is not consistent). NaN without bounds.
  double margin = std::numeric_limits<double>::quiet_NaN();
  double bounds_margin = std::numeric_limits<double>::quiet_NaN();
  double chi_square = std::numeric_limits<double>::quiet_NaN();
  double riemannian_distance = std::numeric_limits<double>::quiet_NaN();
  /// With a prior (LogEstimationOptions::prior): its source, the weight γ of the log-det divergence,
  /// how it was set ("evidence", or the file's "relative_std …" / "covariance"), the log evidence
  /// at it (NaN unless the evidence chose it), D(J ‖ J₀) and the Riemannian distance of the reported
  /// estimate from the nominal J₀. Empty / NaN without a prior.
  std::string prior;
  std::string prior_weight_rule;
  double prior_weight = std::numeric_limits<double>::quiet_NaN();
  double prior_log_evidence = std::numeric_limits<double>::quiet_NaN();
  double prior_divergence = std::numeric_limits<double>::quiet_NaN();
  double prior_distance = std::numeric_limits<double>::quiet_NaN();
};

/// One payload change found by `detect_changes` (change_detection.hpp: ChangeEvent).
struct DetectedChange {
  double t = 0.0;             ///< estimated change time (s): the maximum-likelihood change point
  double t_run_start = 0.0;   ///< first sample of the CUSUM run that raised the alarm (s)
  double t_alarm = 0.0;       ///< the sample at which the statistic crossed the threshold (s)
  double t_classified = 0.0;  ///< when the restarted estimate converged (s; meaningless while pending)
  PayloadChange change = PayloadChange::kPending;          ///< what the change did (ToString: its JSON word)
  double mass_before = 0.0, mass_after = 0.0;              ///< kg
  double sigma_mass_before = 0.0, sigma_mass_after = 0.0;  ///< kg, 1 std
  /// Centre of mass before and after (m, sensor frame); unset when that mass is not positive (or
  /// "after" while pending).
  std::optional<Vec3> com_before, com_after;
  std::size_t samples_replayed = 0;  ///< buffered samples the restarted estimate was fed
};

/// What change detection did in a run (LogEstimationOptions::detect_changes).
struct ChangeDetectionReport {
  bool enabled = false;
  std::vector<DetectedChange> changes;  ///< oldest first
  std::size_t changes_detected = 0;     ///< all alarms (changes holds at most the detector's max_events)
  double threshold = 0.0;               ///< CUSUM threshold h = ln(false-alarm interval · rate)
  double false_alarm_interval_s = 0.0;  ///< the mean time between false alarms h was set for
  double max_statistic = 0.0;           ///< largest statistic since monitoring last (re)started
  std::size_t samples_rejected = 0;     ///< samples the detector refused
  /// The reported estimate uses only the samples with t ≥ this (the last change's t; the log's
  /// first time when there was no change).
  double estimate_from_t = 0.0;
};

/// The offsets' linear drift of `--bias-drift` (offset_drift.hpp): the offset of the raw reading at
/// time t is bias + rate·(t − t_ref).
struct OffsetDriftEstimate {
  Vec6 rate = Vec6::Zero();      ///< N/s, N·m/s, the log's sign convention
  Vec6 rate_std = Vec6::Zero();  ///< its standard deviations (1σ)
  double t_ref = 0.0;            ///< s, the log's time at which `bias` holds (the samples' mean time)
};

/// How a log of static poses was estimated (LogEstimationOptions::static_poses, static_poses.hpp).
struct StaticPoseReport {
  bool enabled = false;      ///< the static path ran: rows used as poses at rest, nothing filtered
  bool detected = false;     ///< chosen because every row was still (else forced: --static)
  std::string reason;        ///< why the log counts as static (detected), or "--static"
  std::size_t poses = 0;     ///< poses the rows were grouped into
  std::size_t moving_rows = 0;  ///< rows whose logged motion was above the still limits (used as at rest)
  std::string noise;         ///< where the noise behind the std came from (StaticPoseSolution::Describe)
};

/// batch: weighted least squares; rls: recursive least squares; rtls: recursive total least squares
/// (errors in the regressor too); kf: Kalman filter on random-walk parameters.
enum class EstimationMethod { kBatch, kRls, kRtls, kKf };

/// "batch", "rls", "rtls" or "kf": the method's name on the command line and in the result JSON.
constexpr const char* ToString(EstimationMethod method) noexcept {
  return EnumWord(method, std::array{"batch", "rls", "rtls", "kf"});
}

struct EstimationResult {
  EstimationMethod method = EstimationMethod::kBatch;
  InertialParameters phi;             ///< the estimator's own (unconstrained) estimate, about So, sensor frame
  /// The estimate heft reports (JSON, summary): phi when it is physically consistent, else its
  /// projection onto the consistent set. Always consistent.
  InertialParameters consistent_phi;
  std::optional<Vec6> bias;           ///< sensor offsets [bf; bτ] of consistent_phi's solution, log's sign convention
  std::optional<OffsetDriftEstimate> bias_drift;  ///< with bias_drift: their rate; `bias` holds at its t_ref
  Eigen::MatrixXd covariance;         ///< of [φ] or [φ; b] (N×N), as used for `uncertainty`; empty if not available
  ExcitationReport excitation;
  ConsistencyReport consistency;      ///< the checks of `phi` (the unconstrained estimate)
  ConsistencyProjection projection;   ///< from phi to consistent_phi
  /// Standard deviations of consistent_phi's mass, COM, inertia about the COM (and offsets).
  PayloadUncertainty uncertainty;
  Vec6 residual_rms = Vec6::Zero();   ///< per channel, N and N·m
  Vec6 channel_sigma = Vec6::Zero();  ///< noise per channel used for the weights
  std::size_t rows_read = 0;          ///< usable rows in the log
  std::size_t rows_skipped = 0;       ///< malformed rows skipped by the reader
  std::size_t samples_used = 0;       ///< samples the estimator took
  std::size_t samples_rejected = 0;   ///< rows skipped + samples refused by the conditioner or estimator
  std::size_t samples_filter_edge = 0;///< usable rows lost at the filter's edges (start, end, gaps)
  std::vector<std::string> row_errors;///< messages of the first skipped rows
  double sample_rate_hz = 0.0;        ///< median rate of the log
  double duration_s = 0.0;
  bool filtered = false;
  bool derived_angular_acceleration = false;
  double filter_cutoff_hz = 0.0;
  /// `--cutoff auto`: the wrench's measured band and what set the cutoff; empty otherwise.
  std::optional<AutoCutoffChoice> auto_cutoff;
  int filter_length = 1;
  std::size_t filter_restarts = 0;
  std::string robot;                  ///< the robot's name, for joint-space logs
  bool derived_joint_velocity = false;
  bool derived_joint_acceleration = false;
  double forgetting = 1.0;
  std::string forgetting_mode;        ///< rls with forgetting < 1: "exponential" or "directional"; else empty
  double huber_threshold = 0.0;       ///< rls: the Huber threshold k in std; 0 = no down-weighting
  double wrench_sign = 1.0;
  ChangeDetectionReport change_detection;  ///< enabled only with LogEstimationOptions::detect_changes
  StaticPoseReport static_poses;           ///< enabled when the log was estimated as static poses
  std::vector<std::string> warnings;
  /// Findings about the log and the fit, each with its remedy (diagnostics.hpp); empty when all is well.
  std::vector<Diagnostic> diagnostics;
  /// Which quantities of consistent_phi are determined (std within tolerance, excited) and which
  /// directions are poorly excited, with a one-line stop criterion (identifiability.hpp): from
  /// `covariance` and the information matrix the consistency projection used.
  IdentifiabilityReport identifiability;
};

}  // namespace heft
