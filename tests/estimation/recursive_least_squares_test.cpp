#include "heft/estimation/recursive_least_squares.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstring>
#include <cstdio>
#include <limits>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/information_solve.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/model/regressor.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using test::Y;

TEST(RecursiveLeastSquares, RecoversNoiseFreeParametersTo1e8) {
  std::mt19937_64 rng(51);
  for (int trial = 0; trial < 5; ++trial) {
    const RigidPayload payload = test::RandomPayload(rng);
    const Vector10d truth = test::ParametersOf(payload).vector();
    RecursiveLeastSquares<10> rls;
    for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 200 + trial)) {
      ASSERT_EQ(rls.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    }
    EXPECT_LT((rls.theta() - truth).cwiseAbs().maxCoeff(), 1e-8) << (rls.theta() - truth).transpose();
  }
}

TEST(RecursiveLeastSquares, RecoversNoiseFreeParametersAndBiasTo1e8) {
  std::mt19937_64 rng(52);
  const RigidPayload payload = test::RandomPayload(rng);
  Vec6 bias;
  bias << -0.5, 1.0, 2.0, 0.01, 0.02, -0.03;
  RecursiveLeastSquares<16> rls;
  for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 9, 0, 0, 1, bias)) {
    ASSERT_EQ(rls.Update(Y<16>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  Vector16d truth;
  truth << test::ParametersOf(payload).vector(), bias;
  EXPECT_LT((rls.theta() - truth).cwiseAbs().maxCoeff(), 1e-8) << (rls.theta() - truth).transpose();
}

TEST(RecursiveLeastSquares, AgreesWithBatchOnNoisyData) {
  // Without forgetting, RLS minimises the same weighted cost as batch plus a weak prior.
  std::mt19937_64 rng(53);
  const RigidPayload payload = test::RandomPayload(rng);
  BatchLeastSquaresOptions bo;
  bo.reweight = false;
  BatchLeastSquares<10> batch(bo);
  RecursiveLeastSquaresOptions ro;
  ro.initial_covariance = 1e8;
  RecursiveLeastSquares<10> rls(ro);
  for (const auto& s : test::TrajectorySamples(payload, 3000, 300.0, 4, 0.1, 0.005)) {
    ASSERT_EQ(batch.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(rls.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  const auto sol = batch.Solve();
  EXPECT_LT((rls.theta() - sol.theta).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((rls.covariance() - sol.covariance).cwiseAbs().maxCoeff(), 1e-6 * sol.covariance.cwiseAbs().maxCoeff());
}

TEST(RecursiveLeastSquares, ForgettingTracksAPayloadChange) {
  std::mt19937_64 rng(54);
  const RigidPayload first = test::RandomPayload(rng);
  RigidPayload second = test::RandomPayload(rng);
  const auto a = test::TrajectorySamples(first, 3000, 500.0, 11);
  const auto b = test::TrajectorySamples(second, 3000, 500.0, 12);
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.995;  // memory ≈ 200 samples = 0.4 s
  RecursiveLeastSquares<10> rls(o);
  RecursiveLeastSquares<10> no_forgetting;
  for (const auto& s : a) {
    ASSERT_EQ(rls.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(no_forgetting.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  EXPECT_LT((rls.theta() - test::ParametersOf(first).vector()).cwiseAbs().maxCoeff(), 1e-8);
  for (const auto& s : b) {
    ASSERT_EQ(rls.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(no_forgetting.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  const Vector10d truth = test::ParametersOf(second).vector();
  EXPECT_LT((rls.theta() - truth).cwiseAbs().maxCoeff(), 1e-6) << (rls.theta() - truth).transpose();
  // Without forgetting the estimate is stuck between the two payloads: the test can fail.
  EXPECT_GT(std::abs(no_forgetting.theta()[kMass] - second.mass), 0.05 * std::abs(first.mass - second.mass));
}

TEST(RecursiveLeastSquares, CovarianceStaysBoundedWithoutExcitation) {
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.99;
  o.initial_covariance = 1.0;
  RecursiveLeastSquares<10> rls(o);
  SensorMotion still;  // no rotation, constant gravity: most directions never excited
  still.specific_force_S = Vec3(0, 0, 9.81);
  const Vec6 F = PayloadWrench(RigidPayload{1.0, Vec3(0, 0, 0.05), Mat3::Identity() * 1e-3}, still);
  for (int k = 0; k < 20000; ++k) ASSERT_EQ(rls.Update(Y<10>(still), F), UpdateStatus::kOk);
  // P ≤ P₀: no eigenvalue of the covariance above p₀, however long the excitation is missing.
  const Eigen::SelfAdjointEigenSolver<ParamMatrix<10>> eig(rls.covariance());
  EXPECT_LE(eig.eigenvalues().maxCoeff(), 1.0 + 1e-9);
  EXPECT_GT(eig.eigenvalues().maxCoeff(), 0.5);  // the unexcited directions sit at the bound
  EXPECT_TRUE(rls.theta().allFinite());
  // Forgetting towards the prior pulls the estimate towards θ₀ = 0 by about
  // (1 − λ)·P₀⁻¹ / (s²/σ_f²) = 0.01 / (9.81² / 0.1²) ≈ 1.04e-6 of the mass.
  EXPECT_NEAR(rls.theta()[kMass], 1.0, 1.2e-6);
  EXPECT_LT(rls.theta()[kMass], 1.0);
}

TEST(RecursiveLeastSquares, UnexcitedInformationNeverDropsBelowThePrior) {
  // Plain exponential forgetting would shrink an unexcited direction's information by 0.99 per
  // sample, to 1e-9 of the prior after 2000 samples (covariance wind-up); forgetting towards the
  // prior keeps it at P₀⁻¹.
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.99;
  o.initial_covariance = 1.0;
  RecursiveLeastSquares<10> rls(o);
  SensorMotion still;
  still.specific_force_S = Vec3(0, 0, 9.81);
  const Vec6 F = PayloadWrench(RigidPayload{1.0, Vec3(0, 0, 0.05), Mat3::Identity() * 1e-3}, still);
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(rls.Update(Y<10>(still), F), UpdateStatus::kOk);
  EXPECT_GE(rls.information()(kIxy, kIxy), 1.0 - 1e-12);
}

TEST(RecursiveLeastSquares, RejectedSampleLeavesTheStateUnchanged) {
  std::mt19937_64 rng(55);
  const RigidPayload payload = test::RandomPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 300, 100.0, 3, 0.05, 0.002);
  RecursiveLeastSquares<16> rls;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    if (k % 30 == 0) {
      const Vector16d theta = rls.theta();
      const ParamMatrix<16> P = rls.information();
      Vec6 bad = s.wrench;
      bad[1] = std::numeric_limits<double>::quiet_NaN();
      EXPECT_EQ(rls.Update(Y<16>(s.motion), bad), UpdateStatus::kNonFiniteWrench);
      Regressor16 huge = Y<16>(s.motion);
      huge(0, 0) = 1e300;
      EXPECT_EQ(rls.Update(huge, s.wrench), UpdateStatus::kRegressorOutOfRange);
      EXPECT_EQ(rls.theta(), theta);
      EXPECT_EQ(rls.information(), P);
    }
    ASSERT_EQ(rls.Update(Y<16>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  EXPECT_EQ(rls.samples_rejected(), 20u);
  EXPECT_EQ(rls.samples_used(), samples.size());
}

// Directional forgetting (ForgettingMode::kDirectional). A robot that stops re-measures mass and the
// horizontal first moment every sample and nothing else: exponential forgetting then lets every
// other direction's information decay to the prior (its std climbs by orders of magnitude), while
// directional forgetting keeps it. The standard deviations after 3000 samples of motion and after
// 30000 more of standing still (30 memories at λ = 0.999), at the sensor's noise level.
TEST(RecursiveLeastSquares, DirectionalForgettingKeepsTheCovarianceThroughAStillPeriod) {
  std::mt19937_64 rng(56);
  const RigidPayload payload = test::RandomPayload(rng);
  const Vector10d truth = test::ParametersOf(payload).vector();
  const double sf = 0.1, st = 0.005;
  const auto moving = test::TrajectorySamples(payload, 3000, 500.0, 13, sf, st, 7);
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.999;
  o.channel_sigma << sf, sf, sf, st, st, st;
  RecursiveLeastSquaresOptions d = o;
  d.forgetting_mode = ForgettingMode::kDirectional;
  RecursiveLeastSquares<10> exponential(o), directional(d);
  for (const auto& s : moving) {
    ASSERT_EQ(exponential.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(directional.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  const Vector10d std_exp_moving = exponential.covariance().diagonal().cwiseSqrt();
  const Vector10d std_dir_moving = directional.covariance().diagonal().cwiseSqrt();
  // Where there is data the two remember alike (same λ): within a factor 2 of each other.
  for (int i = 0; i < 10; ++i) {
    EXPECT_GT(std_dir_moving[i], 0.5 * std_exp_moving[i]) << i;
    EXPECT_LT(std_dir_moving[i], 2.0 * std_exp_moving[i]) << i;
  }
  // Stopped about where the motion ended: gravity alone, along the last specific force.
  SensorMotion still;
  still.specific_force_S = 9.81 * moving.back().motion.specific_force_S.normalized();
  const Vec6 F0 = PayloadWrench(payload, still);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 30000; ++k) {
    Vec6 F = F0;
    for (int c = 0; c < 6; ++c) F[c] += noise(rng) * (c < 3 ? sf : st);
    ASSERT_EQ(exponential.Update(Y<10>(still), F), UpdateStatus::kOk);
    ASSERT_EQ(directional.Update(Y<10>(still), F), UpdateStatus::kOk);
  }
  const Vector10d std_exp_still = exponential.covariance().diagonal().cwiseSqrt();
  const Vector10d std_dir_still = directional.covariance().diagonal().cwiseSqrt();
  std::printf("[ std after motion -> after standing still ] exponential Ixx %.3g -> %.3g, directional %.3g -> %.3g\n",
              std_exp_moving[kIxx], std_exp_still[kIxx], std_dir_moving[kIxx], std_dir_still[kIxx]);
  for (int i = 0; i < 10; ++i) {
    // Directional: what the still sensor does not re-measure keeps its std (within 5 %); what it
    // does re-measure (mass, the horizontal first moment) settles where exponential forgetting
    // settles too, the still data's own level (mass: 2.92e-4 → 3.22e-4 kg for both, when measured).
    EXPECT_LT(std_dir_still[i], 1.05 * std::max(std_dir_moving[i], std_exp_still[i])) << i;
  }
  // Exponential: the inertia's std climbs towards the prior's √p₀ = 100 (the test can fail).
  for (const int i : {kIxx, kIxy, kIxz, kIyy, kIyz, kIzz}) EXPECT_GT(std_exp_still[i], 100.0 * std_exp_moving[i]) << i;
  // And the estimate itself stays where the motion left it: within 4 of its std of the truth.
  for (int i = 0; i < 10; ++i) EXPECT_LT(std::abs(directional.theta()[i] - truth[i]), 4.0 * std_dir_still[i]) << i;
}

TEST(RecursiveLeastSquares, DirectionalForgettingTracksAPayloadChangeButMoreSlowly) {
  // The price of directional forgetting: a direction is forgotten only as fast as the samples
  // re-measure it, so after a change the weakly measured directions (the inertia, here) follow
  // slowly. The setting of ForgettingTracksAPayloadChange (noise-free, λ = 0.995, memory ≈ 200
  // samples): exponential forgetting is within 1e-6 of the new payload after 3000 samples; directional
  // forgetting needed about 21000 when measured (errors 7e-3 at 3000, 1.5e-4 at 10000, 1.6e-8 at 30000).
  std::mt19937_64 rng(54);
  const RigidPayload first = test::RandomPayload(rng);
  const RigidPayload second = test::RandomPayload(rng);
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.995;
  RecursiveLeastSquaresOptions d = o;
  d.forgetting_mode = ForgettingMode::kDirectional;
  RecursiveLeastSquares<10> exponential(o), directional(d);
  for (const auto& s : test::TrajectorySamples(first, 3000, 500.0, 11)) {
    ASSERT_EQ(exponential.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(directional.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  EXPECT_LT((directional.theta() - test::ParametersOf(first).vector()).cwiseAbs().maxCoeff(), 1e-8);
  const Vector10d truth = test::ParametersOf(second).vector();
  const auto error = [&](const RecursiveLeastSquares<10>& e) { return (e.theta() - truth).cwiseAbs().maxCoeff(); };
  int k = 0;
  for (const auto& s : test::TrajectorySamples(second, 30000, 500.0, 12)) {
    ASSERT_EQ(exponential.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(directional.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    if (++k == 3000) {
      std::printf("[ after 3000 samples ] error exponential %.3g, directional %.3g\n", error(exponential),
                  error(directional));
      EXPECT_LT(error(exponential), 1e-6);
      EXPECT_GT(error(directional), 100.0 * error(exponential));  // slower: documented, and watched
      EXPECT_LT(error(directional), 0.05);
    }
  }
  std::printf("[ after 30000 samples ] error directional %.3g\n", error(directional));
  EXPECT_LT(error(directional), 1e-6) << (directional.theta() - truth).transpose();
  const Eigen::SelfAdjointEigenSolver<ParamMatrix<10>> eig(directional.information());
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST(RecursiveLeastSquares, DirectionalForgettingRejectsASampleWithoutChangingTheState) {
  std::mt19937_64 rng(57);
  const RigidPayload payload = test::RandomPayload(rng);
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.99;
  o.forgetting_mode = ForgettingMode::kDirectional;
  RecursiveLeastSquares<16> rls(o);
  const auto samples = test::TrajectorySamples(payload, 300, 100.0, 3, 0.05, 0.002);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % 50 == 10) {
      const Vector16d theta = rls.theta();
      const ParamMatrix<16> info = rls.information();
      Vec6 bad = samples[k].wrench;
      bad[4] = std::numeric_limits<double>::infinity();
      EXPECT_EQ(rls.Update(Y<16>(samples[k].motion), bad), UpdateStatus::kNonFiniteWrench);
      EXPECT_EQ(rls.theta(), theta);
      EXPECT_EQ(rls.information(), info);
    }
    ASSERT_EQ(rls.Update(Y<16>(samples[k].motion), samples[k].wrench), UpdateStatus::kOk);
  }
  EXPECT_EQ(rls.samples_rejected(), 6u);
}

TEST(RecursiveLeastSquares, ForgettingModeNames) {
  EXPECT_EQ(ParseForgettingMode("directional"), ForgettingMode::kDirectional);
  EXPECT_EQ(ParseForgettingMode(ToString(ForgettingMode::kExponential)), ForgettingMode::kExponential);
  EXPECT_THROW(ParseForgettingMode("bounded"), std::invalid_argument);
}

TEST(RecursiveLeastSquares, RejectsBadOptions) {
  RecursiveLeastSquaresOptions o;
  o.forgetting = 1.5;
  EXPECT_THROW(RecursiveLeastSquares<10>{o}, std::invalid_argument);
  o.forgetting = 0.0;
  EXPECT_THROW(RecursiveLeastSquares<10>{o}, std::invalid_argument);
  o = {};
  o.initial_covariance = -1;
  EXPECT_THROW(RecursiveLeastSquares<10>{o}, std::invalid_argument);
}


// --- The solve when read (information_solve.hpp) against an eager solve after every sample ---

/// The recursion of recursive_least_squares.hpp evaluated the straightforward way: Λ, η and
/// θ = D·(D·Λ·D)⁻¹·D·η (D = diag(Λ)^(−1/2)) after every sample; a sample whose solve fails is
/// rejected and leaves the state as it was. `block` > 1 is the documented batched form: the solve
/// only after every `block` accepted samples (or a read), a failure rejecting all of them.
template <int N>
class EagerRls {
 public:
  explicit EagerRls(const RecursiveLeastSquaresOptions& o, std::size_t block = 1)
      : o_(o), w_(o.channel_sigma.cwiseAbs2().cwiseInverse()), prior_(1.0 / o.initial_covariance), block_(block) {
    Reset();
  }
  void Reset() {
    info_ = prior_ * ParamMatrix<N>::Identity();
    eta_.setZero();
    theta_.setZero();
    good_info_ = info_;
    good_eta_ = eta_;
    pending_ = used_ = rejected_ = 0;
  }
  static ParamMatrix<N> Covariance(const ParamMatrix<N>& info) {
    const ParamVector<N> d = info.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * info * d.asDiagonal());
    ParamMatrix<N> P = d.asDiagonal() * llt.solve(ParamMatrix<N>::Identity()) * d.asDiagonal();
    return 0.5 * (P + P.transpose());
  }
  /// kOk, a CheckSample status, or kNumericalFailure when this sample's solve failed (for block > 1:
  /// the solve it triggered; the samples since the last solve are then rejected).
  UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F, double huber = 0.0) {
    const UpdateStatus status = CheckSample<N>(Y, F, o_.limits);
    if (status != UpdateStatus::kOk) {
      ++rejected_;
      return status;
    }
    const double lambda = o_.forgetting;
    const bool directional = lambda < 1.0 && o_.forgetting_mode == ForgettingMode::kDirectional;
    if (huber > 0.0 || directional) (void)Solve();  // these need θ and P of the state before the sample
    Vec6 weight = w_;
    if (huber > 0.0) {
      const ParamMatrix<N> P = Covariance(good_info_);
      const Vec6 e = F - Y * theta_;
      const Eigen::Matrix<double, 6, N> YP = Y * P;
      for (int c = 0; c < 6; ++c) {
        const double z = std::abs(e[c]) / std::sqrt(1.0 / w_[c] + YP.row(c).dot(Y.row(c)));
        if (std::isfinite(z) && z > huber) weight[c] *= huber / z;
      }
    }
    const Eigen::Matrix<double, N, 6> YtW = Y.transpose() * weight.asDiagonal();
    ParamMatrix<N> info;
    ParamVector<N> eta;
    if (directional) {
      const Eigen::Matrix<double, 6, N> G = w_.cwiseSqrt().asDiagonal() * Y;
      const Mat6 S = G * Covariance(info_) * G.transpose();
      const Eigen::SelfAdjointEigenSolver<Mat6> eig(0.5 * (S + S.transpose()));
      Vec6 inverse = Vec6::Zero();
      const double largest = eig.eigenvalues().maxCoeff();
      for (int i = 0; i < 6; ++i) {
        if (largest > 0.0 && eig.eigenvalues()[i] > 1e-12 * largest) inverse[i] = 1.0 / eig.eigenvalues()[i];
      }
      const Eigen::Matrix<double, N, 6> GtU = G.transpose() * eig.eigenvectors();
      const ParamMatrix<N> seen = GtU * inverse.asDiagonal() * GtU.transpose();
      info = info_ - (1.0 - lambda) * seen;
      eta = eta_ - (1.0 - lambda) * (seen * theta_);
    } else {
      info = lambda * info_;
      info.diagonal().array() += (1.0 - lambda) * prior_;
      eta = lambda * eta_;  // θ₀ = 0
    }
    info.noalias() += YtW * Y;
    eta.noalias() += YtW * F;
    info_ = info;
    eta_ = eta;
    ++pending_;
    return pending_ >= block_ ? Solve() : UpdateStatus::kOk;
  }
  UpdateStatus Solve() {
    if (pending_ == 0) return UpdateStatus::kOk;
    const ParamVector<N> d = info_.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * info_ * d.asDiagonal());
    const ParamVector<N> theta = d.asDiagonal() * llt.solve(d.asDiagonal() * eta_);
    if (llt.info() != Eigen::Success || !theta.allFinite()) {
      rejected_ += pending_;
      pending_ = 0;
      info_ = good_info_;
      eta_ = good_eta_;
      return UpdateStatus::kNumericalFailure;
    }
    theta_ = theta;
    good_info_ = info_;
    good_eta_ = eta_;
    used_ += pending_;
    pending_ = 0;
    return UpdateStatus::kOk;
  }
  const ParamVector<N>& theta() { (void)Solve(); return theta_; }
  ParamMatrix<N> covariance() { (void)Solve(); return Covariance(info_); }
  const ParamMatrix<N>& information() { (void)Solve(); return info_; }
  const ParamVector<N>& eta() { (void)Solve(); return eta_; }
  std::size_t used() { (void)Solve(); return used_; }
  std::size_t rejected() { (void)Solve(); return rejected_; }

 private:
  RecursiveLeastSquaresOptions o_;
  Vec6 w_;
  double prior_;
  std::size_t block_;
  ParamMatrix<N> info_, good_info_;
  ParamVector<N> eta_, good_eta_, theta_;
  std::size_t pending_, used_, rejected_;
};

/// Every entry equal (==: the same double, ±0 alike).
template <class A, class B>
bool Same(const A& a, const B& b) {
  return (a.array() == b.array()).all();
}

/// Long noisy sequences with non-finite and out-of-range samples, resets, and reads at random
/// intervals (1 … 40 samples; every read forces the pending solve): θ, P, Λ and the counts of the
/// estimator equal the eager solve's at every read, to the last bit.
template <int N>
void ExpectLazyEqualsEager(const RecursiveLeastSquaresOptions& o, double huber, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const RigidPayload payload = test::RandomPayload(rng);
  Vec6 bias = Vec6::Zero();
  if constexpr (N == 16) bias << 0.3, -0.2, 0.5, 0.01, -0.02, 0.015;
  const auto samples = test::TrajectorySamples(payload, 6000, 500.0, seed, 0.1, 0.005, seed + 1, bias);
  RecursiveLeastSquares<N> lazy(o);
  EagerRls<N> eager(o);
  std::uniform_int_distribution<int> gap(1, 40), pick(0, 999);
  int next_read = gap(rng);
  std::size_t bad = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    RegressorMatrix<N> y = Y<N>(samples[k].motion);
    Vec6 f = samples[k].wrench;
    const int event = pick(rng);
    if (event < 10) f[event % 6] = std::numeric_limits<double>::quiet_NaN();
    if (event >= 10 && event < 15) y(event % 6, 1) = 1e7;  // beyond max_abs_regressor
    if (event == 999) {
      lazy.Reset();
      eager.Reset();
    }
    const UpdateStatus ls = huber > 0.0 ? lazy.UpdateHuber(y, f, huber) : lazy.Update(y, f);
    bad += ls != UpdateStatus::kOk;
    const UpdateStatus es = eager.Update(y, f, huber);
    ASSERT_EQ(ls, es) << k;
    if (--next_read == 0 || k + 1 == samples.size()) {
      next_read = gap(rng);
      ASSERT_TRUE(Same(lazy.theta(), eager.theta())) << k << "\n" << (lazy.theta() - eager.theta()).transpose();
      ASSERT_TRUE(Same(lazy.covariance(), eager.covariance())) << k;
      ASSERT_TRUE(Same(lazy.information(), eager.information())) << k;
      ASSERT_EQ(lazy.samples_used(), eager.used()) << k;
      ASSERT_EQ(lazy.samples_rejected(), eager.rejected()) << k;
    }
  }
  EXPECT_GT(bad, 40u);  // the bad samples were there (the counts restart at each reset)
}

TEST(RecursiveLeastSquaresSolveWhenRead, EqualsAnEagerSolveWithoutForgetting) {
  ExpectLazyEqualsEager<10>({}, 0.0, 301);
  ExpectLazyEqualsEager<16>({}, 0.0, 302);
}
TEST(RecursiveLeastSquaresSolveWhenRead, EqualsAnEagerSolveWithExponentialForgetting) {
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.999;
  ExpectLazyEqualsEager<10>(o, 0.0, 303);
  ExpectLazyEqualsEager<16>(o, 0.0, 304);
}
TEST(RecursiveLeastSquaresSolveWhenRead, EqualsAnEagerSolveWithDirectionalForgetting) {
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.995;
  o.forgetting_mode = ForgettingMode::kDirectional;
  ExpectLazyEqualsEager<10>(o, 0.0, 305);
  ExpectLazyEqualsEager<16>(o, 0.0, 306);
}
TEST(RecursiveLeastSquaresSolveWhenRead, EqualsAnEagerSolveWithHuberWeights) {
  ExpectLazyEqualsEager<10>({}, 2.5, 307);
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.998;
  ExpectLazyEqualsEager<16>(o, 2.0, 308);
  o.forgetting_mode = ForgettingMode::kDirectional;
  ExpectLazyEqualsEager<10>(o, 2.5, 309);
}

/// Standing still, tilted, without forgetting: the first moment along gravity is not observable and
/// its information stays at the prior's while the rest grows, so the equilibrated Λ loses positive
/// definiteness in floating point after some samples (with p₀ = 2e6, after about a thousand; with
/// the default p₀ = 1e4 after about 2e5, 200 s at 1 kHz) and every later sample is rejected.
std::vector<std::pair<Regressor10, Vec6>> StillTiltedSamples(std::size_t count) {
  std::mt19937_64 rng(311);
  std::normal_distribution<double> noise(0.0, 1.0);
  SensorMotion still;
  still.specific_force_S = Vec3(3.0, 4.0, 8.0);
  const RigidPayload payload{1.2, Vec3(0.01, -0.02, 0.07), Vec3(4e-3, 3e-3, 2e-3).asDiagonal()};
  const Vec6 F0 = PayloadWrench(payload, still);
  std::vector<std::pair<Regressor10, Vec6>> out;
  for (std::size_t k = 0; k < count; ++k) {
    Vec6 F = F0;
    for (int c = 0; c < 6; ++c) F[c] += (c < 3 ? 0.1 : 0.005) * noise(rng);
    out.emplace_back(Y<10>(still), F);
  }
  return out;
}

TEST(RecursiveLeastSquaresSolveWhenRead, ANumericalFailureRejectsExactlyTheFailingSampleWhenSolvedEachSample) {
  RecursiveLeastSquaresOptions o;
  o.initial_covariance = 2e6;
  const auto samples = StillTiltedSamples(3000);
  RecursiveLeastSquares<10> lazy(o);
  EagerRls<10> eager(o);
  std::size_t failures = 0;
  for (const auto& [y, f] : samples) {
    ASSERT_EQ(lazy.Update(y, f), UpdateStatus::kOk);
    const UpdateStatus ls = lazy.Solve();
    ASSERT_EQ(ls, eager.Update(y, f));
    failures += ls == UpdateStatus::kNumericalFailure;
    ASSERT_TRUE(Same(lazy.theta(), eager.theta()));
    ASSERT_TRUE(Same(lazy.information(), eager.information()));
  }
  std::printf("[ still, tilted, p0 = 2e6 ] %zu of %zu samples rejected as numerical failures\n", failures,
              samples.size());
  EXPECT_GT(failures, 100u);  // the case is exercised
  EXPECT_LT(failures, samples.size() - 10);
  EXPECT_EQ(lazy.samples_rejected(), failures);
  EXPECT_EQ(lazy.samples_used() + lazy.samples_rejected(), samples.size());
}

TEST(RecursiveLeastSquaresSolveWhenRead, ANumericalFailureUnreadRejectsTheBlockSinceTheLastSolve) {
  RecursiveLeastSquaresOptions o;
  o.initial_covariance = 2e6;
  const auto samples = StillTiltedSamples(3000);
  RecursiveLeastSquares<10> lazy(o);
  EagerRls<10> blocks(o, detail::InformationSolve<10>::kMaxPendingSamples);
  std::size_t k = 0;
  for (const auto& [y, f] : samples) {
    ASSERT_EQ(lazy.Update(y, f), blocks.Update(y, f)) << k;  // the 16th of a block reports the failure
    if (++k % 700 == 0) {  // an occasional read, mid-block
      ASSERT_TRUE(Same(lazy.theta(), blocks.theta()));
      ASSERT_EQ(lazy.samples_rejected(), blocks.rejected());
    }
  }
  EXPECT_TRUE(Same(lazy.theta(), blocks.theta()));
  EXPECT_TRUE(Same(lazy.covariance(), blocks.covariance()));
  EXPECT_EQ(lazy.samples_rejected(), blocks.rejected());
  EXPECT_EQ(lazy.samples_used(), blocks.used());
  EXPECT_GT(lazy.samples_rejected(), 100u);
}

TEST(RecursiveLeastSquaresSolveWhenRead, SaveAndRestoreSolvesFirstAndKeepsTheFormat) {
  // VisitState writes the solved state; a restored estimator continues bit-identically.
  std::mt19937_64 rng(312);
  const auto samples = test::TrajectorySamples(test::RandomPayload(rng), 400, 500.0, 5, 0.1, 0.005);
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.999;
  RecursiveLeastSquares<10> a(o), b(o);
  for (std::size_t k = 0; k < 205; ++k) ASSERT_EQ(a.Update(Y<10>(samples[k].motion), samples[k].wrench), UpdateStatus::kOk);
  StateWriter w;
  a.VisitState(w);
  // The format is the eager one's: the tag, Λ, η, θ and the two counts of the solved state.
  EagerRls<10> eager(o);
  for (std::size_t k = 0; k < 205; ++k) ASSERT_EQ(eager.Update(Y<10>(samples[k].motion), samples[k].wrench), UpdateStatus::kOk);
  StateWriter expected;
  expected.Tag("RecursiveLeastSquares");
  expected.Value(eager.information());
  expected.Value(eager.eta());
  expected.Value(eager.theta());
  std::size_t used = eager.used(), rejected = eager.rejected();
  expected.Value(used);
  expected.Value(rejected);
  EXPECT_EQ(w.bytes(), expected.bytes());
  StateReader r(w.bytes());
  b.VisitState(r);
  EXPECT_TRUE(Same(b.theta(), eager.theta()));
  EXPECT_EQ(b.samples_used(), 205u);
  for (std::size_t k = 205; k < samples.size(); ++k) {
    ASSERT_EQ(a.Update(Y<10>(samples[k].motion), samples[k].wrench), UpdateStatus::kOk);
    ASSERT_EQ(b.Update(Y<10>(samples[k].motion), samples[k].wrench), UpdateStatus::kOk);
  }
  EXPECT_TRUE(Same(a.theta(), b.theta()));
  EXPECT_TRUE(Same(a.covariance(), b.covariance()));
}

// detail::LltFactor is Eigen::LLT without its L1 norm: the same factor and solutions, bit for bit,
// and the same verdict on a matrix that is not positive definite.
template <int N>
void CompareLltFactor(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (int it = 0; it < 500; ++it) {
    ParamMatrix<N> B;
    for (int i = 0; i < N * N; ++i) B.data()[i] = n(rng) * std::pow(10.0, n(rng));
    // Every fourth matrix has the structure of a regressor's information: exact zeros (rows of B
    // zero beyond a random column, entries zeroed at random) and zeros in b, where Eigen's
    // triangular solves skip a division and the update after it.
    const bool structured = it % 4 == 1;
    if (structured) {
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j)
          if (j > i + static_cast<int>(rng() % N) || rng() % 5 == 0) B(i, j) = 0.0;
      B.diagonal().array() += 1.0;
    }
    ParamMatrix<N> A = B * B.transpose();
    if (it % 10 == 0) A(N / 2, N / 2) = -1.0;  // not positive definite
    if (it % 50 == 7) A(N - 1, N - 1) = 0.0;   // the last pivot, where the column update is a dot
    ParamVector<N> b;
    for (int i = 0; i < N; ++i) b[i] = structured && rng() % 3 == 0 ? 0.0 : n(rng);
    const Eigen::LLT<ParamMatrix<N>> eigen(A);
    detail::LltFactor<N> ours;
    ours.compute(A);
    ASSERT_EQ(ours.info(), eigen.info()) << it;
    if (eigen.info() != Eigen::Success) continue;
    const ParamMatrix<N> L0 = eigen.matrixL(), L1 = ours.matrixL();
    ASSERT_EQ(0, std::memcmp(L0.data(), L1.data(), sizeof L0)) << it;
    const ParamVector<N> x0 = eigen.solve(b), x1 = ours.solve(b);
    ASSERT_EQ(0, std::memcmp(x0.data(), x1.data(), sizeof x0)) << it;
    const ParamMatrix<N> P0 = eigen.solve(ParamMatrix<N>::Identity()), P1 = ours.solve(ParamMatrix<N>::Identity());
    ASSERT_EQ(0, std::memcmp(P0.data(), P1.data(), sizeof P0)) << it;
    ParamVector<N> y0 = b, y1 = b;
    eigen.matrixL().solveInPlace(y0);
    ours.matrixL().solveInPlace(y1);
    ASSERT_EQ(0, std::memcmp(y0.data(), y1.data(), sizeof y0)) << it;
  }
}

TEST(InformationSolve, LltFactorEqualsEigensLltBitForBit) {
  std::mt19937 rng(23);
  CompareLltFactor<6>(rng);  // the change detector's residual covariance
  CompareLltFactor<10>(rng);
  CompareLltFactor<11>(rng);  // the total least squares' augmented matrix
  CompareLltFactor<16>(rng);
  CompareLltFactor<17>(rng);
  CompareLltFactor<22>(rng);
  CompareLltFactor<33>(rng);  // 32 rows and more: Eigen's blocked factorisation
}

}  // namespace
}  // namespace heft
