// Seed formulas A.19 and A.20 (appendix A.3.5, the planar spring-damper estimation), corrected, checked
// against a simulation of the full nonlinear planar model.
//
// Derivation (heft's conventions: the wrench is what the sensor exerts on the payload; z up, gravity
// (0, 0, −g) in the world). Seed A.3.5 set-up: the sensor (and the tool, rigid on it) only translates,
// along y, OA = α·sin(ωt)·y, so a_y = −α·ω²·sin ωt, a_z = 0, no rotation (ω = α_ang = 0, hence the
// pivot's specific force is the sensor's, s = (0, a_y, g), wherever the pivot is). The item (mass m₂,
// COM at distance c below the pivot at rest, inertia I about the pivot's x axis) swings by θ about x:
//   c₂(θ) = R_x(θ)·(0, 0, −c) = (0, c·sin θ, −c·cos θ)
//   c̈₂ = (0, c·(θ̈·cos θ − θ̇²·sin θ), c·(θ̈·sin θ + θ̇²·cos θ))
// Swing (Euler about the pivot, x component of I·θ̈ + m₂·c₂×s = −k·θ − λ·θ̇; (c₂×s)_x = c·(g·sin θ + a_y·cos θ)):
//   I·θ̈ + λ·θ̇ + k·θ + m₂·c·(g·sin θ + a_y·cos θ) = 0                                      (exact)
// Force of the sensor on tool + item: f = m₁·s + m₂·(s + c̈₂):
//   f_y = (m₁+m₂)·a_y + m₂·c·(θ̈·cos θ − θ̇²·sin θ)                                          (exact)
//   f_z = (m₁+m₂)·g + m₂·c·(θ̈·sin θ + θ̇²·cos θ) = (m₁+m₂)·g + m₂·d²(−c·cos θ)/dt²          (exact)
// Every term of second order in θm (θm ∝ α, so a_y counts as first order):
// - θ: the swing equation is odd in (θ, a_y) jointly (sin θ and a_y·cos θ), so θ holds only odd
//   harmonics: θ = θm·sin(ωt + φ) + O(θm³) at 3ω and ω, with θm, φ of the corrected A.17/A.18.
// - f_z − (m₁+m₂)·g = m₂·c·(θ̇²·cos θ + θ̈·sin θ) = m₂·c·(θ̇² + θ·θ̈) + O(θm⁴): the centripetal
//   m₂·c·θ̇² = m₂·c·θm²·ω²·cos²ψ and the θ·θ̈ term −m₂·c·θm²·ω²·sin²ψ (ψ = ωt + φ) add to
//   m₂·c·θm²·ω²·cos 2ψ — the corrected A.19, a 2ω line of zero mean. Gravity's cos θ enters f_z only
//   through c₂'s height (−c·cos θ, whose second derivative this is): the item's weight m₂·g is
//   constant. The sensor's own motion adds no 2ω term to f_z here: s_z = g is constant (no a_z, no
//   tilt, no rotation so no centripetal ω×(ω×p)), and a_y enters f_y only. Cross terms of the O(θm³)
//   part of θ with the fundamental are O(θm⁴). So, for the seed's translation along y, the corrected
//   A.19 is the WHOLE 2ω content (and the whole non-constant content) of f_z to second order; the
//   relative error of its amplitude is O(θm²) — from −c·cos θ's θ⁴/24 term alone the line is
//   m₂·c·θm²·ω²·(1 − θm²/12), plus the 3ω part of θ beating with the fundamental.
//   NOT the whole 2ω content when the sensor also tilts (rotation β = βm·sin ωt about x, not the
//   seed's set-up, derived here and not simulated): f_z in S then carries gravity's projection
//   −(m₁+m₂)·g·(1 − cos β) ≈ −(m₁+m₂)·g·β²/2 and centripetal terms −(m₁·z₁ + m₂·z₂)·β̇² (z₁, z₂ the
//   COM heights in S), both second order with 2ω lines, which A.19 does not contain.
// - Exactly (every order), f_z − (m₁+m₂)·g = m₂·d²z_G/dt² with z_G = −c·cos θ periodic in the
//   steady state, so its mean over whole periods is ZERO: the seed's constant m₂·c·θm²·ω² is not
//   there at any order.
// - f_y − (m₁+m₂)·a_y = m₂·c·θ̈ + O(θm³) = −m₂·c·θm·ω²·sin ψ + O(θm³) (the seed's A.19 prints +,
//   following its c₂ = (0, −θc, c); with c₂,init = (0, 0, −c) it is −).
// A.20 corrected (the inversion): θm = √(Z₂/(m₂·c))/ω with Z₂ the amplitude of f_z's 2ω line
// (the seed writes f_x, which is zero here), φ from f_y's ω line: f_y − (m₁+m₂)·a_y =
// −m₂·c·ω²·θm·sin(ωt + φ) (the seed writes (m₁ − m₂)). Then with A.17/A.18:
// ω0² − ω² + i·ω·ω0/Q = B/(θm·e^{iφ}), B = m₂·c·ω²·α/I, so k = I·ω0² − m₂·c·g and λ = I·ω0/Q.
//
// The oracle is a direct RK4 of the exact planar equations above (independent of heft's 3-D model
// under test elsewhere); a first test checks that heft's nonlinear 3-D model (validated against
// MuJoCo's ball joint in tests/oracle/mujoco_compliant_test.cpp) gives the same θ, f_y and f_z, so
// the planar derivation itself is checked.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <vector>

#include <Eigen/Dense>

#include "heft/compliant/spring_model.hpp"
#include "heft/sim/compliant_payload.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using test::kG;

/// The planar two-body system of seed A.3.5 (tool m₁, item m₂ hanging c below the pivot).
struct Planar {
  double m1 = 0.6;
  double m2 = 0.9;
  double c = 0.12;
  double I = 0.9 / 12.0 * (0.09 * 0.09 + 0.14 * 0.14) + 0.9 * 0.12 * 0.12;  // box 5×9×14 cm about the pivot x
  double k = 1.5;
  double lambda = 0.02;
  double Omega0() const { return std::sqrt((k + m2 * c * kG) / I); }
  double Q() const { return Omega0() * I / lambda; }
};

/// The same system as heft's CompliantPayload (pivot off the sensor origin, tool COM offset: neither
/// matters for a translating sensor).
CompliantPayload AsCompliant(const Planar& s) {
  CompliantPayload p;
  p.tool.mass = s.m1;
  p.tool.p_SoCm_S = Vec3(0.01, -0.005, 0.04);
  p.tool.I_Cm_S = Vec3(1e-3, 1.2e-3, 0.8e-3).asDiagonal();
  p.pivot_S = Vec3(0.005, 0.01, 0.08);
  p.mass = s.m2;
  p.com_A = Vec3(0.0, 0.0, -s.c);
  p.inertia_com = (s.m2 / 12.0) * Vec3(0.09 * 0.09 + 0.14 * 0.14, 0.05 * 0.05 + 0.14 * 0.14, 0.05 * 0.05 + 0.09 * 0.09)
                                      .asDiagonal()
                                      .toDenseMatrix();
  p.stiffness = s.k * Mat3::Identity();
  p.damping = s.lambda * Mat3::Identity();
  return p;
}

struct PlanarSample {
  double theta, dtheta, ddtheta, fy, fz;
};

double Ay(double amp, double w, double t) { return -amp * w * w * std::sin(w * t); }

/// θ̈, f_y, f_z of the exact planar equations (file comment).
PlanarSample Evaluate(const Planar& s, double theta, double dtheta, double ay) {
  PlanarSample o;
  o.theta = theta;
  o.dtheta = dtheta;
  o.ddtheta = -(s.lambda * dtheta + s.k * theta + s.m2 * s.c * (kG * std::sin(theta) + ay * std::cos(theta))) / s.I;
  o.fy = (s.m1 + s.m2) * ay + s.m2 * s.c * (o.ddtheta * std::cos(theta) - dtheta * dtheta * std::sin(theta));
  o.fz = (s.m1 + s.m2) * kG + s.m2 * s.c * (o.ddtheta * std::sin(theta) + dtheta * dtheta * std::cos(theta));
  return o;
}

/// The linear steady state of corrected A.17/A.18: θ = θm·sin(ωt + φ) (θm > 0).
struct LinearSwing {
  double theta_m, phi, B;
};
LinearSwing LinearSteadyState(const Planar& s, double amp, double w) {
  const double w0 = s.Omega0();
  const double B = s.m2 * s.c * w * w * amp / s.I;  // corrected A.17: +
  const std::complex<double> Theta = B / std::complex<double>(w0 * w0 - w * w, w * w0 / s.Q());
  return {std::abs(Theta), std::arg(Theta), B};
}

/// A run of the planar model under OA = amp·sin(ωt)·y: settled for `settle` periods (started from the
/// linear steady state, so only the nonlinear part of the transient is left to decay), then
/// `periods` whole periods at `per_period` RK4 steps per period.
struct PlanarRun {
  std::vector<double> t, theta, fy, fz, ay;
};
PlanarRun SimulatePlanar(const Planar& s, double amp, double w, int settle, int periods, int per_period) {
  const LinearSwing lin = LinearSteadyState(s, amp, w);
  const double T = 2.0 * M_PI / w, h = T / per_period;
  double th = lin.theta_m * std::sin(lin.phi), dth = lin.theta_m * w * std::cos(lin.phi);
  auto acc = [&](double t, double x, double v) { return Evaluate(s, x, v, Ay(amp, w, t)).ddtheta; };
  PlanarRun r;
  const long total = static_cast<long>(settle + periods) * per_period;
  for (long i = 0; i < total; ++i) {
    const double t = i * h;
    if (i >= static_cast<long>(settle) * per_period) {
      const double ay = Ay(amp, w, t);
      const PlanarSample o = Evaluate(s, th, dth, ay);
      r.t.push_back(t);
      r.theta.push_back(th);
      r.fy.push_back(o.fy);
      r.fz.push_back(o.fz);
      r.ay.push_back(ay);
    }
    const double k1x = dth, k1v = acc(t, th, dth);
    const double k2x = dth + 0.5 * h * k1v, k2v = acc(t + 0.5 * h, th + 0.5 * h * k1x, dth + 0.5 * h * k1v);
    const double k3x = dth + 0.5 * h * k2v, k3v = acc(t + 0.5 * h, th + 0.5 * h * k2x, dth + 0.5 * h * k2v);
    const double k4x = dth + h * k3v, k4v = acc(t + h, th + h * k3x, dth + h * k3v);
    th += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    dth += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  return r;
}

/// Least-squares fit of x(t) ≈ mean + Σ_{n=1..N} (a_n·cos nωt + b_n·sin nωt) over the samples.
struct Harmonics {
  double mean = 0.0;
  std::vector<double> a, b;  ///< a[n], b[n], n = 1..N (index 0 unused)
  /// The n-th line as R·sin(nωt + ϕ): returns R, sets ϕ.
  double SinAmplitude(int n, double* phase) const {
    *phase = std::atan2(a[n], b[n]);
    return std::hypot(a[n], b[n]);
  }
  /// The n-th line as R·cos(nωt + χ): returns R, sets χ.
  double CosAmplitude(int n, double* phase) const {
    *phase = std::atan2(-b[n], a[n]);
    return std::hypot(a[n], b[n]);
  }
};
Harmonics FitHarmonics(const std::vector<double>& t, const std::vector<double>& x, double w, int N) {
  const Eigen::Index rows = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd A(rows, 1 + 2 * N);
  Eigen::VectorXd y(rows);
  for (Eigen::Index i = 0; i < rows; ++i) {
    A(i, 0) = 1.0;
    for (int n = 1; n <= N; ++n) {
      A(i, 2 * n - 1) = std::cos(n * w * t[i]);
      A(i, 2 * n) = std::sin(n * w * t[i]);
    }
    y(i) = x[i];
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(y);
  Harmonics h;
  h.mean = c(0);
  h.a.assign(N + 1, 0.0);
  h.b.assign(N + 1, 0.0);
  for (int n = 1; n <= N; ++n) {
    h.a[n] = c(2 * n - 1);
    h.b[n] = c(2 * n);
  }
  return h;
}

double WrapPi(double x) { return std::remainder(x, 2.0 * M_PI); }

/// Sensor amplitude α that gives a linear swing amplitude θm at ω (corrected A.17/A.18).
double AmplitudeFor(const Planar& s, double theta_m, double w) {
  return theta_m / LinearSteadyState(s, 1.0, w).theta_m;
}

TEST(SpringA19, PlanarEquationsAgreeWithHeftsNonlinearModel) {
  // The planar f_y, f_z and swing used as the oracle below are heft's 3-D nonlinear model (MuJoCo-
  // validated) restricted to the seed's set-up: same RK4 step, same motion, different state
  // (angle against quaternion), so they agree to the integrators' O(h⁴).
  const Planar s;
  const CompliantPayload p = AsCompliant(s);
  const double w = 0.9 * s.Omega0(), amp = AmplitudeFor(s, 0.3, w), T = 2 * M_PI / w;
  const int per_period = 400;
  const double h = T / per_period;
  const PlanarRun r = SimulatePlanar(s, amp, w, 0, 10, per_period);
  const LinearSwing lin = LinearSteadyState(s, amp, w);
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(Vec3(lin.theta_m * std::sin(lin.phi), 0, 0));
  x.w_SI_I = Vec3(lin.theta_m * w * std::cos(lin.phi), 0, 0);
  auto motion = [&](double t) { return SensorMotion{Vec3(0.0, Ay(amp, w, t), kG), Vec3::Zero(), Vec3::Zero()}; };
  double max_dtheta = 0, max_dfy = 0, max_dfz = 0, max_swing = 0, max_fz_dyn = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const double t = i * h;
    const Vec6 F = EvaluateCompliant(p, x, motion(t)).F_S;
    const Vec3 th = RotationVector(x.q_SI);
    max_dtheta = std::max(max_dtheta, std::abs(th.x() - r.theta[i]));
    max_dfy = std::max(max_dfy, std::abs(F(1) - r.fy[i]));
    max_dfz = std::max(max_dfz, std::abs(F(2) - r.fz[i]));
    max_swing = std::max(max_swing, std::abs(r.theta[i]));
    max_fz_dyn = std::max(max_fz_dyn, std::abs(r.fz[i] - (s.m1 + s.m2) * kG));
    EXPECT_LT(std::abs(th.y()) + std::abs(th.z()) + std::abs(F(0)), 1e-9);  // stays planar
    x = StepCompliantItemRk4(p, x, motion(t), motion(t + 0.5 * h), motion(t + h), h);
  }
  std::printf("[ A.19 planar vs heft 3-D ] swing up to %.3f rad, f_z line up to %.4f N: |Δθ| %.2g rad, "
              "|Δf_y| %.2g N, |Δf_z| %.2g N\n", max_swing, max_fz_dyn, max_dtheta, max_dfy, max_dfz);
  EXPECT_GT(max_swing, 0.25);
  EXPECT_LT(max_dtheta, 1e-8);
  EXPECT_LT(max_dfy, 1e-7);
  EXPECT_LT(max_dfz, 1e-6 * max_fz_dyn);
}

struct A19Result {
  double theta_m = 0, line = 0, rel_amplitude_error = 0, phase_error = 0, mean_over_seed_constant = 0,
         odd_lines = 0, rel_vs_linear_theory = 0;
};

A19Result MeasureA19(const Planar& s, double theta_target, double w) {
  const double amp = AmplitudeFor(s, theta_target, w);
  const PlanarRun r = SimulatePlanar(s, amp, w, 40, 20, 256);
  const Harmonics th = FitHarmonics(r.t, r.theta, w, 6);
  std::vector<double> dfz(r.fz.size());
  for (std::size_t i = 0; i < r.fz.size(); ++i) dfz[i] = r.fz[i] - (s.m1 + s.m2) * kG;
  const Harmonics fz = FitHarmonics(r.t, dfz, w, 6);
  A19Result o;
  double phi = 0, chi = 0;
  o.theta_m = th.SinAmplitude(1, &phi);  // θ's fundamental: θm·sin(ωt + φ)
  const double Z2 = fz.CosAmplitude(2, &chi);
  const double predicted = s.m2 * s.c * o.theta_m * o.theta_m * w * w;  // corrected A.19
  o.line = Z2;
  o.rel_amplitude_error = Z2 / predicted - 1.0;
  o.phase_error = WrapPi(chi - 2.0 * phi);
  o.mean_over_seed_constant = fz.mean / predicted;  // the seed's A.19: = 1
  o.odd_lines = std::hypot(fz.a[1], fz.b[1]) + std::hypot(fz.a[3], fz.b[3]);  // odd lines of f_z
  const LinearSwing lin = LinearSteadyState(s, amp, w);
  o.rel_vs_linear_theory = Z2 / (s.m2 * s.c * lin.theta_m * lin.theta_m * w * w) - 1.0;
  std::printf("[ A.19 ω = %.2f·ω0 ] θm %.4f rad: 2ω line %.5f N vs m₂cθm²ω² %.5f N (rel. error %+.3e = %+.4f·θm²), "
              "phase error %+.2e rad, mean %.2e N (%.1e of the seed's constant), odd lines %.1e N, "
              "vs θm of A.18: %+.3e\n",
              w / s.Omega0(), o.theta_m, Z2, predicted, o.rel_amplitude_error,
              o.rel_amplitude_error / (o.theta_m * o.theta_m), o.phase_error, fz.mean, o.mean_over_seed_constant,
              o.odd_lines, o.rel_vs_linear_theory);
  return o;
}

TEST(SpringA19, FzCarriesTheCorrected2OmegaLineOfZeroMeanNotTheSeedsConstant) {
  const Planar s;
  for (const double ratio : {0.8, 1.0}) {  // below and at the resonance (Q ≈ 9.8)
    const double w = ratio * s.Omega0();
    std::vector<A19Result> runs;
    const double targets[] = {0.2, 0.1, 0.05, 0.025};
    for (double th : targets) runs.push_back(MeasureA19(s, th, w));
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const A19Result& o = runs[i];
      EXPECT_NEAR(o.theta_m / targets[i], 1.0, 0.05) << i;  // the swing is what the linear theory says
      // The seed's constant m₂·c·θm²·ω² would make this 1; the exact mean is 0 (d²z_G/dt²).
      EXPECT_LT(std::abs(o.mean_over_seed_constant), 1e-6) << i;
      // f_z has no odd lines (even in θ, and the sensor's own motion adds nothing to f_z); what is
      // left is the last of the transient.
      EXPECT_LT(o.odd_lines, 1e-6 * o.line) << i;
      // Second-order model: relative amplitude error and phase error O(θm²). The leading term of the
      // amplitude's is −θm²/12 (−c·cos θ's quartic term), plus the 3ω part of θ beating with the
      // fundamental: a quarter of θm² bounds both with room.
      EXPECT_LT(std::abs(o.rel_amplitude_error), 0.25 * o.theta_m * o.theta_m) << i;
      EXPECT_LT(std::abs(o.phase_error), 0.25 * o.theta_m * o.theta_m) << i;
      // With θm of the corrected A.18 instead of the simulated swing's: also O(θm²), larger, since the
      // linear θm misses the softening of sin θ and the a_y·θ²/2 drive (measured −0.35·θm² at ω0,
      // −0.52·θm² at 0.8·ω0).
      EXPECT_LT(std::abs(o.rel_vs_linear_theory), 1.0 * o.theta_m * o.theta_m) << i;
    }
    for (std::size_t i = 1; i < runs.size(); ++i) {
      // Halving θm quarters the relative error (∝ θm²), not halves it (a first-order error).
      const double r = runs[i - 1].rel_amplitude_error / runs[i].rel_amplitude_error;
      EXPECT_GT(r, 3.6) << i;
      EXPECT_LT(r, 4.4) << i;
      const double rp = runs[i - 1].phase_error / runs[i].phase_error;
      EXPECT_GT(rp, 3.6) << i;
      EXPECT_LT(rp, 4.4) << i;
    }
  }
}


struct A20Result {
  double theta_m = 0;           ///< the simulated swing's fundamental
  double rel_theta_m = 0;       ///< corrected A.20's θm from f_z's 2ω line, relative error
  double phase_error = 0;       ///< corrected A.20's φ from f_y's ω line (m₁ + m₂), rad
  double rel_k = 0, rel_lambda = 0;  ///< k, λ from θm, φ through A.17/A.18, relative errors
  double seed_theta_m = 0;      ///< the seed's A.20 as printed: √(f_x + (m₁+m₂)g)/(ω√(m₂c)), f_x = 0
  double seed_mean_theta_m = 0; ///< the seed's A.20 read with f_z's mean beyond (m₁+m₂)g (its A.19 constant)
  double seed_phase_error = 0;  ///< φ with the seed's (m₁ − m₂), rad
};

A20Result MeasureA20(const Planar& s, double theta_target, double w) {
  const double amp = AmplitudeFor(s, theta_target, w);
  const PlanarRun r = SimulatePlanar(s, amp, w, 40, 20, 256);
  const double M = s.m1 + s.m2;
  std::vector<double> dfz(r.fz.size()), dfy(r.fy.size()), dfy_seed(r.fy.size());
  for (std::size_t i = 0; i < r.fz.size(); ++i) {
    dfz[i] = r.fz[i] - M * kG;
    dfy[i] = r.fy[i] - M * r.ay[i];
    dfy_seed[i] = r.fy[i] - (s.m1 - s.m2) * r.ay[i];
  }
  const Harmonics th = FitHarmonics(r.t, r.theta, w, 6), fz = FitHarmonics(r.t, dfz, w, 6),
                  fy = FitHarmonics(r.t, dfy, w, 6), fy_seed = FitHarmonics(r.t, dfy_seed, w, 6);
  A20Result o;
  double phi = 0, chi = 0, vy = 0, vy_seed = 0;
  o.theta_m = th.SinAmplitude(1, &phi);
  const double Z2 = fz.CosAmplitude(2, &chi);
  // Corrected A.20: θm from the 2ω line of f_z, φ from the ω line of f_y − (m₁+m₂)·a_y = −m₂cω²θm·sin(ωt + φ).
  const double theta_m = std::sqrt(Z2 / (s.m2 * s.c)) / w;
  fy.SinAmplitude(1, &vy);
  const double phi_est = WrapPi(vy - M_PI);
  o.rel_theta_m = theta_m / o.theta_m - 1.0;
  o.phase_error = WrapPi(phi_est - phi);
  fy_seed.SinAmplitude(1, &vy_seed);
  o.seed_phase_error = WrapPi(vy_seed - M_PI - phi);
  o.seed_theta_m = std::sqrt(0.0 + M * kG) / (w * std::sqrt(s.m2 * s.c));
  o.seed_mean_theta_m = std::sqrt(std::abs(fz.mean) / (s.m2 * s.c)) / w;
  // A.17/A.18 (corrected) inverted: ω0² − ω² + iωω0/Q = B/(θm·e^{iφ}), B = m₂cω²α/I.
  const double B = s.m2 * s.c * w * w * amp / s.I;
  const std::complex<double> D = B / std::polar(theta_m, phi_est);
  const double w0sq = D.real() + w * w;
  const double k = s.I * w0sq - s.m2 * s.c * kG;
  const double lambda = s.I * D.imag() / w;  // I·ω0/Q = I·(ωω0/Q)/ω
  o.rel_k = k / s.k - 1.0;
  o.rel_lambda = lambda / s.lambda - 1.0;
  std::printf("[ A.20 ω = %.2f·ω0 ] θm %.4f rad: from f_z's 2ω line %.4f (%+.2e), φ error %+.2e rad; k %.5f (%+.2e), "
              "λ %.6f (%+.2e); seed as printed θm %.3f, with f_z's mean %.1e, φ with (m₁ − m₂) off by %+.3f rad\n",
              w / s.Omega0(), o.theta_m, theta_m, o.rel_theta_m, o.phase_error, k, o.rel_k, lambda, o.rel_lambda,
              o.seed_theta_m, o.seed_mean_theta_m, o.seed_phase_error);
  return o;
}

TEST(SpringA20, CorrectedInversionRecoversSwingAndSpringFromTheForceLines) {
  const Planar s;
  for (const double ratio : {0.8, 1.0}) {
    const double w = ratio * s.Omega0();
    std::vector<A20Result> runs;
    for (double th : {0.2, 0.1, 0.05, 0.025}) runs.push_back(MeasureA20(s, th, w));
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const A20Result& o = runs[i];
      const double th2 = o.theta_m * o.theta_m;
      // θm = √(Z₂/(m₂c))/ω: half A.19's relative error (−θm²/24 and the 3ω beat).
      EXPECT_LT(std::abs(o.rel_theta_m), 0.15 * th2) << i;
      // The ω line of f_y is first order with a third-order correction: φ to O(θm²).
      EXPECT_LT(std::abs(o.phase_error), 0.25 * th2) << i;
      // k and λ through A.17/A.18 see the swing's amplitude-dependent (effective) stiffness and drive:
      // sin θ ≈ θ − θ³/6 alone softens k by m₂cg·θm²/8 (0.088·θm² of k here; measured −0.090·θm² at
      // ω0). Half of θm² bounds it with room; a first-order error would not fit under it at 0.025 rad.
      EXPECT_LT(std::abs(o.rel_k), 0.5 * th2) << i;
      EXPECT_LT(std::abs(o.rel_lambda), 0.5 * th2) << i;
      // The seed's A.20 as printed does not depend on the swing at all (f_x = 0): wrong by far.
      EXPECT_GT(o.seed_theta_m / o.theta_m, 2.0) << i;
      // Read with f_z's mean (the seed's A.19 constant), it finds no swing: the mean is 0.
      EXPECT_LT(o.seed_mean_theta_m, 1e-3 * o.theta_m) << i;
      // (m₁ − m₂) leaves 2·m₂·a_y in the "swing" line: a phase error of first order that does not
      // shrink with the amplitude.
      EXPECT_GT(std::abs(o.seed_phase_error), 0.1) << i;
    }
    for (std::size_t i = 1; i < runs.size(); ++i) {
      const double r = runs[i - 1].rel_theta_m / runs[i].rel_theta_m;
      EXPECT_GT(r, 3.6) << i;
      EXPECT_LT(r, 4.4) << i;
      const double rk = runs[i - 1].rel_k / runs[i].rel_k, rl = runs[i - 1].rel_lambda / runs[i].rel_lambda;
      EXPECT_GT(rk, 3.6) << i;
      EXPECT_LT(rk, 4.4) << i;
      EXPECT_GT(rl, 3.6) << i;
      EXPECT_LT(rl, 4.4) << i;
    }
  }
}

}  // namespace
}  // namespace heft
