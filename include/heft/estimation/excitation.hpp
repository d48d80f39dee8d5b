#pragma once
/// @file
/// Which parameter directions a set of samples determines. Works on the information matrix
/// A = Σ Yᵀ W Y after Jacobi equilibration (A_s = D A D, D = diag(A)^(-1/2)), so that the answer
/// does not depend on the parameters' units: an eigenvalue λ of A_s with √(λ/λ_max) below a
/// tolerance is a direction the data did not excite.

#include <string>
#include <utility>
#include <vector>

#include "heft/core/types.hpp"

namespace heft {

/// Parameters of the linear offset drift model (offset_drift.hpp): [φ (10); b(t₀) (6); ḃ (6)].
inline constexpr int kNumDriftParams = kNumBiasedParams + kNumBiasParams;

/// Names of the parameters of an N-parameter model: the ten inertial parameters, then for N = 16
/// the six sensor offsets "bfx", "bfy", "bfz", "btx", "bty", "btz", for N = 22 also their drift
/// rates "bfx_rate" … "btz_rate".
const std::vector<std::string>& ParameterNames(int n);

/// One direction of parameter space, in equilibrated units.
struct ExcitationDirection {
  double relative_strength = 0.0;  ///< √(λ/λ_max) of the equilibrated information matrix, in [0, 1]
  /// The direction's largest components (name, weight), |weight| ≥ 0.2, largest first.
  std::vector<std::pair<std::string, double>> components;
  /// e.g. "Ixy (0.71) - Ixz (0.70), strength 3.2e-12".
  std::string Describe() const;
};

struct ExcitationReport {
  int size = 0;                     ///< number of parameters
  int rank = 0;                     ///< directions with strength above the rank tolerance
  double condition_number = 0.0;    ///< √(λ_max/λ_min) of the equilibrated information; inf if singular
  std::vector<ExcitationDirection> unexcited;  ///< strength below the rank tolerance
  std::vector<ExcitationDirection> weak;       ///< strength below the weak tolerance but above the rank one
  bool full_rank() const noexcept { return rank == size; }
  /// One line for a person: "all 10 directions excited (condition number 42.1)" or which are not.
  std::string Summary() const;
};

/// Default tolerances on √(λ/λ_max).
inline constexpr double kDefaultRankTolerance = 1e-7;
inline constexpr double kDefaultWeakTolerance = 1e-3;

/// Analyses the (symmetric, positive semidefinite) information matrix. Allocates; not for the
/// per-sample path.
template <int N>
ExcitationReport AnalyzeExcitation(const ParamMatrix<N>& information, double rank_tolerance = kDefaultRankTolerance,
                                   double weak_tolerance = kDefaultWeakTolerance);

/// The least-squares solution of the normal equations A·θ = b restricted to the excited
/// directions (θ has no component along an unexcited direction, in equilibrated units), and the
/// matching pseudo-inverse A⁺ (the covariance of θ when A is the information in units of 1/σ²).
template <int N>
struct NormalEquationSolution {
  ParamVector<N> theta = ParamVector<N>::Zero();
  ParamMatrix<N> inverse = ParamMatrix<N>::Zero();
  int rank = 0;
};

/// Solves A·θ = b in the excited subspace. Allocation-free (fixed-size eigen-decomposition).
template <int N>
NormalEquationSolution<N> SolveNormalEquations(const ParamMatrix<N>& A, const ParamVector<N>& b,
                                               double rank_tolerance = kDefaultRankTolerance) noexcept;

}  // namespace heft
