#pragma once
/// @file
/// Turns raw log samples into (t, Y, F) for the estimators: applies the wrench sign, builds the
/// regressor and, when asked or when the log has no angular acceleration, filters.
///
/// Filtering is exact for the linear model: the wrench F and every entry of the regressor are
/// passed through the same zero-phase low-pass G (zero_phase_filter.hpp), and G(F) = G(Y)·φ holds
/// because φ is constant. The regressor is built from the raw specific force and angular velocity
/// *before* filtering (so its products ω×ω are not distorted by the filter); only its angular-
/// acceleration part, linear in α, takes α = d/dt G(ω) by a central difference of the filtered
/// gyro — the same as G(dω/dt) since G and d/dt commute. Plain finite differences of a noisy gyro
/// would inject white noise of σ_ω·√2/(2Δt) into α (3.5 rad/s² for σ_ω = 0.005 rad/s at 1 kHz)
/// and bias the inertia; here the noise is cut with everything above the cutoff. Of the 60 entries
/// of the regressor without α, 24 are zero and the others are 12 distinct signals or their negatives
/// (s, ωᵢωⱼ and sums and differences of ωᵢ²): those 12 are filtered and the filtered regressor is
/// assembled from them — the numbers filtering all 60 gives, to the last bit (the filter works
/// channel by channel and commutes exactly with negation; test
/// SampleConditioner.FilteringTwelveSignalsGivesTheFilteredRegressorBitForBit).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/core/log_sample.hpp"
#include "heft/signal/zero_phase_filter.hpp"

namespace heft {

struct SampleConditionerOptions {
  double wrench_sign = 1.0;        ///< +1, or −1 for sensors that report the opposite wrench
  bool filter = false;             ///< low-pass wrench and regressor (always on when deriving α)
  bool derive_angular_acceleration = false;  ///< the log has no dw*: take α from the filtered gyro
  double cutoff_hz = 10.0;         ///< −3 dB frequency of the filter
  double rate_hz = 1000.0;         ///< nominal sample rate (sets the filter length and gap test)
  double gap_factor = 5.0;         ///< a time step above gap_factor/rate restarts the filter
};

/// The sample rate of the first rows of a log: 1 / their median time step (Hz); 0 when there are
/// fewer than two rows or the median step is not positive.
double MedianSampleRate(const std::vector<LogSample>& samples);

/// The low-pass cutoff (Hz) for a log at `rate_hz`: `asked_hz` (--cutoff) when given, else
/// kDefaultDerivativeCutoffHz (estimation_options.hpp); a default that is not below the Nyquist
/// frequency becomes 0.2·rate. Checked only when `filter` is on.
/// @throws std::invalid_argument when an asked cutoff is not below the Nyquist frequency, naming
/// `source` ("--cutoff … Hz is not below the Nyquist frequency (… Hz) of <source>").
double ConditionerCutoffHz(const std::optional<double>& asked_hz, bool filter, double rate_hz,
                           const std::string& source);

/// The options for a sensor-frame log: α derived from the gyro when the log has no dw*, the filter
/// on when a cutoff is asked for or α is derived, its cutoff by ConditionerCutoffHz.
/// @throws std::invalid_argument as ConditionerCutoffHz.
SampleConditionerOptions SampleConditionerOptionsFor(double wrench_sign, bool has_angular_acceleration,
                                                     const std::optional<double>& cutoff_hz, double rate_hz,
                                                     const std::string& source);

/// The time base of a filtered stream: detects a gap (a step that is not in (0, max_step]) and keeps
/// the time origin of the current gap-free segment, so that filtered times stay precise.
class SegmentClock {
 public:
  explicit SegmentClock(double max_step) noexcept : max_step_(max_step) {}
  /// Takes the next sample's time; true when it starts a new segment after a gap (the caller then
  /// restarts its filter). The first sample starts the first segment without counting as a gap.
  bool Advance(double t) noexcept {
    const bool gap = started_ && !(t - last_ > 0.0 && t - last_ <= max_step_);
    if (!started_ || gap) origin_ = t;
    started_ = true;
    last_ = t;
    return gap;
  }
  double origin() const noexcept { return origin_; }

  /// Saves or restores the clock (io/state_archive.hpp); max_step is an option, not saved.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("SegmentClock");
    ar.Value(started_);
    ar.Value(last_);
    ar.Value(origin_);
  }

 private:
  double max_step_;
  bool started_ = false;
  double last_ = 0.0;
  double origin_ = 0.0;
};

/// One sample ready for an estimator.
struct ConditionedSample {
  double t = 0.0;                   ///< s, of the sample the filter output is centred on
  Regressor10 Y = Regressor10::Zero();
  Vec6 F = Vec6::Zero();            ///< wrench in heft's convention (sign applied), N and N·m
};

enum class ConditionerStatus {
  kReady,     ///< `out` holds a sample
  kPending,   ///< accepted; the filter is still filling (start of the log or after a gap)
  kRejected,  ///< a non-finite input; nothing changed
};

class SampleConditioner {
 public:
  /// @throws std::invalid_argument for a wrench sign other than ±1 or a bad cutoff/rate.
  explicit SampleConditioner(const SampleConditionerOptions& options);

  /// Feeds one raw sample. Allocation-free.
  ConditionerStatus Push(const LogSample& in, ConditionedSample& out) noexcept;

  bool filtering() const noexcept { return filtering_; }
  int filter_length() const noexcept { return filtering_ ? filter_.length() : 1; }
  double filter_cutoff_hz() const noexcept;
  /// How many times a gap in time restarted the filter.
  std::size_t restarts() const noexcept { return restarts_; }
  /// Samples accepted but not emitted (the filter's fill at the start and after each gap).
  std::size_t pending() const noexcept { return pending_; }
  const SampleConditionerOptions& options() const noexcept { return options_; }

  /// Saves or restores everything that changes per sample (io/state_archive.hpp); restore into a
  /// conditioner built with the same options.
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("SampleConditioner");
    filter_.VisitState(ar);
    clock_.VisitState(ar);
    ar.Value(window_);
    ar.Value(window_t_);
    ar.Value(window_count_);
    ar.Expect(window_count_ >= 0 && window_count_ <= 3, "SampleConditioner: window count in [0, 3]");
    ar.Value(restarts_);
    ar.Value(pending_);
  }

 private:
  // [t − t0; F (6); the 12 distinct entries of Y₀ (sample_conditioner.cpp); ω or α (3)]
  using FilterVector = Eigen::Matrix<double, 22, 1>;
  SampleConditionerOptions options_;
  bool filtering_;
  MovingAverageCascade<22> filter_;
  SegmentClock clock_;
  // The last three filter outputs, for the central difference of ω.
  FilterVector window_[3];
  double window_t_[3] = {0, 0, 0};
  int window_count_ = 0;
  std::size_t restarts_ = 0;
  std::size_t pending_ = 0;
};

}  // namespace heft
