#include "heft/compliant/spring_identification.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "heft/compliant/spring_model.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/spatial/so3.hpp"
#include "spring_identification_detail.hpp"

namespace heft {

namespace spring_detail {

std::string Num(double v, int digits) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

void CheckSamples(const std::vector<SpringSample>& samples, const SpringOptions& options) {
  if (samples.size() < 100) {
    throw std::invalid_argument("spring identification: " + std::to_string(samples.size()) +
                                " samples; at least 100 are needed");
  }
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (!(samples[i].t > samples[i - 1].t)) {
      throw std::invalid_argument("spring identification: sample times must increase (sample " + std::to_string(i) + ")");
    }
  }
  if (!options.pivot_S.allFinite()) throw std::invalid_argument("spring identification: pivot not finite");
  if (!(options.max_relative_std > 0.0)) throw std::invalid_argument("spring identification: max_relative_std must be > 0");
}

/// The 12 channels both methods analyse: pivot specific force (0–2), sensor angular acceleration
/// (3–5), item force at the pivot (6–8), item torque about the pivot (9–11).
Eigen::MatrixXd PivotChannels(const std::vector<SpringSample>& samples, std::size_t i0, std::size_t i1,
                              const SpringOptions& options) {
  Eigen::MatrixXd Y(static_cast<Eigen::Index>(i1 - i0), 12);
  for (std::size_t i = i0; i < i1; ++i) {
    const SpringSample& s = samples[i];
    const auto r = static_cast<Eigen::Index>(i - i0);
    Y.block<1, 3>(r, 0) = PivotSpecificForce(options.pivot_S, s.motion).transpose();
    Y.block<1, 3>(r, 3) = s.motion.alpha_WS_S.transpose();
    Y.block<1, 6>(r, 6) = ItemWrenchAtPivot(options.tool, options.pivot_S, s.wrench, s.motion).transpose();
  }
  return Y;
}

HarmonicFit FitHarmonics(const Eigen::VectorXd& t, const Eigen::MatrixXd& Y, double w) {
  const Eigen::Index n = t.size();
  Eigen::MatrixXd B(n, 3);
  const double t0 = t[0];
  for (Eigen::Index i = 0; i < n; ++i) {
    B(i, 0) = 1.0;
    B(i, 1) = std::cos(w * (t[i] - t0));
    B(i, 2) = std::sin(w * (t[i] - t0));
  }
  const Eigen::Matrix3d N = B.transpose() * B;
  const Eigen::Matrix3d Ninv = N.inverse();
  const Eigen::MatrixXd coef = Ninv * (B.transpose() * Y);
  const Eigen::MatrixXd res = Y - B * coef;
  HarmonicFit out;
  const Eigen::Index m = Y.cols();
  out.amp.resize(m);
  out.dc.resize(m);
  out.var_re.resize(m);
  out.var_im.resize(m);
  out.var_dc.resize(m);
  out.rms.resize(m);
  // Referred to t = 0 of the log's clock: amp·e^{iω(t − t0)} = (amp·e^{−iωt0})·e^{iωt}.
  const Cplx shift = std::polar(1.0, -w * t0);
  for (Eigen::Index c = 0; c < m; ++c) {
    out.dc[c] = coef(0, c);
    out.amp[c] = Cplx(coef(1, c), -coef(2, c)) * shift;
    const double s2 = res.col(c).squaredNorm() / static_cast<double>(std::max<Eigen::Index>(n - 3, 1));
    out.rms[c] = std::sqrt(res.col(c).squaredNorm() / static_cast<double>(n));
    out.var_dc[c] = s2 * Ninv(0, 0);
    // After the rotation by ω·t0 the two components mix; their variances are nearly equal anyway.
    const double v = 0.5 * s2 * (Ninv(1, 1) + Ninv(2, 2));
    out.var_re[c] = v;
    out.var_im[c] = v;
  }
  return out;
}

namespace {

/// Σ over columns `cols` of |Σ_i (y_i − mean) e^{−iωt_i}|².
double Periodogram(const Eigen::VectorXd& t, const Eigen::MatrixXd& Y, const std::vector<int>& cols, double w) {
  double total = 0.0;
  std::vector<Cplx> acc(cols.size(), Cplx(0, 0));
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    const Cplx e = std::polar(1.0, -w * t[i]);
    for (std::size_t k = 0; k < cols.size(); ++k) acc[k] += Y(i, cols[k]) * e;
  }
  for (const Cplx& a : acc) total += std::norm(a);
  return total;
}

}  // namespace

/// Frequencies (rad/s) of the largest local maxima of the periodogram of `cols` (means removed),
/// searched on a half-bin grid from two cycles per window up to `w_max` and refined by golden
/// section. Best first, at most `count`.
std::vector<double> SpectralPeaks(const Eigen::VectorXd& t, Eigen::MatrixXd Y, const std::vector<int>& cols,
                                  double w_max, int count) {
  for (int c : cols) Y.col(c).array() -= Y.col(c).mean();
  const double T = t[t.size() - 1] - t[0];
  const double step = 0.5 * kTwoPi / T;
  const double w_min = 2.0 * kTwoPi / T;
  std::vector<double> grid, power;
  // Subsample long windows for the coarse search: the grid is coarse, the peak refinement is not.
  for (double w = w_min; w <= w_max; w += step) {
    grid.push_back(w);
    power.push_back(Periodogram(t, Y, cols, w));
  }
  std::vector<std::pair<double, double>> peaks;
  for (std::size_t i = 1; i + 1 < grid.size(); ++i) {
    if (power[i] >= power[i - 1] && power[i] >= power[i + 1]) peaks.emplace_back(power[i], grid[i]);
  }
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> out;
  for (const auto& pk : peaks) {
    if (static_cast<int>(out.size()) >= count) break;
    double a = pk.second - step, b = pk.second + step;
    const double gr = 0.6180339887498949;
    double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
    double f1 = Periodogram(t, Y, cols, x1), f2 = Periodogram(t, Y, cols, x2);
    for (int it = 0; it < 40; ++it) {
      if (f1 > f2) {
        b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a); f1 = Periodogram(t, Y, cols, x1);
      } else {
        a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a); f2 = Periodogram(t, Y, cols, x2);
      }
    }
    out.push_back(0.5 * (a + b));
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The single-frequency method.

SineOutputs SolveSine(const SineInputs& in) {
  SineOutputs o;
  const double w2 = in.w * in.w;
  const Cplx D = (in.F - in.m * in.X) / in.m;
  const Cplx Xg = in.X + in.g * in.A / w2;
  o.c = std::imag(in.T / D) / (in.m * std::imag(Xg / D));
  o.I = std::real((o.c * (in.g * in.m * D / w2 + in.T) - o.c * o.c * in.m * Xg) / D);
  const Cplx Theta = (in.A - D / o.c) / w2;
  const Cplx kappa = -in.T / Theta;
  o.k = kappa.real();
  o.lambda = kappa.imag() / in.w;
  const double w02 = (o.k + in.m * in.g * o.c) / o.I;
  o.w0 = w02 > 0.0 ? std::sqrt(w02) : kNaN;
  o.Q = o.w0 * o.I / o.lambda;
  o.swing = std::abs(Theta);
  return o;
}

Mat3 SpringMatrixFrom(const Eigen::VectorXd& p, int at, bool diagonal) {
  if (!diagonal) return p[at] * Mat3::Identity();
  return Vec3(p[at], p[at + 1], p[at + 2]).asDiagonal();
}

}  // namespace spring_detail

using namespace spring_detail;  // the helpers the spring methods share (spring_identification_detail.hpp)

SpringMethod ParseSpringMethod(const std::string& name) {
  if (name == "sine") return SpringMethod::kSine;
  if (name == "sweep") return SpringMethod::kSweep;
  if (name == "time") return SpringMethod::kTime;
  throw std::invalid_argument("unknown spring identification method '" + name + "' (expected sine, sweep or time)");
}

SpringEstimate IdentifySpring(SpringMethod method, const std::vector<SpringSample>& samples,
                              const SpringOptions& options) {
  switch (method) {
    case SpringMethod::kSine:
      return IdentifySpringSine(samples, options);
    case SpringMethod::kSweep:
      return IdentifySpringSweep(samples, options);
    case SpringMethod::kTime:
      return IdentifySpringTime(samples, options);
  }
  throw std::invalid_argument("IdentifySpring: unknown method");
}

SpringEstimate IdentifySpringSine(const std::vector<SpringSample>& samples, const SpringOptions& options) {
  CheckSamples(samples, options);
  const double t_first = samples.front().t, t_last = samples.back().t;
  const double settle = options.settle_s >= 0.0 ? options.settle_s : (t_last - t_first) / 3.0;
  std::size_t i0 = 0;
  while (i0 < samples.size() && samples[i0].t < t_first + settle) ++i0;
  const std::size_t i1 = samples.size();
  if (i1 - i0 < 100) {
    throw SpringIdentificationError("sine method: fewer than 100 samples after the settling time of " + Num(settle) +
                                    " s");
  }
  const Eigen::MatrixXd Y = PivotChannels(samples, i0, i1, options);
  Eigen::VectorXd t(static_cast<Eigen::Index>(i1 - i0));
  for (std::size_t i = i0; i < i1; ++i) t[static_cast<Eigen::Index>(i - i0)] = samples[i].t;
  const double T = t[t.size() - 1] - t[0];
  const double rate = static_cast<double>(t.size() - 1) / T;
  const double w_max = kTwoPi * std::min(options.max_frequency_hz, 0.45 * rate);

  // The excitation: the strongest line of the pivot's specific force.
  const std::vector<double> peaks = SpectralPeaks(t, Y, {0, 1, 2}, w_max, 1);
  if (peaks.empty()) throw SpringIdentificationError("sine method: no sinusoidal excitation found in the sensor's motion");
  const double w = peaks.front();
  const HarmonicFit fit = FitHarmonics(t, Y, w);
  const Eigen::Vector3cd Xv = fit.amp.segment<3>(0), Av = fit.amp.segment<3>(3), Fv = fit.amp.segment<3>(6),
                         Tv = fit.amp.segment<3>(9);
  const Vec3 dc_s = fit.dc.segment<3>(0), dc_f = fit.dc.segment<3>(6);
  const double g = dc_s.norm();
  if (!(g > 0.5)) throw SpringIdentificationError("sine method: the mean specific force is " + Num(g) + " m/s²; the item must hang under gravity");
  const Vec3 e_h = -dc_s / g;
  const double m = dc_f.dot(dc_s) / (g * g);
  const double std_m = std::sqrt((fit.var_dc.segment<3>(6).array() * dc_s.array().square()).sum()) / (g * g);
  if (!(m > 10.0 * std_m) || !(m > 0.0)) {
    throw SpringIdentificationError("sine method: the item's mass is not determined (mean force beyond the tool's gives " +
                                    Num(m) + " ± " + Num(std_m) + " kg); check the tool file and the wrench sign");
  }

  // Excitation direction u (perpendicular to e_h) and swing axis n = e_h × u.
  const Eigen::Vector3cd Xp = Xv - e_h.cast<Cplx>() * (e_h.cast<Cplx>().dot(Xv));
  const Mat3 M = (Xp * Xp.adjoint()).real();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(M);
  const Vec3 u = eig.eigenvectors().col(2);
  const Vec3 n = e_h.cross(u).normalized();
  const auto project = [](const Vec3& d, const Eigen::Vector3cd& v) { return d.cast<Cplx>().dot(v); };
  // (Eigen's dot conjugates the first argument; d is real.)
  const auto var_proj = [](const Vec3& d, const Eigen::VectorXd& var) { return (d.array().square() * var.array()).sum(); };
  SineInputs in{project(u, Xv), project(n, Av), project(u, Fv), project(n, Tv), m, g, w};
  const double var_X = var_proj(u, fit.var_re.segment<3>(0)), var_A = var_proj(n, fit.var_re.segment<3>(3)),
               var_F = var_proj(u, fit.var_re.segment<3>(6)), var_T = var_proj(n, fit.var_re.segment<3>(9));
  const double sd_X = std::sqrt(var_X), sd_T = std::sqrt(var_T);
  if (!(std::abs(in.X) > 10.0 * sd_X) || !(std::abs(in.X) > 1e-6 * g)) {
    throw SpringIdentificationError("sine method: no sinusoidal excitation of the pivot found (amplitude " +
                                    Num(std::abs(in.X)) + " ± " + Num(sd_X) + " m/s² at " + Num(w / kTwoPi) + " Hz)");
  }
  if (w * T < kTwoPi * 20.0) {
    throw SpringIdentificationError("sine method: the analysed window holds only " + Num(w * T / kTwoPi, 3) +
                                    " periods of the excitation at " + Num(w / kTwoPi) + " Hz; at least 20 are needed");
  }
  // No swing: the item's force beyond m·X (its COM's motion relative to the pivot, m·c·(A − ω²Θ))
  // is below the noise while the sensor does not rotate; or no torque about the pivot at all.
  const double sd_D = std::sqrt(var_F + m * m * var_X);
  const bool no_relative_motion = std::abs(in.F - m * in.X) < 10.0 * sd_D && std::abs(in.A) < 10.0 * std::sqrt(var_A);
  if (no_relative_motion || !(std::abs(in.T) > 10.0 * sd_T)) {
    throw SpringIdentificationError(
        "sine method: the item does not swing measurably at " + Num(w / kTwoPi) + " Hz (force of its swing " +
        Num(std::abs(in.F - m * in.X)) + " ± " + Num(sd_D) + " N, torque about the pivot " + Num(std::abs(in.T)) +
        " ± " + Num(sd_T) +
        " N·m): it behaves as a rigid payload here; identify it with 'heft estimate', or excite near its resonance");
  }

  // Steady state: the two halves of the window must agree.
  {
    const Eigen::Index h = t.size() / 2;
    const HarmonicFit a = FitHarmonics(t.head(h), Y.topRows(h), w);
    const HarmonicFit b = FitHarmonics(t.tail(t.size() - h), Y.bottomRows(t.size() - h), w);
    const Cplx Ta = project(n, a.amp.segment<3>(9)), Tb = project(n, b.amp.segment<3>(9));
    const double sd_half = std::sqrt(var_proj(n, a.var_re.segment<3>(9)) + var_proj(n, b.var_re.segment<3>(9)));
    if (std::abs(Ta - Tb) > 0.02 * std::abs(in.T) + 6.0 * sd_half) {
      throw SpringIdentificationError(
          "sine method: the response is not in steady state (torque amplitude " + Num(std::abs(Ta)) + " then " +
          Num(std::abs(Tb)) + " N·m in the two halves of the window); leave out a longer settling time or log longer");
    }
  }

  const SineOutputs out = SolveSine(in);
  // Standard deviations: first-order propagation of the amplitudes' noise (independent channels).
  Eigen::Matrix<double, 7, 1> var_out = Eigen::Matrix<double, 7, 1>::Zero();
  {
    const Eigen::Matrix<double, 7, 1> base = out.Vector();
    const auto perturb = [&](Cplx SineInputs::*field, bool imag, double sd) {
      if (!(sd > 0.0)) return;
      SineInputs p = in;
      const double hstep = 1e-4 * sd + 1e-12 * std::abs(in.*field);
      p.*field += imag ? Cplx(0, hstep) : Cplx(hstep, 0);
      const Eigen::Matrix<double, 7, 1> d = (SolveSine(p).Vector() - base) / hstep;
      var_out += (d * sd).cwiseAbs2();
    };
    for (const bool im : {false, true}) {
      perturb(&SineInputs::X, im, sd_X);
      perturb(&SineInputs::A, im, std::sqrt(var_A));
      perturb(&SineInputs::F, im, std::sqrt(var_F));
      perturb(&SineInputs::T, im, sd_T);
    }
    SineInputs p = in;
    const double hm = 1e-6 * m;
    p.m += hm;
    const Eigen::Matrix<double, 7, 1> d = (SolveSine(p).Vector() - base) / hm;
    var_out += (d * std_m).cwiseAbs2();
  }
  const Eigen::Matrix<double, 7, 1> sd = var_out.cwiseSqrt();
  const Eigen::Matrix<double, 7, 1> val = out.Vector();
  const char* names[] = {"the COM distance c", "the inertia I about the swing axis", "the stiffness k", "the damping λ"};
  std::string undetermined;
  for (int k = 0; k < 4; ++k) {
    if (!std::isfinite(val[k]) || !std::isfinite(sd[k]) || sd[k] > options.max_relative_std * std::abs(val[k])) {
      undetermined += std::string(undetermined.empty() ? "" : ", ") + names[k] + " (" + Num(val[k]) + " ± " + Num(sd[k]) + ")";
    }
  }
  if (!undetermined.empty()) {
    std::string hint;
    if (std::isfinite(out.w0) && std::isfinite(sd[4]) && sd[4] < options.max_relative_std * out.w0) {
      hint = "; the estimate puts the resonance near " + Num(out.w0 / kTwoPi) + " Hz";
      if (std::isfinite(out.Q) && out.Q > 0) hint += " (width about " + Num(out.w0 / out.Q / kTwoPi) + " Hz)";
    }
    throw SpringIdentificationError("sine method: the excitation at " + Num(w / kTwoPi) + " Hz does not determine " +
                                    undetermined + " within " + Num(100 * options.max_relative_std, 3) +
                                    " %: too far from the resonance or too little swing" + hint +
                                    "; excite near the resonance");
  }
  if (!(out.c > 0.0) || !(out.I > 0.0) || !(out.k >= -3.0 * sd[2]) || !(out.lambda > 0.0) || !std::isfinite(out.w0)) {
    throw SpringIdentificationError("sine method: the response does not fit a hanging item on a spring-damper (c " +
                                    Num(out.c) + " m, I " + Num(out.I) + " kg·m², k " + Num(out.k) + " N·m/rad, λ " +
                                    Num(out.lambda) + " N·m·s/rad)");
  }

  SpringEstimate e;
  e.method = SpringMethod::kSine;
  e.isotropic = true;
  e.stiffness = out.k * Mat3::Identity();
  e.damping = out.lambda * Mat3::Identity();
  e.natural_frequency_hz = out.w0 / kTwoPi;
  e.quality_factor = out.Q;
  e.mass = m;
  e.com = out.c * e_h;
  e.inertia_complete = false;
  e.inertia_pivot = Mat3::Constant(kNaN);
  e.swing_axis = n;
  e.inertia_swing_axis = out.I;
  e.std_stiffness = Vec3::Constant(sd[2]);
  e.std_damping = Vec3::Constant(sd[3]);
  e.std_natural_frequency_hz = sd[4] / kTwoPi;
  e.std_quality_factor = sd[5];
  e.std_mass = std_m;
  e.std_com = sd[0] * e_h.cwiseAbs();
  e.std_inertia_pivot = Vec6::Constant(kNaN);
  e.std_inertia_swing_axis = sd[1];
  e.excitation_frequency_hz = w / kTwoPi;
  e.swing_amplitude = out.swing;
  e.samples_used = i1 - i0;
  e.residual_rms.head<3>() = fit.rms.segment<3>(6);
  e.residual_rms.tail<3>() = fit.rms.segment<3>(9);
  return e;
}

CompliantPayload SpringEstimate::ToPayload(const RigidPayload& tool, const Vec3& pivot_S) const {
  if (!inertia_complete) {
    throw SpringIdentificationError(std::string("the ") + ToString(method) +
                                    " method determines the item's inertia about the swing axis only");
  }
  CompliantPayload p;
  p.tool = tool;
  p.pivot_S = pivot_S;
  p.mass = mass;
  p.com_A = com;
  p.inertia_com = inertia_pivot - mass * (com.squaredNorm() * Mat3::Identity() - com * com.transpose());
  p.stiffness = stiffness;
  p.damping = damping;
  p.Validate();
  return p;
}

std::vector<SpringSample> ReadSpringLog(const std::string& path, double wrench_sign, bool strict,
                                        const ColumnMap& columns) {
  LogReaderOptions ro;
  ro.strict = strict;
  ro.columns = columns;
  LogReader reader(path, ro);
  if (reader.joint_count() > 0) {
    throw LogFormatError(path, 0, 0, "", path + ": a joint-space log; heft spring needs a sensor-frame log (s or a and g, w, optionally dw)");
  }
  std::vector<SpringSample> out;
  LogSample row;
  while (reader.Next(row)) {
    SpringSample s;
    s.t = row.t;
    s.wrench = wrench_sign * row.wrench;
    s.motion.specific_force_S = row.specific_force_S;
    s.motion.w_WS_S = row.w_WS_S;
    s.motion.alpha_WS_S = row.alpha_WS_S;
    out.push_back(s);
  }
  if (!reader.has_angular_acceleration() && out.size() >= 2) {
    const std::size_t n = out.size();
    std::vector<Vec3> a(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t lo = i == 0 ? 0 : i - 1, hi = i + 1 < n ? i + 1 : n - 1;
      a[i] = (out[hi].motion.w_WS_S - out[lo].motion.w_WS_S) / (out[hi].t - out[lo].t);
    }
    for (std::size_t i = 0; i < n; ++i) out[i].motion.alpha_WS_S = a[i];
  }
  return out;
}

std::string SpringEstimateJson(const SpringEstimate& e, const Vec3& pivot_S) {
  using nlohmann::json;
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  const auto vec = [&](const Vec3& v) { return json::array({num(v.x()), num(v.y()), num(v.z())}); };
  const auto spring = [&](const Mat3& M) {
    if (e.isotropic) return num(M(0, 0));
    json rows = json::array();
    for (int r = 0; r < 3; ++r) rows.push_back(json::array({num(M(r, 0)), num(M(r, 1)), num(M(r, 2))}));
    return rows;
  };
  const auto spring_std = [&](const Vec3& d) {
    if (e.isotropic) return num(d[0]);
    return vec(d);
  };
  json j;
  j["method"] = ToString(e.method);
  j["pivot"] = vec(pivot_S);
  j["stiffness"] = spring(e.stiffness);
  j["damping"] = spring(e.damping);
  j["natural_frequency_hz"] = num(e.natural_frequency_hz);
  j["quality_factor"] = num(e.quality_factor);
  json item;
  item["mass"] = num(e.mass);
  item["com"] = vec(e.com);
  if (e.inertia_complete) {
    const Mat3& I = e.inertia_pivot;
    item["inertia_pivot"] = json::array({num(I(0, 0)), num(I(0, 1)), num(I(0, 2)), num(I(1, 1)), num(I(1, 2)), num(I(2, 2))});
  } else {
    item["inertia_pivot"] = nullptr;
    item["swing_axis"] = vec(e.swing_axis);
    item["inertia_swing_axis"] = num(e.inertia_swing_axis);
  }
  item["inertia_complete"] = e.inertia_complete;
  j["item"] = item;
  json sd;
  sd["stiffness"] = spring_std(e.std_stiffness);
  sd["damping"] = spring_std(e.std_damping);
  sd["natural_frequency_hz"] = num(e.std_natural_frequency_hz);
  sd["quality_factor"] = num(e.std_quality_factor);
  json sd_item;
  sd_item["mass"] = num(e.std_mass);
  sd_item["com"] = vec(e.std_com);
  if (e.inertia_complete) {
    json a = json::array();
    for (int k = 0; k < 6; ++k) a.push_back(num(e.std_inertia_pivot[k]));
    sd_item["inertia_pivot"] = a;
  } else {
    sd_item["inertia_pivot"] = nullptr;
    sd_item["inertia_swing_axis"] = num(e.std_inertia_swing_axis);
  }
  sd["item"] = sd_item;
  j["std"] = sd;
  if (e.method == SpringMethod::kSine) j["excitation_frequency_hz"] = num(e.excitation_frequency_hz);
  j["swing_amplitude_rad"] = num(e.swing_amplitude);
  j["samples_used"] = e.samples_used;
  j["residual_rms"] = json::array();
  for (int k = 0; k < 6; ++k) j["residual_rms"].push_back(num(e.residual_rms[k]));
  if (e.method == SpringMethod::kTime || e.method == SpringMethod::kSweep) j["iterations"] = e.iterations;
  if (e.method == SpringMethod::kSweep) {
    j["sweep_frequencies_hz"] = json::array();
    for (double f : e.sweep_frequencies_hz) j["sweep_frequencies_hz"].push_back(num(f));
    j["sweep_steps_rejected"] = e.sweep_steps_rejected;
  }
  if (e.pivot_estimated) {
    j["pivot_estimated"] = true;
    j["std"]["pivot"] = vec(e.std_pivot);
  }
  if (!e.note.empty()) j["note"] = e.note;
  return j.dump(2) + "\n";
}

}  // namespace heft
