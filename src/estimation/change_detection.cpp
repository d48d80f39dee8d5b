#include "heft/estimation/change_detection.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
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
  return o;
}

}  // namespace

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
bool ChangeDetector<N>::PredictionCovariance(const RegressorMatrix<N>& Y, Mat6& YPYt) const noexcept {
  const ParamMatrix<N>& info = rls_.information();
  const ParamVector<N> d = info.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * info * d.asDiagonal());
  if (llt.info() != Eigen::Success) return false;
  // Y·P·Yᵀ = (D·Yᵀ)ᵀ·(D·Λ·D)⁻¹·(D·Yᵀ) = XᵀX with X = L⁻¹·D·Yᵀ.
  Eigen::Matrix<double, N, 6> X = d.asDiagonal() * Y.transpose();
  llt.matrixL().solveInPlace(X);
  YPYt.noalias() = X.transpose() * X;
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
  const ParamMatrix<N>& info = rls_.information();
  const ParamVector<N> d = info.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * info * d.asDiagonal());
  if (llt.info() != Eigen::Success) return 0.0;
  ParamVector<N> e = ParamVector<N>::Zero();
  e[kMass] = d[kMass];
  llt.matrixL().solveInPlace(e);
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
  for (int c = 0; c < 6; ++c) sigma[c] = std::sqrt(noise_(c, c) + noise_floor_(c, c));
  if (!sigma.allFinite() || !(sigma.minCoeff() > 0.0)) sigma = options_.channel_sigma;
  rls_ = RecursiveLeastSquares<N>(RlsOptions(sigma));
  rls_sigma_ = sigma;
  p_scale_ = 1.0;
  const std::size_t cap = buffer_.size();
  const std::size_t first = (buffer_head_ + cap - buffer_count_) % cap;
  std::size_t replayed = 0;
  for (std::size_t i = 0; i < buffer_count_; ++i) {
    const Buffered& b = buffer_[(first + i) % cap];
    if (b.index < from_index) continue;
    if (rls_.Update(b.Y, b.F) == UpdateStatus::kOk) ++replayed;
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

  double z = 0.0, g_new = 0.0;
  if (phase_ == DetectorPhase::kMonitoring) {
    const Mat6 S = noise_ + noise_floor_ + p_scale_ * YPYt;
    const Eigen::LLT<Mat6> llt(S);
    if (llt.info() != Eigen::Success) return reject(UpdateStatus::kNumericalFailure);
    Vec6 w = r;
    llt.matrixL().solveInPlace(w);
    z = w.squaredNorm();
    if (!std::isfinite(z)) return reject(UpdateStatus::kNumericalFailure);
    g_new = std::max(0.0, g_ + llr_gain_ * z - llr_offset_);
  }
  const bool alarm = phase_ == DetectorPhase::kMonitoring && g_new > h_;
  if (!alarm) {
    const UpdateStatus s = rls_.Update(Y, F);
    if (s != UpdateStatus::kOk) return reject(s);
  }

  // The sample is accepted: commit.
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
        } else {
          phase_ = DetectorPhase::kMonitoring;
        }
      }
      break;
    }
    case DetectorPhase::kCalibrating: {
      noise_sum_.noalias() += r * r.transpose();
      ++phase_samples_;
      if (phase_samples_ >= calibration_samples_) {
        noise_ = noise_sum_ / static_cast<double>(phase_samples_);
        noise_known_ = true;
        p_scale_ = 0.0;
        for (int c = 0; c < 6; ++c) {
          p_scale_ = std::max(p_scale_, (noise_(c, c) + noise_floor_(c, c)) / (rls_sigma_[c] * rls_sigma_[c]));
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
        run_start_sigma_mass_ = MassSigma();
      }
      if (alarm) {
        ++changes_detected_;
        noise_ = run_start_noise_;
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
      if (noise_beta_ > 0.0) noise_ = (1.0 - noise_beta_) * noise_ + noise_beta_ * (r * r.transpose());
      break;
    }
  }
  return step;
}

template class ChangeDetector<kNumInertialParams>;
template class ChangeDetector<kNumBiasedParams>;

}  // namespace heft
