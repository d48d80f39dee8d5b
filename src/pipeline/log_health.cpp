#include "log_health.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include <Eigen/Eigenvalues>

#include "heft/estimation/change_detection.hpp"

namespace heft {

namespace {

const char* const kChannelNames[6] = {"fx", "fy", "fz", "tx", "ty", "tz"};
const char* const kChannelUnits[6] = {"N", "N", "N", "N m", "N m", "N m"};

int RunBin(std::size_t length) noexcept {
  int k = 0;
  while ((std::size_t{2} << k) <= length && k + 1 < LogHealthMonitor::kRunBins) ++k;
  return k;
}

void KeepTop(double v, double (&value)[2], std::size_t (&count)[2], bool highest) noexcept {
  const auto beyond = [highest](double a, double b) { return highest ? a > b : a < b; };
  if (count[0] == 0 || beyond(v, value[0])) {
    value[1] = value[0];
    count[1] = count[0];
    value[0] = v;
    count[0] = 1;
  } else if (v == value[0]) {
    ++count[0];
  } else if (count[1] == 0 || beyond(v, value[1])) {
    value[1] = v;
    count[1] = 1;
  } else if (v == value[1]) {
    ++count[1];
  }
}

std::string JoinChannels(const std::vector<std::string>& channels) {
  std::string s;
  for (const std::string& c : channels) s += (s.empty() ? "" : " ") + c;
  return s;
}

}  // namespace

void LogHealthMonitor::Reading(double t, const Vec6& w) noexcept {
  bool zero = true;
  for (int c = 0; c < 6; ++c) {
    zero = zero && w[c] == 0.0;
    if (samples > 0 && w[c] == previous[c]) {
      ++run[c];
      ++repeats[c];
    } else {
      if (run[c] >= 2) {
        const int k = RunBin(run[c]);
        ++runs_in_bin[c][k];
        samples_in_bin[c][k] += run[c];
      }
      run[c] = 1;
      t_run_start[c] = t;
    }
    previous[c] = w[c];
    if (run[c] > longest[c]) {
      longest[c] = run[c];
      longest_value[c] = w[c];
      t_longest_start[c] = t_run_start[c];
    }
    KeepTop(w[c], top[c], top_count[c], true);
    KeepTop(w[c], bottom[c], bottom_count[c], false);
  }
  if (zero) ++all_zero;
  if (samples > 0) {
    const double step = t - last_t;
    ++steps;
    if (period > 0.0 && step > kLeapFactor * period) ++leaps;
    if (step > largest_step) {
      largest_step = step;
      t_largest_step = t;
    }
  }
  last_t = t;
  ++samples;
}

void SecondDifferenceNoise::Push(const NoiseSignal& u) noexcept {
  if (!u.allFinite()) return;
  if (seen == 2) {
    NoiseSignal d = u - 2.0 * prev[0] + prev[1];
    if (terms >= kWarmup) {
      // |d_c| ≤ kClip·√(6·Σ_cc) with Σ = sum/(6·terms), i.e. terms·d_c² ≤ kClip²·sum_cc.
      const double n = static_cast<double>(terms);
      for (int c = 0; c < 12; ++c) {
        if (n * d[c] * d[c] > kClip * kClip * sum(c, c)) {
          const double limit = kClip * std::sqrt(sum(c, c) / n);
          d[c] = std::clamp(d[c], -limit, limit);
        }
      }
    }
    ++terms;
    // sum += d·dᵀ on the lower triangle (covariance() mirrors it: the matrix is symmetric).
    for (int j = 0; j < 12; ++j) sum.col(j).tail(12 - j) += d.tail(12 - j) * d[j];
  }
  prev[1] = prev[0];
  prev[0] = u;
  seen = std::min(seen + 1, 2);
}

double MovingAverageCascadeSecondDifferenceGain(int length) {
  std::vector<double> h(1, 1.0);
  for (int stage = 0; stage < 3; ++stage) {  // h ← h * box(length) / length
    std::vector<double> next(h.size() + static_cast<std::size_t>(std::max(length, 1)) - 1, 0.0);
    for (std::size_t i = 0; i < h.size(); ++i) {
      for (int k = 0; k < length; ++k) next[i + static_cast<std::size_t>(k)] += h[i] / length;
    }
    h.swap(next);
  }
  double sum = 0.0;
  for (std::size_t i = 0; i + 2 < h.size() + 4; ++i) {  // Δ²h over h padded with two zeros each side
    const auto at = [&h](std::size_t k) { return k >= 2 && k - 2 < h.size() ? h[k - 2] : 0.0; };
    const double d = at(i + 2) - 2.0 * at(i + 1) + at(i);
    sum += d * d;
  }
  return sum;
}

LogHealthMonitor::Findings LogHealthMonitor::Find() const noexcept {
  Findings f;
  constexpr double kChance = 1e-3;  // expected number of chance runs at least this long
  bool first = true;
  for (int c = 0; c < 6; ++c) {
    // The runs, the current one included.
    std::size_t runs[kRunBins], in_bin[kRunBins];
    for (int k = 0; k < kRunBins; ++k) {
      runs[k] = runs_in_bin[c][k];
      in_bin[k] = samples_in_bin[c][k];
    }
    if (run[c] >= 2) {
      ++runs[RunBin(run[c])];
      in_bin[RunBin(run[c])] += run[c];
    }
    // How long a run chance gives. A first bound from the share p of consecutive equal readings:
    // independent readings give about (n − 1)(1 − p)·p^(L−1) runs of L or more. A quantised channel
    // is not one coin, though: the level a noisy reading sits on most persists longest, so the bound
    // is then taken from the runs' own tail: of the N runs of 4 or more, the excess over 4 is
    // geometric, mean q/(1 − q), and N·q^(L−4) runs of L or more are expected. A run counts as stuck
    // where that is below kChance; runs already found stuck are left out of the tail, three rounds.
    // A noisy analogue channel has no runs (every run of kStuckRun is stuck); a quantised one at rest
    // reads a few levels and needs runs of dozens; a frozen driver repeats its reading for hundreds.
    const double pairs = samples > 1 ? static_cast<double>(samples - 1) : 0.0;
    std::size_t threshold = kStuckRun;
    if (pairs > 0) {
      const double p = std::clamp(static_cast<double>(repeats[c]) / pairs, 0.0, 1.0);
      if (p > 0.0 && p < 1.0) {
        const double ratio = kChance / (pairs * (1.0 - p));
        if (ratio < 1.0) {
          const double L = 1.0 + std::log(ratio) / std::log(p);
          threshold = std::max<std::size_t>(kStuckRun, static_cast<std::size_t>(std::ceil(std::min(L, 1e15))));
        }
      }
    }
    constexpr int kTailBin = 2;  // runs of 4 or more
    constexpr double kTailStart = 4.0;
    for (int round = 0; round < 3; ++round) {
      double tail_runs = 0.0, tail_excess = 0.0;
      for (int k = kTailBin; k < kRunBins; ++k) {
        if ((std::size_t{1} << k) >= threshold) break;
        tail_runs += static_cast<double>(runs[k]);
        tail_excess += static_cast<double>(in_bin[k]) - kTailStart * static_cast<double>(runs[k]);
      }
      std::size_t next = kStuckRun;
      if (tail_runs > 0.0 && tail_excess > 0.0) {
        const double mean = tail_excess / tail_runs;
        const double q = mean / (1.0 + mean);
        const double ratio = kChance / tail_runs;
        if (ratio < 1.0) {
          const double L = kTailStart + std::log(ratio) / std::log(q);
          next = std::max<std::size_t>(kStuckRun, static_cast<std::size_t>(std::ceil(std::min(L, 1e15))));
        }
      }
      if (next == threshold) break;
      threshold = next;
    }
    f.threshold[c] = threshold;
    if (longest[c] < threshold) continue;
    std::size_t in_runs = 0;
    for (int k = 0; k < kRunBins; ++k) {
      if ((std::size_t{1} << k) >= threshold) in_runs += in_bin[k];
    }
    f.samples_in_runs[c] = std::max(in_runs, longest[c]);
    // Saturation: the readings pile up at the channel's highest or lowest value (a clipped channel
    // reads its limit far more often than the level next to it; a channel that is constant
    // throughout is only stuck).
    const auto piled = [&](const std::size_t (&count)[2]) {
      return count[1] > 0 && count[0] >= kStuckRun && count[0] > 4 * count[1];
    };
    const bool at_extreme = longest_value[c] == top[c][0] || longest_value[c] == bottom[c][0];
    f.saturated[c] = at_extreme && (piled(top_count[c]) || piled(bottom_count[c]));
    f.stuck[c] = !f.saturated[c];
    if (first || t_longest_start[c] < f.first_t) f.first_t = t_longest_start[c];
    first = false;
    f.any = true;
  }
  return f;
}

namespace {

/// A diagnostic on some wrench channels: "channel(s) <names>" + what + the channels' details +
/// consequence, and its remedy.
struct ChannelFinding {
  std::string_view code;
  const char* what;
  const char* consequence;
  const char* remedy;
};

constexpr ChannelFinding kSaturationFinding{
    kDiagnosticSaturation,
    " sit at their extreme value far more often than at the level next to it, as a clipped channel does: ",
    "; the clipped samples bias the estimate",
    "keep the wrench within the sensor's range (slower motion, a lighter payload or a sensor with a larger range), "
    "or cut the saturated spans out of the log"};

constexpr ChannelFinding kStuckFinding{
    kDiagnosticStuck, " repeated one value exactly for far longer than their own noise and resolution explain: ",
    "; a frozen or disconnected sensor biases the estimate",
    "check the sensor, its cable and driver (a frozen driver repeats its last reading), and cut the stuck spans out "
    "of the log"};

}  // namespace

void LogHealthMonitor::Report(EstimationResult& result, std::size_t rows_skipped_for_time) const {
  const Findings f = Find();
  if (f.any) {
    std::string channels;
    std::size_t in_runs = 0, longest_run = 0, threshold = 0;
    for (int c = 0; c < 6; ++c) {
      if (!(f.stuck[c] || f.saturated[c])) continue;
      channels += (channels.empty() ? "" : " ") + std::string(kChannelNames[c]);
      in_runs = std::max(in_runs, f.samples_in_runs[c]);
      longest_run = std::max(longest_run, longest[c]);
      threshold = std::max(threshold, f.threshold[c]);
    }
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "sensor reading stuck: channel(s) %s repeated one value exactly for %zu or more consecutive "
                  "samples (%zu samples in such runs, longest %zu, first from t = %.6g s): a frozen, saturated or "
                  "disconnected sensor biases the estimate",
                  channels.c_str(), threshold, in_runs, longest_run, f.first_t);
    result.warnings.push_back(buf);
    for (const bool saturation : {false, true}) {
      Diagnostic d;
      std::string detail;
      for (int c = 0; c < 6; ++c) {
        if (!(saturation ? f.saturated[c] : f.stuck[c])) continue;
        d.channels.push_back(kChannelNames[c]);
        char one[200];
        if (saturation) {
          const bool high = longest_value[c] == top[c][0];
          std::snprintf(one, sizeof one, "%s%s read its %s value %.6g %s %zu times (the next level %zu times)",
                        detail.empty() ? "" : "; ", kChannelNames[c], high ? "highest" : "lowest", longest_value[c],
                        kChannelUnits[c], high ? top_count[c][0] : bottom_count[c][0],
                        high ? top_count[c][1] : bottom_count[c][1]);
        } else {
          std::snprintf(one, sizeof one, "%s%s %zu samples in runs of %zu or more equal readings, longest %zu from t = %.6g s",
                        detail.empty() ? "" : "; ", kChannelNames[c], f.samples_in_runs[c], f.threshold[c], longest[c],
                        t_longest_start[c]);
        }
        detail += one;
      }
      if (d.channels.empty()) continue;
      const ChannelFinding& finding = saturation ? kSaturationFinding : kStuckFinding;
      d.code = std::string(finding.code);
      d.message = "channel(s) " + JoinChannels(d.channels) + finding.what + detail + finding.consequence;
      d.remedy = finding.remedy;
      d.severity = DiagnosticSeverity::kWarning;
      result.diagnostics.push_back(std::move(d));
    }
  }
  if (all_zero > 0) {
    result.warnings.push_back(std::to_string(all_zero) +
                              " sample(s) read exactly 0 on all six wrench channels (a sensor that lost power or "
                              "its connection?)");
    if (!f.any) {
      Diagnostic d;
      d.code = std::string(kDiagnosticStuck);
      d.severity = DiagnosticSeverity::kWarning;
      d.channels = {"fx", "fy", "fz", "tx", "ty", "tz"};
      d.message = std::to_string(all_zero) + " sample(s) read exactly 0 on all six wrench channels, as a sensor that "
                  "lost power or its connection reads";
      d.remedy = "check the sensor's power, cable and driver, and cut those samples out of the log";
      result.diagnostics.push_back(std::move(d));
    }
  }
  if (leaps > 0 || rows_skipped_for_time > 0) {
    Diagnostic d;
    d.code = std::string(kDiagnosticTime);
    d.severity = DiagnosticSeverity::kWarning;
    d.channels = {"t"};
    std::string what;
    if (leaps > 0) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "%zu time step(s) longer than %.0f median sample periods (%.6g s), the largest %.6g s before "
                    "t = %.6g s",
                    leaps, kLeapFactor, period, largest_step, t_largest_step);
      what = buf;
    }
    if (rows_skipped_for_time > 0) {
      what += (what.empty() ? "" : "; ") + std::to_string(rows_skipped_for_time) +
              " row(s) refused for a time not after the previous one (repeated or backwards timestamps, or rows "
              "behind one wild timestamp)";
    }
    d.message = "the log's timestamps are irregular: " + what;
    d.remedy = "check the logger's clock and the t column (one clock for wrench and motion, in seconds); a leap is "
               "a gap in the data, across which a filtered log restarts its filter; refused rows are listed under "
               "row_errors";
    result.diagnostics.push_back(std::move(d));
  }
}

Vec6 PredictedResidualNoise(const NoiseCovariance& noise, const Vector10d& phi) noexcept {
  Eigen::Matrix<double, 6, 12> A;
  A.leftCols<6>().setIdentity();
  A.rightCols<6>() = -WrenchMotionJacobian<kNumInertialParams>(phi);
  const Mat6 R = A * noise * A.transpose();
  return R.diagonal().cwiseMax(0.0).cwiseSqrt();
}

namespace {

double ProjectionDistanceInStd(const EstimationResult& result) {
  // √(Δφᵀ·C⁺·Δφ) with C the reported covariance of φ (the sandwich where there is one, so honest
  // behind the filter), over the directions C bounds: the pseudo-inverse leaves out the directions
  // the log did not excite, along which the projection may move freely.
  if (!result.projection.projected) return 0.0;
  if (result.covariance.rows() < kNumInertialParams || !result.covariance.allFinite()) return result.projection.distance;
  const Eigen::Matrix<double, kNumInertialParams, kNumInertialParams> C =
      result.covariance.topLeftCorner<kNumInertialParams, kNumInertialParams>();
  const Vector10d delta = result.consistent_phi.vector() - result.phi.vector();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kNumInertialParams, kNumInertialParams>> eig(C);
  if (eig.info() != Eigen::Success) return result.projection.distance;
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  double d2 = 0.0;
  for (int i = 0; i < kNumInertialParams; ++i) {
    const double lambda = eig.eigenvalues()[i];
    if (!(lambda > 1e-12 * largest)) continue;
    const double component = eig.eigenvectors().col(i).dot(delta);
    d2 += component * component / lambda;
  }
  return std::sqrt(d2);
}

}  // namespace

void ResidualSpectrum::Reset() noexcept {
  block_Y.setZero();
  block_F.setZero();
  block_t = block_start = origin = 0.0;
  block_n = 0;
  started = false;
  for (int k = 0; k < kBins; ++k) {
    const auto u = static_cast<std::size_t>(k);
    dY_re[u].setZero();
    dY_im[u].setZero();
    dF_re[u].setZero();
    dF_im[u].setZero();
    dE_re[u] = dE_im[u] = 0.0;
  }
  sum_Y.setZero();
  sum_F.setZero();
  blocks = 0;
}

void ResidualSpectrum::Push(double t, const Regressor10& Y, const Vec6& F) noexcept {
  if (!started) {
    started = true;
    origin = t;
    block_start = t;
  } else if (block_n > 0 && t - block_start >= kBlockSeconds) {
    CloseBlock();
    block_start = t;
  }
  block_Y += Y;
  block_F += F;
  block_t += t - origin;
  ++block_n;
}

namespace {

/// Whether Y has the rigid regressor's zeros: the force rows do not depend on the inertia
/// (columns 4–9) and the torque rows not on the mass (column 0), for every motion.
bool HasRigidZeros(const Regressor10& Y) noexcept {
  bool zero = true;
  for (int r = 0; r < 3; ++r) {
    zero = zero && Y(r + 3, 0) == 0.0;
    for (int c = 4; c < 10; ++c) zero = zero && Y(r, c) == 0.0;
  }
  return zero;
}

/// acc += c·y over the entries [begin, end) of column-major storage.
inline void AddScaled(double* acc, const double* y, double c, int begin, int end) noexcept {
  for (int i = begin; i < end; ++i) acc[i] += c * y[i];
}

}  // namespace

void ResidualSpectrum::CloseBlock() noexcept {
  const double inv = 1.0 / static_cast<double>(block_n);
  const Regressor10 Y = block_Y * inv;
  const Vec6 F = block_F * inv;
  const double tb = block_t * inv;
  // Where Y has the rigid regressor's zeros, their accumulators stay exactly zero: only the other
  // 39 entries are added (column-major runs: rows 0–2 of column 0, columns 1–3, rows 3–5 of columns
  // 4–9). Otherwise every entry.
  const bool rigid = HasRigidZeros(Y);
  // e^{−iω_k·tb} from sincos at every kAnchor-th bin and, between them, rotations by
  // e^{−i·2π·kStepHz·tb} (bins equally spaced): a few ulp from sincos at each bin.
  constexpr int kAnchor = 8;
  const double step_angle = 6.283185307179586 * kStepHz * tb;
  const double step_c = std::cos(step_angle), step_s = -std::sin(step_angle);
  double c = 1.0, s = 0.0;
  for (int k = 0; k < kBins; ++k) {
    if (k % kAnchor == 0) {
      const double w = 6.283185307179586 * (kFirstHz + kStepHz * k);
      c = std::cos(w * tb);
      s = -std::sin(w * tb);
    } else {
      const double next_c = c * step_c - s * step_s;
      s = c * step_s + s * step_c;
      c = next_c;
    }
    const auto u = static_cast<std::size_t>(k);
    double* re = dY_re[u].data();
    double* im = dY_im[u].data();
    const double* y = Y.data();
    if (rigid) {
      AddScaled(re, y, c, 0, 3);
      AddScaled(im, y, s, 0, 3);
      AddScaled(re, y, c, 6, 24);
      AddScaled(im, y, s, 6, 24);
      for (int col = 4; col < 10; ++col) {
        AddScaled(re, y, c, 6 * col + 3, 6 * col + 6);
        AddScaled(im, y, s, 6 * col + 3, 6 * col + 6);
      }
    } else {
      AddScaled(re, y, c, 0, 60);
      AddScaled(im, y, s, 0, 60);
    }
    dF_re[u] += c * F;
    dF_im[u] += s * F;
    dE_re[u] += c;
    dE_im[u] += s;
  }
  sum_Y += Y;
  sum_F += F;
  ++blocks;
  block_Y.setZero();
  block_F.setZero();
  block_t = 0.0;
  block_n = 0;
}

ResidualSpectrum::Line ResidualSpectrum::StrongestUnexplainedLine(const Vector10d& phi, const Vec6& noise,
                                                                  double min_ratio) const noexcept {
  Line best;
  if (blocks < 16) return best;
  const double B = static_cast<double>(blocks);
  const Vec6 mean_prediction = sum_Y * phi / B;
  const Vec6 mean_residual = sum_F / B - mean_prediction;
  double best_ratio = 0.0;
  for (int k = 0; k < kBins; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const Vec6 p_re = dY_re[u] * phi - mean_prediction * dE_re[u], p_im = dY_im[u] * phi - mean_prediction * dE_im[u];
    const Vec6 r_re = dF_re[u] - dY_re[u] * phi - mean_residual * dE_re[u];
    const Vec6 r_im = dF_im[u] - dY_im[u] * phi - mean_residual * dE_im[u];
    for (int c = 0; c < 6; ++c) {
      const double floor = c < 3 ? 1e-6 : 1e-7;  // N, N·m: below any sensor's resolution (as model_misfit)
      const double sigma = std::max(noise[c], floor);
      const double a = 2.0 * std::hypot(r_re[c], r_im[c]) / B;
      const double pred = 2.0 * std::hypot(p_re[c], p_im[c]) / B;
      const double ratio = a / sigma;
      if (ratio > min_ratio && a > pred && ratio > best_ratio) {
        best_ratio = ratio;
        best.found = true;
        best.channel = c;
        best.frequency_hz = kFirstHz + kStepHz * k;
        best.amplitude = a;
        best.predicted = pred;
      }
    }
  }
  return best;
}

void AddFitDiagnostics(const FitCheckInput& in, EstimationResult& result) {
  constexpr double kSignificant = 10.0;  // std: a mass this far below zero is no noise
  // wrench_sign: the data fit the opposite sign. With the sign wrong, least squares returns −φ
  // exactly (the model is linear in φ): a mass many std below zero, with offsets fitted or not.
  const double mass = in.phi[kMass];
  const bool negative = mass < 0.0 && in.sigma_mass > 0.0 && -mass > kSignificant * in.sigma_mass;
  const bool negative_with_offsets = !in.have_offset_fit || in.offset_fit_mass < 0.0;
  // Gravity's pull in the force opposite to the motion's: the fit with the specific force's sign
  // flipped against the rotation's terms leaves far less residual than the plain one. The plain
  // fit's mass sign then says nothing about the wrench's (with s negated a right wrench gives a
  // negative mass, a negated one a positive mass); the flipped fit's mass does.
  constexpr double kFlippedFitsBetter = 0.25;  // its residual sums of squares over the plain fit's (geometric mean)
  // wrench_sign, by either test.
  Diagnostic sign;
  sign.code = std::string(kDiagnosticWrenchSign);
  sign.severity = DiagnosticSeverity::kError;
  sign.channels = {"fx", "fy", "fz", "tx", "ty", "tz"};
  if (in.have_flipped_fit && in.flipped_rss_ratio < kFlippedFitsBetter) {
    const bool wrench_too = in.flipped_mass < 0.0;
    char buf[600];
    std::snprintf(buf, sizeof buf,
                  "gravity's pull in the force has the opposite sign to the motion's: the same fit with the specific "
                  "force (a - g) negated against the rotation's terms leaves %.3g times less residual variance (its mass "
                  "%.4g kg, the plain fit's %.4g kg); the specific force or gravity in the log has the wrong sign%s "
                  "(the reported payload means nothing)",
                  1.0 / std::max(in.flipped_rss_ratio, 1e-300), in.flipped_mass, mass,
                  wrench_too ? ", and so has the wrench" : ", the wrench's sign is right");
    sign.message = buf;
    sign.remedy = std::string(
                      "negate the specific force: s* = a - g reads +9.81 m/s^2 upward at rest, g* is gravity "
                      "pointing down (docs/log_format.md); a joint-space log: the robot model's gravity") +
                  (wrench_too ? std::string(", and --wrench-sign ") + (in.wrench_sign > 0 ? "-1" : "1") : "");
    result.diagnostics.push_back(std::move(sign));
  } else if (negative && negative_with_offsets) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "the data fit the opposite wrench sign: the unconstrained mass is %.4g kg, %.0f std below zero; "
                  "the wrench in the log is probably the load on the sensor rather than the sensor's wrench on the "
                  "payload (the reported payload is the projection of a negative mass and means nothing)",
                  mass, -mass / in.sigma_mass);
    sign.message = buf;
    sign.remedy = std::string("--wrench-sign ") + (in.wrench_sign > 0 ? "-1" : "1") +
                  " (docs/conventions.md: the wrench is the one the sensor exerts on the payload)";
    result.diagnostics.push_back(std::move(sign));
  }

  // offset_missing: a fit with constant offsets removes, on some channel, more residual variance
  // than the whole noise the log shows there, and the offset is significant.
  constexpr double kOffsetExplains = 4.0;  // of the noise variance: the residual is then √5 x the noise
  constexpr double kOffsetRatio = 2.5;
  constexpr double kOffsetShare = 0.5;  // of the residual variance without offsets
  bool offsets_fired = false;
  if (in.parameters == kNumInertialParams && in.have_offset_fit) {
    Diagnostic d;
    std::string detail;
    for (int c = 0; c < 6; ++c) {
      const double without = in.residual_rms[c], with = in.offset_fit_rms[c];
      const double explained = without * without - with * with;
      const bool significant = in.offset_std[c] > 0.0 && std::abs(in.offsets[c]) > kSignificant * in.offset_std[c];
      // Without a noise level (too few rows, e.g. a few static poses): the offsets must explain
      // most of the residual (rms at least kOffsetRatio times that with offsets).
      // And either way most of the residual: where the fit misses far more than offsets (a wrong
      // sign of gravity, a cable), a few per cent of a large residual exceed the noise, and --bias
      // would be the wrong remedy (model_misfit names the channels then).
      const bool material = (in.have_noise ? explained > kOffsetExplains * in.noise[c] * in.noise[c]
                                           : without > kOffsetRatio * with) &&
                            explained >= kOffsetShare * without * without;
      if (!(significant && material)) continue;
      d.channels.push_back(kChannelNames[c]);
      char one[200];
      std::snprintf(one, sizeof one, "%s%s %.3g -> %.3g %s rms (offset %.3g %s", detail.empty() ? "" : "; ",
                    kChannelNames[c], without, with, kChannelUnits[c], in.wrench_sign * in.offsets[c],
                    kChannelUnits[c]);
      detail += one;
      if (in.have_noise) {
        std::snprintf(one, sizeof one, ", noise %.3g)", in.noise[c]);
      } else {
        std::snprintf(one, sizeof one, ")");
      }
      detail += one;
    }
    if (!d.channels.empty()) {
      offsets_fired = true;
      d.code = std::string(kDiagnosticOffsetMissing);
      d.severity = DiagnosticSeverity::kWarning;
      d.message = "estimated without sensor offsets, but constant offsets explain much of the residual: a fit with "
                  "them takes " + detail + "; the offsets bias mass, centre of mass and inertia";
      d.remedy = "--bias (estimates the sensor's six offsets with the payload), or zero the sensor unloaded just "
                 "before the log";
      result.diagnostics.push_back(std::move(d));
    }
  }

  // model_misfit: a channel's residual far above the noise the log itself shows (its high-frequency
  // content): what the model misses is not noise, or the noise is far from white.
  if (in.have_noise) {
    const double kMisfit = in.motion_noise_measured ? 3.0 : 20.0;
    const Vec6& residual = offsets_fired ? in.offset_fit_rms : in.residual_rms;
    Diagnostic d;
    std::string detail;
    for (int c = 0; c < 6; ++c) {
      const double floor = c < 3 ? 1e-6 : 1e-7;  // N, N·m: below any sensor's resolution
      const double noise = std::max(in.noise[c], floor);
      if (!(residual[c] > kMisfit * noise)) continue;
      d.channels.push_back(kChannelNames[c]);
      char one[160];
      std::snprintf(one, sizeof one, "%s%s %.3g %s rms against %.3g (%.1fx)", detail.empty() ? "" : "; ",
                    kChannelNames[c], residual[c], kChannelUnits[c], noise, residual[c] / noise);
      detail += one;
    }
    if (!d.channels.empty()) {
      d.code = std::string(kDiagnosticModelMisfit);
      d.severity = DiagnosticSeverity::kWarning;
      d.message = std::string("the residuals are far above the noise the log itself shows (") + in.noise_source + "): " +
                  detail + (offsets_fired ? " (after fitting offsets)" : "") +
                  "; the rigid-payload model does not explain the data, and the std understate the error";
      d.remedy = "check the wrench sign (--wrench-sign), the log's units (SI: N, N m, m/s^2, rad/s, rad/s^2; not N mm, "
                 "g or deg/s), the sensor frame and mounting (docs/conventions.md), the "
                 "robot model (--robot) and the log's time alignment; cables, contacts or a swinging item (heft "
                 "spring) are not rigid payload; motion too fast for the log's rate needs --cutoff";
      result.diagnostics.push_back(std::move(d));
    }
  }

  // swinging: a line in the residual, above the noise and above what the fit predicts at that
  // frequency: a resonance the rigid model cannot follow (an item swinging on the tool).
  if (in.have_noise && in.unexplained_line.found) {
    const ResidualSpectrum::Line& line = in.unexplained_line;
    Diagnostic d;
    d.code = std::string(kDiagnosticSwinging);
    d.severity = DiagnosticSeverity::kWarning;
    d.channels = {kChannelNames[line.channel]};
    char buf[500];
    std::snprintf(buf, sizeof buf,
                  "the residual of %s holds a line at %.3g Hz of amplitude %.3g %s (%.1fx the noise, %.3g) where the "
                  "rigid fit predicts only %.3g: a motion the rigid payload cannot follow, as an item swinging on the "
                  "tool makes (its resonance, or the swing's harmonics); the rigid estimate does not describe it",
                  kChannelNames[line.channel], line.frequency_hz, line.amplitude, kChannelUnits[line.channel],
                  line.amplitude / std::max(in.noise[line.channel], line.channel < 3 ? 1e-6 : 1e-7),
                  in.noise[line.channel], line.predicted);
    d.message = buf;
    d.remedy = "heft spring LOG --tool TOOL.json [--pivot x,y,z] (docs/compliant_payload.md) identifies an item on a "
               "spring-damped ball joint below the tool; or hold the item rigid while logging";
    result.diagnostics.push_back(std::move(d));
  }

  // projection_large: the consistent estimate lies far from the unconstrained one in the
  // information metric (≈ std units: the metric is the information with the noise's weights).
  constexpr double kFar = 10.0;
  const double moved = ProjectionDistanceInStd(result);
  if (result.projection.projected && moved > kFar) {
    Diagnostic d;
    d.code = std::string(kDiagnosticProjectionLarge);
    d.severity = DiagnosticSeverity::kWarning;
    d.channels = {"mass", "com", "inertia"};
    char buf[800];
    if (!result.projection.prior.empty()) {
      std::snprintf(buf, sizeof buf,
                    "the MAP estimate with the %s lies %.3g std from the estimator's own (Mahalanobis distance in "
                    "the data's covariance; %.3g relative): the data and the prior disagree far more than noise "
                    "explains",
                    result.projection.prior.c_str(), moved, result.projection.relative_distance);
    } else if (!result.projection.bounds.empty()) {
      std::snprintf(buf, sizeof buf,
                    "the estimator's own estimate lies outside the physical set or the --bounds %s, and the "
                    "estimate inside them had to move %.3g std (Mahalanobis distance in the reported covariance; "
                    "%.3g relative): far more than noise explains",
                    result.projection.bounds.c_str(), moved, result.projection.relative_distance);
    } else {
      std::snprintf(buf, sizeof buf,
                    "the estimator's own estimate is not physically consistent (it fails: %s) and its consistent "
                    "projection had to "
                    "move %.3g std (Mahalanobis distance in the reported covariance; %.3g in the information metric, "
                    "%.3g relative): far more than noise explains",
                    result.phi.CheckConsistency().FailedSummary().c_str(), moved, result.projection.distance,
                    result.projection.relative_distance);
    }
    d.message = buf;
    d.remedy = !result.projection.prior.empty()
                   ? "check the prior or shape against the payload (sensor frame, metres; a prior's mass and "
                     "centre of mass), lower a stated confidence (relative_std), or estimate without it"
               : result.projection.bounds.empty()
                   ? "usually a sign, frame or offset problem: check --wrench-sign, the sensor frame and mounting "
                     "(docs/conventions.md) and --bias; a payload that is not rigid on the sensor (an item swinging or "
                     "leaning on a joint or spring: heft spring, docs/compliant_payload.md) gives it too; otherwise "
                     "excite the motion more (heft excite)"
                   : "check --bounds against the payload (sensor frame, metres), then --wrench-sign, the sensor "
                     "frame and --bias (docs/conventions.md)";
    result.diagnostics.push_back(std::move(d));
  }
}

}  // namespace heft
