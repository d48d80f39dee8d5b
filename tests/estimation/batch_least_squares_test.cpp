#include "heft/estimation/batch_least_squares.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "estimation/row_products.hpp"
#include "heft/model/regressor.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

/// detail::AddRowProducts against the whole outer products, for rows of any support.
template <int N>
void CheckRowProducts(const RegressorMatrix<N>& Y, const Vec6& F, ParamMatrix<N> (&info)[6], ParamVector<N> (&rhs)[6],
                      ParamMatrix<N> (&full_info)[6], ParamVector<N> (&full_rhs)[6]) {
  detail::AddRowProducts<N>(Y, F, info, rhs);
  for (int c = 0; c < 6; ++c) {
    const ParamVector<N> y = Y.row(c).transpose();
    full_info[c].noalias() += y * y.transpose();
    full_rhs[c].noalias() += y * F[c];
    ASSERT_EQ(0, std::memcmp(info[c].data(), full_info[c].data(), sizeof(ParamMatrix<N>))) << "row " << c;
    ASSERT_EQ(0, std::memcmp(rhs[c].data(), full_rhs[c].data(), sizeof(ParamVector<N>))) << "row " << c;
  }
}

TEST(RowProducts, EqualTheWholeOuterProductsBitForBitWhateverTheRowsSupport) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  ParamMatrix<10> info10[6], full10[6];
  ParamVector<10> rhs10[6], frhs10[6];
  ParamMatrix<16> info16[6], full16[6];
  ParamVector<16> rhs16[6], frhs16[6];
  for (int c = 0; c < 6; ++c) {
    info10[c].setZero(); full10[c].setZero(); rhs10[c].setZero(); frhs10[c].setZero();
    info16[c].setZero(); full16[c].setZero(); rhs16[c].setZero(); frhs16[c].setZero();
  }
  for (int k = 0; k < 2000; ++k) {
    SensorMotion m;
    m.specific_force_S = Vec3(noise(rng), noise(rng), 9.81 + noise(rng));
    m.w_WS_S = Vec3(noise(rng), noise(rng), noise(rng));
    m.alpha_WS_S = Vec3(noise(rng), noise(rng), noise(rng));
    if (k % 7 == 0) m.w_WS_S.setZero();  // more zeros inside the supports
    Regressor10 Y = RigidRegressor(m);
    if (k % 5 == 0) Y(1, 6) = noise(rng);            // a force row beyond the rigid support
    if (k % 11 == 0) Y.row(4).setZero();             // a zero row
    if (k % 13 == 0) Y(2, 0) = 0.0;                  // a support that starts later
    Vec6 F;
    for (int c = 0; c < 6; ++c) F[c] = noise(rng);
    CheckRowProducts<10>(Y, F, info10, rhs10, full10, frhs10);
    CheckRowProducts<16>(BiasedRegressor(m), F, info16, rhs16, full16, frhs16);
  }
}

/// detail::AddProductInOrder(a, b, dst) against `dst.noalias() += a * b` (Eigen's GEMM for these
/// sizes) on badly scaled entries with exact zeros among them, as regressors have, and signed zeros
/// in dst: the same bits in every entry.
template <int R, int C>
void CheckProductInOrder(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int trial = 0; trial < 3000; ++trial) {
    Eigen::Matrix<double, R, 6> a;
    Eigen::Matrix<double, 6, C> b;
    Eigen::Matrix<double, R, C> eigen, ours;
    for (int i = 0; i < a.size(); ++i) a.data()[i] = i % 3 == trial % 3 ? 0.0 : normal(rng) * std::exp(4 * normal(rng));
    for (int i = 0; i < b.size(); ++i) b.data()[i] = i % 4 == trial % 4 ? 0.0 : normal(rng) * std::exp(4 * normal(rng));
    for (int i = 0; i < eigen.size(); ++i) eigen.data()[i] = i % 5 == 0 ? -0.0 : normal(rng);
    ours = eigen;
    eigen.noalias() += a * b;
    detail::AddProductInOrder(a, b, ours);
    ASSERT_EQ(0, std::memcmp(eigen.data(), ours.data(), sizeof(eigen))) << R << "x6x" << C << ", trial " << trial;
  }
}

TEST(RowProducts, AddProductInOrderEqualsEigensProductBitForBit) {
  std::mt19937_64 rng(17);
  CheckProductInOrder<10, 10>(rng);  // Kalman filter, RLS: YᵀW·Y, N = 10
  CheckProductInOrder<16, 16>(rng);  // N = 16
  CheckProductInOrder<11, 11>(rng);  // RTLS: MᵀW·M with M = [Y F]
  CheckProductInOrder<17, 17>(rng);
}

using test::Y;

TEST(BatchLeastSquares, RecoversNoiseFreeParametersTo1e8) {
  std::mt19937_64 rng(41);
  for (int trial = 0; trial < 5; ++trial) {
    const RigidPayload payload = test::RandomPayload(rng);
    const Vector10d truth = test::ParametersOf(payload).vector();
    BatchLeastSquares<10> batch;
    for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 100 + trial)) {
      ASSERT_EQ(batch.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    }
    const auto sol = batch.Solve();
    ASSERT_TRUE(sol.solved);
    EXPECT_TRUE(sol.excitation.full_rank()) << sol.excitation.Summary();
    EXPECT_LT((sol.theta - truth).cwiseAbs().maxCoeff(), 1e-8) << (sol.theta - truth).transpose();
  }
}

TEST(BatchLeastSquares, RecoversNoiseFreeParametersAndBiasTo1e8) {
  std::mt19937_64 rng(42);
  const RigidPayload payload = test::RandomPayload(rng);
  Vec6 bias;
  bias << 1.5, -2.0, 0.7, 0.05, -0.02, 0.11;
  BatchLeastSquares<16> batch;
  for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 7, 0, 0, 1, bias)) {
    ASSERT_EQ(batch.Update(Y<16>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  const auto sol = batch.Solve();
  Vector16d truth;
  truth << test::ParametersOf(payload).vector(), bias;
  EXPECT_LT((sol.theta - truth).cwiseAbs().maxCoeff(), 1e-8) << (sol.theta - truth).transpose();
}

TEST(BatchLeastSquares, RejectedSampleLeavesTheStateUnchanged) {
  std::mt19937_64 rng(43);
  const RigidPayload payload = test::RandomPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 500, 200.0, 3, 0.05, 0.002);
  BatchLeastSquares<10> clean, dirty;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    ASSERT_EQ(clean.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    if (k % 50 == 0) {
      Vec6 bad_wrench = s.wrench;
      bad_wrench[3] = nan;
      EXPECT_EQ(dirty.Update(Y<10>(s.motion), bad_wrench), UpdateStatus::kNonFiniteWrench);
      Regressor10 bad_y = Y<10>(s.motion);
      bad_y(4, 7) = std::numeric_limits<double>::infinity();
      EXPECT_EQ(dirty.Update(bad_y, s.wrench), UpdateStatus::kNonFiniteRegressor);
      Vec6 huge = s.wrench;
      huge[0] = 1e9;
      EXPECT_EQ(dirty.Update(Y<10>(s.motion), huge), UpdateStatus::kWrenchOutOfRange);
      EXPECT_EQ(dirty.Update(Y<10>(s.motion) * 1e9, s.wrench), UpdateStatus::kRegressorOutOfRange);
    }
    ASSERT_EQ(dirty.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  EXPECT_EQ(dirty.samples_rejected(), 40u);
  EXPECT_EQ(dirty.samples_used(), clean.samples_used());
  EXPECT_EQ(dirty.Solve().theta, clean.Solve().theta);  // bit for bit
}

TEST(BatchLeastSquares, ReportsUnexcitedInertiaWithoutRotation) {
  // Pure translation: ω = α = 0, so the torque rows only see m·c × s and the inertia is invisible.
  std::mt19937_64 rng(44);
  const RigidPayload payload = test::RandomPayload(rng);
  BatchLeastSquares<10> batch;
  for (int k = 0; k < 300; ++k) {
    SensorMotion m;
    m.specific_force_S = Vec3(0, 0, 9.81) + test::RandomVec3(rng, 3.0);
    ASSERT_EQ(batch.Update(Y<10>(m), PayloadWrench(payload, m)), UpdateStatus::kOk);
  }
  const auto sol = batch.Solve();
  EXPECT_EQ(sol.excitation.rank, 4);
  EXPECT_EQ(sol.excitation.unexcited.size(), 6u);
  // Mass and COM are still determined exactly.
  const Vector10d truth = test::ParametersOf(payload).vector();
  EXPECT_LT((sol.theta.head<4>() - truth.head<4>()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(sol.theta.tail<6>().cwiseAbs().maxCoeff(), 1e-12);  // nothing along unexcited directions
  EXPECT_NE(sol.excitation.Summary().find("6 of 10 parameter directions not excited"), std::string::npos)
      << sol.excitation.Summary();
}

TEST(BatchLeastSquares, NoiseEstimateAndCovarianceAreStatisticallyRight) {
  // Monte Carlo: with the right weights, (θ̂ − θ)ᵀ Σ⁻¹ (θ̂ − θ) is χ² with 10 degrees of freedom,
  // and the per-channel noise estimates match the simulated noise.
  std::mt19937_64 rng(45);
  const RigidPayload payload = test::RandomPayload(rng);
  const Vector10d truth = test::ParametersOf(payload).vector();
  const int runs = 200;
  double chi2_sum = 0.0;
  int inside_95 = 0;
  for (int r = 0; r < runs; ++r) {
    BatchLeastSquares<10> batch;
    for (const auto& s : test::TrajectorySamples(payload, 400, 100.0, 5, 0.2, 0.01, 1000 + r)) {
      ASSERT_EQ(batch.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    }
    const auto sol = batch.Solve();
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sol.channel_sigma[c], 0.2, 0.03);
    for (int c = 3; c < 6; ++c) EXPECT_NEAR(sol.channel_sigma[c], 0.01, 0.0015);
    const Vector10d e = sol.theta - truth;
    const double chi2 = e.dot(sol.covariance.ldlt().solve(e));
    chi2_sum += chi2;
    if (chi2 < 18.307) ++inside_95;  // χ²₁₀ 95 % quantile
  }
  // Mean of χ²₁₀ is 10 with standard error √(20/200) ≈ 0.32 over 200 runs.
  EXPECT_NEAR(chi2_sum / runs, 10.0, 1.5);
  EXPECT_NEAR(inside_95 / double(runs), 0.95, 0.04);
}

TEST(BatchLeastSquares, EmptyEstimatorIsNotSolved) {
  const BatchLeastSquares<10> batch;
  EXPECT_FALSE(batch.Solve().solved);
  EXPECT_THROW(BatchLeastSquares<10>(BatchLeastSquaresOptions{Vec6::Zero()}), std::invalid_argument);
}

TEST(BatchLeastSquares, ResetForgetsEverything) {
  std::mt19937_64 rng(46);
  const RigidPayload payload = test::RandomPayload(rng);
  BatchLeastSquares<10> batch;
  for (const auto& s : test::TrajectorySamples(payload, 100, 100.0, 5)) (void)batch.Update(Y<10>(s.motion), s.wrench);
  batch.Reset();
  EXPECT_EQ(batch.samples_used(), 0u);
  EXPECT_EQ(batch.information(), ParamMatrix<10>::Zero());
}

}  // namespace
}  // namespace heft
