#pragma once
/// @file
/// The surface the recursive estimators share — RecursiveLeastSquares, RecursiveTotalLeastSquares and
/// ParameterKalmanFilter — as a concept: what a caller that holds any one of them (the estimation
/// session holds one in a std::variant) reads and resets without knowing which. Their updates
/// differ (the Kalman filter takes the time step, RLS has a Huber-weighted one, RLS and the Kalman
/// filter solve when read) and stay with the caller.

#include <concepts>
#include <cstddef>

#include "heft/core/types.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/recursive_total_least_squares.hpp"

namespace heft {

/// E estimates N parameters recursively: θ after the samples so far, its covariance (each
/// estimator's own: see its header for what it is scaled to), the samples used and rejected, and a
/// reset to its prior; all noexcept.
template <class E, int N>
concept RecursiveEstimator = requires(E& e, const E& ce) {
  { ce.theta() }
  noexcept->std::same_as<const ParamVector<N>&>;
  { ce.covariance() }
  noexcept->std::same_as<ParamMatrix<N>>;
  { ce.samples_used() }
  noexcept->std::same_as<std::size_t>;
  { ce.samples_rejected() }
  noexcept->std::same_as<std::size_t>;
  { e.Reset() }
  noexcept;
};

static_assert(RecursiveEstimator<RecursiveLeastSquares<kNumInertialParams>, kNumInertialParams>);
static_assert(RecursiveEstimator<RecursiveLeastSquares<kNumBiasedParams>, kNumBiasedParams>);
static_assert(RecursiveEstimator<RecursiveTotalLeastSquares<kNumInertialParams>, kNumInertialParams>);
static_assert(RecursiveEstimator<RecursiveTotalLeastSquares<kNumBiasedParams>, kNumBiasedParams>);
static_assert(RecursiveEstimator<ParameterKalmanFilter<kNumInertialParams>, kNumInertialParams>);
static_assert(RecursiveEstimator<ParameterKalmanFilter<kNumBiasedParams>, kNumBiasedParams>);

}  // namespace heft
