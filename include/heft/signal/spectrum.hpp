#pragma once
/// @file
/// Power spectra of a stream (Welch's averaged periodogram), in constant memory, and the band a
/// signal occupies above its white-noise floor: what `heft estimate --cutoff auto` sets its low-pass
/// cutoff from (docs/cli.md, docs/accuracy.md "The automatic cutoff").

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace heft {

/// Welch's method over `channels` channels: segments of `segment_length` samples (a power of two),
/// each overlapping the previous by half, mean and linear trend removed, weighted by the 4-term
/// Blackman–Harris window (side lobes below −92 dB, Harris 1978, so a strong low-frequency motion
/// leaks nothing measurable a few bins away), their periodograms averaged. A trailing part shorter
/// than a segment is not used. Memory: the segment buffer, the transform's tables and scratch and the
/// sums, about 5·channels·segment_length doubles, allocated at construction. Cost: one radix-2 FFT of
/// segment_length per channel and half segment, O(channels·log segment_length) per sample.
class WelchSpectrum {
 public:
  /// @throws std::invalid_argument unless channels ≥ 1, segment_length a power of two ≥ 16 and
  /// rate_hz > 0.
  WelchSpectrum(int channels, int segment_length, double rate_hz);

  /// Pushes one sample of `channels()` values.
  void Push(const double* values);
  /// Pushes `count` samples, row i at rows + i·stride (each `channels()` values): the same spectrum,
  /// to the last bit, and the same state as `count` calls of Push. On a spectrum with no sample yet
  /// the segments are read in place (no copy through the ring).
  void PushRows(const double* rows, std::size_t count, std::size_t stride);

  int channels() const noexcept { return channels_; }
  int segment_length() const noexcept { return segment_length_; }
  /// Segments averaged so far.
  int segments() const noexcept { return segments_; }
  /// Bins 0 … segment_length/2; bin k is at k·rate/segment_length Hz.
  int bins() const noexcept { return segment_length_ / 2 + 1; }
  double frequency(int bin) const noexcept { return bin * rate_hz_ / segment_length_; }
  double rate_hz() const noexcept { return rate_hz_; }
  /// One-sided power spectral density of `channel` at `bin` (unit²/Hz); 0 before the first segment.
  /// White noise of variance σ² has density 2σ²/rate.
  double Density(int channel, int bin) const;

 private:
  void ProcessSegment();  // transforms the segment in re_ (sample-major) and adds it to the sums

  int channels_;
  int segment_length_;
  double rate_hz_;
  std::vector<double> window_;
  double window_power_ = 0.0;     // Σ w²
  std::vector<double> buffer_;    // channels × segment_length, sample-major ring of the last segment
  std::size_t filled_ = 0;        // samples in the buffer (≤ segment_length)
  std::size_t head_ = 0;          // next slot
  std::size_t since_segment_ = 0; // samples since the last segment was processed
  int segments_ = 0;
  std::vector<double> sums_;      // channels × bins: Σ |X_k|² over the segments
  std::vector<double> re_, im_;   // FFT scratch, channels × segment_length, sample-major
  std::vector<double> twiddle_re_, twiddle_im_;  // per stage (span len at len/2 − 1): w^k, w = exp(−2πi/len)
  std::vector<std::pair<std::uint32_t, std::uint32_t>> swaps_;  // the bit-reversal permutation
  std::vector<double> mean_, sny_;  // per channel, scratch of the detrending
};

/// The band a signal occupies above white noise, per channel and overall.
struct SignalBand {
  /// The highest frequency (Hz) at which any channel's density exceeds `factor` × its noise floor;
  /// 0 when none does.
  double band_hz = 0.0;
  int channel = -1;                  ///< the channel that set band_hz (−1: none)
  std::vector<double> channel_band_hz;   ///< the same per channel
  std::vector<double> noise_floor;       ///< per channel: the median density over the upper half of the bins
  int segments = 0;
  double resolution_hz = 0.0;        ///< the bin spacing
};

/// Reads the band from a spectrum: each channel's noise floor is the median of its density over the
/// upper half of the bins (rate/4 … rate/2: white noise there, the motion of an arm far below), and
/// its band the highest bin whose density exceeds `factor` times that floor. With a factor of 10
/// (10 dB) a bin of pure noise crosses it with a probability of about 1e-6 for two averaged segments
/// (an averaged periodogram of white noise is χ² with 2·segments degrees of freedom; the median sits
/// at 0.84 of the mean), 1e-9 for three and far less for more, so the band is not set by the noise.
/// A false crossing could only raise the band, i.e. filter less. @throws std::invalid_argument if
/// factor ≤ 1 or no segment has been averaged.
SignalBand FindSignalBand(const WelchSpectrum& spectrum, double factor = 10.0);

}  // namespace heft
