// Internal to RecursiveLeastSquares: its template definitions, instantiated for 10 parameters in
// recursive_least_squares.cpp and for 16 in recursive_least_squares_biased.cpp (one translation unit
// each, so that neither takes long to compile). Not installed.
#pragma once

#include "heft/estimation/recursive_least_squares.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

#include "option_checks.hpp"
#include "row_products.hpp"

namespace heft {

template <int N>
RecursiveLeastSquares<N>::RecursiveLeastSquares(const RecursiveLeastSquaresOptions& options,
                                                const ParamVector<N>& initial_theta)
    : options_(options), theta0_(initial_theta) {
  const char* who = "RecursiveLeastSquares: ";
  detail::CheckForgetting(who, options.forgetting);
  detail::CheckPriorAndChannelSigma(who, options.initial_covariance, options.channel_sigma);
  if (!initial_theta.allFinite()) throw std::invalid_argument("RecursiveLeastSquares: initial theta is not finite");
  prior_info_ = 1.0 / options.initial_covariance;
  weight_ = options.channel_sigma.cwiseAbs2().cwiseInverse();
  Reset();
}

template <int N>
void RecursiveLeastSquares<N>::Reset() noexcept {
  state_.Reset(prior_info_ * ParamMatrix<N>::Identity(), prior_info_ * theta0_, theta0_);
}

template <int N>
UpdateStatus RecursiveLeastSquares<N>::Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
  return UpdateWithWeights(Y, F, weight_);
}

template <int N>
UpdateStatus RecursiveLeastSquares<N>::UpdateHuber(const RegressorMatrix<N>& Y, const Vec6& F,
                                                   double huber_threshold) noexcept {
  if (!(huber_threshold > 0.0) || !std::isfinite(huber_threshold)) return UpdateWithWeights(Y, F, weight_);
  // A non-finite sample gives a non-finite z here (weights unchanged); UpdateWithWeights rejects it.
  const ParamMatrix<N> P = covariance();
  const Vec6 e = F - Y * theta();
  const Eigen::Matrix<double, 6, N> YP = Y * P;
  Vec6 weight = weight_;
  for (int c = 0; c < 6; ++c) {
    const double s2 = 1.0 / weight_[c] + YP.row(c).dot(Y.row(c));
    const double z = std::abs(e[c]) / std::sqrt(s2);
    if (std::isfinite(z) && z > huber_threshold) weight[c] *= huber_threshold / z;
  }
  return UpdateWithWeights(Y, F, weight);
}

template <int N>
UpdateStatus RecursiveLeastSquares<N>::UpdateWithWeights(const RegressorMatrix<N>& Y, const Vec6& F,
                                                         const Vec6& weight) noexcept {
  const UpdateStatus status = CheckSample<N>(Y, F, options_.limits);
  if (status != UpdateStatus::kOk) {
    state_.CountRejected();
    return status;
  }
  const double lambda = options_.forgetting;
  const Eigen::Matrix<double, N, 6> YtW = Y.transpose() * weight.asDiagonal();
  if (lambda < 1.0 && options_.forgetting_mode == ForgettingMode::kDirectional) {
    // Forget (1 − λ) of Yᵀ(Y·P·Yᵀ)⁺Y, the information about this sample's predicted wrench, in
    // whitened rows (the header). G = W^½·Y (with the prior weights: what is forgotten does not
    // depend on a Huber down-weighting of this sample). Needs θ and P of the state before the
    // sample: solved here (a failure there rejects the samples pending before this one).
    (void)state_.Solve();
    const detail::EquilibratedFactor<N>* factor = state_.factor();
    if (factor == nullptr) {
      state_.CountRejected();
      return UpdateStatus::kNumericalFailure;
    }
    const ParamMatrix<N> P = factor->Inverse();
    const ParamVector<N>& theta = state_.theta();
    const Vec6 root_w = weight_.cwiseSqrt();
    const Eigen::Matrix<double, 6, N> G = root_w.asDiagonal() * Y;
    const Mat6 S = G * P * G.transpose();
    const Eigen::SelfAdjointEigenSolver<Mat6> eig(0.5 * (S + S.transpose()));
    if (eig.info() != Eigen::Success || !S.allFinite()) {
      state_.CountRejected();
      return UpdateStatus::kNumericalFailure;
    }
    const double largest = eig.eigenvalues().maxCoeff();
    Vec6 inverse = Vec6::Zero();
    for (int i = 0; i < 6; ++i) {
      const double e = eig.eigenvalues()[i];
      if (largest > 0.0 && e > 1e-12 * largest) inverse[i] = 1.0 / e;
    }
    const Eigen::Matrix<double, N, 6> GtU = G.transpose() * eig.eigenvectors();
    const ParamMatrix<N> seen = GtU * inverse.asDiagonal() * GtU.transpose();
    // Into temporaries: the state changes only if the result is finite.
    ParamMatrix<N> info = state_.current_info() - (1.0 - lambda) * seen;
    ParamVector<N> eta = state_.current_eta() - (1.0 - lambda) * (seen * theta);
    detail::AddProductInOrder(YtW, Y, info);  // info += YᵀW·Y
    eta.noalias() += YtW * F;
    return state_.CommitIfFinite(info, eta);
  }
  // Exponential forgetting (or none): Λ ← λ·Λ + (1 − λ)·P₀⁻¹ + YᵀWY, η likewise; the solve waits
  // for a reader.
  return state_.Accumulate(YtW, Y, F, lambda, prior_info_, theta0_);
}

}  // namespace heft
