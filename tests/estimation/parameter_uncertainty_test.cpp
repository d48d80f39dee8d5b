#include "heft/estimation/parameter_uncertainty.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

TEST(ParameterUncertainty, QuantitiesMatchInertialParameters) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 10; ++trial) {
    const InertialParameters p = test::ParametersOf(test::RandomPayload(rng));
    const Vector10d q = PayloadQuantities(p.vector());
    EXPECT_DOUBLE_EQ(q[0], p.mass());
    EXPECT_LT((q.segment<3>(1) - p.com()).norm(), 1e-15);
    EXPECT_LT((InertiaFromElements(q.segment<6>(4)) - p.inertia_com()).norm(), 1e-14);
  }
  Vector10d bad = Vector10d::Zero();
  EXPECT_THROW(PayloadQuantities(bad), std::domain_error);
  EXPECT_THROW(PayloadQuantityJacobian(bad), std::domain_error);
}

TEST(ParameterUncertainty, JacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(2);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Vector10d phi = test::ParametersOf(test::RandomPayload(rng)).vector();
    const ParamMatrix<10> G = PayloadQuantityJacobian(phi);
    for (int j = 0; j < 10; ++j) {
      const double h = 1e-6 * std::max(std::abs(phi[j]), 1e-3);
      Vector10d a = phi, b = phi;
      a[j] += h;
      b[j] -= h;
      const Vector10d fd = (PayloadQuantities(a) - PayloadQuantities(b)) / (2.0 * h);
      for (int i = 0; i < 10; ++i) {
        // Relative 1e-6, plus an absolute floor (1e-8 of the row's largest entry) for the rounding
        // noise of the difference quotient where the derivative is exactly zero.
        const double tol = 1e-6 * std::abs(G(i, j)) + 1e-8 * G.row(i).cwiseAbs().maxCoeff();
        worst = std::max(worst, std::abs(fd[i] - G(i, j)) / tol);
        EXPECT_LT(std::abs(fd[i] - G(i, j)), tol) << "row " << i << " col " << j << ": analytic " << G(i, j)
                                                  << ", fd " << fd[i];
      }
    }
  }
  std::printf("[ uncertainty ] Jacobian vs central differences: worst |difference| / tolerance %.2e\n", worst);
}

/// Delta-method standard deviations against a Monte-Carlo propagation of a small covariance.
TEST(ParameterUncertainty, DeltaMethodMatchesMonteCarloPropagation) {
  std::mt19937_64 rng(3);
  const Vector10d phi = test::ParametersOf(test::GripperClassPayload(rng)).vector();
  // Covariance: 0.2 % of each parameter's size (a well-determined payload, where linearisation holds).
  ParamVector<10> sd;
  for (int i = 0; i < 10; ++i) sd[i] = 2e-3 * std::max(std::abs(phi[i]), 1e-3 * std::abs(phi[kIxx]));
  ParamMatrix<10> corr = ParamMatrix<10>::Identity();
  corr(kMass, kMcx) = corr(kMcx, kMass) = 0.5;
  corr(kIxx, kIyy) = corr(kIyy, kIxx) = -0.3;
  const ParamMatrix<10> C = sd.asDiagonal() * corr * sd.asDiagonal();
  const PayloadUncertainty u = PropagateUncertainty(phi, C, "test");
  ASSERT_TRUE(u.available);
  EXPECT_FALSE(u.bias.has_value());
  const Eigen::LLT<ParamMatrix<10>> llt(C);
  std::normal_distribution<double> n(0.0, 1.0);
  const int runs = 20000;
  Vector10d sum = Vector10d::Zero(), sum_sq = Vector10d::Zero();
  for (int r = 0; r < runs; ++r) {
    Vector10d z;
    for (int i = 0; i < 10; ++i) z[i] = n(rng);
    const Vector10d q = PayloadQuantities(phi + llt.matrixL() * z);
    sum += q;
    sum_sq += q.cwiseAbs2();
  }
  const Vector10d mean = sum / runs;
  const Vector10d mc_sd = (sum_sq / runs - mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  Vector10d delta_sd;
  delta_sd << u.mass, u.com, ElementsFromInertia(u.inertia_com);
  for (int i = 0; i < 10; ++i) {
    // Sampling error of a std from 20000 draws: ~0.5 %; allow 3 %.
    EXPECT_NEAR(delta_sd[i] / mc_sd[i], 1.0, 0.03) << "quantity " << i;
  }
  // 16-parameter covariance: the bias std comes straight from the diagonal.
  Eigen::VectorXd theta16(16);
  theta16 << phi, Vec6::Constant(0.1);
  Eigen::MatrixXd C16 = Eigen::MatrixXd::Zero(16, 16);
  C16.topLeftCorner<10, 10>() = C;
  for (int i = 10; i < 16; ++i) C16(i, i) = 0.01 * (i - 9);
  const PayloadUncertainty u16 = PropagateUncertainty(theta16, C16);
  ASSERT_TRUE(u16.bias.has_value());
  EXPECT_NEAR((*u16.bias)[5], std::sqrt(0.06), 1e-15);
  EXPECT_DOUBLE_EQ(u16.mass, u.mass);
  EXPECT_FALSE(PropagateUncertainty(theta16, Eigen::MatrixXd()).available);
  theta16[kMass] = -1.0;
  EXPECT_FALSE(PropagateUncertainty(theta16, C16).available);
}

/// 200 Monte-Carlo runs of batch least squares on one trajectory, with white and with correlated
/// (moving-average) wrench noise. For each parameter, the variance over runs of the error divided by
/// the reported std must be ≈ 1: the block sandwich covariance achieves it in both cases; the model
/// covariance (Σ YᵀWY)⁻¹ with σ̂ from the residuals only for white noise.
TEST(ParameterUncertainty, StudentTQuantileMatchesTheTables) {
  // t(0.975; ν) from the standard tables (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.2).
  const std::pair<int, double> table[] = {{1, 12.706205}, {2, 4.302653}, {10, 2.228139}, {15, 2.131450},
                                          {20, 2.085963}, {29, 2.045230}, {30, 2.042272}, {60, 2.000298},
                                          {120, 1.979930}};
  for (const auto& [dof, t] : table) EXPECT_NEAR(StudentT975(dof), t, 1e-5) << dof;
  EXPECT_NEAR(StudentT975(3), 3.182446, 4e-3);
  EXPECT_NEAR(StudentT975(1000000), kZ95, 1e-5);  // t − z ≈ (z³ + z)/(4ν) = 2.4e-6
  EXPECT_THROW(StudentT975(0), std::invalid_argument);
}

TEST(ParameterUncertainty, BlockCovarianceIsRightForWhiteAndCorrelatedNoise) {
  std::mt19937_64 rng(4);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const Vector10d truth = test::ParametersOf(payload).vector();
  const auto samples = test::TrajectorySamples(payload, 12000, 500.0, 17);
  std::vector<Regressor10> Ys(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) RigidRegressor(samples[k].motion, Ys[k]);
  Vec6 sigma;
  sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  std::normal_distribution<double> n(0.0, 1.0);
  for (const int ma_length : {1, 20}) {
    const int runs = 200;
    Vector10d z2_block = Vector10d::Zero(), z2_model = Vector10d::Zero();
    int blocks = 0;
    for (int run = 0; run < runs; ++run) {
      std::vector<Vec6> white(samples.size() + static_cast<std::size_t>(ma_length));
      for (auto& e : white) {
        for (int c = 0; c < 6; ++c) e[c] = sigma[c] * n(rng);
      }
      BatchLeastSquares<10> batch;
      // Blocks ten times the correlation length, as the pipeline chooses them.
      BlockCovariance<10> blockcov(static_cast<std::size_t>(std::max(16, 10 * ma_length)));
      for (std::size_t k = 0; k < samples.size(); ++k) {
        Vec6 e = Vec6::Zero();
        for (int j = 0; j < ma_length; ++j) e += white[k + static_cast<std::size_t>(j)];
        // Moving average scaled so that the per-sample std stays σ: correlated, same marginal noise.
        const Vec6 F = samples[k].wrench + e / std::sqrt(static_cast<double>(ma_length));
        ASSERT_EQ(batch.Update(Ys[k], F), UpdateStatus::kOk);
        blockcov.Update(Ys[k], F);
      }
      const auto sol = batch.Solve();
      const ParamMatrix<10> C = blockcov.Covariance(sol.theta, sol.channel_sigma);
      blocks = blockcov.blocks();
      const Vector10d err = sol.theta - truth;
      z2_block += err.cwiseAbs2().cwiseQuotient(C.diagonal());
      z2_model += err.cwiseAbs2().cwiseQuotient(sol.covariance.diagonal());
    }
    z2_block /= runs;
    z2_model /= runs;
    std::printf("[ uncertainty ] noise moving average over %d samples, %d blocks: mean z^2 per parameter, block "
                "sandwich %.2f..%.2f, model covariance %.2f..%.2f\n",
                ma_length, blocks, z2_block.minCoeff(), z2_block.maxCoeff(), z2_model.minCoeff(), z2_model.maxCoeff());
    EXPECT_GE(blocks, BlockCovariance<10>::kMinBlocks);
    for (int i = 0; i < 10; ++i) {
      // Mean of 200 χ²(1)-like draws: std ≈ 0.1; bounds at about ±3σ plus the sandwich's own small-sample error.
      EXPECT_GT(z2_block[i], 0.7) << ParameterNames(10)[static_cast<std::size_t>(i)];
      EXPECT_LT(z2_block[i], 1.4) << ParameterNames(10)[static_cast<std::size_t>(i)];
    }
    if (ma_length == 1) {
      for (int i = 0; i < 10; ++i) EXPECT_LT(z2_model[i], 1.4);
    } else {
      // The model covariance is far too small for correlated residuals: the reason for the sandwich.
      EXPECT_GT(z2_model.minCoeff(), 5.0);
    }
  }
}

TEST(ParameterUncertainty, BlocksMergeAndStayBounded) {
  BlockCovariance<16> bc(4);
  Regressor16 Y = Regressor16::Zero();
  Y.rightCols<6>().setIdentity();
  for (int k = 0; k < 10000; ++k) bc.Update(Y, Vec6::Constant(1.0));
  EXPECT_EQ(bc.samples(), 10000u);
  EXPECT_LE(bc.blocks(), BlockCovariance<16>::kMaxBlocks);
  EXPECT_GE(bc.blocks(), BlockCovariance<16>::kMaxBlocks / 2);
  EXPECT_EQ(bc.block_samples(), 128u);  // 4 doubled five times: 128 blocks of 128 ≥ 10000 > 128·64
  EXPECT_THROW(BlockCovariance<10>(0), std::invalid_argument);
}

}  // namespace
}  // namespace heft
