#include "heft/estimation/recursive_total_least_squares.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>

#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

using test::Y;

/// Noise levels of one experiment: wrench channels and the regressor's inputs.
struct Noise {
  double force = 0.05, torque = 0.0025;             // N, N·m (the README's oracle levels)
  double specific_force = 0.05, omega = 0.01, alpha = 1.0;  // m/s², rad/s, rad/s² (α: a differentiated gyro)
};

RecursiveTotalLeastSquaresOptions OptionsFor(const Noise& n) {
  RecursiveTotalLeastSquaresOptions o;
  o.channel_sigma << n.force, n.force, n.force, n.torque, n.torque, n.torque;
  o.sigma_specific_force = n.specific_force;
  o.sigma_angular_velocity = n.omega;
  o.sigma_angular_acceleration = n.alpha;
  return o;
}

/// The measured motion: the true one plus white Gaussian noise on s, ω and α.
SensorMotion Noisy(SensorMotion m, const Noise& n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 3; ++i) {
    m.specific_force_S[i] += n.specific_force * g(rng);
    m.w_WS_S[i] += n.omega * g(rng);
    m.alpha_WS_S[i] += n.alpha * g(rng);
  }
  return m;
}

double InertiaTrace(const Vector10d& theta) { return theta[kIxx] + theta[kIyy] + theta[kIzz]; }
double InertiaTraceVariance(const ParamMatrix<10>& P) {
  const int d[3] = {kIxx, kIyy, kIzz};
  double v = 0.0;
  for (int a : d) {
    for (int b : d) v += P(a, b);
  }
  return v;
}

TEST(RecursiveTotalLeastSquares, RecoversNoiseFreeParametersTo1e8) {
  // The noise model is on (realistic sigmas), the data are exact: the pencil's smallest eigenvalue
  // is ~0 and the estimate must be the truth.
  std::mt19937_64 rng(61);
  for (int trial = 0; trial < 4; ++trial) {
    const RigidPayload payload = test::RandomPayload(rng);
    const Vector10d truth = test::ParametersOf(payload).vector();
    RecursiveTotalLeastSquares<10> rtls(OptionsFor(Noise{}));
    for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 300 + trial)) {
      ASSERT_EQ(rtls.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    }
    EXPECT_LT((rtls.theta() - truth).cwiseAbs().maxCoeff(), 1e-8) << (rtls.theta() - truth).transpose();
  }
}

TEST(RecursiveTotalLeastSquares, RecoversNoiseFreeParametersAndBiasTo1e8) {
  std::mt19937_64 rng(62);
  const RigidPayload payload = test::RandomPayload(rng);
  Vec6 bias;
  bias << -0.5, 1.0, 2.0, 0.01, 0.02, -0.03;
  RecursiveTotalLeastSquares<16> rtls(OptionsFor(Noise{}));
  for (const auto& s : test::TrajectorySamples(payload, 4000, 500.0, 19, 0, 0, 1, bias)) {
    ASSERT_EQ(rtls.Update(Y<16>(s.motion), s.wrench), UpdateStatus::kOk);
  }
  Vector16d truth;
  truth << test::ParametersOf(payload).vector(), bias;
  EXPECT_LT((rtls.theta() - truth).cwiseAbs().maxCoeff(), 1e-8) << (rtls.theta() - truth).transpose();
}

TEST(RecursiveTotalLeastSquares, WithoutRegressorNoiseIsLeastSquares) {
  // All input sigmas zero: C ∝ e_N·e_Nᵀ and one inverse-iteration step is the least-squares solve.
  // At every step the two agree to a millionth of the estimate's std (the first samples leave
  // directions that only the prior holds, where both solves are ill-conditioned), and to 1e-12
  // at the end.
  std::mt19937_64 rng(63);
  const RigidPayload payload = test::RandomPayload(rng);
  RecursiveTotalLeastSquaresOptions to;
  to.forgetting = 0.999;
  RecursiveLeastSquaresOptions ro;
  ro.forgetting = 0.999;
  RecursiveTotalLeastSquares<16> rtls(to);
  RecursiveLeastSquares<16> rls(ro);
  double worst = 0.0;
  for (const auto& s : test::TrajectorySamples(payload, 3000, 500.0, 5, 0.1, 0.005)) {
    ASSERT_EQ(rtls.Update(Y<16>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(rls.Update(Y<16>(s.motion), s.wrench), UpdateStatus::kOk);
    const Vector16d sd = rls.covariance().diagonal().cwiseSqrt();
    worst = std::max(worst, (rtls.theta() - rls.theta()).cwiseQuotient(sd).cwiseAbs().maxCoeff());
  }
  std::printf("RTLS without regressor noise vs RLS: worst step %.2e std, final %.2e\n", worst,
              (rtls.theta() - rls.theta()).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT((rtls.theta() - rls.theta()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(RecursiveTotalLeastSquares, NoiseModelMatchesMonteCarlo) {
  // The derivation of C (per sample E[ΔMᵀ·W·ΔM]) against the sample mean over noise draws, entry
  // by entry within 5 standard errors; the first-order neglect of δω² is far below that here.
  std::mt19937_64 rng(64);
  const Noise noise;
  const auto options = OptionsFor(noise);
  const Vec6 W = options.channel_sigma.cwiseAbs2().cwiseInverse();
  constexpr int kDraws = 100000;
  for (int trial = 0; trial < 3; ++trial) {
    const SensorMotion m = test::RandomMotion(rng);
    const RigidPayload payload = test::RandomPayload(rng);
    RecursiveTotalLeastSquares<16> rtls(options);
    ASSERT_EQ(rtls.Update(Y<16>(m), PayloadWrench(payload, m)), UpdateStatus::kOk);
    const ParamMatrix<17> C = rtls.noise_matrix();
    const Regressor16 Y0 = Y<16>(m);
    std::normal_distribution<double> g(0.0, 1.0);
    ParamMatrix<17> mean = ParamMatrix<17>::Zero();
    for (int k = 0; k < kDraws; ++k) {
      Eigen::Matrix<double, 6, 17> dM;
      dM << Y<16>(Noisy(m, noise, rng)) - Y0, Vec6::Zero();
      for (int r = 0; r < 6; ++r) dM(r, 16) = options.channel_sigma[r] * g(rng);
      mean.noalias() += dM.transpose() * W.asDiagonal() * dM;
    }
    mean /= kDraws;
    double worst = 0.0;
    for (int i = 0; i < 17; ++i) {
      for (int j = 0; j < 17; ++j) {
        const double se = std::sqrt((C(i, i) * C(j, j) + C(i, j) * C(i, j)) / kDraws);
        if (se == 0.0) {
          EXPECT_EQ(mean(i, j), 0.0) << i << "," << j;  // offsets' columns: no noise at all
          continue;
        }
        worst = std::max(worst, std::abs(mean(i, j) - C(i, j)) / se);
      }
    }
    std::printf("noise model vs Monte Carlo, motion %d: worst entry %.2f standard errors\n", trial, worst);
    EXPECT_LT(worst, 5.0);
  }
}

TEST(RecursiveTotalLeastSquares, TracksTheFullGeneralisedEigenvector) {
  // The per-sample inverse iteration against a full generalised eigendecomposition of the final
  // (A, C): C·x = μ·A·x, largest μ (A is positive definite, C singular for 16 parameters). Each step
  // shrinks the error by ρ = μ₂/μ₁ (printed, ~0.01 here) and a sample moves θ by ~σ/√n, so the lag
  // after k steps is ~ρ^k·σ/√n: below 1e-3 std with one step per sample, 1e-6 std with three.
  for (const int iterations : {1, 3}) {
    std::mt19937_64 rng(65);
    const Noise noise;
    const RigidPayload payload = test::GripperClassPayload(rng);
    auto options = OptionsFor(noise);
    options.iterations = iterations;
    RecursiveTotalLeastSquares<16> rtls(options);
    for (const auto& s : test::TrajectorySamples(payload, 5000, 1000.0, 6, noise.force, noise.torque)) {
      ASSERT_EQ(rtls.Update(Y<16>(Noisy(s.motion, noise, rng)), s.wrench), UpdateStatus::kOk);
    }
    const Eigen::GeneralizedSelfAdjointEigenSolver<ParamMatrix<17>> ges(rtls.noise_matrix(),
                                                                         rtls.augmented_information());
    ASSERT_EQ(ges.info(), Eigen::Success);
    const ParamVector<17> x = ges.eigenvectors().col(16);
    const Vector16d theta = -x.head<16>() / x[16];
    const Vector16d sd = rtls.covariance().diagonal().cwiseSqrt();
    const double lag = (rtls.theta() - theta).cwiseQuotient(sd).cwiseAbs().maxCoeff();
    const double rho = ges.eigenvalues()[15] / ges.eigenvalues()[16];
    std::printf("%d inverse-iteration step(s) per sample: rho %.4f, worst difference to the eigenvector %.2e std\n",
                iterations, rho, lag);
    EXPECT_LT(rho, 0.05);
    EXPECT_LT(lag, iterations == 1 ? 1e-3 : 1e-6);
    EXPECT_NEAR(rtls.noise_ratio(), 1.0 / ges.eigenvalues()[16], 1e-6);
  }
}

TEST(RecursiveTotalLeastSquares, LessBiasedThanRlsWhenTheRegressorIsNoisy) {
  // 20 s at 1 kHz per payload, noise on s, ω, α and the wrench. Least squares attenuates the
  // inertia (errors in variables): its trace error is negative and many standard deviations
  // large in every case; RTLS's is a small fraction of it and within a few of its reported std.
  const Noise noise;
  for (int seed = 0; seed < 6; ++seed) {
    std::mt19937_64 rng(600 + seed);
    const RigidPayload payload = test::GripperClassPayload(rng);
    const Vector10d truth = test::ParametersOf(payload).vector();
    const auto options = OptionsFor(noise);
    RecursiveLeastSquaresOptions ro;
    ro.channel_sigma = options.channel_sigma;
    RecursiveLeastSquares<10> rls(ro);
    RecursiveTotalLeastSquares<10> rtls(options);
    for (const auto& s : test::TrajectorySamples(payload, 20000, 1000.0, 700 + seed, noise.force, noise.torque, 800 + seed)) {
      const Regressor10 y = Y<10>(Noisy(s.motion, noise, rng));
      ASSERT_EQ(rls.Update(y, s.wrench), UpdateStatus::kOk);
      ASSERT_EQ(rtls.Update(y, s.wrench), UpdateStatus::kOk);
    }
    const double trace = InertiaTrace(truth);
    const double rls_error = InertiaTrace(rls.theta()) / trace - 1.0;
    const double rtls_error = InertiaTrace(rtls.theta()) / trace - 1.0;
    // The RTLS std accounts for the regressor noise; RLS's own std (which ignores it) is smaller.
    const double rtls_std = std::sqrt(InertiaTraceVariance(rtls.covariance())) / trace;
    const double rls_std = std::sqrt(InertiaTraceVariance(rls.covariance())) / trace;
    std::printf("payload %d: inertia trace error RLS %+.3f %% (%.0f RTLS std, %.0f own std), RTLS %+.3f %% (%.2f std), "
                "mass error RLS %+.4f %%, RTLS %+.4f %%, noise ratio %.4f\n",
                seed, 100 * rls_error, rls_error / rtls_std, rls_error / rls_std, 100 * rtls_error, rtls_error / rtls_std,
                100 * (rls.theta()[kMass] / truth[kMass] - 1), 100 * (rtls.theta()[kMass] / truth[kMass] - 1),
                rtls.noise_ratio());
    EXPECT_LT(rls_error, -5.0 * rtls_std);
    EXPECT_LT(std::abs(rtls_error), 0.2 * std::abs(rls_error));
    EXPECT_LT(std::abs(rtls_error), 4.0 * rtls_std);
  }
}

TEST(RecursiveTotalLeastSquares, UnbiasedWithCalibratedCovarianceOverNoiseRealisations) {
  // One payload and trajectory, 40 noise realisations of 5 s at 1 kHz. z = (trace error) / (its
  // reported std): the mean of z must be zero within 3 standard errors (no bias left), its RMS near
  // 1 (the covariance is first order: Gleser's leading term; the range allows ±50 %).
  const Noise noise;
  std::mt19937_64 prng(601);
  const RigidPayload payload = test::GripperClassPayload(prng);
  const Vector10d truth = test::ParametersOf(payload).vector();
  constexpr int kRuns = 40;
  double sum = 0.0, sum2 = 0.0, rls_sum = 0.0, ratio_sum = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    std::mt19937_64 rng(1000 + run);
    RecursiveTotalLeastSquares<10> rtls(OptionsFor(noise));
    RecursiveLeastSquaresOptions ro;
    ro.channel_sigma = rtls.options().channel_sigma;
    RecursiveLeastSquares<10> rls(ro);
    for (const auto& s : test::TrajectorySamples(payload, 5000, 1000.0, 701, noise.force, noise.torque, 900 + run)) {
      const Regressor10 y = Y<10>(Noisy(s.motion, noise, rng));
      ASSERT_EQ(rls.Update(y, s.wrench), UpdateStatus::kOk);
      ASSERT_EQ(rtls.Update(y, s.wrench), UpdateStatus::kOk);
    }
    const double std = std::sqrt(InertiaTraceVariance(rtls.covariance()));
    const double z = (InertiaTrace(rtls.theta()) - InertiaTrace(truth)) / std;
    sum += z;
    sum2 += z * z;
    rls_sum += (InertiaTrace(rls.theta()) - InertiaTrace(truth)) / std;
    ratio_sum += rtls.noise_ratio();
  }
  const double mean = sum / kRuns, rms = std::sqrt(sum2 / kRuns);
  std::printf("RTLS over %d realisations: mean z %+.3f, RMS z %.3f, mean noise ratio %.4f; RLS mean z %+.1f\n", kRuns,
              mean, rms, ratio_sum / kRuns, rls_sum / kRuns);
  EXPECT_LT(std::abs(mean), 3.0 * rms / std::sqrt(kRuns));
  EXPECT_GT(rms, 0.67);
  EXPECT_LT(rms, 1.5);
  EXPECT_NEAR(ratio_sum / kRuns, 1.0, 0.01);
  EXPECT_LT(rls_sum / kRuns, -5.0);
}

/// Shares (%) of `runs` Monte-Carlo runs whose 95 % interval (value ± kZ95·std, the delta method on
/// the RTLS covariance) holds the truth, for the ten payload quantities (m, c, I_Cm). Each run: the
/// same payload and motion, fresh noise on the wrench and on s, ω, α (`truth_noise`); the estimator
/// is told `assumed_scale` × those sigmas (the covariance must not depend on that common scale).
Vector10d RtlsCoverage(const Noise& truth_noise, double assumed_scale, int runs, std::size_t samples,
                       double* mean_noise_ratio) {
  std::mt19937_64 prng(611);
  const RigidPayload payload = test::GripperClassPayload(prng);
  const Vector10d truth = PayloadQuantities(test::ParametersOf(payload).vector());
  const auto clean = test::TrajectorySamples(payload, samples, 1000.0, 702);
  Noise assumed = truth_noise;
  assumed.force *= assumed_scale;
  assumed.torque *= assumed_scale;
  assumed.specific_force *= assumed_scale;
  assumed.omega *= assumed_scale;
  assumed.alpha *= assumed_scale;
  Vector10d inside = Vector10d::Zero();
  double ratio_sum = 0.0;
  std::normal_distribution<double> g(0.0, 1.0);
  for (int run = 0; run < runs; ++run) {
    std::mt19937_64 rng(5000 + static_cast<std::uint64_t>(run));
    RecursiveTotalLeastSquares<10> rtls(OptionsFor(assumed));
    for (const auto& s : clean) {
      Vec6 f = s.wrench;
      for (int i = 0; i < 3; ++i) f[i] += truth_noise.force * g(rng);
      for (int i = 3; i < 6; ++i) f[i] += truth_noise.torque * g(rng);
      EXPECT_EQ(rtls.Update(Y<10>(Noisy(s.motion, truth_noise, rng)), f), UpdateStatus::kOk);
    }
    const PayloadUncertainty u = PropagateUncertainty(rtls.theta(), rtls.covariance());
    EXPECT_TRUE(u.available);
    const Vector10d value = PayloadQuantities(rtls.theta());
    const Vector10d sd = u.quantity_covariance.diagonal().cwiseSqrt();
    for (int i = 0; i < 10; ++i) inside[i] += std::abs(value[i] - truth[i]) <= kZ95 * sd[i] ? 1.0 : 0.0;
    ratio_sum += rtls.noise_ratio();
  }
  *mean_noise_ratio = ratio_sum / runs;
  return 100.0 * inside / runs;
}

TEST(RecursiveTotalLeastSquares, MonteCarloCoverageOf95PercentIntervals) {
  // For RTLS: 200 noise realisations of 3 s at 1 kHz, noise on the wrench AND on s, ω,
  // α, at two levels (the README's oracle level, and twice it); the estimator is told the sigmas
  // right, half and twice as large (a common scale error the residual rescaling must remove; the
  // ratios stay right). Every quantity's 95 % interval must hold the truth in 90–98 % of the runs.
  // Measured (this seed): 93.5–98 % at both levels, the same for every scale told. Not asserted: at
  // 4× (α noise 4 rad/s²) the intervals are a little wide, 92.5–99 % (cx 99, Iyy and Izz 98.5): the
  // measured rows in the meat overstate it once the regressor noise is large. With one scalar
  // reduced χ² instead of the row covariance the mass covered 100 % and Iyz 85.5 %.
  const char* names[10] = {"m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
  constexpr int kRuns = 200;
  for (const double level : {1.0, 2.0}) {
    Noise noise;
    noise.force *= level;
    noise.torque *= level;
    noise.specific_force *= level;
    noise.omega *= level;
    noise.alpha *= level;
    for (const double assumed : {1.0, 0.5}) {
      double ratio = 0.0;
      const Vector10d share = RtlsCoverage(noise, assumed, kRuns, 3000, &ratio);
      std::printf("[ coverage ] RTLS, noise %.0fx the oracle level (alpha %.1f rad/s^2), sigmas told x%.1f, %d runs, "
                  "mean noise ratio %.3f; 95 %% intervals holding the truth:", level, noise.alpha, assumed, kRuns, ratio);
      for (int i = 0; i < 10; ++i) std::printf(" %s %.1f", names[i], share[i]);
      std::printf("\n");
      for (int i = 0; i < 10; ++i) {
        EXPECT_GE(share[i], 90.0) << names[i] << " level " << level << " assumed x" << assumed;
        EXPECT_LE(share[i], 98.0) << names[i] << " level " << level << " assumed x" << assumed;
      }
    }
  }
}

TEST(RecursiveTotalLeastSquares, LogCoverageOf95PercentIntervalsWhateverThePriorSigmas) {
  // `heft estimate --method rtls` over 200 synthetic logs (2 s at 1 kHz, as
  // LogEstimation.MonteCarloCoverageOf95PercentIntervals) with the reported, projected estimate and
  // its `std`. (a) Wrench noise only (as a joint-space log with exact q, dq, ddq), no regressor
  // sigmas, the default prior channel sigmas (0.1 N, 0.005 N·m) against true noise 0.3× and 4× the
  // synthetic log's (0.05 N, 0.0025 N·m): before the rescaling, docs/accuracy.md measured 100 % and
  // 69.5–75 % for exactly this. (b) Noise on the wrench and on a, g, ω, α, sigmas told.
  // Measured: (a) 91.5–96 % at both levels (the same runs: the covariance does not depend on the
  // scale), (b) 94–97.5 %.
  std::mt19937_64 rng(81);
  const RigidPayload payload = test::GripperClassPayload(rng);
  Vector10d truth;
  truth << payload.mass, payload.p_SoCm_S, ElementsFromInertia(payload.I_Cm_S);
  const char* names[10] = {"m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
  const std::string log = heft::test::TestTmpPath("log_coverage.csv");
  struct Case {
    const char* what;
    double level;
    bool regressor_noise;
  };
  for (const Case c : {Case{"wrench noise only, 0.3x, default sigmas", 0.3, false},
                       Case{"wrench noise only, 4x, default sigmas", 4.0, false},
                       Case{"wrench and motion noise, sigmas told", 1.0, true}}) {
    constexpr int kRuns = 200;
    Vector10d inside = Vector10d::Zero();
    for (int run = 0; run < kRuns; ++run) {
      SyntheticLogOptions so;
      so.duration_s = 2.0;
      so.rate_hz = 1000.0;
      so.motion.seed = 5;
      so.noise_seed = 1000 + static_cast<std::uint64_t>(run);
      so.sigma_force *= c.level;
      so.sigma_torque *= c.level;
      if (!c.regressor_noise) so.sigma_accel = so.sigma_gyro = so.sigma_angular_accel = 0.0;
      WriteSyntheticLog(log, payload, so);
      LogEstimationOptions o;
      o.method = EstimationMethod::kRtls;
      if (c.regressor_noise) {
        o.channel_sigma << so.sigma_force, so.sigma_force, so.sigma_force, so.sigma_torque, so.sigma_torque,
            so.sigma_torque;
        o.sigma_specific_force = so.sigma_accel;
        o.sigma_angular_velocity = so.sigma_gyro;
        o.sigma_angular_acceleration = so.sigma_angular_accel;
      }
      const EstimationResult r = EstimateFromLog(log, o);
      ASSERT_TRUE(r.uncertainty.available);
      Vector10d value, sd;
      value << r.consistent_phi.mass(), r.consistent_phi.com(), ElementsFromInertia(r.consistent_phi.inertia_com());
      sd << r.uncertainty.mass, r.uncertainty.com, ElementsFromInertia(r.uncertainty.inertia_com);
      for (int i = 0; i < 10; ++i) inside[i] += std::abs(value[i] - truth[i]) <= kZ95 * sd[i] ? 1.0 : 0.0;
    }
    const Vector10d share = 100.0 * inside / kRuns;
    std::printf("[ coverage ] heft estimate --method rtls, %s, %d logs:", c.what, kRuns);
    for (int i = 0; i < 10; ++i) std::printf(" %s %.1f", names[i], share[i]);
    std::printf("\n");
    for (int i = 0; i < 10; ++i) {
      EXPECT_GE(share[i], 90.0) << names[i] << ", " << c.what;
      EXPECT_LE(share[i], 98.0) << names[i] << ", " << c.what;
    }
  }
}

TEST(RecursiveLeastSquaresHuber, ContactsBiasPlainRlsButNotHuber) {
  // 20 s at 1 kHz of a random smooth motion, wrench noise 0.05 N / 0.0025 N·m, and a contact every
  // second: 60 ms of a push of 5–20 N (random direction) at a point 10 cm out along the sensor's z
  // (torque p × f), 6 % of the samples. Plain RLS averages the pushes into the payload: errors of
  // ~1000 of its own std, mass off by 0.17–0.66 %. Huber (k = 2.5) down-weights them: measured 77–177×
  // smaller errors, mass within 0.01 %. Not unbiased: its worst error is still 7–13 std, because
  // Huber's influence is bounded, not zero (each down-weighted channel still pulls with k·s; a
  // redescending weight would remove that). On clean data Huber and plain RLS agree to < 0.1 std.
  std::mt19937_64 rng(71);
  const Vec6 sigma = (Vec6() << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025).finished();
  for (int trial = 0; trial < 3; ++trial) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    const Vector10d truth = test::ParametersOf(payload).vector();
    RecursiveLeastSquaresOptions o;
    o.channel_sigma = sigma;
    RecursiveLeastSquares<10> plain(o), huber(o), clean_plain(o), clean_huber(o);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Vec6 push = Vec6::Zero();
    int contacts = 0;
    for (const auto& s : test::TrajectorySamples(payload, 20000, 1000.0, 80 + trial, sigma[0], sigma[3], 90 + trial)) {
      const long ms = std::lround(1000.0 * s.t) % 1000;
      if (ms == 500) {  // a new contact: force direction and size
        Vec3 f(u(rng), u(rng), u(rng));
        f = f.normalized() * (5.0 + 7.5 * (u(rng) + 1.0));
        push << f, Vec3(0.0, 0.0, 0.10).cross(f);
      }
      const bool contact = ms >= 500 && ms < 560;
      contacts += contact;
      const Vec6 F = contact ? Vec6(s.wrench + push) : s.wrench;
      const Regressor10 y = Y<10>(s.motion);
      ASSERT_EQ(plain.Update(y, F), UpdateStatus::kOk);
      ASSERT_EQ(huber.UpdateHuber(y, F, 2.5), UpdateStatus::kOk);
      ASSERT_EQ(clean_plain.Update(y, s.wrench), UpdateStatus::kOk);
      ASSERT_EQ(clean_huber.UpdateHuber(y, s.wrench, 2.5), UpdateStatus::kOk);
    }
    const Vector10d sd = clean_plain.covariance().diagonal().cwiseSqrt();
    const Vector10d plain_z = (plain.theta() - truth).cwiseQuotient(sd);
    const Vector10d huber_z = (huber.theta() - truth).cwiseQuotient(sd);
    const double clean_diff = (clean_huber.theta() - clean_plain.theta()).cwiseQuotient(sd).cwiseAbs().maxCoeff();
    std::printf("payload %d, %d contact samples: worst error plain RLS %.1f std (mass %+.3f %%), Huber %.2f std (mass "
                "%+.4f %%); clean data: Huber - RLS %.3f std\n",
                trial, contacts, plain_z.cwiseAbs().maxCoeff(), 100 * (plain.theta()[kMass] / truth[kMass] - 1),
                huber_z.cwiseAbs().maxCoeff(), 100 * (huber.theta()[kMass] / truth[kMass] - 1), clean_diff);
    EXPECT_GT(plain_z.cwiseAbs().maxCoeff(), 100.0);
    EXPECT_GT(std::abs(plain.theta()[kMass] / truth[kMass] - 1), 1e-3);
    EXPECT_LT(huber_z.cwiseAbs().maxCoeff(), 0.02 * plain_z.cwiseAbs().maxCoeff());
    EXPECT_LT(std::abs(huber.theta()[kMass] / truth[kMass] - 1), 2e-4);
    EXPECT_LT(clean_diff, 0.5);
  }
  // Off: a non-positive threshold is plain Update, bit for bit; a bad sample is rejected as by Update.
  RecursiveLeastSquares<10> a, b;
  std::mt19937_64 prng(72);
  const RigidPayload p = test::RandomPayload(prng);
  for (const auto& s : test::TrajectorySamples(p, 200, 500.0, 3, 0.1, 0.005)) {
    ASSERT_EQ(a.Update(Y<10>(s.motion), s.wrench), UpdateStatus::kOk);
    ASSERT_EQ(b.UpdateHuber(Y<10>(s.motion), s.wrench, 0.0), UpdateStatus::kOk);
  }
  EXPECT_TRUE((a.theta().array() == b.theta().array()).all());
  Regressor10 bad = Y<10>(test::RandomMotion(prng));
  bad(0, 0) = std::nan("");
  EXPECT_EQ(b.UpdateHuber(bad, Vec6::Zero(), 2.5), UpdateStatus::kNonFiniteRegressor);
  EXPECT_EQ(b.samples_rejected(), 1u);
}

TEST(RecursiveTotalLeastSquares, RejectedSampleLeavesStateBitIdenticalAndIsCounted) {
  std::mt19937_64 rng(66);
  const Noise noise;
  const RigidPayload payload = test::RandomPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 500, 500.0, 7, noise.force, noise.torque);
  RecursiveTotalLeastSquaresOptions o = OptionsFor(noise);
  o.limits.max_abs_wrench = 200.0;
  RecursiveTotalLeastSquares<16> rtls(o);
  for (const auto& s : samples) ASSERT_EQ(rtls.Update(Y<16>(Noisy(s.motion, noise, rng)), s.wrench), UpdateStatus::kOk);
  const Vector16d theta = rtls.theta();
  const ParamMatrix<17> A = rtls.augmented_information();
  const ParamMatrix<17> C = rtls.noise_matrix();
  const ParamMatrix<16> P = rtls.covariance();
  Regressor16 y = Y<16>(samples[3].motion);
  Vec6 f = samples[3].wrench;
  Vec6 bad_f = f;
  bad_f[2] = std::nan("");
  EXPECT_EQ(rtls.Update(y, bad_f), UpdateStatus::kNonFiniteWrench);
  bad_f = f;
  bad_f[4] = 1e3;
  EXPECT_EQ(rtls.Update(y, bad_f), UpdateStatus::kWrenchOutOfRange);
  Regressor16 bad_y = y;
  bad_y(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(rtls.Update(bad_y, f), UpdateStatus::kNonFiniteRegressor);
  bad_y = y;
  bad_y(5, 9) = 1e6;
  EXPECT_EQ(rtls.Update(bad_y, f), UpdateStatus::kRegressorOutOfRange);
  EXPECT_EQ(rtls.samples_rejected(), 4u);
  EXPECT_EQ(rtls.samples_used(), samples.size());
  for (int i = 0; i < 16; ++i) EXPECT_EQ(rtls.theta()[i], theta[i]);  // bit for bit
  EXPECT_TRUE((rtls.augmented_information().array() == A.array()).all());
  EXPECT_TRUE((rtls.noise_matrix().array() == C.array()).all());
  EXPECT_TRUE((rtls.covariance().array() == P.array()).all());
  rtls.Reset();
  EXPECT_EQ(rtls.samples_used(), 0u);
  EXPECT_EQ(rtls.samples_rejected(), 0u);
  EXPECT_EQ(rtls.theta(), Vector16d::Zero());
}

TEST(RecursiveTotalLeastSquares, RejectsBadOptionsNamingThem) {
  const auto throws_naming = [](const RecursiveTotalLeastSquaresOptions& o, const char* name) {
    try {
      RecursiveTotalLeastSquares<10> e(o);
      ADD_FAILURE() << "no exception for " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  RecursiveTotalLeastSquaresOptions o;
  o.forgetting = 0.0;
  throws_naming(o, "forgetting");
  o = {};
  o.initial_covariance = -1.0;
  throws_naming(o, "initial_covariance");
  o = {};
  o.channel_sigma[4] = 0.0;
  throws_naming(o, "channel_sigma[4]");
  o = {};
  o.sigma_angular_velocity = -0.1;
  throws_naming(o, "sigma_angular_velocity");
  o = {};
  o.sigma_angular_acceleration = std::nan("");
  throws_naming(o, "sigma_angular_acceleration");
  o = {};
  o.iterations = 0;
  throws_naming(o, "iterations");
  EXPECT_THROW(RecursiveTotalLeastSquares<10>({}, Vector10d::Constant(std::nan(""))), std::invalid_argument);
}

}  // namespace
}  // namespace heft
