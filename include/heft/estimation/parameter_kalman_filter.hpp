#pragma once
/// @file
/// A Kalman filter on the payload parameters, for payloads (or sensor offsets) that change slowly.
///
/// State: the parameters θ (N = 10, or 16 with the sensor offsets), modelled as a random walk,
///   θ(t + dt) = θ(t) + w,   w ~ N(0, Q·dt),   Q = diag(q_i²)
/// with q_i the process-noise density of parameter i (its unit per √s). Measurement: F = Y·θ + e,
/// e ~ N(0, R), R = diag(channel_sigma²) = W⁻¹. Per sample, in information form (Λ = P⁻¹):
///   predict  P ← P + Q·dt, i.e. by Woodbury with G = (Q·dt)^(1/2) (diagonal, zeros allowed):
///            Λ ← Λ − Λ·G·(1 + G·Λ·G)⁻¹·G·Λ,   η ← Λ·θ        (skipped when Q·dt = 0)
///   update   Λ ← Λ + Yᵀ·W·Y,  η ← η + Yᵀ·W·F,  θ = Λ⁻¹·η     (Jacobi-equilibrated Cholesky)
/// This is the Kalman filter (the same θ and P as the covariance-form K = P·Yᵀ·S⁻¹ with the Joseph
/// update), written so that the update only adds positive semidefinite terms: the covariance form
/// in Joseph form, P shrinking from p₀ = 10⁴ to ~10⁻¹⁰ within a few samples, agreed with RLS only to
/// ~10⁻⁶ (0.3 std on early steps) in tests/estimation/kalman_filter_test.cpp, whereas this form
/// agrees to 10⁻¹² (see recursive_least_squares.hpp for the same reasoning). With Q = 0 it is
/// recursive least squares without forgetting (same θ₀, P₀ = p₀·1). Cost per sample: the RLS
/// update plus, with Q ≠ 0, one N×N Cholesky and two N×N products for the prediction.
///
/// When θ is solved: as in RecursiveLeastSquares (information_solve.hpp), θ = Λ⁻¹·η is solved when
/// read, by Solve(), or every 16 samples; bit-identical to a solve after every sample, and a state
/// that is not numerically positive definite rejects the samples since the last solve. With Q·dt ≠ 0
/// the prediction needs θ of the state before the sample, so such an Update solves first.
///
/// Choosing Q (scalar continuous-time picture): with process-noise density q and a measurement
/// information rate J (Σ y²/σ² per second) in a parameter's direction, the steady-state variance is
/// P = q/√J, the filter's time constant τ = 1/(q·√J), and a linear drift at rate r is followed with
/// a lag r·τ. So q trades memory (noise √P) against lag. Unlike forgetting RLS, Q acts per
/// parameter: a drifting offset can be tracked while mass and inertia keep their full memory.
///
/// Note: in a direction the motion does not excite, P grows by q²·dt per sample without bound
/// (a random walk is unobservable there); keep q = 0 for parameters that are not meant to drift.

#include <cstddef>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/information_solve.hpp"
#include "heft/estimation/sample_check.hpp"

namespace heft {

/// Process-noise densities per parameter block (each in the parameter's unit per √s; 0 = the
/// block is constant). The offsets' entries are used only with N = 16.
struct ParameterProcessNoise {
  double mass = 0.0;          ///< kg/√s
  double first_moment = 0.0;  ///< kg·m/√s, each of m·cx, m·cy, m·cz
  double inertia = 0.0;       ///< kg·m²/√s, each of the six inertia elements about So
  double force_bias = 0.0;    ///< N/√s, each force offset
  double torque_bias = 0.0;   ///< N·m/√s, each torque offset
};

struct ParameterKalmanFilterOptions {
  ParameterProcessNoise process_noise;  ///< q per block; all 0 = recursive least squares
  Vec6 channel_sigma = DefaultChannelSigma();  ///< measurement noise σ per channel [fx … tz] (N, N·m)
  double initial_covariance = 1e4;  ///< p₀: P₀ = p₀·1 (parameter units squared)
  SampleLimits limits;
};

/// Random-walk Kalman filter on the parameters, for N = 10 or N = 16.
template <int N>
class ParameterKalmanFilter {
 public:
  /// @throws std::invalid_argument for a negative or non-finite process noise, a non-positive p₀ or
  /// channel sigma, or a non-finite θ₀.
  explicit ParameterKalmanFilter(const ParameterKalmanFilterOptions& options = {},
                                 const ParamVector<N>& initial_theta = ParamVector<N>::Zero());

  /// One sample: regressor Y (6×N), measured wrench F (N, N·m), and the time dt (s) since the
  /// previous sample (the prediction step; dt = 0 for the first). Allocation-free and noexcept. A
  /// rejected sample leaves the state unchanged: a non-finite or out-of-range sample (as
  /// CheckSample), or a negative or non-finite dt, or an update that would make the state not
  /// finite (kNumericalFailure). Whether Λ stays positive definite is known at the next solve.
  [[nodiscard]] UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F, double dt) noexcept;

  /// Back to θ₀, P₀.
  void Reset() noexcept;

  /// Solves θ for the samples accumulated since the last solve, now (reading anything does it too);
  /// kNumericalFailure if Λ was not numerically positive definite: those samples are then rejected
  /// and counted, and the state is the last solved one (as RecursiveLeastSquares::Solve).
  UpdateStatus Solve() noexcept { return state_.Solve(); }

  /// θ = Λ⁻¹·η (solved now if samples are pending: the const accessors may solve, so they are not
  /// for concurrent calls from several threads on one filter).
  const ParamVector<N>& theta() const noexcept { return state_.theta(); }
  /// P = Λ⁻¹, the state covariance after the last update. Allocation-free, O(N³).
  ParamMatrix<N> covariance() const noexcept { return state_.Covariance(); }
  /// Λ, the information matrix after the last update.
  const ParamMatrix<N>& information() const noexcept { return state_.info(); }
  /// q_i², the diagonal of Q (parameter units squared per second).
  const ParamVector<N>& process_noise_variance() const noexcept { return q2_; }
  std::size_t samples_used() const noexcept { return state_.samples_used(); }
  std::size_t samples_rejected() const noexcept { return state_.samples_rejected(); }
  const ParameterKalmanFilterOptions& options() const noexcept { return options_; }

  /// Saves or restores the estimate (io/state_archive.hpp): Λ, η, θ and the counts (after solving
  /// what is pending). θ₀ and the options (and Q, W from them) are not saved: restore into a filter
  /// built with the same ones.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("ParameterKalmanFilter");
    state_.Visit(ar);
  }

 private:
  ParameterKalmanFilterOptions options_;
  ParamVector<N> theta0_;
  ParamVector<N> q2_;
  Vec6 w_;  // 1/σ²
  detail::InformationSolve<N> state_;
};

extern template class ParameterKalmanFilter<kNumInertialParams>;
extern template class ParameterKalmanFilter<kNumBiasedParams>;

}  // namespace heft
