#include "heft/estimation/offset_drift.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace heft {

template <int N>
ResidualTrend<N>::ResidualTrend(std::size_t initial_bin_samples)
    : initial_bin_length_(initial_bin_samples), bin_length_(initial_bin_samples) {
  if (initial_bin_samples == 0) throw std::invalid_argument("ResidualTrend: initial_bin_samples must be >= 1");
  Reset();
}

template <int N>
void ResidualTrend<N>::Reset() noexcept {
  for (Bin& b : bins_) {
    for (int c = 0; c < 6; ++c) b.sum_y[c].setZero();
    b.sum_f.setZero();
    b.sum_tau = 0.0;
    b.count = 0;
  }
  current_ = 0;
  bin_length_ = initial_bin_length_;
  samples_ = 0;
  t0_ = t_last_ = std::numeric_limits<double>::quiet_NaN();
}

template <int N>
int ResidualTrend<N>::bins() const noexcept {
  return samples_ == 0 ? 0 : current_ + 1;
}

template <int N>
void ResidualTrend<N>::Update(double t, const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
  if (samples_ == 0) t0_ = t;
  t_last_ = t;
  if (bins_[static_cast<std::size_t>(current_)].count >= bin_length_) {
    ++current_;
    if (current_ == kMaxBins) {
      // Full: merge neighbours (2i, 2i+1) → i and double the bin length.
      for (int i = 0; i < kMaxBins / 2; ++i) {
        Bin& dst = bins_[static_cast<std::size_t>(i)];
        const Bin& a = bins_[static_cast<std::size_t>(2 * i)];
        const Bin& b = bins_[static_cast<std::size_t>(2 * i + 1)];
        for (int c = 0; c < 6; ++c) dst.sum_y[c] = a.sum_y[c] + b.sum_y[c];
        dst.sum_f = a.sum_f + b.sum_f;
        dst.sum_tau = a.sum_tau + b.sum_tau;
        dst.count = a.count + b.count;
      }
      for (int i = kMaxBins / 2; i < kMaxBins; ++i) {
        Bin& z = bins_[static_cast<std::size_t>(i)];
        for (int c = 0; c < 6; ++c) z.sum_y[c].setZero();
        z.sum_f.setZero();
        z.sum_tau = 0.0;
        z.count = 0;
      }
      current_ = kMaxBins / 2;
      bin_length_ *= 2;
    }
  }
  Bin& bin = bins_[static_cast<std::size_t>(current_)];
  for (int c = 0; c < 6; ++c) bin.sum_y[c] += Y.row(c).transpose();
  bin.sum_f += F;
  bin.sum_tau += t - t0_;
  ++bin.count;
  ++samples_;
}

template <int N>
ResidualTrendReport ResidualTrend<N>::Analyze(const ParamVector<N>& theta, const Vec6& rate, double t_ref) const {
  ResidualTrendReport report;
  const int nb = bins();
  report.bins = nb;
  report.span_s = samples_ > 0 ? t_last_ - t0_ : 0.0;
  if (nb < kMinBins || !(report.span_s > 0.0)) return report;
  report.available = true;
  // Weighted (n_b) centre of the bins' times.
  double sw = 0.0, stw = 0.0;
  std::array<double, kMaxBins> tau{}, w{};
  for (int b = 0; b < nb; ++b) {
    const Bin& bin = bins_[static_cast<std::size_t>(b)];
    w[b] = static_cast<double>(bin.count);
    tau[b] = bin.count > 0 ? bin.sum_tau / w[b] : 0.0;
    sw += w[b];
    stw += w[b] * tau[b];
  }
  const double tau_bar = stw / sw;
  double sxx = 0.0;
  for (int b = 0; b < nb; ++b) sxx += w[b] * (tau[b] - tau_bar) * (tau[b] - tau_bar);
  if (!(sxx > 0.0)) {
    report.available = false;
    return report;
  }
  const double tau_ref = t_ref - t0_;
  for (int c = 0; c < 6; ++c) {
    std::array<double, kMaxBins> r{};
    double sr = 0.0;
    for (int b = 0; b < nb; ++b) {
      const Bin& bin = bins_[static_cast<std::size_t>(b)];
      if (bin.count == 0) continue;
      r[b] = (bin.sum_f[c] - bin.sum_y[c].dot(theta)) / w[b] - rate[c] * (tau[b] - tau_ref);
      sr += w[b] * r[b];
    }
    const double r_bar = sr / sw;
    double sxy = 0.0;
    for (int b = 0; b < nb; ++b) sxy += w[b] * (tau[b] - tau_bar) * (r[b] - r_bar);
    const double slope = sxy / sxx;
    // The scatter about the line, per unit weight (√n_b·e_b: the bins' means scaled to one sample),
    // from successive differences (von Neumann): a smooth drift of any shape leaves them alone, so
    // the slope is judged against the residual's own short-term scatter, not against the drift's
    // curvature. Its lag-1 autocorrelation is reported.
    std::array<double, kMaxBins> e{};
    double sq = 0.0, lag = 0.0, diff2 = 0.0;
    for (int b = 0; b < nb; ++b) {
      e[b] = std::sqrt(w[b]) * (r[b] - r_bar - slope * (tau[b] - tau_bar));
      sq += e[b] * e[b];
      if (b > 0) {
        lag += e[b] * e[b - 1];
        diff2 += (e[b] - e[b - 1]) * (e[b] - e[b - 1]);
      }
    }
    const double rho = sq > 0.0 ? std::clamp(lag / sq, -0.99, 0.99) : 0.0;
    const double var_unit = diff2 / (2.0 * (nb - 1));
    const double var_slope = var_unit / sxx;
    ResidualTrendChannel& ch = report.channels[static_cast<std::size_t>(c)];
    ch.slope = slope;
    ch.slope_std = std::sqrt(std::max(var_slope, 0.0));
    ch.change = slope * report.span_s;
    ch.t_statistic = ch.slope_std > 0.0 ? slope / ch.slope_std : 0.0;
    ch.lag1 = rho;
  }
  return report;
}

template class ResidualTrend<kNumInertialParams>;
template class ResidualTrend<kNumBiasedParams>;

const char* WrenchChannelName(int channel) noexcept {
  static const char* const kNames[6] = {"fx", "fy", "fz", "tx", "ty", "tz"};
  return channel >= 0 && channel < 6 ? kNames[channel] : "?";
}

std::vector<Diagnostic> OffsetDriftDiagnostics(const ResidualTrendReport& report, const Vec6& residual_rms,
                                               bool drift_modelled, double wrench_sign) {
  std::vector<Diagnostic> out;
  if (!report.available) return out;
  Diagnostic d;
  d.code = std::string(kDiagnosticOffsetDrift);
  d.severity = DiagnosticSeverity::kWarning;
  std::string details;
  for (int c = 0; c < 6; ++c) {
    const ResidualTrendChannel& ch = report.channels[static_cast<std::size_t>(c)];
    const bool significant = std::abs(ch.t_statistic) >= kDriftTStatistic;
    const bool beyond_noise = std::abs(ch.change) >= residual_rms[c] && residual_rms[c] > 0.0;
    if (!significant || !beyond_noise) continue;
    d.channels.emplace_back(WrenchChannelName(c));
    const char* unit = c < 3 ? "N" : "N m";
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s%s by %+.3g %s (%.0f std of its trend; residual RMS %.3g %s)",
                  details.empty() ? "" : ", ", WrenchChannelName(c), wrench_sign * ch.change, unit,
                  std::abs(ch.t_statistic), residual_rms[c], unit);
    details += buf;
  }
  if (d.channels.empty()) return out;
  char span[64];
  std::snprintf(span, sizeof span, "%.4g s", report.span_s);
  if (drift_modelled) {
    d.message = "the offsets drift other than linearly over the log (" + std::string(span) +
                "): after the linear drift model the residual still trends on " + details;
    d.remedy = "let the sensor warm up (powered, at its working temperature) before logging, or estimate from the "
               "part of the log after the warm-up";
  } else {
    d.message = "the sensor offset drifts over the log (" + std::string(span) + "): the residual trends on " + details +
                "; a sensor warming up or creeping biases the estimate and its std (a misfit can trend the same way "
                "when the motion itself sweeps once over the log)";
    d.remedy = "let the sensor warm up (powered, at its working temperature) before logging, or estimate the drift "
               "with --bias-drift (offsets linear in time); a motion that returns to where it started tells a drift "
               "from a misfit";
  }
  out.push_back(std::move(d));
  return out;
}

LinearOffsetDrift::LinearOffsetDrift(const BatchLeastSquaresOptions& batch_options, std::size_t initial_block_samples)
    : batch_(batch_options), blocks_(initial_block_samples) {
  Y_.setZero();
}

void LinearOffsetDrift::Reset() noexcept {
  batch_.Reset();
  blocks_.Reset();
  t0_ = std::numeric_limits<double>::quiet_NaN();
  sum_tau_ = 0.0;
}

UpdateStatus LinearOffsetDrift::Update(double t, const Regressor16& Y, const Vec6& F) noexcept {
  const double t0 = batch_.samples_used() == 0 ? t : t0_;
  const double tau = t - t0;
  Y_.leftCols<kNumBiasedParams>() = Y;
  Y_.rightCols<kNumBiasParams>() = tau * Mat6::Identity();
  const UpdateStatus status = batch_.Update(Y_, F);
  if (status != UpdateStatus::kOk) return status;
  t0_ = t0;
  sum_tau_ += tau;
  blocks_.Update(Y_, F);
  return status;
}

LinearOffsetDrift::Solution LinearOffsetDrift::Solve() const {
  constexpr int K = kNumDriftParams;
  constexpr int M = kNumBiasedParams;
  Solution out;
  const BatchSolution<K> s = batch_.Solve();
  out.samples = s.samples;
  if (s.samples == 0) {
    out.excitation = AnalyzeExcitation<M>(ParamMatrix<M>::Zero(), batch_.options().rank_tolerance);
    return out;
  }
  const double tau_ref = sum_tau_ / static_cast<double>(s.samples);
  out.t_ref = t0_ + tau_ref;
  // θ' = T·θ with b(t_ref) = b(t0) + τ_ref·ḃ; its covariance T·C·Tᵀ, its information T⁻ᵀ·A·T⁻¹.
  ParamMatrix<K> T = ParamMatrix<K>::Identity();
  ParamMatrix<K> T_inv = ParamMatrix<K>::Identity();
  for (int c = 0; c < kNumBiasParams; ++c) {
    T(M + c - kNumBiasParams, M + c) = tau_ref;
    T_inv(M + c - kNumBiasParams, M + c) = -tau_ref;
  }
  const ParamVector<K> theta = T * s.theta;
  const Vec6 relative_sigma = (s.channel_sigma / s.channel_sigma.maxCoeff()).cwiseMax(1e-150);
  ParamMatrix<K> C;
  if (blocks_.blocks() >= BlockCovariance<K>::kMinBlocks) {
    SandwichReport sr;
    C = blocks_.Covariance(s.theta, relative_sigma, batch_.options().rank_tolerance, &sr);
    out.covariance_source = "block sandwich (" + std::to_string(blocks_.blocks()) + " blocks of " +
                            std::to_string(blocks_.block_samples()) + " samples" + sr.Describe() +
                            "; 22 parameters with the linear offset drift)";
    out.sandwich = true;
  } else {
    C = s.covariance;
    out.covariance_source = "model covariance (too few samples for blocks; 22 parameters with the linear offset drift)";
  }
  C = T * C * T.transpose();
  const ParamMatrix<K> A = T_inv.transpose() * blocks_.Information(relative_sigma) * T_inv;
  // ḃ eliminated: the Schur complement A₁₁ − A₁₂·A₂₂⁻¹·A₂₁. A₂₂ is diagonal (channel c's drift
  // column is non-zero in row c only); a channel without drift information (a log without
  // duration) is left out.
  Mat6 A22_inv = Mat6::Zero();
  for (int c = 0; c < kNumBiasParams; ++c) {
    const double a = A(M + c, M + c);
    if (a > 0.0) A22_inv(c, c) = 1.0 / a;
  }
  const Eigen::Matrix<double, M, kNumBiasParams> A12 = A.topRightCorner<M, kNumBiasParams>();
  ParamMatrix<M> S = A.topLeftCorner<M, M>() - A12 * A22_inv * A12.transpose();
  out.information = 0.5 * (S + S.transpose());
  out.information_unit = s.channel_sigma.maxCoeff();
  out.theta = theta.head<M>();
  out.covariance = C.topLeftCorner<M, M>();
  out.rate = theta.tail<kNumBiasParams>();
  out.rate_std = C.diagonal().tail<kNumBiasParams>().cwiseMax(0.0).cwiseSqrt();
  out.channel_sigma = s.channel_sigma;
  out.residual_rms = s.residual_rms;
  // The excitation with the final weights (the relative ones scaled back).
  out.excitation = AnalyzeExcitation<M>(out.information / (out.information_unit * out.information_unit),
                                        batch_.options().rank_tolerance);
  return out;
}

}  // namespace heft
