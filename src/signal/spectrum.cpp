#include "heft/signal/spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace heft {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool IsPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

/// In-place iterative radix-2 FFT (decimation in time) of length re.size(), a power of two.
void Fft(std::vector<double>& re, std::vector<double>& im) {
  const std::size_t n = re.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {  // bit-reversal permutation
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j |= bit;
    if (i < j) {
      std::swap(re[i], re[j]);
      std::swap(im[i], im[j]);
    }
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double angle = -2.0 * kPi / static_cast<double>(len);
    const double wr = std::cos(angle), wi = std::sin(angle);
    for (std::size_t start = 0; start < n; start += len) {
      double cr = 1.0, ci = 0.0;
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::size_t a = start + k, b = a + len / 2;
        const double tr = re[b] * cr - im[b] * ci, ti = re[b] * ci + im[b] * cr;
        re[b] = re[a] - tr;
        im[b] = im[a] - ti;
        re[a] += tr;
        im[a] += ti;
        const double next = cr * wr - ci * wi;
        ci = cr * wi + ci * wr;
        cr = next;
      }
    }
  }
}

}  // namespace

WelchSpectrum::WelchSpectrum(int channels, int segment_length, double rate_hz)
    : channels_(channels), segment_length_(segment_length), rate_hz_(rate_hz) {
  if (channels < 1) throw std::invalid_argument("WelchSpectrum: channels must be at least 1");
  if (!IsPowerOfTwo(segment_length) || segment_length < 16) {
    throw std::invalid_argument("WelchSpectrum: segment length must be a power of two of at least 16, got " +
                                std::to_string(segment_length));
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("WelchSpectrum: the sample rate must be positive and finite");
  }
  // The 4-term Blackman–Harris window, periodic form (Harris 1978, "On the use of windows for
  // harmonic analysis with the discrete Fourier transform", Proc. IEEE 66(1), table I).
  constexpr double a0 = 0.35875, a1 = 0.48829, a2 = 0.14128, a3 = 0.01168;
  window_.resize(static_cast<std::size_t>(segment_length));
  for (int n = 0; n < segment_length; ++n) {
    const double x = 2.0 * kPi * n / segment_length;
    window_[static_cast<std::size_t>(n)] = a0 - a1 * std::cos(x) + a2 * std::cos(2 * x) - a3 * std::cos(3 * x);
    window_power_ += window_[static_cast<std::size_t>(n)] * window_[static_cast<std::size_t>(n)];
  }
  buffer_.assign(static_cast<std::size_t>(channels) * segment_length, 0.0);
  sums_.assign(static_cast<std::size_t>(channels) * bins(), 0.0);
  re_.resize(static_cast<std::size_t>(segment_length));
  im_.resize(static_cast<std::size_t>(segment_length));
}

void WelchSpectrum::Push(const double* values) {
  const std::size_t L = static_cast<std::size_t>(segment_length_);
  std::copy(values, values + channels_, buffer_.begin() + static_cast<std::ptrdiff_t>(head_ * channels_));
  head_ = (head_ + 1) % L;
  filled_ = std::min(filled_ + 1, L);
  ++since_segment_;
  // The first segment when the buffer is full, then one every half segment.
  if (filled_ == L && (segments_ == 0 || since_segment_ >= L / 2)) {
    ProcessSegment();
    since_segment_ = 0;
  }
}

void WelchSpectrum::ProcessSegment() {
  const std::size_t L = static_cast<std::size_t>(segment_length_);
  const double mean_n = 0.5 * static_cast<double>(L - 1);
  double snn = 0.0;
  for (std::size_t n = 0; n < L; ++n) snn += (n - mean_n) * (n - mean_n);
  const int nb = bins();
  for (int c = 0; c < channels_; ++c) {
    // Oldest sample first: the slot at head_.
    double mean = 0.0;
    for (std::size_t n = 0; n < L; ++n) {
      re_[n] = buffer_[((head_ + n) % L) * channels_ + static_cast<std::size_t>(c)];
      mean += re_[n];
    }
    mean /= static_cast<double>(L);
    double sny = 0.0;
    for (std::size_t n = 0; n < L; ++n) sny += (n - mean_n) * (re_[n] - mean);
    const double slope = sny / snn;
    for (std::size_t n = 0; n < L; ++n) {
      re_[n] = (re_[n] - mean - slope * (n - mean_n)) * window_[n];
      im_[n] = 0.0;
    }
    Fft(re_, im_);
    double* sum = sums_.data() + static_cast<std::size_t>(c) * nb;
    for (int k = 0; k < nb; ++k) sum[k] += re_[static_cast<std::size_t>(k)] * re_[static_cast<std::size_t>(k)] +
                                           im_[static_cast<std::size_t>(k)] * im_[static_cast<std::size_t>(k)];
  }
  ++segments_;
}

double WelchSpectrum::Density(int channel, int bin) const {
  if (channel < 0 || channel >= channels_ || bin < 0 || bin >= bins()) {
    throw std::out_of_range("WelchSpectrum::Density: channel or bin out of range");
  }
  if (segments_ == 0) return 0.0;
  const double edge = (bin == 0 || bin == segment_length_ / 2) ? 1.0 : 2.0;  // one-sided
  return edge * sums_[static_cast<std::size_t>(channel) * bins() + static_cast<std::size_t>(bin)] /
         (segments_ * rate_hz_ * window_power_);
}

SignalBand FindSignalBand(const WelchSpectrum& spectrum, double factor) {
  if (!(factor > 1.0)) throw std::invalid_argument("FindSignalBand: the factor must exceed 1");
  if (spectrum.segments() == 0) throw std::invalid_argument("FindSignalBand: no segment averaged yet");
  SignalBand band;
  band.segments = spectrum.segments();
  band.resolution_hz = spectrum.frequency(1);
  const int nb = spectrum.bins();
  std::vector<double> upper;
  for (int c = 0; c < spectrum.channels(); ++c) {
    upper.clear();
    for (int k = nb / 2; k < nb - 1; ++k) upper.push_back(spectrum.Density(c, k));
    std::nth_element(upper.begin(), upper.begin() + static_cast<std::ptrdiff_t>(upper.size() / 2), upper.end());
    const double floor = upper[upper.size() / 2];
    band.noise_floor.push_back(floor);
    double f = 0.0;
    // Bin 0 is the mean, removed. A noise-free channel has a floor of rounding residues, so its band
    // reaches up to where they are: high, which keeps everything (there is no noise to remove).
    for (int k = nb - 2; k >= 1; --k) {
      if (spectrum.Density(c, k) > factor * floor && spectrum.Density(c, k) > 0.0) {
        f = spectrum.frequency(k);
        break;
      }
    }
    band.channel_band_hz.push_back(f);
    if (f > band.band_hz) {
      band.band_hz = f;
      band.channel = c;
    }
  }
  return band;
}

}  // namespace heft
