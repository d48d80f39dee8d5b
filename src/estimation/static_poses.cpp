#include "heft/estimation/static_poses.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/spatial/so3.hpp"

namespace heft {

namespace {

/// The regressor at rest (ω = α = 0): force rows [s, 0, 0], torque rows [0, −[s×], 0], and the
/// identity on the offsets for N = 16.
template <int N>
RegressorMatrix<N> StaticRegressor(const Vec3& s) noexcept {
  RegressorMatrix<N> Y = RegressorMatrix<N>::Zero();
  Y.template block<3, 1>(0, kMass) = s;
  Y.template block<3, 3>(3, kMcx) = -Skew(s);
  if constexpr (N == kNumBiasedParams) Y.template rightCols<kNumBiasParams>().setIdentity();
  return Y;
}

/// The 99 % quantile of χ² with ν degrees of freedom (Wilson & Hilferty 1931: within 1 % of the
/// tables from ν = 3 on).
double ChiSquare99(int dof) {
  const double v = dof;
  const double k = 2.0 / (9.0 * v);
  const double x = 1.0 - k + 2.326347874 * std::sqrt(k);
  return v * x * x * x;
}

bool IsForceParameter(int i) noexcept {
  return i == kMass || (i >= kNumInertialParams && i < kNumInertialParams + 3);
}

}  // namespace

template <int N>
StaticPoseEstimator<N>::StaticPoseEstimator(const StaticPoseOptions& options) : options_(options) {
  if (!(options.pose_tolerance > 0.0) || !std::isfinite(options.pose_tolerance)) {
    throw std::invalid_argument("static poses: the pose tolerance must be positive, got " +
                                std::to_string(options.pose_tolerance));
  }
  for (int c = 0; c < 6; ++c) {
    A_[c].setZero();
    b_[c].setZero();
  }
}

template <int N>
UpdateStatus StaticPoseEstimator<N>::Update(const Vec3& s, const Vec6& F) noexcept {
  if (!F.allFinite()) {
    ++rejected_;
    return UpdateStatus::kNonFiniteWrench;
  }
  if (!s.allFinite()) {
    ++rejected_;
    return UpdateStatus::kNonFiniteRegressor;
  }
  if (F.cwiseAbs().maxCoeff() > options_.limits.max_abs_wrench) {
    ++rejected_;
    return UpdateStatus::kWrenchOutOfRange;
  }
  if (s.cwiseAbs().maxCoeff() > options_.limits.max_abs_regressor) {
    ++rejected_;
    return UpdateStatus::kRegressorOutOfRange;
  }
  if (n_ > 0 && (s - mean_.template tail<3>()).norm() > options_.pose_tolerance) CloseOpenPose();
  Vec9 z;
  z << F, s;
  ++n_;
  const Vec9 delta = z - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_.noalias() += delta * (z - mean_).transpose();
  ++samples_;
  return UpdateStatus::kOk;
}

template <int N>
void StaticPoseEstimator<N>::ClosePose(Sums& sums) const noexcept {
  if (n_ == 0) return;
  const double n = static_cast<double>(n_);
  const RegressorMatrix<N> Y = StaticRegressor<N>(mean_.template tail<3>());
  for (int c = 0; c < 6; ++c) {
    const ParamVector<N> y = Y.row(c).transpose();
    const double f = mean_[c];
    sums.A[c].noalias() += n * y * y.transpose();
    sums.b[c].noalias() += n * f * y;
    sums.e[c] += n * f * f;
  }
  sums.total += n * mean_;
  sums.rows += n_;
  sums.within += 0.5 * (m2_ + m2_.transpose());
  sums.within_dof += n_ - 1;
  ++sums.poses;
}

template <int N>
typename StaticPoseEstimator<N>::Sums StaticPoseEstimator<N>::ClosedSums() const noexcept {
  Sums sums;
  for (int c = 0; c < 6; ++c) {
    sums.A[c] = A_[c];
    sums.b[c] = b_[c];
    sums.e[c] = e_[c];
  }
  sums.total = total_;
  sums.rows = samples_ - n_;
  sums.within = within_;
  sums.within_dof = within_dof_;
  sums.poses = closed_;
  ClosePose(sums);
  return sums;
}

template <int N>
void StaticPoseEstimator<N>::CloseOpenPose() noexcept {
  const Sums sums = ClosedSums();
  for (int c = 0; c < 6; ++c) {
    A_[c] = sums.A[c];
    b_[c] = sums.b[c];
    e_[c] = sums.e[c];
  }
  total_ = sums.total;
  within_ = sums.within;
  within_dof_ = sums.within_dof;
  closed_ = sums.poses;
  n_ = 0;
  mean_.setZero();
  m2_.setZero();
}

namespace {

/// Pose-mean least squares on the sums of the file comment's model (static_poses.hpp).
template <int N>
StaticPoseSolution<N> SolveSums(const StaticPoseSums<N>& sums, const StaticPoseOptions& options) {
  StaticPoseSolution<N> out;
  const std::size_t samples = sums.rows;
  out.poses = sums.poses;
  out.samples = samples;
  out.within_dof = sums.within_dof;
  if (samples == 0) return out;
  out.solved = true;

  const auto information = [&](const Vec6& sigma) {
    ParamMatrix<N> A = ParamMatrix<N>::Zero();
    for (int c = 0; c < 6; ++c) A += sums.A[c] / (sigma[c] * sigma[c]);
    return A;
  };
  const auto solve = [&](const Vec6& sigma) {
    ParamVector<N> rhs = ParamVector<N>::Zero();
    for (int c = 0; c < 6; ++c) rhs += sums.b[c] / (sigma[c] * sigma[c]);
    return SolveNormalEquations<N>(information(sigma), rhs);
  };
  // Σ n_k·(F̄_kc − ȳ_kc·θ)²: the pose means' residuals.
  const auto between_rss = [&](const ParamVector<N>& th, int c) {
    return std::max(0.0, sums.e[c] - 2.0 * th.dot(sums.b[c]) + th.dot(sums.A[c] * th));
  };
  // Σ over rows of (r − r̄_k)², r = F − B(θ)·s: the rows' residuals about their pose's mean.
  const auto within_rss = [&](const ParamVector<N>& th) {
    Eigen::Matrix<double, 6, 9> L = Eigen::Matrix<double, 6, 9>::Zero();
    L.template leftCols<6>().setIdentity();
    L.template block<3, 3>(0, 6) = -th[kMass] * Mat3::Identity();
    L.template block<3, 3>(3, 6) = -Skew(Vec3(th.template segment<3>(kMcx)));
    return Vec6((L * sums.within * L.transpose()).diagonal().cwiseMax(0.0));
  };
  const auto floored = [](Vec6 var) {
    const double floor = 1e-24 * var.maxCoeff() + 1e-300;
    return Vec6(var.cwiseMax(floor).cwiseSqrt());
  };

  // The first solve weighs force and torque rows equally within each group (the groups share no
  // parameter, so only the ratios inside a group matter).
  Vec6 sigma = DefaultChannelSigma();
  NormalEquationSolution<N> sol = solve(sigma);
  // Ranks of the force-row and torque-row parameters (m, b_f; m·c, b_τ).
  ParamMatrix<N> A_force = sums.A[0] + sums.A[1] + sums.A[2];
  ParamMatrix<N> A_torque = sums.A[3] + sums.A[4] + sums.A[5];
  const int rank_force = SolveNormalEquations<N>(A_force, ParamVector<N>::Zero()).rank;
  const int rank_torque = SolveNormalEquations<N>(A_torque, ParamVector<N>::Zero()).rank;
  out.rank = rank_force + rank_torque;
  const int K = static_cast<int>(sums.poses);
  out.between_dof = 6 * K - out.rank;
  out.between_chi2_per_dof = std::numeric_limits<double>::quiet_NaN();

  bool within = false;
  if (sums.within_dof >= options.min_within_dof) {
    const double dof = static_cast<double>(sums.within_dof);
    for (int pass = 0; pass < 3; ++pass) {
      sigma = floored(within_rss(sol.theta) / dof);
      sol = solve(sigma);
    }
    within = true;
    if (out.between_dof > 0) {
      double chi2 = 0.0;
      for (int c = 0; c < 6; ++c) chi2 += between_rss(sol.theta, c) / (sigma[c] * sigma[c]);
      out.between_chi2_per_dof = chi2 / out.between_dof;
      within = chi2 <= ChiSquare99(out.between_dof);
    }
  }
  ParamMatrix<N> covariance;
  if (within) {
    out.noise = StaticNoiseSource::kWithinPoses;
    covariance = SolveNormalEquations<N>(information(sigma), ParamVector<N>::Zero()).inverse;
  } else {
    sigma = DefaultChannelSigma();
    sol = solve(sigma);
    out.force_dof = 3 * K - rank_force;
    out.torque_dof = 3 * K - rank_torque;
    if (out.force_dof > 0 && out.torque_dof > 0) {
      out.noise = StaticNoiseSource::kBetweenPoses;
      const double rss_f = between_rss(sol.theta, 0) + between_rss(sol.theta, 1) + between_rss(sol.theta, 2);
      const double rss_t = between_rss(sol.theta, 3) + between_rss(sol.theta, 4) + between_rss(sol.theta, 5);
      Vec6 var;
      var << Vec3::Constant(rss_f / out.force_dof), Vec3::Constant(rss_t / out.torque_dof);
      sigma = floored(var);
      sol = solve(sigma);  // the same θ (the groups are decoupled), with the measured weights
      covariance = SolveNormalEquations<N>(information(sigma), ParamVector<N>::Zero()).inverse;
      // value ± kZ95·std is then the Student-t interval of each group's degrees of freedom.
      const double tf = StudentT975(out.force_dof) / kZ95, tt = StudentT975(out.torque_dof) / kZ95;
      ParamVector<N> scale;
      for (int i = 0; i < N; ++i) scale[i] = IsForceParameter(i) ? tf : tt;
      covariance = scale.asDiagonal() * covariance * scale.asDiagonal();
    } else {
      out.noise = StaticNoiseSource::kNone;
      covariance.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  out.theta = sol.theta;
  out.covariance = covariance;
  out.channel_sigma = sigma;
  out.information = information(sigma);
  const Vec6 w = within_rss(sol.theta);
  for (int c = 0; c < 6; ++c) {
    out.residual_rms[c] = std::sqrt((w[c] + between_rss(sol.theta, c)) / static_cast<double>(samples));
  }
  if (sums.within_dof >= options.min_within_dof) {
    out.within_sigma = (w / static_cast<double>(sums.within_dof)).cwiseSqrt();
  }
  out.excitation = AnalyzeExcitation<N>(out.information);
  return out;
}

}  // namespace

template <int N>
StaticPoseSolution<N> StaticPoseEstimator<N>::Solve() const {
  return SolveSums<N>(ClosedSums(), options_);
}

template <int N>
StaticPoseSolution<kNumBiasedParams> StaticPoseEstimator<N>::SolveWithOffsets() const
  requires(N == kNumInertialParams)
{
  // clang 14 instantiates a constrained member in an explicit instantiation of the class whatever its
  // constraint (the fuzz build); the body is compiled only where the constraint holds.
  if constexpr (N != kNumInertialParams) {
    return {};
  } else {
    const Sums sums = ClosedSums();
    // The row of channel c with offsets is [y_c(s); e_c], y_c linear in s: Σ n_k·y_c(s̄_k) = y_c(Σ s).
    StaticPoseSums<kNumBiasedParams> biased;
    const RegressorMatrix<kNumInertialParams> Y_total = StaticRegressor<kNumInertialParams>(sums.total.template tail<3>());
    for (int c = 0; c < 6; ++c) {
      const int o = kNumInertialParams + c;
      biased.A[c].setZero();
      biased.A[c].template topLeftCorner<kNumInertialParams, kNumInertialParams>() = sums.A[c];
      biased.A[c].template block<kNumInertialParams, 1>(0, o) = Y_total.row(c).transpose();
      biased.A[c].template block<1, kNumInertialParams>(o, 0) = Y_total.row(c);
      biased.A[c](o, o) = static_cast<double>(sums.rows);
      biased.b[c].setZero();
      biased.b[c].template head<kNumInertialParams>() = sums.b[c];
      biased.b[c][o] = sums.total[c];
      biased.e[c] = sums.e[c];
    }
    biased.total = sums.total;
    biased.within = sums.within;
    biased.rows = sums.rows;
    biased.within_dof = sums.within_dof;
    biased.poses = sums.poses;
    return SolveSums<kNumBiasedParams>(biased, options_);
  }
}

template <int N>
std::string StaticPoseSolution<N>::Describe() const {
  char buf[320];
  const double rows = poses > 0 ? static_cast<double>(samples) / static_cast<double>(poses) : 0.0;
  std::snprintf(buf, sizeof buf, "static poses: %zu pose(s), %.3g row(s) each on average; ", poses, rows);
  std::string s = buf;
  switch (noise) {
    case StaticNoiseSource::kWithinPoses:
      std::snprintf(buf, sizeof buf, "noise from the rows' scatter within their poses (%zu dof)", within_dof);
      s += buf;
      if (std::isfinite(between_chi2_per_dof)) {
        std::snprintf(buf, sizeof buf, ", the pose means consistent with it (chi2/dof %.3g over %d dof)",
                      between_chi2_per_dof, between_dof);
        s += buf;
      }
      break;
    case StaticNoiseSource::kBetweenPoses:
      std::snprintf(buf, sizeof buf,
                    "noise from the pose means' residuals (force %d dof, torque %d dof), std scaled to Student-t "
                    "95 %% intervals",
                    force_dof, torque_dof);
      s += buf;
      if (std::isfinite(between_chi2_per_dof)) {
        std::snprintf(buf, sizeof buf, "; the pose means scatter %.3g times the within-pose noise (chi2/dof)",
                      between_chi2_per_dof);
        s += buf;
      }
      break;
    case StaticNoiseSource::kNone:
      s += "too few poses to measure the noise (no degree of freedom left): no std";
      break;
  }
  return s;
}

template class StaticPoseEstimator<kNumInertialParams>;
template class StaticPoseEstimator<kNumBiasedParams>;
template struct StaticPoseSolution<kNumInertialParams>;
template struct StaticPoseSolution<kNumBiasedParams>;

}  // namespace heft
