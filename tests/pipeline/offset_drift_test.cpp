// Drifting sensor offsets and misfit: the offset_drift diagnostic (fires on a drift,
// not on clean logs), --bias-drift (a 2 N drift of fz), and the std under misfit
// (the two halves of one log agree within their combined 95 % intervals), without
// making clean logs' intervals useless (their coverage of the truth).
#include "heft/estimation/offset_drift.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/smooth_motion.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using OffsetAt = std::function<Vec6(double t)>;
/// An unmodelled wrench at the sensor (a cable), from the motion state.
using ExtraWrench = std::function<Vec6(const MotionState& state)>;

struct SampleSpec {
  double duration_s = 20.0;
  double rate_hz = 250.0;
  std::uint64_t motion_seed = 5;
  std::uint64_t noise_seed = 1;
  double sigma_force = 0.05;     // nadeau-low
  double sigma_torque = 0.0025;
  double min_frequency_hz = 0.1; // of the sum-of-sines motion (SmoothMotionOptions)
  double max_frequency_hz = 1.0;
  int harmonics = 5;
  OffsetAt offset;               // the sensor's offset over time; none: zero
  ExtraWrench extra;             // none: zero
};

/// A sensor-frame stream with dw* (exact motion: least squares then has no errors-in-variables bias,
/// so what the tests see is the offsets' and the misfit's doing).
std::vector<LogSample> Samples(const RigidPayload& payload, const SampleSpec& spec) {
  SmoothMotionOptions mo;
  mo.seed = spec.motion_seed;
  mo.min_frequency_hz = spec.min_frequency_hz;
  mo.max_frequency_hz = spec.max_frequency_hz;
  mo.harmonics = spec.harmonics;
  const SmoothMotion motion(mo);
  std::mt19937_64 rng(spec.noise_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto rows = static_cast<std::size_t>(std::floor(spec.duration_s * spec.rate_hz)) + 1;
  std::vector<LogSample> out(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    LogSample& s = out[k];
    s.t = static_cast<double>(k) / spec.rate_hz;
    const MotionState state = motion.Evaluate(s.t);
    Vec6 F = PayloadWrench(payload, state.motion());
    for (int c = 0; c < 6; ++c) F[c] += (c < 3 ? spec.sigma_force : spec.sigma_torque) * normal(rng);
    if (spec.offset) F += spec.offset(s.t);
    if (spec.extra) F += spec.extra(state);
    s.wrench = F;
    s.specific_force_S = state.a_WSo_S - state.g_S;
    s.w_WS_S = state.w_WS_S;
    s.alpha_WS_S = state.alpha_WS_S;
  }
  return out;
}

/// The estimate from the samples with t in [from, to).
EstimationResult Estimate(const std::vector<LogSample>& samples, const LogEstimationOptions& options,
                          double from = -1e300, double to = 1e300) {
  StreamLayout layout;
  layout.has_angular_acceleration = true;
  EstimationSession session(options, layout, "stream");
  StreamCounts counts;
  for (const LogSample& s : samples) {
    if (s.t < from || s.t >= to) continue;
    session.Push(s);
    ++counts.rows_read;
  }
  return session.Result(counts);
}

LogEstimationOptions WithBias(bool drift = false) {
  LogEstimationOptions o;
  o.bias = true;
  o.bias_drift = drift;
  return o;
}

const Diagnostic* Find(const EstimationResult& r, std::string_view code) {
  for (const Diagnostic& d : r.diagnostics) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

Vec6 ConstantOffsets() {
  Vec6 b;
  b << 0.8, -0.5, 0.3, 0.02, -0.01, 0.03;
  return b;
}

// --- The trend test itself -------------------------------------------------------------------

TEST(ResidualTrend, RecoversASlopeAndItsStdFromTheBinsScatter) {
  // One constant column: the residual of θ = 0 is F itself.
  ResidualTrend<kNumInertialParams> trend(10);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double slope = 0.02, sigma = 0.5;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    Vec6 F = Vec6::Zero();
    F[2] = slope * t + sigma * normal(rng);
    F[0] = sigma * normal(rng);
    trend.Update(t, Regressor10::Zero(), F);
  }
  EXPECT_GE(trend.bins(), ResidualTrend<kNumInertialParams>::kMaxBins / 2);
  EXPECT_LE(trend.bins(), ResidualTrend<kNumInertialParams>::kMaxBins);
  const ResidualTrendReport r = trend.Analyze(Vector10d::Zero());
  ASSERT_TRUE(r.available);
  // The white-noise std of the slope: σ/√(Σ(t − t̄)²) = σ/√(n·T²/12).
  const double T = 0.01 * (n - 1);
  const double expected_std = sigma / std::sqrt(n * T * T / 12.0);
  EXPECT_NEAR(r.channels[2].slope, slope, 5 * expected_std);
  EXPECT_NEAR(r.channels[2].slope_std, expected_std, 0.5 * expected_std);
  EXPECT_NEAR(r.channels[2].change, slope * T, 5 * expected_std * T);
  EXPECT_LT(std::abs(r.channels[0].t_statistic), 4.0);
  EXPECT_GT(r.channels[2].t_statistic, 50.0);
}

TEST(ResidualTrend, ASlowOscillationIsNotATrend) {
  // A residual that swings slowly (misfit following the motion): its bins are correlated, and its net
  // trend over a few periods stays well below its RMS, so it is not a drift.
  ResidualTrend<kNumInertialParams> trend(10);
  for (int k = 0; k < 20000; ++k) {
    const double t = 0.01 * k;
    Vec6 F = Vec6::Zero();
    F[1] = 1.0 * std::sin(2 * M_PI * t / 37.0 + 0.3);  // 5.4 periods over 200 s
    trend.Update(t, Regressor10::Zero(), F);
  }
  const ResidualTrendReport r = trend.Analyze(Vector10d::Zero());
  ASSERT_TRUE(r.available);
  EXPECT_GT(r.channels[1].lag1, 0.5);
  EXPECT_LT(std::abs(r.channels[1].change), 0.5 * std::sqrt(0.5)) << r.channels[1].slope;
  EXPECT_TRUE(OffsetDriftDiagnostics(r, Vec6::Constant(std::sqrt(0.5)), false).empty());
}

// --- The diagnostic and the drift model on whole estimates --------------------------------------

/// fz's offset drifts linearly, 2 N over half the log (4 N over the whole).
TEST(OffsetDrift, ALinearDriftOfFzIsNamedAndTheDriftModelRemovesIt) {
  std::mt19937_64 rng(181);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SampleSpec spec;
  spec.duration_s = 40.0;
  // A slow motion (three sines between 0.01 and 0.1 Hz per coordinate): gravity's direction wanders
  // over the log as a pose sequence's does, so that a drift is not averaged out by the motion.
  spec.min_frequency_hz = 0.01;
  spec.max_frequency_hz = 0.1;
  spec.harmonics = 3;
  const double rate = 2.0 / (spec.duration_s / 2.0);  // N/s
  spec.offset = [rate](double t) {
    Vec6 b = ConstantOffsets();
    b[2] += rate * t;
    return b;
  };
  const std::vector<LogSample> samples = Samples(payload, spec);

  const EstimationResult plain = Estimate(samples, WithBias());
  const Diagnostic* d = Find(plain, kDiagnosticOffsetDrift);
  ASSERT_NE(d, nullptr) << "no offset_drift with a 4 N drift of fz";
  EXPECT_EQ(d->channels, std::vector<std::string>{"fz"}) << d->message;
  EXPECT_EQ(d->severity, DiagnosticSeverity::kWarning);
  EXPECT_NE(d->remedy.find("--bias-drift"), std::string::npos) << d->remedy;
  EXPECT_NE(d->message.find("fz by +"), std::string::npos) << d->message;
  const double mass_error_plain = std::abs(plain.consistent_phi.mass() - payload.mass) / payload.mass;
  const double com_error_plain = (plain.consistent_phi.com() - payload.p_SoCm_S).norm();

  const EstimationResult drift = Estimate(samples, WithBias(true));
  ASSERT_TRUE(drift.bias_drift.has_value());
  EXPECT_EQ(Find(drift, kDiagnosticOffsetDrift), nullptr) << Find(drift, kDiagnosticOffsetDrift)->message;
  const double mass_error = std::abs(drift.consistent_phi.mass() - payload.mass) / payload.mass;
  const double com_error = (drift.consistent_phi.com() - payload.p_SoCm_S).norm();
  std::printf("[ drift ] linear fz drift 4 N over 40 s: without the model mass %.3f %%, COM %.3f mm; with it "
              "mass %.4f %%, COM %.4f mm, rate %.5f N/s (true %.5f, std %.2g), bias fz at t_ref %.2f s: %.4f (true %.4f)\n",
              100 * mass_error_plain, 1e3 * com_error_plain, 100 * mass_error, 1e3 * com_error,
              drift.bias_drift->rate[2], rate, drift.bias_drift->rate_std[2], drift.bias_drift->t_ref, (*drift.bias)[2],
              ConstantOffsets()[2] + rate * drift.bias_drift->t_ref);
  EXPECT_LT(mass_error, 0.005);
  EXPECT_LT(com_error, 1e-3);
  EXPECT_NEAR(drift.bias_drift->rate[2], rate, 5 * drift.bias_drift->rate_std[2] + 1e-4);
  EXPECT_NEAR((*drift.bias)[2], ConstantOffsets()[2] + rate * drift.bias_drift->t_ref, 0.02);
  for (int c : {0, 1, 3, 4, 5}) EXPECT_LT(std::abs(drift.bias_drift->rate[c]), 5 * drift.bias_drift->rate_std[c] + 1e-6);
}

/// Every channel drifting (a whole sensor warming up): the channel weights can no longer dodge it,
/// and the estimate without the drift model is visibly off, with the model it is not.
TEST(OffsetDrift, EveryChannelDriftingIsNamedAndModelled) {
  std::mt19937_64 rng(186);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SampleSpec spec;
  spec.duration_s = 40.0;
  spec.min_frequency_hz = 0.01;
  spec.max_frequency_hz = 0.1;
  spec.harmonics = 3;
  Vec6 rate;
  rate << 1.5, -1.0, 2.0, 0.05, -0.04, 0.03;
  rate /= spec.duration_s / 2.0;  // those amounts over half the log
  spec.offset = [rate](double t) { return Vec6(ConstantOffsets() + rate * t); };
  const std::vector<LogSample> samples = Samples(payload, spec);
  const EstimationResult plain = Estimate(samples, WithBias());
  const Diagnostic* d = Find(plain, kDiagnosticOffsetDrift);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->channels.size(), 6u) << d->message;
  const EstimationResult drift = Estimate(samples, WithBias(true));
  EXPECT_EQ(Find(drift, kDiagnosticOffsetDrift), nullptr);
  const double mass_error_plain = std::abs(plain.consistent_phi.mass() - payload.mass) / payload.mass;
  const double mass_error = std::abs(drift.consistent_phi.mass() - payload.mass) / payload.mass;
  const double com_error_plain = (plain.consistent_phi.com() - payload.p_SoCm_S).norm();
  const double com_error = (drift.consistent_phi.com() - payload.p_SoCm_S).norm();
  std::printf("[ drift ] all six channels drifting: without the model mass %.3f %% (%.1f std), COM %.3f mm; with it "
              "mass %.4f %%, COM %.4f mm\n",
              100 * mass_error_plain, mass_error_plain * payload.mass / plain.uncertainty.mass, 1e3 * com_error_plain,
              100 * mass_error, 1e3 * com_error);
  EXPECT_LT(mass_error, 0.005);
  EXPECT_LT(com_error, 1e-3);
  EXPECT_LT((drift.bias_drift->rate - rate).cwiseQuotient(drift.bias_drift->rate_std).cwiseAbs().maxCoeff(), 5.0);
}

/// A warm-up: 2 N over the first half of the log, then steady (what a strain-gauge sensor does).
TEST(OffsetDrift, AWarmUpOverHalfTheLogIsNamed) {
  std::mt19937_64 rng(182);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SampleSpec spec;
  spec.duration_s = 40.0;
  // A slow motion (three sines between 0.01 and 0.1 Hz per coordinate): gravity's direction wanders
  // over the log as a pose sequence's does, so that a drift is not averaged out by the motion.
  spec.min_frequency_hz = 0.01;
  spec.max_frequency_hz = 0.1;
  spec.harmonics = 3;
  spec.offset = [](double t) {
    Vec6 b = ConstantOffsets();
    b[2] += 2.0 * (1.0 - std::exp(-t / 5.0));  // 98 % of it within the first 20 s
    return b;
  };
  const std::vector<LogSample> samples = Samples(payload, spec);
  const EstimationResult plain = Estimate(samples, WithBias());
  const Diagnostic* d = Find(plain, kDiagnosticOffsetDrift);
  ASSERT_NE(d, nullptr);
  std::printf("[ drift ] warm-up without the model: %s\n", d->message.c_str());
  EXPECT_EQ(d->channels, std::vector<std::string>{"fz"}) << d->message;
  const EstimationResult drift = Estimate(samples, WithBias(true));
  const double mass_error_plain = std::abs(plain.consistent_phi.mass() - payload.mass) / payload.mass;
  const double mass_error = std::abs(drift.consistent_phi.mass() - payload.mass) / payload.mass;
  const Diagnostic* left = Find(drift, kDiagnosticOffsetDrift);
  std::printf("[ drift ] warm-up 2 N on fz: mass error %.3f %% (std %.3f %%) without the model, %.3f %% (std %.3f %%) "
              "with the linear one; COM %.3f / %.3f mm; after the linear model: %s\n",
              100 * mass_error_plain, 100 * plain.uncertainty.mass / payload.mass, 100 * mass_error,
              100 * drift.uncertainty.mass / payload.mass, 1e3 * (plain.consistent_phi.com() - payload.p_SoCm_S).norm(),
              1e3 * (drift.consistent_phi.com() - payload.p_SoCm_S).norm(), left ? left->message.c_str() : "no offset_drift");
  // Not linear: the model cannot remove all of it, and then says so (and the warm-up remedy).
  if (left) EXPECT_NE(left->remedy.find("warm up"), std::string::npos);
}

TEST(OffsetDrift, SixtyCleanLogsRaiseNothing) {
  std::mt19937_64 rng(183);
  int fired = 0;
  for (int run = 0; run < 60; ++run) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    SampleSpec spec;
    spec.motion_seed = 100 + static_cast<std::uint64_t>(run);
    spec.noise_seed = 200 + static_cast<std::uint64_t>(run);
    const bool offsets = run % 2 == 0;
    if (offsets) spec.offset = [](double) { return ConstantOffsets(); };
    const std::vector<LogSample> samples = Samples(payload, spec);
    for (const bool drift_model : {false, true}) {
      if (drift_model && !offsets) continue;
      LogEstimationOptions o = WithBias(drift_model);
      o.bias = offsets;
      const EstimationResult r = Estimate(samples, o);
      fired += Find(r, kDiagnosticOffsetDrift) != nullptr;
    }
  }
  EXPECT_EQ(fired, 0);
}

// --- The std under misfit: split halves --------------------------------------------------------

/// What each of the four kinds of imperfect log adds to the reading.
enum class Imperfection { kLinearDrift, kWarmUp, kRandomWalk, kCable };

SampleSpec ImperfectSpec(Imperfection kind, std::mt19937_64& rng, int run) {
  SampleSpec spec;
  spec.min_frequency_hz = 0.03;
  spec.motion_seed = 1000 + static_cast<std::uint64_t>(run);
  spec.noise_seed = 2000 + static_cast<std::uint64_t>(run);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec6 b = ConstantOffsets();
  switch (kind) {
    case Imperfection::kLinearDrift: {
      Vec6 rate;
      for (int c = 0; c < 6; ++c) rate[c] = (c < 3 ? 0.1 : 0.005) * u(rng);  // up to 2 N, 0.1 N m over 20 s
      spec.offset = [b, rate](double t) { return Vec6(b + rate * t); };
      break;
    }
    case Imperfection::kWarmUp: {
      const double size = 1.0 + std::abs(u(rng)), tau = 3.0 + 2.0 * std::abs(u(rng));
      const int c = static_cast<int>(std::abs(u(rng)) * 2.999);  // fx, fy or fz
      spec.offset = [b, size, tau, c](double t) {
        Vec6 o = b;
        o[c] += size * (1.0 - std::exp(-t / tau));
        return o;
      };
      break;
    }
    case Imperfection::kRandomWalk: {
      // A random walk of 0.05 N and 0.0025 N m per √s, pre-drawn at 10 Hz and held.
      const std::uint64_t seed = 3000 + static_cast<std::uint64_t>(run);
      auto walk = std::make_shared<std::vector<Vec6>>();
      std::mt19937_64 wrng(seed);
      std::normal_distribution<double> normal(0.0, 1.0);
      Vec6 x = b;
      for (int k = 0; k <= 10 * static_cast<int>(spec.duration_s) + 1; ++k) {
        walk->push_back(x);
        for (int c = 0; c < 6; ++c) x[c] += (c < 3 ? 0.05 : 0.0025) * std::sqrt(0.1) * normal(wrng);
      }
      spec.offset = [walk](double t) { return (*walk)[static_cast<std::size_t>(t * 10.0)]; };
      break;
    }
    case Imperfection::kCable: {
      // A cable that pulls the sensor toward where it hangs from: a spring of 2–4 N/m on the sensor's
      // position, attached 5 cm out along z, so a force and a torque the payload model cannot make.
      const double k = 3.0 + u(rng);
      spec.extra = [k](const MotionState& state) {
        const Vec3 f_W = -k * state.X_WS.translation();
        const Vec3 f_S = state.X_WS.linear().transpose() * f_W;
        Vec6 w;
        w << f_S, Vec3(0.0, 0.0, 0.05).cross(f_S);
        return w;
      };
      break;
    }
  }
  return spec;
}

const char* Name(Imperfection kind) {
  switch (kind) {
    case Imperfection::kLinearDrift: return "linear drift";
    case Imperfection::kWarmUp: return "warm-up";
    case Imperfection::kRandomWalk: return "random walk";
    case Imperfection::kCable: return "cable";
  }
  return "?";
}

/// |a − b| ≤ 1.96·√(σa² + σb²) for mass, cx, cy, cz.
struct SplitHalfCount {
  int agree[4] = {0, 0, 0, 0};
  int runs = 0;
  void Add(const EstimationResult& a, const EstimationResult& b) {
    const double va[4] = {a.consistent_phi.mass(), a.consistent_phi.com().x(), a.consistent_phi.com().y(),
                          a.consistent_phi.com().z()};
    const double vb[4] = {b.consistent_phi.mass(), b.consistent_phi.com().x(), b.consistent_phi.com().y(),
                          b.consistent_phi.com().z()};
    const double sa[4] = {a.uncertainty.mass, a.uncertainty.com.x(), a.uncertainty.com.y(), a.uncertainty.com.z()};
    const double sb[4] = {b.uncertainty.mass, b.uncertainty.com.x(), b.uncertainty.com.y(), b.uncertainty.com.z()};
    for (int i = 0; i < 4; ++i) agree[i] += std::abs(va[i] - vb[i]) <= kZ95 * std::hypot(sa[i], sb[i]);
    ++runs;
  }
  double Share(int i) const { return 100.0 * agree[i] / runs; }
};

/// 200 imperfect logs (50 each of a linear drift, a warm-up, a random-walk offset and
/// a cable's pull), 20 s at 250 Hz, each estimated with --bias (constant offsets: the drift not
/// modelled) on its first and its second half.
TEST(SplitHalves, TwoHundredImperfectLogsAgreeWithinTheirIntervals) {
  std::mt19937_64 rng(184);
  SplitHalfCount all;
  const char* names[4] = {"mass", "cx", "cy", "cz"};
  for (Imperfection kind :
       {Imperfection::kLinearDrift, Imperfection::kWarmUp, Imperfection::kRandomWalk, Imperfection::kCable}) {
    SplitHalfCount count;
    int flagged = 0;
    for (int run = 0; run < 50; ++run) {
      const RigidPayload payload = test::GripperClassPayload(rng);
      const SampleSpec spec = ImperfectSpec(kind, rng, run);
      const std::vector<LogSample> samples = Samples(payload, spec);
      const EstimationResult a = Estimate(samples, WithBias(), 0.0, 10.0);
      const EstimationResult b = Estimate(samples, WithBias(), 10.0, 1e300);
      ASSERT_TRUE(a.uncertainty.available && b.uncertainty.available);
      count.Add(a, b);
      all.Add(a, b);
      flagged += Find(Estimate(samples, WithBias()), kDiagnosticOffsetDrift) != nullptr;
    }
    std::printf("[ split halves ] %-12s 50 logs, offset_drift on the whole log in %d: agree mass %.0f %%, cx %.0f %%, "
                "cy %.0f %%, cz %.0f %%\n",
                Name(kind), flagged, count.Share(0), count.Share(1), count.Share(2), count.Share(3));
  }
  std::printf("[ split halves ] all 200: mass %.1f %%, cx %.1f %%, cy %.1f %%, cz %.1f %%\n", all.Share(0), all.Share(1),
              all.Share(2), all.Share(3));
  for (int i = 0; i < 4; ++i) EXPECT_GE(all.Share(i), 90.0) << names[i];
}

/// The same std on clean logs: the halves agree (about 95 % of the time, not far more: intervals
/// that always agree would be too wide), and the whole log's 95 % intervals hold the truth in
/// 90–98 % of 200 runs for mass, COM and inertia.
TEST(SplitHalves, CleanLogsKeepTheirCoverage) {
  std::mt19937_64 rng(185);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SplitHalfCount halves;
  int inside[10] = {0};
  const int runs = 200;
  for (int run = 0; run < runs; ++run) {
    SampleSpec spec;
    spec.min_frequency_hz = 0.03;
    spec.motion_seed = 5;
    spec.noise_seed = 4000 + static_cast<std::uint64_t>(run);
    spec.offset = [](double) { return ConstantOffsets(); };
    const std::vector<LogSample> samples = Samples(payload, spec);
    const EstimationResult whole = Estimate(samples, WithBias());
    halves.Add(Estimate(samples, WithBias(), 0.0, 10.0), Estimate(samples, WithBias(), 10.0, 1e300));
    Vector10d value, sd, truth;
    value << whole.consistent_phi.mass(), whole.consistent_phi.com(), ElementsFromInertia(whole.consistent_phi.inertia_com());
    sd << whole.uncertainty.mass, whole.uncertainty.com, ElementsFromInertia(whole.uncertainty.inertia_com);
    truth << payload.mass, payload.p_SoCm_S, ElementsFromInertia(payload.I_Cm_S);
    for (int i = 0; i < 10; ++i) inside[i] += std::abs(value[i] - truth[i]) <= kZ95 * sd[i];
  }
  const char* names[10] = {"m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
  std::printf("[ clean ] %d logs, 95 %% intervals holding the truth:", runs);
  for (int i = 0; i < 10; ++i) std::printf(" %s %.1f %%", names[i], 100.0 * inside[i] / runs);
  std::printf("\n[ clean ] halves agree: mass %.1f %%, cx %.1f %%, cy %.1f %%, cz %.1f %%\n", halves.Share(0),
              halves.Share(1), halves.Share(2), halves.Share(3));
  for (int i = 0; i < 10; ++i) {
    EXPECT_GE(100.0 * inside[i] / runs, 90.0) << names[i];
    EXPECT_LE(100.0 * inside[i] / runs, 98.0) << names[i];
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(halves.Share(i), 90.0);
    EXPECT_LE(halves.Share(i), 99.5);
  }
}

}  // namespace
}  // namespace heft
