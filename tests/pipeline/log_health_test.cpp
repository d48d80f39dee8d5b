// The per-sample statistics of src/pipeline/log_health.hpp against plain references written the
// direct way: the second-difference noise (a sum divided once, not a running mean) to 1e-12; the
// residual spectrum, whose phasors come
// from rotations between sincos anchors, as close to phasors from long double sincos as sincos at
// every bin is (both err by the rounding of the angle ω·t, ~1e-16·ω·t rad).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "heft/model/regressor.hpp"
#include "pipeline/log_health.hpp"

namespace heft {
namespace {

/// SecondDifferenceNoise as the formula reads: a running mean of the whole matrix.
struct ReferenceSecondDifferenceNoise {
  NoiseSignal prev[2] = {NoiseSignal::Zero(), NoiseSignal::Zero()};
  int seen = 0;
  std::size_t terms = 0;
  NoiseCovariance covariance = NoiseCovariance::Zero();

  void Push(const NoiseSignal& u) {
    if (!u.allFinite()) return;
    if (seen == 2) {
      NoiseSignal d = u - 2.0 * prev[0] + prev[1];
      if (terms >= SecondDifferenceNoise::kWarmup) {
        for (int c = 0; c < 12; ++c) {
          const double limit = SecondDifferenceNoise::kClip * std::sqrt(6.0 * covariance(c, c));
          d[c] = std::clamp(d[c], -limit, limit);
        }
      }
      ++terms;
      covariance += (d * d.transpose() / 6.0 - covariance) / static_cast<double>(terms);
    }
    prev[1] = prev[0];
    prev[0] = u;
    seen = std::min(seen + 1, 2);
  }
};

TEST(SecondDifferenceNoise, EqualsTheRunningMeanOfTheWholeMatrixTo1e12) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  SecondDifferenceNoise fast;
  ReferenceSecondDifferenceNoise reference;
  for (int i = 0; i < 5000; ++i) {
    NoiseSignal u;
    for (int c = 0; c < 12; ++c) u[c] = std::sin(0.01 * i * (c + 1)) + 0.01 * (c + 1) * noise(rng);
    if (i % 701 == 300) u[i % 12] += 50.0;  // jumps the clip catches
    if (i == 1234) u[3] = std::nan("");      // skipped by both
    fast.Push(u);
    reference.Push(u);
  }
  EXPECT_EQ(fast.terms, reference.terms);
  const NoiseCovariance C = fast.covariance(), R = reference.covariance;
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) {
      EXPECT_EQ(C(i, j), C(j, i));
      EXPECT_NEAR(C(i, j), R(i, j), 1e-12 * std::sqrt(R(i, i) * R(j, j))) << i << "," << j;
    }
  }
  // The clip held: the jumps of 50 did not count (the channels' noise is 0.01–0.12).
  EXPECT_LT(C.diagonal().maxCoeff(), 0.03);
}

/// ResidualSpectrum::CloseBlock as the formula reads: sincos at every bin, every entry of Y; the
/// phasor from Real's sincos, rounded to double.
template <class Real>
void ReferenceCloseBlock(ResidualSpectrum& r) {
  const double inv = 1.0 / static_cast<double>(r.block_n);
  const Regressor10 Y = r.block_Y * inv;
  const Vec6 F = r.block_F * inv;
  const double tb = r.block_t * inv;
  for (int k = 0; k < ResidualSpectrum::kBins; ++k) {
    const Real w = Real(6.283185307179586) * (Real(ResidualSpectrum::kFirstHz) + Real(ResidualSpectrum::kStepHz) * k);
    const auto c = static_cast<double>(std::cos(w * Real(tb))), s = static_cast<double>(-std::sin(w * Real(tb)));
    const auto u = static_cast<std::size_t>(k);
    r.dY_re[u] += c * Y;
    r.dY_im[u] += s * Y;
    r.dF_re[u] += c * F;
    r.dF_im[u] += s * F;
    r.dE_re[u] += c;
    r.dE_im[u] += s;
  }
  r.sum_Y += Y;
  r.sum_F += F;
  ++r.blocks;
  r.block_Y.setZero();
  r.block_F.setZero();
  r.block_t = 0.0;
  r.block_n = 0;
}

/// ResidualSpectrum::Push with ReferenceCloseBlock.
template <class Real>
void ReferencePush(ResidualSpectrum& r, double t, const Regressor10& Y, const Vec6& F) {
  if (!r.started) {
    r.started = true;
    r.origin = t;
    r.block_start = t;
  } else if (r.block_n > 0 && t - r.block_start >= ResidualSpectrum::kBlockSeconds) {
    ReferenceCloseBlock<Real>(r);
    r.block_start = t;
  }
  r.block_Y += Y;
  r.block_F += F;
  r.block_t += t - r.origin;
  ++r.block_n;
}

/// max |a − b| over the largest |b| of a bin's accumulators.
template <class M>
double RelativeGap(const std::array<M, ResidualSpectrum::kBins>& a, const std::array<M, ResidualSpectrum::kBins>& b) {
  double gap = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    gap = std::max(gap, (a[k] - b[k]).cwiseAbs().maxCoeff());
    scale = std::max(scale, b[k].cwiseAbs().maxCoeff());
  }
  return gap / scale;
}

/// A 60 s, 1 kHz swinging log's regressor and wrench, rigid (the regressor's zeros) or not.
void CompareSpectra(bool rigid) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  ResidualSpectrum fast, reference, precise;
  Vector10d phi;
  phi << 1.2, 0.01, -0.02, 0.06, 0.004, 1e-4, -2e-4, 0.005, 3e-4, 0.002;
  for (int i = 0; i < 60000; ++i) {
    const double t = 1e-3 * i + 3.0;
    SensorMotion m;
    m.specific_force_S = Vec3(std::sin(0.7 * t), std::cos(1.1 * t), 9.81 + 0.3 * std::sin(2.3 * t));
    m.w_WS_S = Vec3(0.5 * std::sin(0.9 * t), 0.4 * std::cos(1.7 * t), 0.3 * std::sin(0.4 * t));
    m.alpha_WS_S = Vec3(0.45 * std::cos(0.9 * t), -0.68 * std::sin(1.7 * t), 0.12 * std::cos(0.4 * t));
    Regressor10 Y = RigidRegressor(m);
    if (!rigid) Y(0, 7) = 0.1 * std::sin(0.2 * t);
    Vec6 F = Y * phi;
    F[2] += 0.2 * std::sin(6.283185307179586 * 2.3 * t);  // a line the rigid model cannot follow
    for (int c = 0; c < 6; ++c) F[c] += 0.02 * noise(rng);
    fast.Push(t, Y, F);
    ReferencePush<double>(reference, t, Y, F);
    ReferencePush<long double>(precise, t, Y, F);
  }
  ASSERT_EQ(fast.blocks, reference.blocks);
  // Within twice sincos-at-every-bin's own distance from the precise phasors, and that distance is
  // the angle's rounding (~1e-16·ω·t, ω·t up to 2π·10 Hz·63 s here) times the sums' conditioning.
  const double ref_gaps[4] = {RelativeGap(reference.dY_re, precise.dY_re), RelativeGap(reference.dY_im, precise.dY_im),
                              RelativeGap(reference.dF_re, precise.dF_re), RelativeGap(reference.dF_im, precise.dF_im)};
  const double fast_gaps[4] = {RelativeGap(fast.dY_re, precise.dY_re), RelativeGap(fast.dY_im, precise.dY_im),
                               RelativeGap(fast.dF_re, precise.dF_re), RelativeGap(fast.dF_im, precise.dF_im)};
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(ref_gaps[i], 1e-11) << i;
    EXPECT_LE(fast_gaps[i], 2.0 * ref_gaps[i]) << i << ": sincos at every bin " << ref_gaps[i];
  }
  if (rigid) {
    for (std::size_t k = 0; k < fast.dY_re.size(); ++k) {
      for (int r = 0; r < 3; ++r) {
        EXPECT_EQ(fast.dY_re[k](r + 3, 0), 0.0);
        for (int c = 4; c < 10; ++c) EXPECT_EQ(fast.dY_im[k](r, c), 0.0);
      }
    }
  }
  const Vec6 sigma = Vec6::Constant(0.02);
  const ResidualSpectrum::Line a = fast.StrongestUnexplainedLine(phi, sigma, 3.0);
  const ResidualSpectrum::Line b = reference.StrongestUnexplainedLine(phi, sigma, 3.0);
  ASSERT_TRUE(b.found);
  EXPECT_EQ(a.found, b.found);
  EXPECT_EQ(a.channel, b.channel);
  EXPECT_EQ(a.frequency_hz, b.frequency_hz);
  EXPECT_NEAR(b.frequency_hz, 2.3, 0.031);
  EXPECT_NEAR(a.amplitude, b.amplitude, 1e-12 * b.amplitude);
  EXPECT_NEAR(a.predicted, b.predicted, 1e-12 * b.amplitude);
}

TEST(ResidualSpectrum, IsAsCloseToPreciseSincosAsSincosAtEveryBinOnARigidRegressor) { CompareSpectra(true); }

TEST(ResidualSpectrum, IsAsCloseToPreciseSincosAsSincosAtEveryBinOnAnyRegressor) { CompareSpectra(false); }

}  // namespace
}  // namespace heft
