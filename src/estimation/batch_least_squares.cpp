#include "heft/estimation/batch_least_squares.hpp"

#include "row_products.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace heft {

namespace {

void RequirePositiveSigma(const Vec6& sigma) {
  for (int c = 0; c < 6; ++c) {
    if (!(sigma[c] > 0.0) || !std::isfinite(sigma[c])) {
      throw std::invalid_argument("channel_sigma[" + std::to_string(c) + "] must be positive and finite, got " +
                                  std::to_string(sigma[c]));
    }
  }
}

}  // namespace

template <int N>
BatchLeastSquares<N>::BatchLeastSquares(const BatchLeastSquaresOptions& options) : options_(options) {
  RequirePositiveSigma(options.channel_sigma);
  Reset();
}

template <int N>
void BatchLeastSquares<N>::Reset() noexcept {
  for (int c = 0; c < 6; ++c) {
    info_[c].setZero();
    rhs_[c].setZero();
  }
  sum_sq_.setZero();
  samples_used_ = 0;
  samples_rejected_ = 0;
}

template <int N>
UpdateStatus BatchLeastSquares<N>::Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
  const UpdateStatus status = CheckSample<N>(Y, F, options_.limits);
  if (status != UpdateStatus::kOk) {
    ++samples_rejected_;
    return status;
  }
  detail::AddRowProducts<N>(Y, F, info_, rhs_);
  for (int c = 0; c < 6; ++c) sum_sq_[c] += F[c] * F[c];
  ++samples_used_;
  return UpdateStatus::kOk;
}

template <int N>
ParamMatrix<N> BatchLeastSquares<N>::information() const noexcept {
  ParamMatrix<N> A = ParamMatrix<N>::Zero();
  for (int c = 0; c < 6; ++c) A += info_[c] / (options_.channel_sigma[c] * options_.channel_sigma[c]);
  return A;
}

template <int N>
ParamVector<N> BatchLeastSquares<N>::Estimate() const noexcept {
  ParamVector<N> b = ParamVector<N>::Zero();
  for (int c = 0; c < 6; ++c) b += rhs_[c] / (options_.channel_sigma[c] * options_.channel_sigma[c]);
  return SolveNormalEquations<N>(information(), b, options_.rank_tolerance).theta;
}

template <int N>
BatchSolution<N> BatchLeastSquares<N>::Solve() const {
  BatchSolution<N> out;
  out.samples = samples_used_;
  if (samples_used_ == 0) {
    out.excitation = AnalyzeExcitation<N>(ParamMatrix<N>::Zero(), options_.rank_tolerance);
    return out;
  }
  const double n = static_cast<double>(samples_used_);
  // Degrees of freedom per channel: the N parameters are shared by the 6 channels.
  const double dof = std::max(1.0, n - static_cast<double>(N) / 6.0);
  Vec6 sigma = options_.channel_sigma;
  // Without re-weighting one solve; with it, three rounds of noise estimation, then the final solve.
  const int solves = options_.reweight && samples_used_ >= static_cast<std::size_t>(2 * N) ? 4 : 1;
  ParamMatrix<N> A;
  NormalEquationSolution<N> sol;
  Vec6 rss;
  for (int solve = 0;; ++solve) {
    A.setZero();
    ParamVector<N> b = ParamVector<N>::Zero();
    for (int c = 0; c < 6; ++c) {
      const double w = 1.0 / (sigma[c] * sigma[c]);
      A += w * info_[c];
      b += w * rhs_[c];
    }
    sol = SolveNormalEquations<N>(A, b, options_.rank_tolerance);
    // Residual sum of squares per channel from the accumulators: Σ(F − yθ)² = ΣF² − 2θᵀΣyᵀF + θᵀ(Σyᵀy)θ.
    for (int c = 0; c < 6; ++c) {
      const double r = sum_sq_[c] - 2.0 * sol.theta.dot(rhs_[c]) + sol.theta.dot(info_[c] * sol.theta);
      rss[c] = std::max(r, 0.0);
    }
    if (solve + 1 == solves) break;
    for (int c = 0; c < 6; ++c) {
      // Floor: a noise-free channel would get an infinite weight; keep it finite and relative to
      // the channel's own magnitude.
      const double floor = 1e-9 * std::sqrt(sum_sq_[c] / n) + 1e-300;
      sigma[c] = std::max(std::sqrt(rss[c] / dof), floor);
    }
  }
  out.theta = sol.theta;
  out.channel_sigma = sigma;
  for (int c = 0; c < 6; ++c) out.residual_rms[c] = std::sqrt(rss[c] / n);
  // Covariance with the final weights: if σ̂ is right, (Σ YᵀWY)⁺ is the parameter covariance.
  out.covariance = sol.inverse;
  out.excitation = AnalyzeExcitation<N>(A, options_.rank_tolerance);
  out.solved = true;
  return out;
}

template class BatchLeastSquares<kNumInertialParams>;
template class BatchLeastSquares<kNumBiasedParams>;
template class BatchLeastSquares<kNumDriftParams>;  // --bias-drift (offset_drift.hpp)

}  // namespace heft
