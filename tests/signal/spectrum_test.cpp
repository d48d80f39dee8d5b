#include "heft/signal/spectrum.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace heft {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WelchSpectrum, WhiteNoiseHasTheDensityTwoSigmaSquaredOverTheRate) {
  // Statistics oracle: white noise of variance σ² has the one-sided density 2σ²/fs at every
  // frequency. Averaged over the bins, 60 segments: within 3 %.
  const double fs = 1000.0, sigma = 0.3;
  WelchSpectrum w(2, 1024, fs);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, sigma);
  for (int k = 0; k < 31 * 1024; ++k) {
    const double x[2] = {n(rng), 2.0 * n(rng)};
    w.Push(x);
  }
  EXPECT_EQ(w.segments(), 61);
  for (int c = 0; c < 2; ++c) {
    double mean = 0.0;
    for (int b = 1; b < w.bins() - 1; ++b) mean += w.Density(c, b);
    mean /= w.bins() - 2;
    const double expected = 2.0 * sigma * sigma * (c == 0 ? 1.0 : 4.0) / fs;
    EXPECT_NEAR(mean / expected, 1.0, 0.03) << "channel " << c;
  }
}

TEST(WelchSpectrum, ASineHoldsItsPowerInItsBinsAndLeaksNothingFarAway) {
  // Parseval: the density integrated around the line is the sine's power A²/2 (within 1 %), and the
  // Blackman–Harris window keeps its leakage 6 bins away below 1e-9 of the peak. (The lowest bins
  // are left out: removing each segment's linear trend also removes the sine's small projection on a
  // line, which shows there, about 1e-3 of the peak.)
  const double fs = 500.0, f0 = 12.3, A = 2.0;
  WelchSpectrum w(1, 512, fs);
  for (int k = 0; k < 20 * 512; ++k) {
    const double x = A * std::sin(2 * kPi * f0 * k / fs) + 5.0 + 0.01 * k;  // offset and trend removed
    w.Push(&x);
  }
  const double df = w.frequency(1);
  const int peak = static_cast<int>(std::lround(f0 / df));
  double power = 0.0;
  for (int b = peak - 5; b <= peak + 5; ++b) power += w.Density(0, b) * df;
  EXPECT_NEAR(power / (A * A / 2), 1.0, 0.01);
  double peak_density = 0.0;
  for (int b = peak - 1; b <= peak + 1; ++b) peak_density = std::max(peak_density, w.Density(0, b));
  for (int b = 1; b < w.bins() - 1; ++b) {
    if (std::abs(b - peak) >= 6 && b >= 6) EXPECT_LT(w.Density(0, b), 1e-9 * peak_density) << "bin " << b;
  }
}

TEST(WelchSpectrum, RefusesBadArgumentsAndIsZeroBeforeTheFirstSegment) {
  EXPECT_THROW(WelchSpectrum(0, 64, 100.0), std::invalid_argument);
  EXPECT_THROW(WelchSpectrum(1, 48, 100.0), std::invalid_argument);
  EXPECT_THROW(WelchSpectrum(1, 8, 100.0), std::invalid_argument);
  EXPECT_THROW(WelchSpectrum(1, 64, 0.0), std::invalid_argument);
  WelchSpectrum w(1, 64, 100.0);
  const double x = 1.0;
  for (int k = 0; k < 63; ++k) w.Push(&x);
  EXPECT_EQ(w.segments(), 0);
  EXPECT_EQ(w.Density(0, 3), 0.0);
  EXPECT_THROW(FindSignalBand(w), std::invalid_argument);
  EXPECT_THROW(w.Density(1, 0), std::out_of_range);
  w.Push(&x);
  EXPECT_EQ(w.segments(), 1);
  for (int k = 0; k < 31; ++k) w.Push(&x);
  EXPECT_EQ(w.segments(), 1);
  w.Push(&x);  // half a segment later: the next, overlapping one
  EXPECT_EQ(w.segments(), 2);
}

TEST(FindSignalBand, FindsTheHighestLineAboveTheNoiseAndTheChannelThatHasIt) {
  // Channel 0: lines at 0.3, 0.7 and 1.2 Hz; channel 1: one line at 0.5 Hz; both in white noise.
  // The band is the 1.2 Hz line's bin (to the resolution), set by channel 0.
  const double fs = 1000.0;
  WelchSpectrum w(2, 8192, fs);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.05);
  for (int k = 0; k < 6 * 8192; ++k) {
    const double t = k / fs;
    const double x[2] = {std::sin(2 * kPi * 0.3 * t) + 0.5 * std::sin(2 * kPi * 0.7 * t) +
                             0.2 * std::sin(2 * kPi * 1.2 * t) + n(rng),
                         3.0 * std::cos(2 * kPi * 0.5 * t) + n(rng)};
    w.Push(x);
  }
  const SignalBand band = FindSignalBand(w);
  EXPECT_EQ(band.channel, 0);
  EXPECT_NEAR(band.band_hz, 1.2, 3 * band.resolution_hz);
  EXPECT_GE(band.band_hz, 1.2 - band.resolution_hz);
  EXPECT_NEAR(band.channel_band_hz[1], 0.5, 3 * band.resolution_hz);
  EXPECT_NEAR(band.noise_floor[0] / (2 * 0.05 * 0.05 / fs), 1.0, 0.1);
}

TEST(FindSignalBand, PureNoiseHasNoBand) {
  // 10 dB above the floor: no bin of pure noise crosses it, over 20 seeds × 6 channels × 2 segments
  // (the fewest the pipeline reads) and 20 × 6 × 10 segments.
  for (const int segments : {2, 10}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      WelchSpectrum w(6, 1024, 1000.0);
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> n(0.0, 1.0);
      for (int k = 0; k < (segments + 1) * 512; ++k) {
        double x[6];
        for (double& v : x) v = n(rng);
        w.Push(x);
      }
      ASSERT_EQ(w.segments(), segments);
      const SignalBand band = FindSignalBand(w);
      EXPECT_EQ(band.band_hz, 0.0) << "seed " << seed << ", " << segments << " segments";
      EXPECT_EQ(band.channel, -1);
    }
  }
}

}  // namespace
}  // namespace heft
