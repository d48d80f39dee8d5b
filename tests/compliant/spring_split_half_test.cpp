// Split-half test of the time method's standard deviations: each simulated compliant log is cut in
// two, each half estimated alone, and the halves must agree within their combined 95 % intervals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstddef>
#include <random>
#include <string>
#include <vector>
#include <utility>

#include "heft/compliant/spring_identification.hpp"
#include "heft/spatial/so3.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using test::kG;

using test::BoxInertia;

CompliantPayload SplitItem() {
  CompliantPayload p;
  p.tool.mass = 0.6;
  p.tool.p_SoCm_S = Vec3(0.01, -0.005, 0.04);
  p.tool.I_Cm_S = BoxInertia(0.6, 0.06, 0.05, 0.08);
  p.pivot_S = Vec3(0.005, 0.01, 0.08);
  p.mass = 0.9;
  p.com_A = Vec3(0.005, -0.004, -0.12);
  const Mat3 R = RotX(0.2) * RotZ(0.4);
  p.inertia_com = R * BoxInertia(0.9, 0.05, 0.09, 0.14) * R.transpose();
  p.stiffness = 1.5 * Mat3::Identity();
  p.damping = 0.02 * Mat3::Identity();
  return p;
}

/// Translation along x and y (sums of sines near the swing's resonance) and small rotations about x
/// and y, scaled by `scale`; ω and α analytic.
SensorMotion SwingMotion(double scale, double phase, double t) {
  const double wx = 4.3, wy = 6.1, wz = 9.7;
  const Vec3 a_W(-scale * 0.01 * wx * wx * std::sin(wx * t + phase), -scale * 0.008 * wy * wy * std::sin(wy * t + 0.4 + phase),
                 -scale * 0.005 * wz * wz * std::sin(wz * t + 1.0));
  const double A1 = scale * 0.05, A2 = scale * 0.04, w1 = 2.9, w2 = 3.7;
  const double r1 = A1 * std::sin(w1 * t), r2 = A2 * std::sin(w2 * t + 0.3);
  const double d1 = A1 * w1 * std::cos(w1 * t), d2 = A2 * w2 * std::cos(w2 * t + 0.3);
  const double dd1 = -A1 * w1 * w1 * std::sin(w1 * t), dd2 = -A2 * w2 * w2 * std::sin(w2 * t + 0.3);
  const Mat3 Ry = RotY(r2);
  const Mat3 R_WS = RotX(r1) * Ry;
  SensorMotion m;
  m.specific_force_S = R_WS.transpose() * (a_W - Vec3(0, 0, -kG));
  // ω_S = Ryᵀ·(ṙ1·x) + ṙ2·y;  α_S = d/dt of it.
  const Vec3 x(1, 0, 0), y(0, 1, 0);
  m.w_WS_S = Ry.transpose() * (d1 * x) + d2 * y;
  m.alpha_WS_S = Ry.transpose() * (dd1 * x) + d2 * (-Skew(y) * (Ry.transpose() * (d1 * x))) + dd2 * y;
  return m;
}

std::vector<SpringSample> SimulateSpringSplitHalf(const CompliantPayload& p, double scale, double phase,
                                                  double duration, double rate, std::uint64_t seed, bool motion_noise,
                                                  std::vector<double>* swing = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<SpringSample> out;
  CompliantItemState x;
  const double h = 1.0 / rate;
  const int steps = static_cast<int>(std::lround(duration * rate));
  for (int i = 0; i < steps; ++i) {
    const double t = i * h;
    const SensorMotion m = SwingMotion(scale, phase, t);
    SpringSample s;
    s.t = t;
    s.wrench = EvaluateCompliant(p, x, m).F_S;
    s.motion = m;
    for (int c = 0; c < 6; ++c) s.wrench[c] += (c < 3 ? 0.05 : 0.0025) * n01(rng);
    for (int c = 0; c < 3 && motion_noise; ++c) {
      s.motion.specific_force_S[c] += 0.025 * n01(rng);
      s.motion.alpha_WS_S[c] += 0.25 * n01(rng);
    }
    out.push_back(s);
    if (swing != nullptr) swing->push_back(RotationVector(x.q_SI).norm());
    x = StepCompliantItemRk4(p, x, m, SwingMotion(scale, phase, t + 0.5 * h), SwingMotion(scale, phase, t + h), h);
  }
  return out;
}

SpringOptions KnownPivotOptions(const CompliantPayload& p) {
  SpringOptions o;
  o.tool = p.tool;
  o.pivot_S = p.pivot_S;
  return o;
}

double Z(double a, double sa, double b, double sb) { return std::abs(a - b) / std::sqrt(sa * sa + sb * sb); }

TEST(SpringSplitHalf, TimeMethodHalvesAgreeWithinTheirIntervalsOnSwingsUpToOneRadian) {
  // 8 logs of 12 s at 500 Hz, wrench noise at Nadeau's low level, exact motion (as from kinematics),
  // the motion scaled so that the item swings from about 0.08 to 1.4 rad (the fitted swing of each
  // half; at least one log swings beyond 1 rad in both halves); each half estimated alone.
  // A half may be refused (the fit does not follow it): loud, not counted, but at most two logs.
  // k, λ, m and each COM coordinate of the halves must agree within 1.96·√(σa² + σb²) in 90 %.
  const CompliantPayload p = SplitItem();
  const SpringOptions o = KnownPivotOptions(p);
  constexpr int kLogs = 8;
  int answered = 0, pass_k = 0, pass_l = 0, pass_m = 0, pass_c = 0;
  double max_swing = 0.0, max_both_halves = 0.0, max_inflation = 0.0;
  for (int l = 0; l < kLogs; ++l) {
    const double scale = 1.5 + 16.5 * l / (kLogs - 1.0);
    const auto all =
        SimulateSpringSplitHalf(p, scale, 0.7 * l, 12.0, 500.0, 200 + static_cast<std::uint64_t>(l), false);
    const std::vector<SpringSample> a(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(all.size() / 2));
    const std::vector<SpringSample> b(all.begin() + static_cast<std::ptrdiff_t>(all.size() / 2), all.end());
    try {
      const SpringEstimate ea = IdentifySpringTime(a, o), eb = IdentifySpringTime(b, o);
      ++answered;
      const double zk = Z(ea.stiffness(0, 0), ea.std_stiffness[0], eb.stiffness(0, 0), eb.std_stiffness[0]);
      const double zl = Z(ea.damping(0, 0), ea.std_damping[0], eb.damping(0, 0), eb.std_damping[0]);
      const double zm = Z(ea.mass, ea.std_mass, eb.mass, eb.std_mass);
      pass_k += zk <= 1.96;
      pass_l += zl <= 1.96;
      pass_m += zm <= 1.96;
      double zc_max = 0.0;
      for (int j = 0; j < 3; ++j) {
        const double zc = Z(ea.com[j], ea.std_com[j], eb.com[j], eb.std_com[j]);
        pass_c += zc <= 1.96;
        zc_max = std::max(zc_max, zc);
      }
      max_swing = std::max({max_swing, ea.swing_amplitude, eb.swing_amplitude});
      max_both_halves = std::max(max_both_halves, std::min(ea.swing_amplitude, eb.swing_amplitude));
      max_inflation = std::max({max_inflation, ea.std_inflation, eb.std_inflation});
      std::printf("[ split half %d ] scale %.1f, swing %.3f / %.3f rad: k %.4f ± %.2g | %.4f ± %.2g (z %.2f), "
                  "λ %.5f ± %.2g | %.5f ± %.2g (z %.2f), m z %.2f, COM z ≤ %.2f, std inflation %.2f / %.2f\n",
                  l, scale, ea.swing_amplitude, eb.swing_amplitude, ea.stiffness(0, 0), ea.std_stiffness[0],
                  eb.stiffness(0, 0), eb.std_stiffness[0], zk, ea.damping(0, 0), ea.std_damping[0], eb.damping(0, 0),
                  eb.std_damping[0], zl, zm, zc_max, ea.std_inflation, eb.std_inflation);
    } catch (const SpringIdentificationError& err) {
      std::printf("[ split half %d ] scale %.1f refused: %s\n", l, scale, err.what());
      const std::string what = err.what();
      EXPECT_TRUE(what.find("does not follow") != std::string::npos || what.find("does not determine") != std::string::npos)
          << what;
    }
  }
  std::printf("[ split half ] %d of %d logs answered; within 1.96σ: k %d, λ %d, m %d, COM %d of %d; swing up to "
              "%.3f rad (%.3f in both halves of one log); largest std inflation %.2f\n",
              answered, kLogs, pass_k, pass_l, pass_m, pass_c, 3 * answered, max_swing, max_both_halves, max_inflation);
  ASSERT_GE(answered, kLogs - 2);
  EXPECT_GE(max_both_halves, 1.0) << "the answered logs must include a swing of at least 1 rad in both halves";
  EXPECT_GE(pass_k, 0.9 * answered);
  EXPECT_GE(pass_l, 0.9 * answered);
  EXPECT_GE(pass_m, 0.9 * answered);
  EXPECT_GE(pass_c, 0.9 * 3 * answered);
}

TEST(SpringSplitHalf, AFitThatDoesNotFollowTheSwingIsRefusedNotGivenANoiseSizedStd) {
  // A 10 s log whose item swings up to about 0.43 rad: the search ends in a wrong minimum
  // (k 0.62 for 1.5, residual 23× the noise) that χ²·(JᵀJ)⁻¹ alone reported as ± 0.0016.
  const CompliantPayload p = SplitItem();
  const auto all = SimulateSpringSplitHalf(p, 6.0, 0.7, 20.0, 500.0, 101, false);
  const std::vector<SpringSample> a(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(all.size() / 2));
  try {
    const SpringEstimate e = IdentifySpringTime(a, KnownPivotOptions(p));
    EXPECT_LT(std::abs(e.stiffness(0, 0) - 1.5), 3.0 * e.std_stiffness[0])
        << "k " << e.stiffness(0, 0) << " ± " << e.std_stiffness[0] << " for 1.5";
  } catch (const SpringIdentificationError& err) {
    std::printf("[ wrong minimum ] %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("does not follow the log"), std::string::npos) << err.what();
  }
}

TEST(SpringSplitHalf, SwingsBeyondWhatTheFitFollowsAreRefusedNotGivenANoiseSizedStd) {
  // Halves of 12 s logs with the motion of the split-half test scaled far up: the simulated item
  // swings by 1.8–2.3 rad. On the first halves (item starting at rest) the fits are right; on the
  // second halves (item already swinging) the search ends in wrong minima. Each half is refused with
  // a message that says the fit does not follow the log, or its k and m are within 3σ of the truth.
  const CompliantPayload p = SplitItem();
  int refused = 0, halves = 0;
  for (const auto& [scale, phase] : {std::pair{30.0, 1.4}, std::pair{35.0, 2.1}}) {
    std::vector<double> swing;
    const auto all =
        SimulateSpringSplitHalf(p, scale, phase, 12.0, 500.0, 300 + static_cast<std::uint64_t>(scale), false, &swing);
    const std::ptrdiff_t half = static_cast<std::ptrdiff_t>(all.size() / 2);
    for (const bool second : {false, true}) {
      const std::vector<SpringSample> h(all.begin() + (second ? half : 0), second ? all.end() : all.begin() + half);
      const double true_swing = *std::max_element(swing.begin() + (second ? half : 0), second ? swing.end() : swing.begin() + half);
      EXPECT_GT(true_swing, 1.5);
      ++halves;
      try {
        const SpringEstimate e = IdentifySpringTime(h, KnownPivotOptions(p));
        std::printf("[ beyond ] scale %.0f, half %d, swing %.3f rad (fitted %.3f): k %.4f ± %.2g, m %.4f ± %.2g\n", scale,
                    second ? 2 : 1, true_swing, e.swing_amplitude, e.stiffness(0, 0), e.std_stiffness[0], e.mass, e.std_mass);
        EXPECT_LT(std::abs(e.stiffness(0, 0) - 1.5), 3.0 * e.std_stiffness[0])
            << "scale " << scale << ": k " << e.stiffness(0, 0) << " ± " << e.std_stiffness[0] << " for 1.5";
        EXPECT_LT(std::abs(e.mass - 0.9), 3.0 * e.std_mass) << "scale " << scale << ": m " << e.mass << " ± " << e.std_mass;
      } catch (const SpringIdentificationError& err) {
        ++refused;
        std::printf("[ beyond ] scale %.0f, half %d, swing %.3f rad refused: %s\n", scale, second ? 2 : 1, true_swing,
                    err.what());
        EXPECT_NE(std::string(err.what()).find("does not follow the log"), std::string::npos) << err.what();
      }
    }
  }
  std::printf("[ beyond ] %d of %d halves refused\n", refused, halves);
}

}  // namespace
}  // namespace heft
