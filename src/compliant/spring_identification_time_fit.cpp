// The time-domain method's least-squares problem, solver and equation-error scan
// (spring_identification_time_detail.hpp).
#include "spring_identification_time_detail.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

#include "heft/compliant/spring_model.hpp"
#include "heft/model/regressor.hpp"
#include "heft/signal/zero_phase_filter.hpp"
#include "heft/spatial/so3.hpp"

namespace heft::spring_time_detail {

using spring_detail::kNaN;
using spring_detail::SpringMatrixFrom;

namespace {

/// StepCompliantItemRk4 (compliant_payload.cpp), operation for operation, with the first stage's
/// acceleration `k1w` given: the residual has just evaluated the dynamics at the step's start, so
/// each step costs four evaluations instead of five.
CompliantItemState Rk4StepFrom(const CompliantPayload& payload, const CompliantItemState& state, const Vec3& k1w,
                               const SensorMotion& mh, const SensorMotion& m1, double h) noexcept {
  const auto advance = [](const CompliantItemState& base, const Eigen::Vector4d& dq, const Vec3& dw, double step) {
    CompliantItemState out;
    out.q_SI.coeffs() = base.q_SI.coeffs() + step * dq;
    out.w_SI_I = base.w_SI_I + step * dw;
    return out;
  };
  const Eigen::Vector4d k1q = QuaternionRate(state.q_SI, state.w_SI_I);
  const CompliantItemState s2 = advance(state, k1q, k1w, 0.5 * h);
  const Eigen::Vector4d k2q = QuaternionRate(s2.q_SI, s2.w_SI_I);
  const Vec3 k2w = EvaluateCompliant(payload, s2, mh).dw_SI_I;
  const CompliantItemState s3 = advance(state, k2q, k2w, 0.5 * h);
  const Eigen::Vector4d k3q = QuaternionRate(s3.q_SI, s3.w_SI_I);
  const Vec3 k3w = EvaluateCompliant(payload, s3, mh).dw_SI_I;
  const CompliantItemState s4 = advance(state, k3q, k3w, h);
  const Eigen::Vector4d k4q = QuaternionRate(s4.q_SI, s4.w_SI_I);
  const Vec3 k4w = EvaluateCompliant(payload, s4, m1).dw_SI_I;
  CompliantItemState out = advance(state, k1q + 2.0 * k2q + 2.0 * k3q + k4q, k1w + 2.0 * k2w + 2.0 * k3w + k4w, h / 6.0);
  out.q_SI.normalize();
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

}  // namespace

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

bool Residuals(const TimeProblem& pr, const Eigen::VectorXd& p, std::size_t n, Eigen::VectorXd& r, double* max_swing) {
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
      x = Rk4StepFrom(pl, x, k1.dw_SI_I, mid, s[i + 1].motion, s[i + 1].t - s[i].t);
      const double a = RotationVector(x.q_SI).norm();
      swing = std::max(swing, a);
      if (!(a < 3.0)) return false;
    }
  }
  if (max_swing) *max_swing = swing;
  return r.allFinite();
}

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

double NoiseFromSecondDifferences(const std::vector<SpringSample>& s, int channel) {
  double sum = 0.0;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    const double d = s[i + 1].wrench[channel] - 2.0 * s[i].wrench[channel] + s[i - 1].wrench[channel];
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(s.size() - 2) / 6.0);
}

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

EquationErrorScan::EquationErrorScan(const std::vector<SpringSample>& samples, const RigidPayload& tool, double cutoff_hz)
    : tool_(tool) {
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

void EquationErrorScan::SetPivot(const Vec3& pivot) {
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

EquationErrorStart EquationErrorScan::Evaluate(double k, double tau) const {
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

std::vector<EquationErrorStart> ScanEquationError(const EquationErrorScan& scan, int count, const std::vector<double>& taus,
                                                  int kGrid) {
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

}  // namespace heft::spring_time_detail
