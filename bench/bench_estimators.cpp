// ns per sample of the estimators' Update (batch, RLS, RTLS, Kalman filter, change detector), for 10 and 16
// parameters. The references in the same run: the plain information-form RLS step (below; the
// run ends with each estimator's ratio to it, bench_reference.hpp), one 6×N by N×6 product (the
// cheapest thing an update must at least do), and the full (N+1)×(N+1) generalised
// eigendecomposition that RTLS's per-sample inverse iteration replaces.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <random>
#include <vector>

#include "bench_reference.hpp"
#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/change_detection.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/recursive_total_least_squares.hpp"
#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/smooth_motion.hpp"

namespace {

template <int N>
struct Data {
  std::vector<heft::RegressorMatrix<N>> Y;
  std::vector<heft::Vec6> F;
  Data() {
    const heft::SmoothMotion trajectory;
    const heft::RigidPayload payload{1.2, heft::Vec3(0.01, -0.02, 0.07), heft::Vec3(4e-3, 3e-3, 2e-3).asDiagonal()};
    for (int k = 0; k < 1024; ++k) {
      const auto m = trajectory.Evaluate(k * 1e-3).motion();
      heft::RegressorMatrix<N> y;
      heft::Regressor<N>(m, y);
      Y.push_back(y);
      F.push_back(heft::PayloadWrench(payload, m));
    }
  }
};

/// The reference: the plainest information-form recursive least squares a competent engineer
/// writes with Eigen, written here for the comparison (not heft's code): accumulate Λ += YᵀWY and
/// η += YᵀWF, then solve Λ·θ = η with one Cholesky, every sample. No forgetting, no checks of the
/// sample, no equilibration, no rejection: the least a per-sample solve costs.
template <int N>
class ReferenceRlsStep {
 public:
  ReferenceRlsStep()
      : info_(1e-4 * heft::ParamMatrix<N>::Identity()),
        eta_(heft::ParamVector<N>::Zero()),
        w_(heft::DefaultChannelSigma().cwiseAbs2().cwiseInverse()) {}
  const heft::ParamVector<N>& Update(const heft::RegressorMatrix<N>& Y, const heft::Vec6& F) {
    info_.noalias() += Y.transpose() * w_.asDiagonal() * Y;
    eta_.noalias() += Y.transpose() * w_.asDiagonal() * F;
    theta_ = info_.llt().solve(eta_);
    return theta_;
  }

 private:
  heft::ParamMatrix<N> info_;
  heft::ParamVector<N> eta_, theta_;
  heft::Vec6 w_;
};

template <int N>
void BM_ReferenceRlsStep(benchmark::State& state) {
  const Data<N> d;
  ReferenceRlsStep<N> e;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto i = k++ & 1023;
    benchmark::DoNotOptimize(e.Update(d.Y[i], d.F[i]).data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReferenceRlsStep<10>);
BENCHMARK(BM_ReferenceRlsStep<16>);

// The ratios the recursive updates are held to, against the reference step of the same N (N = 10 with bounds).
[[maybe_unused]] const bool kRatios = heft::bench::CompareToReference("BM_RlsUpdate<10>", "BM_ReferenceRlsStep<10>", 0.5) &&
                     heft::bench::CompareToReference("BM_KalmanUpdate<10>", "BM_ReferenceRlsStep<10>", 1.0) &&
                     heft::bench::CompareToReference("BM_RtlsUpdate<10>", "BM_ReferenceRlsStep<10>", 2.0) &&
                     heft::bench::CompareToReference("BM_ChangeDetectorUpdate<10>", "BM_ReferenceRlsStep<10>", 2.0) &&
                     heft::bench::CompareToReference("BM_BatchUpdate<10>", "BM_ReferenceRlsStep<10>") &&
                     heft::bench::CompareToReference("BM_RlsUpdate<16>", "BM_ReferenceRlsStep<16>") &&
                     heft::bench::CompareToReference("BM_KalmanUpdate<16>", "BM_ReferenceRlsStep<16>") &&
                     heft::bench::CompareToReference("BM_RtlsUpdate<16>", "BM_ReferenceRlsStep<16>") &&
                     heft::bench::CompareToReference("BM_ChangeDetectorUpdate<16>", "BM_ReferenceRlsStep<16>");

template <int N>
void BM_BatchUpdate(benchmark::State& state) {
  const Data<N> d;
  heft::BatchLeastSquares<N> e;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto i = k++ & 1023;
    benchmark::DoNotOptimize(e.Update(d.Y[i], d.F[i]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BatchUpdate<10>);
BENCHMARK(BM_BatchUpdate<16>);

template <int N>
void BM_RlsUpdate(benchmark::State& state) {
  const Data<N> d;
  heft::RecursiveLeastSquaresOptions o;
  o.forgetting = 0.9995;
  heft::RecursiveLeastSquares<N> e(o);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto i = k++ & 1023;
    benchmark::DoNotOptimize(e.Update(d.Y[i], d.F[i]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RlsUpdate<10>);
BENCHMARK(BM_RlsUpdate<16>);

// Recursive total least squares: noise model on, one (default) or three inverse-iteration steps.
template <int N>
void BM_RtlsUpdate(benchmark::State& state) {
  const Data<N> d;
  heft::RecursiveTotalLeastSquaresOptions o;
  o.forgetting = 0.9995;
  o.sigma_specific_force = 0.05;
  o.sigma_angular_velocity = 0.01;
  o.sigma_angular_acceleration = 1.0;
  o.iterations = static_cast<int>(state.range(0));
  heft::RecursiveTotalLeastSquares<N> e(o);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto i = k++ & 1023;
    benchmark::DoNotOptimize(e.Update(d.Y[i], d.F[i]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RtlsUpdate<10>)->Arg(1)->Arg(3);
BENCHMARK(BM_RtlsUpdate<16>)->Arg(1)->Arg(3);

// Parameter Kalman filter: process noise on every block (the prediction runs), and none (= RLS).
template <int N>
void BM_KalmanUpdate(benchmark::State& state) {
  const Data<N> d;
  heft::ParameterKalmanFilterOptions o;
  if (state.range(0) != 0) o.process_noise = {1e-3, 1e-4, 1e-5, 0.02, 0.001};
  heft::ParameterKalmanFilter<N> e(o);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto i = k++ & 1023;
    benchmark::DoNotOptimize(e.Update(d.Y[i], d.F[i], 1e-3));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_KalmanUpdate<10>)->Arg(1)->Arg(0);
BENCHMARK(BM_KalmanUpdate<16>)->Arg(1)->Arg(0);

// The change detector (its RLS, the CUSUM, and with the defaults (1) the low-pass in front of its
// estimate and the noise model from second differences; 0: the former detector, noise learned
// from the residuals and no filter) on noisy samples of one payload.
template <int N>
void BM_ChangeDetectorUpdate(benchmark::State& state) {
  const Data<N> d;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<heft::Vec6> F = d.F;
  for (heft::Vec6& f : F) {
    for (int c = 0; c < 6; ++c) f[c] += (c < 3 ? 0.05 : 0.0025) * normal(rng);
  }
  heft::ChangeDetectorOptions o;
  if (state.range(0) == 0) {
    o.noise_model = heft::ResidualNoiseModel::kFromResiduals;
    o.estimate_cutoff_hz = 0.0;
  }
  heft::ChangeDetector<N> e(o);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto i = k & 1023;
    benchmark::DoNotOptimize(e.Update(1e-3 * static_cast<double>(k++), d.Y[i], F[i]));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["alarms"] = static_cast<double>(e.changes_detected());
}
BENCHMARK(BM_ChangeDetectorUpdate<10>)->Arg(0)->Arg(1);
BENCHMARK(BM_ChangeDetectorUpdate<16>)->Arg(0)->Arg(1);

template <int N>
void BM_ReferenceGeneralisedEigendecomposition(benchmark::State& state) {
  const Data<N> d;
  heft::RecursiveTotalLeastSquaresOptions o;
  o.sigma_specific_force = 0.05;
  o.sigma_angular_velocity = 0.01;
  o.sigma_angular_acceleration = 1.0;
  heft::RecursiveTotalLeastSquares<N> e(o);
  for (int i = 0; i < 1024; ++i) benchmark::DoNotOptimize(e.Update(d.Y[i], d.F[i]));
  const heft::ParamMatrix<N + 1> A = e.augmented_information(), C = e.noise_matrix();
  for (auto _ : state) {
    const Eigen::GeneralizedSelfAdjointEigenSolver<heft::ParamMatrix<N + 1>> ges(C, A);
    benchmark::DoNotOptimize(ges.eigenvectors().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReferenceGeneralisedEigendecomposition<10>);
BENCHMARK(BM_ReferenceGeneralisedEigendecomposition<16>);

template <int N>
void BM_ReferenceGramProduct(benchmark::State& state) {
  const Data<N> d;
  heft::ParamMatrix<N> A = heft::ParamMatrix<N>::Zero();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& y = d.Y[k++ & 1023];
    A.noalias() += y.transpose() * y;
    benchmark::DoNotOptimize(A.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReferenceGramProduct<10>);
BENCHMARK(BM_ReferenceGramProduct<16>);

}  // namespace
