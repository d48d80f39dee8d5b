#include "heft/pipeline/sample_conditioner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "heft/pipeline/estimation_options.hpp"
#include "heft/spatial/so3.hpp"

namespace heft {

namespace {

constexpr int kT = 0;  // offsets into the filtered vector
constexpr int kF = 1;
constexpr int kY = 7;  // the 12 signals of RegressorSignals
constexpr int kW = 19;

/// The distinct entries of RigidRegressor(s, ω, α = 0), each exactly as RigidRegressor computes it:
/// sx, sy, sz, −(ωy²+ωz²), −(ωx²+ωz²), −(ωx²+ωy²), ωxωy, ωxωz, ωyωz, ωy²−ωz², ωz²−ωx², ωx²−ωy².
void RegressorSignals(const Vec3& s, const Vec3& w, double* r) noexcept {
  const double wxx = w.x() * w.x(), wyy = w.y() * w.y(), wzz = w.z() * w.z();
  r[0] = s.x();
  r[1] = s.y();
  r[2] = s.z();
  r[3] = -(wyy + wzz);
  r[4] = -(wxx + wzz);
  r[5] = -(wxx + wyy);
  r[6] = w.x() * w.y();
  r[7] = w.x() * w.z();
  r[8] = w.y() * w.z();
  r[9] = wyy - wzz;
  r[10] = wzz - wxx;
  r[11] = wxx - wyy;
}

/// Where each entry of RigidRegressor's Y₀ (α = 0) comes from: 0 for zero, k for signal k − 1 of
/// RegressorSignals, −k for its negative. Columns m, m·c (3), I (6), as the parameters.
constexpr std::int8_t kRegressorSignal[6][kNumInertialParams] = {{1, 4, 7, 8, 0, 0, 0, 0, 0, 0},
                                                                 {2, 7, 5, 9, 0, 0, 0, 0, 0, 0},
                                                                 {3, 8, 9, 6, 0, 0, 0, 0, 0, 0},
                                                                 {0, 0, 3, -2, 0, -8, 7, -9, 10, 9},
                                                                 {0, -3, 0, 1, 8, 9, 11, 0, -7, -8},
                                                                 {0, 2, -1, 0, -7, 12, -9, 7, 8, 0}};

/// Y₀ from the filtered signals f: where Y₀ holds −x (or 0 − x), the filter's output of that entry
/// is 0.0 − G(x) bit for bit (round-to-nearest is symmetric, and the filter's sums, started at +0,
/// never hold −0, so an all-zero input gives +0, as 0.0 − (+0) does); where it holds x + 0 or
/// x − 0, G(x).
void RegressorFromSignals(const double* f, Regressor10& Y) noexcept {
  for (int c = 0; c < kNumInertialParams; ++c) {
    for (int r = 0; r < 6; ++r) {
      const int k = kRegressorSignal[r][c];
      Y(r, c) = k == 0 ? 0.0 : k > 0 ? f[k - 1] : 0.0 - f[-k - 1];
    }
  }
}

bool AllFinite(const LogSample& s) noexcept {
  return std::isfinite(s.t) && s.wrench.allFinite() && s.specific_force_S.allFinite() && s.w_WS_S.allFinite() &&
         s.alpha_WS_S.allFinite();
}

/// Adds the part of the regressor that is linear in α: [α×] on the first moment's force rows and
/// [•α] on the inertia's torque rows (seed A.10).
void AddAngularAccelerationTerms(const Vec3& alpha, Regressor10& Y) noexcept {
  Y.block<3, 3>(0, kMcx) += Skew(alpha);
  Y.block<3, 6>(3, kIxx) += InertiaProductMatrix(alpha);
}

int FilterLength(const SampleConditionerOptions& o) {
  const bool filtering = o.filter || o.derive_angular_acceleration;
  return filtering ? MovingAverageLengthForCutoff(o.cutoff_hz, o.rate_hz) : 1;
}

}  // namespace

SampleConditioner::SampleConditioner(const SampleConditionerOptions& options)
    : options_(options),
      filtering_(options.filter || options.derive_angular_acceleration),
      filter_(FilterLength(options)),
      clock_(options.gap_factor / options.rate_hz) {
  if (options.wrench_sign != 1.0 && options.wrench_sign != -1.0) {
    throw std::invalid_argument("wrench sign must be +1 or -1, got " + std::to_string(options.wrench_sign));
  }
  if (!(options.rate_hz > 0.0) || !std::isfinite(options.rate_hz)) {
    throw std::invalid_argument("sample rate must be positive, got " + std::to_string(options.rate_hz));
  }
  for (FilterVector& w : window_) w.setZero();  // defined contents, so saved states compare equal
}

double SampleConditioner::filter_cutoff_hz() const noexcept {
  return filtering_ ? MovingAverageCascadeCutoff(filter_.length(), options_.rate_hz) : options_.rate_hz / 2.0;
}

ConditionerStatus SampleConditioner::Push(const LogSample& in, ConditionedSample& out) noexcept {
  if (!AllFinite(in)) return ConditionerStatus::kRejected;
  const Vec6 F = options_.wrench_sign * in.wrench;
  if (!filtering_) {
    out.t = in.t;
    RigidRegressor(SensorMotion{in.specific_force_S, in.w_WS_S, in.alpha_WS_S}, out.Y);
    out.F = F;
    return ConditionerStatus::kReady;
  }
  // A gap (or a step back) restarts the filter: its window must not straddle missing data.
  if (clock_.Advance(in.t)) {
    filter_.Reset();
    window_count_ = 0;
    ++restarts_;
  }
  FilterVector x;
  x[kT] = in.t - clock_.origin();
  x.segment<6>(kF) = F;
  // Everything but the α terms from the raw signals; α is added after filtering.
  RegressorSignals(in.specific_force_S, in.w_WS_S, x.data() + kY);
  x.segment<3>(kW) = options_.derive_angular_acceleration ? in.w_WS_S : in.alpha_WS_S;
  FilterVector y;
  ++pending_;
  if (!filter_.Push(x, y)) return ConditionerStatus::kPending;

  Vec3 alpha;
  FilterVector center;
  if (options_.derive_angular_acceleration) {
    // Slide the window of the last three filter outputs and differentiate at its centre.
    window_[0] = window_[1];
    window_[1] = window_[2];
    window_[2] = y;
    if (window_count_ < 3) ++window_count_;
    if (window_count_ < 3) return ConditionerStatus::kPending;
    const double dt = window_[2][kT] - window_[0][kT];
    if (!(dt > 0.0)) return ConditionerStatus::kPending;
    alpha = (window_[2].segment<3>(kW) - window_[0].segment<3>(kW)) / dt;
    center = window_[1];
  } else {
    center = y;
    alpha = y.segment<3>(kW);
  }
  --pending_;
  out.t = center[kT] + clock_.origin();
  out.F = center.segment<6>(kF);
  RegressorFromSignals(center.data() + kY, out.Y);
  AddAngularAccelerationTerms(alpha, out.Y);
  return ConditionerStatus::kReady;
}

double MedianSampleRate(const std::vector<LogSample>& samples) {
  std::vector<double> dt;
  for (std::size_t i = 1; i < samples.size(); ++i) dt.push_back(samples[i].t - samples[i - 1].t);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const double median = dt[dt.size() / 2];
  return median > 0 ? 1.0 / median : 0.0;
}

double ConditionerCutoffHz(const std::optional<double>& asked_hz, bool filter, double rate_hz,
                           const std::string& source) {
  double cutoff = asked_hz.value_or(kDefaultDerivativeCutoffHz);
  if (filter && cutoff >= 0.5 * rate_hz) {
    if (asked_hz) {
      throw std::invalid_argument("--cutoff " + std::to_string(cutoff) + " Hz is not below the Nyquist frequency (" +
                                  std::to_string(0.5 * rate_hz) + " Hz) of " + source);
    }
    cutoff = 0.2 * rate_hz;
  }
  return cutoff;
}

SampleConditionerOptions SampleConditionerOptionsFor(double wrench_sign, bool has_angular_acceleration,
                                                     const std::optional<double>& cutoff_hz, double rate_hz,
                                                     const std::string& source) {
  SampleConditionerOptions o;
  o.wrench_sign = wrench_sign;
  o.derive_angular_acceleration = !has_angular_acceleration;
  o.filter = cutoff_hz.has_value() || o.derive_angular_acceleration;
  o.cutoff_hz = ConditionerCutoffHz(cutoff_hz, o.filter, rate_hz, source);
  o.rate_hz = rate_hz;
  return o;
}

}  // namespace heft
