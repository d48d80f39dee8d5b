#pragma once
/// @file
/// Batch weighted least squares in information form. Each sample (Y, F) adds Y_cᵀY_c and Y_cᵀF_c
/// to fixed-size per-channel accumulators (c = fx … tz), so a log of any length streams through
/// constant memory, and the channel weights can be chosen after the data are in: Solve() estimates
/// each channel's noise from its residuals and re-weights (feasible generalised least squares).

#include <cstddef>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/estimation/sample_check.hpp"

namespace heft {

struct BatchLeastSquaresOptions {
  /// Prior noise standard deviations per channel [fx fy fz tx ty tz] (N, N·m): the weights of the
  /// first solve, and of every solve when `reweight` is false.
  Vec6 channel_sigma = DefaultChannelSigma();
  /// Estimate each channel's noise from the residuals and solve again with weights 1/σ̂² (3 passes
  /// over the accumulators, no pass over the data).
  bool reweight = true;
  double rank_tolerance = kDefaultRankTolerance;
  SampleLimits limits;
};

/// The result of BatchLeastSquares::Solve.
template <int N>
struct BatchSolution {
  ParamVector<N> theta = ParamVector<N>::Zero();       ///< parameters ([φ] or [φ; b])
  ParamMatrix<N> covariance = ParamMatrix<N>::Zero();  ///< (Σ YᵀWY)⁺ with W = diag(1/σ̂²)
  Vec6 channel_sigma = Vec6::Zero();  ///< noise σ̂ per channel used in the final weights
  Vec6 residual_rms = Vec6::Zero();   ///< root-mean-square residual per channel (N, N·m)
  ExcitationReport excitation;        ///< of the final weighted information matrix
  std::size_t samples = 0;
  bool solved = false;                ///< false when there are no samples
};

/// Batch least squares for N = 10 (inertial parameters) or N = 16 (plus sensor offsets).
template <int N>
class BatchLeastSquares {
 public:
  /// @throws std::invalid_argument if a channel sigma is not positive and finite.
  explicit BatchLeastSquares(const BatchLeastSquaresOptions& options = {});

  /// Adds one sample: regressor Y (6×N) and measured wrench F (N, N·m). Allocation-free; rejects a
  /// non-finite or out-of-range sample and then leaves the state exactly as it was.
  [[nodiscard]] UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept;

  /// Solves the normal equations (in the excited subspace; see excitation.hpp). Not on the
  /// per-sample path: allocates for the excitation report.
  BatchSolution<N> Solve() const;

  /// The estimate with the prior weights (no re-weighting, no report): allocation-free and cheap
  /// enough to call every few samples, e.g. for a trace.
  ParamVector<N> Estimate() const noexcept;

  /// Forgets every sample.
  void Reset() noexcept;

  std::size_t samples_used() const noexcept { return samples_used_; }
  std::size_t samples_rejected() const noexcept { return samples_rejected_; }
  const BatchLeastSquaresOptions& options() const noexcept { return options_; }
  /// The information matrix Σ YᵀWY with the prior weights.
  ParamMatrix<N> information() const noexcept;
  /// The accumulators of channel c (0..5): Σ y_cᵀy_c, Σ y_cᵀF_c, and Σ F_c² of every channel (for
  /// fits that extend this one, e.g. with constant offsets, without a second pass).
  const ParamMatrix<N>& channel_information(int c) const noexcept { return info_[c]; }
  const ParamVector<N>& channel_rhs(int c) const noexcept { return rhs_[c]; }
  const Vec6& channel_sum_squares() const noexcept { return sum_sq_; }

  /// Saves or restores the accumulators (io/state_archive.hpp); restore into an estimator built
  /// with the same options.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("BatchLeastSquares");
    ar.Value(info_);
    ar.Value(rhs_);
    ar.Value(sum_sq_);
    ar.Value(samples_used_);
    ar.Value(samples_rejected_);
  }

 private:
  BatchLeastSquaresOptions options_;
  ParamMatrix<N> info_[6];  // Σ Y_cᵀ Y_c, one per channel (row of Y)
  ParamVector<N> rhs_[6];   // Σ Y_cᵀ F_c
  Vec6 sum_sq_ = Vec6::Zero();  // Σ F_c²
  std::size_t samples_used_ = 0;
  std::size_t samples_rejected_ = 0;
};

extern template class BatchLeastSquares<kNumInertialParams>;
extern template class BatchLeastSquares<kNumBiasedParams>;
extern template class BatchLeastSquares<kNumDriftParams>;

}  // namespace heft
