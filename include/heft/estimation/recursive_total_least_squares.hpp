#pragma once
/// @file
/// Recursive (generalised) total least squares: errors in the regressor as well as in the wrench,
/// after Kubus, Kröger & Wahl, "On-line estimation of inertial parameters using a recursive total
/// least-squares approach", IROS 2008.
///
/// Why: the regressor Y(s, ω, α) is built from measured signals. Least squares treats Y as exact,
/// so noise in s, ω, α attenuates the estimate (errors in variables): noise of variance σ_α² on an
/// angular acceleration of variance var(α) scales the inertia estimate by ≈ 1/(1 + σ_α²/var(α)),
/// a bias that does not shrink with more samples.
///
/// The model. Per sample, the augmented 6×(N+1) matrix M = [Y  F] satisfies M_true·v = 0 with
/// v = [θ; −1]. The measured M = M_true + ΔM. With the channel weights W = diag(1/σ_F²) the
/// estimator accumulates (with forgetting λ, towards the prior like RecursiveLeastSquares)
///   A = Σ λ^(n−k)·M_kᵀ·W·M_k + A₀,        A₀ = p₀⁻¹·[1  θ₀]ᵀ[1  θ₀]   (the prior θ ≈ θ₀)
///   C = Σ λ^(n−k)·E[ΔM_kᵀ·W·ΔM_k]                                        (the noise's share of A)
/// Since E[A] = A_true + C and A_true·v = 0, v is the generalised eigenvector of (A, C) with the
/// smallest eigenvalue (≈ 1 when the noise levels are right): θ minimises vᵀAv / vᵀCv. This is
/// total least squares with the columns "scaled" by the noise: for a diagonal C it is TLS of
/// M·C^(−1/2) (Kubus's column scaling); here C is not diagonal, so the full C is used.
///
/// The noise model C (first order, derived in recursive_total_least_squares.cpp). With white,
/// mutually independent noise of std σ_s on each component of the specific force, σ_ω on ω, σ_α on
/// α, and σ_F on the wrench:
/// - Y is linear in s and α, so ΔY = Σ_j δs_j·Y(e_j, 0, 0) + Σ_j δα_j·Y(0, 0, e_j) exactly; their
///   shares of C are constant per sample: σ_s²·Σ_j Y(e_j,0,0)ᵀ·W·Y(e_j,0,0) (and the same for α).
/// - Y is quadratic in ω; to first order ΔY = Σ_j δω_j·∂Y/∂ω_j with ∂Y/∂ω_j = Σ_i ω_i·B_ij linear
///   in ω, so the ω share of C is σ_ω²·Σ_{i,l} (Σ_k ω_i·ω_l)·G_il with constant matrices G_il: the
///   estimator only accumulates the moments Σ ω·ωᵀ of the measured ω. Neglected: the second-order
///   term (mean −2σ_ω² on the [ω×]² entries, i.e. relative order σ_ω²/|ω|²) and the difference
///   between the measured and the true ω in the moments.
/// - The wrench's share is 6 per sample in the last diagonal entry (Σ_r w_r·σ_r² = 6); the bias
///   columns of the 16-parameter regressor carry no noise.
/// The weighting W is the wrench's only, not the full per-row residual variance; that keeps the
/// estimator consistent (E[A] − C = A_true for any fixed W) though not minimum-variance.
///
/// The update, far cheaper than an eigendecomposition per sample: A gets the rank-6 term, C its
/// count and ω moments, and v is refined by `iterations` steps of inverse iteration warm-started
/// from the previous v:  x = A⁻¹·C·v,  v ← x / (−x_N)  (one (N+1)×(N+1) Cholesky of the Jacobi-
/// equilibrated A, two triangular solves). The convergence ratio per step is λ₁/λ₂ of the pencil,
/// about 1/SNR of the weakest excited direction, so one step per sample tracks the eigenvector.
/// With all regressor sigmas zero, C ∝ e_N·e_Nᵀ and one step gives exactly the least-squares θ.
///
/// Input noise as it enters the regressor: for an IMU log whose α is derived from a filtered gyro
/// the noise is coloured and correlated with ω; the model above assumes white logged signals.

#include <cstddef>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/sample_check.hpp"

namespace heft {

struct RecursiveTotalLeastSquaresOptions {
  double forgetting = 1.0;          ///< λ ∈ (0, 1]; 1 = no forgetting. Memory ≈ 1/(1 − λ) samples.
  double initial_covariance = 1e4;  ///< p₀ of the prior θ ≈ θ₀ (as in RecursiveLeastSquares)
  Vec6 channel_sigma = DefaultChannelSigma();  ///< wrench noise σ per channel [fx … tz] (N, N·m)
  /// Noise σ of each component of the regressor's inputs: specific force (m/s²), angular velocity
  /// (rad/s), angular acceleration (rad/s²). All zero: the estimate is the least-squares one.
  double sigma_specific_force = 0.0;
  double sigma_angular_velocity = 0.0;
  double sigma_angular_acceleration = 0.0;
  int iterations = 1;  ///< inverse-iteration steps per sample, 1 … 10
  SampleLimits limits;
};

/// Recursive total least squares for N = 10 (inertial parameters) or N = 16 (plus sensor offsets).
template <int N>
class RecursiveTotalLeastSquares {
 public:
  /// @throws std::invalid_argument for λ outside (0, 1], a non-positive p₀ or channel sigma, a
  /// negative or non-finite input sigma, iterations outside 1 … 10, or a non-finite θ₀.
  explicit RecursiveTotalLeastSquares(const RecursiveTotalLeastSquaresOptions& options = {},
                                      const ParamVector<N>& initial_theta = ParamVector<N>::Zero());

  /// One sample: regressor Y (6×N) built from the measured motion (regressor.hpp) and the measured
  /// wrench F (N, N·m). The ω moments of the noise model are read from Y itself: the symmetric part
  /// of its force-row first-moment block is [ω×]² = ω·ωᵀ − |ω|²·1. Allocation-free and noexcept; a
  /// rejected sample (non-finite, out of range, or a solve that fails) leaves the state unchanged.
  [[nodiscard]] UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept;

  /// Back to θ₀ and the prior.
  void Reset() noexcept;

  const ParamVector<N>& theta() const noexcept { return theta_; }
  /// Covariance of θ, rescaled to the residuals: the sandwich H⁻¹·S·H⁻¹ with the bread
  /// H = A_θθ − μ·C_θθ (μ = vᵀAv / vᵀCv; ≈ Σ Y_trueᵀ·W·Y_true) and the meat
  /// S = Σ_{r,r'} w_r·w_r'·R̂_rr'·Σ_k y_kr·y_kr'ᵀ, where R̂ (6×6) is the covariance of the
  /// a-posteriori residuals Y·θ − F across the wrench rows, estimated from the residuals themselves
  /// (so the regressor noise's share, different per row and correlated across rows, is in it; the
  /// .cpp derives it). The sigmas then need be right only in their ratios (they set the estimate),
  /// not in their scale. Falls back to the bread A_θθ if H is not positive definite (weak
  /// excitation). Meant for λ = 1. Allocation-free, O(N³).
  ParamMatrix<N> covariance() const noexcept;
  /// μ = vᵀAv / vᵀCv, the smallest generalised eigenvalue: ≈ 1 − N/(6n) when the sigmas match the
  /// data, much larger when they underestimate the noise. 0 before the first sample.
  double noise_ratio() const noexcept;
  /// A, the (forgetting) augmented information matrix [Y F]ᵀW[Y F] plus the prior.
  const ParamMatrix<N + 1>& augmented_information() const noexcept { return info_; }
  /// C, the expected noise share of A (formed from the accumulated count and ω moments).
  ParamMatrix<N + 1> noise_matrix() const noexcept;
  std::size_t samples_used() const noexcept { return samples_used_; }
  std::size_t samples_rejected() const noexcept { return samples_rejected_; }
  const RecursiveTotalLeastSquaresOptions& options() const noexcept { return options_; }

  /// Saves or restores the estimate (io/state_archive.hpp): A, the count and ω moments, the row
  /// products, v, θ and the counts. θ₀, the options and what the constructor derives from them (A₀, C0, G) are not
  /// saved: restore into an estimator built with the same ones.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("RecursiveTotalLeastSquares");
    ar.Value(info_);
    ar.Value(count_);
    ar.Value(omega_moments_);
    Aug row_products[21];  // in M's column order (the storage permutes it)
    for (int p = 0; p < 21; ++p) row_products[p] = RowProduct(p);
    ar.Value(row_products);
    if constexpr (Archive::kReading) StoreRowProducts(row_products);
    ar.Value(v_);
    ar.Value(theta_);
    ar.Value(samples_used_);
    ar.Value(samples_rejected_);
  }

 private:
  using Aug = ParamMatrix<N + 1>;
  using AugVec = ParamVector<N + 1>;
  // C = count·C0 (+ 6·count at (N, N)) + Σ_{i≤l} Ω_il·G_il, with C0, G_il on parameters 0 … 9.
  void NoiseMatrixInto(double count, const Mat3& omega_moments, Aug& C) const noexcept;
  /// T_p = Σ λ^(n−k)·m_r·m_r'ᵀ of row pair p, in M's column order (from the permuted storage).
  Aug RowProduct(int p) const noexcept;
  /// Sets the row products from T_p in M's column order, and the row supports from their nonzeros.
  void StoreRowProducts(const Aug (&row_products)[21]) noexcept;

  RecursiveTotalLeastSquaresOptions options_;
  ParamVector<N> theta0_;
  double prior_info_;  // 1 / p₀
  Vec6 weight_;        // 1 / σ²
  Aug prior_;          // A₀
  Aug prior_forget_;   // (1 − λ)·A₀
  ParamMatrix<kNumInertialParams> noise_const_;  // C0: the s and α shares per sample
  ParamMatrix<kNumInertialParams> noise_omega_[6];  // σ_ω²·G_il for (i, l) = 00 01 02 11 12 22
  Aug info_;
  double count_ = 0.0;                  // Σ λ^(n−k)
  Mat3 omega_moments_ = Mat3::Zero();   // Σ λ^(n−k)·ω·ωᵀ
  // Σ λ^(n−k)·m_r·m_r'ᵀ for the 21 row pairs r ≤ r' of M = [Y F] (unweighted), in the order of
  // RowPairIndex: the residual covariance across rows and the sandwich's meat come from them.
  // Stored with M's columns permuted (kStorageOrder) so that each row of heft's regressor is
  // nonzero on one contiguous range, [row_first_[r], row_last_[r]] (every column row r has ever
  // been nonzero in since the reset): the per-sample update touches only those ranges, and only
  // the lower triangle of the six symmetric T_rr. Entries outside stay exactly 0, as the full
  // update leaves them; RowProduct gives back the full matrices, bit for bit.
  Aug row_products_[21];
  int row_first_[6], row_last_[6];
  AugVec v_;                            // [θ; −1]
  ParamVector<N> theta_;
  std::size_t samples_used_ = 0;
  std::size_t samples_rejected_ = 0;
};

extern template class RecursiveTotalLeastSquares<kNumInertialParams>;
extern template class RecursiveTotalLeastSquares<kNumBiasedParams>;

}  // namespace heft
