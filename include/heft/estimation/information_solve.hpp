#pragma once
/// @file
/// The state of an information-form estimator (RecursiveLeastSquares, ParameterKalmanFilter) with
/// its solve done when the estimate is read, not in every update.
///
/// The estimator accumulates the information matrix Λ and vector η per sample; θ = Λ⁻¹·η needs an
/// N×N Cholesky, which costs more than the accumulation itself. InformationSolve keeps two copies
/// of (Λ, η): the *solved* one, from which θ and the factor were last computed, and the *pending*
/// one, holding the samples accumulated since. Solve() factors the pending state: on success it
/// becomes the solved one; if it is not numerically positive definite (its Jacobi-equilibrated
/// Cholesky fails, or θ is not finite) the samples accumulated since the last solve are counted as
/// rejected and the state returns to the solved one, as if none of them had been fed. Solve runs
/// when anything is read (θ, P, Λ, the counts, the factor, a save) and after every
/// kMaxPendingSamples accumulated samples, so a numerical failure rejects at most that many samples
/// and a reader who reads after every sample sees exactly the per-sample semantics (each sample
/// that would make Λ indefinite rejected on its own). θ, P and the factor are those of the solved
/// state computed with the same arithmetic as an eager solve after each sample: bit-identical.
///
/// The const accessors may run the pending solve (the solved state, θ and the counts are mutable):
/// like the estimator's Update, they are not to be called concurrently from several threads on one
/// object. Everything is fixed-size: allocation-free and noexcept.

#include <Eigen/Cholesky>
#include <cstddef>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"

namespace heft::detail {

/// Eigen::LLT's factor and solves without its condition estimate: compute() runs the same in-place
/// factorisation Eigen::LLT::compute runs (llt_inplace::blocked, Eigen 3.4) and solve() the same two
/// triangular solves as Eigen::LLT::solve, so factor and solutions are Eigen::LLT's to the last bit
/// (test InformationSolve.LltFactorEqualsEigensLltBitForBit); what it leaves out is LLT::compute's
/// L1 norm of the matrix (for rcond(), which nothing here reads), a tenth of a 10×10 solve.
template <int N>
class LltFactor {
 public:
  template <class Expr>
  void compute(const Expr& a) noexcept {
    m_ = a;
    ok_ = Eigen::internal::llt_inplace<double, Eigen::Lower>::blocked(m_) == -1;
  }
  Eigen::ComputationInfo info() const noexcept { return ok_ ? Eigen::Success : Eigen::NumericalIssue; }
  /// L (the lower triangle of matrixLLT()).
  Eigen::TriangularView<const ParamMatrix<N>, Eigen::Lower> matrixL() const noexcept {
    return Eigen::TriangularView<const ParamMatrix<N>, Eigen::Lower>(m_);
  }
  const ParamMatrix<N>& matrixLLT() const noexcept { return m_; }
  /// (L·Lᵀ)⁻¹·b.
  template <class Rhs>
  typename Rhs::PlainObject solve(const Eigen::MatrixBase<Rhs>& b) const noexcept {
    typename Rhs::PlainObject x = b;
    matrixL().solveInPlace(x);
    Eigen::TriangularView<const typename ParamMatrix<N>::AdjointReturnType, Eigen::Upper>(m_.adjoint()).solveInPlace(x);
    return x;
  }

 private:
  ParamMatrix<N> m_ = ParamMatrix<N>::Identity();
  bool ok_ = true;
};

/// Λ = D⁻¹·L·Lᵀ·D⁻¹, the Cholesky factor L of the Jacobi-equilibrated D·Λ·D with D = diag(Λ)^(−1/2).
template <int N>
struct EquilibratedFactor {
  /// The factor of the identity: every member set, so that a factor never computed is copied and
  /// moved without reading indeterminate values (Eigen's LLT leaves its status unset until it
  /// factors: an estimator assigned before its first solve copied that status, UBSan's finding).
  EquilibratedFactor() noexcept : d(ParamVector<N>::Ones()) { llt.compute(ParamMatrix<N>::Identity()); }
  ParamVector<N> d;
  LltFactor<N> llt;
  /// Factors Λ; false if Λ is not numerically positive definite (or d is not finite).
  bool Compute(const ParamMatrix<N>& info) noexcept {
    d = info.diagonal().cwiseSqrt().cwiseInverse();
    llt.compute(d.asDiagonal() * info * d.asDiagonal());
    return llt.info() == Eigen::Success && d.allFinite();
  }
  /// θ = Λ⁻¹·η.
  ParamVector<N> Solve(const ParamVector<N>& eta) const noexcept {
    return d.asDiagonal() * llt.solve(d.asDiagonal() * eta);
  }
  /// P = Λ⁻¹, symmetrised.
  ParamMatrix<N> Inverse() const noexcept {
    ParamMatrix<N> P = d.asDiagonal() * llt.solve(ParamMatrix<N>::Identity()) * d.asDiagonal();
    return 0.5 * (P + P.transpose());
  }
};

template <int N>
class InformationSolve {
 public:
  /// Accumulated samples after which Update solves even if nobody reads (bounds what one numerical
  /// failure rejects).
  static constexpr std::size_t kMaxPendingSamples = 16;

  /// Starts from Λ, η with the estimate θ (not solved: θ₀ is given), no samples.
  void Reset(const ParamMatrix<N>& info, const ParamVector<N>& eta, const ParamVector<N>& theta) noexcept {
    solved_ = 0;
    info_[0] = info;
    eta_[0] = eta;
    theta_ = theta;
    pending_ = 0;
    factor_valid_ = false;
    samples_used_ = samples_rejected_ = 0;
  }

  /// The state the next sample is added to: the pending one if samples are pending, else the
  /// solved one (read it, then write the new state with Next()).
  const ParamMatrix<N>& current_info() const noexcept { return info_[pending_ > 0 ? 1 - solved_ : solved_]; }
  const ParamVector<N>& current_eta() const noexcept { return eta_[pending_ > 0 ? 1 - solved_ : solved_]; }
  /// The storage the new state is written to (the pending slot; it may be current_info() itself,
  /// so write it elementwise from the current state, or from temporaries). Commit() afterwards.
  ParamMatrix<N>& next_info() noexcept { return info_[1 - solved_]; }
  ParamVector<N>& next_eta() noexcept { return eta_[1 - solved_]; }
  /// One more accepted sample in next_info() / next_eta(); solves when kMaxPendingSamples are
  /// pending. Returns kOk, or kNumericalFailure if that solve failed (this sample rejected with the
  /// other pending ones).
  UpdateStatus Commit() noexcept {
    ++pending_;
    return pending_ >= kMaxPendingSamples ? Solve() : UpdateStatus::kOk;
  }
  /// Counts a sample rejected before it reached the state.
  void CountRejected() noexcept { ++samples_rejected_; }

  /// One sample with exponential forgetting λ ∈ (0, 1] towards the prior (P₀⁻¹ = prior_info·1, θ₀):
  ///   Λ ← λ·Λ + (1 − λ)·prior_info·1 + YᵀWY,   η ← λ·η + (1 − λ)·prior_info·θ₀ + YᵀWF
  /// (λ = 1: Λ + YᵀWY, η + YᵀWF), with YtW = Yᵀ·W. YᵀWY is summed over the six rows in order
  /// (coefficient-wise) into a temporary first, so that a sample that would make Λ or η not finite
  /// is rejected (counted, kNumericalFailure) before the state changes. Returns what Commit() does.
  UpdateStatus Accumulate(const Eigen::Matrix<double, N, 6>& YtW, const RegressorMatrix<N>& Y, const Vec6& F,
                          double lambda, double prior_info, const ParamVector<N>& theta0) noexcept {
    ParamMatrix<N> gram;
    gram.noalias() = YtW.lazyProduct(Y);
    ParamVector<N> rhs;
    rhs.noalias() = YtW * F;
    const ParamMatrix<N>& info = current_info();
    const ParamVector<N>& eta = current_eta();
    if (!rhs.allFinite() || !(lambda * info.diagonal() + gram.diagonal()).allFinite() ||
        !(lambda * eta + rhs).allFinite()) {
      CountRejected();
      return UpdateStatus::kNumericalFailure;
    }
    ParamMatrix<N>& next = next_info();  // may be `info` itself: written elementwise
    ParamVector<N>& next_e = next_eta();
    if (lambda < 1.0) {
      next = lambda * info;
      next.diagonal().array() += (1.0 - lambda) * prior_info;
      next += gram;
      next_e = lambda * eta + (1.0 - lambda) * prior_info * theta0;
      next_e += rhs;
    } else {
      next = info + gram;
      next_e = eta + rhs;
    }
    return Commit();
  }

  /// A new state the caller computed into temporaries (Λ, η): committed if both are finite, else
  /// the sample is rejected (counted, kNumericalFailure) and the state is unchanged.
  UpdateStatus CommitIfFinite(const ParamMatrix<N>& info, const ParamVector<N>& eta) noexcept {
    if (!info.allFinite() || !eta.allFinite()) {
      CountRejected();
      return UpdateStatus::kNumericalFailure;
    }
    next_info() = info;
    next_eta() = eta;
    return Commit();
  }

  /// Solves the pending state (see the file comment). kOk if nothing was pending.
  UpdateStatus Solve() const noexcept {
    if (pending_ == 0) return UpdateStatus::kOk;
    const int next = 1 - solved_;
    if (factor_.Compute(info_[next])) {
      const ParamVector<N> theta = factor_.Solve(eta_[next]);
      if (theta.allFinite()) {
        theta_ = theta;
        solved_ = next;
        samples_used_ += pending_;
        pending_ = 0;
        factor_valid_ = true;
        return UpdateStatus::kOk;
      }
    }
    samples_rejected_ += pending_;
    pending_ = 0;
    factor_valid_ = false;  // the factor computed was of the rejected state
    return UpdateStatus::kNumericalFailure;
  }

  /// θ of the solved state, after solving what is pending.
  const ParamVector<N>& theta() const noexcept {
    (void)Solve();
    return theta_;
  }
  /// Λ and η of the solved state, after solving what is pending.
  const ParamMatrix<N>& info() const noexcept {
    (void)Solve();
    return info_[solved_];
  }
  const ParamVector<N>& eta() const noexcept {
    (void)Solve();
    return eta_[solved_];
  }
  /// The factor of the solved Λ (computed now if it is not known, e.g. after Reset or a restore);
  /// nullptr if Λ is not numerically positive definite.
  const EquilibratedFactor<N>* factor() const noexcept {
    (void)Solve();
    if (!factor_valid_) {
      if (!factor_.Compute(info_[solved_])) return nullptr;
      factor_valid_ = true;
    }
    return &factor_;
  }
  /// P = Λ⁻¹ of the solved state (equilibrated, symmetrised; NaN if Λ is not positive definite).
  ParamMatrix<N> Covariance() const noexcept {
    const EquilibratedFactor<N>* f = factor();
    return f ? f->Inverse() : ParamMatrix<N>::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  std::size_t samples_used() const noexcept {
    (void)Solve();
    return samples_used_;
  }
  std::size_t samples_rejected() const noexcept {
    (void)Solve();
    return samples_rejected_;
  }

  /// Saves or restores Λ, η, θ and the counts of the solved state (solving what is pending first),
  /// in this order, without a tag (the estimator writes its own).
  template <class Archive>
  void Visit(Archive& ar) {
    (void)Solve();
    ar.Value(info_[solved_]);
    ar.Value(eta_[solved_]);
    ar.Value(theta_);
    ar.Value(samples_used_);
    ar.Value(samples_rejected_);
    if constexpr (Archive::kReading) factor_valid_ = false;
  }

 private:
  ParamMatrix<N> info_[2];
  ParamVector<N> eta_[2];
  mutable int solved_ = 0;
  mutable std::size_t pending_ = 0;
  mutable ParamVector<N> theta_;
  mutable EquilibratedFactor<N> factor_;
  mutable bool factor_valid_ = false;
  mutable std::size_t samples_used_ = 0;
  mutable std::size_t samples_rejected_ = 0;
};

}  // namespace heft::detail
