// IdentifySpringTime (heft/compliant/spring_identification.hpp): the time-domain method.
#include "heft/compliant/spring_identification.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>

#include "heft/compliant/spring_model.hpp"
#include "heft/model/regressor.hpp"
#include "heft/signal/zero_phase_filter.hpp"
#include "heft/spatial/so3.hpp"
#include "spring_identification_detail.hpp"

namespace heft {

using spring_detail::CheckSamples;
using spring_detail::FitHarmonics;
using spring_detail::HarmonicFit;
using spring_detail::kNaN;
using spring_detail::kTwoPi;
using spring_detail::Num;
using spring_detail::PivotChannels;
using spring_detail::SpectralPeaks;
using spring_detail::SpringMatrixFrom;

/// A fit whose residual RMS in some channel exceeds this multiple of the log's own noise in it is
/// refused (docs/compliant_payload.md). Motion noise feeding the simulated item legitimately raises
/// the ratio to about 2 at Nadeau et al.'s low level.
constexpr double kMaxMisfitRatio = 4.0;

// ---------------------------------------------------------------------------------------------
// The time-domain method.

namespace {

struct TimeProblem {
  const std::vector<SpringSample>* samples = nullptr;
  RigidPayload tool;
  Vec3 pivot = Vec3::Zero();
  bool diagonal = false;
  bool estimate_pivot = false;  ///< the pivot is three more unknowns (after θ and w)
  Vec6 weight = Vec6::Ones();
  int nk() const { return diagonal ? 3 : 1; }
  int size() const { return 10 + 2 * nk() + 6 + (estimate_pivot ? 3 : 0); }
  int theta_index() const { return 10 + 2 * nk(); }
  int pivot_index() const { return 10 + 2 * nk() + 6; }
};

Mat3 InertiaFrom(const Eigen::VectorXd& p) {
  Mat3 I;
  I << p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9];
  return I;
}

CompliantPayload PayloadFrom(const TimeProblem& pr, const Eigen::VectorXd& p) {
  CompliantPayload c;
  c.tool = pr.tool;
  c.pivot_S = pr.estimate_pivot ? Vec3(p.segment<3>(pr.pivot_index())) : pr.pivot;
  c.mass = p[0];
  c.com_A = p.segment<3>(1);
  const Mat3 I_A = InertiaFrom(p);
  c.inertia_com = I_A - c.mass * (c.com_A.squaredNorm() * Mat3::Identity() - c.com_A * c.com_A.transpose());
  c.stiffness = SpringMatrixFrom(p, 10, pr.diagonal);
  c.damping = SpringMatrixFrom(p, 10 + pr.nk(), pr.diagonal);
  return c;
}

CompliantItemState StateFrom(const TimeProblem& pr, const Eigen::VectorXd& p) {
  CompliantItemState x;
  x.q_SI = QuaternionFromRotationVector(p.segment<3>(pr.theta_index()));
  x.w_SI_I = p.segment<3>(pr.theta_index() + 3);
  return x;
}

/// Weighted residuals over the first n samples; false when the parameters are not physical or the
/// simulation leaves the model's range (|θ| ≥ π, non-finite).
bool Residuals(const TimeProblem& pr, const Eigen::VectorXd& p, std::size_t n, Eigen::VectorXd& r, double* max_swing = nullptr) {
  r.resize(static_cast<Eigen::Index>(6 * n));
  if (!(p[0] > 0.0) || !p.allFinite()) return false;
  const CompliantPayload pl = PayloadFrom(pr, p);
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(InertiaFrom(p), Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues().minCoeff() > 0.0)) return false;
  CompliantItemState x = StateFrom(pr, p);
  const std::vector<SpringSample>& s = *pr.samples;
  double swing = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const CompliantDynamics k1 = EvaluateCompliant(pl, x, s[i].motion);
    r.segment<6>(static_cast<Eigen::Index>(6 * i)) = pr.weight.cwiseProduct(s[i].wrench - k1.F_S);
    if (i + 1 < n) {
      SensorMotion mid;
      mid.specific_force_S = 0.5 * (s[i].motion.specific_force_S + s[i + 1].motion.specific_force_S);
      mid.w_WS_S = 0.5 * (s[i].motion.w_WS_S + s[i + 1].motion.w_WS_S);
      mid.alpha_WS_S = 0.5 * (s[i].motion.alpha_WS_S + s[i + 1].motion.alpha_WS_S);
      x = StepCompliantItemRk4From(pl, x, k1.dw_SI_I, mid, s[i + 1].motion, s[i + 1].t - s[i].t);
      const double a = RotationVector(x.q_SI).norm();
      swing = std::max(swing, a);
      if (!(a < 3.0)) return false;
    }
  }
  if (max_swing) *max_swing = swing;
  return r.allFinite();
}

struct LmOutcome {
  Eigen::VectorXd p;
  double cost = std::numeric_limits<double>::infinity();
  int iterations = 0;
  Eigen::MatrixXd J;  ///< at p (filled when requested)
};

LmOutcome LevenbergMarquardt(const TimeProblem& pr, Eigen::VectorXd p, std::size_t n, const Eigen::VectorXd& typical,
                             int max_iterations, bool want_jacobian) {
  LmOutcome out;
  Eigen::VectorXd r, r_new;
  if (!Residuals(pr, p, n, r)) {
    out.p = p;
    return out;
  }
  double cost = r.squaredNorm();
  double mu = 1e-3;
  const Eigen::Index P = p.size();
  Eigen::MatrixXd J(r.size(), P);
  const auto jacobian = [&](const Eigen::VectorXd& at, const Eigen::VectorXd& r_at) {
    Eigen::VectorXd rp;
    for (Eigen::Index j = 0; j < P; ++j) {
      Eigen::VectorXd q = at;
      const double h = 1e-6 * (std::abs(at[j]) + typical[j]);
      q[j] += h;
      if (!Residuals(pr, q, n, rp)) {
        q[j] = at[j] - h;
        if (!Residuals(pr, q, n, rp)) {
          J.col(j).setZero();
          continue;
        }
        J.col(j) = (r_at - rp) / h;
      } else {
        J.col(j) = (rp - r_at) / h;
      }
    }
  };
  int it = 0;
  for (; it < max_iterations; ++it) {
    jacobian(p, r);
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd Jtr = J.transpose() * r;
    Eigen::VectorXd D = JtJ.diagonal().cwiseMax(1e-12 * std::max(JtJ.diagonal().maxCoeff(), 1e-300));
    bool accepted = false;
    double step_norm = 0.0;
    while (mu < 1e12) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() += mu * D;
      const Eigen::VectorXd delta = -A.ldlt().solve(Jtr);
      const Eigen::VectorXd q = p + delta;
      if (Residuals(pr, q, n, r_new) && r_new.squaredNorm() < cost) {
        step_norm = (delta.cwiseQuotient(typical + p.cwiseAbs())).cwiseAbs().maxCoeff();
        const double gain = cost - r_new.squaredNorm();
        p = q;
        r = r_new;
        const double old = cost;
        cost = r.squaredNorm();
        mu = std::max(mu / 3.0, 1e-12);
        accepted = true;
        // Converged when the cost (χ² of the whitened residuals) falls by less than 1e-7 of itself or
        // by less than 0.05: a change of χ² by 0.05 moves no parameter by more than about a fifth of
        // its standard deviation, and creeping further along a flat direction costs whole passes.
        if (gain < 1e-7 * old || gain < 0.05) step_norm = 0.0;
        break;
      }
      mu *= 4.0;
    }
    if (!accepted || step_norm < 1e-9) {
      ++it;
      break;
    }
  }
  out.p = p;
  out.cost = cost;
  out.iterations = it;
  if (want_jacobian) {
    jacobian(p, r);
    out.J = J;
  }
  return out;
}

/// White-noise level of a channel from its second differences (the signal is smooth at the rate).
double NoiseFromSecondDifferences(const std::vector<SpringSample>& s, int channel) {
  double sum = 0.0;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    const double d = s[i + 1].wrench[channel] - 2.0 * s[i].wrench[channel] + s[i - 1].wrench[channel];
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(s.size() - 2) / 6.0);
}

/// Swing modes of the payload at rest under the specific force s0: generalised eigenproblem
/// (K + m·[s0×][c×]) v = ω²·I_A·v (symmetric part); the lowest mode not about the hanging axis.
struct Mode {
  double w0 = kNaN, Q = kNaN;
};
Mode LowestSwingMode(const CompliantPayload& p, const Vec3& s0) {
  Mode out;
  const Mat3 I_A = p.InertiaAboutPivot();
  Mat3 Ke = p.stiffness + p.mass * Skew(s0) * Skew(p.com_A);
  Ke = 0.5 * (Ke + Ke.transpose()).eval();
  const Eigen::GeneralizedSelfAdjointEigenSolver<Mat3> ges(Ke, I_A);
  if (ges.info() != Eigen::Success) return out;
  const Vec3 down = -s0.normalized();
  double best = std::numeric_limits<double>::infinity();
  int pick = -1;
  // Leave out the mode most aligned with the hanging axis (the twist about it).
  int twist = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(ges.eigenvectors().col(k).normalized().dot(down)) >
        std::abs(ges.eigenvectors().col(twist).normalized().dot(down))) {
      twist = k;
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (k == twist) continue;
    if (ges.eigenvalues()[k] < best) {
      best = ges.eigenvalues()[k];
      pick = k;
    }
  }
  if (pick < 0 || !(best > 0.0)) return out;
  const Vec3 v = ges.eigenvectors().col(pick);
  out.w0 = std::sqrt(best);
  out.Q = out.w0 * v.dot(I_A * v) / v.dot(p.damping * v);
  return out;
}

/// Centred moving average of half-width `half` over the rows of `X`, three times (≈ Gaussian);
/// at the ends the average runs over the samples there are.
void SmoothRows(Eigen::MatrixXd& X, int half) {
  if (half < 1) return;
  const Eigen::Index n = X.rows();
  Eigen::MatrixXd cum(n + 1, X.cols());
  for (int pass = 0; pass < 3; ++pass) {
    cum.row(0).setZero();
    for (Eigen::Index i = 0; i < n; ++i) cum.row(i + 1) = cum.row(i) + X.row(i);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index lo = std::max<Eigen::Index>(0, i - half), hi = std::min<Eigen::Index>(n - 1, i + half);
      X.row(i) = (cum.row(hi + 1) - cum.row(lo)) / static_cast<double>(hi - lo + 1);
    }
  }
}

/// A starting point of the time method from the equation error (docs/compliant_payload.md, "Time-domain
/// method"): with isotropic K = k·1 and Λ = λ·1 the item's torque about the pivot is exactly
/// τ_A = −k·θ − λ·R_SI·w, so for a trial (k, λ) the swing follows from the logged torque alone
/// (θ = −τ_A/(k + λ·d/dt) to first order), and with it the item's rotation, angular velocity and
/// acceleration; the item's wrench at the pivot, in item axes, is then linear in its mass, first
/// moment and inertia (the rigid regressor of the item's own motion). The weighted residual of that
/// linear fit, scanned over k on a logarithmic grid (and a few damping time constants λ/k), has its
/// global minimum near the true spring; no simulation is needed, so the scan covers every stiffness
/// from a swing of 3 rad down to one of 3e-4 rad.
struct EquationErrorStart {
  double cost = std::numeric_limits<double>::infinity();
  double k = 0.0, tau = 0.0;  ///< stiffness, damping time constant λ/k
  Eigen::Matrix<double, 10, 1> phi = Eigen::Matrix<double, 10, 1>::Zero();  ///< m, m·c, I_A (item axes)
  Vec3 theta0 = Vec3::Zero(), w0 = Vec3::Zero();                         ///< the item's state at the first sample
};

class EquationErrorScan {
 public:
  /// The log low-passed (three centred moving averages at `cutoff_hz`: the swing is differentiated
  /// twice) and decimated to about 12 samples per cutoff period; SetPivot must be called before Evaluate.
  EquationErrorScan(const std::vector<SpringSample>& samples, const RigidPayload& tool, double cutoff_hz) : tool_(tool) {
    const auto N = static_cast<Eigen::Index>(samples.size());
    const double rate = static_cast<double>(N - 1) / (samples.back().t - samples.front().t);
    Eigen::MatrixXd X(N, 15);  // wrench, s, ω, α
    for (Eigen::Index i = 0; i < N; ++i) {
      const SpringSample& sm = samples[static_cast<std::size_t>(i)];
      X.block<1, 6>(i, 0) = sm.wrench.transpose();
      X.block<1, 3>(i, 6) = sm.motion.specific_force_S.transpose();
      X.block<1, 3>(i, 9) = sm.motion.w_WS_S.transpose();
      X.block<1, 3>(i, 12) = sm.motion.alpha_WS_S.transpose();
    }
    const int L = MovingAverageLengthForCutoff(std::min(cutoff_hz, 0.2 * rate), rate);
    SmoothRows(X, L / 2);
    const auto dec = static_cast<Eigen::Index>(std::max(1.0, std::floor(rate / (12.0 * cutoff_hz))));
    n_ = (N + dec - 1) / dec;
    t_.resize(n_);
    raw_.resize(n_, 15);
    for (Eigen::Index i = 0; i < n_; ++i) {
      t_[i] = samples[static_cast<std::size_t>(i * dec)].t;
      raw_.row(i) = X.row(i * dec);
    }
    X_.resize(n_, 15);
    // Weights: the item's force and the torque at So beyond the tool's, each by its RMS about the mean
    // (independent of the pivot, so that costs at different pivots compare).
    Eigen::MatrixXd W(n_, 6);
    for (Eigen::Index i = 0; i < n_; ++i) W.row(i) = ItemWrenchAtPivot(tool_, Vec3::Zero(), raw_.block<1, 6>(i, 0).transpose(), MotionAt(i)).transpose();
    const Eigen::RowVectorXd mean = W.colwise().mean();
    double sf = 0.0, st = 0.0;
    for (Eigen::Index i = 0; i < n_; ++i) {
      sf += (W.block<1, 3>(i, 0) - mean.segment<3>(0)).squaredNorm();
      st += (W.block<1, 3>(i, 3) - mean.segment<3>(3)).squaredNorm();
    }
    wf_ = 1.0 / std::sqrt(std::max(sf / static_cast<double>(n_), 1e-300));
    wt_ = 1.0 / std::sqrt(std::max(st / static_cast<double>(n_), 1e-300));
  }

  /// The pivot channels (PivotChannels' layout, then ω) for a trial pivot.
  void SetPivot(const Vec3& pivot) {
    double tmax = 0.0;
    for (Eigen::Index i = 0; i < n_; ++i) {
      const SensorMotion m = MotionAt(i);
      X_.block<1, 3>(i, 0) = PivotSpecificForce(pivot, m).transpose();
      X_.block<1, 3>(i, 3) = m.alpha_WS_S.transpose();
      X_.block<1, 6>(i, 6) = ItemWrenchAtPivot(tool_, pivot, raw_.block<1, 6>(i, 0).transpose(), m).transpose();
      X_.block<1, 3>(i, 12) = m.w_WS_S.transpose();
      tmax = std::max(tmax, X_.block<1, 3>(i, 9).norm());
    }
    torque_max_ = tmax;
  }

  double torque_max() const { return torque_max_; }

  /// The weighted residual of the linear fit for a trial stiffness and damping time constant.
  EquationErrorStart Evaluate(double k, double tau) const {
    EquationErrorStart out;
    out.k = k;
    out.tau = tau;
    const Eigen::Index n = n_;
    std::vector<Mat3> R(static_cast<std::size_t>(n));
    std::vector<Vec3> theta(static_cast<std::size_t>(n)), wi(static_cast<std::size_t>(n));
    // θ from k·θ + λ·θ̇ = −τ_A (exact for a piecewise-linear τ_A; θ = −τ_A/k when λ = 0).
    Vec3 th = -X_.block<1, 3>(0, 9).transpose() / k;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vec3 u = -X_.block<1, 3>(i, 9).transpose() / k;
      if (tau > 0.0 && i > 0) {
        const double h = t_[i] - t_[i - 1], e = std::exp(-h / tau);
        const Vec3 u0 = -X_.block<1, 3>(i - 1, 9).transpose() / k;
        // Exact solution of τ·θ̇ + θ = u for u linear over the step.
        th = e * th + (1.0 - e) * u0 + (u - u0) * (1.0 - tau / h * (1.0 - e));
      } else if (tau <= 0.0) {
        th = u;
      }
      if (!(th.norm() < 3.0)) return out;
      theta[static_cast<std::size_t>(i)] = th;
      R[static_cast<std::size_t>(i)] = QuaternionFromRotationVector(th).toRotationMatrix();
    }
    // w_SI_I by central differences of the rotation, its rate likewise.
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index a = std::max<Eigen::Index>(0, i - 1), b = std::min<Eigen::Index>(n - 1, i + 1);
      const Mat3 dR = R[static_cast<std::size_t>(a)].transpose() * R[static_cast<std::size_t>(b)];
      wi[static_cast<std::size_t>(i)] = RotationVector(Eigen::Quaterniond(dR)) / (t_[b] - t_[a]);
    }
    Eigen::Matrix<double, 10, 10> A = Eigen::Matrix<double, 10, 10>::Zero();
    Eigen::Matrix<double, 10, 1> bvec = Eigen::Matrix<double, 10, 1>::Zero();
    double yy = 0.0;
    Regressor10 Yr;
    for (Eigen::Index i = 1; i + 1 < n; ++i) {
      const auto s = static_cast<std::size_t>(i);
      const Mat3& Ri = R[s];
      const Vec3 dw = (wi[s + 1] - wi[s - 1]) / (t_[i + 1] - t_[i - 1]);
      const Vec3 omega = X_.block<1, 3>(i, 12).transpose(), alpha = X_.block<1, 3>(i, 3).transpose();
      const Vec3 rw = Ri * wi[s];
      const Vec3 Omega = omega + rw;
      const Vec3 dOmega = alpha + omega.cross(rw) + Ri * dw;
      SensorMotion mi;  // the item's own motion, item axes
      mi.specific_force_S = Ri.transpose() * X_.block<1, 3>(i, 0).transpose();
      mi.w_WS_S = Ri.transpose() * Omega;
      mi.alpha_WS_S = Ri.transpose() * dOmega;
      RigidRegressor(mi, Yr);
      Vec6 y;
      y.head<3>() = wf_ * (Ri.transpose() * X_.block<1, 3>(i, 6).transpose());
      y.tail<3>() = wt_ * (Ri.transpose() * X_.block<1, 3>(i, 9).transpose());
      Yr.topRows<3>() *= wf_;
      Yr.bottomRows<3>() *= wt_;
      A.noalias() += Yr.transpose() * Yr;
      bvec.noalias() += Yr.transpose() * y;
      yy += y.squaredNorm();
    }
    const Eigen::Matrix<double, 10, 1> scale = A.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::Matrix<double, 10, 10> As = scale.asDiagonal() * A * scale.asDiagonal();
    const Eigen::Matrix<double, 10, 1> phi = scale.cwiseProduct(As.ldlt().solve(scale.cwiseProduct(bvec)));
    if (!phi.allFinite() || !(phi[0] > 0.0)) return out;
    out.cost = std::max(0.0, yy - 2.0 * phi.dot(bvec) + phi.dot(A * phi)) / static_cast<double>(n - 2);
    out.phi = phi;
    out.theta0 = theta.front();
    out.w0 = wi.front();
    return out;
  }

 private:
  SensorMotion MotionAt(Eigen::Index i) const {
    SensorMotion m;
    m.specific_force_S = raw_.block<1, 3>(i, 6).transpose();
    m.w_WS_S = raw_.block<1, 3>(i, 9).transpose();
    m.alpha_WS_S = raw_.block<1, 3>(i, 12).transpose();
    return m;
  }

  RigidPayload tool_;
  Eigen::Index n_ = 0;
  Eigen::VectorXd t_;
  Eigen::MatrixXd raw_, X_;
  double wf_ = 1.0, wt_ = 1.0, torque_max_ = 0.0;
};

/// The best few local minima of the scan over k (log grid from a swing of 3 rad to one 1e4 times
/// smaller) and λ/k, each refined by golden section in log k.
std::vector<EquationErrorStart> ScanEquationError(const EquationErrorScan& scan, int count,
                                                  const std::vector<double>& taus = {0.0, 1e-3, 3e-3, 1e-2, 3e-2},
                                                  int kGrid = 64) {
  std::vector<EquationErrorStart> out;
  if (!(scan.torque_max() > 0.0)) return out;
  const double k_lo = scan.torque_max() / 3.0;
  const double step = std::log(1e4) / (kGrid - 1);
  std::vector<EquationErrorStart> minima;
  for (double tau : taus) {
    std::vector<EquationErrorStart> row;
    for (int g = 0; g < kGrid; ++g) row.push_back(scan.Evaluate(k_lo * std::exp(step * g), tau));
    for (int g = 0; g < kGrid; ++g) {
      const double c = row[static_cast<std::size_t>(g)].cost;
      if (!std::isfinite(c)) continue;
      const bool left = g == 0 || !(row[static_cast<std::size_t>(g - 1)].cost < c);
      const bool right = g + 1 == kGrid || !(row[static_cast<std::size_t>(g + 1)].cost < c);
      if (!left || !right) continue;
      // Golden section in log k over the neighbouring grid cells.
      double a = std::log(k_lo) + step * (g - 1), b = std::log(k_lo) + step * (g + 1);
      const double gr = 0.6180339887498949;
      double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
      EquationErrorStart f1 = scan.Evaluate(std::exp(x1), tau), f2 = scan.Evaluate(std::exp(x2), tau);
      for (int it = 0; it < 20; ++it) {
        if (f1.cost < f2.cost) {
          b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a); f1 = scan.Evaluate(std::exp(x1), tau);
        } else {
          a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a); f2 = scan.Evaluate(std::exp(x2), tau);
        }
      }
      EquationErrorStart best = f1.cost < f2.cost ? f1 : f2;
      if (row[static_cast<std::size_t>(g)].cost < best.cost) best = row[static_cast<std::size_t>(g)];
      minima.push_back(best);
    }
  }
  std::sort(minima.begin(), minima.end(), [](const auto& x, const auto& y) { return x.cost < y.cost; });
  // Distinct stiffnesses only (the damping grid finds the same minimum several times).
  for (const EquationErrorStart& m : minima) {
    if (static_cast<int>(out.size()) >= count) break;
    bool seen = false;
    for (const EquationErrorStart& o : out) seen = seen || std::abs(std::log(m.k / o.k)) < 0.1;
    if (!seen) out.push_back(m);
  }
  return out;
}

}  // namespace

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
  // Covariance (JᵀJ)⁻¹ of the whitened problem, scaled by the reduced χ²; solved after
  // equilibration, directions below 1e-12 of the largest left out (infinite variance).
  const Eigen::MatrixXd& J = fin.J;
  Eigen::MatrixXd JtJ = J.transpose() * J;
  const Eigen::VectorXd scale = JtJ.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd E = scale.asDiagonal() * JtJ * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(E);
  const double emax = es.eigenvalues().maxCoeff();
  Eigen::VectorXd inv = es.eigenvalues();
  bool rank_deficient = false;
  for (Eigen::Index k = 0; k < inv.size(); ++k) {
    if (inv[k] > 1e-12 * emax) {
      inv[k] = 1.0 / inv[k];
    } else {
      inv[k] = 1e300;
      rank_deficient = true;
    }
  }
  const double dof = static_cast<double>(r.size() - P);
  const double chi2 = r.squaredNorm() / std::max(dof, 1.0);
  const Eigen::MatrixXd H_inv =
      scale.asDiagonal() * (es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose()) * scale.asDiagonal();
  (void)rank_deficient;
  // Residuals correlated in time (a misfit the model cannot follow, motion noise driving the simulated
  // item) make χ²·(JᵀJ)⁻¹ too small. The covariance is therefore the larger of it and a block
  // sandwich (JᵀJ)⁻¹·(Σ_b g_b·g_bᵀ)·(JᵀJ)⁻¹, g_b = Σ_{i∈b} J_iᵀ·r_i summed over consecutive blocks
  // of `block` samples (batch means; Newey & West, Econometrica 55, 1987, with a flat kernel),
  // scaled by B/(B−1) and N/(N−P) for the blocks' and the parameters' degrees of freedom. Blocks
  // are two swing periods long (the residual of a swing the model does not follow is correlated over
  // about that) and at least kMinBlocks in number.
  Eigen::MatrixXd cov = chi2 * H_inv;
  double misfit_inflation = 1.0;
  {
    constexpr std::size_t kMinBlocks = 8;
    const Mode m_fit = LowestSwingMode(PayloadFrom(pr, p), s0);
    std::size_t block = std::isfinite(m_fit.w0) && m_fit.w0 > 0.0
                            ? static_cast<std::size_t>(std::ceil(2.0 * kTwoPi / m_fit.w0 * rate))
                            : N / kMinBlocks;
    block = std::clamp<std::size_t>(block, 1, std::max<std::size_t>(1, N / kMinBlocks));
    const std::size_t B = N / block;
    if (B >= 2) {
      Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(P, P);
      Eigen::VectorXd g(P);
      for (std::size_t b = 0; b < B; ++b) {
        const std::size_t i0 = b * block, i1 = b + 1 == B ? N : i0 + block;
        const Eigen::Index rows = static_cast<Eigen::Index>(6 * (i1 - i0));
        g.noalias() = J.middleRows(static_cast<Eigen::Index>(6 * i0), rows).transpose() *
                      r.segment(static_cast<Eigen::Index>(6 * i0), rows);
        meat.noalias() += g * g.transpose();
      }
      meat *= static_cast<double>(B) / static_cast<double>(B - 1) * static_cast<double>(r.size()) / std::max(dof, 1.0);
      const Eigen::MatrixXd sandwich = H_inv * meat * H_inv;
      // Per parameter, the larger variance; the ratio is the inflation reported for the key figures.
      for (Eigen::Index j = 0; j < P; ++j) {
        const double c0 = cov(j, j), c1 = sandwich(j, j);
        if (c1 > c0 && c0 > 0.0) {
          const double f = std::sqrt(c1 / c0);
          cov.row(j) *= f;
          cov.col(j) *= f;
        }
      }
      for (int j : {0, 10, 10 + pr.nk()}) {
        const double c0 = chi2 * H_inv(j, j);
        if (c0 > 0.0) misfit_inflation = std::max(misfit_inflation, std::sqrt(cov(j, j) / c0));
      }
    }
  }
  const Eigen::VectorXd sd = cov.diagonal().cwiseMax(0.0).cwiseSqrt();

  SpringEstimate e;
  e.method = "time";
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
