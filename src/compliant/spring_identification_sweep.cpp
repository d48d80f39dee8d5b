// IdentifySpringSweep (heft/compliant/spring_identification.hpp): the stepped-sine method.
#include "heft/compliant/spring_identification.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include "heft/compliant/spring_model.hpp"
#include "heft/spatial/so3.hpp"
#include "spring_identification_detail.hpp"
#include "spring_identification_sweep_fit.hpp"

namespace heft {

using namespace spring_detail;  // the helpers the spring methods share (spring_identification_detail.hpp)

// ---------------------------------------------------------------------------------------------
// The stepped-sine (sweep) method.

SpringEstimate IdentifySpringSweep(const std::vector<SpringSample>& samples, const SpringOptions& options) {
  CheckSamples(samples, options);
  const std::size_t N = samples.size();
  const Eigen::MatrixXd Y = PivotChannels(samples, 0, N, options);
  Eigen::VectorXd t(static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i) t[static_cast<Eigen::Index>(i)] = samples[i].t;
  const double rate = static_cast<double>(N - 1) / (t[t.size() - 1] - t[0]);

  const Vec3 s_bar = Y.leftCols(3).colwise().mean().transpose();
  const Vec3 f_bar = Y.middleCols(6, 3).colwise().mean().transpose();
  const double g = s_bar.norm();
  if (!(g > 0.5)) {
    throw SpringIdentificationError("sweep method: the mean specific force is " + Num(g) + " m/s²; the item must hang under gravity");
  }
  const Vec3 e_h = -s_bar / g;
  const double m = f_bar.dot(s_bar) / (g * g);
  // Noise of the item force from second differences, hence the mean's deviation.
  double var_f = 0.0;
  for (Eigen::Index i = 1; i + 1 < Y.rows(); ++i) {
    const Vec3 d = Y.block<1, 3>(i + 1, 6).transpose() - 2.0 * Y.block<1, 3>(i, 6).transpose() + Y.block<1, 3>(i - 1, 6).transpose();
    var_f += d.dot(s_bar / g) * d.dot(s_bar / g);
  }
  var_f /= 6.0 * static_cast<double>(N - 2);
  const double std_m = std::sqrt(var_f / static_cast<double>(N)) / g;
  if (!(m > 10.0 * std_m) || !(m > 0.0)) {
    throw SpringIdentificationError("sweep method: the item's mass is not determined (mean force beyond the tool's gives " +
                                    Num(m) + " ± " + Num(std_m) + " kg); check the tool file and the wrench sign");
  }

  // Excitation direction u (the principal direction of the pivot's specific force across e_h).
  const Mat3 Pperp = Mat3::Identity() - e_h * e_h.transpose();
  const Eigen::MatrixXd Xc = (Y.leftCols(3).rowwise() - s_bar.transpose()) * Pperp;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(Xc.transpose() * Xc);
  const Vec3 u = eig.eigenvectors().col(2);
  const Vec3 n = e_h.cross(u).normalized();
  // x(t) = u·(s_A − s̄), smoothed by a centred moving average of 25 ms for the zero crossings (its
  // attenuation does not move a crossing).
  const Eigen::VectorXd x_raw = Xc * u;
  double d2 = 0.0;
  for (Eigen::Index i = 1; i + 1 < x_raw.size(); ++i) d2 += std::pow(x_raw[i + 1] - 2 * x_raw[i] + x_raw[i - 1], 2);
  const double sigma_x = std::sqrt(d2 / (6.0 * static_cast<double>(N - 2)));
  const Eigen::Index half = std::max<Eigen::Index>(1, static_cast<Eigen::Index>(0.0125 * rate));
  Eigen::VectorXd x(x_raw.size());
  {
    double acc = 0.0;
    Eigen::Index lo = 0, hi = -1;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const Eigen::Index a = std::max<Eigen::Index>(0, i - half), b = std::min<Eigen::Index>(x.size() - 1, i + half);
      while (hi < b) acc += x_raw[++hi];
      while (lo < a) acc -= x_raw[lo++];
      x[i] = acc / static_cast<double>(hi - lo + 1);
    }
  }
  const double rms_x = std::sqrt(x.squaredNorm() / static_cast<double>(N));
  const double sigma_smooth = sigma_x / std::sqrt(static_cast<double>(2 * half + 1));
  const double H = std::max(4.0 * sigma_smooth, 0.05 * rms_x);
  if (!(rms_x > 6.0 * sigma_smooth) || !(rms_x > 1e-6 * g)) {
    throw SpringIdentificationError("sweep method: no sinusoidal excitation of the pivot found (rms " + Num(rms_x) +
                                    " m/s² against a noise of " + Num(sigma_smooth) + " m/s² after smoothing)");
  }
  // Upward zero crossings with hysteresis ±H.
  std::vector<double> crossings;
  bool armed = false;
  for (Eigen::Index i = 1; i < x.size(); ++i) {
    if (x[i] < -H) armed = true;
    if (armed && x[i] > H) {
      Eigen::Index j = i;
      while (j > 0 && x[j - 1] > 0.0) --j;
      if (j > 0) crossings.push_back(t[j - 1] + (t[j] - t[j - 1]) * (-x[j - 1]) / (x[j] - x[j - 1]));
      armed = false;
    }
  }
  // Steps: runs of periods whose running median (5 periods ahead; single periods jitter by about a
  // percent with the accelerometer's noise) stays within 1.5 % of the run's mean; neighbouring runs
  // within 1 % of each other merged; runs of fewer than 10 periods dropped.
  struct Run {
    double t0, t1;
    int periods;
  };
  std::vector<Run> runs;
  {
    std::vector<double> P;
    for (std::size_t k = 0; k + 1 < crossings.size(); ++k) P.push_back(crossings[k + 1] - crossings[k]);
    std::vector<double> med(P.size());
    for (std::size_t k = 0; k < P.size(); ++k) {
      const std::size_t len = std::min<std::size_t>(5, P.size()), lo = std::min(k, P.size() - len);
      std::vector<double> w(P.begin() + static_cast<std::ptrdiff_t>(lo), P.begin() + static_cast<std::ptrdiff_t>(lo + len));
      std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2), w.end());
      med[k] = w[w.size() / 2];
    }
    std::vector<Run> raw;
    std::size_t start = 0;
    double sum = 0.0;
    int count = 0;
    for (std::size_t k = 0; k < P.size(); ++k) {
      if (count >= 3 && std::abs(med[k] - sum / count) > 0.015 * sum / count) {
        raw.push_back({crossings[start], crossings[k], count});
        start = k;
        sum = 0.0;
        count = 0;
      }
      sum += P[k];
      ++count;
    }
    if (count > 0) raw.push_back({crossings[start], crossings[start + static_cast<std::size_t>(count)], count});
    for (const Run& r : raw) {
      if (!runs.empty()) {
        Run& last = runs.back();
        const double p_last = (last.t1 - last.t0) / last.periods, p_this = (r.t1 - r.t0) / r.periods;
        if (std::abs(p_this - p_last) < 0.01 * p_last && std::abs(last.t1 - r.t0) < 1e-9) {
          last.t1 = r.t1;
          last.periods += r.periods;
          continue;
        }
      }
      runs.push_back(r);
    }
    runs.erase(std::remove_if(runs.begin(), runs.end(), [](const Run& r) { return r.periods < 10; }), runs.end());
  }

  SweepProblem pr;
  pr.m = m;
  pr.s_bar = s_bar;
  pr.diagonal = options.diagonal;
  int rejected = 0;
  const double w_max = kTwoPi * std::min(options.max_frequency_hz, 0.45 * rate);
  std::size_t used = 0;
  struct Window {
    Eigen::Index i0, i1;
    double w;
  };
  std::vector<Window> windows;
  for (const Run& run : runs) {
    const double settle = options.settle_s >= 0.0 ? options.settle_s : 0.5 * (run.t1 - run.t0);
    const double ta = run.t0 + settle;
    const double w_est = kTwoPi * run.periods / (run.t1 - run.t0);
    if (w_est > w_max || (run.t1 - ta) * w_est < kTwoPi * 8.0) {
      ++rejected;
      continue;
    }
    Eigen::Index i0 = 0, i1 = 0;
    while (i0 < t.size() && t[i0] < ta) ++i0;
    i1 = i0;
    while (i1 < t.size() && t[i1] <= run.t1) ++i1;
    const Eigen::VectorXd tw = t.segment(i0, i1 - i0);
    // The step's frequency: the least-squares sinusoid fit of the pivot's specific force near w_est
    // (the energy captured by [1, cos ωt, sin ωt], maximised by golden section). Unlike the
    // periodogram's peak it is not pulled by the negative-frequency image over a few periods (that
    // bias was 0.12 % over 12 periods, enough to move ω0 by as much).
    const Eigen::MatrixXd Yx = Y.block(i0, 0, i1 - i0, 3);
    const auto energy = [&](double w) {
      Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
      Eigen::Matrix3d By = Eigen::Matrix3d::Zero();
      for (Eigen::Index i = 0; i < tw.size(); ++i) {
        const Vec3 b(1.0, std::cos(w * tw[i]), std::sin(w * tw[i]));
        N += b * b.transpose();
        By += b * Yx.row(i);
      }
      return (By.transpose() * N.ldlt().solve(By)).trace();
    };
    double a = 0.97 * w_est, b = 1.03 * w_est;
    const double gr = 0.6180339887498949;
    double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
    double f1 = energy(x1), f2 = energy(x2);
    for (int it = 0; it < 40; ++it) {
      if (f1 > f2) {
        b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a); f1 = energy(x1);
      } else {
        a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a); f2 = energy(x2);
      }
    }
    windows.push_back({i0, i1, 0.5 * (a + b)});
    used += static_cast<std::size_t>(i1 - i0);
  }
  // Complex amplitudes of one window: least squares on [1, cos ωt, sin ωt] and, once the swing mode
  // is known (σ = ω0/2Q, ω_d = ω0·√(1 − 1/4Q²)), the decaying transient of the step
  // e^{−σ(t−t_a)}·[cos ω_d(t−t_a), sin ω_d(t−t_a)] as two more columns, so that what is left of the
  // step's transient after settling does not bias the steady-state amplitudes.
  const auto amplitudes = [&](const Window& wd, double sigma, double w_d) {
    const Eigen::Index len = wd.i1 - wd.i0;
    const bool transient = sigma > 0.0 && w_d > 0.0;
    const int cols = transient ? 5 : 3;
    Eigen::MatrixXd B(len, cols);
    const double ta = t[wd.i0];
    for (Eigen::Index i = 0; i < len; ++i) {
      const double ti = t[wd.i0 + i];
      B(i, 0) = 1.0;
      B(i, 1) = std::cos(wd.w * ti);
      B(i, 2) = std::sin(wd.w * ti);
      if (transient) {
        const double e = std::exp(-sigma * (ti - ta));
        B(i, 3) = e * std::cos(w_d * (ti - ta));
        B(i, 4) = e * std::sin(w_d * (ti - ta));
      }
    }
    const Eigen::MatrixXd Ninv = (B.transpose() * B).inverse();
    const Eigen::MatrixXd Yw = Y.middleRows(wd.i0, len);
    const Eigen::MatrixXd coef = Ninv * (B.transpose() * Yw);
    const Eigen::MatrixXd res = Yw - B * coef;
    SweepStep st;
    st.w = wd.w;
    for (int c = 0; c < 12; ++c) {
      st.amp[c] = Cplx(coef(1, c), -coef(2, c));
      const double s2 = res.col(c).squaredNorm() / static_cast<double>(std::max<Eigen::Index>(len - cols, 1));
      st.sd[c] = std::sqrt(0.5 * s2 * (Ninv(1, 1) + Ninv(2, 2)));
    }
    // Floor: 1e-6 of the largest amplitude of the group (X, A, F, T), for logs without noise.
    for (int grp = 0; grp < 4; ++grp) {
      const double top = st.amp.segment<3>(3 * grp).cwiseAbs().maxCoeff();
      for (int c = 3 * grp; c < 3 * grp + 3; ++c) st.sd[c] = std::max({st.sd[c], 1e-6 * top, 1e-300});
    }
    return st;
  };
  for (const Window& wd : windows) pr.steps.push_back(amplitudes(wd, 0.0, 0.0));
  if (pr.steps.size() < 3) {
    throw SpringIdentificationError("sweep method: " + std::to_string(pr.steps.size()) + " usable steps of constant frequency (" +
                                    std::to_string(runs.size()) + " found, " + std::to_string(rejected) +
                                    " too short after settling); at least 3 are needed, each holding 10 periods or more, "
                                    "steps at least 2 % apart");
  }
  // No swing: torque about the pivot below 10σ on every step.
  {
    bool swings = false;
    for (const SweepStep& st : pr.steps) {
      const double Tn = std::abs(n.cast<Cplx>().dot(st.amp.segment<3>(9)));
      double v = 0.0;
      for (int c = 0; c < 3; ++c) v += n[c] * n[c] * st.sd[9 + c] * st.sd[9 + c];
      if (Tn > 10.0 * std::sqrt(v)) swings = true;
    }
    if (!swings) {
      throw SpringIdentificationError("sweep method: the item does not swing measurably at any step (torque about the pivot "
                                      "below 10 standard deviations): it behaves as a rigid payload here; identify it with "
                                      "'heft estimate', or excite near its resonance");
    }
  }

  // Starting point: the single-frequency solution at the step with the largest torque.
  const SweepStep* best = &pr.steps.front();
  for (const SweepStep& st : pr.steps) {
    if (std::abs(n.cast<Cplx>().dot(st.amp.segment<3>(9))) > std::abs(n.cast<Cplx>().dot(best->amp.segment<3>(9)))) best = &st;
  }
  const auto proj = [](const Vec3& d, const Eigen::Vector3cd& v) { return d.cast<Cplx>().dot(v); };
  SineInputs in{proj(u, best->amp.segment<3>(0)), proj(n, best->amp.segment<3>(3)), proj(u, best->amp.segment<3>(6)),
                proj(n, best->amp.segment<3>(9)), m, g, best->w};
  SineOutputs s0 = SolveSine(in);
  if (!(s0.c > 0.0) || !(s0.c < 5.0) || !(s0.I > 0.0) || !std::isfinite(s0.k) || !(s0.lambda > 0.0)) {
    s0.c = 0.1;
    s0.I = 1.1 * m * s0.c * s0.c;
    s0.k = std::max(s0.I * best->w * best->w - m * g * s0.c, 0.1 * s0.I * best->w * best->w);
    s0.lambda = s0.I * best->w / 10.0;
  }
  const int P = pr.size();
  Eigen::VectorXd p0(P), typical(P);
  p0.segment<3>(0) = s0.c * e_h;
  const Mat3 I_guess = s0.I * Pperp + 0.2 * s0.I * e_h * e_h.transpose();
  p0[3] = I_guess(0, 0); p0[4] = I_guess(0, 1); p0[5] = I_guess(0, 2); p0[6] = I_guess(1, 1); p0[7] = I_guess(1, 2); p0[8] = I_guess(2, 2);
  for (int j = 0; j < pr.nk(); ++j) {
    p0[9 + j] = s0.k;
    p0[9 + pr.nk() + j] = s0.lambda;
  }
  typical.segment<3>(0).setConstant(s0.c);
  typical.segment<6>(3).setConstant(s0.I);
  typical.segment(9, pr.nk()).setConstant(std::abs(s0.k) + m * g * s0.c);
  typical.segment(9 + pr.nk(), pr.nk()).setConstant(s0.lambda);
  Eigen::MatrixXd J;
  int iterations = 0;
  Eigen::VectorXd p = SweepLm(pr, p0, typical, 200, J, iterations);
  // Second pass: the steps' amplitudes again with the fitted swing mode's transient, and the fit again.
  {
    const Vec3 c0 = p.segment<3>(0);
    const double In = n.dot(SweepInertia(p) * n);
    const double w02 = n.dot((SpringMatrixFrom(p, 9, pr.diagonal) + m * Skew(s_bar) * Skew(c0)) * n) / In;
    const double Q = std::sqrt(std::max(w02, 0.0)) * In / n.dot(SpringMatrixFrom(p, 9 + pr.nk(), pr.diagonal) * n);
    if (w02 > 0.0 && std::isfinite(Q) && Q > 1.0) {
      const double w0 = std::sqrt(w02);
      for (std::size_t j = 0; j < windows.size(); ++j) pr.steps[j] = amplitudes(windows[j], 0.5 * w0 / Q, w0 * std::sqrt(1.0 - 0.25 / (Q * Q)));
      int more = 0;
      p = SweepLm(pr, p, typical, 200, J, more);
      iterations += more;
    }
  }
  Eigen::VectorXd r;
  SweepResiduals(pr, p, r);
  // Covariance (SweepFitCovariance); a derived figure with more than 1 % of its (equilibrated)
  // weight in the undetermined directions is undetermined (NaN) too.
  const spring_detail::SweepCovariance fit_cov = SweepFitCovariance(J, r, P);
  const Eigen::MatrixXd& cov = fit_cov.cov;
  const Eigen::VectorXd& sd = fit_cov.sd;
  const auto null_fraction = [&](const Eigen::VectorXd& grad) { return fit_cov.NullFraction(grad); };

  // Swing-axis figures and their deviations (first-order propagation).
  const auto figures = [&](const Eigen::VectorXd& q) {
    const Vec3 c0 = q.segment<3>(0);
    const Mat3 I0 = SweepInertia(q);
    const Mat3 K = SpringMatrixFrom(q, 9, pr.diagonal), L = SpringMatrixFrom(q, 9 + pr.nk(), pr.diagonal);
    const double In = n.dot(I0 * n);
    const double w02 = n.dot((K + m * Skew(s_bar) * Skew(c0)) * n) / In;
    const double w0 = w02 > 0.0 ? std::sqrt(w02) : kNaN;
    return Eigen::Vector4d(w0, w0 * In / n.dot(L * n), In, -c0.dot(s_bar) / g);
  };
  const Eigen::Vector4d fig = figures(p);
  Eigen::Vector4d fig_sd = Eigen::Vector4d::Constant(kNaN);
  {
    Eigen::MatrixXd G(4, P);
    for (int j = 0; j < P; ++j) {
      Eigen::VectorXd q = p;
      const double hstep = 1e-6 * (std::abs(p[j]) + typical[j]);
      q[j] += hstep;
      G.col(j) = (figures(q) - fig) / hstep;
    }
    const Eigen::Matrix4d C = G * cov * G.transpose();
    for (int k = 0; k < 4; ++k) {
      if (null_fraction(G.row(k).transpose()) <= 0.01) fig_sd[k] = std::sqrt(std::max(C(k, k), 0.0));
    }
  }

  SpringEstimate e;
  e.method = SpringMethod::kSweep;
  e.isotropic = !pr.diagonal;
  e.stiffness = SpringMatrixFrom(p, 9, pr.diagonal);
  e.damping = SpringMatrixFrom(p, 9 + pr.nk(), pr.diagonal);
  e.mass = m;
  e.std_mass = std_m;
  e.com = p.segment<3>(0);
  e.std_com = sd.segment<3>(0);
  e.inertia_pivot = SweepInertia(p);
  e.std_inertia_pivot = sd.segment<6>(3);
  for (int j = 0; j < 3; ++j) {
    e.std_stiffness[j] = sd[9 + (pr.diagonal ? j : 0)];
    e.std_damping[j] = sd[9 + pr.nk() + (pr.diagonal ? j : 0)];
  }
  e.natural_frequency_hz = fig[0] / kTwoPi;
  e.std_natural_frequency_hz = fig_sd[0] / kTwoPi;
  e.quality_factor = fig[1];
  e.std_quality_factor = fig_sd[1];
  e.swing_axis = n;
  e.inertia_swing_axis = fig[2];
  e.std_inertia_swing_axis = fig_sd[2];
  e.samples_used = used;
  e.iterations = iterations;
  for (const SweepStep& st : pr.steps) e.sweep_frequencies_hz.push_back(st.w / kTwoPi);
  e.sweep_steps_rejected = rejected;
  {
    // Residual RMS of the amplitude fit, per channel (N, N·m).
    Eigen::Vector3cd F, T, Theta;
    Vec6 s2 = Vec6::Zero();
    for (const SweepStep& st : pr.steps) {
      SweepPredict(pr, p, st, F, T, &Theta);
      e.swing_amplitude = std::max(e.swing_amplitude, Theta.norm());
      for (int a = 0; a < 3; ++a) {
        s2[a] += std::norm(F[a] - st.amp[6 + a]);
        s2[3 + a] += std::norm(T[a] - st.amp[9 + a]);
      }
    }
    e.residual_rms = (s2 / static_cast<double>(pr.steps.size())).cwiseSqrt();
  }

  // What must be determined: K, Λ, the COM distance along the hanging axis, the inertia about the
  // swing axis. The rest of c₀ and I₀ is reported when determined, else noted.
  std::string undetermined;
  const auto check = [&](const std::string& name, double v, double s) {
    if (!std::isfinite(v) || !std::isfinite(s) || s > options.max_relative_std * std::abs(v)) {
      undetermined += (undetermined.empty() ? "" : ", ") + name + " (" + Num(v) + " ± " + Num(s) + ")";
    }
  };
  for (int j = 0; j < pr.nk(); ++j) {
    const std::string axis = pr.diagonal ? std::string(" ") + "xyz"[j] + std::string(1, "xyz"[j]) : "";
    check("the stiffness" + axis, e.stiffness(j, j), e.std_stiffness[j]);
    check("the damping" + axis, e.damping(j, j), e.std_damping[j]);
  }
  check("the COM distance c", fig[3], fig_sd[3]);
  check("the inertia I about the swing axis", fig[2], fig_sd[2]);
  if (!undetermined.empty()) {
    std::string span;
    for (const SweepStep& st : pr.steps) span += (span.empty() ? "" : ", ") + Num(st.w / kTwoPi, 3);
    throw SpringIdentificationError("sweep method: the steps at " + span + " Hz do not determine " + undetermined + " within " +
                                    Num(100 * options.max_relative_std, 3) +
                                    " %: too far from the resonance or too little swing; add steps near the resonance");
  }
  if (!(fig[3] > 0.0) || !(fig[2] > 0.0) || !std::isfinite(fig[0]) || !(e.damping.diagonal().minCoeff() > 0.0)) {
    throw SpringIdentificationError("sweep method: the response does not fit a hanging item on a spring-damper (c " +
                                    Num(fig[3]) + " m, I " + Num(fig[2]) + " kg·m², ω0 " + Num(fig[0]) + " rad/s)");
  }
  bool complete = true;
  for (int k = 0; k < 3; ++k) complete = complete && std::isfinite(sd[k]) && sd[k] < 1e-3;
  const double Iscale = e.inertia_pivot.norm();
  for (int k = 3; k < 9; ++k) complete = complete && std::isfinite(sd[k]) && sd[k] < options.max_relative_std * Iscale;
  if (complete) {
    const Mat3 Ic = e.inertia_pivot - m * (e.com.squaredNorm() * Mat3::Identity() - e.com * e.com.transpose());
    complete = Eigen::SelfAdjointEigenSolver<Mat3>(Ic, Eigen::EigenvaluesOnly).eigenvalues().minCoeff() > 0.0;
  }
  e.inertia_complete = complete;
  if (!complete) {
    e.inertia_pivot = Mat3::Constant(kNaN);
    e.std_inertia_pivot = Vec6::Constant(kNaN);
    e.note = "the steps excite the swing about one axis only: the inertia is determined about the swing axis, the rest "
             "of the tensor and the COM across the hanging axis are not";
    e.com = fig[3] * e_h;
    e.std_com = fig_sd[3] * e_h.cwiseAbs();
  }
  return e;
}

}  // namespace heft
