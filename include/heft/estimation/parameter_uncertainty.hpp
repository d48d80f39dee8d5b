#pragma once
/// @file
/// How far to trust an estimate: standard deviations of the payload's mass, centre of mass and
/// inertia about the COM, from the parameter covariance by the delta method, and a parameter
/// covariance that is right even when the residuals are correlated.
///
/// Delta method: the payload quantities q = (m, c, I_Cm) are smooth functions of φ,
///   m = φ_m,   c = h/m,   I_Cm = I_So − (|h|²·1 − h·hᵀ)/m,
/// so Cov(q) ≈ G·Cov(φ)·Gᵀ with G = ∂q/∂φ at the estimate (PayloadQuantityJacobian, analytic).
///
/// The parameter covariance. (Σ YᵀWY)⁻¹ with W = diag(1/σ̂²) and σ̂ from the residuals (what
/// BatchLeastSquares::Solve returns) is right for white residuals. heft's residuals are not always
/// white: the zero-phase filter (derived α, --cutoff) averages neighbouring samples, so the residuals
/// of a filtered log are correlated over the filter's length and that covariance is too small by
/// about the filter length. BlockCovariance instead keeps the information and the right-hand side
/// of consecutive blocks of samples (blocks much longer than the correlation) and forms the
/// cluster-robust sandwich estimate
///   Cov(θ̂) = A⁺·(B/(B−1))·Σ_b s_b·s_bᵀ·A⁺,   s_b = Σ_b YᵀW(F − Y·θ̂)  (the block's score),
/// with A = Σ YᵀWY (Liang & Zeger 1986; for time series the "batch means" idea). It needs no model of
/// the noise, its correlation or its level, and reduces to the usual covariance for white noise.
/// Memory is fixed (up to kMaxBlocks blocks; when they are full, neighbours merge and the block
/// length doubles), so a log of any length streams through it.
///
/// Residuals correlated over more than a block (misfit that follows the motion, a drifting offset):
/// the blocks' scores are then correlated too, and the sum above misses their cross terms. The meat
/// is therefore the Newey–West (Bartlett-kernel) sum over the blocks' scores,
///   Σ_b s_b·s_bᵀ + Σ_{j=1}^{⌈S⌉−1} (1 − j/S)·Σ_b (s_b·s_{b+j}ᵀ + s_{b+j}·s_bᵀ),
/// with the bandwidth S (in blocks) chosen from the data by Andrews' AR(1) plug-in rule
/// (Andrews 1991, Econometrica 59(3), eq. 6.4 with the Bartlett constant 1.1447): S = 1.1447·(α·G)^⅓,
/// α = Σ_a 4ρ_a²/(1 − ρ_a)⁴ / Σ_a (1 + ρ_a)²/(1 − ρ_a)², ρ_a the lag-1 autocorrelation of the
/// blocks' influence on parameter a (A⁺·s_b, each component standardised), clipped to ±0.97, and S
/// at most G/2. White residuals give ρ ≈ 0 and S ≈ 1–2 (almost the plain sum); a drift over the log
/// gives ρ near 1 and S of tens of blocks, and the std grows with the misfit. The Student t factor
/// then uses ν = (G − 1)/max(1, 2S/3) degrees of freedom (the Bartlett estimate's variance, 4S/(3G)
/// of its square, matched to a χ²_ν/ν; Andrews 1991, section 3).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/estimation/excitation.hpp"

namespace heft {

/// z of the two-sided 95 % normal interval.
inline constexpr double kZ95 = 1.959963984540054;

/// The ten payload quantities q = (m, cx, cy, cz, I_Cm xx, xy, xz, yy, yz, zz) of φ.
/// @throws std::domain_error if m ≤ 0.
Vector10d PayloadQuantities(const Vector10d& phi);

/// The 97.5 % quantile of Student's t with `dof` degrees of freedom (exact for 1 and 2, Abramowitz &
/// Stegun 26.7.5 to 1/ν⁴ from 3 on: within 1e-5 of the tables from ν = 10, 4e-3 at ν = 3).
/// @throws std::invalid_argument if dof < 1.
double StudentT975(int dof);

/// ∂q/∂φ (10×10, rows as PayloadQuantities, columns in φ's order). @throws std::domain_error if m ≤ 0.
ParamMatrix<kNumInertialParams> PayloadQuantityJacobian(const Vector10d& phi);

/// Standard deviations (1σ) of the payload quantities; an interval is value ± kZ95·std.
struct PayloadUncertainty {
  bool available = false;         ///< false without a covariance or with m ≤ 0
  double mass = 0.0;              ///< kg
  Vec3 com = Vec3::Zero();        ///< m
  Mat3 inertia_com = Mat3::Zero();///< kg·m², element-wise (symmetric)
  std::optional<Vec6> bias;       ///< N, N·m, for the 16-parameter model
  /// Covariance of q (PayloadQuantities' order).
  ParamMatrix<kNumInertialParams> quantity_covariance = ParamMatrix<kNumInertialParams>::Zero();
  std::string source;             ///< how the parameter covariance was obtained, e.g. "block sandwich, 96 blocks"
};

/// How BlockCovariance::Covariance formed its estimate.
struct SandwichReport {
  int blocks = 0;
  double bandwidth = 0.0;  ///< the Bartlett bandwidth S (blocks); ≤ 1: the plain sum over blocks
  double dof = 0.0;        ///< degrees of freedom ν of the Student t factor
  double max_lag1 = 0.0;   ///< the largest lag-1 autocorrelation ρ_a of the blocks' influence
  /// ", Newey-West over S blocks, t with ν dof" when S > 1, else "".
  std::string Describe() const;
};

/// Delta-method standard deviations at θ (N = 10 or 16) from the covariance of θ (N×N).
/// Returns available = false when m ≤ 0 or the covariance is empty, wrong-sized or not finite.
PayloadUncertainty PropagateUncertainty(const Eigen::VectorXd& theta, const Eigen::MatrixXd& covariance,
                                        const std::string& source = "");

/// The log's first and second half weighed against each other (BlockCovariance::CompareHalves).
template <int N>
struct HalvesComparison {
  bool available = false;  ///< two or more blocks in each half and a direction both determine
  ParamVector<N> first = ParamVector<N>::Zero(), second = ParamVector<N>::Zero();  ///< each half's estimate
  std::size_t first_samples = 0, second_samples = 0;
  /// d = first − second against its covariance κ·(A₁⁻¹ + A₂⁻¹) over the directions both halves
  /// determine: χ² = dᵀ·M·d / κ with M = A₁·(A₁ + A₂)⁺·A₂ (the halves' information A₁, A₂ in
  /// series), κ the covariance's mean scale on A⁻¹ (tr(C·A)/rank A), dof the rank of M.
  double chi2 = 0.0;
  int dof = 0;
  /// first − second in the directions both halves determine (zero in the others).
  ParamVector<N> difference = ParamVector<N>::Zero();
  /// The χ² quantile at 1 − 10⁻⁴ for dof (Wilson–Hilferty); chi2 above it: the halves disagree.
  /// (On heft's 240 clean simulated logs chi2/dof has median 1.0, 99th percentile 2.5, largest 3.3
  /// at dof 10, where this threshold is 3.56: Diagnostics.NoneFiresOnTwoHundredFortyCleanSimulatedLogs.)
  double threshold = 0.0;
  bool Disagree() const noexcept { return available && chi2 > threshold; }
};

/// Streaming block accumulators for the cluster-robust (sandwich) parameter covariance (file
/// comment). Feed it the same samples the estimator took. N = 10 or 16.
template <int N>
class BlockCovariance {
 public:
  static constexpr int kMaxBlocks = 128;

  /// @param initial_block_samples first block length (samples); choose it several times the
  ///        residuals' correlation length (e.g. 4× the filter length). ≥ 1.
  /// @throws std::invalid_argument for 0. Allocates its fixed storage here, once.
  explicit BlockCovariance(std::size_t initial_block_samples = 16);

  /// Adds one sample. Allocation-free, noexcept; the caller passes only samples the estimator accepted.
  void Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept;
  /// Back to no samples and the initial block length, in the same storage. Allocation-free.
  void Reset() noexcept;

  /// Number of blocks holding samples (the last may be partial).
  int blocks() const noexcept;
  std::size_t samples() const noexcept { return samples_; }
  std::size_t block_samples() const noexcept { return block_length_; }

  /// The sandwich covariance of the weighted least-squares estimate θ with channel weights
  /// 1/channel_sigma² (θ should minimise that weighted cost, e.g. BatchSolution's θ and
  /// channel_sigma). The bread is the pseudo-inverse of SolveNormalEquations, so unexcited
  /// directions get zero variance, as in BatchSolution::covariance. Zero matrix without samples.
  /// With G blocks the meat (the Newey–West sum of the file comment) is scaled by
  /// G/(G−1)·(t₀.₉₇₅(ν)/z₀.₉₇₅)² (CR1 and Student's t with ν = G − 1 degrees of freedom for
  /// uncorrelated blocks, fewer with a wider bandwidth): value ± kZ95·std is then the t interval.
  /// `report`, if given, receives the bandwidth and ν.
  ParamMatrix<N> Covariance(const ParamVector<N>& theta, const Vec6& channel_sigma,
                            double rank_tolerance = kDefaultRankTolerance, SandwichReport* report = nullptr) const;

  /// The total information Σ YᵀWY with W = diag(1/channel_sigma²).
  ParamMatrix<N> Information(const Vec6& channel_sigma) const noexcept;

  /// The samples up to the block in which half of them is reached, against the rest: each half's
  /// weighted least-squares estimate (weights 1/channel_sigma², pseudo-inverse at rank_tolerance)
  /// and the χ² of their difference under `covariance`, the whole log's covariance of the
  /// estimate (HalvesComparison). A model that explains the log with the noise the covariance
  /// assumes gives χ² ~ χ²(dof); a payload that changed, an unmodelled force or lever arm or a
  /// drifting offset make the halves differ by more. Not available with fewer than four blocks, or
  /// when a parameter has no information at all (a column of zeros).
  HalvesComparison<N> CompareHalves(const Vec6& channel_sigma, const ParamMatrix<N>& covariance,
                                    double rank_tolerance = kDefaultRankTolerance) const;

  /// Fewest blocks for which heft uses the sandwich estimate (50, or 3·N if more): with fewer, the
  /// estimate of the meat matrix is too noisy and its intervals too short even with CR1 and t(G−1).
  /// Cameron & Miller 2015 (section VI) put the "few clusters" trouble below about 50; measured
  /// here (LogEstimation.MonteCarloCoverageBehindTheLowPassWithoutTheBlockSandwich, batch, 30
  /// blocks, CR1 and t): 89–94.5 % coverage of the 95 % intervals, against 91.5–95.5 % at 126.
  static constexpr int kMinBlocks = 3 * N > 50 ? 3 * N : 50;

  /// Saves or restores the blocks (io/state_archive.hpp). Restoring copies into the storage the
  /// constructor allocated (and checks its size), so Update stays allocation-free afterwards.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("BlockCovariance");
    ar.FixedLength(blocks_);
    ar.Value(current_);
    ar.Expect(current_ >= 0 && current_ < kMaxBlocks, "BlockCovariance: current block in [0, kMaxBlocks)");
    ar.Value(block_length_);
    ar.Expect(block_length_ >= 1, "BlockCovariance: block length >= 1");
    ar.Value(samples_);
  }

 private:
  struct Block {
    ParamMatrix<N> info[6];
    ParamVector<N> rhs[6];
    std::size_t count = 0;
    template <class Archive>
    void VisitState(Archive& ar) {
      ar.Value(info);
      ar.Value(rhs);
      ar.Value(count);
    }
  };
  std::vector<Block> blocks_;
  int current_ = 0;
  std::size_t initial_block_length_;
  std::size_t block_length_;
  std::size_t samples_ = 0;
};

extern template class BlockCovariance<kNumInertialParams>;
extern template class BlockCovariance<kNumBiasedParams>;
extern template class BlockCovariance<kNumDriftParams>;

}  // namespace heft
