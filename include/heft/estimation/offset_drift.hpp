#pragma once
/// @file
/// Sensor offsets that change over a log (a strain-gauge sensor warming up, creep): the test behind
/// the `offset_drift` diagnostic and the linear drift model of `--bias-drift`.
///
/// The test (ResidualTrend). The samples are kept in up to kMaxBins consecutive time bins (each the
/// sums Σ Y_c, Σ F_c, Σ t, one row set per channel c = fx … tz; when the bins are full, neighbours
/// merge and the bin length doubles), so a log of any length streams through fixed memory. For the
/// final estimate θ, each bin's mean residual r̄_b = (Σ F_c − Σ Y_c·θ)/n_b follows directly. Per
/// channel, a line r̄_b = a + s·(t̄_b − t̄) is fitted by least squares weighted with n_b; the
/// slope's std comes from the bins' own scatter about the line (so misfit and noise of any level
/// count, not a noise model), measured by successive differences (von Neumann's estimator: a smooth
/// drift of any shape, a warm-up curve, leaves the differences alone and so does not hide itself).
/// A channel drifts when its change over the log, D = s·span, is both significant
/// (|s|/std ≥ kDriftTStatistic) and beyond its noise: |D| ≥ the channel's residual RMS (a linear
/// drift of D alone has an RMS of D/√12, so this asks for a drift larger than the noise). The second
/// condition keeps slow misfit out: a residual that swings with the motion (a cable, errors in
/// variables) has a net trend well below its RMS unless the motion itself trends over the log.
///
/// The model (LinearOffsetDrift). b(t) = b + ḃ·(t − t_ref): six more columns (t − t₀)·I in the
/// regressor, 22 parameters [φ; b(t₀); ḃ] in weighted least squares with the block sandwich
/// covariance (both streamed, as for 10 and 16 parameters). Solve() re-expresses the solution at
/// t_ref, the mean time of the samples (where b and ḃ are uncorrelated), and hands the rest of heft
/// the 16 parameters [φ; b(t_ref)] with their covariance and their information with ḃ eliminated
/// (the Schur complement), so the consistency projection, the uncertainty and the identifiability
/// work on 16 parameters as for `--bias`.

#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/diagnostics.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/estimation/parameter_uncertainty.hpp"

namespace heft {

/// A drift is significant from this many std of its slope on. The successive-difference std is too
/// small where slow misfit correlates neighbouring bins (a filtered sensor-frame log's errors in
/// variables): at 5, one of the 240 clean logs of Diagnostics.NoneFiresOnTwoHundredFortyCleanSimulatedLogs
/// fired (t = 5.0); drifts worth naming stand far above (a 2 N warm-up at 32, the real turns' at 6–51).
inline constexpr double kDriftTStatistic = 8.0;

/// One channel's linear residual trend.
struct ResidualTrendChannel {
  double slope = 0.0;           ///< per s (N/s, N·m/s)
  double slope_std = 0.0;       ///< from the bins' scatter about the line (successive differences)
  double change = 0.0;          ///< slope × span: the drift over the log (N, N·m)
  double t_statistic = 0.0;     ///< slope / slope_std (0 when slope_std is 0)
  double lag1 = 0.0;            ///< lag-1 autocorrelation of the bins' scatter about the line
};

/// The trend test of every channel (ResidualTrend::Analyze).
struct ResidualTrendReport {
  bool available = false;  ///< at least ResidualTrend::kMinBins bins with samples
  int bins = 0;
  double span_s = 0.0;     ///< time from the first sample to the last
  std::array<ResidualTrendChannel, 6> channels{};
};

/// Streaming time bins of the residual sums (file comment). N = 10 or 16.
template <int N>
class ResidualTrend {
 public:
  static constexpr int kMaxBins = 64;
  static constexpr int kMinBins = 16;

  /// @param initial_bin_samples first bin length (samples); ≥ 1 (e.g. the sandwich's block length).
  /// @throws std::invalid_argument for 0.
  explicit ResidualTrend(std::size_t initial_bin_samples = 16);

  /// Adds one sample the estimator took. Allocation-free, noexcept.
  void Update(double t, const RegressorMatrix<N>& Y, const Vec6& F) noexcept;
  /// Back to no samples, in the same storage.
  void Reset() noexcept;
  std::size_t samples() const noexcept { return samples_; }
  int bins() const noexcept;

  /// The trend of the residual r = F − Y·θ − rate·(t − t_ref) of every channel (rate: a modelled
  /// drift, zero without one). Not on the per-sample path.
  ResidualTrendReport Analyze(const ParamVector<N>& theta, const Vec6& rate = Vec6::Zero(), double t_ref = 0.0) const;

  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("ResidualTrend");
    ar.Value(bins_);
    ar.Value(current_);
    ar.Expect(current_ >= 0 && current_ < kMaxBins, "ResidualTrend: current bin in [0, kMaxBins)");
    ar.Value(bin_length_);
    ar.Expect(bin_length_ >= 1, "ResidualTrend: bin length >= 1");
    ar.Value(samples_);
    ar.Value(t0_);
    ar.Value(t_last_);
  }

 private:
  struct Bin {
    ParamVector<N> sum_y[6];  // Σ Y_c
    Vec6 sum_f = Vec6::Zero();
    double sum_tau = 0.0;     // Σ (t − t0)
    std::size_t count = 0;
    template <class Archive>
    void VisitState(Archive& ar) {
      ar.Value(sum_y);
      ar.Value(sum_f);
      ar.Value(sum_tau);
      ar.Value(count);
    }
  };
  std::array<Bin, kMaxBins> bins_{};
  int current_ = 0;
  std::size_t initial_bin_length_;
  std::size_t bin_length_;
  std::size_t samples_ = 0;
  double t0_ = std::numeric_limits<double>::quiet_NaN();
  double t_last_ = std::numeric_limits<double>::quiet_NaN();
};

extern template class ResidualTrend<kNumInertialParams>;
extern template class ResidualTrend<kNumBiasedParams>;

/// Names of the wrench channels, "fx" … "tz".
const char* WrenchChannelName(int channel) noexcept;

/// The `offset_drift` diagnostic of `report` (a warning naming every drifting channel with its change
/// over the log, its significance and the channel's noise), or none. `residual_rms`: per channel, the
/// fit's residual RMS (the noise the change must exceed). `drift_modelled`: the estimate already has
/// the linear drift model (the remedy then is the warm-up, not the model). `wrench_sign` turns the
/// change into the raw reading's sign.
std::vector<Diagnostic> OffsetDriftDiagnostics(const ResidualTrendReport& report, const Vec6& residual_rms,
                                               bool drift_modelled, double wrench_sign = 1.0);

/// The linear offset drift of --bias-drift (file comment).
class LinearOffsetDrift {
 public:
  /// @param batch_options weights and limits, as the 16-parameter batch estimator's.
  /// @param initial_block_samples the block sandwich's first block length.
  LinearOffsetDrift(const BatchLeastSquaresOptions& batch_options, std::size_t initial_block_samples);

  /// One sample (Y with the six offset columns); the drift columns are added here. Allocation-free.
  [[nodiscard]] UpdateStatus Update(double t, const Regressor16& Y, const Vec6& F) noexcept;
  void Reset() noexcept;
  std::size_t samples_used() const noexcept { return batch_.samples_used(); }

  struct Solution {
    Vector16d theta = Vector16d::Zero();                       ///< [φ; b(t_ref)], heft's sign
    ParamMatrix<kNumBiasedParams> covariance = ParamMatrix<kNumBiasedParams>::Zero();  ///< of theta
    /// The information of theta with ḃ eliminated, in units of 1/information_unit² (relative weights).
    ParamMatrix<kNumBiasedParams> information = ParamMatrix<kNumBiasedParams>::Zero();
    double information_unit = 1.0;
    Vec6 rate = Vec6::Zero();      ///< ḃ, per s, heft's sign
    Vec6 rate_std = Vec6::Zero();  ///< its std
    double t_ref = 0.0;            ///< s, the log's time at which theta's offsets hold
    Vec6 channel_sigma = Vec6::Zero();
    Vec6 residual_rms = Vec6::Zero();
    ExcitationReport excitation;   ///< of `information` (the 16 parameters, ḃ eliminated)
    std::string covariance_source;
    bool sandwich = false;         ///< the covariance is the block sandwich
    std::size_t samples = 0;
  };
  /// Not on the per-sample path. `solved` samples: Solution::samples > 0.
  Solution Solve() const;

  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("LinearOffsetDrift");
    ar.Value(batch_);
    ar.Value(blocks_);
    ar.Value(t0_);
    ar.Value(sum_tau_);
  }

 private:
  BatchLeastSquares<kNumDriftParams> batch_;
  BlockCovariance<kNumDriftParams> blocks_;
  RegressorMatrix<kNumDriftParams> Y_;  // per-sample scratch
  double t0_ = std::numeric_limits<double>::quiet_NaN();
  double sum_tau_ = 0.0;
};

}  // namespace heft
