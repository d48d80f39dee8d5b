#include "heft/estimation/parameter_kalman_filter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/model/regressor.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using test::Y;

TEST(ParameterKalmanFilter, RecoversNoiseFreeParametersTo1e8) {
  std::mt19937_64 rng(81);
  for (int trial = 0; trial < 4; ++trial) {
    const RigidPayload payload = test::RandomPayload(rng);
    const Vector10d truth = test::ParametersOf(payload).vector();
    ParameterKalmanFilter<10> kf;
    for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 400 + trial)) {
      ASSERT_EQ(kf.Update(Y<10>(s.motion), s.wrench, 1.0 / 500.0), UpdateStatus::kOk);
    }
    EXPECT_LT((kf.theta() - truth).cwiseAbs().maxCoeff(), 1e-8) << (kf.theta() - truth).transpose();
  }
}

TEST(ParameterKalmanFilter, RecoversNoiseFreeParametersAndBiasTo1e8) {
  // With process noise on: on exact data the random walk only changes how fast it converges.
  std::mt19937_64 rng(82);
  const RigidPayload payload = test::RandomPayload(rng);
  Vec6 bias;
  bias << -0.5, 1.0, 2.0, 0.01, 0.02, -0.03;
  ParameterKalmanFilterOptions o;
  o.process_noise.force_bias = 0.01;
  o.process_noise.torque_bias = 0.001;
  ParameterKalmanFilter<16> kf(o);
  for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 29, 0, 0, 1, bias)) {
    ASSERT_EQ(kf.Update(Y<16>(s.motion), s.wrench, 1.0 / 500.0), UpdateStatus::kOk);
  }
  Vector16d truth;
  truth << test::ParametersOf(payload).vector(), bias;
  EXPECT_LT((kf.theta() - truth).cwiseAbs().maxCoeff(), 1e-8) << (kf.theta() - truth).transpose();
}

TEST(ParameterKalmanFilter, WithoutProcessNoiseEqualsRls) {
  // Q = 0: the Kalman filter is recursive least squares without forgetting; on noisy data the two
  // agree to 1e-9 at the end and to a millionth of the std at every step, for both parameter
  // counts. (Both use the information form here, so this checks the plumbing; the prediction is
  // checked against an independent covariance-form filter below.)
  std::mt19937_64 rng(83);
  const RigidPayload payload = test::GripperClassPayload(rng);
  Vec6 bias;
  bias << 0.3, -0.2, 0.5, 0.01, -0.02, 0.005;
  const auto samples = test::TrajectorySamples(payload, 5000, 1000.0, 8, 0.1, 0.005, 5, bias);
  const auto run = [&](auto n_tag) {
    constexpr int N = decltype(n_tag)::value;
    ParameterKalmanFilter<N> kf;
    RecursiveLeastSquares<N> rls;
    double worst = 0.0;
    for (const auto& s : samples) {
      ASSERT_EQ(kf.Update(Y<N>(s.motion), s.wrench, 1e-3), UpdateStatus::kOk);
      ASSERT_EQ(rls.Update(Y<N>(s.motion), s.wrench), UpdateStatus::kOk);
      const ParamVector<N> sd = rls.covariance().diagonal().cwiseSqrt();
      worst = std::max(worst, (kf.theta() - rls.theta()).cwiseQuotient(sd).cwiseAbs().maxCoeff());
    }
    const double final_difference = (kf.theta() - rls.theta()).cwiseAbs().maxCoeff();
    const ParamMatrix<N> P = rls.covariance();
    const double cov_difference = (kf.covariance() - P).cwiseAbs().maxCoeff() / P.cwiseAbs().maxCoeff();
    std::printf("N = %d: KF (Q = 0) vs RLS: worst step %.2e std, final %.2e, covariance %.2e relative\n", N, worst,
                final_difference, cov_difference);
    EXPECT_LT(worst, 1e-6);
    EXPECT_LT(final_difference, 1e-9);
    EXPECT_LT(cov_difference, 1e-6);
  };
  run(std::integral_constant<int, 10>{});
  run(std::integral_constant<int, 16>{});
}

/// The textbook covariance-form filter in long double, Joseph update, as an independent oracle.
template <int N>
struct LongDoubleKalman {
  using LD = long double;
  Eigen::Matrix<LD, N, N> P;
  Eigen::Matrix<LD, N, 1> theta;
  Eigen::Matrix<LD, N, 1> q2;
  Eigen::Matrix<LD, 6, 1> r;
  void Update(const RegressorMatrix<N>& Yd, const Vec6& Fd, double dt) {
    const Eigen::Matrix<LD, 6, N> Yl = Yd.template cast<LD>();
    P.diagonal() += LD(dt) * q2;
    Eigen::Matrix<LD, 6, 6> S = Yl * P * Yl.transpose();
    S.diagonal() += r;
    const Eigen::Matrix<LD, N, 6> K = P * Yl.transpose() * S.inverse();
    theta += K * (Fd.cast<LD>() - Yl * theta);
    const Eigen::Matrix<LD, N, N> IKY = Eigen::Matrix<LD, N, N>::Identity() - K * Yl;
    P = IKY * P * IKY.transpose() + K * r.asDiagonal() * K.transpose();
    P = (0.5L * (P + P.transpose())).eval();
  }
};

TEST(ParameterKalmanFilter, MatchesALongDoubleCovarianceFormFilter) {
  // With process noise on every block: θ and P against the covariance-form recursion in long
  // double (64-bit mantissa), 4 s at 500 Hz with a drifting offset.
  std::mt19937_64 rng(86);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 2000, 500.0, 9, 0.1, 0.005, 6);
  ParameterKalmanFilterOptions o;
  o.process_noise = {1e-3, 1e-4, 1e-5, 0.02, 0.001};
  const auto run = [&](auto n_tag) {
    constexpr int N = decltype(n_tag)::value;
    ParameterKalmanFilter<N> kf(o);
    LongDoubleKalman<N> ref;
    ref.P = 1e4L * Eigen::Matrix<long double, N, N>::Identity();
    ref.theta.setZero();
    ref.q2 = kf.process_noise_variance().template cast<long double>();
    ref.r = o.channel_sigma.cwiseAbs2().cast<long double>();
    double worst = 0.0, worst_cov = 0.0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      Vec6 F = samples[k].wrench;
      F[2] += 0.1 * samples[k].t;
      const double dt = k == 0 ? 0.0 : 1.0 / 500.0;
      ASSERT_EQ(kf.Update(Y<N>(samples[k].motion), F, dt), UpdateStatus::kOk);
      ref.Update(Y<N>(samples[k].motion), F, dt);
      if (k < 100) continue;  // the first samples: directions held by the prior only
      const ParamMatrix<N> P = ref.P.template cast<double>();
      const ParamVector<N> sd = P.diagonal().cwiseSqrt();
      worst = std::max(worst, (kf.theta() - ref.theta.template cast<double>()).cwiseQuotient(sd).cwiseAbs().maxCoeff());
      const ParamMatrix<N> rel = (kf.covariance() - P).array() / (sd * sd.transpose()).array();
      worst_cov = std::max(worst_cov, rel.cwiseAbs().maxCoeff());
    }
    std::printf("N = %d: KF vs long-double covariance-form filter: worst %.2e std, covariance %.2e (of sd_i*sd_j)\n",
                N, worst, worst_cov);
    EXPECT_LT(worst, 1e-6);
    EXPECT_LT(worst_cov, 1e-6);
  };
  run(std::integral_constant<int, 10>{});
  run(std::integral_constant<int, 16>{});
}

TEST(ParameterKalmanFilter, TracksADriftingBiasBetterThanRls) {
  // 60 s at 500 Hz; the force offset drifts linearly by 1.5 N (z) and 0.6 N (x) over the run, the
  // torque offset by 0.03 N·m (thermal drift of a strain-gauge sensor), noise at the default
  // channel sigma. RLS without forgetting averages the drift; the KF with process noise on the
  // offsets only follows it and keeps the inertial parameters' full memory.
  std::mt19937_64 rng(84);
  const double rate = 500.0, duration = 60.0;
  const auto count = static_cast<std::size_t>(rate * duration);
  Vec6 drift_rate;  // per second
  drift_rate << 0.6, 0.0, 1.5, 0.0, 0.03, 0.0;
  drift_rate /= duration;
  for (int trial = 0; trial < 3; ++trial) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    const Vector10d phi = test::ParametersOf(payload).vector();
    const auto samples = test::TrajectorySamples(payload, count, rate, 30 + trial, 0.1, 0.005, 40 + trial);
    ParameterKalmanFilterOptions o;
    // Scalar picture (parameter_kalman_filter.hpp): lag r/(q·√J). q = 0.02 N/√s gives the force
    // offsets a memory of a few seconds at J = rate/σ² = 5e4 per second.
    o.process_noise.force_bias = 0.02;
    o.process_noise.torque_bias = 0.001;
    ParameterKalmanFilter<16> kf(o);
    RecursiveLeastSquares<16> rls;
    double kf_bias_sq = 0.0, rls_bias_sq = 0.0, kf_mass_sq = 0.0, rls_mass_sq = 0.0;
    int scored = 0;
    for (std::size_t k = 0; k < count; ++k) {
      const Vec6 bias = drift_rate * samples[k].t;
      const Vec6 F = samples[k].wrench + bias;
      const Regressor16 y = Y<16>(samples[k].motion);
      ASSERT_EQ(kf.Update(y, F, 1.0 / rate), UpdateStatus::kOk);
      ASSERT_EQ(rls.Update(y, F), UpdateStatus::kOk);
      if (samples[k].t < 10.0) continue;  // score after both have converged once
      ++scored;
      kf_bias_sq += (kf.theta().tail<3 + 3>().head<3>() - bias.head<3>()).squaredNorm();
      rls_bias_sq += (rls.theta().tail<6>().head<3>() - bias.head<3>()).squaredNorm();
      kf_mass_sq += std::pow(kf.theta()[kMass] - phi[kMass], 2);
      rls_mass_sq += std::pow(rls.theta()[kMass] - phi[kMass], 2);
    }
    const double kf_bias = std::sqrt(kf_bias_sq / scored), rls_bias = std::sqrt(rls_bias_sq / scored);
    const double kf_mass = std::sqrt(kf_mass_sq / scored), rls_mass = std::sqrt(rls_mass_sq / scored);
    std::printf("trial %d: RMS force-offset error KF %.4f N, RLS %.4f N; RMS mass error KF %.2e kg, RLS %.2e kg\n",
                trial, kf_bias, rls_bias, kf_mass, rls_mass);
    EXPECT_LT(kf_bias, 0.2 * rls_bias);
    EXPECT_LT(kf_mass, rls_mass);
  }
}

TEST(ParameterKalmanFilter, RejectedSampleLeavesStateBitIdenticalAndIsCounted) {
  std::mt19937_64 rng(85);
  const RigidPayload payload = test::RandomPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 500, 500.0, 7, 0.1, 0.005);
  ParameterKalmanFilterOptions o;
  o.process_noise.mass = 1e-3;
  o.process_noise.force_bias = 0.01;
  o.limits.max_abs_wrench = 200.0;
  ParameterKalmanFilter<16> kf(o);
  for (const auto& s : samples) ASSERT_EQ(kf.Update(Y<16>(s.motion), s.wrench, 2e-3), UpdateStatus::kOk);
  const Vector16d theta = kf.theta();
  const ParamMatrix<16> P = kf.covariance();
  const Regressor16 y = Y<16>(samples[3].motion);
  const Vec6 f = samples[3].wrench;
  Vec6 bad_f = f;
  bad_f[2] = std::nan("");
  EXPECT_EQ(kf.Update(y, bad_f, 2e-3), UpdateStatus::kNonFiniteWrench);
  bad_f = f;
  bad_f[4] = 1e3;
  EXPECT_EQ(kf.Update(y, bad_f, 2e-3), UpdateStatus::kWrenchOutOfRange);
  Regressor16 bad_y = y;
  bad_y(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(kf.Update(bad_y, f, 2e-3), UpdateStatus::kNonFiniteRegressor);
  bad_y = y;
  bad_y(5, 9) = 1e6;
  EXPECT_EQ(kf.Update(bad_y, f, 2e-3), UpdateStatus::kRegressorOutOfRange);
  EXPECT_EQ(kf.Update(y, f, -1e-3), UpdateStatus::kNumericalFailure);
  EXPECT_EQ(kf.Update(y, f, std::nan("")), UpdateStatus::kNumericalFailure);
  EXPECT_EQ(kf.samples_rejected(), 6u);
  EXPECT_EQ(kf.samples_used(), samples.size());
  for (int i = 0; i < 16; ++i) EXPECT_EQ(kf.theta()[i], theta[i]);  // bit for bit
  EXPECT_TRUE((kf.covariance().array() == P.array()).all());
  kf.Reset();
  EXPECT_EQ(kf.samples_used(), 0u);
  EXPECT_EQ(kf.samples_rejected(), 0u);
  EXPECT_EQ(kf.theta(), Vector16d::Zero());
  EXPECT_EQ(kf.covariance(), 1e4 * ParamMatrix<16>::Identity());
}

TEST(ParameterKalmanFilter, ProcessNoiseMapsOntoTheParameterBlocks) {
  ParameterKalmanFilterOptions o;
  o.process_noise = {1.0, 2.0, 3.0, 4.0, 5.0};
  const ParameterKalmanFilter<16> kf(o);
  Vector16d expected;
  expected << 1, 4, 4, 4, 9, 9, 9, 9, 9, 9, 16, 16, 16, 25, 25, 25;
  EXPECT_EQ(kf.process_noise_variance(), expected);
  const ParameterKalmanFilter<10> kf10(o);
  EXPECT_EQ(kf10.process_noise_variance(), expected.head<10>());
}

TEST(ParameterKalmanFilter, RejectsBadOptionsNamingThem) {
  const auto throws_naming = [](const ParameterKalmanFilterOptions& o, const char* name) {
    try {
      ParameterKalmanFilter<10> e(o);
      ADD_FAILURE() << "no exception for " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  ParameterKalmanFilterOptions o;
  o.process_noise.inertia = -1.0;
  throws_naming(o, "process_noise.inertia");
  o = {};
  o.process_noise.torque_bias = std::numeric_limits<double>::infinity();
  throws_naming(o, "process_noise.torque_bias");
  o = {};
  o.initial_covariance = 0.0;
  throws_naming(o, "initial_covariance");
  o = {};
  o.channel_sigma[1] = -0.1;
  throws_naming(o, "channel_sigma[1]");
  EXPECT_THROW(ParameterKalmanFilter<10>({}, Vector10d::Constant(std::nan(""))), std::invalid_argument);
}


/// The filter of parameter_kalman_filter.hpp evaluated the straightforward way, solving
/// θ = D·(D·Λ·D)⁻¹·D·η after every sample (a sample whose solve fails rejected).
template <int N>
class EagerKalman {
 public:
  explicit EagerKalman(const ParameterKalmanFilterOptions& o, const ParamVector<N>& q2)
      : o_(o), q2_(q2), w_(o.channel_sigma.cwiseAbs2().cwiseInverse()) {
    Reset();
  }
  void Reset() {
    info_ = (1.0 / o_.initial_covariance) * ParamMatrix<N>::Identity();
    eta_.setZero();
    theta_.setZero();
    used_ = rejected_ = 0;
  }
  UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F, double dt) {
    UpdateStatus status = CheckSample<N>(Y, F, o_.limits);
    if (status == UpdateStatus::kOk && !(dt >= 0.0 && std::isfinite(dt))) status = UpdateStatus::kNumericalFailure;
    if (status != UpdateStatus::kOk) {
      ++rejected_;
      return status;
    }
    ParamMatrix<N> info = info_;
    ParamVector<N> eta = eta_;
    const ParamVector<N> g = (dt * q2_).cwiseSqrt();
    if (g.maxCoeff() > 0.0) {  // P ← P + G², by Woodbury in Λ; η = Λ·θ
      const ParamMatrix<N> GL = g.asDiagonal() * info_;
      ParamMatrix<N> M = GL * g.asDiagonal();
      M.diagonal().array() += 1.0;
      const Eigen::LLT<ParamMatrix<N>> mllt(0.5 * (M + M.transpose()));
      const ParamMatrix<N> Z = mllt.matrixL().solve(GL);
      info.noalias() -= Z.transpose() * Z;
      info = (0.5 * (info + info.transpose())).eval();
      eta.noalias() = info * theta_;
    }
    const Eigen::Matrix<double, N, 6> YtW = Y.transpose() * w_.asDiagonal();
    info.noalias() += YtW * Y;
    eta.noalias() += YtW * F;
    const ParamVector<N> d = info.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * info * d.asDiagonal());
    const ParamVector<N> theta = d.asDiagonal() * llt.solve(d.asDiagonal() * eta);
    if (llt.info() != Eigen::Success || !theta.allFinite()) {
      ++rejected_;
      return UpdateStatus::kNumericalFailure;
    }
    info_ = info;
    eta_ = eta;
    theta_ = theta;
    ++used_;
    return UpdateStatus::kOk;
  }
  ParamMatrix<N> covariance() const {
    const ParamVector<N> d = info_.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * info_ * d.asDiagonal());
    ParamMatrix<N> P = d.asDiagonal() * llt.solve(ParamMatrix<N>::Identity()) * d.asDiagonal();
    return 0.5 * (P + P.transpose());
  }
  ParamMatrix<N> info_;
  ParamVector<N> eta_, theta_;
  std::size_t used_, rejected_;

 private:
  ParameterKalmanFilterOptions o_;
  ParamVector<N> q2_;
  Vec6 w_;
};

/// Long noisy sequences with bad samples (non-finite, out of range, negative dt), resets and reads
/// at random intervals: θ, P, Λ and the counts equal the eager filter's at every read, bit for bit.
template <int N>
void ExpectSolveWhenReadEqualsEager(const ParameterKalmanFilterOptions& o, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Vec6 bias = Vec6::Zero();
  if constexpr (N == 16) bias << 0.3, -0.2, 0.5, 0.01, -0.02, 0.015;
  const auto samples = test::TrajectorySamples(test::RandomPayload(rng), 6000, 1000.0, seed, 0.1, 0.005, seed + 1, bias);
  ParameterKalmanFilter<N> lazy(o);
  EagerKalman<N> eager(o, lazy.process_noise_variance());
  std::uniform_int_distribution<int> gap(1, 40), pick(0, 999);
  int next_read = gap(rng);
  std::size_t bad = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    RegressorMatrix<N> y = Y<N>(samples[k].motion);
    Vec6 f = samples[k].wrench;
    double dt = k == 0 ? 0.0 : 1e-3;
    const int event = pick(rng);
    if (event < 8) f[event % 6] = std::numeric_limits<double>::quiet_NaN();
    if (event >= 8 && event < 12) y(event % 6, 2) = -1e7;
    if (event >= 12 && event < 15) dt = -1e-3;
    if (event == 15) dt = 0.0;
    if (event == 999) {
      lazy.Reset();
      eager.Reset();
    }
    const UpdateStatus ls = lazy.Update(y, f, dt);
    bad += ls != UpdateStatus::kOk;
    ASSERT_EQ(ls, eager.Update(y, f, dt)) << k;
    if (--next_read == 0 || k + 1 == samples.size()) {
      next_read = gap(rng);
      ASSERT_TRUE((lazy.theta().array() == eager.theta_.array()).all()) << k;
      ASSERT_TRUE((lazy.covariance().array() == eager.covariance().array()).all()) << k;
      ASSERT_TRUE((lazy.information().array() == eager.info_.array()).all()) << k;
      ASSERT_EQ(lazy.samples_used(), eager.used_) << k;
      ASSERT_EQ(lazy.samples_rejected(), eager.rejected_) << k;
    }
  }
  EXPECT_GT(bad, 40u);  // the bad samples were there (the counts restart at each reset)
}

TEST(ParameterKalmanFilterSolveWhenRead, EqualsAnEagerSolveWithoutProcessNoise) {
  ExpectSolveWhenReadEqualsEager<10>({}, 401);
  ExpectSolveWhenReadEqualsEager<16>({}, 402);
}
TEST(ParameterKalmanFilterSolveWhenRead, EqualsAnEagerSolveWithProcessNoise) {
  ParameterKalmanFilterOptions o;
  o.process_noise = {1e-3, 1e-4, 1e-5, 0.02, 0.001};
  ExpectSolveWhenReadEqualsEager<10>(o, 403);
  ExpectSolveWhenReadEqualsEager<16>(o, 404);
  o.process_noise = {0.0, 0.0, 0.0, 0.02, 0.001};  // only the offsets drift
  ExpectSolveWhenReadEqualsEager<16>(o, 405);
}

}  // namespace
}  // namespace heft
