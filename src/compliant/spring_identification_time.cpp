// IdentifySpringTime (heft/compliant/spring_identification.hpp): the time-domain method.
#include "heft/compliant/spring_identification.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>

#include "heft/spatial/so3.hpp"
#include "spring_identification_detail.hpp"
#include "spring_identification_time_detail.hpp"

namespace heft {

using spring_detail::CheckSamples;
using spring_detail::FitHarmonics;
using spring_detail::HarmonicFit;
using spring_detail::kTwoPi;
using spring_detail::Num;
using spring_detail::PivotChannels;
using spring_detail::SpectralPeaks;
using spring_time_detail::CovarianceOfFit;
using spring_time_detail::EquationErrorScan;
using spring_time_detail::EquationErrorStart;
using spring_time_detail::FitCovariance;
using spring_time_detail::InertiaFrom;
using spring_time_detail::LevenbergMarquardt;
using spring_time_detail::LmOutcome;
using spring_time_detail::LowestSwingMode;
using spring_time_detail::Mode;
using spring_time_detail::NoiseFromSecondDifferences;
using spring_time_detail::PayloadFrom;
using spring_time_detail::Residuals;
using spring_time_detail::ScanEquationError;
using spring_time_detail::StateFrom;
using spring_time_detail::TimeProblem;

/// A fit whose residual RMS in some channel exceeds this multiple of the log's own noise in it is
/// refused (docs/compliant_payload.md). Motion noise feeding the simulated item legitimately raises
/// the ratio to about 2 at Nadeau et al.'s low level.
constexpr double kMaxMisfitRatio = 4.0;

// ---------------------------------------------------------------------------------------------
// The time-domain method.

namespace {

/// The time method at the pivot `options.pivot_S` (a first guess when `free_pivot`, then fitted too).
SpringEstimate FitSpringTime(const std::vector<SpringSample>& samples, const SpringOptions& options, bool free_pivot) {
  const std::size_t N = samples.size();
  const Eigen::MatrixXd Y = PivotChannels(samples, 0, N, options);
  Eigen::VectorXd t(static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i) t[static_cast<Eigen::Index>(i)] = samples[i].t;
  const double T = t[t.size() - 1] - t[0];
  const double rate = static_cast<double>(N - 1) / T;

  // Initial guess. Mass from the mean force (the COM's mean acceleration is small), hanging
  // direction from the mean specific force.
  const Vec3 s0 = Y.leftCols(3).colwise().mean().transpose();
  const Vec3 f0 = Y.middleCols(6, 3).colwise().mean().transpose();
  const double g = s0.norm();
  if (!(g > 0.5)) throw SpringIdentificationError("time method: the mean specific force is " + Num(g) + " m/s²; the item must hang under gravity");
  const Vec3 e_h = -s0 / g;
  const double m0 = f0.dot(s0) / (g * g);
  if (!(m0 > 0.0)) {
    throw SpringIdentificationError("time method: the force beyond the tool's gives a non-positive item mass (" + Num(m0) +
                                    " kg); check the tool file and the wrench sign");
  }
  // Resonance candidates: peaks of the torque about the pivot across the hanging axis.
  Eigen::MatrixXd Z(static_cast<Eigen::Index>(N), 6);
  {
    const Mat3 Pperp = Mat3::Identity() - e_h * e_h.transpose();
    Z.leftCols(3) = (Y.middleCols(6, 3) - m0 * Y.leftCols(3)) * Pperp;
    Z.rightCols(3) = Y.rightCols(3) * Pperp;
  }
  // Long logs: the coarse spectral search on a decimated copy (the peaks lie far below its Nyquist).
  const std::size_t dec = std::max<std::size_t>(1, static_cast<std::size_t>(rate / (8.0 * options.max_frequency_hz)));
  Eigen::VectorXd td((t.size() + static_cast<Eigen::Index>(dec) - 1) / static_cast<Eigen::Index>(dec));
  Eigen::MatrixXd Zd(td.size(), 6);
  for (Eigen::Index i = 0; i < td.size(); ++i) {
    td[i] = t[i * static_cast<Eigen::Index>(dec)];
    Zd.row(i) = Z.row(i * static_cast<Eigen::Index>(dec));
  }
  const double w_max = kTwoPi * std::min(options.max_frequency_hz, 0.45 * rate / static_cast<double>(dec));
  const std::vector<double> candidates = SpectralPeaks(td, Zd, {3, 4, 5}, w_max, 3);
  if (candidates.empty()) throw SpringIdentificationError("time method: no swing found in the torque about the pivot");

  TimeProblem pr;
  pr.samples = &samples;
  pr.tool = options.tool;
  pr.pivot = options.pivot_S;
  pr.diagonal = options.diagonal;
  pr.estimate_pivot = free_pivot;
  Vec6 noise;
  for (int c = 0; c < 6; ++c) noise[c] = NoiseFromSecondDifferences(samples, c);
  const double floor_f = std::max(1e-9, 1e-6 * std::sqrt(Y.middleCols(6, 3).squaredNorm() / static_cast<double>(N)));
  const double floor_t = std::max(1e-11, 1e-6 * std::sqrt(Y.rightCols(3).squaredNorm() / static_cast<double>(N)));
  for (int c = 0; c < 6; ++c) pr.weight[c] = 1.0 / std::max(noise[c], c < 3 ? floor_f : floor_t);

  const int P = pr.size();
  const auto guess = [&](double w0) {
    // Complex amplitudes at w0 give the ratio ρ = |m·d·θ̈| / |k·θ| ≈ ω0²/(d·ω0² − g) of a point mass
    // on a pendulum of length d, hence d = 1/ρ + g/ω0².
    const HarmonicFit h = FitHarmonics(t, Z, w0);
    const double rho = h.amp.head<3>().norm() / std::max(h.amp.tail<3>().norm(), 1e-300);
    double d = 1.0 / rho + g / (w0 * w0);
    if (!(d > 1e-3) || !(d < 2.0)) d = 0.1;
    Eigen::VectorXd p = Eigen::VectorXd::Zero(P);
    if (pr.estimate_pivot) p.segment<3>(pr.pivot_index()) = options.pivot_S;
    p[0] = m0;
    p.segment<3>(1) = d * e_h;
    const Vec3 c = d * e_h;
    const Mat3 I = m0 * (c.squaredNorm() * Mat3::Identity() - c * c.transpose()) + 0.1 * m0 * d * d * Mat3::Identity();
    p[4] = I(0, 0); p[5] = I(0, 1); p[6] = I(0, 2); p[7] = I(1, 1); p[8] = I(1, 2); p[9] = I(2, 2);
    const double Iperp = 1.1 * m0 * d * d;
    double k = Iperp * w0 * w0 - m0 * g * d;
    if (!(k > 0.0)) k = 0.1 * Iperp * w0 * w0;
    const double lambda = Iperp * w0 / 20.0;
    for (int j = 0; j < pr.nk(); ++j) {
      p[10 + j] = k;
      p[10 + pr.nk() + j] = lambda;
    }
    return p;
  };
  const auto typical_of = [&](const Eigen::VectorXd& p) {
    Eigen::VectorXd ty(P);
    const double d = p.segment<3>(1).norm();
    ty[0] = p[0];
    ty.segment<3>(1).setConstant(d);
    ty.segment<6>(4).setConstant(p[0] * d * d);
    ty.segment(10, pr.nk()).setConstant(std::abs(p[10]));
    ty.segment(10 + pr.nk(), pr.nk()).setConstant(std::abs(p[10 + pr.nk()]));
    ty.segment<3>(pr.theta_index()).setConstant(0.05);
    ty.segment<3>(pr.theta_index() + 3).setConstant(0.5);
    if (pr.estimate_pivot) ty.segment<3>(pr.pivot_index()).setConstant(std::max(d, 0.01));
    return ty;
  };

  // Growing windows: a short one first (its cost is smooth in the frequency), then doubled.
  const auto window_for = [&](double w0) {
    const double seconds = std::max(2.0, 8.0 * kTwoPi / w0);
    return std::min(N, static_cast<std::size_t>(seconds * rate) + 1);
  };
  Eigen::VectorXd best;
  double best_cost = std::numeric_limits<double>::infinity();
  int iterations = 0;
  std::size_t n_first = N;
  // Starting points: the equation-error scan's best minima (global in k), then the resonance
  // candidates of the torque spectrum with a point-mass pendulum guess.
  std::vector<std::pair<Eigen::VectorXd, double>> starts;  // parameters, ω0 for the first window
  {
    double f_top = 0.0;
    for (double c : candidates) f_top = std::max(f_top, c / kTwoPi);
    const double cutoff = std::clamp(4.0 * f_top, 2.0, std::max(2.0, options.max_frequency_hz));
    EquationErrorScan scan(samples, options.tool, cutoff);
    scan.SetPivot(options.pivot_S);
    for (const EquationErrorStart& st : ScanEquationError(scan, 3)) {
      Eigen::VectorXd p0 = Eigen::VectorXd::Zero(P);
      if (pr.estimate_pivot) p0.segment<3>(pr.pivot_index()) = options.pivot_S;
      const double m = st.phi[0];
      const Vec3 c = st.phi.segment<3>(1) / m;
      p0[0] = m;
      p0.segment<3>(1) = c;
      p0.segment<6>(4) = st.phi.segment<6>(4);
      const Eigen::SelfAdjointEigenSolver<Mat3> eig(InertiaFrom(p0), Eigen::EigenvaluesOnly);
      if (!(eig.eigenvalues().minCoeff() > 1e-3 * std::abs(eig.eigenvalues().maxCoeff()))) {
        const Mat3 I = m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose()) + 0.1 * m * c.squaredNorm() * Mat3::Identity();
        p0[4] = I(0, 0); p0[5] = I(0, 1); p0[6] = I(0, 2); p0[7] = I(1, 1); p0[8] = I(1, 2); p0[9] = I(2, 2);
      }
      for (int j = 0; j < pr.nk(); ++j) p0[10 + j] = st.k;
      p0.segment<3>(pr.theta_index()) = st.theta0;
      p0.segment<3>(pr.theta_index() + 3) = st.w0;
      for (int j = 0; j < pr.nk(); ++j) p0[10 + pr.nk() + j] = std::max(st.tau, 1e-4) * st.k;
      const Mode mode = LowestSwingMode(PayloadFrom(pr, p0), s0);
      if (!std::isfinite(mode.w0)) continue;
      if (st.tau <= 0.0) {
        const double lambda = st.k * 2.0 / (mode.w0 * 20.0);  // Q about 10 when the spring dominates
        for (int j = 0; j < pr.nk(); ++j) p0[10 + pr.nk() + j] = lambda;
      }
      starts.emplace_back(p0, mode.w0);
    }
  }
  for (double w0 : candidates) starts.emplace_back(guess(w0), w0);
  for (const auto& [p0, w0] : starts) {
    const std::size_t n = window_for(w0);
    const LmOutcome o = LevenbergMarquardt(pr, p0, n, typical_of(p0), 12, false);
    iterations += o.iterations;
    const double per_sample = o.cost / static_cast<double>(n);
    if (per_sample < best_cost) {
      best_cost = per_sample;
      best = o.p;
      n_first = n;
    }
  }
  if (best.size() == 0 || !std::isfinite(best_cost)) {
    throw SpringIdentificationError("time method: no starting point leads to a simulated item that fits the log");
  }
  Eigen::VectorXd p = best;
  for (std::size_t n = std::min(N, 2 * n_first); ; n = std::min(N, 2 * n)) {
    const LmOutcome o = LevenbergMarquardt(pr, p, n, typical_of(p), n == N ? options.max_iterations : 20, false);
    iterations += o.iterations;
    p = o.p;
    if (n == N) break;
  }
  // Re-weight by the residuals' RMS per channel, refine, and take the Jacobian at the optimum.
  Eigen::VectorXd r;
  if (!Residuals(pr, p, N, r)) throw SpringIdentificationError("time method: the fit left the model's range");
  Vec6 rms;
  for (int c = 0; c < 6; ++c) {
    double s = 0.0;
    for (std::size_t i = 0; i < N; ++i) s += r[static_cast<Eigen::Index>(6 * i + static_cast<std::size_t>(c))] * r[static_cast<Eigen::Index>(6 * i + static_cast<std::size_t>(c))];
    rms[c] = std::sqrt(s / static_cast<double>(N)) / pr.weight[c];
  }
  for (int c = 0; c < 6; ++c) pr.weight[c] = 1.0 / std::max(rms[c], c < 3 ? floor_f : floor_t);
  const LmOutcome fin = LevenbergMarquardt(pr, p, N, typical_of(p), 10, true);
  iterations += fin.iterations;
  p = fin.p;
  double max_swing = 0.0;
  Residuals(pr, p, N, r, &max_swing);
  for (int c = 0; c < 6; ++c) {
    double s = 0.0;
    for (std::size_t i = 0; i < N; ++i) s += r[static_cast<Eigen::Index>(6 * i + static_cast<std::size_t>(c))] * r[static_cast<Eigen::Index>(6 * i + static_cast<std::size_t>(c))];
    rms[c] = std::sqrt(s / static_cast<double>(N)) / pr.weight[c];
  }
  // A residual far above the noise the log itself shows: the simulated item does not follow the
  // logged one (a wrong minimum, or a swing the model does not describe). Its standard deviations
  // would describe the noise, not the error: refuse.
  {
    int worst = 0;
    double ratio = 0.0;
    for (int c = 0; c < 6; ++c) {
      const double q = rms[c] / std::max(noise[c], c < 3 ? floor_f : floor_t);
      if (q > ratio) {
        ratio = q;
        worst = c;
      }
    }
    if (ratio > kMaxMisfitRatio) {
      static const char* const kChannels[6] = {"fx", "fy", "fz", "tx", "ty", "tz"};
      throw SpringIdentificationError(
          "time method: the fitted item does not follow the log: the residual of " + std::string(kChannels[worst]) + " is " +
          Num(rms[worst], 3) + (worst < 3 ? " N" : " N·m") + ", " + Num(ratio, 3) + "× the log's noise (" +
          Num(noise[worst], 3) + "), with the fitted item swinging up to " + Num(max_swing, 3) +
          " rad. The fit found no item that swings like the logged one; a smaller swing (slower or smaller "
          "motion), a shorter log or --diagonal may fit, or the item is not a body on a ball-joint spring");
    }
  }
  const FitCovariance covariance = CovarianceOfFit(pr, p, fin.J, r, s0, rate);
  const Eigen::MatrixXd& cov = covariance.cov;
  const double misfit_inflation = covariance.misfit_inflation;
  const Eigen::VectorXd sd = cov.diagonal().cwiseMax(0.0).cwiseSqrt();

  SpringEstimate e;
  e.method = SpringMethod::kTime;
  e.isotropic = !options.diagonal;
  const CompliantPayload fitted = PayloadFrom(pr, p);
  e.stiffness = fitted.stiffness;
  e.damping = fitted.damping;
  e.mass = p[0];
  e.com = p.segment<3>(1);
  e.inertia_pivot = InertiaFrom(p);
  e.inertia_complete = true;
  e.std_mass = sd[0];
  e.std_com = sd.segment<3>(1);
  e.std_inertia_pivot = sd.segment<6>(4);
  for (int j = 0; j < 3; ++j) {
    e.std_stiffness[j] = sd[10 + (pr.diagonal ? j : 0)];
    e.std_damping[j] = sd[10 + pr.nk() + (pr.diagonal ? j : 0)];
  }
  // ω0 and Q of the lowest swing mode, their deviations by first-order propagation.
  const Mode mode = LowestSwingMode(fitted, s0);
  e.natural_frequency_hz = mode.w0 / kTwoPi;
  e.quality_factor = mode.Q;
  {
    Eigen::MatrixXd G(2, P);
    for (int j = 0; j < P; ++j) {
      Eigen::VectorXd q = p;
      const double h = 1e-6 * (std::abs(p[j]) + typical_of(p)[j]);
      q[j] += h;
      const Mode mq = LowestSwingMode(PayloadFrom(pr, q), s0);
      G(0, j) = (mq.w0 - mode.w0) / h / kTwoPi;
      G(1, j) = (mq.Q - mode.Q) / h;
    }
    const Eigen::Matrix2d C = G * cov * G.transpose();
    e.std_natural_frequency_hz = std::sqrt(std::max(C(0, 0), 0.0));
    e.std_quality_factor = std::sqrt(std::max(C(1, 1), 0.0));
  }
  e.swing_amplitude = max_swing;
  e.samples_used = N;
  e.residual_rms = rms;
  e.noise_rms = noise;
  e.std_inflation = misfit_inflation;
  e.iterations = iterations;
  e.initial_state = StateFrom(pr, p);
  e.pivot = fitted.pivot_S;
  if (free_pivot) {
    e.pivot_estimated = true;
    e.std_pivot = sd.segment<3>(pr.pivot_index());
    // The pivot is determined when no coordinate's deviation exceeds the relative limit of the
    // COM's distance from it (and 1 mm at least is allowed).
    const double limit = std::max(1e-3, options.max_relative_std * e.com.norm());
    if (!e.std_pivot.allFinite() || e.std_pivot.maxCoeff() > limit) {
      throw SpringIdentificationError(
          "time method: the motion does not determine the pivot (fitted at (" + Num(e.pivot.x()) + ", " + Num(e.pivot.y()) +
          ", " + Num(e.pivot.z()) + ") m ± (" + Num(e.std_pivot.x(), 2) + ", " + Num(e.std_pivot.y(), 2) + ", " +
          Num(e.std_pivot.z(), 2) + ") m, more than " + Num(limit, 2) +
          " m): give it with --pivot x,y,z, or log a motion that turns the sensor about two axes while the item swings");
    }
  }

  // What the log did not determine.
  std::string undetermined;
  const auto check = [&](const std::string& name, double v, double s) {
    if (!std::isfinite(v) || !std::isfinite(s) || s > options.max_relative_std * std::abs(v)) {
      undetermined += (undetermined.empty() ? "" : ", ") + name + " (" + Num(v) + " ± " + Num(s) + ")";
    }
  };
  check("the item's mass", e.mass, e.std_mass);
  for (int j = 0; j < pr.nk(); ++j) {
    const std::string axis = pr.diagonal ? std::string(" ") + "xyz"[j] + std::string(1, "xyz"[j]) : "";
    check("the stiffness" + axis, e.stiffness(j, j), e.std_stiffness[j]);
    check("the damping" + axis, e.damping(j, j), e.std_damping[j]);
  }
  if (!undetermined.empty()) {
    throw SpringIdentificationError("time method: the log does not determine " + undetermined + " within " +
                                    Num(100 * options.max_relative_std, 3) + " % (the item swings at most " +
                                    Num(max_swing, 3) + " rad): too little swing or excitation");
  }
  try {
    fitted.Validate();
  } catch (const std::invalid_argument& err) {
    const std::string what = err.what();
    if (what.find("'inertia_com'") == std::string::npos) {
      throw SpringIdentificationError("time method: the fitted item is not physical: " + what);
    }
    // Mass, COM and spring are determined, the inertia is not in every direction (typically the twist
    // about the hanging axis, which a motion without rotation about it does not excite): say so.
    e.inertia_complete = false;
    e.note = "the inertia tensor is not fully determined (" + what.substr(what.find("': ") + 3) +
             " about the COM); inertia_pivot left out, inertia about the lowest swing mode's axis given";
  }
  if (!e.inertia_complete) {
    const Eigen::GeneralizedSelfAdjointEigenSolver<Mat3> ges(
        0.5 * (fitted.stiffness + fitted.mass * Skew(s0) * Skew(fitted.com_A) +
               (fitted.stiffness + fitted.mass * Skew(s0) * Skew(fitted.com_A)).transpose()),
        e.inertia_pivot);
    Vec3 axis = Vec3::UnitX();
    if (ges.info() == Eigen::Success) {
      // The swing mode of the lowest frequency, least aligned with the hanging axis.
      double best = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        const Vec3 v = ges.eigenvectors().col(k).normalized();
        if (std::abs(v.dot(e_h)) < 0.5 && ges.eigenvalues()[k] < best) {
          best = ges.eigenvalues()[k];
          axis = v;
        }
      }
    }
    e.swing_axis = axis;
    e.inertia_swing_axis = axis.dot(e.inertia_pivot * axis);
  }
  return e;
}

}  // namespace

SpringEstimate IdentifySpringTime(const std::vector<SpringSample>& samples, const SpringOptions& options) {
  CheckSamples(samples, options);
  if (!options.estimate_pivot) return FitSpringTime(samples, options, false);
  // The pivot: the equation-error scan's cost, minimised over k at each trial pivot, minimised over
  // the pivot by Nelder-Mead from the given guess and from the tool's COM; the best is the first
  // guess of the full fit, which then fits the pivot with everything else.
  const std::size_t N = samples.size();
  double f_top = 2.0;
  {
    Eigen::VectorXd t(static_cast<Eigen::Index>(N));
    for (std::size_t i = 0; i < N; ++i) t[static_cast<Eigen::Index>(i)] = samples[i].t;
    const double rate = static_cast<double>(N - 1) / (t[t.size() - 1] - t[0]);
    const Eigen::MatrixXd Y = PivotChannels(samples, 0, N, options);
    const std::size_t dec = std::max<std::size_t>(1, static_cast<std::size_t>(rate / (8.0 * options.max_frequency_hz)));
    Eigen::VectorXd td((t.size() + static_cast<Eigen::Index>(dec) - 1) / static_cast<Eigen::Index>(dec));
    Eigen::MatrixXd Zd(td.size(), 6);
    for (Eigen::Index i = 0; i < td.size(); ++i) {
      td[i] = t[i * static_cast<Eigen::Index>(dec)];
      Zd.row(i) = Y.block<1, 6>(i * static_cast<Eigen::Index>(dec), 6);
    }
    const double w_max = kTwoPi * std::min(options.max_frequency_hz, 0.45 * rate / static_cast<double>(dec));
    for (double w : SpectralPeaks(td, Zd, {3, 4, 5}, w_max, 3)) f_top = std::max(f_top, w / kTwoPi);
  }
  EquationErrorScan scan(samples, options.tool, std::min(4.0 * f_top, std::max(2.0, options.max_frequency_hz)));
  // The damping time constant of the best start at the first guess; the search over the pivot then
  // scans k only (a coarser grid: each trial pivot costs one scan).
  scan.SetPivot(options.pivot_S);
  const std::vector<EquationErrorStart> first = ScanEquationError(scan, 1);
  const std::vector<double> taus = {first.empty() ? 0.0 : first.front().tau};
  const auto cost_at = [&](const Vec3& pivot) {
    scan.SetPivot(pivot);
    const std::vector<EquationErrorStart> best = ScanEquationError(scan, 1, taus, 24);
    return best.empty() ? std::numeric_limits<double>::infinity() : best.front().cost;
  };
  Vec3 best_pivot = options.pivot_S;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const Vec3& start : {options.pivot_S, options.tool.p_SoCm_S}) {
    // Nelder-Mead, simplex of 3 cm.
    std::array<Vec3, 4> x;
    std::array<double, 4> f;
    x[0] = start;
    for (int k = 0; k < 3; ++k) {
      x[static_cast<std::size_t>(k + 1)] = start;
      x[static_cast<std::size_t>(k + 1)][k] += 0.03;
    }
    for (std::size_t k = 0; k < 4; ++k) f[k] = cost_at(x[k]);
    for (int it = 0; it < 60; ++it) {
      std::array<std::size_t, 4> order{0, 1, 2, 3};
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f[a] < f[b]; });
      const std::size_t lo = order[0], hi = order[3], nh = order[2];
      if (std::isfinite(f[hi]) && (x[hi] - x[lo]).norm() < 1e-4) break;
      const Vec3 centroid = (x[order[0]] + x[order[1]] + x[order[2]]) / 3.0;
      const Vec3 xr = centroid + (centroid - x[hi]);
      const double fr = cost_at(xr);
      if (fr < f[lo]) {
        const Vec3 xe = centroid + 2.0 * (centroid - x[hi]);
        const double fe = cost_at(xe);
        if (fe < fr) { x[hi] = xe; f[hi] = fe; } else { x[hi] = xr; f[hi] = fr; }
      } else if (fr < f[nh]) {
        x[hi] = xr; f[hi] = fr;
      } else {
        const Vec3 xc = centroid + 0.5 * (x[hi] - centroid);
        const double fc = cost_at(xc);
        if (fc < f[hi]) {
          x[hi] = xc; f[hi] = fc;
        } else {
          for (std::size_t k = 0; k < 4; ++k) {
            if (k == lo) continue;
            x[k] = x[lo] + 0.5 * (x[k] - x[lo]);
            f[k] = cost_at(x[k]);
          }
        }
      }
    }
    for (std::size_t k = 0; k < 4; ++k) {
      if (f[k] < best_cost) {
        best_cost = f[k];
        best_pivot = x[k];
      }
    }
  }
  SpringOptions o = options;
  o.pivot_S = best_pivot;
  return FitSpringTime(samples, o, true);
}

}  // namespace heft
