#pragma once
/// @file
/// Static-pose calibration: the payload held still at a few poses (UR's payload wizard, a cell
/// engineer's "four poses"), each pose one row or many. At rest ω = α = 0 and the specific force is
/// s = −g_S, so the model reduces to gravity only,
///
///     f = m·s + b_f,        τ = (m·c) × s + b_τ,
///
/// and only the mass, the first moment m·c and the offsets b are determined; the inertia is not
/// (its regressor columns are zero). Nothing is filtered or differentiated.
///
/// Rows are grouped into poses as they arrive: a row whose specific force lies within
/// `pose_tolerance` of the current pose's mean joins it, any other starts a new pose. Each pose
/// contributes its mean (n rows: the mean wrench against the mean regressor, weight n), so noise in
/// the logged s within a pose is averaged, not fitted. The noise comes from the log itself:
/// - with enough rows per pose (pooled within-pose degrees of freedom ≥ min_within_dof) from the
///   scatter of each row's residual f − m·s, τ − m·c × s about its pose's mean (the wrench's and the
///   accelerometer's noise together); the pose means must then scatter about the fit as that noise
///   predicts (χ² test at 1 %); if they scatter more (drift, a cable, a pose that was not still),
///   the noise is taken from the pose means' residuals instead, as below;
/// - otherwise (one row per pose) from the pose means' residuals, pooled over the force channels and
///   over the torque channels, with 3K − rank degrees of freedom each (K poses). The standard
///   deviations are then scaled by t₀.₉₇₅(ν)/z₀.₉₇₅, so that value ± kZ95·std is the exact 95 %
///   Student-t interval for Gaussian noise.
/// Mass and offsets come from the force rows, m·c and the torque offsets from the torque rows, so
/// four poses whose gravity directions are not coplanar determine all ten (with offsets).

#include <cstddef>
#include <string>

#include "heft/core/status.hpp"
#include "heft/core/types.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/estimation/sample_check.hpp"

namespace heft {

struct StaticPoseOptions {
  /// m/s²: a row whose specific force differs from the current pose's mean by more than this starts
  /// a new pose (0.5 m/s² is about 3° of tilt; far above an accelerometer's noise).
  double pose_tolerance = 0.5;
  /// Pooled within-pose degrees of freedom from which the poses' own scatter gives the noise.
  std::size_t min_within_dof = 30;
  SampleLimits limits;
};

/// How the noise behind the covariance was measured.
enum class StaticNoiseSource {
  kWithinPoses,   ///< the scatter of the rows about their pose's mean
  kBetweenPoses,  ///< the pose means' residuals (one row per pose, or means that scatter beyond the within-pose noise)
  kNone,          ///< no degrees of freedom left: no covariance
};

/// The result of StaticPoseEstimator::Solve. θ in heft's order ([φ] or [φ; b]); its inertia part is
/// zero and undetermined (zero columns of information and covariance).
template <int N>
struct StaticPoseSolution {
  ParamVector<N> theta = ParamVector<N>::Zero();
  ParamMatrix<N> covariance = ParamMatrix<N>::Zero();   ///< of θ (t-scaled as in the file comment)
  ParamMatrix<N> information = ParamMatrix<N>::Zero();  ///< Σ n_k·Ȳ_kᵀ·W·Ȳ_k, W = diag(1/σ̂²) per row
  Vec6 channel_sigma = Vec6::Zero();  ///< per-row noise σ̂ per channel (N, N·m)
  Vec6 residual_rms = Vec6::Zero();   ///< RMS of every row's residual against the fit
  /// The per-row noise per channel from the rows' scatter about their pose's mean (the wrench's and
  /// the logged specific force's noise through the fit), whatever `noise` says; zero when the poses
  /// have fewer than min_within_dof within-pose degrees of freedom.
  Vec6 within_sigma = Vec6::Zero();
  std::size_t poses = 0;
  std::size_t samples = 0;
  std::size_t within_dof = 0;         ///< Σ (n_k − 1)
  int between_dof = 0;                ///< 6K − rank
  /// The pose means' χ² against the within-pose noise, per degree of freedom (NaN when not tested).
  double between_chi2_per_dof = 0.0;
  StaticNoiseSource noise = StaticNoiseSource::kNone;
  int force_dof = 0, torque_dof = 0;  ///< kBetweenPoses: the degrees of freedom of the two pooled σ̂
  int rank = 0;
  bool solved = false;                ///< false without samples
  ExcitationReport excitation;        ///< of `information`
  /// e.g. "static poses: 6 poses of 1000 rows; noise from the within-pose scatter (5994 dof), pose
  /// means consistent with it (chi2/dof 1.1)".
  std::string Describe() const;
};

/// The sufficient statistics of a set of poses (internal to StaticPoseEstimator).
template <int N>
struct StaticPoseSums {
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  ParamMatrix<N> A[6];  ///< per channel: Σ n_k·ȳ_kc·ȳ_kcᵀ
  ParamVector<N> b[6];  ///< Σ n_k·ȳ_kc·F̄_kc
  double e[6];          ///< Σ n_k·F̄_kc²
  Vec9 total;           ///< Σ over rows of z = [F; s]
  Mat9 within;          ///< pooled Σ (z − z̄_k)(z − z̄_k)ᵀ
  std::size_t rows;     ///< Σ n_k
  std::size_t within_dof;
  std::size_t poses;
};

/// Pose-mean least squares for N = 10 or 16 (with the six offsets). Constant memory.
template <int N>
class StaticPoseEstimator {
 public:
  /// @throws std::invalid_argument for a non-positive pose tolerance.
  explicit StaticPoseEstimator(const StaticPoseOptions& options = {});

  /// One row at rest: specific force s (m/s², sensor frame; −g_S) and the wrench F (heft's sign).
  /// Allocation-free; a non-finite or out-of-range row is rejected and changes nothing.
  [[nodiscard]] UpdateStatus Update(const Vec3& s, const Vec6& F) noexcept;

  /// Solves (allocates for the excitation report).
  StaticPoseSolution<N> Solve() const;

  /// N = 10 only: the same poses solved with the six offsets added, exactly as
  /// StaticPoseEstimator<16> fed the same rows would (the offsets' pose sums follow from Σ z and
  /// the row count, the regressor being linear in s). For the offset_missing check.
  StaticPoseSolution<kNumBiasedParams> SolveWithOffsets() const
    requires(N == kNumInertialParams);

  std::size_t samples_used() const noexcept { return samples_; }
  std::size_t samples_rejected() const noexcept { return rejected_; }
  /// Poses so far (the one still open included).
  std::size_t poses() const noexcept { return closed_ + (n_ > 0 ? 1 : 0); }
  const StaticPoseOptions& options() const noexcept { return options_; }

  /// Saves or restores the accumulators (io/state_archive.hpp).
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("StaticPoseEstimator");
    for (int c = 0; c < 6; ++c) {
      ar.Value(A_[c]);
      ar.Value(b_[c]);
      ar.Value(e_[c]);
    }
    ar.Value(total_);
    ar.Value(within_);
    ar.Value(within_dof_);
    ar.Value(closed_);
    ar.Value(n_);
    ar.Value(mean_);
    ar.Value(m2_);
    ar.Value(samples_);
    ar.Value(rejected_);
  }

 private:
  using Vec9 = typename StaticPoseSums<N>::Vec9;
  using Mat9 = typename StaticPoseSums<N>::Mat9;
  using Sums = StaticPoseSums<N>;
  /// Adds the open pose's mean and scatter to `sums`.
  void ClosePose(Sums& sums) const noexcept;
  /// The closed poses' sums with the open pose closed into them (the estimator is unchanged).
  Sums ClosedSums() const noexcept;
  void CloseOpenPose() noexcept;

  StaticPoseOptions options_;
  ParamMatrix<N> A_[6];   // per channel: Σ n_k·ȳ_kc·ȳ_kcᵀ over the closed poses
  ParamVector<N> b_[6];   // Σ n_k·ȳ_kc·F̄_kc
  double e_[6] = {0, 0, 0, 0, 0, 0};  // Σ n_k·F̄_kc²
  Vec9 total_ = Vec9::Zero();         // Σ z over the closed poses' rows
  Mat9 within_ = Mat9::Zero();        // pooled Σ (z − z̄_k)(z − z̄_k)ᵀ, z = [F; s]
  std::size_t within_dof_ = 0;
  std::size_t closed_ = 0;
  // The open pose (Welford): rows, mean and scatter of z = [F; s].
  std::size_t n_ = 0;
  Vec9 mean_ = Vec9::Zero();
  Mat9 m2_ = Mat9::Zero();
  std::size_t samples_ = 0;
  std::size_t rejected_ = 0;
};

extern template class StaticPoseEstimator<kNumInertialParams>;
extern template class StaticPoseEstimator<kNumBiasedParams>;

}  // namespace heft
