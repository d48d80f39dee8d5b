#include "heft/signal/spectrum.hpp"
#include "heft/signal/window.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace heft {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool IsPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

}  // namespace

std::vector<double> BlackmanHarrisWindow(int length) {
  constexpr double a0 = 0.35875, a1 = 0.48829, a2 = 0.14128, a3 = 0.01168;
  std::vector<double> w(static_cast<std::size_t>(std::max(length, 0)));
  for (int n = 0; n < length; ++n) {
    const double x = 2.0 * kPi * n / length;
    w[static_cast<std::size_t>(n)] = a0 - a1 * std::cos(x) + a2 * std::cos(2 * x) - a3 * std::cos(3 * x);
  }
  return w;
}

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
  const std::size_t L = static_cast<std::size_t>(segment_length);
  const std::size_t C = static_cast<std::size_t>(channels);
  window_ = BlackmanHarrisWindow(segment_length);
  for (const double w : window_) window_power_ += w * w;
  // The radix-2 FFT's twiddle factors, stage by stage (the stage of butterfly span `len` at offset
  // len/2 − 1): w_k = w^k for w = exp(−2πi/len), by the recurrence w_{k+1} = w_k·w from w_0 = 1.
  // The recurrence (not cos/sin of each angle) fixes the rounding the spectrum has always had.
  twiddle_re_.resize(L - 1);
  twiddle_im_.resize(L - 1);
  for (std::size_t len = 2; len <= L; len <<= 1) {
    const double angle = -2.0 * kPi / static_cast<double>(len);
    const double wr = std::cos(angle), wi = std::sin(angle);
    double cr = 1.0, ci = 0.0;
    for (std::size_t k = 0; k < len / 2; ++k) {
      twiddle_re_[len / 2 - 1 + k] = cr;
      twiddle_im_[len / 2 - 1 + k] = ci;
      const double next = cr * wr - ci * wi;
      ci = cr * wi + ci * wr;
      cr = next;
    }
  }
  for (std::size_t i = 1, j = 0; i < L; ++i) {  // the bit-reversal permutation, as pairs to swap
    std::size_t bit = L >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j |= bit;
    if (i < j) swaps_.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  }
  buffer_.assign(C * L, 0.0);
  sums_.assign(C * static_cast<std::size_t>(bins()), 0.0);
  re_.resize(C * L);
  im_.resize(C * L);
  mean_.resize(C);
  sny_.resize(C);
}

void WelchSpectrum::Push(const double* values) {
  const std::size_t L = static_cast<std::size_t>(segment_length_);
  std::copy(values, values + channels_, buffer_.begin() + static_cast<std::ptrdiff_t>(head_ * channels_));
  head_ = (head_ + 1) % L;
  filled_ = std::min(filled_ + 1, L);
  ++since_segment_;
  // The first segment when the buffer is full, then one every half segment.
  if (filled_ == L && (segments_ == 0 || since_segment_ >= L / 2)) {
    // Oldest sample first: the slot at head_.
    const std::size_t C = static_cast<std::size_t>(channels_);
    std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(head_ * C), buffer_.end(), re_.begin());
    std::copy(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(head_ * C),
              re_.begin() + static_cast<std::ptrdiff_t>((L - head_) * C));
    ProcessSegment();
    since_segment_ = 0;
  }
}

void WelchSpectrum::PushRows(const double* rows, std::size_t count, std::size_t stride) {
  const std::size_t L = static_cast<std::size_t>(segment_length_);
  const std::size_t C = static_cast<std::size_t>(channels_);
  if (filled_ != 0 || count < L) {  // a spectrum under way, or too few rows for a segment: one at a time
    for (std::size_t i = 0; i < count; ++i) Push(rows + i * stride);
    return;
  }
  // From the start: segments at rows 0, L/2, L, … read in place; the state after them is what
  // count calls of Push leave (the last L rows in the ring, head_ after the last row).
  std::size_t start = 0;
  for (; start + L <= count; start += L / 2) {
    for (std::size_t n = 0; n < L; ++n) std::copy_n(rows + (start + n) * stride, C, re_.begin() + static_cast<std::ptrdiff_t>(n * C));
    ProcessSegment();
  }
  const std::size_t last_end = start - L / 2 + L;  // one past the last segment's last row
  for (std::size_t i = count - L; i < count; ++i) {
    std::copy_n(rows + i * stride, C, buffer_.begin() + static_cast<std::ptrdiff_t>((i % L) * C));
  }
  head_ = count % L;
  filled_ = L;
  since_segment_ = count - last_end;
}

void WelchSpectrum::ProcessSegment() {
  // re_ holds the segment, sample-major (re_[n·C + c]); every channel goes through the same steps in
  // lockstep, each with the arithmetic of a transform of its own.
  const std::size_t L = static_cast<std::size_t>(segment_length_);
  const std::size_t C = static_cast<std::size_t>(channels_);
  const double mean_n = 0.5 * static_cast<double>(L - 1);
  double snn = 0.0;
  for (std::size_t n = 0; n < L; ++n) snn += (n - mean_n) * (n - mean_n);
  double* const re = re_.data();
  double* const im = im_.data();
  double* const mean = mean_.data();
  double* const sny = sny_.data();
  // Mean and linear trend removed, window applied.
  std::fill_n(mean, C, 0.0);
  for (std::size_t n = 0; n < L; ++n) {
    for (std::size_t c = 0; c < C; ++c) mean[c] += re[n * C + c];
  }
  for (std::size_t c = 0; c < C; ++c) mean[c] /= static_cast<double>(L);
  std::fill_n(sny, C, 0.0);
  for (std::size_t n = 0; n < L; ++n) {
    const double dn = n - mean_n;
    for (std::size_t c = 0; c < C; ++c) sny[c] += dn * (re[n * C + c] - mean[c]);
  }
  for (std::size_t c = 0; c < C; ++c) sny[c] /= snn;  // the slope
  for (std::size_t n = 0; n < L; ++n) {
    const double dn = n - mean_n;
    const double w = window_[n];
    for (std::size_t c = 0; c < C; ++c) re[n * C + c] = (re[n * C + c] - mean[c] - sny[c] * dn) * w;
  }
  std::fill_n(im, C * L, 0.0);
  // In-place iterative radix-2 FFT (decimation in time) of each channel.
  for (const auto& [i, j] : swaps_) {
    for (std::size_t c = 0; c < C; ++c) std::swap(re[i * C + c], re[j * C + c]);
  }
  for (std::size_t len = 2; len <= L; len <<= 1) {
    const double* const wr = twiddle_re_.data() + (len / 2 - 1);
    const double* const wi = twiddle_im_.data() + (len / 2 - 1);
    for (std::size_t start = 0; start < L; start += len) {
      for (std::size_t k = 0; k < len / 2; ++k) {
        const double cr = wr[k], ci = wi[k];
        double* const ar = re + (start + k) * C;
        double* const ai = im + (start + k) * C;
        double* const br = re + (start + k + len / 2) * C;
        double* const bi = im + (start + k + len / 2) * C;
        for (std::size_t c = 0; c < C; ++c) {
          const double tr = br[c] * cr - bi[c] * ci, ti = br[c] * ci + bi[c] * cr;
          br[c] = ar[c] - tr;
          bi[c] = ai[c] - ti;
          ar[c] += tr;
          ai[c] += ti;
        }
      }
    }
  }
  const std::size_t nb = static_cast<std::size_t>(bins());
  for (std::size_t c = 0; c < C; ++c) {
    double* sum = sums_.data() + c * nb;
    for (std::size_t k = 0; k < nb; ++k) sum[k] += re[k * C + c] * re[k * C + c] + im[k * C + c] * im[k * C + c];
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
