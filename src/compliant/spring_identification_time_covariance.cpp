// The time-domain method's covariance (spring_identification_time_detail.hpp): its own unit, since
// the dynamic-size eigensolver it instantiates would take the fit's unit over 30 s to compile.
#include "spring_identification_time_detail.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace heft::spring_time_detail {

using spring_detail::kTwoPi;

FitCovariance CovarianceOfFit(const TimeProblem& pr, const Eigen::VectorXd& p, const Eigen::MatrixXd& J,
                              const Eigen::VectorXd& r, const Vec3& s0, double rate) {
  const std::size_t N = pr.samples->size();
  const int P = pr.size();
  // Covariance (JᵀJ)⁻¹ of the whitened problem, scaled by the reduced χ²; solved after
  // equilibration, directions below 1e-12 of the largest left out (infinite variance).
  Eigen::MatrixXd JtJ = J.transpose() * J;
  const Eigen::VectorXd scale = JtJ.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd E = scale.asDiagonal() * JtJ * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(E);
  const double emax = es.eigenvalues().maxCoeff();
  Eigen::VectorXd inv = es.eigenvalues();
  bool rank_deficient = false;
  for (Eigen::Index k = 0; k < inv.size(); ++k) {
    if (inv[k] > 1e-12 * emax) {
      inv[k] = 1.0 / inv[k];
    } else {
      inv[k] = 1e300;
      rank_deficient = true;
    }
  }
  const double dof = static_cast<double>(r.size() - P);
  const double chi2 = r.squaredNorm() / std::max(dof, 1.0);
  const Eigen::MatrixXd H_inv =
      scale.asDiagonal() * (es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose()) * scale.asDiagonal();
  (void)rank_deficient;
  // Residuals correlated in time (a misfit the model cannot follow, motion noise driving the simulated
  // item) make χ²·(JᵀJ)⁻¹ too small. The covariance is therefore the larger of it and a block
  // sandwich (JᵀJ)⁻¹·(Σ_b g_b·g_bᵀ)·(JᵀJ)⁻¹, g_b = Σ_{i∈b} J_iᵀ·r_i summed over consecutive blocks
  // of `block` samples (batch means; Newey & West, Econometrica 55, 1987, with a flat kernel),
  // scaled by B/(B−1) and N/(N−P) for the blocks' and the parameters' degrees of freedom. Blocks
  // are two swing periods long (the residual of a swing the model does not follow is correlated over
  // about that) and at least kMinBlocks in number.
  Eigen::MatrixXd cov = chi2 * H_inv;
  double misfit_inflation = 1.0;
  {
    constexpr std::size_t kMinBlocks = 8;
    const Mode m_fit = LowestSwingMode(PayloadFrom(pr, p), s0);
    std::size_t block = std::isfinite(m_fit.w0) && m_fit.w0 > 0.0
                            ? static_cast<std::size_t>(std::ceil(2.0 * kTwoPi / m_fit.w0 * rate))
                            : N / kMinBlocks;
    block = std::clamp<std::size_t>(block, 1, std::max<std::size_t>(1, N / kMinBlocks));
    const std::size_t B = N / block;
    if (B >= 2) {
      Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(P, P);
      Eigen::VectorXd g(P);
      for (std::size_t b = 0; b < B; ++b) {
        const std::size_t i0 = b * block, i1 = b + 1 == B ? N : i0 + block;
        const Eigen::Index rows = static_cast<Eigen::Index>(6 * (i1 - i0));
        g.noalias() = J.middleRows(static_cast<Eigen::Index>(6 * i0), rows).transpose() *
                      r.segment(static_cast<Eigen::Index>(6 * i0), rows);
        meat.noalias() += g * g.transpose();
      }
      meat *= static_cast<double>(B) / static_cast<double>(B - 1) * static_cast<double>(r.size()) / std::max(dof, 1.0);
      const Eigen::MatrixXd sandwich = H_inv * meat * H_inv;
      // Per parameter, the larger variance; the ratio is the inflation reported for the key figures.
      for (Eigen::Index j = 0; j < P; ++j) {
        const double c0 = cov(j, j), c1 = sandwich(j, j);
        if (c1 > c0 && c0 > 0.0) {
          const double f = std::sqrt(c1 / c0);
          cov.row(j) *= f;
          cov.col(j) *= f;
        }
      }
      for (int j : {0, 10, 10 + pr.nk()}) {
        const double c0 = chi2 * H_inv(j, j);
        if (c0 > 0.0) misfit_inflation = std::max(misfit_inflation, std::sqrt(cov(j, j) / c0));
      }
    }
  }
  return {cov, misfit_inflation};
}

}  // namespace heft::spring_time_detail
