#include "heft/signal/spectrum.hpp"
#include "heft/signal/window.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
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

// The spectrum as WelchSpectrum computed it before its transform ran the channels in lockstep from
// precomputed twiddles: one channel at a time from the ring, the twiddles by their recurrence inside
// each block. The test below holds the two to the same bits (the automatic cutoff must not move).
class ReferenceWelch {
 public:
  ReferenceWelch(int channels, int segment_length, double rate_hz)
      : C_(static_cast<std::size_t>(channels)), L_(static_cast<std::size_t>(segment_length)), rate_(rate_hz) {
    window_ = BlackmanHarrisWindow(segment_length);
    for (const double w : window_) window_power_ += w * w;
    buffer_.assign(C_ * L_, 0.0);
    sums_.assign(C_ * (L_ / 2 + 1), 0.0);
    re_.resize(L_);
    im_.resize(L_);
  }
  void Push(const double* values) {
    std::copy(values, values + C_, buffer_.begin() + static_cast<std::ptrdiff_t>(head_ * C_));
    head_ = (head_ + 1) % L_;
    filled_ = std::min(filled_ + 1, L_);
    ++since_;
    if (filled_ == L_ && (segments_ == 0 || since_ >= L_ / 2)) {
      Process();
      since_ = 0;
    }
  }
  int segments() const { return segments_; }
  double Density(std::size_t c, std::size_t k) const {
    if (segments_ == 0) return 0.0;
    const double edge = (k == 0 || k == L_ / 2) ? 1.0 : 2.0;
    return edge * sums_[c * (L_ / 2 + 1) + k] / (segments_ * rate_ * window_power_);
  }

 private:
  void Fft() {
    const std::size_t n = L_;
    for (std::size_t i = 1, j = 0; i < n; ++i) {
      std::size_t bit = n >> 1;
      for (; j & bit; bit >>= 1) j ^= bit;
      j |= bit;
      if (i < j) {
        std::swap(re_[i], re_[j]);
        std::swap(im_[i], im_[j]);
      }
    }
    for (std::size_t len = 2; len <= n; len <<= 1) {
      const double angle = -2.0 * kPi / static_cast<double>(len);
      const double wr = std::cos(angle), wi = std::sin(angle);
      for (std::size_t start = 0; start < n; start += len) {
        double cr = 1.0, ci = 0.0;
        for (std::size_t k = 0; k < len / 2; ++k) {
          const std::size_t a = start + k, b = a + len / 2;
          const double tr = re_[b] * cr - im_[b] * ci, ti = re_[b] * ci + im_[b] * cr;
          re_[b] = re_[a] - tr;
          im_[b] = im_[a] - ti;
          re_[a] += tr;
          im_[a] += ti;
          const double next = cr * wr - ci * wi;
          ci = cr * wi + ci * wr;
          cr = next;
        }
      }
    }
  }
  void Process() {
    const double mean_n = 0.5 * static_cast<double>(L_ - 1);
    double snn = 0.0;
    for (std::size_t n = 0; n < L_; ++n) snn += (n - mean_n) * (n - mean_n);
    for (std::size_t c = 0; c < C_; ++c) {
      double mean = 0.0;
      for (std::size_t n = 0; n < L_; ++n) {
        re_[n] = buffer_[((head_ + n) % L_) * C_ + c];
        mean += re_[n];
      }
      mean /= static_cast<double>(L_);
      double sny = 0.0;
      for (std::size_t n = 0; n < L_; ++n) sny += (n - mean_n) * (re_[n] - mean);
      const double slope = sny / snn;
      for (std::size_t n = 0; n < L_; ++n) {
        re_[n] = (re_[n] - mean - slope * (n - mean_n)) * window_[n];
        im_[n] = 0.0;
      }
      Fft();
      for (std::size_t k = 0; k <= L_ / 2; ++k) sums_[c * (L_ / 2 + 1) + k] += re_[k] * re_[k] + im_[k] * im_[k];
    }
    ++segments_;
  }
  std::size_t C_, L_;
  double rate_;
  std::vector<double> window_, buffer_, sums_, re_, im_;
  double window_power_ = 0.0;
  std::size_t filled_ = 0, head_ = 0, since_ = 0;
  int segments_ = 0;
};

TEST(WelchSpectrum, PushAndPushRowsGiveTheReferenceSpectrumToTheLastBit) {
  // A wrench-like signal (slow sines, an offset, a trend, noise) over 6 channels, rows of 16 values
  // (the stride of a sample kept in memory); row counts around segment boundaries.
  constexpr std::size_t kStride = 16;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2);
  const std::size_t max_rows = 5000;
  std::vector<double> rows(max_rows * kStride, 0.0);
  for (std::size_t i = 0; i < max_rows; ++i) {
    for (std::size_t c = 0; c < 6; ++c) {
      rows[i * kStride + c] = (c + 1.0) * std::sin(0.01 * (c + 1.0) * i) + 3.0 - 1e-3 * i + noise(rng);
    }
  }
  for (const int L : {16, 64, 1024, 2048}) {
    for (const std::size_t count : {std::size_t{15}, std::size_t{16}, std::size_t{1023}, std::size_t{1024},
                                    std::size_t{1536}, std::size_t{2047}, std::size_t{4999}}) {
      if (count < static_cast<std::size_t>(L) / 2) continue;
      ReferenceWelch reference(6, L, 1000.0);
      WelchSpectrum pushed(6, L, 1000.0), batched(6, L, 1000.0), mixed(6, L, 1000.0);
      for (std::size_t i = 0; i < count; ++i) {
        reference.Push(&rows[i * kStride]);
        pushed.Push(&rows[i * kStride]);
      }
      batched.PushRows(rows.data(), count, kStride);
      // Half in one batch, then the rest row by row and a last batch: the ring state carries over.
      mixed.PushRows(rows.data(), count / 2, kStride);
      const std::size_t third = count / 2 + (count - count / 2) / 2;
      for (std::size_t i = count / 2; i < third; ++i) mixed.Push(&rows[i * kStride]);
      mixed.PushRows(&rows[third * kStride], count - third, kStride);
      ASSERT_EQ(pushed.segments(), reference.segments()) << "L " << L << ", rows " << count;
      ASSERT_EQ(batched.segments(), reference.segments()) << "L " << L << ", rows " << count;
      ASSERT_EQ(mixed.segments(), reference.segments()) << "L " << L << ", rows " << count;
      for (int c = 0; c < 6; ++c) {
        for (int k = 0; k < pushed.bins(); ++k) {
          const double expected = reference.Density(static_cast<std::size_t>(c), static_cast<std::size_t>(k));
          ASSERT_EQ(pushed.Density(c, k), expected) << "L " << L << ", rows " << count << ", channel " << c << ", bin " << k;
          ASSERT_EQ(batched.Density(c, k), expected) << "L " << L << ", rows " << count << ", channel " << c << ", bin " << k;
          ASSERT_EQ(mixed.Density(c, k), expected) << "L " << L << ", rows " << count << ", channel " << c << ", bin " << k;
        }
      }
    }
  }
}

TEST(BlackmanHarrisWindow, IsHarrisPeriodicFourTermWindow) {
  // Harris 1978, table I: a0 − a1 + a2 − a3 = 6e-5 at n = 0, a0 + a1 + a2 + a3 = 1 at the centre,
  // symmetric about it (periodic form: w_n = w_{L−n}).
  const std::vector<double> w = BlackmanHarrisWindow(64);
  ASSERT_EQ(w.size(), 64u);
  EXPECT_NEAR(w[0], 6e-5, 1e-15);
  EXPECT_NEAR(w[32], 1.0, 1e-15);
  for (std::size_t n = 1; n < 64; ++n) EXPECT_NEAR(w[n], w[64 - n], 1e-15) << n;
  EXPECT_TRUE(BlackmanHarrisWindow(0).empty());
}

}  // namespace
}  // namespace heft
