#include "heft/estimation/parameter_uncertainty.hpp"

#include "row_products.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>
#include <stdexcept>

#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

namespace {

// (row, column) of the six unique inertia elements, in the parameter order Ixx Ixy Ixz Iyy Iyz Izz.
constexpr int kElemRow[6] = {0, 0, 0, 1, 1, 2};
constexpr int kElemCol[6] = {0, 1, 2, 1, 2, 2};

void RequirePositiveMass(double m) {
  if (!(m > 0.0)) throw std::domain_error("payload quantities need a positive mass, got " + std::to_string(m));
}

}  // namespace

double StudentT975(int dof) {
  if (dof < 1) throw std::invalid_argument("StudentT975: degrees of freedom must be >= 1, got " + std::to_string(dof));
  // Closed forms for ν = 1 (Cauchy: tan(π(p − ½))) and ν = 2 ((2p − 1)/√(2p(1 − p))), p = 0.975;
  // the expansion below is poor for ν < 3.
  if (dof == 1) return 12.706204736174696;
  if (dof == 2) return 4.302652729749463;
  // Abramowitz & Stegun 26.7.5 (Fisher's expansion in 1/ν about the normal quantile), to 1/ν⁴.
  const double z = kZ95, v = dof;
  const double z2 = z * z, z3 = z2 * z, z5 = z3 * z2, z7 = z5 * z2, z9 = z7 * z2;
  return z + (z3 + z) / (4 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96 * v * v) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * v * v * v) +
         (79 * z9 + 776 * z7 + 1482 * z5 - 1920 * z3 - 945 * z) / (92160 * v * v * v * v);
}

Vector10d PayloadQuantities(const Vector10d& phi) {
  const double m = phi[kMass];
  RequirePositiveMass(m);
  const Vec3 h = phi.segment<3>(kMcx);
  const Mat3 I_So = InertiaFromElements(phi.segment<6>(kIxx));
  const Mat3 I_Cm = I_So - (h.squaredNorm() * Mat3::Identity() - h * h.transpose()) / m;
  Vector10d q;
  q[0] = m;
  q.segment<3>(1) = h / m;
  q.segment<6>(4) = ElementsFromInertia(I_Cm);
  return q;
}

ParamMatrix<kNumInertialParams> PayloadQuantityJacobian(const Vector10d& phi) {
  const double m = phi[kMass];
  RequirePositiveMass(m);
  const Vec3 h = phi.segment<3>(kMcx);
  ParamMatrix<kNumInertialParams> G = ParamMatrix<kNumInertialParams>::Zero();
  G(0, kMass) = 1.0;
  // c = h/m
  for (int k = 0; k < 3; ++k) {
    G(1 + k, kMass) = -h[k] / (m * m);
    G(1 + k, kMcx + k) = 1.0 / m;
  }
  // I_Cm = I_So − (|h|²·1 − h·hᵀ)/m
  const Mat3 P = h.squaredNorm() * Mat3::Identity() - h * h.transpose();
  for (int e = 0; e < 6; ++e) {
    const int r = kElemRow[e], c = kElemCol[e];
    G(4 + e, kIxx + e) = 1.0;
    G(4 + e, kMass) = P(r, c) / (m * m);
    for (int k = 0; k < 3; ++k) {
      // ∂P(r,c)/∂h_k = 2·h_k·δ_rc − δ_rk·h_c − h_r·δ_ck
      const double dP = (r == c ? 2.0 * h[k] : 0.0) - (r == k ? h[c] : 0.0) - (c == k ? h[r] : 0.0);
      G(4 + e, kMcx + k) = -dP / m;
    }
  }
  return G;
}

PayloadUncertainty PropagateUncertainty(const Eigen::VectorXd& theta, const Eigen::MatrixXd& covariance,
                                        const std::string& source) {
  PayloadUncertainty out;
  out.source = source;
  const Eigen::Index n = theta.size();
  if ((n != kNumInertialParams && n != kNumBiasedParams) || covariance.rows() != n || covariance.cols() != n ||
      !covariance.allFinite() || !theta.allFinite() || !(theta[kMass] > 0.0)) {
    return out;
  }
  const Vector10d phi = theta.head<kNumInertialParams>();
  const ParamMatrix<kNumInertialParams> G = PayloadQuantityJacobian(phi);
  const ParamMatrix<kNumInertialParams> C_phi = covariance.topLeftCorner<kNumInertialParams, kNumInertialParams>();
  out.quantity_covariance = G * C_phi * G.transpose();
  const Vector10d var = out.quantity_covariance.diagonal().cwiseMax(0.0);
  out.mass = std::sqrt(var[0]);
  out.com = var.segment<3>(1).cwiseSqrt();
  out.inertia_com = InertiaFromElements(Eigen::Matrix<double, 6, 1>(var.segment<6>(4).cwiseSqrt()));
  if (n == kNumBiasedParams) {
    out.bias = Vec6(covariance.diagonal().tail<kNumBiasParams>().cwiseMax(0.0).cwiseSqrt());
  }
  out.available = true;
  return out;
}

template <int N>
BlockCovariance<N>::BlockCovariance(std::size_t initial_block_samples)
    : initial_block_length_(initial_block_samples), block_length_(initial_block_samples) {
  if (initial_block_samples == 0) throw std::invalid_argument("BlockCovariance: initial_block_samples must be >= 1");
  blocks_.resize(kMaxBlocks);
  Reset();
}

template <int N>
void BlockCovariance<N>::Reset() noexcept {
  for (Block& b : blocks_) {
    for (int c = 0; c < 6; ++c) {
      b.info[c].setZero();
      b.rhs[c].setZero();
    }
    b.count = 0;
  }
  current_ = 0;
  block_length_ = initial_block_length_;
  samples_ = 0;
}

template <int N>
void BlockCovariance<N>::Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
  if (blocks_[static_cast<std::size_t>(current_)].count >= block_length_) {
    ++current_;
    if (current_ == kMaxBlocks) {
      // Full: merge neighbours (2i, 2i+1) → i and double the block length.
      for (int i = 0; i < kMaxBlocks / 2; ++i) {
        Block& dst = blocks_[static_cast<std::size_t>(i)];
        const Block& a = blocks_[static_cast<std::size_t>(2 * i)];
        const Block& b = blocks_[static_cast<std::size_t>(2 * i + 1)];
        for (int c = 0; c < 6; ++c) {
          dst.info[c] = a.info[c] + b.info[c];
          dst.rhs[c] = a.rhs[c] + b.rhs[c];
        }
        dst.count = a.count + b.count;
      }
      for (int i = kMaxBlocks / 2; i < kMaxBlocks; ++i) {
        Block& z = blocks_[static_cast<std::size_t>(i)];
        for (int c = 0; c < 6; ++c) {
          z.info[c].setZero();
          z.rhs[c].setZero();
        }
        z.count = 0;
      }
      current_ = kMaxBlocks / 2;
      block_length_ *= 2;
    }
  }
  Block& blk = blocks_[static_cast<std::size_t>(current_)];
  detail::AddRowProducts<N>(Y, F, blk.info, blk.rhs);
  ++blk.count;
  ++samples_;
}

template <int N>
int BlockCovariance<N>::blocks() const noexcept {
  return samples_ == 0 ? 0 : current_ + 1;
}

std::string SandwichReport::Describe() const {
  if (!(bandwidth > 1.0)) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, ", Newey-West over %.3g blocks, t with %d dof", bandwidth,
                static_cast<int>(std::floor(dof)));
  return buf;
}

template <int N>
ParamMatrix<N> BlockCovariance<N>::Covariance(const ParamVector<N>& theta, const Vec6& channel_sigma,
                                              double rank_tolerance, SandwichReport* report) const {
  const int nb = blocks();
  if (report) *report = SandwichReport{};
  if (nb == 0) return ParamMatrix<N>::Zero();
  Vec6 w;
  for (int c = 0; c < 6; ++c) w[c] = 1.0 / (channel_sigma[c] * channel_sigma[c]);
  ParamMatrix<N> A = ParamMatrix<N>::Zero();
  std::vector<ParamVector<N>> scores(static_cast<std::size_t>(nb));
  for (int b = 0; b < nb; ++b) {
    const Block& blk = blocks_[static_cast<std::size_t>(b)];
    ParamVector<N>& score = scores[static_cast<std::size_t>(b)];
    score.setZero();
    for (int c = 0; c < 6; ++c) {
      A += w[c] * blk.info[c];
      score += w[c] * (blk.rhs[c] - blk.info[c] * theta);
    }
  }
  const ParamMatrix<N> bread = SolveNormalEquations<N>(A, ParamVector<N>::Zero(), rank_tolerance).inverse;
  // The bandwidth: Andrews' AR(1) plug-in over the standardised components of the blocks'
  // influence A⁺·s_b (parameter_uncertainty.hpp).
  double bandwidth = 0.0, max_rho = 0.0;
  if (nb >= 4) {
    ParamVector<N> sq = ParamVector<N>::Zero(), lag = ParamVector<N>::Zero();
    ParamVector<N> previous = bread * scores[0];
    sq += previous.cwiseAbs2();
    for (int b = 1; b < nb; ++b) {
      const ParamVector<N> u = bread * scores[static_cast<std::size_t>(b)];
      sq += u.cwiseAbs2();
      lag += u.cwiseProduct(previous);
      previous = u;
    }
    double num = 0.0, den = 0.0;
    const double largest = sq.maxCoeff();
    for (int a = 0; a < N; ++a) {
      if (!(sq[a] > 1e-24 * largest)) continue;  // an unexcited direction: no influence
      const double rho = std::clamp(lag[a] / sq[a], -0.97, 0.97);
      max_rho = std::max(max_rho, rho);
      num += 4.0 * rho * rho / std::pow(1.0 - rho, 4);
      den += (1.0 + rho) * (1.0 + rho) / ((1.0 - rho) * (1.0 - rho));
    }
    if (den > 0.0) bandwidth = std::min(1.1447 * std::cbrt(num / den * nb), 0.5 * nb);
  }
  ParamMatrix<N> meat = ParamMatrix<N>::Zero();
  for (int b = 0; b < nb; ++b) meat.noalias() += scores[static_cast<std::size_t>(b)] * scores[static_cast<std::size_t>(b)].transpose();
  for (int j = 1; j < bandwidth; ++j) {
    const double kernel = 1.0 - j / bandwidth;
    ParamMatrix<N> gamma = ParamMatrix<N>::Zero();
    for (int b = 0; b + j < nb; ++b) {
      gamma.noalias() += scores[static_cast<std::size_t>(b)] * scores[static_cast<std::size_t>(b + j)].transpose();
    }
    meat += kernel * (gamma + gamma.transpose());
  }
  double dof = nb - 1;
  if (nb > 1) {
    // CR1: G/(G−1) on the meat, and the Student t for the interval (Cameron & Miller 2015, "A
    // practitioner's guide to cluster-robust inference", J. Human Resources 50(2), sections
    // VI.B–C): heft's interval is value ± kZ95·std, so the t quantile is folded into the
    // covariance. Uncorrelated blocks: ν = G − 1 (with 50 blocks the std grows by 3.5 %, with 128
    // by 1.4 %); with the Newey–West bandwidth S, ν = (G − 1)/max(1, 2S/3).
    dof = std::max(1.0, (nb - 1) / std::max(1.0, 2.0 * bandwidth / 3.0));
    const double t = StudentT975(static_cast<int>(std::floor(dof))) / kZ95;
    meat *= static_cast<double>(nb) / static_cast<double>(nb - 1) * t * t;
  }
  if (report) {
    report->blocks = nb;
    report->bandwidth = bandwidth;
    report->dof = dof;
    report->max_lag1 = max_rho;
  }
  ParamMatrix<N> cov = bread * meat * bread;
  return 0.5 * (cov + cov.transpose());
}

template <int N>
ParamMatrix<N> BlockCovariance<N>::Information(const Vec6& channel_sigma) const noexcept {
  ParamMatrix<N> A = ParamMatrix<N>::Zero();
  for (int b = 0; b < blocks(); ++b) {
    const Block& blk = blocks_[static_cast<std::size_t>(b)];
    for (int c = 0; c < 6; ++c) A += blk.info[c] / (channel_sigma[c] * channel_sigma[c]);
  }
  return A;
}

template <int N>
HalvesComparison<N> BlockCovariance<N>::CompareHalves(const Vec6& channel_sigma, const ParamMatrix<N>& covariance,
                                                      double rank_tolerance) const {
  HalvesComparison<N> out;
  const int nb = blocks();
  if (nb < 4 || !covariance.allFinite()) return out;
  Vec6 w;
  for (int c = 0; c < 6; ++c) w[c] = 1.0 / (channel_sigma[c] * channel_sigma[c]);
  // The split: the first block whose end reaches half the samples closes the first half, kept to
  // two or more blocks on each side.
  int split = 0;
  std::size_t count = 0;
  while (split < nb && 2 * count < samples_) count += blocks_[static_cast<std::size_t>(split++)].count;
  split = std::clamp(split, 2, nb - 2);
  ParamMatrix<N> A[2] = {ParamMatrix<N>::Zero(), ParamMatrix<N>::Zero()};
  ParamVector<N> r[2] = {ParamVector<N>::Zero(), ParamVector<N>::Zero()};
  std::size_t n[2] = {0, 0};
  for (int b = 0; b < nb; ++b) {
    const Block& blk = blocks_[static_cast<std::size_t>(b)];
    const int h = b < split ? 0 : 1;
    for (int c = 0; c < 6; ++c) {
      A[h] += w[c] * blk.info[c];
      r[h] += w[c] * blk.rhs[c];
    }
    n[h] += blk.count;
  }
  out.first_samples = n[0];
  out.second_samples = n[1];
  out.first = SolveNormalEquations<N>(A[0], r[0], rank_tolerance).theta;
  out.second = SolveNormalEquations<N>(A[1], r[1], rank_tolerance).theta;
  // In Jacobi-equilibrated coordinates (D·A·D, D = diag(A)^(−1/2)), where χ² is the same and the
  // ranks are read on one scale.
  // A parameter no sample informs (A_ii = 0: a column of zeros, e.g. the inertia of a log that never
  // turns) has no scale there: the comparison is then not available.
  const ParamMatrix<N> A_all = A[0] + A[1];
  if (!(A_all.diagonal().array() > 0.0).all()) return out;
  const ParamVector<N> d = A_all.diagonal().cwiseSqrt().cwiseInverse();
  const auto scaled = [&](const ParamMatrix<N>& X) { return ParamMatrix<N>(d.asDiagonal() * X * d.asDiagonal()); };
  const ParamMatrix<N> S0 = scaled(A[0]), S1 = scaled(A[1]), S = S0 + S1;
  const NormalEquationSolution<N> all = SolveNormalEquations<N>(S, ParamVector<N>::Zero(), rank_tolerance);
  ParamMatrix<N> M = S0 * all.inverse * S1;
  M = 0.5 * (M + M.transpose());
  // κ: the covariance's scale on A⁻¹, tr(C·A)/rank over the determined directions.
  const ParamMatrix<N> Cs = d.cwiseInverse().asDiagonal() * covariance * d.cwiseInverse().asDiagonal();
  const double rank = static_cast<double>(all.rank);
  const double kappa = rank > 0 ? (Cs * S).trace() / rank : 0.0;
  if (!(kappa > 0.0) || !std::isfinite(kappa)) return out;
  const Eigen::SelfAdjointEigenSolver<ParamMatrix<N>> eig(M);
  if (eig.info() != Eigen::Success) return out;
  const double top = eig.eigenvalues().maxCoeff();
  if (!(top > 0.0)) return out;
  // Directions both halves determine: M's eigenvalues above 1e-6 of its largest (a direction
  // either half leaves unexcited has M ≈ 0 there, so its min-norm component does not count).
  const ParamVector<N> diff = (out.first - out.second).cwiseQuotient(d);
  double chi2 = 0.0;
  int dof = 0;
  ParamVector<N> determined = ParamVector<N>::Zero();  // diff in the directions both halves determine
  for (int k = 0; k < N; ++k) {
    const double lambda = eig.eigenvalues()[k];
    if (!(lambda > 1e-6 * top)) continue;
    const double proj = eig.eigenvectors().col(k).dot(diff);
    chi2 += lambda * proj * proj;
    determined += proj * eig.eigenvectors().col(k);
    ++dof;
  }
  if (dof == 0) return out;
  out.difference = d.asDiagonal() * determined;
  out.chi2 = chi2 / kappa;
  out.dof = dof;
  // Wilson–Hilferty: χ²_p(k) ≈ k·(1 − 2/(9k) + z_p·√(2/(9k)))³, z at 1 − 10⁻⁴ = 3.7190.
  const double k = static_cast<double>(dof), v = 2.0 / (9.0 * k);
  out.threshold = k * std::pow(1.0 - v + 3.7190 * std::sqrt(v), 3);
  out.available = std::isfinite(out.chi2);
  return out;
}

template class BlockCovariance<kNumInertialParams>;
template class BlockCovariance<kNumBiasedParams>;
template class BlockCovariance<kNumDriftParams>;  // --bias-drift (offset_drift.hpp)

}  // namespace heft
