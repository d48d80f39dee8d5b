#include "heft/estimation/parameter_kalman_filter.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <string>

#include "heft/inertia/inertial_parameters.hpp"
#include "option_checks.hpp"
#include "row_products.hpp"

namespace heft {

template <int N>
ParameterKalmanFilter<N>::ParameterKalmanFilter(const ParameterKalmanFilterOptions& options,
                                                const ParamVector<N>& initial_theta)
    : options_(options), theta0_(initial_theta) {
  const std::string who = "ParameterKalmanFilter: ";
  const ParameterProcessNoise& q = options.process_noise;
  const struct {
    const char* name;
    double value;
  } noises[] = {{"process_noise.mass", q.mass},
                {"process_noise.first_moment", q.first_moment},
                {"process_noise.inertia", q.inertia},
                {"process_noise.force_bias", q.force_bias},
                {"process_noise.torque_bias", q.torque_bias}};
  for (const auto& n : noises) {
    if (!(n.value >= 0.0) || !std::isfinite(n.value)) {
      throw std::invalid_argument(who + n.name + " must be non-negative and finite, got " + std::to_string(n.value));
    }
  }
  detail::CheckPriorAndChannelSigma(who.c_str(), options.initial_covariance, options.channel_sigma);
  if (!initial_theta.allFinite()) throw std::invalid_argument(who + "initial theta is not finite");
  q2_[kMass] = q.mass * q.mass;
  for (int i = kMcx; i <= kMcz; ++i) q2_[i] = q.first_moment * q.first_moment;
  for (int i = kIxx; i <= kIzz; ++i) q2_[i] = q.inertia * q.inertia;
  if constexpr (N == kNumBiasedParams) {
    for (int i = 0; i < 3; ++i) q2_[kNumInertialParams + i] = q.force_bias * q.force_bias;
    for (int i = 3; i < 6; ++i) q2_[kNumInertialParams + i] = q.torque_bias * q.torque_bias;
  }
  w_ = options.channel_sigma.cwiseAbs2().cwiseInverse();
  Reset();
}

template <int N>
void ParameterKalmanFilter<N>::Reset() noexcept {
  const double prior = 1.0 / options_.initial_covariance;
  state_.Reset(prior * ParamMatrix<N>::Identity(), prior * theta0_, theta0_);
}

template <int N>
UpdateStatus ParameterKalmanFilter<N>::Update(const RegressorMatrix<N>& Y, const Vec6& F, double dt) noexcept {
  UpdateStatus status = CheckSample<N>(Y, F, options_.limits);
  if (status == UpdateStatus::kOk && !(dt >= 0.0 && std::isfinite(dt))) status = UpdateStatus::kNumericalFailure;
  if (status != UpdateStatus::kOk) {
    state_.CountRejected();
    return status;
  }
  const Eigen::Matrix<double, N, 6> YtW = Y.transpose() * w_.asDiagonal();
  const ParamVector<N> g = (dt * q2_).cwiseSqrt();
  if (g.maxCoeff() > 0.0) {
    // Predict, P + G·G: Λ − (G·Λ)ᵀ·M⁻¹·(G·Λ) with M = 1 + G·Λ·G ≥ 1 (well conditioned), and
    // η = Λ·θ with θ of the state before the sample (solved here). Into temporaries; the state
    // changes only once the result is known good.
    (void)state_.Solve();
    const ParamMatrix<N>& info_now = state_.current_info();
    const ParamMatrix<N> GL = g.asDiagonal() * info_now;
    ParamMatrix<N> M = GL * g.asDiagonal();
    M.diagonal().array() += 1.0;
    detail::LltFactor<N> mllt;  // Eigen::LLT's factor without its L1 norm (information_solve.hpp)
    mllt.compute(0.5 * (M + M.transpose()));
    if (mllt.info() != Eigen::Success) {
      state_.CountRejected();
      return UpdateStatus::kNumericalFailure;
    }
    const ParamMatrix<N> Z = mllt.matrixL().solve(GL);
    ParamMatrix<N> info = info_now;
    info.noalias() -= Z.transpose() * Z;
    info = (0.5 * (info + info.transpose())).eval();
    ParamVector<N> eta;
    eta.noalias() = info * state_.theta();
    detail::AddProductInOrder(YtW, Y, info);  // info += YᵀW·Y
    eta.noalias() += YtW * F;
    return state_.CommitIfFinite(info, eta);
  }
  // No prediction: Λ ← Λ + YᵀWY, η ← η + YᵀWF, the solve waits for a reader.
  return state_.Accumulate(YtW, Y, F, 1.0, 0.0, theta0_);
}

template class ParameterKalmanFilter<kNumInertialParams>;
template class ParameterKalmanFilter<kNumBiasedParams>;

}  // namespace heft
