#pragma once
/// @file
/// A streaming zero-phase low-pass filter: a cascade of three centred moving averages of odd length
/// L (a symmetric FIR, impulse response ≈ Gaussian). A symmetric FIR has linear phase, i.e. a pure
/// delay of 3·(L−1)/2 samples; reporting each output at the time of the input it is centred on
/// removes that delay, so the filter is zero-phase, like a forward-backward IIR pass but in
/// constant memory on a stream of any length. Gain |H(f)| = |sin(πfL/fs) / (L·sin(πf/fs))|³:
/// −3 dB at f ≈ 0.264·fs/L, side lobes below −39 dB. Each output costs O(Dim) whatever L is
/// (running sums, re-summed exactly once per L samples so rounding cannot drift).

#include <vector>

#include "heft/core/types.hpp"

namespace heft {

/// The odd moving-average length whose cascade has its −3 dB point nearest `cutoff_hz` at sample
/// rate `rate_hz`; at least 1 (no filtering). @throws std::invalid_argument on non-positive input.
int MovingAverageLengthForCutoff(double cutoff_hz, double rate_hz);
/// The −3 dB frequency (Hz) of the cascade of length `length` at sample rate `rate_hz`.
double MovingAverageCascadeCutoff(int length, double rate_hz);
/// Σh² of the cascade's impulse response (three boxes of 1/length): the factor by which the filter
/// scales the variance of white noise (1 for length 1). White noise of variance σ² leaves the filter
/// with variance σ²·Σh², but its spectral density at low frequency is unchanged; an estimator that
/// treats the filtered samples as independent therefore reports a covariance Σh² times too small
/// when the motion is slow compared with the filter. @throws std::invalid_argument if length < 1.
double MovingAverageCascadeNoiseGain(int length);

/// Three centred moving averages in cascade over vectors of `Dim` channels.
template <int Dim>
class MovingAverageCascade {
 public:
  using Vector = Eigen::Matrix<double, Dim, 1>;
  static constexpr int kStages = 3;

  /// Allocates the ring buffers (once). @throws std::invalid_argument if `length` is not odd and ≥ 1.
  explicit MovingAverageCascade(int length);

  /// Pushes one input. When the cascade is full, writes the output centred delay() samples back and
  /// returns true; during the first 3·(L−1) pushes after construction or Reset it returns false.
  /// Allocation-free.
  bool Push(const Vector& input, Vector& output) noexcept;

  /// Empties the buffers (after a gap in the data).
  void Reset() noexcept;

  int length() const noexcept { return length_; }
  /// Samples between an input and the output centred on it: 3·(L−1)/2.
  int delay() const noexcept { return kStages * (length_ - 1) / 2; }

  /// Saves or restores the filter's state (io/state_archive.hpp): rings, running sums, counts and
  /// heads. Restoring needs a filter of the same length and keeps the rings' storage.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("MovingAverageCascade");
    for (int s = 0; s < kStages; ++s) {
      ar.FixedLength(ring_[s]);
      ar.Value(sum_[s]);
      ar.Value(count_[s]);
      ar.Value(head_[s]);
      ar.Expect(count_[s] >= 0 && count_[s] <= length_ && head_[s] >= 0 && head_[s] < length_,
                "MovingAverageCascade: count in [0, L] and head in [0, L)");
    }
  }

 private:
  int length_;
  std::vector<Vector> ring_[kStages];  // last L inputs of each stage
  Vector sum_[kStages];
  int count_[kStages];  // inputs seen by each stage, saturating at L
  int head_[kStages];   // next slot to overwrite
};

extern template class MovingAverageCascade<3>;
extern template class MovingAverageCascade<6>;
extern template class MovingAverageCascade<22>;  // sensor-frame logs
extern template class MovingAverageCascade<1 + 6 + 2 * kMaxJoints>;  // joint-space logs

}  // namespace heft
