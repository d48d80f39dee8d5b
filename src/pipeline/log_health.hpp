#pragma once
/// @file
/// What an estimation session watches in a log besides the estimate, and the diagnostics it draws
/// from it at the end (heft/estimation/diagnostics.hpp; docs/diagnostics.md lists the rules):
/// - per sample (LogHealthMonitor, allocation-free, noexcept): runs of exactly repeated readings,
///   values piled up at a channel's extreme, all-zero readings, the time steps, and the noise of
///   wrench and motion from their second differences;
/// - at the end (AddFitDiagnostics and the monitor's own): the sign of the data, the offsets a fit
///   without them leaves in the residuals, the residuals against the noise the log itself shows, and
///   how far the consistency projection moved.
/// Internal to the pipeline (estimation_session.cpp).

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/estimation/diagnostics.hpp"
#include "heft/estimation/estimation_result.hpp"

namespace heft {

/// The 12 signals whose noise the residual carries: the wrench (6) and the motion the regressor is
/// built from, specific force (3) and angular acceleration (3).
using NoiseSignal = Eigen::Matrix<double, 12, 1>;
using NoiseCovariance = Eigen::Matrix<double, 12, 12>;

/// The noise of a signal from its second differences: E[Δ²u·Δ²uᵀ]/6 (white noise gives 6·Σ_u; a
/// signal sampled fast against its band adds next to nothing), each channel clipped at kClip std
/// after kWarmup terms so that jumps (an impact, a step between poses) do not count. Push keeps the
/// sum Σ Δ²u·Δ²uᵀ (no division per sample); covariance() divides once. Feeds diagnostics only.
struct SecondDifferenceNoise {
  static constexpr std::size_t kWarmup = 50;
  static constexpr double kClip = 4.0;
  NoiseSignal prev[2] = {NoiseSignal::Zero(), NoiseSignal::Zero()};
  int seen = 0;
  std::size_t terms = 0;
  /// Σ Δ²u·Δ²uᵀ over the terms, on and below the diagonal (what is above it is not kept up).
  NoiseCovariance sum = NoiseCovariance::Zero();

  void Push(const NoiseSignal& u) noexcept;
  /// E[Δ²u·Δ²uᵀ]/6 (symmetric); zero before the first term.
  NoiseCovariance covariance() const noexcept {
    if (terms == 0) return NoiseCovariance::Zero();
    NoiseCovariance full = sum.selfadjointView<Eigen::Lower>();
    return full / (6.0 * static_cast<double>(terms));
  }

  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("SecondDifferenceNoise(sum)");
    ar.Value(prev[0]);
    ar.Value(prev[1]);
    ar.Value(seen);
    ar.Value(terms);
    ar.Value(sum);
  }
};

/// Per-sample statistics of a log. Every member is state (checkpointed by VisitState).
struct LogHealthMonitor {
  /// Runs of at least this many equal readings were what the former monitor reported; a run counts
  /// as stuck only when it is also far longer than the channel's own repeat rate explains (StuckRule).
  static constexpr std::size_t kStuckRun = 10;
  static constexpr int kRunBins = 40;  ///< run-length histogram: bin k holds runs of 2^k ≤ L < 2^(k+1)

  // Runs of exactly equal readings, per channel.
  double previous[6] = {0, 0, 0, 0, 0, 0};
  std::size_t run[6] = {0, 0, 0, 0, 0, 0};        ///< the current run, this sample included
  double t_run_start[6] = {0, 0, 0, 0, 0, 0};
  std::size_t repeats[6] = {0, 0, 0, 0, 0, 0};    ///< consecutive pairs with equal readings
  std::size_t runs_in_bin[6][kRunBins] = {};      ///< finished runs (L ≥ 2) by length bin
  std::size_t samples_in_bin[6][kRunBins] = {};
  std::size_t longest[6] = {0, 0, 0, 0, 0, 0};
  double longest_value[6] = {0, 0, 0, 0, 0, 0};
  double t_longest_start[6] = {0, 0, 0, 0, 0, 0};
  std::size_t all_zero = 0;
  std::size_t samples = 0;
  // The two highest and two lowest distinct values per channel and how often each was read.
  double top[6][2] = {}, bottom[6][2] = {};
  std::size_t top_count[6][2] = {}, bottom_count[6][2] = {};
  // Time steps.
  double period = 0.0;  ///< the median sample period the session measured (0: unknown)
  double last_t = 0.0;
  std::size_t steps = 0;
  std::size_t leaps = 0;         ///< steps above kLeapFactor periods
  double largest_step = 0.0;
  double t_largest_step = 0.0;   ///< the time of the sample after the largest step
  // Noise from second differences: of the samples the estimator takes ([F; s; α] read back from
  // the regressor), and behind the filter also of the raw readings ([wrench; s; α] as logged).
  SecondDifferenceNoise estimator_noise;
  SecondDifferenceNoise raw_noise;

  static constexpr double kLeapFactor = 10.0;  ///< a step this many median periods is a leap

  /// One raw reading (the wrench as in the log) at time t.
  void Reading(double t, const Vec6& wrench) noexcept;

  /// The channels (0..5) whose longest runs are far longer than chance explains, and of those the
  /// ones whose readings also pile up at the channel's extreme (saturation).
  struct Findings {
    bool stuck[6] = {false, false, false, false, false, false};
    bool saturated[6] = {false, false, false, false, false, false};
    std::size_t samples_in_runs[6] = {0, 0, 0, 0, 0, 0};
    std::size_t threshold[6] = {0, 0, 0, 0, 0, 0};  ///< the run length that counts as stuck
    double first_t = 0.0;
    bool any = false;
  };
  Findings Find() const noexcept;

  /// The former monitor's warnings (text kept for scripts) and the stuck, saturation and time
  /// diagnostics. `rows_skipped_for_time`: rows the reader refused for a time not after the previous.
  void Report(EstimationResult& result, std::size_t rows_skipped_for_time) const;

  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("LogHealthMonitor");
    ar.Value(previous);
    ar.Value(run);
    ar.Value(t_run_start);
    ar.Value(repeats);
    ar.Value(runs_in_bin);
    ar.Value(samples_in_bin);
    ar.Value(longest);
    ar.Value(longest_value);
    ar.Value(t_longest_start);
    ar.Value(all_zero);
    ar.Value(samples);
    ar.Value(top);
    ar.Value(bottom);
    ar.Value(top_count);
    ar.Value(bottom_count);
    ar.Value(period);
    ar.Value(last_t);
    ar.Value(steps);
    ar.Value(leaps);
    ar.Value(largest_step);
    ar.Value(t_largest_step);
    ar.Value(estimator_noise);
    ar.Value(raw_noise);
  }
};

/// The batch fit's residual r = F − Y·φ at fixed frequencies, accumulated per sample before φ is
/// known: the DFT is linear, so R(ω) = DFT(F)(ω) − DFT(Y)(ω)·φ. Samples are averaged over blocks of
/// kBlockSeconds (a low-pass far above the bins; averages of Y and F give the average residual), and
/// each block adds its averages times e^{−iω_k·t} at kBins frequencies f_k = kFirstHz + k·kStepHz.
/// The residual's mean is removed at the end (DFT of the block count e^{−iω_k·t}), so constant
/// offsets do not leak into the low bins. Fixed-size: Push is allocation-free and noexcept.
struct ResidualSpectrum {
  static constexpr int kBins = 160;
  static constexpr double kFirstHz = 0.5;
  static constexpr double kStepHz = 0.06;  ///< up to 10.04 Hz
  static constexpr double kBlockSeconds = 0.025;

  ResidualSpectrum() noexcept { Reset(); }  // Eigen's matrices are not zeroed by {}

  Regressor10 block_Y = Regressor10::Zero();
  Vec6 block_F = Vec6::Zero();
  double block_t = 0.0;   ///< Σ t of the open block
  double block_start = 0.0;
  std::size_t block_n = 0;
  double origin = 0.0;    ///< the first sample's time
  bool started = false;
  std::array<Regressor10, kBins> dY_re{}, dY_im{};
  std::array<Vec6, kBins> dF_re{}, dF_im{};
  std::array<double, kBins> dE_re{}, dE_im{};
  Regressor10 sum_Y = Regressor10::Zero();  ///< Σ over blocks of the block means
  Vec6 sum_F = Vec6::Zero();
  std::size_t blocks = 0;

  void Push(double t, const Regressor10& Y, const Vec6& F) noexcept;
  void Reset() noexcept;

  /// The strongest line of the residual that the rigid model cannot follow: at a bin where the
  /// residual's amplitude on channel c exceeds both `min_ratio`·noise[c] and the amplitude the fit
  /// itself predicts there. found = false when there is none (or fewer than 16 blocks).
  struct Line {
    bool found = false;
    int channel = 0;
    double frequency_hz = 0.0;
    double amplitude = 0.0;  ///< of the residual's line (N, N·m)
    double predicted = 0.0;  ///< of the fit's prediction at that frequency
  };
  Line StrongestUnexplainedLine(const Vector10d& phi, const Vec6& noise, double min_ratio) const noexcept;

  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("ResidualSpectrum");
    ar.Value(block_Y);
    ar.Value(block_F);
    ar.Value(block_t);
    ar.Value(block_start);
    ar.Value(block_n);
    ar.Value(origin);
    ar.Value(started);
    ar.Value(dY_re);
    ar.Value(dY_im);
    ar.Value(dF_re);
    ar.Value(dF_im);
    ar.Value(dE_re);
    ar.Value(dE_im);
    ar.Value(sum_Y);
    ar.Value(sum_F);
    ar.Value(blocks);
  }

 private:
  void CloseBlock() noexcept;
};

/// What the end-of-log checks of the fit need (estimation_session.cpp fills it from its batch
/// accumulators, which run for every method).
struct FitCheckInput {
  int parameters = 10;                 ///< 10, or 16 with offsets
  double wrench_sign = 1.0;
  Vector10d phi = Vector10d::Zero();   ///< the batch fit's unconstrained inertial parameters
  double sigma_mass = 0.0;             ///< its mass std (0: unknown)
  Vec6 residual_rms = Vec6::Zero();    ///< the batch fit's residuals
  /// Without offsets (parameters == 10): the same weighted fit with constant offsets added, its
  /// residuals and the offsets (heft's sign); unset when not computed.
  bool have_offset_fit = false;
  Vec6 offset_fit_rms = Vec6::Zero();
  Vec6 offsets = Vec6::Zero();
  Vec6 offset_std = Vec6::Zero();
  double offset_fit_mass = 0.0;
  /// The residual noise the log shows: √(A·Σ_u·Aᵀ)_cc with A = [1, −G(φ)], times √Σh² behind the
  /// filter; unset (zero) when too few samples.
  Vec6 noise = Vec6::Zero();
  bool have_noise = false;
  /// The motion's noise is in `noise` (false: α derived behind the filter, or a joint-space log's
  /// motion filtered: only the wrench's noise is, and the misfit test allows for more).
  bool motion_noise_measured = true;
  /// Where `noise` comes from, for the messages.
  const char* noise_source = "from its second differences";
  std::size_t samples = 0;
  /// Moving logs: the same fit with the specific force's sign flipped against the motion's (the
  /// mass and the torque rows' first moment negated): the geometric mean over the channels of its
  /// residual sum of squares over the plain fit's, and its mass; unset when not computed (static
  /// poses: no motion to compare with).
  bool have_flipped_fit = false;
  double flipped_rss_ratio = 1.0;
  double flipped_mass = 0.0;
  /// The residual spectrum's strongest line the rigid model cannot follow (ResidualSpectrum).
  ResidualSpectrum::Line unexplained_line;
};

/// A residual line this many times the channel's noise, above the fit's own prediction there, is a
/// resonance the rigid model cannot follow (the `swinging` diagnostic).
inline constexpr double kSwingingLineRatio = 2.0;

/// The wrench_sign, offset_missing, model_misfit, swinging and projection_large diagnostics (and the
/// channel noise used) into `result`.
void AddFitDiagnostics(const FitCheckInput& in, EstimationResult& result);

/// The residual noise per channel predicted from the signals' noise covariance for parameters φ.
Vec6 PredictedResidualNoise(const NoiseCovariance& noise, const Vector10d& phi) noexcept;

/// Σ(Δ²h)² of the zero-phase filter's impulse response (the cascade of three moving averages of
/// `length`, signal/zero_phase_filter.hpp): white noise of variance σ² has second differences of
/// variance σ²·Σ(Δ²h)² behind it (6σ² for length 1).
double MovingAverageCascadeSecondDifferenceGain(int length);

}  // namespace heft
