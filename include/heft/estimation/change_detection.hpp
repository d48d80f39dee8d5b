#pragma once
/// @file
/// Payload change detection: a CUSUM test on the whitened residual of the current estimate, which
/// detects a grasp, a release or a shifted object, reports when it happened, and restarts the
/// estimate from that moment without a manual reset.
///
/// The estimate is a recursive least squares (λ = 1, information form, recursive_least_squares.hpp)
/// owned by the detector, fed the samples through a causal low-pass (below, "Noisy regressors").
/// For each sample (Y, F) the a-priori residual r = F − Y·θ̂ (θ̂ before the sample; Y and F
/// unfiltered) has, while the payload is unchanged, the covariance
///   S = R(θ̂) + c·Y·P·Yᵀ
/// where R is the residual's noise (6×6, below, "Noise model"), P = Λ⁻¹ the estimate's covariance
/// and c a scale (c = max over channels of σ̂²/σ_w², σ_w the weights P was computed with, so c·P is
/// not smaller than the covariance; c = 1 after a restart, whose weights are σ̂). So z = rᵀ·S⁻¹·r is
/// χ² with 6 degrees of freedom. A change of the payload by Δθ adds the mean Y·Δθ to r and inflates
/// z. The test is Page's CUSUM of the log-likelihood ratio of "r ~ N(0, κ·S)" against "r ~ N(0, S)":
///   g_k = max(0, g_{k−1} + ½·(1 − 1/κ)·z_k − 3·ln κ),   alarm when g_k > h,
/// with the design inflation κ (default 2). Because the increments are a true log-likelihood ratio,
/// Lorden's bound (G. Lorden, "Procedures for reacting to a change in distribution", Ann. Math.
/// Statist. 42(6), 1971) gives an average run length to a false alarm of at least e^h samples;
/// heft sets h = ln(false_alarm_interval_s · sample_rate_hz), i.e. the threshold follows from a
/// stated false-alarm rate, not from test data (tests/estimation/change_detection_test.cpp checks
/// the bound by Monte Carlo, for both noise models). The increment's mean is positive once
/// E[z] > 6·κ·ln κ/(κ − 1) (8.3 for κ = 2): a change is detected when its mean residual, whitened,
/// has a squared norm above about 2.3 per sample (a 1.5σ step in one channel); larger changes are
/// detected in a few samples.
///
/// Noisy regressors. When the motion in Y is measured (a sensor-frame log's specific force s and
/// angular acceleration α, or derivatives of measured joint angles), Y = Y_true + δY and
///   r = n_F − δY·θ̂ + Y_true·(θ − θ̂).
/// Two things then go wrong for a plain RLS on the raw samples; heft's first detector had both and
/// false-alarmed on 40 of 72 `heft simulate --frame sensor` logs of six tools (120 s each, all 12 of
/// the hammer's, the first alarm 1.4 s in):
/// - errors in variables: least squares on a noisy Y is biased (the inertia shrinks towards zero
///   while α is poorly excited), and the bias changes as the excitation accumulates, so the
///   prediction's error Y_true·(θ − θ̂) grows and falls with the motion. The cure: the RLS is fed
///   (Y, F) through a causal low-pass at `estimate_cutoff_hz` (two first-order sections, each an
///   exponential average normalised by the weight of the inputs it has seen, so it is a weighted
///   mean of samples from the first one on). Any linear filter run over Y and F alike keeps
///   F_f = Y_f·θ exact, whatever the regressor; it removes the noise above the cutoff from Y, and
///   with it the bias. The residual tested stays the raw one (white, so the bound holds).
/// - the residual's variance depends on θ̂: −δY·θ̂ = −G(θ̂)·n_m, with n_m the noise of [s; α] and G
///   the Jacobian of Y·θ in them (WrenchMotionJacobian). While θ̂'s inertia is still near zero that
///   term is absent; a noise learned then is too small once θ̂ has converged. Hence the noise model
///   kFromSecondDifferences.
///
/// Noise model (`noise_model`):
/// - kFromSecondDifferences (the default): R(θ̂) = D^½·A·Σ_u·Aᵀ·D^½ with A = [1, −G(θ̂)], Σ_u the
///   12×12 noise covariance of u = [F; s; α] (s and α read back from Y, RegressorMotion) measured
///   from second differences, Σ_u = E[Δ²u·Δ²uᵀ]/6 (white noise gives 6·Σ_u; a signal sampled fast
///   against its bandwidth adds next to nothing; each channel clipped at 4 standard deviations so
///   that jumps such as a grasp do not count as noise), and D a per-channel scale, the mean of
///   r_c² / (A·Σ_u·Aᵀ)_cc, which absorbs what the model misses (coloured noise, gyro noise, which is
///   not modelled). Σ_u is a property of the sensors and is kept across restarts; D is learned like
///   Σ_F below. Needs heft's rigid regressor and a physical motion: regressors drawn independently
///   per sample (no bandwidth) make Δ²u all signal.
/// - kFromResiduals: R = Σ_F, the mean of r·rᵀ (the model of heft's first detector); right when
///   the regressor is exact, for any regressor and any motion.
///
/// The change time reported is not the alarm time but the maximum-likelihood change point within
/// the CUSUM run that raised the alarm (from the first sample after g was last 0): the k that
/// maximises the generalised likelihood ratio Σ_{i≥k} [½·z_i·(1 − 1/κ̂_k) − 3·ln κ̂_k] with the
/// inflation estimated from the samples after k, κ̂_k = max(κ, mean(z_k…z_n)/6). (The run's start
/// alone is biased early when a change falls inside a noise excursion of g.) On an alarm the
/// estimate restarts: a fresh RLS is fed the samples kept since that time in a ring buffer
/// (`buffer_samples`; a run longer than the buffer is searched and replayed only over the buffer),
/// and the change is classified once the restarted estimate has converged.
///
/// Phases after the start and after every restart:
/// 1. converging: no monitoring until at least `min_convergence_s` of samples (plus the estimate
///    filter's group delay, 20 ms at 10 Hz, so that as much information has reached it) and the estimate
///    predicts the wrench within a fraction of the noise, tr(W·Y·P·Yᵀ)/6 < `convergence_ratio`
///    (W = diag(1/σ_w²)), so the test never fires on the estimate's own start-up transient;
/// 2. calibrating (at the start, and after a restart when `recalibrate_after_change`): Σ_F (or D)
///    is the mean of r·rᵀ (or of the ratios above) over `calibration_s` of samples; after a restart
///    without recalibration the noise learned before the change is kept;
/// 3. monitoring: the CUSUM runs; Σ_F and D keep adapting as exponential averages with memory
///    `noise_memory_s` (0: frozen; Σ_u has the same memory), and the Σ_F and D of the run's start
///    are restored on an alarm, so the residuals of the change itself never enter the noise.
/// A change during phases 1–2 (about 1.3 s after a restart with the defaults) is not detected until
/// monitoring starts, and then only if the blended estimate still disagrees with the data.
///
/// Classification, when the restarted estimate has converged (masses m_b before, m_a after, with
/// their standard deviations from P): "empty" means |m − empty_mass| ≤ max(empty_mass_tolerance,
/// 4·σ_m). Empty before and not after: grasp; not empty before, empty after: release; neither empty
/// and |m_a − m_b| ≤ max(shift_mass_tolerance·m_b, 4·σ_Δm): shift (same object, moved: centre of
/// mass or inertia changed); neither empty otherwise: swap (another object); empty before and after:
/// other (e.g. a contact or a jump of the sensor offset).
///
/// Limitation: the test assumes white residuals, as from a log with logged motion derivatives (q̇
/// and q̈, or α) and no filter. Residuals through the zero-phase filter (derived derivatives) are
/// correlated over the filter's length, z's sums are then far from χ², and the bound fails: a
/// positions-only UR5e log of the hammer at nadeau-low (27-tap filter) raised 91 false alarms in
/// 120 s (2 when fed every 20th sample). Such logs need a correlation-aware statistic (not done).
///
/// Update is noexcept and allocation-free (the buffer and the event list are allocated by the
/// constructor); a rejected sample leaves the detector exactly as it was. A restart replays up to
/// `buffer_samples` filtered RLS updates within one call (about 1 µs each for N = 10).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/payload_change.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/sample_check.hpp"

namespace heft {

/// How the detector knows the covariance of the residual r = F − Y·θ̂ (file comment, "Noise model").
enum class ResidualNoiseModel {
  /// Σ = the mean of r·rᵀ over the calibration, then adapted: right when the regressor is exact (or
  /// its noise is negligible), whatever the regressor; assumes nothing about the motion.
  kFromResiduals,
  /// Σ(θ̂) = [1, −G(θ̂)]·Σ_u·[1, −G(θ̂)]ᵀ, Σ_u the noise of the wrench, the specific force and the
  /// angular acceleration measured from their second differences, G the Jacobian of Y·θ in the
  /// latter two; scaled per channel to the residuals. Follows the estimate, so a noisy regressor
  /// (sensor-frame logs) does not raise false alarms as the estimate converges. Needs heft's rigid
  /// regressor and a motion sampled fast against its bandwidth (not regressors drawn independently
  /// per sample).
  kFromSecondDifferences,
};

/// The Jacobian G of the wrench Y·θ (heft's rigid regressor, model/regressor.hpp) in the motion
/// [specific force s; angular acceleration α] at fixed ω: G = [m·1, −[m·c×]; [m·c×], I_o], I_o the
/// inertia about the sensor origin. Offset parameters (N = 16) do not enter.
template <int N>
Mat6 WrenchMotionJacobian(const ParamVector<N>& theta) noexcept;
/// [s; α] of the motion heft's rigid regressor Y (N = 10 or 16) was built from: s is the mass column
/// of the force rows, α the antisymmetric part of their first-moment block ([α×] + [ω×]²).
template <int N>
Vec6 RegressorMotion(const RegressorMatrix<N>& Y) noexcept;

struct ChangeDetectorOptions {
  /// Prior noise σ per channel [fx … tz] (N, N·m): the RLS weights until the noise is learned, and
  /// the scale of the noise floor. Their ratios matter, not their level.
  Vec6 channel_sigma = DefaultChannelSigma();
  double initial_covariance = 1e4;  ///< p₀ of every (re)started RLS (P₀ = p₀·1)
  double sample_rate_hz = 1000.0;   ///< converts every duration below to samples
  /// Mean time between false alarms the threshold is set for: h = ln(interval · rate) (Lorden's
  /// bound, see the file comment). The default, 10⁶ s (11.6 days), gives h = 20.7 at 1 kHz.
  double false_alarm_interval_s = 1e6;
  double design_inflation = 2.0;    ///< κ > 1: the residual covariance inflation the CUSUM is tuned for
  double min_convergence_s = 0.2;   ///< shortest converging phase
  double convergence_ratio = 0.05;  ///< converged when tr(W·Y·P·Yᵀ)/6 falls below this
  double calibration_s = 1.0;       ///< noise-learning phase (≥ 10 samples)
  bool recalibrate_after_change = true;  ///< learn the noise again after each restart
  double noise_memory_s = 30.0;     ///< time constant of the noise's adaptation while monitoring; 0: frozen
  /// Relative floor added to the learned noise: Σ_F + diag((noise_floor·channel_sigma)²), so that an
  /// ideal (noise-free) signal keeps a positive definite S.
  double noise_floor = 1e-3;
  std::size_t buffer_samples = 2000;  ///< samples kept for the restart (≥ 1)
  double empty_mass = 0.0;            ///< kg: the mass read when nothing is held (e.g. a gripper's)
  double empty_mass_tolerance = 0.005;  ///< kg
  double shift_mass_tolerance = 0.02;   ///< relative mass change still called a shift
  std::size_t max_events = 1024;        ///< events kept in events(); later ones are counted only
  /// Cutoff (Hz, −3 dB) of the causal low-pass in front of the detector's own estimate; 0: none;
  /// below half sample_rate_hz. See the file comment ("Noisy regressors"). Lower removes more of a
  /// noisy regressor's bias and keeps less of the excitation (the estimate just after a restart, by
  /// which a change is classified, is the first to lose); 10 Hz passes an arm's motion.
  double estimate_cutoff_hz = 10.0;
  /// Where the residual's covariance comes from (file comment, "Noise model").
  ResidualNoiseModel noise_model = ResidualNoiseModel::kFromSecondDifferences;
  SampleLimits limits;
};

/// One detected change.
template <int N>
struct ChangeEvent {
  double t = 0.0;             ///< estimated change time (s): the ML change point (file comment)
  double t_run_start = 0.0;   ///< the first sample of the CUSUM run that raised the alarm
  double t_alarm = 0.0;       ///< the sample at which g crossed h
  double t_classified = 0.0;  ///< when the restarted estimate converged (valid unless kind is kPending)
  PayloadChange kind = PayloadChange::kPending;
  ParamVector<N> theta_before = ParamVector<N>::Zero();  ///< estimate at the run's start
  ParamVector<N> theta_after = ParamVector<N>::Zero();   ///< restarted estimate when classified
  double mass_before = 0.0, mass_after = 0.0;            ///< kg (θ[kMass])
  double sigma_mass_before = 0.0, sigma_mass_after = 0.0;  ///< kg, from the estimates' covariances
  std::size_t samples_replayed = 0;  ///< buffered samples the restart was fed

  /// Saves or restores the event (io/state_archive.hpp).
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Value(t);
    ar.Value(t_run_start);
    ar.Value(t_alarm);
    ar.Value(t_classified);
    ar.Value(kind);
    ar.Value(theta_before);
    ar.Value(theta_after);
    ar.Value(mass_before);
    ar.Value(mass_after);
    ar.Value(sigma_mass_before);
    ar.Value(sigma_mass_after);
    ar.Value(samples_replayed);
  }
};

/// The detector's phase (see the file comment).
enum class DetectorPhase { kConverging, kCalibrating, kMonitoring };

/// What one Update did. `status` is kOk or the rejection reason (then nothing else happened).
struct [[nodiscard]] ChangeDetectorStep {
  UpdateStatus status = UpdateStatus::kOk;
  bool change_detected = false;    ///< an alarm at this sample (the estimate restarted)
  double change_t = 0.0;           ///< with change_detected: the change time (ChangeEvent::t), stored or not
  std::uint64_t change_index = 0;  ///< with change_detected: the change point's sample (ForEachBufferedSince)
  bool change_classified = false;  ///< the latest change was classified at this sample
};

/// Change detector and restarting estimator for N = 10 (inertial parameters) or N = 16 (plus
/// sensor offsets).
template <int N>
class ChangeDetector {
 public:
  /// @throws std::invalid_argument naming the option: a non-positive or non-finite channel sigma,
  /// initial covariance, rate, false-alarm interval (or one giving h ≤ 0), κ ≤ 1, a negative
  /// duration, convergence ratio ≤ 0, a calibration shorter than 10 samples, zero buffer_samples,
  /// negative tolerances or floor.
  explicit ChangeDetector(const ChangeDetectorOptions& options = {});

  /// One sample at time t (s; only reported): regressor Y and measured wrench F. Noexcept and
  /// allocation-free; a rejected sample (non-finite or out of range, or a numerical failure) leaves
  /// the detector unchanged.
  ChangeDetectorStep Update(double t, const RegressorMatrix<N>& Y, const Vec6& F) noexcept;

  /// The estimate of the payload since the last change.
  const RecursiveLeastSquares<N>& estimator() const noexcept { return rls_; }
  const ParamVector<N>& theta() const noexcept { return rls_.theta(); }
  DetectorPhase phase() const noexcept { return phase_; }
  /// The CUSUM statistic g after the last sample (0 unless monitoring).
  double statistic() const noexcept { return g_; }
  /// The largest g since monitoring last (re)started without an alarm, for reporting the margin.
  double max_statistic() const noexcept { return g_max_; }
  double threshold() const noexcept { return h_; }
  /// The last sample's z = rᵀ·S⁻¹·r (0 unless monitoring).
  double last_energy() const noexcept { return z_; }
  /// The wrench noise the detector uses (zero before the first calibration): with kFromResiduals
  /// the learned residual covariance, with kFromSecondDifferences the wrench's own noise, scaled.
  Mat6 noise_covariance() const noexcept;
  /// The residual's covariance for the estimate θ, as the test whitens it (floor and estimate
  /// uncertainty not included): with kFromResiduals the learned one, whatever θ.
  Mat6 ResidualCovariance(const ParamVector<N>& theta) const noexcept;
  /// kFromSecondDifferences: the measured noise covariance of [F (N, N·m); s (m/s²); α (rad/s²)].
  const Eigen::Matrix<double, 12, 12>& signal_noise_covariance() const noexcept { return signal_noise_; }
  /// kFromSecondDifferences: the per-channel scale learned from the residuals (1 before).
  const Vec6& noise_scale() const noexcept { return scale_; }
  /// Calls f(t, Y, F) for each buffered sample from the sample `from_index` on, oldest first: after
  /// an alarm, with the step's change_index, exactly the samples the detector's own restart replayed
  /// (the current one included). Allocation-free (f permitting).
  template <class Fn>
  void ForEachBufferedSince(std::uint64_t from_index, Fn&& f) const {
    const std::size_t cap = buffer_.size();
    const std::size_t first = (buffer_head_ + cap - buffer_count_) % cap;
    for (std::size_t i = 0; i < buffer_count_; ++i) {
      const Buffered& b = buffer_[(first + i) % cap];
      if (b.index >= from_index) f(b.t, b.Y, b.F);
    }
  }
  /// The detected changes, oldest first (at most max_events; see changes_detected()).
  const std::vector<ChangeEvent<N>>& events() const noexcept { return events_; }
  std::size_t changes_detected() const noexcept { return changes_detected_; }
  std::size_t samples_used() const noexcept { return samples_used_; }
  std::size_t samples_rejected() const noexcept { return samples_rejected_; }
  const ChangeDetectorOptions& options() const noexcept { return options_; }

  /// Saves or restores everything that changes per sample (io/state_archive.hpp): the current RLS
  /// (rebuilt on reading with the weights it was restarted with, then its state), phase, noise,
  /// CUSUM run, ring buffer and events. Restore into a detector built with the same options: the
  /// buffer and the event list are read into the storage the constructor allocated, so Update stays
  /// allocation-free afterwards. The members derived from the options (h_ … noise_floor_) are not saved.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("ChangeDetector");
    ar.Value(rls_sigma_);
    if constexpr (Archive::kReading) {
      ar.Expect((rls_sigma_.array() > 0.0).all() && rls_sigma_.allFinite(), "ChangeDetector: positive finite RLS sigmas");
      rls_ = RecursiveLeastSquares<N>(RlsOptions(rls_sigma_));
    }
    rls_.VisitState(ar);
    ar.Tag("ChangeDetector.filter");
    ar.Value(filter_);
    for (int s = 0; s < kFilterStages; ++s) {
      ar.Expect(filter_.weight[s] >= 0.0 && std::isfinite(filter_.weight[s]), "ChangeDetector: filter weights >= 0");
    }
    ar.Tag("ChangeDetector.phase");
    ar.Value(p_scale_);
    ar.Value(phase_);
    ar.Expect(phase_ == DetectorPhase::kConverging || phase_ == DetectorPhase::kCalibrating ||
                  phase_ == DetectorPhase::kMonitoring,
              "ChangeDetector: a known phase");
    ar.Value(phase_samples_);
    ar.Value(noise_);
    ar.Value(noise_sum_);
    ar.Value(scale_);
    ar.Value(scale_sum_);
    ar.Value(noise_known_);
    ar.Tag("ChangeDetector.signal_noise");
    ar.Value(signal_prev_[0]);
    ar.Value(signal_prev_[1]);
    ar.Value(signal_seen_);
    ar.Expect(signal_seen_ >= 0 && signal_seen_ <= 2, "ChangeDetector: 0 to 2 signals seen");
    ar.Value(signal_noise_);
    ar.Value(signal_noise_terms_);
    ar.Tag("ChangeDetector.cusum");
    ar.Value(g_);
    ar.Value(g_max_);
    ar.Value(z_);
    ar.Value(run_start_t_);
    ar.Value(run_start_index_);
    ar.Value(run_start_theta_);
    ar.Value(run_start_sigma_mass_);
    ar.Value(run_start_noise_);
    ar.Value(run_start_scale_);
    ar.Value(classification_pending_);
    ar.Tag("ChangeDetector.buffer");
    ar.FixedLength(buffer_);
    ar.Value(buffer_head_);
    ar.Value(buffer_count_);
    ar.Expect(buffer_head_ < buffer_.size() && buffer_count_ <= buffer_.size(),
              "ChangeDetector: buffer head and count within the buffer");
    ar.Value(next_index_);
    ar.Tag("ChangeDetector.events");
    ar.BoundedLength(events_, options_.max_events);
    ar.Value(changes_detected_);
    ar.Expect(changes_detected_ >= events_.size(), "ChangeDetector: at least as many changes as stored events");
    ar.Value(samples_used_);
    ar.Value(samples_rejected_);
  }

 private:
  struct Buffered {
    RegressorMatrix<N> Y;
    Vec6 F;
    std::uint64_t index;
    double t;
    double z;  // rᵀS⁻¹r while monitoring, else 0
    template <class Archive>
    void VisitState(Archive& ar) {
      ar.Value(Y);
      ar.Value(F);
      ar.Value(index);
      ar.Value(t);
      ar.Value(z);
    }
  };
  /// Y·P·Yᵀ with P = Λ⁻¹ of the current RLS (equilibrated Cholesky); false if Λ is not positive
  /// definite.
  bool PredictionCovariance(const RegressorMatrix<N>& Y, Mat6& YPYt) const noexcept;
  /// tr(W·Y·P·Yᵀ)/6 against the RLS's weights.
  double WeightedRatio(const Mat6& YPYt) const noexcept;
  double MassSigma() const noexcept;
  /// The maximum-likelihood change point among the buffered samples with index ≥ from_index (see
  /// the file comment); returns its index and writes its time to `t`.
  std::uint64_t ChangePoint(std::uint64_t from_index, double& t) const noexcept;
  void Restart(std::uint64_t from_index) noexcept;
  /// kFromSecondDifferences: A·Σ_u·Aᵀ with A = [1, −G(θ)] (the file comment), unscaled.
  Mat6 ModelCovariance(const ParamVector<N>& theta) const noexcept;
  /// D^½·M·D^½ with the learned per-channel scale D.
  Mat6 Scaled(const Mat6& model) const noexcept;
  void Classify(double t) noexcept;
  RecursiveLeastSquaresOptions RlsOptions(const Vec6& sigma) const noexcept;

  ChangeDetectorOptions options_;
  double h_ = 0.0;
  double llr_gain_ = 0.0;    // ½·(1 − 1/κ)
  double llr_offset_ = 0.0;  // 3·ln κ
  std::size_t min_convergence_samples_ = 0;
  std::size_t calibration_samples_ = 0;
  double noise_beta_ = 0.0;
  Mat6 noise_floor_ = Mat6::Zero();

  /// The causal low-pass in front of rls_: kFilterStages first-order sections over (Y, F).
  static constexpr int kFilterStages = 2;
  struct EstimateFilter {
    RegressorMatrix<N> Y[kFilterStages];  // each section's output
    Vec6 F[kFilterStages];
    double weight[kFilterStages] = {};  // Σ (1 − β)^j over the inputs so far; 0: empty
    EstimateFilter() noexcept {
      for (int s = 0; s < kFilterStages; ++s) {
        Y[s].setZero();
        F[s].setZero();
      }
    }
    template <class Archive>
    void VisitState(Archive& ar) {
      for (int s = 0; s < kFilterStages; ++s) {
        ar.Value(Y[s]);
        ar.Value(F[s]);
        ar.Value(weight[s]);
      }
    }
  };
  /// Writes the filter's next state for input (Y, F) to `next` (the output is its last stage).
  void FilterStep(const EstimateFilter& now, const RegressorMatrix<N>& Y, const Vec6& F,
                  EstimateFilter& next) const noexcept;

  RecursiveLeastSquares<N> rls_;
  EstimateFilter filter_;
  double filter_beta_ = 1.0;  // per-section smoothing factor; 1: no filter
  Vec6 rls_sigma_;           // the weights the current RLS uses
  double p_scale_ = 1.0;     // c
  DetectorPhase phase_ = DetectorPhase::kConverging;
  std::size_t phase_samples_ = 0;
  using Signal = Eigen::Matrix<double, 12, 1>;  // [F; s; α] of one sample
  Mat6 noise_ = Mat6::Zero();     // kFromResiduals: the learned residual covariance
  Mat6 noise_sum_ = Mat6::Zero();
  Vec6 scale_ = Vec6::Ones();     // kFromSecondDifferences: per-channel scale of the model
  Vec6 scale_sum_ = Vec6::Zero();
  bool noise_known_ = false;
  // kFromSecondDifferences: the last two signals, how many were seen (saturating at 2), the running
  // estimate Σ_u of their noise and the number of second differences in it.
  Signal signal_prev_[2] = {Signal::Zero(), Signal::Zero()};
  int signal_seen_ = 0;
  Eigen::Matrix<double, 12, 12> signal_noise_ = Eigen::Matrix<double, 12, 12>::Zero();
  std::uint64_t signal_noise_terms_ = 0;
  std::uint64_t signal_memory_ = 1;  // samples of Σ_u's exponential memory

  double g_ = 0.0, g_max_ = 0.0, z_ = 0.0;
  double run_start_t_ = 0.0;
  std::uint64_t run_start_index_ = 0;
  ParamVector<N> run_start_theta_ = ParamVector<N>::Zero();
  double run_start_sigma_mass_ = 0.0;
  Mat6 run_start_noise_ = Mat6::Zero();
  Vec6 run_start_scale_ = Vec6::Ones();
  bool classification_pending_ = false;

  std::vector<Buffered> buffer_;
  std::size_t buffer_head_ = 0;   // next slot to write
  std::size_t buffer_count_ = 0;
  std::uint64_t next_index_ = 0;  // index of the next accepted sample

  std::vector<ChangeEvent<N>> events_;
  std::size_t changes_detected_ = 0;
  std::size_t samples_used_ = 0;
  std::size_t samples_rejected_ = 0;
};

extern template class ChangeDetector<kNumInertialParams>;
extern template class ChangeDetector<kNumBiasedParams>;

}  // namespace heft
