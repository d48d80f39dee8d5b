#pragma once
/// @file
/// Recursive weighted least squares with exponential or directional forgetting and a bounded
/// covariance, in information form.
///
/// With forgetting factor λ ∈ (0, 1], channel weights W = diag(1/σ²) and the prior (θ₀, P₀ = p₀·1),
/// each sample (Y, F) updates the information matrix Λ and vector η and solves for θ:
///   Λ ← λ·Λ + (1 − λ)·P₀⁻¹ + Yᵀ·W·Y,   η ← λ·η + (1 − λ)·P₀⁻¹·θ₀ + Yᵀ·W·F,   θ = Λ⁻¹·η
/// (starting from Λ = P₀⁻¹, η = P₀⁻¹·θ₀). θ minimises Σ_k λ^(n−k)·‖F_k − Y_k·θ‖²_W plus the prior,
/// the same estimate as the covariance-form recursion K = P·Yᵀ·(λ/W + Y·P·Yᵀ)⁻¹; with λ = 1 it is
/// exactly that recursion. The (1 − λ)·P₀⁻¹ term forgets towards the prior rather than towards
/// nothing, so Λ ≥ P₀⁻¹ always: the covariance P = Λ⁻¹ never exceeds P₀ (no wind-up when the
/// motion stops exciting a direction).
///
/// Why information form: the covariance form subtracts nearly equal matrices when P shrinks by many
/// orders of magnitude (here from p₀ = 10⁴ to ~10⁻¹⁰ within a few samples of a precise sensor) and
/// loses positive definiteness even in Joseph form; accumulating Λ only adds positive semidefinite
/// terms, and the solve is Jacobi-equilibrated (θ = D·(D·Λ·D)⁻¹·D·η with D = diag(Λ)^(−1/2)), so it
/// is as accurate as the batch solution.
///
/// When θ is solved: Update only accumulates Λ and η (exponential forgetting: one 6×N·N×6 product
/// per sample); θ = Λ⁻¹·η (one N×N Cholesky) is solved when it is read (theta(), covariance(),
/// information(), the counts, a save), by Solve(), and at least every 16 samples
/// (information_solve.hpp). θ and P are bit-identical to a solve after every sample. A sample that
/// would make Λ numerically indefinite (equilibrated Cholesky fails) is rejected when that solve
/// runs, together with the other samples since the previous solve (at most 16; exactly that one
/// sample when the estimate is read after every Update, or Solve() is called): the state returns
/// to the last solved one and they are counted in samples_rejected(), while Update returned kOk for
/// them. Directional forgetting and UpdateHuber need θ and P of the state before the sample, so
/// they solve in every Update.

#include <cstddef>
#include <string>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/information_solve.hpp"
#include "heft/estimation/sample_check.hpp"

namespace heft {

/// How λ < 1 forgets.
enum class ForgettingMode {
  /// Λ ← λ·Λ + (1 − λ)·P₀⁻¹ + YᵀWY: every direction is forgotten at the same rate, towards the prior.
  /// When the motion stops exciting a direction (a robot standing still), its information decays to
  /// P₀⁻¹ within a few 1/(1 − λ) samples: bounded by P₀, but P₀ is wide, so that direction's standard
  /// deviation climbs to the prior's.
  kExponential,
  /// Directional forgetting (the idea of Kulhavý 1987 and Bittanti, Bolzern & Campi 1990, there for
  /// one output; here for the six rows of a wrench): forget only what the new sample re-measures,
  ///   Λ ← Λ − (1 − λ)·Yᵀ(Y·P·Yᵀ)⁺·Y + YᵀWY,   η ← η − (1 − λ)·Yᵀ(Y·P·Yᵀ)⁺·Y·θ + YᵀWF,
  /// P = Λ⁻¹. Yᵀ(Y·P·Yᵀ)⁻¹Y is the information Λ holds about the sample's predicted wrench Y·θ; it lies
  /// in the row space of Y and never exceeds Λ (Cauchy–Schwarz in the P metric), so Λ stays positive
  /// definite and a direction the samples do not see (v with Y·v = 0) keeps its information. Along a
  /// direction that is seen every sample the information settles near (its per-sample information)
  /// / (1 − λ), as with exponential forgetting; so the memory is the same where there is data, and
  /// after a still period the covariance is what it was before it (no blow-up). The pseudo-inverse is
  /// taken in whitened units (W^½·Y·P·Yᵀ·W^½, eigenvalues below 1e-12 of the largest dropped), because a
  /// still sensor's regressor has rank 3. Cost: one N×N inverse and one 6×6 eigen-decomposition more
  /// per sample.
  kDirectional,
};
/// "exponential" or "directional".
const char* ToString(ForgettingMode mode) noexcept;
/// @throws std::invalid_argument naming the accepted values.
ForgettingMode ParseForgettingMode(const std::string& name);

struct RecursiveLeastSquaresOptions {
  double forgetting = 1.0;           ///< λ ∈ (0, 1]; 1 = no forgetting. Memory ≈ 1/(1 − λ) samples.
  ForgettingMode forgetting_mode = ForgettingMode::kExponential;  ///< how λ < 1 forgets
  double initial_covariance = 1e4;   ///< p₀: P₀ = p₀·1 (parameter units squared), also the bound on P
  Vec6 channel_sigma = DefaultChannelSigma();  ///< noise σ per channel [fx … tz] (N, N·m)
  SampleLimits limits;
};

/// Recursive least squares for N = 10 (inertial parameters) or N = 16 (plus sensor offsets).
template <int N>
class RecursiveLeastSquares {
 public:
  /// @throws std::invalid_argument for λ outside (0, 1], a non-positive p₀ or channel sigma, or a
  /// non-finite θ₀.
  explicit RecursiveLeastSquares(const RecursiveLeastSquaresOptions& options = {},
                                 const ParamVector<N>& initial_theta = ParamVector<N>::Zero());

  /// One sample: regressor Y (6×N) and measured wrench F (N, N·m). Allocation-free and noexcept; a
  /// rejected sample (non-finite, out of range, or one that would make Λ or η non-finite) leaves the
  /// state unchanged. kOk means accumulated: whether Λ stays positive definite is known when the
  /// next solve runs (the file comment); Update then returns kNumericalFailure if it ran that solve.
  [[nodiscard]] UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept;

  /// The same update with Huber down-weighting of outlying channels (contacts, bumps, spikes): with
  /// the a-priori residual e = F − Y·θ and its predicted std s_c = √(σ_c² + (Y·P·Yᵀ)_cc) (noise plus
  /// the estimate's own uncertainty, so the first samples, under the wide prior, are not taken for
  /// outliers), channel c's weight 1/σ_c² is multiplied by min(1, k/|e_c/s_c|): Huber's ψ(z)/z
  /// (Huber 1964), one pass per sample (an M-estimator RLS; the weights use the estimate before the
  /// sample). Channels within k std keep their full weight, so on clean data this is plain RLS but
  /// for the few beyond k (k = 2.5: 1.2 % of them, down-weighted in proportion). `huber_threshold`
  /// k ≤ 0 or not finite: exactly Update. Off unless called. Allocation-free (fixed-size; one extra
  /// O(N³) covariance per sample) and noexcept; rejects as Update does.
  [[nodiscard]] UpdateStatus UpdateHuber(const RegressorMatrix<N>& Y, const Vec6& F, double huber_threshold) noexcept;

  /// Back to θ₀, P₀.
  void Reset() noexcept;

  /// Solves θ for the samples accumulated since the last solve, now (reading anything does it too).
  /// kOk, or kNumericalFailure when Λ was not numerically positive definite: those samples are then
  /// rejected and counted, and the state is the last solved one (the file comment).
  UpdateStatus Solve() noexcept { return state_.Solve(); }

  /// θ = Λ⁻¹·η (solved now if samples are pending). The const accessors may solve: not for
  /// concurrent calls from several threads on one estimator.
  const ParamVector<N>& theta() const noexcept { return state_.theta(); }
  /// P = Λ⁻¹: the parameter covariance when channel_sigma is the true noise (and λ = 1).
  /// Allocation-free, O(N³) (the factor of the last solve is reused).
  ParamMatrix<N> covariance() const noexcept { return state_.Covariance(); }
  /// Λ, the (forgetting) information matrix including the prior.
  const ParamMatrix<N>& information() const noexcept { return state_.info(); }
  /// The equilibrated Cholesky factor of Λ (information_solve.hpp), for a caller that needs Y·P·Yᵀ
  /// without another factorisation; nullptr if Λ is not numerically positive definite.
  const detail::EquilibratedFactor<N>* factor() const noexcept { return state_.factor(); }
  std::size_t samples_used() const noexcept { return state_.samples_used(); }
  std::size_t samples_rejected() const noexcept { return state_.samples_rejected(); }
  const RecursiveLeastSquaresOptions& options() const noexcept { return options_; }

  /// Saves or restores the estimate (io/state_archive.hpp): Λ, η, θ and the counts (after solving
  /// what is pending). θ₀ and the options are not saved: restore into an estimator built with the
  /// same ones.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("RecursiveLeastSquares");
    state_.Visit(ar);
  }

 private:
  UpdateStatus UpdateWithWeights(const RegressorMatrix<N>& Y, const Vec6& F, const Vec6& weight) noexcept;

  RecursiveLeastSquaresOptions options_;
  ParamVector<N> theta0_;
  double prior_info_;  // 1 / p₀
  Vec6 weight_;        // 1 / σ²
  detail::InformationSolve<N> state_;
};

extern template class RecursiveLeastSquares<kNumInertialParams>;
extern template class RecursiveLeastSquares<kNumBiasedParams>;

}  // namespace heft
