#include "heft/estimation/change_detection.hpp"

#include "small_products.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

namespace {

void Require(bool ok, const std::string& field, double value, const std::string& what) {
  if (!ok) {
    throw std::invalid_argument("ChangeDetector: option '" + field + "' " + what + ", got " + std::to_string(value));
  }
}

constexpr std::uint64_t kSignalWarmup = 50;  // second differences before clipping starts
constexpr double kSignalClip = 4.0;          // clip at this many standard deviations

bool PositiveFinite(double v) { return v > 0.0 && std::isfinite(v); }
bool NonNegativeFinite(double v) { return v >= 0.0 && std::isfinite(v); }

std::size_t Samples(double seconds, double rate) {
  return static_cast<std::size_t>(std::llround(seconds * rate));
}

/// Every option checked, with its name in the message.
const ChangeDetectorOptions& Validated(const ChangeDetectorOptions& o) {
  for (int c = 0; c < 6; ++c) {
    Require(PositiveFinite(o.channel_sigma[c]), "channel_sigma[" + std::to_string(c) + "]", o.channel_sigma[c],
            "must be positive and finite");
  }
  Require(PositiveFinite(o.initial_covariance), "initial_covariance", o.initial_covariance,
          "must be positive and finite");
  Require(PositiveFinite(o.sample_rate_hz), "sample_rate_hz", o.sample_rate_hz, "must be positive and finite");
  Require(PositiveFinite(o.false_alarm_interval_s), "false_alarm_interval_s", o.false_alarm_interval_s,
          "must be positive and finite");
  Require(o.design_inflation > 1.0 && std::isfinite(o.design_inflation), "design_inflation", o.design_inflation,
          "must be finite and > 1");
  Require(NonNegativeFinite(o.min_convergence_s), "min_convergence_s", o.min_convergence_s,
          "must be finite and >= 0");
  Require(PositiveFinite(o.convergence_ratio), "convergence_ratio", o.convergence_ratio,
          "must be positive and finite");
  Require(NonNegativeFinite(o.calibration_s) && Samples(o.calibration_s, o.sample_rate_hz) >= 10, "calibration_s",
          o.calibration_s, "must last at least 10 samples at sample_rate_hz");
  Require(NonNegativeFinite(o.noise_memory_s), "noise_memory_s", o.noise_memory_s, "must be finite and >= 0");
  Require(NonNegativeFinite(o.noise_floor), "noise_floor", o.noise_floor, "must be finite and >= 0");
  Require(o.buffer_samples >= 1, "buffer_samples", static_cast<double>(o.buffer_samples), "must be at least 1");
  Require(std::isfinite(o.empty_mass), "empty_mass", o.empty_mass, "must be finite");
  Require(NonNegativeFinite(o.empty_mass_tolerance), "empty_mass_tolerance", o.empty_mass_tolerance,
          "must be finite and >= 0");
  Require(NonNegativeFinite(o.shift_mass_tolerance), "shift_mass_tolerance", o.shift_mass_tolerance,
          "must be finite and >= 0");
  Require(o.noise_model == ResidualNoiseModel::kFromResiduals ||
              o.noise_model == ResidualNoiseModel::kFromSecondDifferences,
          "noise_model", static_cast<double>(static_cast<int>(o.noise_model)), "must be a known ResidualNoiseModel");
  Require(NonNegativeFinite(o.estimate_cutoff_hz) && o.estimate_cutoff_hz < 0.5 * o.sample_rate_hz,
          "estimate_cutoff_hz", o.estimate_cutoff_hz, "must be finite, >= 0 and below half sample_rate_hz");
  return o;
}

}  // namespace

template <int N>
Mat6 WrenchMotionJacobian(const ParamVector<N>& theta) noexcept {
  // Y·θ = [m·s + α×(m·c) + ω×(ω×(m·c)); I_o·α + ω×(I_o·ω) + (m·c)×s] (regressor.hpp).
  Mat3 mcx;
  mcx << 0.0, -theta[kMcz], theta[kMcy], theta[kMcz], 0.0, -theta[kMcx], -theta[kMcy], theta[kMcx], 0.0;
  Mat6 G;
  G.topLeftCorner<3, 3>() = theta[kMass] * Mat3::Identity();
  G.topRightCorner<3, 3>() = -mcx;
  G.bottomLeftCorner<3, 3>() = mcx;
  G.bottomRightCorner<3, 3>() << theta[kIxx], theta[kIxy], theta[kIxz], theta[kIxy], theta[kIyy], theta[kIyz],
      theta[kIxz], theta[kIyz], theta[kIzz];
  return G;
}

template <int N>
Vec6 RegressorMotion(const RegressorMatrix<N>& Y) noexcept {
  Vec6 m;
  m.head<3>() = Y.template block<3, 1>(0, kMass);
  m[3] = 0.5 * (Y(2, kMcy) - Y(1, kMcz));
  m[4] = 0.5 * (Y(0, kMcz) - Y(2, kMcx));
  m[5] = 0.5 * (Y(1, kMcx) - Y(0, kMcy));
  return m;
}

template <int N>
ChangeDetector<N>::ChangeDetector(const ChangeDetectorOptions& o)
    : options_(Validated(o)), rls_(RlsOptions(o.channel_sigma)) {
  // Lorden (1971): the CUSUM of log-likelihood-ratio increments has ARL0 >= e^h.
  h_ = std::log(o.false_alarm_interval_s * o.sample_rate_hz);
  Require(h_ > 0.0, "false_alarm_interval_s", o.false_alarm_interval_s,
          "must exceed one sample period (threshold ln(interval * rate) must be > 0)");
  const double kappa = o.design_inflation;
  llr_gain_ = 0.5 * (1.0 - 1.0 / kappa);
  llr_offset_ = 0.5 * 6.0 * std::log(kappa);
  min_convergence_samples_ = Samples(o.min_convergence_s, o.sample_rate_hz);
  calibration_samples_ = Samples(o.calibration_s, o.sample_rate_hz);
  const double memory = o.noise_memory_s * o.sample_rate_hz;
  noise_beta_ = memory > 1.0 ? 1.0 / memory : (o.noise_memory_s > 0.0 ? 1.0 : 0.0);
  noise_floor_ = (o.noise_floor * o.channel_sigma).cwiseAbs2().asDiagonal();
  if (o.estimate_cutoff_hz > 0.0) {
    // n identical first-order sections have their -3 dB point at fc_section * sqrt(2^(1/n) - 1).
    const double section_hz = o.estimate_cutoff_hz / std::sqrt(std::pow(2.0, 1.0 / kFilterStages) - 1.0);
    filter_beta_ = 1.0 - std::exp(-2.0 * std::numbers::pi * section_hz / o.sample_rate_hz);
    // The filtered samples lag the raw ones by the sections' group delay, (1 − β)/β samples each at
    // low frequency: the converging phase is lengthened by it, so that it holds min_convergence_s
    // of information as without the filter.
    min_convergence_samples_ += static_cast<std::size_t>(std::llround(kFilterStages * (1.0 - filter_beta_) / filter_beta_));
  }
  signal_memory_ = std::max<std::uint64_t>(
      1, Samples(o.noise_memory_s > 0.0 ? std::max(o.noise_memory_s, o.calibration_s) : o.calibration_s,
                 o.sample_rate_hz));
  rls_sigma_ = o.channel_sigma;
  buffer_.resize(o.buffer_samples);
  events_.reserve(o.max_events);
}

template <int N>
RecursiveLeastSquaresOptions ChangeDetector<N>::RlsOptions(const Vec6& sigma) const noexcept {
  RecursiveLeastSquaresOptions r;
  r.forgetting = 1.0;
  r.initial_covariance = options_.initial_covariance;
  r.channel_sigma = sigma;
  r.limits = options_.limits;
  return r;
}

template <int N>
void ChangeDetector<N>::FilterStep(const EstimateFilter& now, const RegressorMatrix<N>& Y, const Vec6& F,
                                   EstimateFilter& next) const noexcept {
  // Each section is an exponential average normalised by the weight of the inputs it has seen
  // (o ← o + (x − o)/w, w ← (1 − β)·w + 1): from the first input on a weighted mean of the samples,
  // so Y·θ = F holds for its output exactly, and the first samples after a (re)start are not
  // counted many times over (as starting the average at the first input would).
  const double keep = 1.0 - filter_beta_;
  const RegressorMatrix<N>* Yin = &Y;
  const Vec6* Fin = &F;
  for (int s = 0; s < kFilterStages; ++s) {
    next.weight[s] = keep * now.weight[s] + 1.0;
    const double gain = 1.0 / next.weight[s];
    if (gain == 1.0) {  // the first input, or no filter (β = 1): the input itself, exactly
      next.Y[s] = *Yin;
      next.F[s] = *Fin;
    } else {
      next.Y[s] = now.Y[s] + gain * (*Yin - now.Y[s]);
      next.F[s] = now.F[s] + gain * (*Fin - now.F[s]);
    }
    Yin = &next.Y[s];
    Fin = &next.F[s];
  }
}

template <int N>
Mat6 ChangeDetector<N>::ModelCovariance(const ParamVector<N>& theta) const noexcept {
  // r = n_F − G·n_m (the regressor's noise enters as −δY·θ = −G·n_m): A = [1, −G].
  return detail::IdentityMinusGSandwich(signal_noise_, WrenchMotionJacobian<N>(theta));
}

template <int N>
Mat6 ChangeDetector<N>::Scaled(const Mat6& model) const noexcept {
  const Vec6 root = scale_.cwiseSqrt();
  return root.asDiagonal() * model * root.asDiagonal();
}

template <int N>
Mat6 ChangeDetector<N>::ResidualCovariance(const ParamVector<N>& theta) const noexcept {
  if (options_.noise_model == ResidualNoiseModel::kFromResiduals) return noise_;
  return Scaled(ModelCovariance(theta));
}

template <int N>
Mat6 ChangeDetector<N>::noise_covariance() const noexcept {
  if (options_.noise_model == ResidualNoiseModel::kFromResiduals) return noise_;
  return Scaled(signal_noise_.template topLeftCorner<6, 6>());
}

template <int N>
bool ChangeDetector<N>::PredictionCovariance(const RegressorMatrix<N>& Y, Mat6& YPYt) const noexcept {
  // The factor the RLS's last solve computed (no factorisation here).
  const detail::EquilibratedFactor<N>* factor = rls_.factor();
  if (factor == nullptr) return false;
  // Y·P·Yᵀ = (D·Yᵀ)ᵀ·(D·Λ·D)⁻¹·(D·Yᵀ) = XᵀX with X = L⁻¹·D·Yᵀ.
  YPYt = detail::WhitenedGram<N>(Y, factor->d, factor->llt.matrixLLT());
  return YPYt.allFinite();
}

template <int N>
double ChangeDetector<N>::WeightedRatio(const Mat6& YPYt) const noexcept {
  double sum = 0.0;
  for (int c = 0; c < 6; ++c) sum += YPYt(c, c) / (rls_sigma_[c] * rls_sigma_[c]);
  return sum / 6.0;
}

template <int N>
double ChangeDetector<N>::MassSigma() const noexcept {
  const detail::EquilibratedFactor<N>* factor = rls_.factor();
  if (factor == nullptr) return 0.0;
  ParamVector<N> e = ParamVector<N>::Zero();
  e[kMass] = factor->d[kMass];
  factor->llt.matrixL().solveInPlace(e);
  return std::sqrt(p_scale_ * e.squaredNorm());
}

template <int N>
std::uint64_t ChangeDetector<N>::ChangePoint(std::uint64_t from_index, double& t) const noexcept {
  // Suffix sums from the newest sample backwards: Z = Σ z, n = count; GLR(k) as in the file comment.
  const std::size_t cap = buffer_.size();
  const double kappa_min = options_.design_inflation;
  double Z = 0.0, best = -std::numeric_limits<double>::infinity();
  std::uint64_t best_index = from_index;
  t = run_start_t_;
  for (std::size_t i = 0; i < buffer_count_; ++i) {
    const Buffered& b = buffer_[(buffer_head_ + cap - 1 - i) % cap];
    if (b.index < from_index) break;
    Z += b.z;
    const double n = static_cast<double>(i + 1);
    const double kappa = std::max(kappa_min, Z / (6.0 * n));
    const double glr = 0.5 * Z * (1.0 - 1.0 / kappa) - 3.0 * n * std::log(kappa);
    if (glr >= best) {  // ties go to the earlier sample
      best = glr;
      best_index = b.index;
      t = b.t;
    }
  }
  return best_index;
}

template <int N>
void ChangeDetector<N>::Restart(std::uint64_t from_index) noexcept {
  Vec6 sigma;
  const Mat6 noise = ResidualCovariance(rls_.theta());
  for (int c = 0; c < 6; ++c) sigma[c] = std::sqrt(noise(c, c) + noise_floor_(c, c));
  if (!sigma.allFinite() || !(sigma.minCoeff() > 0.0)) sigma = options_.channel_sigma;
  rls_ = RecursiveLeastSquares<N>(RlsOptions(sigma));
  rls_sigma_ = sigma;
  p_scale_ = 1.0;
  filter_ = EstimateFilter{};
  const std::size_t cap = buffer_.size();
  const std::size_t first = (buffer_head_ + cap - buffer_count_) % cap;
  std::size_t replayed = 0;
  EstimateFilter next;
  for (std::size_t i = 0; i < buffer_count_; ++i) {
    const Buffered& b = buffer_[(first + i) % cap];
    if (b.index < from_index) continue;
    FilterStep(filter_, b.Y, b.F, next);
    if (rls_.Update(next.Y[kFilterStages - 1], next.F[kFilterStages - 1]) == UpdateStatus::kOk &&
        rls_.Solve() == UpdateStatus::kOk) {
      filter_ = next;
      ++replayed;
    }
  }
  phase_ = DetectorPhase::kConverging;
  phase_samples_ = replayed;
  g_ = g_max_ = z_ = 0.0;
  classification_pending_ = true;
  if (!events_.empty() && changes_detected_ == events_.size()) events_.back().samples_replayed = replayed;
}

template <int N>
void ChangeDetector<N>::Classify(double t) noexcept {
  classification_pending_ = false;
  if (events_.empty() || changes_detected_ != events_.size()) return;  // the event was not stored
  ChangeEvent<N>& e = events_.back();
  e.t_classified = t;
  e.theta_after = rls_.theta();
  e.mass_after = rls_.theta()[kMass];
  e.sigma_mass_after = MassSigma();
  const auto empty = [this](double m, double sigma) {
    return std::abs(m - options_.empty_mass) <= std::max(options_.empty_mass_tolerance, 4.0 * sigma);
  };
  const bool empty_before = empty(e.mass_before, e.sigma_mass_before);
  const bool empty_after = empty(e.mass_after, e.sigma_mass_after);
  if (empty_before && empty_after) {
    e.kind = PayloadChange::kOther;
  } else if (empty_before) {
    e.kind = PayloadChange::kGrasp;
  } else if (empty_after) {
    e.kind = PayloadChange::kRelease;
  } else {
    const double sigma_dm = std::hypot(e.sigma_mass_before, e.sigma_mass_after);
    const double tolerance = std::max(options_.shift_mass_tolerance * std::abs(e.mass_before), 4.0 * sigma_dm);
    e.kind = std::abs(e.mass_after - e.mass_before) <= tolerance ? PayloadChange::kShift : PayloadChange::kSwap;
  }
}

template <int N>
ChangeDetectorStep ChangeDetector<N>::Update(double t, const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
  ChangeDetectorStep step;
  const auto reject = [this, &step](UpdateStatus status) {
    ++samples_rejected_;
    step.status = status;
    return step;
  };
  step.status = CheckSample<N>(Y, F, options_.limits);
  if (step.status != UpdateStatus::kOk) return reject(step.status);

  const ParamVector<N> theta = rls_.theta();
  const Vec6 r = F - Y * theta;
  Mat6 YPYt;
  if (!PredictionCovariance(Y, YPYt)) return reject(UpdateStatus::kNumericalFailure);

  const bool from_differences = options_.noise_model == ResidualNoiseModel::kFromSecondDifferences;
  // The residual's covariance for the estimate as it is now (with kFromResiduals the learned one),
  // and r_c² against the unscaled model's variance of channel c, whose mean is the scale D.
  const Mat6 model = from_differences ? ModelCovariance(theta) : Mat6::Zero();
  const Mat6 R = from_differences ? Scaled(model) : noise_;
  const Vec6 scale_term = r.cwiseAbs2().cwiseQuotient(model.diagonal() + noise_floor_.diagonal());
  double z = 0.0, g_new = 0.0;
  if (phase_ == DetectorPhase::kMonitoring) {
    detail::LltFactor<6> llt;  // Eigen::LLT's factor without its L1 norm (information_solve.hpp)
    llt.compute(R + noise_floor_ + p_scale_ * YPYt);
    if (llt.info() != Eigen::Success) return reject(UpdateStatus::kNumericalFailure);
    Vec6 w = r;
    llt.matrixL().solveInPlace(w);
    z = w.squaredNorm();
    if (!std::isfinite(z)) return reject(UpdateStatus::kNumericalFailure);
    g_new = std::max(0.0, g_ + llr_gain_ * z - llr_offset_);
  }
  const bool alarm = phase_ == DetectorPhase::kMonitoring && g_new > h_;
  EstimateFilter next_filter;
  if (!alarm) {
    FilterStep(filter_, Y, F, next_filter);
    UpdateStatus s = rls_.Update(next_filter.Y[kFilterStages - 1], next_filter.F[kFilterStages - 1]);
    // Solved now, so that a sample that leaves Λ indefinite is this sample's rejection (the RLS
    // rolls it back) and the next sample's prediction reuses this factor.
    if (s == UpdateStatus::kOk) s = rls_.Solve();
    if (s != UpdateStatus::kOk) return reject(s);
  }

  // The sample is accepted: commit.
  if (!alarm) filter_ = next_filter;
  if (from_differences) {
    Signal u;
    u << F, RegressorMotion<N>(Y);
    if (signal_seen_ == 2) {
      Signal d = u - 2.0 * signal_prev_[0] + signal_prev_[1];
      // White noise of covariance Σ_u gives second differences of covariance 6·Σ_u; a signal
      // sampled fast against its bandwidth adds next to nothing. Jumps (a grasp, an impact, a step
      // of the commanded acceleration) are not noise: once the estimate has some samples, each
      // channel is clipped at kSignalClip of its standard deviations (for Gaussian noise that
      // removes about 1e-4 of the variance). A running mean, then exponential.
      if (signal_noise_terms_ >= kSignalWarmup) {
        for (int c = 0; c < 12; ++c) {
          const double limit = kSignalClip * std::sqrt(6.0 * signal_noise_(c, c));
          d[c] = std::clamp(d[c], -limit, limit);
        }
      }
      const bool frozen = options_.noise_memory_s == 0.0 && signal_noise_terms_ >= signal_memory_;
      if (!frozen) {
        ++signal_noise_terms_;
        const double beta = 1.0 / static_cast<double>(std::min(signal_noise_terms_, signal_memory_));
        // signal_noise_ += β·(d·dᵀ/6 − signal_noise_) on the lower triangle, mirrored: the matrix is
        // symmetric and d_i·d_j = d_j·d_i, so this is the whole update's arithmetic to the last bit.
        for (int j = 0; j < 12; ++j) {
          auto lower = signal_noise_.col(j).tail(12 - j);
          lower += beta * (d.tail(12 - j) * d[j] / 6.0 - lower);
        }
        for (int j = 0; j < 12; ++j) {
          for (int i = j + 1; i < 12; ++i) signal_noise_(j, i) = signal_noise_(i, j);
        }
      }
    }
    signal_prev_[1] = signal_prev_[0];
    signal_prev_[0] = u;
    signal_seen_ = std::min(signal_seen_ + 1, 2);
  }
  ++samples_used_;
  const std::uint64_t index = next_index_++;
  {
    Buffered& b = buffer_[buffer_head_];
    b.Y = Y;
    b.F = F;
    b.index = index;
    b.t = t;
    b.z = phase_ == DetectorPhase::kMonitoring ? z : 0.0;
    buffer_head_ = (buffer_head_ + 1) % buffer_.size();
    buffer_count_ = std::min(buffer_count_ + 1, buffer_.size());
  }

  switch (phase_) {
    case DetectorPhase::kConverging: {
      ++phase_samples_;
      if (phase_samples_ >= min_convergence_samples_ && WeightedRatio(YPYt) < options_.convergence_ratio) {
        if (classification_pending_) {
          Classify(t);
          step.change_classified = true;
        }
        phase_samples_ = 0;
        g_ = g_max_ = z_ = 0.0;
        if (!noise_known_ || options_.recalibrate_after_change) {
          phase_ = DetectorPhase::kCalibrating;
          noise_sum_.setZero();
          scale_sum_.setZero();
        } else {
          phase_ = DetectorPhase::kMonitoring;
        }
      }
      break;
    }
    case DetectorPhase::kCalibrating: {
      noise_sum_.noalias() += r * r.transpose();
      if (from_differences) scale_sum_ += scale_term;
      ++phase_samples_;
      if (phase_samples_ >= calibration_samples_) {
        noise_ = noise_sum_ / static_cast<double>(phase_samples_);
        if (from_differences) scale_ = scale_sum_ / static_cast<double>(phase_samples_);
        noise_known_ = true;
        const Mat6 noise = ResidualCovariance(theta);
        p_scale_ = 0.0;
        for (int c = 0; c < 6; ++c) {
          p_scale_ = std::max(p_scale_, (noise(c, c) + noise_floor_(c, c)) / (rls_sigma_[c] * rls_sigma_[c]));
        }
        phase_ = DetectorPhase::kMonitoring;
        phase_samples_ = 0;
        g_ = g_max_ = z_ = 0.0;
      }
      break;
    }
    case DetectorPhase::kMonitoring: {
      z_ = z;
      if (g_ == 0.0 && g_new > 0.0) {  // a new run starts at this sample
        run_start_t_ = t;
        run_start_index_ = index;
        run_start_theta_ = theta;
        run_start_noise_ = noise_;
        run_start_scale_ = scale_;
        run_start_sigma_mass_ = MassSigma();
      }
      if (alarm) {
        ++changes_detected_;
        noise_ = run_start_noise_;
        scale_ = run_start_scale_;
        double t_change = run_start_t_;
        const std::uint64_t change_index = ChangePoint(run_start_index_, t_change);
        if (events_.size() < options_.max_events) {
          ChangeEvent<N> e;
          e.t = t_change;
          e.t_run_start = run_start_t_;
          e.t_alarm = t;
          e.theta_before = run_start_theta_;
          e.mass_before = run_start_theta_[kMass];
          e.sigma_mass_before = run_start_sigma_mass_;
          events_.push_back(e);  // within the reserved capacity: no allocation
        }
        Restart(change_index);
        step.change_detected = true;
        step.change_t = t_change;
        step.change_index = change_index;
        break;
      }
      g_ = g_new;
      g_max_ = std::max(g_max_, g_);
      if (noise_beta_ > 0.0) {
        noise_ += noise_beta_ * (r * r.transpose() - noise_);
        if (from_differences) scale_ += noise_beta_ * (scale_term - scale_);
      }
      break;
    }
  }
  return step;
}

template class ChangeDetector<kNumInertialParams>;
template class ChangeDetector<kNumBiasedParams>;
template Mat6 WrenchMotionJacobian<kNumInertialParams>(const ParamVector<kNumInertialParams>&) noexcept;
template Mat6 WrenchMotionJacobian<kNumBiasedParams>(const ParamVector<kNumBiasedParams>&) noexcept;
template Vec6 RegressorMotion<kNumInertialParams>(const RegressorMatrix<kNumInertialParams>&) noexcept;
template Vec6 RegressorMotion<kNumBiasedParams>(const RegressorMatrix<kNumBiasedParams>&) noexcept;

}  // namespace heft
