#include "heft/signal/zero_phase_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

namespace heft {
namespace {

/// The cascade written stage by stage as one vector operation after another, with the exact
/// re-summation when a ring wraps: what MovingAverageCascade::Push computes, spelled out.
template <int Dim>
struct ReferenceCascade {
  using Vector = Eigen::Matrix<double, Dim, 1>;
  int L;
  std::vector<Vector> ring[3];
  Vector sum[3];
  int count[3] = {0, 0, 0}, head[3] = {0, 0, 0};
  explicit ReferenceCascade(int length) : L(length) {
    for (int s = 0; s < 3; ++s) {
      ring[s].assign(static_cast<std::size_t>(L), Vector::Zero());
      sum[s].setZero();
    }
  }
  bool Push(const Vector& input, Vector& output) {
    Vector x = input;
    for (int s = 0; s < 3; ++s) {
      Vector& slot = ring[s][static_cast<std::size_t>(head[s])];
      if (count[s] == L) sum[s] -= slot;
      slot = x;
      sum[s] += x;
      if (++head[s] == L) {
        head[s] = 0;
        if (count[s] == L) {
          sum[s].setZero();
          for (const Vector& v : ring[s]) sum[s] += v;
        }
      }
      if (count[s] < L && ++count[s] < L) return false;
      x = sum[s] / static_cast<double>(L);
    }
    output = x;
    return true;
  }
};

TEST(MovingAverageCascade, EqualsTheStageByStageCascadeBitForBit) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int L : {1, 3, 7, 71}) {
    MovingAverageCascade<22> filter(L);
    ReferenceCascade<22> reference(L);
    for (int k = 0; k < 3000; ++k) {
      Eigen::Matrix<double, 22, 1> in;
      for (int c = 0; c < 22; ++c) in[c] = std::sin(0.003 * k * (c + 1)) * (1.0 + c) + 1e-3 * noise(rng);
      Eigen::Matrix<double, 22, 1> a = Eigen::Matrix<double, 22, 1>::Zero(), b = a;
      const bool ready = filter.Push(in, a);
      ASSERT_EQ(ready, reference.Push(in, b)) << L << " " << k;
      if (ready) ASSERT_EQ(0, std::memcmp(a.data(), b.data(), sizeof a)) << "length " << L << ", sample " << k;
      if (k == 1500) {  // after a reset, from empty rings again
        filter.Reset();
        reference = ReferenceCascade<22>(L);
      }
    }
  }
}

TEST(MovingAverageCascade, PassesStraightLinesExactlyWithZeroPhase) {
  // A symmetric FIR with unit DC gain reproduces any first-degree polynomial at the centred time.
  MovingAverageCascade<3> filter(7);
  EXPECT_EQ(filter.delay(), 9);
  std::vector<Eigen::Vector3d> in;
  int outputs = 0;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.01 * k;
    in.emplace_back(1.0 + 2.0 * t, -3.0 * t, 5.0);
    Eigen::Vector3d y;
    if (filter.Push(in.back(), y)) {
      ++outputs;
      EXPECT_NEAR((y - in[static_cast<std::size_t>(k - filter.delay())]).norm(), 0.0, 1e-12);
    }
  }
  EXPECT_EQ(outputs, 200 - 2 * filter.delay());
}

TEST(MovingAverageCascade, SineGainMatchesTheoryAndPhaseIsZero) {
  const double fs = 1000.0;
  const int L = 27;
  MovingAverageCascade<3> filter(L);
  for (double f : {1.0, 5.0, 10.0, 30.0}) {
    filter.Reset();
    const double w = 2 * std::numbers::pi * f;
    const double x = std::numbers::pi * f / fs;
    const double gain = std::pow(std::sin(L * x) / (L * std::sin(x)), 3);
    for (int k = 0; k < 3000; ++k) {
      Eigen::Vector3d y;
      const double t = k / fs;
      if (filter.Push(Eigen::Vector3d(std::sin(w * t), std::cos(w * t), 0.0), y)) {
        const double tc = (k - filter.delay()) / fs;
        EXPECT_NEAR(y[0], gain * std::sin(w * tc), 1e-12);
        EXPECT_NEAR(y[1], gain * std::cos(w * tc), 1e-12);
      }
    }
  }
}

TEST(MovingAverageCascade, DesignHitsTheRequestedCutoff) {
  for (double fs : {100.0, 500.0, 1000.0, 7000.0}) {
    for (double fc : {2.0, 5.0, 10.0}) {
      const int L = MovingAverageLengthForCutoff(fc, fs);
      EXPECT_EQ(L % 2, 1);
      const double actual = MovingAverageCascadeCutoff(L, fs);
      // Lengths are odd integers, so the cutoff is as close as the step of 2 allows.
      if (L > 5) EXPECT_NEAR(actual / fc, 1.0, 2.5 / L) << "fs " << fs << " fc " << fc << " L " << L;
      // |H(fc)| = 1/√2 at the reported cutoff.
      const double x = std::numbers::pi * actual / fs;
      if (L > 1) EXPECT_NEAR(std::pow(std::abs(std::sin(L * x) / (L * std::sin(x))), 3), std::sqrt(0.5), 1e-9);
    }
  }
  EXPECT_THROW(MovingAverageLengthForCutoff(0.0, 1000.0), std::invalid_argument);
  EXPECT_THROW(MovingAverageCascade<3>(4), std::invalid_argument);
}

TEST(MovingAverageCascade, RunningSumsDoNotDrift) {
  // Two million samples of a large offset plus a ripple at the Nyquist rate, which three stages of
  // length 5 pass with gain (1/5)³: the output stays 1e6 ± 8e-6 to 1e-8. Plain running sums would
  // random-walk by about √n·ε·1e6 ≈ 1e-7 here.
  MovingAverageCascade<3> filter(5);
  Eigen::Vector3d y;
  for (int k = 0; k < 2000000; ++k) {
    (void)filter.Push(Eigen::Vector3d(1e6 + (k % 2 ? 1e-3 : -1e-3), 0.1 * (k % 7), 0.0), y);
  }
  EXPECT_NEAR(std::abs(y[0] - 1e6), 8e-6, 1e-8);
}

TEST(MovingAverageCascade, NoiseGainIsTheVarianceRatioOfFilteredWhiteNoise) {
  // Σh² against the variance of white noise pushed through the streaming filter: 4·10⁵ outputs, so
  // the variance estimate's relative std is √(2·Σρ²/n) ≤ 1.8 % (Σρ² ≈ 61 for L = 69), 5 % is ≥ 2.8 of it.
  EXPECT_DOUBLE_EQ(MovingAverageCascadeNoiseGain(1), 1.0);
  EXPECT_NEAR(MovingAverageCascadeNoiseGain(3), 141.0 / 729.0, 1e-15);  // h = (1,3,6,7,6,3,1)/27
  for (const int length : {5, 27, 69}) {
    MovingAverageCascade<3> filter(length);  // three independent channels
    std::mt19937_64 rng(static_cast<std::uint64_t>(length));
    std::normal_distribution<double> normal(0.0, 1.0);
    double sum = 0.0, sum_sq = 0.0;
    int n = 0;
    Eigen::Vector3d x, y;
    while (n < 400000) {
      x << normal(rng), normal(rng), normal(rng);
      if (filter.Push(x, y)) {
        for (int c = 0; c < 3; ++c) {
          sum += y[c];
          sum_sq += y[c] * y[c];
        }
        n += 3;
      }
    }
    const double variance = sum_sq / n - (sum / n) * (sum / n);
    const double gain = MovingAverageCascadeNoiseGain(length);
    EXPECT_NEAR(variance / gain, 1.0, 0.05) << "length " << length;
    // Far below 1/L (one box): the cascade's response is spread over 3·(L−1)+1 taps.
    EXPECT_LT(gain, 1.0 / length);
  }
  EXPECT_THROW(MovingAverageCascadeNoiseGain(0), std::invalid_argument);
}

}  // namespace
}  // namespace heft
